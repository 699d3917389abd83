//! The one scenario schema: a TOML file a researcher can read and diff.
//!
//! Every section has documented defaults (the structs' `Default`s), unknown keys and wrong types
//! are errors, and out-of-range or non-finite values are refused with the file, the key and the
//! reason ([`checks`]). A scenario resolved against its files (the URDF, a replayed log) and ready
//! to run is a [`Loaded`] ([`loaded`]); the files are read by [`crate::io::scenario_file`].

use std::path::PathBuf;

use flexlink_controller::Trajectory;
use serde::{Deserialize, Serialize};

use super::actuator::ActuatorParams;
use super::controllers::ControllerSpec;
use super::runlog::LogLayout;
use super::sensors::{SensorParams, TimingParams};
use crate::plant::beam::Layout;
use crate::plant::chain::{ChainParams, SpringScheme};
use crate::plant::model::BeamProperties;

pub mod checks;
pub mod loaded;

pub use loaded::{Loaded, Start};

/// Where the link model comes from: a URDF file, or beam properties and a number of elements.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSpec {
    /// A URDF file, relative to the scenario file.
    pub urdf: Option<PathBuf>,
    /// Beam properties (each defaults to the default device).
    pub beam: Option<BeamProperties>,
    /// Number of elements N, with `beam`. (default: `8`)
    pub elements: Option<usize>,
    /// Segment layout, with `beam`: `midpoint`, `naive` or `root-2ei`. (default: `midpoint`)
    pub layout: Option<Layout>,
    /// Damping ratio of the first free-hub mode, with `beam`. (default: none)
    pub damping_ratio: Option<f64>,
}

/// Simulation backend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// The rapier multibody chain (nonlinear).
    #[default]
    Rapier,
    /// The exact discretisation of the linear lumped model.
    Lumped,
}

/// Physics integration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsParams {
    /// Backend. (default: `rapier`)
    pub backend: Backend,
    /// Longest physics step (s); the time between two loop events is split into equal steps no
    /// longer than this. (default: `5e-4`)
    pub dt_max_secs: f64,
    /// Rapier solver iterations (substeps) per step of the implicit springs; the explicit springs
    /// take one. (default: `2`)
    pub solver_iterations: usize,
    /// Rapier spring theta-method parameter in [0.5, 1], of the implicit springs. (default: `0.5`)
    pub spring_theta: f64,
    /// How the rapier chain integrates its joint springs: `auto` (explicit spring torques with
    /// implicit joint damping and one solver iteration, MuJoCo's implicitfast, where every mode is
    /// stable at `dt_max_secs`; rapier's implicit springs elsewhere, said once), `explicit` (refused
    /// where unstable) or `implicit`. (default: `auto`)
    pub spring_scheme: SpringScheme,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self {
            backend: Backend::Rapier,
            dt_max_secs: 5e-4,
            solver_iterations: 2,
            spring_theta: 0.5,
            spring_scheme: SpringScheme::Auto,
        }
    }
}

/// Arithmetic of the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Precision {
    /// Single precision, as on the Cortex-M4F. (default)
    #[default]
    F32,
    /// Double precision.
    F64,
}

/// What the run writes besides the summary.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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

/// How the run's metrics are taken (docs/scenarios.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsParams {
    /// Start of the span the command's chatter is measured over (s from the first sample).
    /// (default: `0`)
    pub chatter_from_secs: f64,
    /// End of that span (s from the first sample). (default: the run's end)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chatter_to_secs: Option<f64>,
}

impl MetricsParams {
    /// The chatter's span.
    pub fn chatter_span(&self) -> crate::closed_loop::metrics::Span {
        let to_secs = self.chatter_to_secs.unwrap_or(f64::INFINITY);
        crate::closed_loop::metrics::Span { from_secs: self.chatter_from_secs, to_secs }
    }
}

/// Bounds on the work a scenario may ask for, checked before a run starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// Amplifier, drive, friction.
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
    /// How the metrics are taken.
    #[serde(default)]
    pub metrics: MetricsParams,
    /// Bounds on the work the run may take.
    #[serde(default)]
    pub limits: LimitParams,
    /// How this rig's logs are laid out (column names and units), for the logs read with this
    /// scenario: `timing.replay_log`, a calibration's targets. (default: flexlink's own names)
    #[serde(default, skip_serializing_if = "LogLayout::is_empty")]
    pub log: LogLayout,
}

/// Why a scenario was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// Unreadable file. (The OS reason is in the message, not a source, so it is said once.)
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        reason: std::io::Error,
    },
    /// An override (`--set`) that cannot be applied to the file.
    #[error("{file}: {source}")]
    Override {
        /// The file.
        file: String,
        /// Why.
        source: crate::closed_loop::overrides::OverrideError,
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

/// An unknown key in a table read through a tag (`[controller]`, whose `kind` picks the type) is
/// reported by serde at the table's header; this points at the key's own line instead, in the
/// parser's format. `None` when the error is another one or the key is not found on its own line.
fn unknown_key_at_its_line(text: &str, e: &toml::de::Error) -> Option<String> {
    let key = e.message().strip_prefix("unknown field `")?.split('`').next()?;
    let span = e.span()?;
    if !text[span.clone()].starts_with('[') {
        return None;
    }
    let header_line = text[..span.start].matches('\n').count();
    let (n, line) =
        text.lines().enumerate().skip(header_line + 1).take_while(|(_, l)| !l.trim_start().starts_with('[')).find(
            |(_, l)| {
                let k = l.split('=').next().unwrap_or("").trim().trim_matches('"');
                k == key || k.starts_with(&format!("{key}."))
            },
        )?;
    let column = line.len() - line.trim_start().len();
    let number = (n + 1).to_string();
    let pad = " ".repeat(number.len());
    Some(format!(
        "TOML parse error at line {number}, column {}\n{pad} |\n{number} | {line}\n{pad} | {}{}\n{}",
        column + 1,
        " ".repeat(column),
        "^".repeat(key.len()),
        e.message().trim_end()
    ))
}

/// The JSON Schema (draft 2020-12) of a scenario file, derived from [`Scenario`], the type that
/// reads one: each key with its type, its documentation and its default, unknown keys refused.
pub fn json_schema() -> String {
    let mut schema = schemars::schema_for!(Scenario);
    schema.insert("title".into(), "flexlink scenario".into());
    serde_json::to_string_pretty(&schema).expect("a schema is JSON") + "\n"
}

impl Scenario {
    /// Parses scenario text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        toml::from_str(text).map_err(|e| {
            let message = unknown_key_at_its_line(text, &e).unwrap_or_else(|| e.to_string().trim_end().to_string());
            ScenarioError::Parse { file: file.into(), message }
        })
    }

    /// Integration settings for the rapier chain.
    pub fn chain_params(&self, dt_secs: f64) -> ChainParams {
        ChainParams {
            dt_secs,
            solver_iterations: self.physics.solver_iterations,
            spring_theta: self.physics.spring_theta,
            hub: crate::plant::model::HubCondition::Free,
            spring_scheme: self.physics.spring_scheme,
        }
    }
}
