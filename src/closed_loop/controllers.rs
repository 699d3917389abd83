//! The controllers a scenario can name, built from the controller crate's public API only.
//!
//! The simulator never looks inside a controller: it builds one from its parameters and converts the
//! command it returns to f64 for the recorders.

use flexlink_controller::estimators::EstimatorParams;
use flexlink_controller::pid::{HubPid, PidParams};
use flexlink_controller::smc::{AdaptiveSmc, Intelligent, SmcParams};
use flexlink_controller::{Command, Controller, ParamError, Real, Terms};

use serde::{Deserialize, Serialize};

use crate::plant::range::OutOfRange;

/// The controller and its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ControllerSpec {
    /// The paper's intelligent controller (sliding modes + Gaussian network).
    Intelligent(SmcParams),
    /// The paper's adaptive sliding-mode baseline.
    Adaptive(SmcParams),
    /// Collocated hub PID.
    Pid(PidParams),
}

impl ControllerSpec {
    /// Checks the parameters, and that the simulator can instantiate the neuron count; keys are
    /// below `controller`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        let param = |e: ParamError| match e.field() {
            Some(key) => OutOfRange::new(key, e.reason()),
            None => OutOfRange::new("", e.to_string()),
        };
        match self {
            ControllerSpec::Intelligent(p) => {
                p.validate().map_err(param)?;
                if !SUPPORTED_NEURON_COUNTS.contains(&p.neuron_count) {
                    return Err(OutOfRange::new(
                        "neuron_count",
                        format!("{} is not one of {:?}", p.neuron_count, SUPPORTED_NEURON_COUNTS),
                    ));
                }
                Ok(())
            }
            ControllerSpec::Adaptive(p) => p.validate().map_err(param),
            ControllerSpec::Pid(p) => p.validate().map_err(param),
        }
    }

    /// The estimators in front of the law (every kind has them).
    pub fn estimator(&self) -> &EstimatorParams {
        match self {
            ControllerSpec::Intelligent(p) | ControllerSpec::Adaptive(p) => &p.estimator,
            ControllerSpec::Pid(p) => &p.estimator,
        }
    }

    /// The same, to change.
    pub fn estimator_mut(&mut self) -> &mut EstimatorParams {
        match self {
            ControllerSpec::Intelligent(p) | ControllerSpec::Adaptive(p) => &mut p.estimator,
            ControllerSpec::Pid(p) => &mut p.estimator,
        }
    }

    /// The controller's kind, as scenario files name it.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::Intelligent(_) => "intelligent",
            ControllerSpec::Adaptive(_) => "adaptive",
            ControllerSpec::Pid(_) => "pid",
        }
    }
}

/// Neuron counts the simulator can instantiate (N is a const generic of the controller).
pub const SUPPORTED_NEURON_COUNTS: [usize; 8] = [1, 3, 5, 7, 9, 11, 15, 21];

fn intelligent<F: Real>(p: SmcParams) -> Result<Box<dyn Controller<F>>, ParamError> {
    macro_rules! pick {
        ($($n:literal),*) => {
            match p.neuron_count {
                $($n => Ok(Box::new(Intelligent::<F, $n>::intelligent(p)?) as Box<dyn Controller<F>>),)*
                got => Err(ParamError::NeuronCount { expected: got, got: 0 }),
            }
        };
    }
    pick!(1, 3, 5, 7, 9, 11, 15, 21)
}

/// The controller a scenario names, in arithmetic `F`.
pub fn build_controller<F: Real>(spec: &ControllerSpec) -> Result<Box<dyn Controller<F>>, ParamError> {
    Ok(match spec {
        ControllerSpec::Intelligent(p) => intelligent::<F>(*p)?,
        ControllerSpec::Adaptive(p) => Box::new(AdaptiveSmc::<F>::adaptive(*p)?),
        ControllerSpec::Pid(p) => Box::new(HubPid::<F>::new(*p)?),
    })
}

/// Estimates in any arithmetic as f64.
pub fn cast_estimates<F: Real>(e: &flexlink_controller::Estimates<F>) -> flexlink_controller::Estimates<f64> {
    flexlink_controller::Estimates {
        dt_secs: e.dt_secs.to_f64(),
        theta_rad: e.theta_rad.to_f64(),
        theta_dot_radps: e.theta_dot_radps.to_f64(),
        theta_ddot_radps2: e.theta_ddot_radps2.to_f64(),
        tip_accel_mps2: e.tip_accel_mps2.to_f64(),
        phi_rad: e.phi_rad.to_f64(),
        phi_dot_radps: e.phi_dot_radps.to_f64(),
        phi_ddot_radps2: e.phi_ddot_radps2.to_f64(),
    }
}

pub(crate) fn cast_command<F: Real>(c: &Command<F>) -> Command<f64> {
    let t = &c.terms;
    let e = &t.estimates;
    Command {
        u: c.u.to_f64(),
        u_unlimited: c.u_unlimited.to_f64(),
        saturated: c.saturated,
        status: c.status,
        terms: Terms {
            s: t.s.to_f64(),
            s_r: t.s_r.to_f64(),
            s_r_dot: t.s_r_dot.to_f64(),
            u_equivalent: t.u_equivalent.to_f64(),
            switching: t.switching.to_f64(),
            d_hat: t.d_hat.to_f64(),
            e: t.e.to_f64(),
            e_dot: t.e_dot.to_f64(),
            e_ddot: t.e_ddot.to_f64(),
            estimates: cast_estimates(e),
        },
    }
}
