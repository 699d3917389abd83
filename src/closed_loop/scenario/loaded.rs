//! A scenario resolved against its files and ready to run: its link model, the texts attached to
//! a run's outputs, a replayed clock, and a start away from rest.

use std::path::PathBuf;

use super::Scenario;
use crate::closed_loop::runlog::RunLog;
use crate::plant::model::LinkModel;

/// A scenario with its model resolved, ready to run.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scenario as parsed.
    pub scenario: Scenario,
    /// The file it came from.
    pub file: PathBuf,
    /// Its text, as read (attached to run outputs).
    pub text: String,
    /// The link model as run: the file's, with the drive's reflected inertia added to the hub
    /// ([`Loaded::hub_inertia_added_kgm2`]).
    pub model: LinkModel,
    /// The model's URDF text (the file's, or generated from beam properties).
    pub urdf_text: String,
    /// Control sample times (s) to replay instead of the `[timing]` clock (a logged experiment's,
    /// from `timing.replay_log` or set by `calibrate`).
    pub sample_times_secs: Option<Vec<f64>>,
    /// The log `timing.replay_log` named, as read (its path resolved), for comparing a run with it.
    pub replayed_log: Option<(PathBuf, std::sync::Arc<RunLog>)>,
    /// Where the run starts, when not at rest: hub angle (rad), hub rate (rad/s) and the command
    /// the rig was holding (a logged experiment's, for a window of it); the lumped backend only.
    pub start: Option<Start>,
}

/// A run's start away from rest.
#[derive(Clone, Debug, PartialEq)]
pub struct Start {
    /// Hub angle (rad).
    pub hub_angle_rad: f64,
    /// Hub rate (rad/s).
    pub hub_rate_radps: f64,
    /// The command in effect at the start.
    pub u: f64,
    /// Commands sampled before the start that take effect after it (a loop with latency):
    /// `(seconds after the start, command)`, in time order.
    pub pending: Vec<(f64, f64)>,
    /// The link's elastic angles and rates (rad, rad/s), when known; else straight. The lumped
    /// backend only (the rapier chain starts straight).
    pub elastic: Option<(Vec<f64>, Vec<f64>)>,
}

impl Loaded {
    /// Inertia the run adds to the hub of the model's file (kg m^2): the drive's reflected rotor.
    /// [`Loaded::model`] has it; [`Loaded::urdf_text`] does not.
    pub fn hub_inertia_added_kgm2(&self) -> f64 {
        self.scenario.actuator.reflected_inertia_kgm2()
    }

    /// Replays the sample times `t` (s, from a log: shifted so the first is 0) instead of the
    /// scenario's clock; the run ends at the last one if that comes first.
    pub fn replay(&mut self, t: &[f64]) {
        let t0 = t.first().copied().unwrap_or(0.0);
        let times: Vec<f64> = t.iter().map(|x| x - t0).collect();
        if let Some(&last) = times.last() {
            self.scenario.duration_secs = self.scenario.duration_secs.min(last);
        }
        self.sample_times_secs = Some(times);
    }
}
