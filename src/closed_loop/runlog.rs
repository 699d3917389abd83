//! The columns of a run's record, whether a rig logged it or flexlink ran it: the paper's 10-column
//! log, with the ground truth when the run was flexlink's. Read from files by
//! [`crate::io::runlog`]; collected from a run as it goes by its [`Recorder`] implementation.

use super::metrics::Metrics;
use super::sample::{LoopSample, RecordError, Recorder};

/// The columns of a run, as a logged experiment or a run MCAP gives them, each in the unit its
/// name says.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunLog {
    /// Sample times (s).
    pub time_s: Vec<f64>,
    /// Desired hub angle (rad).
    pub reference_rad: Vec<f64>,
    /// Measured hub angle, as the controller used it (rad).
    pub hub_angle_rad: Vec<f64>,
    /// Desired hub rate (rad/s).
    pub reference_radps: Vec<f64>,
    /// Estimated hub rate (rad/s).
    pub hub_rate_est_radps: Vec<f64>,
    /// Desired hub acceleration (rad/s^2).
    pub reference_radps2: Vec<f64>,
    /// Estimated hub acceleration (rad/s^2).
    pub hub_accel_est_radps2: Vec<f64>,
    /// Measured tip acceleration, in the unit the file has it in (the variant says which;
    /// [`RunLog::tip_accel_mps2`] gives it in m/s^2).
    pub tip_accel: TipAccel,
    /// Command (command units: volts for a motor).
    pub command_u: Vec<f64>,
    /// Ground truth, when the source is a run MCAP.
    pub truth: Option<TruthColumns>,
}

/// A log's tip-acceleration column (the 10-column format's ninth), in its unit.
#[derive(Clone, Debug, PartialEq)]
pub enum TipAccel {
    /// m/s^2, the accelerometer's reading: flexlink's own logs (their header says
    /// `tip_accel_mps2`) and run MCAPs.
    Mps2(Vec<f64>),
    /// The law's `a = a_tip / L` (rad/s^2), the tangential tip acceleration over the arm: the paper's
    /// logs, whose laws use the column as it stands (docs/rig-estimators.md), and any 10-column file
    /// without flexlink's header.
    PerArmRadps2(Vec<f64>),
}

impl Default for TipAccel {
    fn default() -> Self {
        TipAccel::Mps2(Vec::new())
    }
}

impl TipAccel {
    /// The values as the file has them.
    pub fn values(&self) -> &[f64] {
        match self {
            TipAccel::Mps2(v) | TipAccel::PerArmRadps2(v) => v,
        }
    }

    /// Appends a value in the column's unit.
    pub fn push(&mut self, v: f64) {
        match self {
            TipAccel::Mps2(x) | TipAccel::PerArmRadps2(x) => x.push(v),
        }
    }

    /// The column's unit, for a figure's axis.
    pub fn unit(&self) -> &'static str {
        match self {
            TipAccel::Mps2(_) => "m/s²",
            TipAccel::PerArmRadps2(_) => "rad/s²",
        }
    }
}

/// The ground truth of a run, per sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TruthColumns {
    /// True hub angle (rad).
    pub hub_angle_rad: Vec<f64>,
    /// True hub rate (rad/s).
    pub hub_rate_radps: Vec<f64>,
    /// True hub acceleration (rad/s^2).
    pub hub_accel_radps2: Vec<f64>,
    /// True tangential acceleration at the accelerometer (m/s^2).
    pub tip_accel_mps2: Vec<f64>,
}

impl RunLog {
    /// The tip acceleration of sample `i` in m/s^2, for an accelerometer `link_length_m` from the
    /// hub axis (the scenario's `controller.estimator.link_length_m`).
    pub fn tip_accel_mps2(&self, i: usize, link_length_m: f64) -> f64 {
        match &self.tip_accel {
            TipAccel::Mps2(v) => v[i],
            TipAccel::PerArmRadps2(v) => v[i] * link_length_m,
        }
    }

    /// ITAE of `theta_d - theta` (measured angle, as a log has it), by the one metric definition.
    pub fn itae(&self) -> f64 {
        let mut m = Metrics::default();
        for i in 0..self.time_s.len() {
            m.push(self.time_s[i], self.reference_rad[i] - self.hub_angle_rad[i], self.command_u[i], 0.0, 0.0);
        }
        m.summary(1.0).itae
    }
}

/// A run's record as it runs: the columns of its 10-column log, sample by sample, the same as
/// reading back the log it writes (the ground truth comes only from a run MCAP).
impl Recorder for RunLog {
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        let e = &s.command.terms.estimates;
        self.time_s.push(s.t_secs);
        self.reference_rad.push(s.reference.pos_rad);
        self.hub_angle_rad.push(e.theta_rad);
        self.reference_radps.push(s.reference.vel_radps);
        self.hub_rate_est_radps.push(e.theta_dot_radps);
        self.reference_radps2.push(s.reference.acc_radps2);
        self.hub_accel_est_radps2.push(e.theta_ddot_radps2);
        self.tip_accel.push(e.tip_accel_mps2);
        self.command_u.push(s.command.u);
        Ok(())
    }

    fn reads_truth(&self) -> bool {
        false
    }
}
