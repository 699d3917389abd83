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
    /// Control sample times (s) to replay instead of the `[timing]` clock (a logged experiment's),
    /// set by `calibrate`; `None` in scenario files.
    pub sample_times_secs: Option<Vec<f64>>,
}

fn invalid(file: &str, key: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid { file: file.into(), key: key.into(), reason: reason.into() }
}

impl Scenario {
    /// Parses scenario text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        toml::from_str(text)
            .map_err(|e| ScenarioError::Parse { file: file.into(), message: e.to_string().trim_end().to_string() })
    }

    /// Checks every range, naming the key.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(file, key, format!("{v} must be finite and > 0")))
            }
        };
        let nonneg = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(file, key, format!("{v} must be finite and >= 0")))
            }
        };
        positive("duration_secs", self.duration_secs)?;
        if self.duration_secs > 1e5 {
            return Err(invalid(file, "duration_secs", "longer than 1e5 s"));
        }
        let ph = &self.physics;
        positive("physics.dt_max_secs", ph.dt_max_secs)?;
        if ph.solver_iterations == 0 || ph.solver_iterations > 64 {
            return Err(invalid(
                file,
                "physics.solver_iterations",
                format!("{} must lie in 1..=64", ph.solver_iterations),
            ));
        }
        if !(0.5..=1.0).contains(&ph.spring_theta) {
            return Err(invalid(
                file,
                "physics.spring_theta",
                format!("{} must lie in [0.5, 1] (stability)", ph.spring_theta),
            ));
        }
        self.actuator
            .validate()
            .map_err(|e| invalid(file, format!("actuator.{}", e.field), format!("{} {}", e.value, e.reason)))?;
        let s = &self.sensors;
        if s.encoder.counts_per_rev == 0 {
            return Err(invalid(file, "sensors.encoder.counts_per_rev", "must be > 0"));
        }
        nonneg("sensors.encoder.update_hz", s.encoder.update_hz)?;
        if ![2, 4, 8].contains(&s.accel.range_g) {
            return Err(invalid(
                file,
                "sensors.accel.range_g",
                format!("{} must be 2, 4 or 8 (the MMA8452Q's ranges)", s.accel.range_g),
            ));
        }
        positive("sensors.accel.odr_hz", s.accel.odr_hz)?;
        if s.accel.odr_hz > 800.0 {
            return Err(invalid(
                file,
                "sensors.accel.odr_hz",
                format!("{} exceeds the MMA8452Q's 800 Hz", s.accel.odr_hz),
            ));
        }
        nonneg("sensors.accel.noise_density_ug_per_sqrt_hz", s.accel.noise_density_ug_per_sqrt_hz)?;
        if !s.accel.offset_g.is_finite() {
            return Err(invalid(file, "sensors.accel.offset_g", "must be finite"));
        }
        nonneg("sensors.accel.inset_m", s.accel.inset_m)?;
        let t = &self.timing;
        positive("timing.period_secs", t.period_secs)?;
        nonneg("timing.jitter_secs", t.jitter_secs)?;
        if t.jitter_secs >= t.period_secs {
            return Err(invalid(file, "timing.jitter_secs", "must be smaller than timing.period_secs"));
        }
        nonneg("timing.latency_secs", t.latency_secs)?;
        nonneg("timing.stall_every_secs", t.stall_every_secs)?;
        nonneg("timing.stall_max_secs", t.stall_max_secs)?;
        if t.stall_every_secs > 0.0 && t.stall_every_secs < t.period_secs {
            return Err(invalid(
                file,
                "timing.stall_every_secs",
                "must be 0 (no stalls) or at least timing.period_secs",
            ));
        }
        if t.period_secs < 1e-5 {
            return Err(invalid(file, "timing.period_secs", "shorter than 10 us"));
        }
        self.controller.validate().map_err(|e| match e.key {
            Some(k) => invalid(file, format!("controller.{k}"), e.reason),
            None => invalid(file, "controller", e.reason),
        })?;
        self.reference.validate().map_err(|e| invalid(file, "reference", e.to_string()))?;
        positive("output.scene_hz", self.output.scene_hz)?;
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

/// Checks and resolves scenario text; `path` names it in errors, `dir` resolves a relative URDF.
pub fn from_text(text: &str, path: &Path, dir: &Path) -> Result<Loaded, ScenarioError> {
    let file = path.display().to_string();
    let scenario = Scenario::parse(text, &file)?;
    scenario.validate(&file)?;
    let (mut model, urdf_text) = resolve_model(&scenario.model, &file, dir)?;
    model.bodies[0].mass.inertia_kgm2[2][2] += scenario.actuator.reflected_inertia_kgm2();
    Ok(Loaded { scenario, file: path.to_path_buf(), text: text.to_string(), model, urdf_text, sample_times_secs: None })
}
