//! The one scenario schema: a TOML file a researcher can read and diff.
//!
//! Every section has documented defaults (the structs' `Default`s, listed in the README), unknown
//! keys and wrong types are errors, and out-of-range or non-finite values are refused with the file,
//! the key and the reason. A URDF path is resolved relative to the scenario file.

use std::path::{Path, PathBuf};

use flexlink_controller::Trajectory;
use serde::{Deserialize, Serialize};

use super::actuator::ActuatorParams;
use super::controllers::ControllerSpec;
use super::sensors::{SensorParams, TimingParams};
use crate::plant::beam::{BeamSpec, Damping, Layout};
use crate::plant::chain::ChainParams;
use crate::plant::model::{BeamProperties, LinkModel};

/// Where the link model comes from: a URDF file, or beam properties and a number of elements.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSpec {
    /// A URDF file, relative to the scenario file.
    pub urdf: Option<PathBuf>,
    /// Beam properties (each defaults to the default device).
    pub beam: Option<BeamProperties>,
    /// Number of elements N, with `beam`. (default: `8`)
    pub elements: Option<usize>,
    /// Segment layout, with `beam`: `midpoint`, `naive` or `root-2ei`. (default: `midpoint`)
    pub layout: Option<String>,
    /// Damping ratio of the first free-hub mode, with `beam`. (default: none)
    pub damping_ratio: Option<f64>,
}

/// Simulation backend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// The rapier multibody chain (nonlinear).
    #[default]
    Rapier,
    /// The exact discretisation of the linear lumped model.
    Lumped,
}

/// Physics integration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsParams {
    /// Backend. (default: `rapier`)
    pub backend: Backend,
    /// Longest physics step (s); the time between two loop events is split into equal steps no
    /// longer than this. (default: `5e-4`)
    pub dt_max_secs: f64,
    /// Rapier solver iterations (substeps) per step. (default: `2`)
    pub solver_iterations: usize,
    /// Rapier spring theta-method parameter in [0.5, 1]. (default: `0.5`)
    pub spring_theta: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self { backend: Backend::Rapier, dt_max_secs: 5e-4, solver_iterations: 2, spring_theta: 0.5 }
    }
}

/// Arithmetic of the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Precision {
    /// Single precision, as on the Cortex-M4F. (default)
    #[default]
    F32,
    /// Double precision.
    F64,
}

/// What the run writes besides the summary.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputParams {
    /// Rate of the 3D topics (`/tf`, `/scene`) in the MCAP (Hz). (default: `60`)
    pub scene_hz: f64,
}

impl Default for OutputParams {
    fn default() -> Self {
        Self { scene_hz: 60.0 }
    }
}

/// Bounds on the work a scenario may ask for, checked before a run starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitParams {
    /// Most loop, sensor and physics events a run may take (control samples, accelerometer and
    /// encoder updates, physics steps, 3D frames); a scenario estimated above it is refused.
    /// (default: `1e9`, about an hour of rapier stepping at N = 8)
    pub max_events: f64,
}

impl Default for LimitParams {
    fn default() -> Self {
        Self { max_events: 1e9 }
    }
}

fn default_duration() -> f64 {
    10.0
}
fn default_seed() -> u64 {
    1
}
fn default_reference() -> Trajectory {
    Trajectory::PAPER
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Simulated time (s). (default: `10`)
    #[serde(default = "default_duration")]
    pub duration_secs: f64,
    /// Seed of the run's one random generator. (default: `1`)
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The link.
    pub model: ModelSpec,
    /// Physics integration.
    #[serde(default)]
    pub physics: PhysicsParams,
    /// Driver, drive, friction.
    #[serde(default)]
    pub actuator: ActuatorParams,
    /// Encoder and accelerometer.
    #[serde(default)]
    pub sensors: SensorParams,
    /// Loop timing.
    #[serde(default)]
    pub timing: TimingParams,
    /// Controller arithmetic. (default: `f32`)
    #[serde(default)]
    pub controller_precision: Precision,
    /// The controller.
    pub controller: ControllerSpec,
    /// The reference. (default: the paper's `(pi/4) cos(pi t)`)
    #[serde(default = "default_reference")]
    pub reference: Trajectory,
    /// Output options.
    #[serde(default)]
    pub output: OutputParams,
    /// Bounds on the work the run may take.
    #[serde(default)]
    pub limits: LimitParams,
}

/// Why a scenario was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// Unreadable file.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, unknown key or wrong type (the message names line, column and key).
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The TOML parser's message.
        message: String,
    },
    /// A value out of range.
    #[error("{file}: `{key}`: {reason}")]
    Invalid {
        /// The file.
        file: String,
        /// Dotted key.
        key: String,
        /// Why.
        reason: String,
    },
    /// The model could not be loaded.
    #[error("{file}: `model`: {source}")]
    Model {
        /// The scenario file.
        file: String,
        /// The model error (names the URDF file and element).
        source: crate::plant::urdf::ModelError,
    },
}

/// A scenario with its model resolved, ready to run.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scenario as parsed.
    pub scenario: Scenario,
    /// The file it came from.
    pub file: PathBuf,
    /// Its text, as read (attached to run outputs).
    pub text: String,
    /// The link model, with the drive's reflected inertia added to the hub.
    pub model: LinkModel,
    /// The model's URDF text (the file's, or generated from beam properties).
    pub urdf_text: String,
    /// Control sample times (s) to replay instead of the `[timing]` clock (a logged experiment's,
    /// from `timing.replay_log` or set by `calibrate`).
    pub sample_times_secs: Option<Vec<f64>>,
    /// The log `timing.replay_log` named, as read (its path resolved), for comparing a run with it.
    pub replayed_log: Option<(PathBuf, std::sync::Arc<super::runlog::RunLog>)>,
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

fn invalid(file: &str, key: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid { file: file.into(), key: key.into(), reason: reason.into() }
}

/// Range checks that name the file and the key.
struct Checks<'a> {
    file: &'a str,
}

impl Checks<'_> {
    fn refuse(&self, key: &str, reason: impl Into<String>) -> ScenarioError {
        invalid(self.file, key, reason)
    }

    fn positive(&self, key: &str, v: f64) -> Result<(), ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.refuse(key, format!("{v} must be finite and > 0")))
        }
    }

    fn nonneg(&self, key: &str, v: f64) -> Result<(), ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.refuse(key, format!("{v} must be finite and >= 0")))
        }
    }

    /// `v <= hi` (after a `positive` or `nonneg` check).
    fn at_most(&self, key: &str, v: f64, hi: f64, unit: &str) -> Result<(), ScenarioError> {
        if v > hi {
            return Err(self.refuse(key, format!("{v} {unit} is above the largest accepted value, {hi} {unit}")));
        }
        Ok(())
    }

    /// `v >= lo` (after a `positive` check).
    fn at_least(&self, key: &str, v: f64, lo: f64, unit: &str) -> Result<(), ScenarioError> {
        if v < lo {
            return Err(self.refuse(key, format!("{v} {unit} is below the smallest accepted value, {lo} {unit}")));
        }
        Ok(())
    }
}

impl Scenario {
    /// Parses scenario text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        toml::from_str(text)
            .map_err(|e| ScenarioError::Parse { file: file.into(), message: e.to_string().trim_end().to_string() })
    }

    /// Checks every range, naming the key, and the work the scenario implies.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let c = Checks { file };
        c.positive("duration_secs", self.duration_secs)?;
        c.at_most("duration_secs", self.duration_secs, 1e5, "s")?;
        self.validate_physics(&c)?;
        self.actuator
            .validate()
            .map_err(|e| c.refuse(&format!("actuator.{}", e.field), format!("{} {}", e.value, e.reason)))?;
        self.validate_sensors(&c)?;
        self.validate_timing(&c)?;
        self.controller.validate().map_err(|e| match e.key {
            Some(k) => c.refuse(&format!("controller.{k}"), e.reason),
            None => c.refuse("controller", e.reason),
        })?;
        self.reference.validate().map_err(|e| c.refuse("reference", e.to_string()))?;
        c.positive("output.scene_hz", self.output.scene_hz)?;
        c.at_most("output.scene_hz", self.output.scene_hz, 1e3, "Hz")?;
        self.validate_work(&c)
    }

    fn validate_physics(&self, c: &Checks) -> Result<(), ScenarioError> {
        let ph = &self.physics;
        c.positive("physics.dt_max_secs", ph.dt_max_secs)?;
        c.at_least("physics.dt_max_secs", ph.dt_max_secs, 1e-7, "s")?;
        c.at_most("physics.dt_max_secs", ph.dt_max_secs, 1e-2, "s")?;
        if ph.solver_iterations == 0 || ph.solver_iterations > 64 {
            return Err(c.refuse("physics.solver_iterations", format!("{} must lie in 1..=64", ph.solver_iterations)));
        }
        if !(0.5..=1.0).contains(&ph.spring_theta) {
            return Err(
                c.refuse("physics.spring_theta", format!("{} must lie in [0.5, 1] (stability)", ph.spring_theta))
            );
        }
        Ok(())
    }

    fn validate_sensors(&self, c: &Checks) -> Result<(), ScenarioError> {
        let s = &self.sensors;
        if s.encoder.counts_per_rev == 0 {
            return Err(c.refuse("sensors.encoder.counts_per_rev", "must be > 0"));
        }
        let hz = s.encoder.update_hz;
        if hz != 0.0 && !(hz.is_finite() && (1.0..=1e6).contains(&hz)) {
            return Err(c.refuse(
                "sensors.encoder.update_hz",
                format!("{hz} must be 0 (a fresh count at every control sample) or lie in [1, 1e6] Hz"),
            ));
        }
        if ![2, 4, 8].contains(&s.accel.range_g) {
            return Err(c.refuse(
                "sensors.accel.range_g",
                format!("{} must be 2, 4 or 8 (the MMA8452Q's ranges)", s.accel.range_g),
            ));
        }
        c.positive("sensors.accel.odr_hz", s.accel.odr_hz)?;
        if s.accel.odr_hz > 800.0 {
            return Err(c.refuse("sensors.accel.odr_hz", format!("{} exceeds the MMA8452Q's 800 Hz", s.accel.odr_hz)));
        }
        c.at_least("sensors.accel.odr_hz", s.accel.odr_hz, 1.0, "Hz")?;
        c.nonneg("sensors.accel.noise_density_ug_per_sqrt_hz", s.accel.noise_density_ug_per_sqrt_hz)?;
        if !s.accel.offset_g.is_finite() {
            return Err(c.refuse("sensors.accel.offset_g", "must be finite"));
        }
        c.nonneg("sensors.accel.inset_m", s.accel.inset_m)
    }

    fn validate_timing(&self, c: &Checks) -> Result<(), ScenarioError> {
        let t = &self.timing;
        c.positive("timing.period_secs", t.period_secs)?;
        if t.period_secs < 1e-5 {
            return Err(c.refuse("timing.period_secs", "shorter than 10 us"));
        }
        c.at_most("timing.period_secs", t.period_secs, 1.0, "s")?;
        c.nonneg("timing.jitter_secs", t.jitter_secs)?;
        if t.jitter_secs >= t.period_secs {
            return Err(c.refuse("timing.jitter_secs", "must be smaller than timing.period_secs"));
        }
        c.nonneg("timing.latency_secs", t.latency_secs)?;
        c.at_most("timing.latency_secs", t.latency_secs, 1.0, "s")?;
        c.nonneg("timing.stall_every_secs", t.stall_every_secs)?;
        c.nonneg("timing.stall_max_secs", t.stall_max_secs)?;
        c.at_most("timing.stall_max_secs", t.stall_max_secs, 1.0, "s")?;
        if t.replay_log.is_some() && (t.jitter_secs > 0.0 || t.stall_every_secs > 0.0) {
            return Err(c.refuse(
                "timing.replay_log",
                "a replayed clock has its own jitter and stalls: set no jitter_secs or stall_every_secs",
            ));
        }
        if t.stall_every_secs > 0.0 && t.stall_every_secs < t.period_secs {
            return Err(c.refuse("timing.stall_every_secs", "must be 0 (no stalls) or at least timing.period_secs"));
        }
        Ok(())
    }

    /// The loop, sensor and physics events the scenario implies, and the key of the largest share.
    pub fn estimated_events(&self) -> (f64, &'static str) {
        let d = self.duration_secs;
        let shares = [
            (d / self.timing.period_secs, "timing.period_secs"),
            (d * self.sensors.accel.odr_hz, "sensors.accel.odr_hz"),
            (d * self.sensors.encoder.update_hz, "sensors.encoder.update_hz"),
            (d / self.physics.dt_max_secs, "physics.dt_max_secs"),
            (d * self.output.scene_hz, "output.scene_hz"),
        ];
        let total = shares.iter().map(|s| s.0).sum();
        let key = shares.iter().max_by(|a, b| a.0.total_cmp(&b.0)).map_or("duration_secs", |s| s.1);
        (total, key)
    }

    /// Refuses a scenario whose events exceed `limits.max_events`, before anything runs.
    fn validate_work(&self, c: &Checks) -> Result<(), ScenarioError> {
        c.positive("limits.max_events", self.limits.max_events)?;
        let (events, key) = self.estimated_events();
        if events > self.limits.max_events {
            return Err(c.refuse(
                key,
                format!(
                    "with duration_secs = {} the scenario implies about {events:.2e} loop, sensor and physics events, above the limit of {:.2e}; \
                     if you mean it, raise `limits.max_events` in the scenario",
                    self.duration_secs, self.limits.max_events
                ),
            ));
        }
        Ok(())
    }

    /// Integration settings for the rapier chain.
    pub fn chain_params(&self, dt_secs: f64) -> ChainParams {
        ChainParams {
            dt_secs,
            solver_iterations: self.physics.solver_iterations,
            spring_theta: self.physics.spring_theta,
            clamped: false,
        }
    }
}

/// Resolves the model of a scenario: `(model, urdf text)`.
fn resolve_model(spec: &ModelSpec, file: &str, dir: &Path) -> Result<(LinkModel, String), ScenarioError> {
    match (&spec.urdf, &spec.beam) {
        (Some(_), Some(_)) => Err(invalid(file, "model", "give either `urdf` or `beam`, not both")),
        (None, None) => Err(invalid(file, "model", "give `urdf = \"path\"` or a `[model.beam]` table")),
        (Some(path), None) => {
            for (key, set) in [
                ("model.elements", spec.elements.is_some()),
                ("model.layout", spec.layout.is_some()),
                ("model.damping_ratio", spec.damping_ratio.is_some()),
            ] {
                if set {
                    return Err(invalid(file, key, "only with `beam` (a URDF fixes the chain)"));
                }
            }
            let full = dir.join(path);
            let model = crate::plant::urdf::load_urdf(&full)
                .map_err(|source| ScenarioError::Model { file: file.into(), source })?;
            let text = std::fs::read_to_string(&full)
                .map_err(|source| ScenarioError::Io { file: full.display().to_string(), source })?;
            Ok((model, text))
        }
        (None, Some(props)) => {
            let layout = match &spec.layout {
                None => Layout::Midpoint,
                Some(l) => Layout::from_name(l).ok_or_else(|| {
                    invalid(file, "model.layout", format!("{l:?}: expected midpoint, naive or root-2ei"))
                })?,
            };
            let elements = spec.elements.unwrap_or(8);
            if elements == 0 || elements > 256 {
                return Err(invalid(file, "model.elements", format!("{elements} must lie in 1..=256")));
            }
            let damping = spec.damping_ratio.map_or(Damping::None, Damping::FirstModeRatio);
            let bs = BeamSpec { props: *props, elements, layout, damping };
            let model = bs.build().map_err(|e| invalid(file, "model.beam", e.to_string()))?;
            let text = crate::plant::urdf::write_urdf(&model, &format!("generated by flexlink from {file}"));
            Ok((model, text))
        }
    }
}

/// Reads, checks and resolves a scenario file.
pub fn load(path: &Path) -> Result<Loaded, ScenarioError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { file: file.clone(), source })?;
    from_text(&text, path, path.parent().unwrap_or(Path::new(".")))
}

/// Checks and resolves scenario text; `path` names it in errors, `dir` resolves a relative URDF
/// and `timing.replay_log`.
pub fn from_text(text: &str, path: &Path, dir: &Path) -> Result<Loaded, ScenarioError> {
    let mut loaded = from_text_without_replay(text, path, dir)?;
    if let Some(log) = loaded.scenario.timing.replay_log.clone() {
        let log = dir.join(log);
        let run = super::runlog::read_run(&log)
            .map_err(|e| invalid(&path.display().to_string(), "timing.replay_log", format!("{e:#}")))?;
        loaded.replay(&run.t);
        loaded.replayed_log = Some((log, std::sync::Arc::new(run)));
    }
    Ok(loaded)
}

/// [`from_text`] without reading `timing.replay_log`: for a caller that replays a clock of its
/// own (calibration, which has the log already and runs it hundreds of times).
pub fn from_text_without_replay(text: &str, path: &Path, dir: &Path) -> Result<Loaded, ScenarioError> {
    let file = path.display().to_string();
    let scenario = Scenario::parse(text, &file)?;
    scenario.validate(&file)?;
    let (mut model, urdf_text) = resolve_model(&scenario.model, &file, dir)?;
    model.bodies[0].mass.inertia_kgm2[2][2] += scenario.actuator.reflected_inertia_kgm2();
    Ok(Loaded {
        scenario,
        file: path.to_path_buf(),
        text: text.to_string(),
        model,
        urdf_text,
        sample_times_secs: None,
        replayed_log: None,
        start: None,
    })
}
