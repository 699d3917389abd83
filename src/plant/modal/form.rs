//! The modal form of a lumped model: the undamped mode shapes, the eigen-decomposition of the
//! first-order system in them, and linear outputs as rows over its modal coordinates.

use nalgebra::{DMatrix, DVector};

use super::numerics::{eigen, ModalError, C64};
use crate::plant::lumped::LumpedModel;

/// A linear output of the state, as a dense row over the modal coordinates: its value is
/// `eta0 eta_0 + Re(coef . z) + tau tau_held`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputRow {
    /// Per mode, weights of conjugate pairs included (an acceleration row's are `r lambda`).
    pub(super) coef: Vec<C64>,
    /// Coefficient on the rigid position `eta_0` (rows over `q` only).
    pub(super) eta0: f64,
    /// Coefficient on the held torque (rows over `q''` only: `Re(r . beta)`).
    pub(super) tau: f64,
}

impl OutputRow {
    pub(super) fn value(&self, z: &[C64], eta0: f64, tau: f64) -> f64 {
        // The real and imaginary products summed apart: two independent sums, which the compiler
        // packs into one vector register.
        let (mut re, mut im) = (0.0, 0.0);
        for (r, z) in self.coef.iter().zip(z) {
            re += r.re * z.re;
            im += r.im * z.im;
        }
        (re - im) + self.eta0 * eta0 + self.tau * tau
    }
}

/// The energies of the flexible undamped modes as rows over the modal coordinates: per mode `i`,
/// row `2 i` is its `omega eta` and row `2 i + 1` its `eta'`, and its energy is half the sum of their
/// squares.
#[derive(Clone, Debug)]
pub(super) enum EnergyRows {
    /// Each row's few terms `(mode, coefficient)` (proportional damping: one per row).
    Sparse(Vec<Vec<(usize, C64)>>),
    /// Every row dense, by mode (column-major: mode `k`'s coefficients of all rows together, real
    /// parts then imaginary parts), summed in one pass over the modes with the rows side by side
    /// (damping that couples the modes: every row reads every mode of the block).
    Dense {
        /// Number of rows (twice the flexible modes).
        rows: usize,
        /// `rows` real parts then `rows` imaginary parts per mode.
        coef: Vec<f64>,
    },
}

impl EnergyRows {
    /// Energy in the first flexible mode and in all the others (J) at modal state `z`; `acc` is
    /// scratch.
    pub(super) fn energies_j(&self, z: &[C64], acc: &mut Vec<f64>) -> (f64, f64) {
        let row_energy = |values: &[f64]| -> (f64, f64) {
            let mut e = (0.0, 0.0);
            for (i, xv) in values.chunks_exact(2).enumerate() {
                let ei = 0.5 * (xv[0] * xv[0] + xv[1] * xv[1]);
                if i == 0 {
                    e.0 = ei;
                } else {
                    e.1 += ei;
                }
            }
            e
        };
        match self {
            EnergyRows::Sparse(rows) => {
                acc.clear();
                acc.extend(rows.iter().map(|terms| terms.iter().map(|&(k, r)| (r * z[k]).re).sum::<f64>()));
                row_energy(acc)
            }
            EnergyRows::Dense { rows, coef } => {
                let r = *rows;
                acc.clear();
                acc.resize(r, 0.0);
                for (zk, c) in z.iter().zip(coef.chunks_exact(2 * r)) {
                    let (re, im) = c.split_at(r);
                    for ((a, cr), ci) in acc.iter_mut().zip(re).zip(im) {
                        *a += cr * zk.re - ci * zk.im;
                    }
                }
                row_energy(acc)
            }
        }
    }
}

/// Which derivative of the state a row reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    /// A combination of `q`.
    Position,
    /// A combination of `q'`.
    Rate,
    /// A combination of `q''` (the instantaneous acceleration under the held torque).
    Acceleration,
}

/// The modal form of a lumped model: the transformation, the eigenvalues, the input.
#[derive(Clone, Debug)]
pub(super) struct ModalForm {
    /// Number of coordinates `1 + N`.
    pub(super) n: usize,
    /// Undamped shapes, columns: the rigid mode first, then the flexible ones (`q = Phi eta`).
    pub(super) phi: DMatrix<f64>,
    /// Undamped flexible frequencies (rad/s).
    pub(super) omega: Vec<f64>,
    /// Modal damping `C = Phi^T D Phi`.
    pub(super) c: DMatrix<f64>,
    /// Eigenvalues of the kept modes (one member per conjugate pair).
    pub(super) lambda: Vec<C64>,
    /// Weight of each kept mode in real outputs: 2 for a pair, 1 for a real eigenvalue.
    pub(super) weight: Vec<f64>,
    /// `V^-1 B` for the kept modes.
    pub(super) beta: Vec<C64>,
    /// `beta / lambda`, `None` where `lambda = 0`.
    pub(super) beta_over_lambda: Vec<Option<C64>>,
    /// Columns of `V` for the kept modes, as `(state index, entry)` over their block
    /// (`x = sum_k weight_k Re(V_k z_k)`).
    pub(super) cols: Vec<Vec<(usize, C64)>>,
    /// Rows of `V^-1` for the kept modes, the same way (`z_k = W_k x`).
    pub(super) rows: Vec<Vec<(usize, C64)>>,
    /// The rigid mode's rate `eta_0'` as a row over the kept modes, weights included, entries below
    /// rounding dropped (one mode when the damping is proportional).
    pub(super) rigid_rate: Vec<(usize, C64)>,
}

impl ModalForm {
    pub(super) fn new(model: &LumpedModel) -> Result<Self, ModalError> {
        let n = model.dofs();
        let modes = model.modes(crate::plant::model::HubCondition::Free);
        let m00 = model.mass[(0, 0)];
        let mut phi = DMatrix::zeros(n, n);
        phi[(0, 0)] = 1.0 / m00.sqrt();
        for c in 0..n - 1 {
            phi.set_column(c + 1, &modes.shapes.column(c));
        }
        let omega = modes.omega_radps.clone();
        if omega.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(ModalError::NotDiagonalisable);
        }
        let cmat = phi.transpose() * DMatrix::from_diagonal(&model.damping) * &phi;
        let nf = n - 1;
        let mut form = Self {
            n,
            phi,
            omega,
            c: cmat,
            lambda: Vec::new(),
            weight: Vec::new(),
            beta: Vec::new(),
            beta_over_lambda: Vec::new(),
            rigid_rate: Vec::new(),
            cols: Vec::new(),
            rows: Vec::new(),
        };
        // The undamped modes couple only through C: modes whose coupling is below rounding
        // (|C_ij| <= 1e-10 sqrt(C_ii C_jj); positive semi-definiteness bounds it by 1) are apart.
        // Proportional damping leaves every mode alone, a 2x2 block solved in closed form.
        let dmax = (0..n).map(|j| form.c[(j, j)].abs()).fold(0.0, f64::max);
        let coupled = |i: usize, j: usize| {
            let cij = form.c[(i, j)].abs();
            cij > 1e-10 * (form.c[(i, i)].abs() * form.c[(j, j)].abs()).sqrt() && cij > 1e-15 * dmax
        };
        let mut group: Vec<usize> = (0..n).collect();
        fn root(g: &mut [usize], i: usize) -> usize {
            let mut r = i;
            while g[r] != r {
                r = g[r];
            }
            g[i] = r;
            r
        }
        for i in 0..n {
            for j in 0..i {
                if coupled(i, j) {
                    let (a, b) = (root(&mut group, i), root(&mut group, j));
                    group[a] = b;
                }
            }
        }
        let mut members: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
        for j in 0..n {
            let r = root(&mut group, j);
            members.entry(r).or_default().push(j);
        }
        // x = [Omega_f eta_f (nf), eta' (n)]: undamped mode j (0 rigid) has its rate at nf + j and,
        // when flexible, its scaled position at j - 1.
        for js in members.values() {
            let idx: Vec<usize> =
                js.iter().flat_map(|&j| if j == 0 { vec![nf] } else { vec![j - 1, nf + j] }).collect();
            form.add_block(&idx)?;
        }
        let big = form.rigid_rate.iter().map(|(_, c)| c.norm()).fold(0.0, f64::max);
        form.rigid_rate.retain(|(_, c)| c.norm() > 1e-13 * big);
        Ok(form)
    }

    /// The entry of the state matrix `A` at `(r, c)` of `x`.
    fn a_entry(&self, r: usize, c: usize) -> f64 {
        let nf = self.n - 1;
        match (r < nf, c < nf) {
            (true, true) => 0.0,
            (true, false) if c == nf + 1 + r => self.omega[r],
            (false, true) if r == nf + 1 + c => -self.omega[c],
            (false, false) => -self.c[(r - nf, c - nf)],
            _ => 0.0,
        }
    }

    /// The entry of the input `B = [0, Phi^T e_0]` at `r`.
    fn b_entry(&self, r: usize) -> f64 {
        let nf = self.n - 1;
        if r < nf {
            0.0
        } else {
            self.phi[(0, r - nf)]
        }
    }

    /// Adds the eigenmodes of the block of `A` on the state indices `idx`.
    fn add_block(&mut self, idx: &[usize]) -> Result<(), ModalError> {
        let k = idx.len();
        let a = DMatrix::from_fn(k, k, |r, c| self.a_entry(idx[r], idx[c]));
        let b = DVector::from_fn(k, |r, _| C64::new(self.b_entry(idx[r]), 0.0));
        let (lambda, v) = if k == 1 {
            (vec![C64::new(a[(0, 0)], 0.0)], DMatrix::from_element(1, 1, C64::new(1.0, 0.0)))
        } else if k == 2 {
            // [[0, w], [-w, -c]]: lambda^2 + c lambda + w^2 = 0, eigenvector [w, lambda].
            let (w, c) = (a[(0, 1)], -a[(1, 1)]);
            let disc = C64::new(c * c - 4.0 * w * w, 0.0).sqrt();
            if disc.norm() <= 1e-8 * w {
                return Err(ModalError::NotDiagonalisable); // critically damped: defective
            }
            let l = [(-c + disc) / 2.0, (-c - disc) / 2.0];
            (l.to_vec(), DMatrix::from_fn(2, 2, |r, col| if r == 0 { C64::new(w, 0.0) } else { l[col] }))
        } else {
            let (l, v) = eigen(&a)?;
            let ac = a.map(|x| C64::new(x, 0.0));
            let resid = (&ac * &v - &v * DMatrix::from_diagonal(&DVector::from_vec(l.clone())))
                .iter()
                .map(|c| c.norm())
                .fold(0.0, f64::max);
            if resid.is_nan() || resid > 1e-10 * a.amax().max(f64::MIN_POSITIVE) {
                return Err(ModalError::NotDiagonalisable);
            }
            (l, v)
        };
        let w = v.clone().try_inverse().ok_or(ModalError::NotDiagonalisable)?;
        let cond = v.iter().map(|c| c.norm()).fold(0.0, f64::max) * w.iter().map(|c| c.norm()).fold(0.0, f64::max);
        if cond.is_nan() || cond >= 1e8 {
            return Err(ModalError::NotDiagonalisable);
        }
        let beta = &w * b;
        let scale = lambda.iter().map(|l| l.norm()).fold(0.0, f64::max).max(1.0);
        let rigid_row = self.n - 1;
        for (col, l) in lambda.iter().enumerate() {
            let weight = if l.im.abs() <= 1e-12 * scale {
                1.0
            } else if l.im > 0.0 {
                2.0
            } else {
                continue; // carried by its conjugate
            };
            let kept = self.lambda.len();
            let column: Vec<(usize, C64)> = (0..k).map(|r| (idx[r], v[(r, col)])).collect();
            if let Some(&(_, vr)) = column.iter().find(|(r, _)| *r == rigid_row) {
                self.rigid_rate.push((kept, weight * vr));
            }
            self.lambda.push(if weight == 1.0 { C64::new(l.re, 0.0) } else { *l });
            self.weight.push(weight);
            self.beta.push(beta[col]);
            self.beta_over_lambda.push((*l != C64::new(0.0, 0.0)).then(|| beta[col] / self.lambda[kept]));
            self.cols.push(column);
            self.rows.push((0..k).map(|c| (idx[c], w[(col, c)])).collect());
        }
        Ok(())
    }

    /// The row over `z` of a linear function `c . x` of the energy-scaled state.
    fn row_over_x(&self, c: &[f64]) -> Vec<C64> {
        self.cols
            .iter()
            .zip(&self.weight)
            .map(|(col, w)| *w * col.iter().map(|&(r, v)| v * c[r]).sum::<C64>())
            .collect()
    }

    /// The row of `coef . q` (position), `coef . q'` (rate) or `coef . q''` (acceleration).
    pub(super) fn row(&self, coef: &[f64], order: Order) -> OutputRow {
        let (n, nf) = (self.n, self.n - 1);
        // In modal coordinates: coef . q = (Phi^T coef) . eta.
        let ceta: Vec<f64> = (0..n).map(|j| (0..n).map(|i| coef[i] * self.phi[(i, j)]).sum()).collect();
        let mut cx = vec![0.0; nf + n];
        let mut eta0 = 0.0;
        match order {
            Order::Position => {
                eta0 = ceta[0];
                for f in 0..nf {
                    cx[f] = if self.omega[f] > 0.0 { ceta[f + 1] / self.omega[f] } else { 0.0 };
                }
            }
            Order::Rate | Order::Acceleration => cx[nf..].copy_from_slice(&ceta),
        }
        let r: Vec<C64> = self.row_over_x(&cx);
        if order == Order::Acceleration {
            // The rate row on z' = lambda z + beta tau.
            let tau = r.iter().zip(&self.beta).map(|(r, b)| (r * b).re).sum();
            let coef = r.iter().zip(&self.lambda).map(|(r, l)| r * l).collect();
            OutputRow { coef, eta0: 0.0, tau }
        } else {
            OutputRow { coef: r, eta0, tau: 0.0 }
        }
    }

    /// Per flexible undamped mode (lowest first), the terms of `omega eta` and `eta'`: the mode's
    /// energy is half the sum of their squares. Each has the terms of its mode's block only (one
    /// when the damping is proportional).
    pub(super) fn energy_rows(&self) -> EnergyRows {
        let nf = self.n - 1;
        let unit = |i: usize| {
            let mut c = vec![0.0; 2 * nf + 1];
            c[i] = 1.0;
            self.row_over_x(&c)
        };
        let rows: Vec<Vec<C64>> = (0..nf).flat_map(|i| [unit(i), unit(nf + 1 + i)]).collect();
        let zero = C64::new(0.0, 0.0);
        let terms: usize = rows.iter().map(|r| r.iter().filter(|t| **t != zero).count()).sum();
        // Sparse while the rows hold few terms (a block of one or two modes each); dense, summed
        // side by side, once they fill up.
        if terms <= 2 * rows.len() {
            let sparse =
                rows.into_iter().map(|r| r.into_iter().enumerate().filter(|(_, t)| *t != zero).collect()).collect();
            return EnergyRows::Sparse(sparse);
        }
        let (r, k) = (rows.len(), self.lambda.len());
        let mut coef = vec![0.0; 2 * r * k];
        for (j, row) in rows.iter().enumerate() {
            for (m, c) in row.iter().enumerate() {
                coef[2 * r * m + j] = c.re;
                coef[2 * r * m + r + j] = c.im;
            }
        }
        EnergyRows::Dense { rows: r, coef }
    }
}
