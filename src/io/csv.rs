//! The paper's 10-column log as CSV, the format the authors published their runs in (with an
//! eleventh column for a strain gauge's reading when the run has one).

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
/// them. A run with a strain gauge adds its reading as an eleventh column, `link_deflection_rad`.
pub struct CsvRecorder {
    out: BufWriter<File>,
    staged: Option<Staged>,
    path: std::path::PathBuf,
    /// The header is written with the first sample, which says whether there is a gauge.
    header_written: bool,
}

/// The CSV header.
pub const CSV_HEADER: &str = "time_s,theta_d_rad,theta_rad,error_rad,theta_d_dot_radps,theta_dot_est_radps,theta_d_ddot_radps2,theta_ddot_est_radps2,tip_accel_mps2,u";

impl CsvRecorder {
    /// Opens `path` through a temporary file.
    pub fn create(path: &Path, existing: Existing) -> Result<Self> {
        let staged = Staged::new(path, existing)?;
        let out = BufWriter::new(File::create(staged.path()).map_err(IoError::write(path))?);
        Ok(Self { out, staged: Some(staged), path: path.to_path_buf(), header_written: false })
    }

    /// Flushes and moves the file into place.
    pub fn finish(mut self) -> Result<()> {
        if !self.header_written {
            writeln!(self.out, "{CSV_HEADER}").map_err(IoError::write(&self.path))?;
        }
        self.out.flush().map_err(IoError::write(&self.path))?;
        if let Some(s) = self.staged.take() {
            s.commit()?;
        }
        Ok(())
    }
}

impl Recorder for CsvRecorder {
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        let failed =
            |e: std::io::Error, path: &Path| RecordError::new("CSV", IoError::Write { path: path.into(), reason: e });
        if !self.header_written {
            let gauge = if s.sensors.link_deflection_rad.is_some() { ",link_deflection_rad" } else { "" };
            writeln!(self.out, "{CSV_HEADER}{gauge}").map_err(|e| failed(e, &self.path))?;
            self.header_written = true;
        }
        let r = &s.reference;
        let e = &s.command.terms.estimates;
        let th = e.theta_rad;
        write!(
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
        .map_err(|e| failed(e, &self.path))?;
        match s.sensors.link_deflection_rad {
            Some(a) => writeln!(self.out, ",{a}"),
            None => writeln!(self.out),
        }
        .map_err(|e| failed(e, &self.path))
    }

    fn reads_truth(&self) -> bool {
        false
    }
}
