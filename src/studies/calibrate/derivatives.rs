//! Derivatives of a logged signal from local least-squares polynomials: the windows cost's start
//! states come from the logged angle's slope and curvature, the link's from its higher derivatives.

/// Derivatives 1 to `D - 1` of a logged signal at time `at` from a least-squares
/// polynomial of degree `D - 1` over the samples (at times `t`, sorted) within `half_secs` either
/// side; zeros where fewer than `min_samples` fall there or the fit is singular.
pub(super) fn local_derivatives<const D: usize>(
    t: &[f64],
    y: &[f64],
    at: f64,
    half_secs: f64,
    min_samples: usize,
) -> [f64; D] {
    let (lo, hi) = (at - half_secs, at + half_secs);
    let (a, b) = (t.partition_point(|&x| x < lo), t.partition_point(|&x| x <= hi));
    // Normal equations of y = sum c_j s^j, s = t - at.
    let mut m = nalgebra::SMatrix::<f64, D, D>::zeros();
    let mut r = nalgebra::SVector::<f64, D>::zeros();
    for k in a..b {
        let s = t[k] - at;
        let mut p = nalgebra::SVector::<f64, D>::zeros();
        let mut sj = 1.0;
        for j in 0..D {
            p[j] = sj;
            sj *= s;
        }
        m += p * p.transpose();
        r += p * y[k];
    }
    let mut out = [0.0; D];
    if let Some(inv) = m.try_inverse().filter(|_| b - a >= min_samples) {
        let c = inv * r;
        let mut factorial = 1.0;
        for j in 1..D {
            factorial *= j as f64;
            out[j] = factorial * c[j];
        }
    }
    out
}

/// Slope and curvature of the logged angle at time `at` (a quadratic over 8 ms either side).
pub(super) fn local_slope_curvature(t: &[f64], y: &[f64], at: f64) -> (f64, f64) {
    let [_, d1, d2] = local_derivatives::<3>(t, y, at, 0.008, 4);
    (d1, d2)
}
