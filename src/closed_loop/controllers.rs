//! The controllers a scenario can name, built from the controller crate's public API only.
//!
//! The simulator never looks inside a controller: it builds one from its parameters
//! ([`ControllerSpec`], the controller crate's) and converts the command it returns to f64 for the
//! recorders.

pub use flexlink_controller::spec::SUPPORTED_NEURON_COUNTS;
pub use flexlink_controller::ControllerSpec;
use flexlink_controller::{Command, Controller, ParamError, Real, Terms};

use crate::plant::range::OutOfRange;

/// Checks a controller's parameters, and that the simulator can instantiate the neuron count; keys
/// are below `controller`.
pub fn validate(spec: &ControllerSpec) -> Result<(), OutOfRange> {
    spec.validate().map_err(|e| match e {
        ParamError::UnsupportedNeuronCount { got } => {
            OutOfRange::new("neuron_count", format!("{got} is not one of {SUPPORTED_NEURON_COUNTS:?}"))
        }
        e => match e.field() {
            Some(key) => OutOfRange::new(key, e.reason()),
            None => OutOfRange::new("", e.to_string()),
        },
    })
}

/// The controller a scenario names, in arithmetic `F`.
pub fn build_controller<F: Real>(spec: &ControllerSpec) -> Result<Box<dyn Controller<F>>, ParamError> {
    Ok(Box::new(spec.build::<F>()?))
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
