//! An FMU instance's life over the closed loop's [`Sim`]: instantiated (parameters may be set),
//! initialising, stepping, terminated; and the checks of every call the master makes.
//!
//! The instance reads its scenario from the FMU's `resources/` once, at instantiation, and
//! builds the plant when initialisation ends, with the parameters' values applied to the scenario
//! as `run --set` applies them (so they are checked as any scenario is). `do_step(t, h)` holds the
//! inputs over `h`, which must be a whole number of physics steps: the control period split into
//! the fewest equal steps no longer than `physics.dt_max_secs`, the step `run` takes.

use std::path::{Path, PathBuf};

use super::variables::{of_signal, variables, Causality, Signal, Value, Variable};
use super::{guid, SCENARIO_RESOURCE};
use crate::closed_loop::clock::secs_to_ns;
use crate::closed_loop::overrides::{apply, Override};
use crate::closed_loop::scenario::Loaded;
use crate::closed_loop::sim::{Observation, Sim};
use crate::io::scenario_file::from_text_without_replay;

/// Why a call was refused: the message the master's logger gets.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct FmuError(pub String);

fn err<T>(msg: impl Into<String>) -> Result<T, FmuError> {
    Err(FmuError(msg.into()))
}

/// Where an instance is in its life.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Instantiated: parameters and inputs may be set, the experiment set up.
    Instantiated,
    /// In initialisation mode.
    Initializing,
    /// Initialised: stepping.
    Stepping,
    /// Terminated: only outputs may be read, or the instance reset.
    Terminated,
    /// A step failed (the plant diverged): only outputs may be read, or the instance reset.
    Failed,
}

/// The scenario an instance was made from.
#[derive(Clone, Debug)]
struct Base {
    text: String,
    path: PathBuf,
    dir: PathBuf,
    vars: Vec<Variable>,
    physics_step_secs: f64,
}

/// One FMU instance.
pub struct Instance {
    base: Base,
    /// The variables' current values (inputs and parameters as set, outputs as computed).
    values: Vec<Value>,
    phase: Phase,
    sim: Option<Sim<Loaded>>,
    start_secs: f64,
    stop_secs: Option<f64>,
    /// Time since the start, summed step by step as the loop's clock sums its periods (s).
    t_secs: f64,
}

/// The physics step of a loaded scenario (s): its control period split into the fewest equal steps
/// no longer than `physics.dt_max_secs`, as the loop steps it.
pub fn physics_step_secs(loaded: &Loaded) -> f64 {
    let sc = &loaded.scenario;
    let period_ns = secs_to_ns(sc.timing.period_secs);
    let n = period_ns.div_ceil(secs_to_ns(sc.physics.dt_max_secs).max(1)).max(1);
    sc.timing.period_secs / n as f64
}

/// The folder a resource location names: a `file:` URI (`file:///a/b`, `file:/a/b`,
/// `file://localhost/a/b`, percent-encoded) or a plain path.
pub fn resource_dir(location: &str) -> Result<PathBuf, FmuError> {
    let rest = match location.strip_prefix("file:") {
        None => return Ok(PathBuf::from(location)),
        Some(r) => r,
    };
    let path = if let Some(r) = rest.strip_prefix("//") {
        match r.find('/') {
            Some(0) => r.to_string(),
            Some(i) if &r[..i] == "localhost" => r[i..].to_string(),
            _ => return err(format!("the resource location {location:?} names another host")),
        }
    } else {
        rest.to_string()
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = path.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(h, 16).ok());
            let Some(b) = hex else { return err(format!("the resource location {location:?} has a bad %-escape")) };
            out.push(b);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).map_err(|_| FmuError(format!("the resource location {location:?} is not UTF-8")))?;
    Ok(PathBuf::from(s))
}

impl Instance {
    /// An instance of the FMU whose resources are in `resources` (the folder), checked against the
    /// GUID the master read from the model description.
    pub fn new(resources: &Path, fmu_guid: &str) -> Result<Self, FmuError> {
        let path = resources.join(SCENARIO_RESOURCE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| FmuError(format!("reading the scenario {}: {e}", path.display())))?;
        let loaded = from_text_without_replay(&text, &path, resources).map_err(|e| FmuError(e.to_string()))?;
        let expected = guid(&text);
        if fmu_guid != expected {
            return err(format!(
                "the GUID {fmu_guid} is not this FMU's ({expected}): its resources or its library come from another \
                 export (flexlink {})",
                env!("CARGO_PKG_VERSION")
            ));
        }
        let vars = variables(&loaded).map_err(|e| FmuError(format!("{}: {e}", path.display())))?;
        let base =
            Base { physics_step_secs: physics_step_secs(&loaded), text, dir: resources.to_path_buf(), path, vars };
        let values = base.vars.iter().map(|v| v.start).collect();
        Ok(Self { base, values, phase: Phase::Instantiated, sim: None, start_secs: 0.0, stop_secs: None, t_secs: 0.0 })
    }

    /// The variables.
    pub fn variables(&self) -> &[Variable] {
        &self.base.vars
    }

    /// Where the instance is.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The time of the last communication point (s): the start time, then the end of each step.
    pub fn time_secs(&self) -> f64 {
        self.start_secs + self.t_secs
    }

    /// The physics step (s): a communication step must be a whole number of them.
    pub fn physics_step_secs(&self) -> f64 {
        self.base.physics_step_secs
    }

    fn index(&self, vr: u32) -> Result<usize, FmuError> {
        self.base
            .vars
            .iter()
            .position(|v| v.value_reference == vr)
            .ok_or_else(|| FmuError(format!("no variable has the value reference {vr}")))
    }

    /// `fmi2SetupExperiment`: the start time, and the stop time if defined.
    pub fn setup_experiment(&mut self, start_secs: f64, stop_secs: Option<f64>) -> Result<(), FmuError> {
        if self.phase != Phase::Instantiated {
            return err(format!(
                "fmi2SetupExperiment is allowed only after instantiation (the instance is {:?})",
                self.phase
            ));
        }
        if !start_secs.is_finite() {
            return err(format!("the start time {start_secs} is not finite"));
        }
        if let Some(stop) = stop_secs {
            if !(stop.is_finite() && stop > start_secs) {
                return err(format!("the stop time {stop} is not after the start time {start_secs}"));
            }
        }
        self.start_secs = start_secs;
        self.stop_secs = stop_secs;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        if self.phase != Phase::Instantiated {
            return err(format!(
                "fmi2EnterInitializationMode is allowed only after instantiation (the instance is {:?})",
                self.phase
            ));
        }
        self.phase = Phase::Initializing;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: builds the plant with the parameters as set; the outputs are
    /// those at the start.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        if self.phase != Phase::Initializing {
            return err(format!(
                "fmi2ExitInitializationMode is allowed only in initialisation mode (the instance is {:?})",
                self.phase
            ));
        }
        self.build()?;
        self.phase = Phase::Stepping;
        Ok(())
    }

    /// The scenario with the parameters as set, loaded, and the loop at its first sample.
    fn build(&mut self) -> Result<(), FmuError> {
        let b = &self.base;
        let mut sets = Vec::new();
        for (v, value) in b.vars.iter().zip(&self.values) {
            if v.causality != Causality::Parameter || *value == v.start {
                continue;
            }
            sets.push(match *value {
                Value::Real(x) => Override::number(&v.name, x),
                Value::Integer(i) => Override::literal(&v.name, &i.to_string()).map_err(|e| FmuError(e.to_string()))?,
                Value::Boolean(x) => {
                    Override::literal(&v.name, if x { "true" } else { "false" }).map_err(|e| FmuError(e.to_string()))?
                }
            });
        }
        let text = if sets.is_empty() {
            b.text.clone()
        } else {
            apply(&b.text, &sets).map_err(|e| FmuError(format!("{}: {e}", b.path.display())))?
        };
        let loaded = from_text_without_replay(&text, &b.path, &b.dir)
            .map_err(|e| FmuError(format!("the parameters as set: {e}")))?;
        if physics_step_secs(&loaded) != b.physics_step_secs {
            return err("the parameters changed the physics step");
        }
        let mut sim = Sim::new(loaded).map_err(|e| FmuError(e.to_string()))?;
        sim.set_end_ns(self.stop_secs.map_or(u64::MAX, |s| secs_to_ns(s - self.start_secs)));
        self.t_secs = 0.0;
        let obs = *sim.observation().ok_or_else(|| FmuError("the plant has no first sample".into()))?;
        self.sim = Some(sim);
        self.set_outputs(&obs);
        Ok(())
    }

    fn set_outputs(&mut self, obs: &Observation) {
        for (v, value) in self.base.vars.iter().zip(self.values.iter_mut()) {
            let x = match v.signal {
                Some(Signal::EncoderAngle) => obs.sensors.hub_angle_rad,
                Some(Signal::TipAccel) => obs.sensors.tip_accel_mps2,
                Some(Signal::LinkDeflection) => obs.sensors.link_deflection_rad.unwrap_or(0.0),
                Some(Signal::HubAngle) => obs.truth.hub_angle_rad,
                Some(Signal::HubRate) => obs.truth.hub_rate_radps,
                Some(Signal::TipDeflection) => obs.truth.tip_deflection_m,
                Some(Signal::TipAccelTrue) => obs.truth.tip_accel_mps2,
                _ => continue,
            };
            *value = Value::Real(x);
        }
    }

    /// The current value of the variable `vr` (`fmi2Get...`).
    pub fn get(&self, vr: u32) -> Result<Value, FmuError> {
        let i = self.index(vr)?;
        let v = &self.base.vars[i];
        if v.causality == Causality::Output && self.sim.is_none() {
            return err(format!("{} is calculated when initialisation ends (fmi2ExitInitializationMode)", v.name));
        }
        Ok(self.values[i])
    }

    /// Sets the variable `vr` (`fmi2Set...`): an input at any time before termination, a parameter
    /// only before initialisation ends; never an output, and never a value that is not finite.
    pub fn set(&mut self, vr: u32, value: Value) -> Result<(), FmuError> {
        let i = self.index(vr)?;
        let v = &self.base.vars[i];
        let same_type = matches!(
            (v.start, value),
            (Value::Real(_), Value::Real(_))
                | (Value::Integer(_), Value::Integer(_))
                | (Value::Boolean(_), Value::Boolean(_))
        );
        if !same_type {
            return err(format!("{} is not of the type it was set as ({:?})", v.name, v.start));
        }
        if let Value::Real(x) = value {
            if !x.is_finite() {
                return err(format!("{} = {x} refused: not a finite number", v.name));
            }
        }
        match v.causality {
            Causality::Output => return err(format!("{} is an output: it cannot be set", v.name)),
            Causality::Parameter if !matches!(self.phase, Phase::Instantiated | Phase::Initializing) => {
                return err(format!("{} is a parameter: it can be set only before initialisation ends", v.name));
            }
            Causality::Input if matches!(self.phase, Phase::Terminated | Phase::Failed) => {
                return err(format!("{} cannot be set once the instance is {:?}", v.name, self.phase));
            }
            _ => {}
        }
        self.values[i] = value;
        Ok(())
    }

    fn input(&self, signal: Signal) -> f64 {
        let i = of_signal(&self.base.vars, signal).and_then(|v| self.index(v.value_reference).ok());
        match i.map(|i| self.values[i]) {
            Some(Value::Real(x)) => x,
            _ => 0.0,
        }
    }

    /// `fmi2DoStep`: from the communication point `t` (s) on by `h` (s), the inputs held.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        if self.phase != Phase::Stepping {
            return err(format!(
                "fmi2DoStep is allowed only once initialised (fmi2ExitInitializationMode), not while the instance is {:?}",
                self.phase
            ));
        }
        if !(h.is_finite() && h > 0.0) {
            return err(format!("the communication step {h} s is not a positive number"));
        }
        let phys = self.base.physics_step_secs;
        let k = (h / phys).round();
        if k < 1.0 || ((h / phys) - k).abs() > 1e-6 {
            return err(format!(
                "the communication step {h} s is not a whole number of physics steps ({phys} s: the control period \
                 split into equal steps no longer than physics.dt_max_secs)"
            ));
        }
        let now = self.start_secs + self.t_secs;
        if (t - now).abs() > 1e-6 * phys {
            return err(format!("the communication point {t} s is not where the last step ended ({now} s)"));
        }
        if let Some(stop) = self.stop_secs {
            if t + h > stop + 1e-6 * phys {
                return err(format!("the step to {} s goes past the stop time {stop} s", t + h));
            }
        }
        let (u, torque) = (self.input(Signal::CommandU), self.input(Signal::HubTorque));
        let next = self.t_secs + h;
        let sim = self.sim.as_mut().ok_or_else(|| FmuError("the plant was not built".into()))?;
        sim.set_external_torque(torque);
        match sim.step_until(u, secs_to_ns(next)) {
            Ok(Some(obs)) => {
                self.t_secs = next;
                self.set_outputs(&obs);
                Ok(())
            }
            Ok(None) => err(format!("the run ended before {} s", t + h)),
            Err(e) => {
                self.phase = Phase::Failed;
                err(format!("the step from {t} s: {e}"))
            }
        }
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        if !matches!(self.phase, Phase::Stepping | Phase::Failed) {
            return err(format!("fmi2Terminate is allowed only once initialised (the instance is {:?})", self.phase));
        }
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to just instantiated, every variable at its start value.
    pub fn reset(&mut self) {
        self.values = self.base.vars.iter().map(|v| v.start).collect();
        self.phase = Phase::Instantiated;
        self.sim = None;
        self.start_secs = 0.0;
        self.stop_secs = None;
        self.t_secs = 0.0;
    }

    /// Marks the instance failed (after an internal error).
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }
}
