//! The complex arithmetic the modal stepper needs: `e^x` and `e^x - 1` without cancellation, the
//! `phi` functions of exponential integrators, and the eigenvectors of a real matrix.

use nalgebra::{Complex, DMatrix, DVector};

/// Why a lumped model has no modal form.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModalError {
    /// Its state matrix is defective or too close to it (repeated, critically damped modes).
    #[error("the lumped model's state matrix is not diagonalisable to working accuracy")]
    NotDiagonalisable,
}

/// Complex double.
pub(super) type C64 = Complex<f64>;

/// `e^x` and `e^x - 1` for complex `x = a + ib`, the latter without cancellation near 0:
/// `e^x - 1 = (expm1(a) cos b + (cos b - 1)) + i e^a sin b`, `cos b - 1 = -sin^2 b / (1 + cos b)`.
pub(super) fn exp_and_expm1(x: C64) -> (C64, C64) {
    let (sin, cos) = x.im.sin_cos();
    let em1 = x.re.exp_m1();
    let ea = em1 + 1.0;
    let cm1 = if cos > 0.0 { -sin * sin / (1.0 + cos) } else { cos - 1.0 };
    (C64::new(ea * cos, ea * sin), C64::new(em1 * cos + cm1, ea * sin))
}

/// `phi_1(x) = (e^x - 1) / x` and `phi_2(x) = (e^x - 1 - x) / x^2` from `e^x - 1`, accurate near 0
/// (a series below |x| = 1/4, where the quotient would lose digits).
pub(super) fn phi12(x: C64, em1: C64) -> (C64, C64) {
    if x.norm_sqr() < 1.0 / 16.0 {
        // phi_1 = sum x^j / (j+1)!, phi_2 = sum x^j / (j+2)!: terms fall by 4 (j + 2) or more.
        let (mut p1, mut p2) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
        let mut term = C64::new(1.0, 0.0); // x^j / j!
        for j in 0..20 {
            let (d1, d2) = (term / (j as f64 + 1.0), term / ((j as f64 + 1.0) * (j as f64 + 2.0)));
            p1 += d1;
            p2 += d2;
            if d1.norm_sqr() <= 1e-36 * p1.norm_sqr() {
                break;
            }
            term *= x / (j as f64 + 1.0);
        }
        (p1, p2)
    } else {
        let p1 = em1 / x;
        (p1, (p1 - 1.0) / x)
    }
}

/// Eigenvalues (nalgebra's real Schur form) and right eigenvectors (two steps of inverse iteration
/// each, in complex arithmetic) of a real matrix.
pub(super) fn eigen(a: &DMatrix<f64>) -> Result<(Vec<C64>, DMatrix<C64>), ModalError> {
    let m = a.nrows();
    let lambda: Vec<C64> = a.clone().complex_eigenvalues().iter().copied().collect();
    let ac = a.map(|v| C64::new(v, 0.0));
    let norm = a.amax().max(1.0);
    let mut v = DMatrix::<C64>::zeros(m, m);
    for (k, &l) in lambda.iter().enumerate() {
        // A shift a hair off the eigenvalue keeps the solve regular; the iteration converges to the
        // eigenvector by the ratio of that hair to the gap to the next eigenvalue.
        let shift = l + C64::new(1e-11 * norm, 1e-11 * norm);
        let lu = (&ac - DMatrix::<C64>::identity(m, m) * shift).lu();
        let mut x = DVector::<C64>::from_fn(m, |i, _| C64::new(1.0 + 0.1 * i as f64, 0.3 - 0.05 * i as f64));
        for _ in 0..3 {
            x = lu.solve(&x).ok_or(ModalError::NotDiagonalisable)?;
            let s = x.iter().map(|c| c.norm()).fold(0.0, f64::max);
            if !(s.is_finite() && s > 0.0) {
                return Err(ModalError::NotDiagonalisable);
            }
            x /= C64::new(s, 0.0);
        }
        v.set_column(k, &x);
    }
    Ok((lambda, v))
}
