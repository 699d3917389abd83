//! The modal stepper: the lumped model advanced in its modal coordinates under a torque held over
//! each step, exactly, for steps of any length.

use nalgebra::DVector;

use super::form::{EnergyRows, ModalForm, Order, OutputRow};
use super::numerics::{exp_and_expm1, phi12, ModalError, C64};
use crate::plant::lumped::LumpedModel;

/// Whether a step keeps the state at its start, so that a read inside it can be made afterwards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStart {
    /// Keep it: a sensor sample falls inside this step.
    Keep,
    /// Forget it.
    Forget,
}

/// Per-mode coefficients of a step of length `h`.
#[derive(Clone, Debug, Default)]
struct StepCoeffs {
    h: f64,
    /// `e^{lambda h}`.
    e: Vec<C64>,
    /// `beta h phi_1(lambda h)`.
    g: Vec<C64>,
    /// The rigid position's increment over the step, `Re(rf . z) + rp u` from the step's start:
    /// per mode `r h phi_1(lambda h)` (`r` its weight in the rigid rate, zero for a mode that does
    /// not carry it), the integral of its share of the rate over the step, and `Re(sum r beta h^2
    /// phi_2(lambda h))`, that of the forced response.
    rf: Vec<C64>,
    rp: f64,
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
        self.rf.clear();
        self.rf.resize(k, C64::default());
        self.rp = 0.0;
        for &(i, r) in &form.rigid_rate {
            let x = form.lambda[i] * h;
            let (_, em1) = exp_and_expm1(x);
            let (p1, p2) = phi12(x, em1);
            self.rf[i] = r * p1 * h;
            self.rp += (r * form.beta[i] * p2 * h * h).re;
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
    /// The slot found last.
    last: usize,
    capacity: usize,
}

/// Step lengths whose coefficients are kept: steps between control samples come in one or two
/// lengths; sensor updates fall at a few dozen offsets into a step when the sensor and loop rates
/// are incommensurate (460 Hz against 1 kHz: 23).
const STEP_LENGTHS: usize = 4;
const PEEK_OFFSETS: usize = 32;

impl Recent {
    fn new(capacity: usize) -> Self {
        Self { slots: Vec::with_capacity(capacity), next: 0, last: 0, capacity }
    }

    fn get(&mut self, form: &ModalForm, h: f64) -> &StepCoeffs {
        // The length used last first: a regular clock's steps come in runs of one length.
        if self.slots.get(self.last).is_some_and(|c| c.h == h) {
            return &self.slots[self.last];
        }
        if let Some(i) = self.slots.iter().position(|c| c.h == h) {
            self.last = i;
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
        self.last = i;
        &self.slots[i]
    }
}

/// One step of the modal state under a held torque `u`; returns the rigid position's increment.
fn advance(c: &StepCoeffs, z: &mut [C64], u: f64) -> f64 {
    // The rigid position integrates its rate over the step, from the step's start: read each mode
    // before it moves.
    let (mut re, mut im) = (0.0, 0.0);
    for (((zk, e), g), rf) in z.iter_mut().zip(&c.e).zip(&c.g).zip(&c.rf) {
        re += rf.re * zk.re;
        im += rf.im * zk.im;
        *zk = C64::new(e.re * zk.re - e.im * zk.im + g.re * u, e.re * zk.im + e.im * zk.re + g.im * u);
    }
    (re - im) + c.rp * u
}

/// The values of output rows at modal state `z`, `eta0` under held torque `tau` (row by row: the
/// modes stay in cache, and a row's pass has no bounds to check).
fn outputs_at<const R: usize>(z: &[C64], eta0: f64, tau: f64, rows: [&OutputRow; R]) -> [f64; R] {
    rows.map(|r| r.value(z, eta0, tau))
}

/// The lumped model as a simulation backend: exact for piecewise-constant torque, over a fixed step
/// or steps of any length.
#[derive(Clone, Debug)]
pub struct ModalStepper {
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
    energy_scratch: Vec<f64>,
    /// `x` of the reconstructed state.
    x: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// `q`, `q'`, `q''` above hold the current state (not a peek, not an older step's).
    reconstructed: bool,
}

impl ModalStepper {
    /// Starts at rest at `q = 0`, with `dt_secs` the step of [`ModalStepper::step`].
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
            energy_scratch: Vec::new(),
            x: vec![0.0; m],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            reconstructed: false,
        })
    }

    /// Advances one step of the fixed length with the hub torque held (N m).
    pub fn step(&mut self, hub_torque_nm: f64) {
        self.step_dt(hub_torque_nm, self.dt_secs, StepStart::Forget);
    }

    /// Advances `dt_secs` with the hub torque held (N m), keeping the state at the start for
    /// [`ModalStepper::peek`] if asked.
    pub fn step_dt(&mut self, hub_torque_nm: f64, dt_secs: f64, start: StepStart) {
        if start == StepStart::Keep {
            self.z_start.copy_from_slice(&self.z);
            self.eta0_start = self.eta0;
        }
        let c = self.coeffs.get(&self.form, dt_secs);
        self.eta0 += advance(c, &mut self.z, hub_torque_nm);
        self.peeked_at = f64::NAN;
        self.reconstructed = false;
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
        self.reconstructed = false;
    }

    /// The exact state `offset_secs` into the last step (taken with [`StepStart::Keep`]), for the
    /// `peeked_*` reads.
    pub fn peek(&mut self, offset_secs: f64) {
        if offset_secs == self.peeked_at {
            return;
        }
        let c = self.peek_coeffs.get(&self.form, offset_secs);
        self.z_peek.copy_from_slice(&self.z_start);
        self.eta0_peek = self.eta0_start + advance(c, &mut self.z_peek, self.tau);
        self.peeked_at = offset_secs;
    }

    /// The value of an output row now.
    pub fn output(&self, row: &OutputRow) -> f64 {
        row.value(&self.z, self.eta0, self.tau)
    }

    /// The values of several output rows now.
    pub fn outputs<const R: usize>(&self, rows: [&OutputRow; R]) -> [f64; R] {
        outputs_at(&self.z, self.eta0, self.tau, rows)
    }

    /// The values of several output rows at the peeked time.
    pub fn peeked_outputs<const R: usize>(&self, rows: [&OutputRow; R]) -> [f64; R] {
        outputs_at(&self.z_peek, self.eta0_peek, self.tau, rows)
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
    pub fn modal_energies_j(&mut self) -> (f64, f64) {
        self.energy.energies_j(&self.z, &mut self.energy_scratch)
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
        if !self.reconstructed {
            let z = std::mem::take(&mut self.z);
            self.reconstruct(&z, self.eta0);
            self.z = z;
            self.reconstructed = true;
        }
        (&self.q, &self.qd, &self.qdd)
    }

    /// The full state at the peeked time.
    pub fn peeked_state(&mut self) -> (&[f64], &[f64], &[f64]) {
        let z = std::mem::take(&mut self.z_peek);
        self.reconstruct(&z, self.eta0_peek);
        self.z_peek = z;
        self.reconstructed = false;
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

    fn state_of(sim: &mut ModalStepper) -> Vec<f64> {
        let (q, qd, _) = sim.state();
        q.iter().chain(qd).copied().collect()
    }

    #[test]
    fn zoh_conserves_the_angular_momentum_balance() {
        // The springs are internal, so the angular momentum about the hub axis, (M q')_0, grows
        // exactly as tau t under a held torque: 0.01 N m for 0.5 s gives 5e-3 N m s.
        let t = TwoDof::from_beam(&BeamProperties::default_device(), StiffnessRule::EiOverL);
        let mut sim = ModalStepper::new(t.lumped(), 1e-3).unwrap();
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
        let mut one = ModalStepper::new(model.clone(), 1e-3).unwrap();
        let mut two = ModalStepper::new(model.clone(), 1e-3).unwrap();
        let mut ten = ModalStepper::new(model, 1e-4).unwrap();
        for _ in 0..200 {
            one.step(0.02);
            two.step_dt(0.02, 3e-4, StepStart::Forget);
            two.step_dt(0.02, 7e-4, StepStart::Forget);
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
        let mut sim = ModalStepper::new(model.clone(), 5e-4).unwrap();
        // x: one exact step each; y: the exponential's own consistency, each step as two halves.
        let mut x = DVector::<f64>::zeros(2 * model.dofs());
        let mut y = x.clone();
        let (mut worst, mut base) = (0.0f64, 0.0f64);
        for k in 0..300 {
            let h = 1e-5 + 5.9e-4 * ((k as f64 * 0.618034) % 1.0);
            let tau = 0.02 * (k as f64 * 0.1).sin();
            sim.step_dt(tau, h, StepStart::Forget);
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
        let mut sim = ModalStepper::new(model.clone(), 4e-4).unwrap();
        let mut other = sim.clone();
        for k in 0..40 {
            sim.step_dt(0.05 * (k as f64 * 0.3).cos(), 4e-4, if k == 39 { StepStart::Keep } else { StepStart::Forget });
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
            other.step_dt(0.05 * (k as f64 * 0.3).cos(), 4e-4, StepStart::Forget);
        }
        other.step_dt(tau, 1.5e-4, StepStart::Forget);
        let stepped = other.output(&rows[0]);
        assert!((peeked - stepped).abs() < 1e-12 * (1.0 + stepped.abs()), "{peeked} vs {stepped}");
        assert!((sim.peeked_hub_angle_rad() - other.hub_angle_rad()).abs() < 1e-12);
    }
}
