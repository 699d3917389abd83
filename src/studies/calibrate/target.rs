//! What a calibration fits to: logged experiments with the scenarios that describe them, the
//! parameters to fit and their boxes, and the parts of a log (spans, windows) a cost looks at.

use std::path::{Path, PathBuf};

use super::derivatives::{local_derivatives, local_slope_curvature};
use super::rig_filter::RigFilter;
use crate::closed_loop::metrics::{chatter, Chatter};
use crate::closed_loop::overrides::{apply, Override};
use crate::closed_loop::runlog::RunLog;
use crate::closed_loop::scenario::Loaded;
use crate::io::runlog::read_run_with;
use crate::io::scenario_file::{from_text, from_text_without_replay};
use crate::studies::error::{Result, StudyError};
use crate::studies::sweep::read_scenario;

/// A parameter to fit: a dotted scenario key and its bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParam {
    /// Dotted key.
    pub key: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl std::str::FromStr for FitParam {
    type Err = StudyError;

    /// Parses `key=lo..hi`; the values are checked by [`FitParam::new`].
    fn from_str(s: &str) -> Result<FitParam> {
        let form = "key=lo..hi (a parameter to fit)";
        let (key, range) = s.split_once('=').ok_or_else(|| StudyError::syntax(s, form))?;
        let (lo, hi) = range.split_once("..").ok_or_else(|| StudyError::syntax(s, form))?;
        let number =
            |x: &str| x.trim().parse::<f64>().map_err(|_| StudyError::syntax(s, "key=lo..hi with lo and hi numbers"));
        FitParam::new(key, number(lo)?, number(hi)?)
    }
}

impl FitParam {
    /// A parameter to fit: the dotted scenario key `key` searched over `[lo, hi]` (finite, lo < hi).
    pub fn new(key: &str, lo: f64, hi: f64) -> Result<FitParam> {
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            let reason = "the key must be a dotted scenario key such as actuator.friction.coulomb_nm".into();
            return Err(StudyError::Value { option: "fit parameter", value: format!("{key:?}"), reason });
        }
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            let reason = "its bounds must be finite, the lower below the upper".into();
            return Err(StudyError::Value { option: "fit parameter", value: format!("{key}={lo}..{hi}"), reason });
        }
        Ok(FitParam { key: key.to_string(), lo, hi })
    }

    /// The value at normalised coordinate `x` (clamped to `[0, 1]`).
    pub fn value(&self, x: f64) -> f64 {
        self.lo + x.clamp(0.0, 1.0) * (self.hi - self.lo)
    }

    /// The normalised coordinate of value `v`.
    pub fn normalised(&self, v: f64) -> f64 {
        (v - self.lo) / (self.hi - self.lo)
    }
}

pub use crate::closed_loop::metrics::Span;

impl std::str::FromStr for Span {
    type Err = StudyError;

    /// Parses `from..to` (either side may be left out: `..6`, `6..`); checked by [`Span::new`].
    fn from_str(s: &str) -> Result<Span> {
        let (a, b) = s.split_once("..").ok_or_else(|| StudyError::syntax(s, "FROM..TO (s, a span)"))?;
        let num = |x: &str, d: f64| -> Result<f64> {
            if x.trim().is_empty() {
                Ok(d)
            } else {
                x.trim().parse().map_err(|_| StudyError::syntax(s, "FROM..TO with FROM and TO numbers (s)"))
            }
        };
        Span::new(num(a, 0.0)?, num(b, f64::INFINITY)?)
    }
}

impl Span {
    /// The span from `from_secs` to `to_secs` after a log's first sample: `0 <= from < to`
    /// (`to` may be infinite: to the log's end).
    pub fn new(from_secs: f64, to_secs: f64) -> Result<Span> {
        if !(from_secs >= 0.0 && from_secs < to_secs) {
            let reason = "need 0 <= FROM < TO".into();
            return Err(StudyError::Value { option: "span", value: format!("{from_secs}..{to_secs}"), reason });
        }
        Ok(Span { from_secs, to_secs })
    }
}

/// A log's chatter over a span, shared by the evaluations that compare with it.
type LogChatter = Option<std::sync::Arc<Chatter>>;

/// One logged experiment and the scenario that describes it.
#[derive(Clone, Debug)]
pub struct Target {
    /// The scenario file (its folder resolves the model).
    pub scenario: PathBuf,
    /// Its text.
    pub text: String,
    /// The log (shared with the runs that replay it: an open-loop scenario plays its command).
    pub log: std::sync::Arc<RunLog>,
    /// The log file, for reports.
    pub log_file: PathBuf,
    /// Overrides applied to the scenario before the fitted values (e.g. `physics.backend`).
    pub fixed: Vec<Override>,
    /// When each logged angle was formed (see [`Target::angle_times`]), formed on first use.
    angle_times: std::sync::OnceLock<Vec<f64>>,
    /// The logged angle's second and third derivatives at every sample, from the log alone
    /// (formed on first use, then shared by every evaluation of the windows cost).
    angle_derivatives: std::sync::OnceLock<Vec<(f64, f64)>>,
    /// The log's command chatter over the span last asked for (formed on first use).
    log_chatter: std::sync::Arc<std::sync::Mutex<Option<(Span, LogChatter)>>>,
}

impl Target {
    /// Reads a scenario and a log; the scenario is checked whole here, once (its own
    /// `timing.replay_log` included, though every run of the fit replays the target's log).
    pub fn load(scenario: &Path, log: &Path) -> Result<Target> {
        let text = read_scenario(scenario)?;
        let loaded = from_text(&text, scenario, scenario.parent().unwrap_or(Path::new(".")))?;
        Ok(Target {
            scenario: scenario.to_path_buf(),
            text,
            log: std::sync::Arc::new(read_run_with(log, &loaded.scenario.log)?),
            log_file: log.to_path_buf(),
            fixed: Vec::new(),
            angle_times: std::sync::OnceLock::new(),
            angle_derivatives: std::sync::OnceLock::new(),
            log_chatter: std::sync::Arc::default(),
        })
    }

    /// The scenario with the fixed overrides and `overrides`, loaded.
    pub(super) fn loaded(&self, overrides: &[Override]) -> Result<Loaded> {
        let text = apply(&apply(&self.text, &self.fixed)?, overrides)?;
        let dir = self.scenario.parent().unwrap_or(Path::new("."));
        // The fit replays the target's log itself: the scenario's own replay_log is not read again.
        Ok(from_text_without_replay(&text, &self.scenario, dir)?)
    }

    /// The log's command chatter over `span` (`None` where the span is too short), computed once
    /// per span.
    pub fn log_chatter(&self, span: Span) -> Option<std::sync::Arc<Chatter>> {
        let mut cache = self.log_chatter.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        match &*cache {
            Some((s, c)) if *s == span => c.clone(),
            _ => {
                let c = chatter(&self.log.time_s, &self.log.command_u, span).map(std::sync::Arc::new);
                *cache = Some((span, c.clone()));
                c
            }
        }
    }

    /// The log's first sample time (s).
    pub(super) fn t0(&self) -> f64 {
        self.log.time_s[0]
    }

    /// When each logged angle was formed (s, on the log's clock): the row's own time, or, when the
    /// scenario's estimator is the rig's sensor loop, the time of the latest step at or before the
    /// row (the loop's period and phase as the scenario gives them, without the fitted values):
    /// the rows then hold a staircase of 2-ms steps, whose curvature on the rows' own clock is noise
    /// a window's start rate would inherit.
    pub(super) fn angle_times(&self) -> &[f64] {
        self.angle_times.get_or_init(|| {
            let filter = self.loaded(&[]).ok().map(|l| RigFilter::of(l.scenario.controller.estimator()));
            let t0 = self.t0();
            self.log.time_s.iter().map(|&t| filter.map_or(t, |f| f.formed_at(t0, t))).collect()
        })
    }

    /// Slope and curvature of the logged angle at sample `i`'s time, fitted on the times the angles
    /// were formed.
    pub(super) fn angle_slope_curvature(&self, i: usize) -> (f64, f64) {
        local_slope_curvature(self.angle_times(), &self.log.hub_angle_rad, self.log.time_s[i])
    }

    /// Second and third derivatives of the logged angle at each sample (a cubic over 15 ms either
    /// side, on the times the angles were formed).
    pub(super) fn angle_derivatives(&self) -> &[(f64, f64)] {
        self.angle_derivatives.get_or_init(|| {
            let times = self.angle_times();
            (0..self.log.time_s.len())
                .map(|i| {
                    let [_, _, d2, d3] =
                        local_derivatives::<4>(times, &self.log.hub_angle_rad, self.log.time_s[i], 0.015, 6);
                    (d2, d3)
                })
                .collect()
        })
    }
}

/// The windows of a log within `span`: `[i0, i1)` sample ranges of about `secs` each.
pub(super) fn windows(t: &Target, span: Span, secs: f64) -> Vec<(usize, usize)> {
    let t0 = t.t0();
    let idx: Vec<usize> = (0..t.log.time_s.len()).filter(|&i| span.contains(t.log.time_s[i] - t0)).collect();
    let mut out = Vec::new();
    let mut start = match idx.first() {
        Some(&i) => i,
        None => return out,
    };
    for w in idx.windows(2) {
        let (i, next) = (w[0], w[1]);
        if t.log.time_s[next] - t.log.time_s[start] >= secs || next != i + 1 {
            out.push((start, i + 1));
            start = next;
        }
    }
    if let Some(&last) = idx.last() {
        if last + 1 - start >= 8 {
            out.push((start, last + 1));
        }
    }
    out
}

/// Indices of the log within `span`.
pub(super) fn in_span(t: &Target, span: Span) -> Vec<usize> {
    let t0 = t.t0();
    (0..t.log.time_s.len()).filter(|&i| span.contains(t.log.time_s[i] - t0)).collect()
}
