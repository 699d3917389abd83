//! Scenarios from Python: `load(path, set={...})` and the `Scenario` it returns.

use std::path::PathBuf;
use std::sync::Arc;

use flexlink::closed_loop::overrides::{value_at, Override};
use flexlink::closed_loop::scenario::Loaded;
use flexlink::io::scenario_file::load_with;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{scenario_error, ScenarioError};

/// A scenario, checked and resolved against its files: what `flexlink.run` and `flexlink.Sim` take.
#[pyclass(frozen, module = "flexlink")]
pub(crate) struct Scenario {
    pub(crate) loaded: Arc<Loaded>,
}

#[pymethods]
impl Scenario {
    /// The scenario file.
    #[getter]
    fn file(&self) -> PathBuf {
        self.loaded.file.clone()
    }
    /// Its text, with the overrides applied.
    #[getter]
    fn text(&self) -> &str {
        &self.loaded.text
    }
    /// The model's URDF.
    #[getter]
    fn urdf(&self) -> &str {
        &self.loaded.urdf_text
    }
    /// Simulated time (s).
    #[getter]
    fn duration_secs(&self) -> f64 {
        self.loaded.scenario.duration_secs
    }
    /// The run's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.loaded.scenario.seed
    }
    /// The control period (s).
    #[getter]
    fn period_secs(&self) -> f64 {
        self.loaded.scenario.timing.period_secs
    }
    /// The scenario's own controller: `intelligent`, `adaptive` or `pid`.
    #[getter]
    fn controller_kind(&self) -> &'static str {
        self.loaded.scenario.controller.kind()
    }
    /// Elastic elements of the model.
    #[getter]
    fn elements(&self) -> usize {
        self.loaded.model.elements()
    }
    /// The scenario's value at a dotted key (`"sensors.accel.range_g"`), its defaults included: a
    /// float, int, bool or str; `None` where the key names nothing (or a table).
    fn value<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let table = toml::Table::try_from(&self.loaded.scenario)
            .map_err(|e| scenario_error(format!("{}: {e}", self.loaded.file.display())))?;
        Ok(match value_at(&table, key) {
            Some(toml::Value::Float(f)) => Some(f.into_pyobject(py)?.into_any()),
            Some(toml::Value::Integer(i)) => Some(i.into_pyobject(py)?.into_any()),
            Some(toml::Value::Boolean(b)) => Some(b.into_pyobject(py)?.to_owned().into_any()),
            Some(toml::Value::String(s)) => Some(s.into_pyobject(py)?.into_any()),
            _ => None,
        })
    }

    /// The largest magnitudes the reference takes at the control samples of a run: `(angle (rad),
    /// rate (rad/s), acceleration (rad/s^2))`, sampled as the controller gets it.
    fn reference_bounds(&self) -> (f64, f64, f64) {
        reference_bounds(&self.loaded.scenario)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {} controller, {} elements, {} s)",
            self.loaded.file.display().to_string(),
            self.controller_kind(),
            self.elements(),
            self.duration_secs()
        )
    }
}

/// The largest magnitudes the reference takes at the control samples of a run of `sc`: angle
/// (rad), rate (rad/s), acceleration (rad/s^2), sampled as the controller gets it.
pub(crate) fn reference_bounds(sc: &flexlink::closed_loop::scenario::Scenario) -> (f64, f64, f64) {
    let n = (sc.duration_secs / sc.timing.period_secs).ceil() as usize;
    let mut b = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..=n {
        let t = (k as f64 * sc.timing.period_secs * 1e6).floor() * 1e-6;
        let r = sc.reference.sample::<f64>(t);
        b = (b.0.max(r.pos_rad.abs()), b.1.max(r.vel_radps.abs()), b.2.max(r.acc_radps2.abs()));
    }
    b
}

/// `set={key: value}` as overrides: numbers, booleans and strings.
pub(crate) fn overrides(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Override>> {
    let Some(set) = set else { return Ok(Vec::new()) };
    let mut out = Vec::new();
    for (k, v) in set.iter() {
        let key: String =
            k.extract().map_err(|_| ScenarioError::new_err("set: keys are dotted scenario keys (str)"))?;
        let literal = if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
            b.is_true().to_string()
        } else if let Ok(i) = v.extract::<i64>() {
            i.to_string()
        } else if let Ok(f) = v.extract::<f64>() {
            format!("{f:?}")
        } else if let Ok(s) = v.extract::<String>() {
            // A TOML string, quoted and escaped.
            toml_quoted(&s)
        } else {
            return Err(ScenarioError::new_err(format!(
                "set[{key:?}]: {} is not a number, a bool or a str",
                v.repr().map_or_else(|_| "the value".into(), |r| r.to_string())
            )));
        };
        out.push(Override::literal(&key, &literal).map_err(|e| scenario_error(format!("set: {e}")))?);
    }
    Ok(out)
}

pub(crate) fn toml_quoted(s: &str) -> String {
    let mut q = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            c if c.is_control() => q.push_str(&format!("\\u{:04X}", c as u32)),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// Reads, checks and resolves a scenario file, with `set` applied to its text (as `--set`).
#[pyfunction]
#[pyo3(signature = (path, set = None))]
pub(crate) fn load(path: PathBuf, set: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
    let o = overrides(set)?;
    let loaded = load_with(&path, &o).map_err(scenario_error)?;
    Ok(Scenario { loaded: Arc::new(loaded) })
}
