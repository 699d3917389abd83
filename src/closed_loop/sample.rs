//! What one control sample carries out of the loop, and the interface of those who watch it.
//!
//! The run loop fills a [`LoopSample`] per control step and hands it to every [`Recorder`]; recorders
//! only observe. Nothing here steps the plant or reads a file.

use flexlink_controller::{Command, Reference};

use super::actuator::ActuatorOutput;
use crate::plant::kinematics::TipReading;

/// What the controller saw at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SensorSample {
    /// Measurement timestamp (us).
    pub timestamp_us: u64,
    /// Encoder count.
    pub encoder_count: i64,
    /// Hub angle the controller got (rad).
    pub hub_angle_rad: f64,
    /// Accelerometer counts (12-bit) of the held sample.
    pub accel_counts: i16,
    /// Tip acceleration the controller got (m/s^2).
    pub tip_accel_mps2: f64,
    /// The strain gauge's link deflection the controller got (rad), where the scenario has one.
    pub link_deflection_rad: Option<f64>,
}

/// Ground truth at one sample (for recorders only; empty when no recorder reads it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Truth {
    /// `[theta, phi_1..]` (rad).
    pub q: Vec<f64>,
    /// Rates (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations over the last physics step (rad/s^2).
    pub qdd: Vec<f64>,
    /// At the accelerometer (tangential/radial), deflection at the tip.
    pub tip: TipReading,
}

/// Everything that happened at one control sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoopSample {
    /// Simulation time (s).
    pub t_secs: f64,
    /// The reference at this sample.
    pub reference: Reference<f64>,
    /// Ground truth.
    pub truth: Truth,
    /// The sensor outputs, as the controller saw them.
    pub sensors: SensorSample,
    /// The controller's command (converted to f64).
    pub command: Command<f64>,
    /// The controller's learned parameters.
    pub weights: Vec<f64>,
    /// The actuator over the last physics step.
    pub actuator: ActuatorOutput,
}

/// Why a recorder could not take a sample: which recorder, and its reason (a file it could not
/// write, a writer thread that stopped). The reason is said in the message, once.
#[derive(Debug, thiserror::Error)]
#[error("{recorder}: {reason}")]
pub struct RecordError {
    /// The recorder (`MCAP`, `CSV`, `live view`, or a name of the caller's).
    pub recorder: &'static str,
    /// Why.
    pub reason: Box<dyn std::error::Error + Send + Sync>,
}

impl RecordError {
    /// A failure of `recorder` for `reason`.
    pub fn new(recorder: &'static str, reason: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Self { recorder, reason: reason.into() }
    }
}

/// Something that watches the run. Recorders only observe.
pub trait Recorder {
    /// Called once per control sample, in time order.
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError>;

    /// Whether this recorder reads [`LoopSample::truth`]: the full state is formed for it at every
    /// sample (O(N^2) on the lumped backend, three vectors allocated), so a recorder that reads
    /// only what the controller saw and did says no. (default: yes)
    fn reads_truth(&self) -> bool {
        true
    }
}
