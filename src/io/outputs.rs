//! A run's outputs, as the command line and Python ask for them: the MCAP (in a profile), the CSV
//! log, the live view and, on a replayed clock, the run's own record for the comparison with its
//! log. Every file is staged until [`Outputs::commit`]: a run that fails anywhere leaves no output
//! and the files that were there before. The one place a run's recorders are assembled.

use std::path::PathBuf;

use super::csv::CsvRecorder;
use super::error::Result;
use super::live::{LiveOptions, LiveView};
use super::mcap::{McapRecorder, Profile, RunInfo};
use super::staged::Existing;
use crate::closed_loop::runlog::RunLog;
use crate::closed_loop::sample::Recorder;
use crate::closed_loop::scenario::Loaded;

/// What a run writes.
#[derive(Clone, Debug)]
pub struct OutputSpec {
    /// The MCAP's path, if one is written.
    pub mcap: Option<PathBuf>,
    /// The MCAP's messages.
    pub profile: Profile,
    /// The 10-column CSV log's path, if one is written.
    pub csv: Option<PathBuf>,
    /// The live view, if the run is served.
    pub live: Option<LiveOptions>,
    /// What to do with files already at those paths.
    pub existing: Existing,
}

impl Default for OutputSpec {
    /// Nothing written, existing files refused.
    fn default() -> Self {
        OutputSpec { mcap: None, profile: Profile::Foxglove, csv: None, live: None, existing: Existing::Refuse }
    }
}

/// A run's recorders, staged until [`Outputs::commit`].
pub struct Outputs {
    mcap: Option<(PathBuf, McapRecorder)>,
    csv: Option<CsvRecorder>,
    live: Option<LiveView>,
    /// The run's record, kept when the scenario replays a log's clock (for the comparison with it).
    pub record: Option<RunLog>,
}

impl Outputs {
    /// Opens what `spec` asks for `loaded`'s run (the live view starts serving here).
    pub fn open(loaded: &Loaded, spec: &OutputSpec) -> Result<Self> {
        let file = loaded.file.display().to_string();
        let info = RunInfo { profile: spec.profile, ..RunInfo::of(loaded, &file) };
        let scene_hz = loaded.scenario.output.scene_hz;
        let mcap = match &spec.mcap {
            Some(p) => Some((p.clone(), McapRecorder::create(p, spec.existing, &loaded.model, &info, scene_hz)?)),
            None => None,
        };
        let csv = spec.csv.as_ref().map(|p| CsvRecorder::create(p, spec.existing)).transpose()?;
        let live = spec.live.as_ref().map(|o| LiveView::start(&loaded.model, &LiveOptions { scene_hz, ..o.clone() }));
        let live = live.transpose()?;
        // A run on a logged clock is compared with that log (read once, by the loading).
        let record = loaded.replayed_log.as_ref().map(|_| RunLog::default());
        Ok(Self { mcap, csv, live, record })
    }

    /// The recorders, in the order they see each sample: the live view, the MCAP, the CSV, the
    /// record.
    pub fn recorders(&mut self) -> Vec<&mut dyn Recorder> {
        let mut r: Vec<&mut dyn Recorder> = Vec::new();
        if let Some(l) = self.live.as_mut() {
            r.push(l);
        }
        if let Some((_, m)) = self.mcap.as_mut() {
            r.push(m);
        }
        if let Some(c) = self.csv.as_mut() {
            r.push(c);
        }
        if let Some(rec) = self.record.as_mut() {
            r.push(rec);
        }
        r
    }

    /// Moves the files into place (and stops the live view); returns the MCAP's path.
    pub fn commit(self) -> Result<Option<PathBuf>> {
        if let Some(l) = self.live {
            l.finish();
        }
        let path = match self.mcap {
            Some((p, m)) => {
                m.finish()?;
                Some(p)
            }
            None => None,
        };
        if let Some(c) = self.csv {
            c.finish()?;
        }
        Ok(path)
    }
}
