//! What Python sees of a control sample: the `Observation`, the `Estimates` the crate's estimators
//! make of it, the `Truth` apart, and the `Estimator` itself.

use flexlink::closed_loop::scenario::Precision;
use flexlink::closed_loop::sim::{Observation as SimObservation, TrueSample};
use flexlink_controller::frontend::{Estimates as CrateEstimates, Frontend};
use flexlink_controller::{Measurement, Real, Reference};
use pyo3::prelude::*;

use crate::scenario::Scenario;
use crate::ControllerError;

/// The state estimate a controller works from.
#[pyclass(frozen, module = "flexlink", get_all)]
#[derive(Clone, Copy)]
pub(crate) struct Estimates {
    /// Sample time used (s).
    pub(crate) dt_secs: f64,
    /// Hub angle after the input filter (rad).
    pub(crate) theta_rad: f64,
    /// Hub rate (rad/s).
    pub(crate) theta_dot_radps: f64,
    /// Hub acceleration (rad/s^2).
    pub(crate) theta_ddot_radps2: f64,
    /// Tip acceleration after the input filter (m/s^2).
    pub(crate) tip_accel_mps2: f64,
    /// Elastic angle (rad).
    pub(crate) phi_rad: f64,
    /// Elastic rate (rad/s).
    pub(crate) phi_dot_radps: f64,
    /// Elastic acceleration (rad/s^2).
    pub(crate) phi_ddot_radps2: f64,
}

impl<F: Real> From<CrateEstimates<F>> for Estimates {
    fn from(e: CrateEstimates<F>) -> Self {
        let e = e.cast::<f64>();
        Self {
            dt_secs: e.dt_secs,
            theta_rad: e.theta_rad,
            theta_dot_radps: e.theta_dot_radps,
            theta_ddot_radps2: e.theta_ddot_radps2,
            tip_accel_mps2: e.tip_accel_mps2,
            phi_rad: e.phi_rad,
            phi_dot_radps: e.phi_dot_radps,
            phi_ddot_radps2: e.phi_ddot_radps2,
        }
    }
}

#[pymethods]
impl Estimates {
    fn __repr__(&self) -> String {
        format!(
            "Estimates(theta_rad={}, theta_dot_radps={}, theta_ddot_radps2={}, tip_accel_mps2={})",
            self.theta_rad, self.theta_dot_radps, self.theta_ddot_radps2, self.tip_accel_mps2
        )
    }
}

/// The plant's truth at a sample: for the user, never for the controller.
#[pyclass(frozen, module = "flexlink", get_all)]
#[derive(Clone, Copy)]
pub(crate) struct Truth {
    /// Hub angle (rad).
    pub(crate) hub_angle_rad: f64,
    /// Hub rate (rad/s).
    pub(crate) hub_rate_radps: f64,
    /// Tip deflection (m).
    pub(crate) tip_deflection_m: f64,
    /// Tangential acceleration at the accelerometer (m/s^2).
    pub(crate) tip_accel_mps2: f64,
}

impl From<TrueSample> for Truth {
    fn from(t: TrueSample) -> Self {
        let TrueSample { hub_angle_rad, hub_rate_radps, tip_deflection_m, tip_accel_mps2 } = t;
        Self { hub_angle_rad, hub_rate_radps, tip_deflection_m, tip_accel_mps2 }
    }
}

/// One control sample: what the hardware gives the controller, the reference at its time, the
/// estimates (when a controller's estimators ran on it) and the truth (in a `Sim`).
#[pyclass(frozen, module = "flexlink", get_all)]
pub(crate) struct Observation {
    /// Simulation time (s).
    pub(crate) t_secs: f64,
    /// The measurement's timestamp (us).
    pub(crate) timestamp_us: u64,
    /// The encoder's angle (rad).
    pub(crate) hub_angle_rad: f64,
    /// The accelerometer's reading (m/s^2).
    pub(crate) tip_accel_mps2: f64,
    /// The strain gauge's link deflection angle (rad), on a scenario with one.
    pub(crate) link_deflection_rad: Option<f64>,
    /// The encoder's count (in a `Sim`; a controller gets the angle only).
    pub(crate) encoder_count: Option<i64>,
    /// The accelerometer's 12-bit counts (in a `Sim`).
    pub(crate) accel_counts: Option<i16>,
    /// The reference: angle (rad).
    pub(crate) reference_rad: f64,
    /// Its rate (rad/s).
    pub(crate) reference_radps: f64,
    /// Its acceleration (rad/s^2).
    pub(crate) reference_radps2: f64,
    /// Its jerk (rad/s^3).
    pub(crate) reference_radps3: f64,
    /// The estimates the scenario's estimators made of this sample, when they ran.
    pub(crate) estimates: Option<Estimates>,
    /// The truth, in a `Sim`.
    pub(crate) truth: Option<Truth>,
}

impl Observation {
    pub(crate) fn of(
        t_secs: f64,
        m: &Measurement<f64>,
        counts: Option<(i64, i16)>,
        r: &Reference<f64>,
        estimates: Option<Estimates>,
        truth: Option<Truth>,
    ) -> Self {
        Self {
            t_secs,
            timestamp_us: m.timestamp_us,
            hub_angle_rad: m.hub_angle_rad,
            tip_accel_mps2: m.tip_accel_mps2,
            link_deflection_rad: m.link_deflection_rad,
            encoder_count: counts.map(|c| c.0),
            accel_counts: counts.map(|c| c.1),
            reference_rad: r.pos_rad,
            reference_radps: r.vel_radps,
            reference_radps2: r.acc_radps2,
            reference_radps3: r.jerk_radps3,
            estimates,
            truth,
        }
    }

    pub(crate) fn from_sim(o: &SimObservation) -> Self {
        let t = o.truth;
        Self::of(
            o.t_secs,
            &o.measurement::<f64>(),
            Some((o.sensors.encoder_count, o.sensors.accel_counts)),
            &o.reference,
            None,
            Some(t.into()),
        )
    }
}

#[pymethods]
impl Observation {
    fn __repr__(&self) -> String {
        format!(
            "Observation(t_secs={}, hub_angle_rad={}, tip_accel_mps2={}, reference_rad={})",
            self.t_secs, self.hub_angle_rad, self.tip_accel_mps2, self.reference_rad
        )
    }
}

pub(crate) enum AnyFrontend {
    F32(Frontend<f32>),
    F64(Frontend<f64>),
}

/// The controller crate's estimators as the scenario's controller configures them (input filters,
/// differentiators, elastic estimator), in its arithmetic: `update(observation)` gives `Estimates`.
#[pyclass(module = "flexlink")]
pub(crate) struct Estimator {
    pub(crate) frontend: AnyFrontend,
}

#[pymethods]
impl Estimator {
    #[new]
    fn new(scenario: &Scenario) -> Self {
        let p = scenario.loaded.scenario.controller.estimator();
        let frontend = match scenario.loaded.scenario.controller_precision {
            Precision::F32 => AnyFrontend::F32(Frontend::new(p)),
            Precision::F64 => AnyFrontend::F64(Frontend::new(p)),
        };
        Self { frontend }
    }

    /// The estimates of one observation (its timestamp, angle and acceleration); a sample refused
    /// (non-finite, not after the last) raises.
    fn update(&mut self, obs: &Observation) -> PyResult<Estimates> {
        fn up<F: Real>(f: &mut Frontend<F>, o: &Observation) -> PyResult<Estimates> {
            let m = Measurement {
                timestamp_us: o.timestamp_us,
                hub_angle_rad: F::c(o.hub_angle_rad),
                tip_accel_mps2: F::c(o.tip_accel_mps2),
                link_deflection_rad: o.link_deflection_rad.map(F::c),
            };
            f.update(&m).map(Estimates::from).map_err(|why| {
                ControllerError::new_err(format!("at t = {:.6} s the sample was refused: {why:?}", o.t_secs))
            })
        }
        match &mut self.frontend {
            AnyFrontend::F32(f) => up(f, obs),
            AnyFrontend::F64(f) => up(f, obs),
        }
    }

    /// Forgets every state.
    fn reset(&mut self) {
        match &mut self.frontend {
            AnyFrontend::F32(f) => f.reset(),
            AnyFrontend::F64(f) => f.reset(),
        }
    }
}
