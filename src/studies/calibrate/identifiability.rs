//! Identifiability: the Hessian of the cost at the optimum, how far each parameter (and the
//! least-determined combination of them) can move before the cost rises by 10%, and the covariance
//! the validation draws come from.

use rayon::prelude::*;

use super::search::Problem;

/// The Hessian of the cost at `best` and what it says about the parameters.
pub(super) struct Curvature {
    pub(super) c0: f64,
    pub(super) h: nalgebra::DMatrix<f64>,
    /// `2 dJ H^-1` over the felt parameters, in normalised units (indices into the fit), where it is
    /// positive definite.
    pub(super) covariance: Option<(Vec<usize>, nalgebra::DMatrix<f64>)>,
    /// The same `2 dJ H^-1` wherever the felt parameters' Hessian is invertible (the single values'
    /// and the combinations' uncertainties read its diagonal and its quadratic forms).
    pub(super) spread: Option<(Vec<usize>, nalgebra::DMatrix<f64>)>,
    pub(super) relative_uncertainty: Vec<f64>,
    pub(super) weakest_combination: Vec<f64>,
    pub(super) weakest_uncertainty: f64,
}

/// Central differences (step 0.05 of each range), every stencil point in parallel.
pub(super) fn hessian(problem: &Problem, best: &[f64]) -> Curvature {
    let n = best.len();
    let fit = problem.fit;
    let h = 0.05;
    let shifted = |i: usize, di: f64, j: usize, dj: f64| {
        let mut x = best.to_vec();
        x[i] += di;
        x[j] += dj;
        x
    };
    // The centre, then per i the two axial points and per j < i the four diagonal ones.
    let mut stencil = vec![best.to_vec()];
    for i in 0..n {
        stencil.push(shifted(i, h, i, 0.0));
        stencil.push(shifted(i, -h, i, 0.0));
        for j in 0..i {
            for (di, dj) in [(h, h), (h, -h), (-h, h), (-h, -h)] {
                stencil.push(shifted(i, di, j, dj));
            }
        }
    }
    let values: Vec<f64> = stencil.par_iter().map(|x| problem.eval(x)).collect();
    let c0 = values[0];
    let mut next = values[1..].iter().copied();
    let mut take = || next.next().unwrap_or(f64::NAN);
    let mut hess = nalgebra::DMatrix::zeros(n, n);
    for i in 0..n {
        let (p, m) = (take(), take());
        hess[(i, i)] = (p - 2.0 * c0 + m) / (h * h);
        for j in 0..i {
            let (pp, pm, mp, mm) = (take(), take(), take(), take());
            let v = (pp - pm - mp + mm) / (4.0 * h * h);
            hess[(i, j)] = v;
            hess[(j, i)] = v;
        }
    }
    // How far each parameter can move, the others re-fitted, before the cost rises by 10% of its
    // final value: delta_i = sqrt(2 dJ (H^-1)_ii) in normalised units, then relative to the value.
    // Parameters the cost does not feel at all (zero curvature) are unbounded; the others use the
    // inverse of their sub-Hessian.
    let dj = super::COST_RISE * c0.max(1e-12);
    let dmax = (0..n).map(|i| hess[(i, i)].abs()).fold(0.0f64, f64::max);
    let felt: Vec<usize> = (0..n).filter(|&i| hess[(i, i)] > 1e-9 * dmax.max(f64::MIN_POSITIVE)).collect();
    let sub = nalgebra::DMatrix::from_fn(felt.len(), felt.len(), |a, b| hess[(felt[a], felt[b])]);
    let sub_inv = sub.clone().try_inverse();
    let mut relative_uncertainty = vec![f64::INFINITY; n];
    let mut covariance = None;
    let spread = sub_inv.as_ref().map(|hi| (felt.clone(), hi * (2.0 * dj)));
    if let Some(hi) = &sub_inv {
        for (a, &i) in felt.iter().enumerate() {
            if hi[(a, a)] > 0.0 {
                let v = fit[i].value(best[i]).abs().max(1e-12);
                relative_uncertainty[i] = (2.0 * dj * hi[(a, a)]).sqrt() * (fit[i].hi - fit[i].lo) / v;
            }
        }
        if hi.clone().cholesky().is_some() {
            covariance = Some((felt.clone(), hi * (2.0 * dj)));
        }
    }
    // The same Hessian in relative changes (dx_i = d(value_i) / value_i): H_rel = S H S with
    // S = diag(value_i / range_i); its smallest eigenvalue's vector is the least-determined move.
    let scale: Vec<f64> =
        felt.iter().map(|&i| fit[i].value(best[i]).abs().max(1e-12) / (fit[i].hi - fit[i].lo)).collect();
    let rel = nalgebra::DMatrix::from_fn(felt.len(), felt.len(), |a, b| sub[(a, b)] * scale[a] * scale[b]);
    let mut weakest_combination = vec![0.0; n];
    let mut weakest_uncertainty = f64::INFINITY;
    if !felt.is_empty() {
        let eig = rel.symmetric_eigen();
        let k = (0..felt.len()).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b])).unwrap_or(0);
        let v = eig.eigenvectors.column(k);
        // Sign: largest component positive, so the report reads the same every time.
        let big = (0..v.len()).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(0);
        let sign = if v[big] < 0.0 { -1.0 } else { 1.0 };
        for (a, &i) in felt.iter().enumerate() {
            weakest_combination[i] = sign * v[a];
        }
        if eig.eigenvalues[k] > 0.0 {
            weakest_uncertainty = (2.0 * dj / eig.eigenvalues[k]).sqrt();
        }
    }
    Curvature { c0, h: hess, covariance, spread, relative_uncertainty, weakest_combination, weakest_uncertainty }
}
