//! The columns of a run's record, whether a rig logged it or flexlink ran it: the paper's 10-column
//! log, with the ground truth when the run was flexlink's. Read from files by
//! [`crate::io::runlog`]; collected from a run as it goes by its [`Recorder`] implementation.

use super::metrics::Metrics;
use super::sample::{LoopSample, Recorder};

/// The columns of a run, as a logged experiment or a run MCAP gives them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunLog {
    /// Time (s).
    pub t: Vec<f64>,
    /// Desired hub angle (rad).
    pub theta_d: Vec<f64>,
    /// Measured hub angle, as the controller used it (rad).
    pub theta: Vec<f64>,
    /// Desired and estimated velocity (rad/s).
    pub vel_d: Vec<f64>,
    /// Estimated velocity (rad/s).
    pub vel_est: Vec<f64>,
    /// Desired acceleration (rad/s^2).
    pub acc_d: Vec<f64>,
    /// Estimated acceleration (rad/s^2).
    pub acc_est: Vec<f64>,
    /// Measured tip acceleration, as the file has it: in [`RunLog::tip_accel_unit`]
    /// ([`RunLog::tip_accel_mps2`] gives it in m/s^2).
    pub tip_accel: Vec<f64>,
    /// The unit of `tip_accel`.
    pub tip_accel_unit: TipAccelUnit,
    /// Control signal.
    pub u: Vec<f64>,
    /// Ground truth, when the source is a run MCAP.
    pub truth: Option<TruthColumns>,
}

/// The unit of a log's tip-acceleration column (the 10-column format's ninth).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TipAccelUnit {
    /// m/s^2, the accelerometer's reading: flexlink's own logs (their header says
    /// `tip_accel_mps2`) and run MCAPs.
    #[default]
    MetresPerSecond2,
    /// The law's `a = a_tip / L` (rad/s^2), the tangential tip acceleration over the arm: the paper's
    /// logs, whose laws use the column as it stands (docs/rig-estimators.md), and any 10-column file
    /// without flexlink's header.
    PerArm,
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
        match self.tip_accel_unit {
            TipAccelUnit::MetresPerSecond2 => self.tip_accel[i],
            TipAccelUnit::PerArm => self.tip_accel[i] * link_length_m,
        }
    }

    /// ITAE of `theta_d - theta` (measured angle, as a log has it), by the one metric definition.
    pub fn itae(&self) -> f64 {
        let mut m = Metrics::default();
        for i in 0..self.t.len() {
            m.push(self.t[i], self.theta_d[i] - self.theta[i], self.u[i], 0.0, 0.0);
        }
        m.summary(1.0).itae
    }
}

/// A run's record as it runs: the columns of its 10-column log, sample by sample, the same as
/// reading back the log it writes (the ground truth comes only from a run MCAP).
impl Recorder for RunLog {
    fn record(&mut self, s: &LoopSample) -> anyhow::Result<()> {
        let e = &s.command.terms.estimates;
        self.t.push(s.t_secs);
        self.theta_d.push(s.reference.pos_rad);
        self.theta.push(e.theta_rad);
        self.vel_d.push(s.reference.vel_radps);
        self.vel_est.push(e.theta_dot_radps);
        self.acc_d.push(s.reference.acc_radps2);
        self.acc_est.push(e.theta_ddot_radps2);
        self.tip_accel.push(e.tip_accel_mps2);
        self.u.push(s.command.u);
        Ok(())
    }

    fn reads_truth(&self) -> bool {
        false
    }
}
