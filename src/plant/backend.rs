//! The plant behind the run loop: the rapier chain or the lumped model, stepped with a hub torque
//! held over steps of varying length, and read the way the loop needs it.
//!
//! Reads are cheap and formed only when asked: the hub angle and rate, the tip's deflection and its
//! acceleration at the sensor, the energy of the flexible modes, and the full state for recorders.
//! Between two steps a sample can be read at any time inside the last step: the lumped model gives
//! the exact state there (its modal solution under the held torque); the rapier chain interpolates
//! its start and end states by cubic Hermite in `q` (with `q'` at both ends), its `q''` the step's mean.

use nalgebra::{DMatrix, DVector};

use super::chain::{ChainError, ChainParams, RapierChain};
use super::kinematics::{LinearTip, PlanarChain, TipReading};
use super::lumped::LumpedModel;
pub use super::modal::StepStart;
use super::modal::{ModalError, ModalStepper, Order, OutputRow};
use super::model::LinkModel;

/// Why a plant could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum PlantError {
    /// The rapier chain refused the model or its settings.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The lumped model has no modal form.
    #[error(transparent)]
    Modal(#[from] ModalError),
}

/// Which accelerometer axis is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Along the tip body's `+y`.
    Tangential,
    /// Along the tip body's `+x`.
    Radial,
}

enum Engine {
    Rapier(Box<RapierChain>),
    Lumped(Box<ModalStepper>),
}

/// The lumped engine's outputs as rows over its modes.
struct LumpedRows {
    tip: LinearTip,
    deflection: OutputRow,
    tangential: OutputRow,
}

/// Which tip accelerations [`Plant::tip`] forms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TipAxes {
    /// The tangential one only (the radial one is NaN): on the lumped model the radial acceleration
    /// needs the full state, O(N^2).
    Tangential,
    /// Both.
    WithRadial,
}

/// The energy of the flexible modes, on the lumped model's undamped mode shapes (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModalEnergies {
    /// The first flexible mode's.
    pub first_j: f64,
    /// The sum of all the others'.
    pub higher_j: f64,
}

/// A sensor sample read inside the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InStep {
    /// Hub angle (rad).
    pub hub_angle_rad: f64,
    /// Acceleration along the sensor's axis (m/s^2).
    pub accel_mps2: f64,
    /// Tip deflection from the hub's line (m).
    pub deflection_m: f64,
}

/// The truth at a control sample, as the loop reads it of the plant in one pass (and as a `Sim`'s
/// caller and Python see it): the one type of this concept.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrueSample {
    /// Hub angle (rad).
    pub hub_angle_rad: f64,
    /// Hub rate (rad/s).
    pub hub_rate_radps: f64,
    /// Tip deflection from the hub's line (m).
    pub tip_deflection_m: f64,
    /// Tangential acceleration at the accelerometer (m/s^2).
    pub tip_accel_mps2: f64,
}

/// A simulation backend and the reads the loop makes of it.
pub struct Plant {
    engine: Engine,
    planar: PlanarChain,
    inset_m: f64,
    lumped_rows: Option<LumpedRows>,
    /// `Phi_f^T M`: flexible modal coordinates from `q` (the rapier chain's energies).
    projection: DMatrix<f64>,
    omega: Vec<f64>,
    /// The rapier chain's state at the start of the last step, when kept.
    start_q: Vec<f64>,
    start_qd: Vec<f64>,
    last_h: f64,
    scratch: (DVector<f64>, Vec<f64>, Vec<f64>),
    /// Added to the rapier chain's hub angle (a start turned away from 0).
    hub_offset_rad: f64,
}

impl Plant {
    /// The rapier chain of `model`; the accelerometer sits `inset_m` inwards from the tip.
    pub fn rapier(model: &LinkModel, params: ChainParams, inset_m: f64) -> Result<Self, PlantError> {
        Ok(Self::with(model, Engine::Rapier(Box::new(RapierChain::new(model, params)?)), inset_m))
    }

    /// The lumped model of `model`, its usual step `dt_secs`, with `hub_damping_nms` added to the
    /// hub's damping (the part of the actuator linear in the hub rate, integrated exactly here;
    /// the caller takes it out of the torque it applies).
    pub fn lumped(model: &LinkModel, dt_secs: f64, inset_m: f64, hub_damping_nms: f64) -> Result<Self, PlantError> {
        let mut lumped = LumpedModel::from_model(model);
        lumped.damping[0] += hub_damping_nms;
        let sim = ModalStepper::new(lumped, dt_secs)?;
        Ok(Self::with(model, Engine::Lumped(Box::new(sim)), inset_m))
    }

    fn with(model: &LinkModel, engine: Engine, inset_m: f64) -> Self {
        let planar = PlanarChain::new(model);
        let lumped = LumpedModel::from_model(model);
        let modes = lumped.modes(crate::plant::model::HubCondition::Free);
        let projection = modes.shapes.transpose() * &lumped.mass;
        let lumped_rows = match &engine {
            Engine::Lumped(sim) => {
                let tip = planar.linear_tip(inset_m);
                let n = model.dofs();
                debug_assert_eq!(tip.deflection_per_q.len(), n);
                Some(LumpedRows {
                    deflection: sim.output_row(&tip.deflection_per_q, Order::Position),
                    tangential: sim.output_row(&tip.tangential_per_qdd, Order::Acceleration),
                    tip,
                })
            }
            Engine::Rapier(_) => None,
        };
        let n = model.dofs();
        Self {
            engine,
            planar,
            inset_m,
            lumped_rows,
            projection,
            omega: modes.omega_radps,
            start_q: vec![0.0; n],
            start_qd: vec![0.0; n],
            last_h: 0.0,
            scratch: (DVector::zeros(n - 1), vec![0.0; n], vec![0.0; n]),
            hub_offset_rad: 0.0,
        }
    }

    /// Advances `dt_secs` with the hub torque held, keeping the state at the step's start if asked.
    pub fn step(&mut self, hub_torque_nm: f64, dt_secs: f64, start: StepStart) {
        self.last_h = dt_secs;
        match &mut self.engine {
            Engine::Rapier(c) => {
                if start == StepStart::Keep {
                    self.start_q.copy_from_slice(&c.state().q);
                    self.start_qd.copy_from_slice(&c.state().qd);
                }
                c.set_dt(dt_secs);
                c.step(hub_torque_nm);
            }
            Engine::Lumped(l) => l.step_dt(hub_torque_nm, dt_secs, start),
        }
    }

    /// Puts the hub at `theta_rad` turning at `omega_radps`, the link bent to `elastic` (angles and
    /// rates) or straight and turning with it. The rapier chain starts straight whatever is given.
    pub fn set_hub_state(
        &mut self,
        theta_rad: f64,
        omega_radps: f64,
        elastic: Option<&(Vec<f64>, Vec<f64>)>,
    ) -> Result<(), PlantError> {
        match &mut self.engine {
            Engine::Rapier(c) => {
                // The chain turns freely in a plane without gravity: a turned start is the same
                // motion turned, so the hub angle is carried as an offset on what is read.
                self.hub_offset_rad = theta_rad - c.state().q[0];
                let mut qd = vec![0.0; c.state().qd.len()];
                qd[0] = omega_radps;
                c.set_velocities(&qd);
                Ok(())
            }
            Engine::Lumped(l) => {
                let n = l.model().dofs();
                let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
                q[0] = theta_rad;
                qd[0] = omega_radps;
                if let Some((phi, phid)) = elastic {
                    for i in 1..n {
                        q[i] = phi.get(i - 1).copied().unwrap_or(0.0);
                        qd[i] = phid.get(i - 1).copied().unwrap_or(0.0);
                    }
                }
                l.set_state(&q, &qd);
                Ok(())
            }
        }
    }

    /// Hub angle (rad).
    pub fn hub_angle_rad(&self) -> f64 {
        match &self.engine {
            Engine::Rapier(c) => c.state().q[0] + self.hub_offset_rad,
            Engine::Lumped(l) => l.hub_angle_rad(),
        }
    }

    /// Hub rate (rad/s).
    pub fn hub_rate_radps(&self) -> f64 {
        match &self.engine {
            Engine::Rapier(c) => c.state().qd[0],
            Engine::Lumped(l) => l.hub_rate_radps(),
        }
    }

    /// The tip now, with the accelerations asked for.
    pub fn tip(&mut self, axes: TipAxes) -> TipReading {
        match (&mut self.engine, &self.lumped_rows) {
            (Engine::Rapier(c), _) => {
                let s = c.state();
                self.planar.tip_inset(&s.q, &s.qd, &s.qdd, self.inset_m).into()
            }
            (Engine::Lumped(l), Some(rows)) => {
                let radial_mps2 =
                    if axes == TipAxes::WithRadial { straight_radial(&rows.tip, l.state().1) } else { f64::NAN };
                TipReading {
                    deflection_m: rows.tip.deflection_rest_m + l.output(&rows.deflection),
                    tangential_mps2: l.output(&rows.tangential),
                    radial_mps2,
                }
            }
            (Engine::Lumped(_), None) => unreachable!("a lumped plant has its rows"),
        }
    }

    /// The tip's distance from the hub axis with the link straight (m): the radius a deflection
    /// angle is measured at.
    pub fn tip_radius_m(&self) -> f64 {
        self.planar.straight_tip_radius_m()
    }

    /// The hub angle and rate and the tip's deflection and tangential acceleration now.
    pub fn reads(&mut self) -> TrueSample {
        match (&mut self.engine, &self.lumped_rows) {
            (Engine::Rapier(c), _) => {
                let s = c.state();
                let tip = self.planar.tip_inset(&s.q, &s.qd, &s.qdd, self.inset_m);
                TrueSample {
                    hub_angle_rad: s.q[0] + self.hub_offset_rad,
                    hub_rate_radps: s.qd[0],
                    tip_deflection_m: tip.deflection_m,
                    tip_accel_mps2: tip.tangential_mps2,
                }
            }
            (Engine::Lumped(l), Some(rows)) => {
                let (a, r) = l.hub_rows();
                let [hub_angle_rad, hub_rate_radps, d, tangential_mps2] =
                    l.outputs([a, r, &rows.deflection, &rows.tangential]);
                let tip_deflection_m = rows.tip.deflection_rest_m + d;
                TrueSample { hub_angle_rad, hub_rate_radps, tip_deflection_m, tip_accel_mps2: tangential_mps2 }
            }
            (Engine::Lumped(_), None) => unreachable!("a lumped plant has its rows"),
        }
    }

    /// The hub angle and the acceleration along `axis` at `offset_secs` into the last step (`0 <
    /// offset_secs <= h`); the step must have been taken with [`StepStart::Keep`].
    pub fn sample_in_step(&mut self, offset_secs: f64, axis: Axis) -> InStep {
        let h = self.last_h;
        match (&mut self.engine, &self.lumped_rows) {
            (Engine::Rapier(c), _) => {
                // Cubic Hermite in q between the kept start and the end, q' its derivative, q'' the
                // step's mean (what the engine knows of it).
                let s = c.state();
                let t = (offset_secs / h).clamp(0.0, 1.0);
                let (h00, h10, h01, h11) = (
                    2.0 * t.powi(3) - 3.0 * t * t + 1.0,
                    t.powi(3) - 2.0 * t * t + t,
                    -2.0 * t.powi(3) + 3.0 * t * t,
                    t.powi(3) - t * t,
                );
                let (d00, d10, d01, d11) =
                    (6.0 * t * t - 6.0 * t, 3.0 * t * t - 4.0 * t + 1.0, -6.0 * t * t + 6.0 * t, 3.0 * t * t - 2.0 * t);
                let (_, q, qd) = &mut self.scratch;
                for i in 0..q.len() {
                    let (q0, q1, v0, v1) = (self.start_q[i], s.q[i], self.start_qd[i], s.qd[i]);
                    q[i] = h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1;
                    qd[i] = (d00 * q0 + d01 * q1) / h + d10 * v0 + d11 * v1;
                }
                let tip = self.planar.tip_inset(q, qd, &s.qdd, self.inset_m);
                let a = match axis {
                    Axis::Tangential => tip.tangential_mps2,
                    Axis::Radial => tip.radial_mps2,
                };
                InStep { hub_angle_rad: q[0] + self.hub_offset_rad, accel_mps2: a, deflection_m: tip.deflection_m }
            }
            (Engine::Lumped(l), Some(rows)) => {
                l.peek(offset_secs);
                let (angle, _) = l.hub_rows();
                let [hub_angle_rad, d, tangential] = l.peeked_outputs([angle, &rows.deflection, &rows.tangential]);
                let accel_mps2 = match axis {
                    Axis::Tangential => tangential,
                    Axis::Radial => straight_radial(&rows.tip, l.peeked_state().1),
                };
                InStep { hub_angle_rad, accel_mps2, deflection_m: rows.tip.deflection_rest_m + d }
            }
            (Engine::Lumped(_), None) => unreachable!("a lumped plant has its rows"),
        }
    }

    /// The acceleration the sensor reads now along `axis`.
    pub fn accel_mps2(&mut self, axis: Axis) -> f64 {
        match (axis, &self.engine, &self.lumped_rows) {
            // One row: the tip's deflection is not needed.
            (Axis::Tangential, Engine::Lumped(l), Some(rows)) => l.output(&rows.tangential),
            (Axis::Tangential, ..) => self.tip(TipAxes::Tangential).tangential_mps2,
            (Axis::Radial, ..) => self.tip(TipAxes::WithRadial).radial_mps2,
        }
    }

    /// Energy in the first flexible mode and in all the others (J): the state projected on the
    /// lumped model's undamped mode shapes, `(eta'^2 + omega^2 eta^2) / 2` each.
    pub fn modal_energies_j(&mut self) -> ModalEnergies {
        let c = match &mut self.engine {
            Engine::Lumped(l) => {
                let (first_j, higher_j) = l.modal_energies_j();
                return ModalEnergies { first_j, higher_j };
            }
            Engine::Rapier(c) => c,
        };
        let s = c.state();
        let mut e = ModalEnergies::default();
        let (eta, ..) = &mut self.scratch;
        for (x, position) in [(&s.q, true), (&s.qd, false)] {
            eta.gemv(1.0, &self.projection, &nalgebra::DVectorView::from_slice(x, x.len()), 0.0);
            for (i, v) in eta.iter().enumerate() {
                let w2 = if position { self.omega[i] * self.omega[i] } else { 1.0 };
                if i == 0 {
                    e.first_j += 0.5 * w2 * v * v;
                } else {
                    e.higher_j += 0.5 * w2 * v * v;
                }
            }
        }
        e
    }

    /// `(q, q', q'')` now: the rapier chain's `q''` is the mean over the last step, the lumped
    /// model's the instantaneous acceleration under the held torque.
    pub fn state(&mut self) -> (&[f64], &[f64], &[f64]) {
        match &mut self.engine {
            Engine::Rapier(c) => {
                let s = c.state();
                if self.hub_offset_rad == 0.0 {
                    return (&s.q, &s.qd, &s.qdd);
                }
                let (_, q, _) = &mut self.scratch;
                q.copy_from_slice(&s.q);
                q[0] += self.hub_offset_rad;
                (q, &s.qd, &s.qdd)
            }
            Engine::Lumped(l) => l.state(),
        }
    }
}

/// The leading radial acceleration of the straight chain turning at its bodies' absolute rates.
fn straight_radial(tip: &LinearTip, qd: &[f64]) -> f64 {
    let mut w = 0.0;
    let mut a = 0.0;
    for (lever, v) in tip.radial_lever_m.iter().zip(qd) {
        w += v;
        a -= lever * w * w;
    }
    a
}
