//! The lumped model as a simulation backend, stepped in its modal coordinates: exact for a torque
//! held over each step, any step length at O(N), no per-length cache, no allocation per step.
//!
//! With `q = Phi eta` on the undamped modes (mass-normalised, [`LumpedModel::modes`] for the
//! flexible ones and the rigid hub mode `e_0 / sqrt(M_00)` exactly), `M q'' + D q' + K q = b tau`
//! becomes `eta'' + C eta' + Omega^2 eta = Phi^T b tau` with `C = Phi^T D Phi`. The state
//! `x = [Omega_f eta_f, eta']` (energy-scaled, `2N + 1` long; the rigid mode's position `eta_0` apart,
//! since it feeds nothing back) obeys `x' = A x + B tau` with `A` nearly skew-symmetric, so its
//! eigenvectors are well conditioned. In the coordinates `z = V^-1 x` of its eigenvectors
//! (`A = V Lambda V^-1`), a step of any length `h` under a held torque is, per mode,
//!
//! `z <- e^{lambda h} z + beta h phi_1(lambda h) tau`, with `phi_1(x) = (e^x - 1)/x`,
//!
//! and the rigid position integrates its rate exactly,
//! `eta_0 += sum_k v_k (z_k h phi_1(lambda_k h) + beta_k tau h^2 phi_2(lambda_k h))`,
//! `phi_2(x) = (e^x - 1 - x)/x^2`. Conjugate pairs are carried by one member (twice its real part),
//! so a step is about `N + 1` complex multiply-adds; the coefficients of the last step length are
//! kept, so equal steps cost no exponentials.
//!
//! Outputs are rows over the modal coordinates, formed once: any linear function of `q`, `q'` or
//! `q''` (the hub angle and rate, the tip's deflection and tangential acceleration, the energy of
//! each undamped mode) costs one pass over the modes that carry it (one pair for each mode's energy
//! when the damping is proportional). The full state is reconstructed only when asked
//! ([`LumpedSim::state`]).

use nalgebra::{Complex, DMatrix, DVector};

use super::lumped::LumpedModel;

type C64 = Complex<f64>;

/// `e^x` and `e^x - 1` for complex `x = a + ib`, the latter without cancellation near 0:
/// `e^x - 1 = (expm1(a) cos b + (cos b - 1)) + i e^a sin b`, `cos b - 1 = -sin^2 b / (1 + cos b)`.
fn exp_and_expm1(x: C64) -> (C64, C64) {
    let (sin, cos) = x.im.sin_cos();
    let em1 = x.re.exp_m1();
    let ea = em1 + 1.0;
    let cm1 = if cos > 0.0 { -sin * sin / (1.0 + cos) } else { cos - 1.0 };
    (C64::new(ea * cos, ea * sin), C64::new(em1 * cos + cm1, ea * sin))
}

/// `phi_1(x) = (e^x - 1) / x` and `phi_2(x) = (e^x - 1 - x) / x^2` from `e^x - 1`, accurate near 0
/// (a series below |x| = 1/4, where the quotient would lose digits).
fn phi12(x: C64, em1: C64) -> (C64, C64) {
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

/// A linear output of the state, as a dense row over the modal coordinates: its value is
/// `eta0 eta_0 + Re(coef . z) + tau tau_held`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputRow {
    /// Per mode, weights of conjugate pairs included (an acceleration row's are `r lambda`).
    coef: Vec<C64>,
    /// Coefficient on the rigid position `eta_0` (rows over `q` only).
    eta0: f64,
    /// Coefficient on the held torque (rows over `q''` only: `Re(r . beta)`).
    tau: f64,
}

impl OutputRow {
    fn value(&self, z: &[C64], eta0: f64, tau: f64) -> f64 {
        let s: f64 = self.coef.iter().zip(z).map(|(r, z)| r.re * z.re - r.im * z.im).sum();
        s + self.eta0 * eta0 + self.tau * tau
    }
}

/// Per flexible undamped mode, the terms of its `omega eta` and `eta'` over the modes of its block.
type EnergyRows = Vec<[Vec<(usize, C64)>; 2]>;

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
struct ModalForm {
    /// Number of coordinates `1 + N`.
    n: usize,
    /// Undamped shapes, columns: the rigid mode first, then the flexible ones (`q = Phi eta`).
    phi: DMatrix<f64>,
    /// Undamped flexible frequencies (rad/s).
    omega: Vec<f64>,
    /// Modal damping `C = Phi^T D Phi`.
    c: DMatrix<f64>,
    /// Eigenvalues of the kept modes (one member per conjugate pair).
    lambda: Vec<C64>,
    /// Weight of each kept mode in real outputs: 2 for a pair, 1 for a real eigenvalue.
    weight: Vec<f64>,
    /// `V^-1 B` for the kept modes.
    beta: Vec<C64>,
    /// `beta / lambda`, `None` where `lambda = 0`.
    beta_over_lambda: Vec<Option<C64>>,
    /// Columns of `V` for the kept modes, as `(state index, entry)` over their block
    /// (`x = sum_k weight_k Re(V_k z_k)`).
    cols: Vec<Vec<(usize, C64)>>,
    /// Rows of `V^-1` for the kept modes, the same way (`z_k = W_k x`).
    rows: Vec<Vec<(usize, C64)>>,
    /// The rigid mode's rate `eta_0'` as a row over the kept modes, weights included, entries below
    /// rounding dropped (one mode when the damping is proportional).
    rigid_rate: Vec<(usize, C64)>,
}

impl ModalForm {
    fn new(model: &LumpedModel) -> Result<Self, ModalError> {
        let n = model.dofs();
        let modes = model.modes(false);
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
    fn row(&self, coef: &[f64], order: Order) -> OutputRow {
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
    fn energy_rows(&self) -> EnergyRows {
        let nf = self.n - 1;
        let unit = |i: usize| {
            let mut c = vec![0.0; 2 * nf + 1];
            c[i] = 1.0;
            self.row_over_x(&c).into_iter().enumerate().filter(|(_, t)| *t != C64::new(0.0, 0.0)).collect()
        };
        (0..nf).map(|i| [unit(i), unit(nf + 1 + i)]).collect()
    }
}

/// Eigenvalues (nalgebra's real Schur form) and right eigenvectors (two steps of inverse iteration
/// each, in complex arithmetic) of a real matrix.
fn eigen(a: &DMatrix<f64>) -> Result<(Vec<C64>, DMatrix<C64>), ModalError> {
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

/// Why a lumped model has no modal form.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModalError {
    /// Its state matrix is defective or too close to it (repeated, critically damped modes).
    #[error("the lumped model's state matrix is not diagonalisable to working accuracy")]
    NotDiagonalisable,
}

/// Per-mode coefficients of a step of length `h`.
#[derive(Clone, Debug, Default)]
struct StepCoeffs {
    h: f64,
    /// `e^{lambda h}`.
    e: Vec<C64>,
    /// `beta h phi_1(lambda h)`.
    g: Vec<C64>,
    /// For the modes that carry the rigid rate: `h phi_1(lambda h)`, the integral of
    /// `e^{lambda s}` over the step, and `beta h^2 phi_2(lambda h)`, that of the forced response.
    f: Vec<C64>,
    p: Vec<C64>,
}

impl StepCoeffs {
    fn fill(&mut self, form: &ModalForm, h: f64) {
        self.h = h;
        let k = form.lambda.len();
        self.e.resize(k, C64::default());
        self.g.resize(k, C64::default());
        for i in 0..k {
            let x = form.lambda[i] * h;
            // e^x, and e^x - 1 without cancellation where |x| is small; beta (e^x - 1) / lambda is
            // beta h at lambda = 0.
            let (e, em1) = if x.norm_sqr() < 0.25 {
                exp_and_expm1(x)
            } else {
                let e = x.exp();
                (e, e - 1.0)
            };
            self.e[i] = e;
            self.g[i] = match form.beta_over_lambda[i] {
                Some(bl) => bl * em1,
                None => form.beta[i] * h,
            };
        }
        self.f.clear();
        self.p.clear();
        for &(i, _) in &form.rigid_rate {
            let x = form.lambda[i] * h;
            let (_, em1) = exp_and_expm1(x);
            let (p1, p2) = phi12(x, em1);
            self.f.push(p1 * h);
            self.p.push(form.beta[i] * p2 * h * h);
        }
    }
}

/// The coefficients of the last few step lengths used, so that a regular clock (a few lengths
/// over and over) pays no exponentials after its first steps; a new length replaces the oldest.
/// Bounded: `capacity` lengths, whatever the clock does.
#[derive(Clone, Debug)]
struct Recent {
    slots: Vec<StepCoeffs>,
    next: usize,
    capacity: usize,
}

/// Step lengths whose coefficients are kept: steps between control samples come in one or two
/// lengths; sensor updates fall at a few dozen offsets into a step when the sensor and loop rates
/// are incommensurate (460 Hz against 1 kHz: 23).
const STEP_LENGTHS: usize = 4;
const PEEK_OFFSETS: usize = 32;

impl Recent {
    fn new(capacity: usize) -> Self {
        Self { slots: Vec::with_capacity(capacity), next: 0, capacity }
    }

    fn get(&mut self, form: &ModalForm, h: f64) -> &StepCoeffs {
        if let Some(i) = self.slots.iter().position(|c| c.h == h) {
            return &self.slots[i];
        }
        let i = if self.slots.len() < self.capacity {
            self.slots.push(StepCoeffs::default());
            self.slots.len() - 1
        } else {
            let i = self.next;
            self.next = (self.next + 1) % self.capacity;
            i
        };
        self.slots[i].fill(form, h);
        &self.slots[i]
    }
}

/// One step of the modal state under a held torque `u`; returns the rigid position's increment.
fn advance(form: &ModalForm, c: &StepCoeffs, z: &mut [C64], u: f64) -> f64 {
    // The rigid position integrates its rate over the step, from the step's start.
    let mut d_eta0 = 0.0;
    for (j, &(k, r)) in form.rigid_rate.iter().enumerate() {
        d_eta0 += (r * (z[k] * c.f[j] + c.p[j] * u)).re;
    }
    for ((zk, e), g) in z.iter_mut().zip(&c.e).zip(&c.g) {
        *zk = e * *zk + g * u;
    }
    d_eta0
}

/// The lumped model as a simulation backend: exact for piecewise-constant torque, over a fixed step
/// or steps of any length.
#[derive(Clone, Debug)]
pub struct LumpedSim {
    model: LumpedModel,
    form: ModalForm,
    z: Vec<C64>,
    eta0: f64,
    /// The torque held over the last step (the instantaneous acceleration needs it).
    tau: f64,
    dt_secs: f64,
    coeffs: Recent,
    time_secs: f64,
    /// The modal state at the start of the last step, when kept, and one inside it, when peeked.
    z_start: Vec<C64>,
    eta0_start: f64,
    z_peek: Vec<C64>,
    eta0_peek: f64,
    peek_coeffs: Recent,
    /// Offset of the current peek into the last step (NaN: none since the step).
    peeked_at: f64,
    hub_angle: OutputRow,
    hub_rate: OutputRow,
    energy: EnergyRows,
    /// `x` of the reconstructed state.
    x: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl LumpedSim {
    /// Starts at rest at `q = 0`, with `dt_secs` the step of [`LumpedSim::step`].
    pub fn new(model: LumpedModel, dt_secs: f64) -> Result<Self, ModalError> {
        let form = ModalForm::new(&model)?;
        let n = model.dofs();
        let mut unit = vec![0.0; n];
        unit[0] = 1.0;
        let hub_angle = form.row(&unit, Order::Position);
        let hub_rate = form.row(&unit, Order::Rate);
        let energy = form.energy_rows();
        let k = form.lambda.len();
        let m = 2 * n - 1;
        Ok(Self {
            model,
            form,
            z: vec![C64::default(); k],
            eta0: 0.0,
            tau: 0.0,
            dt_secs,
            coeffs: Recent::new(STEP_LENGTHS),
            time_secs: 0.0,
            z_start: vec![C64::default(); k],
            eta0_start: 0.0,
            z_peek: vec![C64::default(); k],
            eta0_peek: 0.0,
            peek_coeffs: Recent::new(PEEK_OFFSETS),
            peeked_at: f64::NAN,
            hub_angle,
            hub_rate,
            energy,
            x: vec![0.0; m],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        })
    }

    /// Advances one step of the fixed length with the hub torque held (N m).
    pub fn step(&mut self, hub_torque_nm: f64) {
        self.step_dt(hub_torque_nm, self.dt_secs, false);
    }

    /// Advances `dt_secs` with the hub torque held (N m); with `keep_start`, the state at the start
    /// is kept for [`LumpedSim::peek`].
    pub fn step_dt(&mut self, hub_torque_nm: f64, dt_secs: f64, keep_start: bool) {
        if keep_start {
            self.z_start.copy_from_slice(&self.z);
            self.eta0_start = self.eta0;
        }
        let c = self.coeffs.get(&self.form, dt_secs);
        self.eta0 += advance(&self.form, c, &mut self.z, hub_torque_nm);
        self.peeked_at = f64::NAN;
        self.tau = hub_torque_nm;
        self.time_secs += dt_secs;
    }

    /// Sets the state to `q`, `q'` (any held torque is forgotten).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        let f = &self.form;
        let (n, nf) = (f.n, f.n - 1);
        let mq = &self.model.mass * DVector::from_column_slice(q);
        let mqd = &self.model.mass * DVector::from_column_slice(qd);
        let eta: Vec<f64> = (0..n).map(|j| f.phi.column(j).dot(&mq)).collect();
        let etad: Vec<f64> = (0..n).map(|j| f.phi.column(j).dot(&mqd)).collect();
        let mut x = vec![0.0; nf + n];
        for i in 0..nf {
            x[i] = f.omega[i] * eta[i + 1];
        }
        x[nf..].copy_from_slice(&etad);
        for (zk, row) in self.z.iter_mut().zip(&f.rows) {
            *zk = row.iter().map(|&(r, w)| w * x[r]).sum();
        }
        self.eta0 = eta[0];
        self.tau = 0.0;
        self.peeked_at = f64::NAN;
    }

    /// The exact state `offset_secs` into the last step (taken with `keep_start`), for the
    /// `peeked_*` reads.
    pub fn peek(&mut self, offset_secs: f64) {
        if offset_secs == self.peeked_at {
            return;
        }
        let c = self.peek_coeffs.get(&self.form, offset_secs);
        self.z_peek.copy_from_slice(&self.z_start);
        self.eta0_peek = self.eta0_start + advance(&self.form, c, &mut self.z_peek, self.tau);
        self.peeked_at = offset_secs;
    }

    /// The value of an output row now.
    pub fn output(&self, row: &OutputRow) -> f64 {
        row.value(&self.z, self.eta0, self.tau)
    }

    /// The values of several output rows now, in one pass over the modes.
    pub fn outputs<const R: usize>(&self, rows: [&OutputRow; R]) -> [f64; R] {
        let mut out = [0.0; R];
        for (k, z) in self.z.iter().enumerate() {
            for (o, r) in out.iter_mut().zip(&rows) {
                let c = r.coef[k];
                *o += c.re * z.re - c.im * z.im;
            }
        }
        for (o, r) in out.iter_mut().zip(&rows) {
            *o += r.eta0 * self.eta0 + r.tau * self.tau;
        }
        out
    }

    /// The value of an output row at the peeked time.
    pub fn peeked_output(&self, row: &OutputRow) -> f64 {
        row.value(&self.z_peek, self.eta0_peek, self.tau)
    }

    /// The row of `coef . q`, `coef . q'` or `coef . q''` over this simulator's modes.
    pub fn output_row(&self, coef: &[f64], order: Order) -> OutputRow {
        self.form.row(coef, order)
    }

    /// The rows of the hub angle and rate.
    pub fn hub_rows(&self) -> (&OutputRow, &OutputRow) {
        (&self.hub_angle, &self.hub_rate)
    }

    /// Energy in the first flexible undamped mode and in all the others (J):
    /// `(eta'^2 + omega^2 eta^2) / 2` each, on the mode shapes of [`LumpedModel::modes`].
    pub fn modal_energies_j(&self) -> (f64, f64) {
        let re = |terms: &[(usize, C64)]| terms.iter().map(|&(k, r)| (r * self.z[k]).re).sum::<f64>();
        let mut e = (0.0, 0.0);
        for (i, [a, b]) in self.energy.iter().enumerate() {
            let (x, v) = (re(a), re(b));
            let ei = 0.5 * (x * x + v * v);
            if i == 0 {
                e.0 = ei;
            } else {
                e.1 += ei;
            }
        }
        e
    }

    /// Hub angle (rad).
    pub fn hub_angle_rad(&self) -> f64 {
        self.output(&self.hub_angle)
    }

    /// Hub angle at the peeked time (rad).
    pub fn peeked_hub_angle_rad(&self) -> f64 {
        self.peeked_output(&self.hub_angle)
    }

    /// Hub rate (rad/s).
    pub fn hub_rate_radps(&self) -> f64 {
        self.output(&self.hub_rate)
    }

    /// The full state `(q, q', q'')` now, `q''` the instantaneous acceleration under the held
    /// torque; reconstructed from the modes (O(N^2)).
    pub fn state(&mut self) -> (&[f64], &[f64], &[f64]) {
        let z = std::mem::take(&mut self.z);
        self.reconstruct(&z, self.eta0);
        self.z = z;
        (&self.q, &self.qd, &self.qdd)
    }

    /// The full state at the peeked time.
    pub fn peeked_state(&mut self) -> (&[f64], &[f64], &[f64]) {
        let z = std::mem::take(&mut self.z_peek);
        self.reconstruct(&z, self.eta0_peek);
        self.z_peek = z;
        (&self.q, &self.qd, &self.qdd)
    }

    fn reconstruct(&mut self, z: &[C64], eta0: f64) {
        let f = &self.form;
        let (n, nf) = (f.n, f.n - 1);
        self.x.iter_mut().for_each(|v| *v = 0.0);
        for ((col, w), zk) in f.cols.iter().zip(&f.weight).zip(z) {
            for &(r, v) in col {
                self.x[r] += w * (v * zk).re;
            }
        }
        let x = &self.x;
        // eta, eta', and eta'' = -Omega^2 eta - C eta' + Phi^T b tau; then q = Phi eta, ...
        let eta = |j: usize| {
            if j == 0 {
                eta0
            } else if f.omega[j - 1] > 0.0 {
                x[j - 1] / f.omega[j - 1]
            } else {
                0.0
            }
        };
        let etad = |j: usize| x[nf + j];
        let etadd = |j: usize| {
            let spring = if j > 0 { f.omega[j - 1] * x[j - 1] } else { 0.0 };
            f.phi[(0, j)] * self.tau - spring - (0..n).map(|c| f.c[(j, c)] * etad(c)).sum::<f64>()
        };
        let (e, ed, edd): (Vec<f64>, Vec<f64>, Vec<f64>) =
            ((0..n).map(eta).collect(), (0..n).map(etad).collect(), (0..n).map(etadd).collect());
        for i in 0..n {
            self.q[i] = (0..n).map(|j| f.phi[(i, j)] * e[j]).sum();
            self.qd[i] = (0..n).map(|j| f.phi[(i, j)] * ed[j]).sum();
            self.qdd[i] = (0..n).map(|j| f.phi[(i, j)] * edd[j]).sum();
        }
    }

    /// Generalised coordinates (reconstructed).
    pub fn q(&mut self) -> Vec<f64> {
        self.state().0.to_vec()
    }

    /// Generalised velocities (reconstructed).
    pub fn qd(&mut self) -> Vec<f64> {
        self.state().1.to_vec()
    }

    /// Simulation time (s).
    pub fn time_secs(&self) -> f64 {
        self.time_secs
    }

    /// The model being simulated.
    pub fn model(&self) -> &LumpedModel {
        &self.model
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::beam::{BeamSpec, Damping, Layout};
    use crate::plant::lumped::{StiffnessRule, TwoDof};
    use crate::plant::model::BeamProperties;

    fn state_of(sim: &mut LumpedSim) -> Vec<f64> {
        let (q, qd, _) = sim.state();
        q.iter().chain(qd).copied().collect()
    }

    #[test]
    fn zoh_conserves_the_angular_momentum_balance() {
        // The springs are internal, so the angular momentum about the hub axis, (M q')_0, grows
        // exactly as tau t under a held torque: 0.01 N m for 0.5 s gives 5e-3 N m s.
        let t = TwoDof::from_beam(&BeamProperties::default_device(), StiffnessRule::EiOverL);
        let mut sim = LumpedSim::new(t.lumped(), 1e-3).unwrap();
        for _ in 0..500 {
            sim.step(0.01);
        }
        let qd = sim.qd();
        let h = sim.model().mass[(0, 0)] * qd[0] + sim.model().mass[(0, 1)] * qd[1];
        assert!((h - 0.01 * 0.5).abs() < 1e-12, "{h}");
    }

    #[test]
    fn steps_of_any_length_compose_exactly() {
        // Phi(h1 + h2) = Phi(h2) Phi(h1) for a held torque: 1 ms in one step, in 0.3 + 0.7 ms, and
        // in ten 0.1 ms steps land on the same state to rounding.
        let model = TwoDof::from_beam(&BeamProperties::default_device(), StiffnessRule::FreeFirstMode).lumped();
        let mut one = LumpedSim::new(model.clone(), 1e-3).unwrap();
        let mut two = LumpedSim::new(model.clone(), 1e-3).unwrap();
        let mut ten = LumpedSim::new(model, 1e-4).unwrap();
        for _ in 0..200 {
            one.step(0.02);
            two.step_dt(0.02, 3e-4, false);
            two.step_dt(0.02, 7e-4, false);
            for _ in 0..10 {
                ten.step(0.02);
            }
        }
        let a = state_of(&mut one);
        for b in [state_of(&mut two), state_of(&mut ten)] {
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-10 * (1.0 + x.abs()), "{x} vs {y}");
            }
        }
        assert!((one.time_secs() - 0.2).abs() < 1e-12 && (ten.time_secs() - 0.2).abs() < 1e-9);
    }

    /// Modal steps against one matrix exponential of the augmented system per step, over 300 steps
    /// of distinct lengths (0.01-0.6 ms, as between unaligned sensor and loop events).
    fn against_the_exponential(model: &LumpedModel) -> (f64, f64) {
        let mut sim = LumpedSim::new(model.clone(), 5e-4).unwrap();
        // x: one exact step each; y: the exponential's own consistency, each step as two halves.
        let mut x = DVector::<f64>::zeros(2 * model.dofs());
        let mut y = x.clone();
        let (mut worst, mut base) = (0.0f64, 0.0f64);
        for k in 0..300 {
            let h = 1e-5 + 5.9e-4 * ((k as f64 * 0.618034) % 1.0);
            let tau = 0.02 * (k as f64 * 0.1).sin();
            sim.step_dt(tau, h, false);
            let d = model.discretize(h);
            x = &d.phi * &x + &d.gamma * tau;
            let hh = model.discretize(h / 2.0);
            y = &hh.phi * &y + &hh.gamma * tau;
            y = &hh.phi * &y + &hh.gamma * tau;
            let got = state_of(&mut sim);
            let scale = x.amax();
            worst = worst.max(got.iter().zip(x.iter()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale);
            base = base.max((&y - &x).amax() / scale);
        }
        (worst, base)
    }

    #[test]
    fn modal_steps_equal_the_matrix_exponential() {
        // The modal solution is exact, so it agrees with the matrix exponential to within the
        // exponential's own consistency (each step as two exact halves instead of one, measured
        // here): on the N = 8 default device with 1% stiffness-proportional damping (its top mode
        // near 1.4 kHz makes ||A|| large), and on a chain whose damping is not proportional (the
        // root-2EI layout, the same damper on every joint, a damped hub), where the modes couple.
        let proportional = LumpedModel::from_model(&BeamSpec::default_device(8).build().unwrap());
        let mut spec = BeamSpec::default_device(8);
        spec.layout = Layout::RootDouble;
        spec.damping = Damping::PerJoint(2e-3);
        let mut coupled = LumpedModel::from_model(&spec.build().unwrap());
        coupled.damping[0] = 5e-3;
        for (name, m) in [("proportional", proportional), ("coupled", coupled)] {
            let (worst, base) = against_the_exponential(&m);
            assert!(base > 0.0 && base < 1e-10, "{name}: halves vs one step: {base:e}");
            assert!(worst < 3.0 * base.max(1e-12), "{name}: modal vs one exponential: {worst:e} (halves: {base:e})");
        }
    }

    #[test]
    fn rows_read_what_the_state_says() {
        // Output rows and the reconstructed state agree, the acceleration row is the instantaneous
        // M^-1 (b tau - D q' - K q), and a peek inside a step equals stepping there.
        let model = LumpedModel::from_model(&BeamSpec::default_device(6).build().unwrap());
        let mut sim = LumpedSim::new(model.clone(), 4e-4).unwrap();
        let mut other = sim.clone();
        for k in 0..40 {
            sim.step_dt(0.05 * (k as f64 * 0.3).cos(), 4e-4, k == 39);
        }
        let coef: Vec<f64> = (0..model.dofs()).map(|i| 0.1 * i as f64 - 0.2).collect();
        let rows = [Order::Position, Order::Rate, Order::Acceleration].map(|o| sim.output_row(&coef, o));
        let vals = rows.iter().map(|r| sim.output(r)).collect::<Vec<_>>();
        assert_eq!(sim.outputs([&rows[0], &rows[1], &rows[2]]).to_vec(), vals);
        let tau = 0.05 * (39.0f64 * 0.3).cos();
        let (q, qd, qdd) = sim.state();
        let dot = |v: &[f64]| coef.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        let mut f = DVector::from_iterator(
            q.len(),
            (0..q.len()).map(|i| -model.stiffness[i] * q[i] - model.damping[i] * qd[i]),
        );
        f[0] += tau;
        let want_qdd = model.mass.clone().try_inverse().unwrap() * f;
        for (got, want) in vals.iter().zip([dot(q), dot(qd), dot(qdd)]) {
            assert!((got - want).abs() < 1e-9 * (1.0 + want.abs()), "{got} vs {want}");
        }
        for (a, b) in qdd.iter().zip(want_qdd.iter()) {
            assert!((a - b).abs() < 1e-7 * (1.0 + b.abs()), "{a} vs {b}");
        }
        // Peek 0.15 ms into the last step; the twin steps 39 steps, then 0.15 ms.
        sim.peek(1.5e-4);
        let peeked = sim.peeked_output(&rows[0]);
        for k in 0..39 {
            other.step_dt(0.05 * (k as f64 * 0.3).cos(), 4e-4, false);
        }
        other.step_dt(tau, 1.5e-4, false);
        let stepped = other.output(&rows[0]);
        assert!((peeked - stepped).abs() < 1e-12 * (1.0 + stepped.abs()), "{peeked} vs {stepped}");
        assert!((sim.peeked_hub_angle_rad() - other.hub_angle_rad()).abs() < 1e-12);
    }
}
