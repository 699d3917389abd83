//! The controllers a scenario can name, built from the controller crate's public API only.
//!
//! The simulator never looks inside a controller: it builds one from its parameters
//! ([`ControllerSpec`], the controller crate's) and converts the command it returns to f64 for the
//! recorders.

pub use flexlink_controller::spec::SUPPORTED_NEURON_COUNTS;
pub use flexlink_controller::ControllerSpec;
use flexlink_controller::{Controller, ParamError, Real};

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
