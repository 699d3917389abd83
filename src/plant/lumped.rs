//! The linearised lumped models: `M q'' + D q' + K q = b tau`, its modes, an exact (zero-order-hold)
//! discretisation used as the fast backend, and the paper's two-DOF model.
//!
//! `q = [theta, phi_1 .. phi_N]`, `b = [1, 0, .., 0]`. `M` is built from the [`LinkModel`] with the
//! general form of docs/physics.md#the-lumped-chain: for every body with mass `m`, centroid `c` and centroidal
//! inertia `I_c`, and every joint `j` inboard of it at `a_j`, `r_j = c - a_j`; then
//! `M_jk += m r_j . r_k + I_c`. This is the kinetic energy of the chain linearised about the straight
//! configuration (exact for small relative angles and slow hub rates: no centrifugal terms).

use nalgebra::{DMatrix, DVector};

use super::model::{HubCondition, LinkModel};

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

    /// Natural modes with the hub free or held.
    pub fn modes(&self, hub: HubCondition) -> Modes {
        let n = self.dofs();
        let clamped = hub == HubCondition::Clamped;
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

    /// The link's elastic state under a prescribed hub motion: with the hub's acceleration
    /// `theta_ddot` held between the sample times `t` (s), each clamped-hub mode below `max_hz` obeys
    /// `eta'' + 2 zeta w eta' + w^2 eta = -(Phi^T M e_0) theta''`, integrated exactly from rest at
    /// `t[0]`; the modes above `max_hz` are left out (they barely move and would need the hub's
    /// acceleration far more finely than a log gives it). Returns `(phi, phi')` at every sample.
    pub fn elastic_response(&self, t: &[f64], theta_ddot: &[f64], max_hz: f64) -> Vec<(Vec<f64>, Vec<f64>)> {
        let n = self.dofs();
        let modes = self.modes(HubCondition::Clamped);
        let keep: Vec<usize> =
            (0..modes.omega_radps.len()).filter(|&i| modes.omega_radps[i] / std::f64::consts::TAU <= max_hz).collect();
        // Modal force per unit hub acceleration.
        let gain: Vec<f64> =
            keep.iter().map(|&i| -(1..n).map(|r| modes.shapes[(r, i)] * self.mass[(r, 0)]).sum::<f64>()).collect();
        let mut eta = vec![(0.0f64, 0.0f64); keep.len()];
        let mut out = Vec::with_capacity(t.len());
        let state = |eta: &[(f64, f64)]| {
            let mut phi = vec![0.0; n - 1];
            let mut phid = vec![0.0; n - 1];
            for (k, &i) in keep.iter().enumerate() {
                for r in 1..n {
                    phi[r - 1] += modes.shapes[(r, i)] * eta[k].0;
                    phid[r - 1] += modes.shapes[(r, i)] * eta[k].1;
                }
            }
            (phi, phid)
        };
        out.push(state(&eta));
        for j in 1..t.len() {
            let h = t[j] - t[j - 1];
            for (k, &i) in keep.iter().enumerate() {
                let (w, z) = (modes.omega_radps[i], modes.damping_ratio[i].min(0.999));
                let (sigma, wd) = (z * w, w * (1.0 - z * z).sqrt());
                // About the static deflection under the held acceleration.
                let p = gain[k] * theta_ddot[j - 1] / (w * w);
                let (y0, v0) = (eta[k].0 - p, eta[k].1);
                let (s, c) = (wd * h).sin_cos();
                let e = (-sigma * h).exp();
                let y = e * (y0 * c + (v0 + sigma * y0) / wd * s);
                let v = e * (v0 * c - (sigma * v0 + w * w * y0) / wd * s);
                eta[k] = (p + y, v);
            }
            out.push(state(&eta));
        }
        out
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
    /// `A = [[0, I, 0], [-M^-1 K, -M^-1 D, M^-1 b], [0, 0, 0]]`.
    fn augmented(&self) -> DMatrix<f64> {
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
        aug
    }

    /// The exact zero-order-hold discretisation at step `dt_secs`: `x[k+1] = Phi x[k] + Gamma tau[k]`
    /// with `x = [q, q']`, computed from one matrix exponential of the augmented system.
    pub fn discretize(&self, dt_secs: f64) -> Discrete {
        Discrete::from_exp(&(self.augmented() * dt_secs).exp())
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
}

/// How the paper's two-DOF model picks its equivalent stiffness (docs/physics.md#the-two-dof-model).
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
                let f = super::continuum::EulerBernoulli { props: *props }.frequencies_hz(1, HubCondition::Free)[0];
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
        // The theta row equals the phi_1 row plus J_h (docs/physics.md#the-lumped-chain).
        let jh = model.bodies[0].mass.inertia_kgm2[2][2];
        assert!((lm.mass[(0, 0)] - lm.mass[(1, 1)] - jh).abs() < 1e-12);
        for c in 1..=l {
            assert!((lm.mass[(0, c)] - lm.mass[(1, c)]).abs() < 1e-15);
        }
        a
    }

    #[test]
    fn closed_form_mass_matrix_for_two_and_three_segments() {
        // docs/physics.md#the-lumped-chain, the segment strips are 1 mm thick so the centroidal inertia carries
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

    /// a state built from one mode projects back onto that mode alone.
    #[test]
    fn mode_projection_recovers_a_known_modal_amplitude() {
        let model = BeamSpec::default_device(8).build().unwrap();
        let lm = LumpedModel::from_model(&model);
        let modes = lm.modes(HubCondition::Free);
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
        let m = t.lumped().modes(HubCondition::Free);
        assert!((m.omega_radps[0] / t.omega_radps() - 1.0).abs() < 1e-12);
        let c = t.lumped().modes(HubCondition::Clamped);
        assert!((c.omega_radps[0] / t.zero_radps() - 1.0).abs() < 1e-12);
    }
}
