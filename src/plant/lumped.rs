//! The linearised lumped models: `M q'' + D q' + K q = b tau`, its modes, an exact (zero-order-hold)
//! discretisation used as the fast backend, and the paper's two-DOF model.
//!
//! `q = [theta, phi_1 .. phi_N]`, `b = [1, 0, .., 0]`. `M` is built from the [`LinkModel`] with the
//! general form of physics.md section 1: for every body with mass `m`, centroid `c` and centroidal
//! inertia `I_c`, and every joint `j` inboard of it at `a_j`, `r_j = c - a_j`; then
//! `M_jk += m r_j . r_k + I_c`. This is the kinetic energy of the chain linearised about the straight
//! configuration (exact for small relative angles and slow hub rates: no centrifugal terms).

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};

use super::model::LinkModel;

/// Linear model of the chain about its rest configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct LumpedModel {
    /// Mass matrix, `(1 + N) x (1 + N)` (kg m^2).
    pub mass: DMatrix<f64>,
    /// Diagonal of `K`: 0 for the hub, then the joint springs (N m/rad).
    pub stiffness: DVector<f64>,
    /// Diagonal of `D`: hub bearing, then the joint dampers (N m s/rad).
    pub damping: DVector<f64>,
}

/// Natural modes, lowest first; the hub's rigid-body mode (free hub) is left out.
#[derive(Clone, Debug, PartialEq)]
pub struct Modes {
    /// Undamped natural angular frequencies (rad/s).
    pub omega_radps: Vec<f64>,
    /// Mass-normalised mode shapes as columns over all `1 + N` coordinates (hub row 0 when clamped).
    pub shapes: DMatrix<f64>,
    /// Modal damping ratios `phi^T D phi / (2 omega)` (exact for proportional damping).
    pub damping_ratio: Vec<f64>,
}

impl Modes {
    /// Modal coordinates of a state: `eta = Phi^T M q` (mass-normalised shapes make this exact for a
    /// state built from the modes). `mass` is the model's full mass matrix.
    pub fn project(&self, mass: &DMatrix<f64>, q: &[f64]) -> Vec<f64> {
        let mq = mass * DVector::from_column_slice(q);
        (0..self.shapes.ncols()).map(|c| self.shapes.column(c).dot(&mq)).collect()
    }

    /// Energy in each mode, `(eta'^2 + omega^2 eta^2) / 2` (J).
    pub fn modal_energy_j(&self, mass: &DMatrix<f64>, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let eta = self.project(mass, q);
        let etad = self.project(mass, qd);
        eta.iter().zip(&etad).zip(&self.omega_radps).map(|((e, ed), w)| 0.5 * (ed * ed + w * w * e * e)).collect()
    }

    /// Frequencies in Hz.
    pub fn hz(&self) -> Vec<f64> {
        self.omega_radps.iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect()
    }
}

impl LumpedModel {
    /// Builds the linear model of a chain.
    pub fn from_model(model: &LinkModel) -> Self {
        let n = model.dofs();
        let mut mass = DMatrix::zeros(n, n);
        for (b, body) in model.bodies.iter().enumerate() {
            let c = body.mass.com_m;
            let m = body.mass.mass_kg;
            let izz = body.mass.inertia_kgm2[2][2];
            let r: Vec<[f64; 2]> = (0..=b)
                .map(|j| {
                    let a = model.joint_position_m(j);
                    [c[0] - a[0], c[1] - a[1]]
                })
                .collect();
            for j in 0..=b {
                for k in 0..=b {
                    mass[(j, k)] += m * (r[j][0] * r[k][0] + r[j][1] * r[k][1]) + izz;
                }
            }
        }
        Self {
            mass,
            stiffness: DVector::from_vec(model.stiffness_vector()),
            damping: DVector::from_vec(model.damping_vector()),
        }
    }

    /// Number of coordinates.
    pub fn dofs(&self) -> usize {
        self.stiffness.len()
    }

    /// Natural modes with the hub free (`clamped = false`) or held (`clamped = true`).
    pub fn modes(&self, clamped: bool) -> Modes {
        let n = self.dofs();
        let first = usize::from(clamped);
        let m = self.mass.view((first, first), (n - first, n - first)).into_owned();
        let k = DMatrix::from_diagonal(&self.stiffness.rows(first, n - first).into_owned());
        // M = L L^T; L^-1 K L^-T is symmetric with the same eigenvalues as M^-1 K.
        let chol = m.clone().cholesky().expect("the lumped mass matrix is positive definite");
        let l = chol.l();
        let linv = l.clone().try_inverse().expect("Cholesky factor is invertible");
        let a = &linv * &k * linv.transpose();
        let a = 0.5 * (&a + a.transpose());
        let eig = a.symmetric_eigen();
        let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        // The free hub has one rigid-body mode (K has one zero on its diagonal).
        let skip = usize::from(!clamped);
        let keep: Vec<usize> = order.into_iter().skip(skip).collect();
        let mut shapes = DMatrix::zeros(n, keep.len());
        let mut omega = Vec::with_capacity(keep.len());
        let mut zeta = Vec::with_capacity(keep.len());
        for (col, &i) in keep.iter().enumerate() {
            let v = linv.transpose() * eig.eigenvectors.column(i);
            let w = eig.eigenvalues[i].max(0.0).sqrt();
            for r in 0..v.len() {
                shapes[(r + first, col)] = v[r];
            }
            let full = shapes.column(col);
            let d: f64 = (0..n).map(|r| self.damping[r] * full[r] * full[r]).sum();
            omega.push(w);
            zeta.push(if w > 0.0 { d / (2.0 * w) } else { 0.0 });
        }
        Modes { omega_radps: omega, shapes, damping_ratio: zeta }
    }

    /// Kinetic energy `q'^T M q' / 2` (J).
    pub fn kinetic_energy_j(&self, qd: &[f64]) -> f64 {
        let v = DVector::from_column_slice(qd);
        0.5 * (v.transpose() * &self.mass * &v)[(0, 0)]
    }

    /// Spring energy `sum k q^2 / 2` (J).
    pub fn spring_energy_j(&self, q: &[f64]) -> f64 {
        q.iter().zip(self.stiffness.iter()).map(|(q, k)| 0.5 * k * q * q).sum()
    }

    /// The continuous system with the held torque as a state: `z = [q, q', tau]`, `z' = A z` with
    /// `A = [[0, I, 0], [-M^-1 K, -M^-1 D, M^-1 b], [0, 0, 0]]`; and `M^-1`.
    fn augmented(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.dofs();
        let minv = self.mass.clone().try_inverse().expect("the lumped mass matrix is invertible");
        let mut aug = DMatrix::zeros(2 * n + 1, 2 * n + 1);
        for i in 0..n {
            aug[(i, n + i)] = 1.0;
        }
        for r in 0..n {
            for c in 0..n {
                aug[(n + r, c)] = -minv[(r, c)] * self.stiffness[c];
                aug[(n + r, n + c)] = -minv[(r, c)] * self.damping[c];
            }
            aug[(n + r, 2 * n)] = minv[(r, 0)];
        }
        (aug, minv)
    }

    /// The exact zero-order-hold discretisation at step `dt_secs`: `x[k+1] = Phi x[k] + Gamma tau[k]`
    /// with `x = [q, q']`, computed from one matrix exponential of the augmented system.
    pub fn discretize(&self, dt_secs: f64) -> Discrete {
        Discrete::from_exp(&(self.augmented().0 * dt_secs).exp())
    }
}

/// A discretised lumped model.
#[derive(Clone, Debug, PartialEq)]
pub struct Discrete {
    /// State transition over one step.
    pub phi: DMatrix<f64>,
    /// Input (hub torque, held over the step) to state.
    pub gamma: DVector<f64>,
}

impl Discrete {
    /// From `exp(A h)` of the augmented system.
    fn from_exp(e: &DMatrix<f64>) -> Self {
        let m = e.nrows() - 1;
        Discrete { phi: e.view((0, 0), (m, m)).into_owned(), gamma: e.view((0, m), (m, 1)).column(0).into_owned() }
    }

    /// `x <- Phi x + Gamma tau`, through `scratch`.
    fn apply(&self, x: &mut DVector<f64>, scratch: &mut DVector<f64>, tau: f64) {
        scratch.gemv(1.0, &self.phi, x, 0.0);
        scratch.axpy(tau, &self.gamma, 1.0);
        std::mem::swap(x, scratch);
    }
}

/// The lumped model as a simulation backend: exact for piecewise-constant torque, over a fixed step
/// or over steps of any length.
///
/// The first [`DIRECT_STEP_LENGTHS`] step lengths it meets are discretised by one matrix exponential
/// each and kept (a run with a regular loop meets only a few: the physics step and the remainders
/// before sensor and control events). Beyond them (a loop and sensors at incommensurate rates, or
/// jitter, give thousands) a step `h = m g + r` is composed exactly from kept transitions over
/// `2^k g` for the bits of `m`, and the remainder `r < g` by the Taylor series of the augmented
/// system, summed to below rounding: `g` is a power of two with `||A|| g <= 1/4`, so the series
/// converges by a factor of 4 or more per term.
#[derive(Clone, Debug)]
pub struct LumpedSim {
    model: LumpedModel,
    aug: DMatrix<f64>,
    minv: DMatrix<f64>,
    dt_secs: f64,
    discrete: HashMap<u64, Discrete>,
    grid_secs: f64,
    powers: Vec<Discrete>,
    x: DVector<f64>,
    next: DVector<f64>,
    z: DVector<f64>,
    term: DVector<f64>,
    term_next: DVector<f64>,
    before: DVector<f64>,
    qdd_mean: Vec<f64>,
    time_secs: f64,
}

/// Step lengths discretised directly (one matrix exponential each) before steps are composed.
pub const DIRECT_STEP_LENGTHS: usize = 64;

impl LumpedSim {
    /// Starts at rest at `q = 0`, with `dt_secs` the step of [`LumpedSim::step`].
    pub fn new(model: LumpedModel, dt_secs: f64) -> Self {
        let (aug, minv) = model.augmented();
        let d = Discrete::from_exp(&(&aug * dt_secs).exp());
        let n = model.dofs();
        // The largest power of two g with ||A||_1 g <= 1/4.
        let norm = (0..aug.ncols()).map(|c| aug.column(c).iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
        let grid_secs = if norm > 0.0 { 2f64.powi((0.25 / norm).log2().floor() as i32) } else { 1.0 };
        Self {
            model,
            aug,
            minv,
            dt_secs,
            discrete: HashMap::from([(dt_secs.to_bits(), d)]),
            grid_secs,
            powers: Vec::new(),
            x: DVector::zeros(2 * n),
            next: DVector::zeros(2 * n),
            z: DVector::zeros(2 * n + 1),
            term: DVector::zeros(2 * n + 1),
            term_next: DVector::zeros(2 * n + 1),
            before: DVector::zeros(2 * n),
            qdd_mean: vec![0.0; n],
            time_secs: 0.0,
        }
    }

    /// Advances one step of the fixed length with the hub torque held (N m).
    pub fn step(&mut self, hub_torque_nm: f64) {
        self.step_dt(hub_torque_nm, self.dt_secs);
    }

    /// Advances `dt_secs` with the hub torque held (N m).
    pub fn step_dt(&mut self, hub_torque_nm: f64, dt_secs: f64) {
        let n = self.model.dofs();
        self.before.copy_from(&self.x);
        let key = dt_secs.to_bits();
        if let Some(d) = self.discrete.get(&key) {
            d.apply(&mut self.x, &mut self.next, hub_torque_nm);
        } else if self.discrete.len() < DIRECT_STEP_LENGTHS {
            let d = self.exact_step(dt_secs);
            d.apply(&mut self.x, &mut self.next, hub_torque_nm);
            self.discrete.insert(key, d);
        } else {
            self.compose(hub_torque_nm, dt_secs);
        }
        for i in 0..n {
            self.qdd_mean[i] = (self.x[n + i] - self.before[n + i]) / dt_secs;
        }
        self.time_secs += dt_secs;
    }

    /// The transition over `h` from one matrix exponential.
    fn exact_step(&self, h: f64) -> Discrete {
        Discrete::from_exp(&(&self.aug * h).exp())
    }

    /// `h = m g + r`: the kept transitions over `2^k g` for the bits of `m`, then the series for `r`.
    fn compose(&mut self, tau: f64, h: f64) {
        let g = self.grid_secs;
        // Exact: g is a power of two, and m g <= h < (m + 1) g.
        let m = (h / g).floor();
        let r = h - m * g;
        let mut bits = m as u64;
        let mut k = 0;
        while bits > 0 {
            if bits & 1 == 1 {
                while self.powers.len() <= k {
                    let d = self.exact_step(g * 2f64.powi(self.powers.len() as i32));
                    self.powers.push(d);
                }
                self.powers[k].apply(&mut self.x, &mut self.next, tau);
            }
            bits >>= 1;
            k += 1;
        }
        if r > 0.0 {
            // z(r) = sum_j (A r)^j / j! z(0), z = [x, tau]; |terms| fall by 4x or more.
            let m2 = 2 * self.model.dofs();
            self.z.rows_mut(0, m2).copy_from(&self.x);
            self.z[m2] = tau;
            self.term.copy_from(&self.z);
            for j in 1..=40 {
                self.term_next.gemv(r / j as f64, &self.aug, &self.term, 0.0);
                std::mem::swap(&mut self.term, &mut self.term_next);
                self.z += &self.term;
                if self.term.amax() <= f64::EPSILON * 1e-3 * self.z.amax() {
                    break;
                }
            }
            self.x.copy_from(&self.z.rows(0, m2));
        }
    }

    /// Generalised coordinates.
    pub fn q(&self) -> &[f64] {
        &self.x.as_slice()[..self.model.dofs()]
    }

    /// Generalised velocities.
    pub fn qd(&self) -> &[f64] {
        &self.x.as_slice()[self.model.dofs()..]
    }

    /// Generalised accelerations now, under hub torque `tau`: `M^-1 (b tau - D q' - K q)`.
    pub fn qdd(&self, hub_torque_nm: f64) -> Vec<f64> {
        let n = self.model.dofs();
        let mut f = DVector::zeros(n);
        f[0] = hub_torque_nm;
        for i in 0..n {
            f[i] -= self.model.damping[i] * self.x[n + i] + self.model.stiffness[i] * self.x[i];
        }
        (&self.minv * f).iter().copied().collect()
    }

    /// Mean generalised accelerations over the last step (velocity change over its length), as
    /// the rapier chain reports them.
    pub fn qdd_mean(&self) -> &[f64] {
        &self.qdd_mean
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

/// How the paper's two-DOF model picks its equivalent stiffness (physics.md section 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StiffnessRule {
    /// `k = EI/L` (first mode about -50%).
    EiOverL,
    /// `k = 3 EI/L`, the static tip stiffness (-10..-15%).
    ThreeEiOverL,
    /// `k = 4.1208 EI/L`, the clamped first mode.
    ClampedFirstMode,
    /// `k` such that the two-DOF free-hub frequency equals the beam's first free-hub mode.
    FreeFirstMode,
}

/// The paper's reduced model: hub angle and one elastic coordinate, spring at the root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoDof {
    /// Hub inertia `J_h` (kg m^2).
    pub hub_inertia_kgm2: f64,
    /// Link inertia about the hub `J_l` (kg m^2).
    pub link_inertia_kgm2: f64,
    /// Equivalent torsional stiffness (N m/rad).
    pub stiffness_nm_per_rad: f64,
    /// Elastic damping (N m s/rad).
    pub damping_nms_per_rad: f64,
    /// Hub bearing damping (N m s/rad).
    pub hub_damping_nms_per_rad: f64,
}

impl TwoDof {
    /// From beam properties with a stiffness rule; no damping.
    pub fn from_beam(props: &super::model::BeamProperties, rule: StiffnessRule) -> Self {
        let jh = props.hub_inertia_kgm2;
        let jl = props.link_inertia_about_hub_kgm2();
        let ei_l = props.ei_nm2() / props.length_m;
        let k = match rule {
            StiffnessRule::EiOverL => ei_l,
            StiffnessRule::ThreeEiOverL => 3.0 * ei_l,
            StiffnessRule::ClampedFirstMode => 4.1208 * ei_l,
            StiffnessRule::FreeFirstMode => {
                let f = super::continuum::EulerBernoulli { props: *props }
                    .frequencies_hz(1, super::continuum::HubCondition::Free)[0];
                let w = 2.0 * std::f64::consts::PI * f;
                w * w * jh * jl / (jh + jl)
            }
        };
        Self {
            hub_inertia_kgm2: jh,
            link_inertia_kgm2: jl,
            stiffness_nm_per_rad: k,
            damping_nms_per_rad: 0.0,
            hub_damping_nms_per_rad: 0.0,
        }
    }

    /// Closed-form flexible frequency `sqrt(k (J_h + J_l) / (J_h J_l))` (rad/s).
    pub fn omega_radps(&self) -> f64 {
        let (jh, jl) = (self.hub_inertia_kgm2, self.link_inertia_kgm2);
        (self.stiffness_nm_per_rad * (jh + jl) / (jh * jl)).sqrt()
    }

    /// Frequency of the transfer-function zero `sqrt(k / J_l)` (rad/s): the clamped-hub mode.
    pub fn zero_radps(&self) -> f64 {
        (self.stiffness_nm_per_rad / self.link_inertia_kgm2).sqrt()
    }

    /// As a lumped model: `M = [[J_h + J_l, J_l], [J_l, J_l]]`, `K = diag(0, k)`.
    pub fn lumped(&self) -> LumpedModel {
        let (jh, jl) = (self.hub_inertia_kgm2, self.link_inertia_kgm2);
        LumpedModel {
            mass: DMatrix::from_row_slice(2, 2, &[jh + jl, jl, jl, jl]),
            stiffness: DVector::from_vec(vec![0.0, self.stiffness_nm_per_rad]),
            damping: DVector::from_vec(vec![self.hub_damping_nms_per_rad, self.damping_nms_per_rad]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::beam::{BeamSpec, Layout};

    /// The naive layout's `M` in units of `m d^2`, hub inertia removed.
    fn naive_a(l: usize) -> DMatrix<f64> {
        let mut spec = BeamSpec::default_device(l);
        spec.layout = Layout::Naive;
        let model = spec.build().unwrap();
        let lm = LumpedModel::from_model(&model);
        let p = model.beam.unwrap();
        let d = p.length_m / l as f64;
        let md2 = p.rho_a_kgpm() * d * d * d;
        let a = lm.mass.view((1, 1), (l, l)).into_owned() / md2;
        // The theta row equals the phi_1 row plus J_h (physics.md section 1).
        let jh = model.bodies[0].mass.inertia_kgm2[2][2];
        assert!((lm.mass[(0, 0)] - lm.mass[(1, 1)] - jh).abs() < 1e-12);
        for c in 1..=l {
            assert!((lm.mass[(0, c)] - lm.mass[(1, c)]).abs() < 1e-15);
        }
        a
    }

    #[test]
    fn closed_form_mass_matrix_for_two_and_three_segments() {
        // physics.md section 1, the segment strips are 1 mm thick so the centroidal inertia carries
        // a (t/d)^2 = O(1e-5) term the closed form (slender bars) leaves out.
        let want2 = [[8.0 / 3.0, 5.0 / 6.0], [5.0 / 6.0, 1.0 / 3.0]];
        let want3 =
            [[9.0, 14.0 / 3.0, 4.0 / 3.0], [14.0 / 3.0, 8.0 / 3.0, 5.0 / 6.0], [4.0 / 3.0, 5.0 / 6.0, 1.0 / 3.0]];
        let a2 = naive_a(2);
        let a3 = naive_a(3);
        for r in 0..2 {
            for c in 0..2 {
                assert!((a2[(r, c)] - want2[r][c]).abs() < 1e-4, "l=2 ({r},{c}) {}", a2[(r, c)]);
            }
        }
        for r in 0..3 {
            for c in 0..3 {
                assert!((a3[(r, c)] - want3[r][c]).abs() < 1e-4, "l=3 ({r},{c}) {}", a3[(r, c)]);
            }
        }
    }

    /// Issue 6, test 3: a state built from one mode projects back onto that mode alone.
    #[test]
    fn mode_projection_recovers_a_known_modal_amplitude() {
        let model = BeamSpec::default_device(8).build().unwrap();
        let lm = LumpedModel::from_model(&model);
        let modes = lm.modes(false);
        let q: Vec<f64> = modes.shapes.column(1).iter().map(|v| 0.3 * v).collect();
        let eta = modes.project(&lm.mass, &q);
        assert!((eta[1] - 0.3).abs() < 1e-9, "{eta:?}");
        for (i, e) in eta.iter().enumerate() {
            if i != 1 {
                assert!(e.abs() < 1e-9, "mode {i}: {e}");
            }
        }
        // Its energy is all in mode 2: (omega_2^2 eta^2) / 2.
        let e = modes.modal_energy_j(&lm.mass, &q, &vec![0.0; q.len()]);
        assert!((e[1] - 0.5 * (modes.omega_radps[1] * 0.3).powi(2)).abs() < 1e-9 * e[1]);
    }

    #[test]
    fn two_dof_lumped_modes_match_the_closed_form() {
        let t = TwoDof::from_beam(&crate::plant::model::BeamProperties::default_device(), StiffnessRule::ThreeEiOverL);
        let m = t.lumped().modes(false);
        assert!((m.omega_radps[0] / t.omega_radps() - 1.0).abs() < 1e-12);
        let c = t.lumped().modes(true);
        assert!((c.omega_radps[0] / t.zero_radps() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn zoh_conserves_the_angular_momentum_balance() {
        // The springs are internal, so the angular momentum about the hub axis, (M q')_0, grows
        // exactly as tau t under a held torque: 0.01 N m for 0.5 s gives 5e-3 N m s.
        let t = TwoDof::from_beam(&crate::plant::model::BeamProperties::default_device(), StiffnessRule::EiOverL);
        let mut sim = LumpedSim::new(t.lumped(), 1e-3);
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
        // in ten 0.1 ms steps land on the same state to rounding; the mean acceleration of a step
        // is its velocity change over its length.
        let model =
            TwoDof::from_beam(&crate::plant::model::BeamProperties::default_device(), StiffnessRule::FreeFirstMode)
                .lumped();
        let mut one = LumpedSim::new(model.clone(), 1e-3);
        let mut two = LumpedSim::new(model.clone(), 1e-3);
        let mut ten = LumpedSim::new(model, 1e-4);
        for _ in 0..200 {
            one.step(0.02);
            two.step_dt(0.02, 3e-4);
            let before = two.qd()[1];
            two.step_dt(0.02, 7e-4);
            assert!((two.qdd_mean()[1] - (two.qd()[1] - before) / 7e-4).abs() < 1e-9);
            for _ in 0..10 {
                ten.step(0.02);
            }
        }
        for (a, b) in [(&one, &two), (&one, &ten)] {
            for (x, y) in a.q().iter().chain(a.qd()).zip(b.q().iter().chain(b.qd())) {
                assert!((x - y).abs() < 1e-10 * (1.0 + x.abs()), "{x} vs {y}");
            }
        }
        assert!((one.time_secs() - 0.2).abs() < 1e-12 && (ten.time_secs() - 0.2).abs() < 1e-9);
    }

    #[test]
    fn composed_steps_equal_direct_discretisation() {
        // Past the first DIRECT_STEP_LENGTHS lengths, steps are composed from powers of two of the
        // grid and a Taylor remainder. 300 steps of distinct lengths (0.01-0.6 ms, as between
        // unaligned sensor and loop events) on the N = 8 default device, whose top mode (about
        // 1.4 kHz) makes ||A|| large, against Phi x + Gamma tau from one matrix exponential per
        // step. The matrix exponential itself is only consistent to about 2e-11 of the state over
        // such a run (each step taken as two exact halves instead of one, measured below), so the
        // composed steps must agree to within three times that; measured 2.9e-11 against 2.1e-11.
        let model = LumpedModel::from_model(&crate::plant::beam::BeamSpec::default_device(8).build().unwrap());
        let mut sim = LumpedSim::new(model.clone(), 5e-4);
        // x: one exact step per step; y: the baseline, every step as two exact halves.
        let mut x = DVector::<f64>::zeros(2 * model.dofs());
        let mut y = x.clone();
        let (mut worst, mut base) = (0.0f64, 0.0f64);
        for k in 0..300 {
            let h = 1e-5 + 5.9e-4 * ((k as f64 * 0.618034) % 1.0);
            let tau = 0.02 * (k as f64 * 0.1).sin();
            sim.step_dt(tau, h);
            let d = model.discretize(h);
            x = &d.phi * &x + &d.gamma * tau;
            let hh = model.discretize(h / 2.0);
            y = &hh.phi * &y + &hh.gamma * tau;
            y = &hh.phi * &y + &hh.gamma * tau;
            let got: Vec<f64> = sim.q().iter().chain(sim.qd()).copied().collect();
            let scale = x.amax();
            worst = worst.max(got.iter().zip(x.iter()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale);
            base = base.max((&y - &x).amax() / scale);
        }
        assert!(base > 0.0 && base < 1e-10, "halves vs one step: {base:e}");
        assert!(worst < 3.0 * base, "composed vs one exact step: {worst:e} (halves: {base:e})");
        assert_eq!(sim.discrete.len(), DIRECT_STEP_LENGTHS);
        assert!(!sim.powers.is_empty());
    }
}
