//! The paper's 10-column log as CSV, the format the authors published their runs in.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use super::error::{IoError, Result};
use super::staged::{Existing, Staged};
use crate::closed_loop::sample::{LoopSample, RecordError, Recorder};

/// The paper's 10-column log: time, desired and actual hub angle, error (`desired - actual`),
/// desired and estimated velocity, desired and estimated acceleration, tip acceleration, control.
/// "Actual" and "tip acceleration" are what the controller used: the encoder angle and the
/// accelerometer reading after the controller's input filters (`hub_filter_secs`,
/// `accel_filter_secs`; with no filter, the sensor outputs themselves), as the paper's logs have
/// them.
pub struct CsvRecorder {
    out: BufWriter<File>,
    staged: Option<Staged>,
    path: std::path::PathBuf,
}

/// The CSV header.
pub const CSV_HEADER: &str = "time_s,theta_d_rad,theta_rad,error_rad,theta_d_dot_radps,theta_dot_est_radps,theta_d_ddot_radps2,theta_ddot_est_radps2,tip_accel_mps2,u";

impl CsvRecorder {
    /// Opens `path` through a temporary file.
    pub fn create(path: &Path, existing: Existing) -> Result<Self> {
        let staged = Staged::new(path, existing)?;
        let mut out = BufWriter::new(File::create(staged.path()).map_err(IoError::write(path))?);
        writeln!(out, "{CSV_HEADER}").map_err(IoError::write(path))?;
        Ok(Self { out, staged: Some(staged), path: path.to_path_buf() })
    }

    /// Flushes and moves the file into place.
    pub fn finish(mut self) -> Result<()> {
        self.out.flush().map_err(IoError::write(&self.path))?;
        if let Some(s) = self.staged.take() {
            s.commit()?;
        }
        Ok(())
    }
}

impl Recorder for CsvRecorder {
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        let r = &s.reference;
        let e = &s.command.terms.estimates;
        let th = e.theta_rad;
        writeln!(
            self.out,
            "{:.6},{},{},{},{},{},{},{},{},{}",
            s.t_secs,
            r.pos_rad,
            th,
            r.pos_rad - th,
            r.vel_radps,
            e.theta_dot_radps,
            r.acc_radps2,
            e.theta_ddot_radps2,
            e.tip_accel_mps2,
            s.command.u
        )
        .map_err(|e| RecordError::new("CSV", IoError::Write { path: self.path.clone(), reason: e }))
    }

    fn reads_truth(&self) -> bool {
        false
    }
}
