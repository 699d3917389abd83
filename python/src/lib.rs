//! Python bindings of flexlink (`import flexlink`): a thin layer over the library, one to one.
//!
//! - `load(path, set={...})`: a scenario, overrides as on the command line;
//! - `run(scenario, controller=None, mcap=None, csv=None)`: a closed-loop run, with the scenario's
//!   controller or a Python one, its every column as a NumPy array and its metrics;
//! - `Sim(scenario)`: the same loop, stepped from Python (`reset(seed)`, `step(u)`);
//! - `Estimator(scenario)`: the controller crate's estimators, as the scenario configures them;
//! - `linearize(scenario)`: the plant as a linear model (A, B, C, D), continuous and discrete;
//! - `sweep(...)`, `calibrate(...)`: studies, as tables and dicts.
//!
//! Errors are Python exceptions carrying flexlink's messages (file, key, reason); Ctrl-C stops a
//! long call with `KeyboardInterrupt`; every call starts with a stop request of its own.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use flexlink::closed_loop::interrupt::Interrupt;
use flexlink::closed_loop::linear::linearize as linear_model;
use flexlink::closed_loop::overrides::Override;
use flexlink::closed_loop::run::{run as run_scenario, run_with, Hooks};
use flexlink::closed_loop::sample::Recorder;
use flexlink::closed_loop::scenario::{Loaded, Precision};
use flexlink::closed_loop::sim::{Observation as SimObservation, RunError as SimError, Sim as LoopSim};
use flexlink::io::columns::{ColumnData, Columns};
use flexlink::io::csv::CsvRecorder;
use flexlink::io::mcap::{McapRecorder, RunInfo};
use flexlink::io::scenario_file::load_with;
use flexlink::io::staged::Existing;
use flexlink_controller::frontend::{Estimates as CrateEstimates, Frontend};
use flexlink_controller::{Command, Controller, Measurement, Real, Reference, Status, Terms};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

create_exception!(
    _flexlink,
    FlexlinkError,
    PyException,
    "An error of flexlink's: its message names the file, key or time and the reason."
);
create_exception!(_flexlink, ScenarioError, FlexlinkError, "A scenario (or an override of it) was refused.");
create_exception!(_flexlink, RunError, FlexlinkError, "A run could not go on (it diverged, a recorder failed).");
create_exception!(
    _flexlink,
    ControllerError,
    FlexlinkError,
    "A Python controller failed or returned something that is not a finite number."
);

fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

fn run_error(e: impl std::fmt::Display) -> PyErr {
    RunError::new_err(e.to_string())
}

/// A scenario, checked and resolved against its files: what `flexlink.run` and `flexlink.Sim` take.
#[pyclass(frozen, module = "flexlink")]
struct Scenario {
    loaded: Arc<Loaded>,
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

/// `set={key: value}` as overrides: numbers, booleans and strings.
fn overrides(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Override>> {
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

fn toml_quoted(s: &str) -> String {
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
fn load(path: PathBuf, set: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
    let o = overrides(set)?;
    let loaded = load_with(&path, &o).map_err(scenario_error)?;
    Ok(Scenario { loaded: Arc::new(loaded) })
}

/// The state estimate a controller works from.
#[pyclass(frozen, module = "flexlink", get_all)]
#[derive(Clone, Copy)]
struct Estimates {
    /// Sample time used (s).
    dt_secs: f64,
    /// Hub angle after the input filter (rad).
    theta_rad: f64,
    /// Hub rate (rad/s).
    theta_dot_radps: f64,
    /// Hub acceleration (rad/s^2).
    theta_ddot_radps2: f64,
    /// Tip acceleration after the input filter (m/s^2).
    tip_accel_mps2: f64,
    /// Elastic angle (rad).
    phi_rad: f64,
    /// Elastic rate (rad/s).
    phi_dot_radps: f64,
    /// Elastic acceleration (rad/s^2).
    phi_ddot_radps2: f64,
}

impl<F: Real> From<CrateEstimates<F>> for Estimates {
    fn from(e: CrateEstimates<F>) -> Self {
        Self {
            dt_secs: e.dt_secs.to_f64(),
            theta_rad: e.theta_rad.to_f64(),
            theta_dot_radps: e.theta_dot_radps.to_f64(),
            theta_ddot_radps2: e.theta_ddot_radps2.to_f64(),
            tip_accel_mps2: e.tip_accel_mps2.to_f64(),
            phi_rad: e.phi_rad.to_f64(),
            phi_dot_radps: e.phi_dot_radps.to_f64(),
            phi_ddot_radps2: e.phi_ddot_radps2.to_f64(),
        }
    }
}

#[pymethods]
impl Estimates {
    fn __repr__(&self) -> String {
        format!(
            "Estimates(theta_rad={}, theta_dot_radps={}, theta_ddot_radps2={}, tip_accel_mps2={})",
            self.theta_rad, self.theta_dot_radps, self.theta_ddot_radps2, self.tip_accel_mps2
        )
    }
}

/// The plant's truth at a sample: for the user, never for the controller.
#[pyclass(frozen, module = "flexlink", get_all)]
#[derive(Clone, Copy)]
struct Truth {
    /// Hub angle (rad).
    hub_angle_rad: f64,
    /// Hub rate (rad/s).
    hub_rate_radps: f64,
    /// Tip deflection (m).
    tip_deflection_m: f64,
    /// Tangential acceleration at the accelerometer (m/s^2).
    tip_accel_mps2: f64,
}

/// One control sample: what the hardware gives the controller, the reference at its time, the
/// estimates (when a controller's estimators ran on it) and the truth (in a `Sim`).
#[pyclass(frozen, module = "flexlink", get_all)]
struct Observation {
    /// Simulation time (s).
    t_secs: f64,
    /// The measurement's timestamp (us).
    timestamp_us: u64,
    /// The encoder's angle (rad).
    hub_angle_rad: f64,
    /// The accelerometer's reading (m/s^2).
    tip_accel_mps2: f64,
    /// The encoder's count (in a `Sim`; a controller gets the angle only).
    encoder_count: Option<i64>,
    /// The accelerometer's 12-bit counts (in a `Sim`).
    accel_counts: Option<i16>,
    /// The reference: angle (rad).
    reference_rad: f64,
    /// Its rate (rad/s).
    reference_radps: f64,
    /// Its acceleration (rad/s^2).
    reference_radps2: f64,
    /// Its jerk (rad/s^3).
    reference_radps3: f64,
    /// The estimates the scenario's estimators made of this sample, when they ran.
    estimates: Option<Estimates>,
    /// The truth, in a `Sim`.
    truth: Option<Truth>,
}

impl Observation {
    fn of(
        t_secs: f64,
        m: &Measurement<f64>,
        counts: Option<(i64, i16)>,
        r: &Reference<f64>,
        estimates: Option<Estimates>,
        truth: Option<Truth>,
    ) -> Self {
        Self {
            t_secs,
            timestamp_us: m.timestamp_us,
            hub_angle_rad: m.hub_angle_rad,
            tip_accel_mps2: m.tip_accel_mps2,
            encoder_count: counts.map(|c| c.0),
            accel_counts: counts.map(|c| c.1),
            reference_rad: r.pos_rad,
            reference_radps: r.vel_radps,
            reference_radps2: r.acc_radps2,
            reference_radps3: r.jerk_radps3,
            estimates,
            truth,
        }
    }

    fn from_sim(o: &SimObservation) -> Self {
        let t = o.truth;
        Self::of(
            o.t_secs,
            &o.measurement::<f64>(),
            Some((o.sensors.encoder_count, o.sensors.accel_counts)),
            &o.reference,
            None,
            Some(Truth {
                hub_angle_rad: t.hub_angle_rad,
                hub_rate_radps: t.hub_rate_radps,
                tip_deflection_m: t.tip_deflection_m,
                tip_accel_mps2: t.tip_accel_mps2,
            }),
        )
    }
}

#[pymethods]
impl Observation {
    fn __repr__(&self) -> String {
        format!(
            "Observation(t_secs={}, hub_angle_rad={}, tip_accel_mps2={}, reference_rad={})",
            self.t_secs, self.hub_angle_rad, self.tip_accel_mps2, self.reference_rad
        )
    }
}

/// A Python controller in the run loop: the scenario's estimators run on each sample (the
/// controller crate's, in its arithmetic), then the callable (or the object's `step`) gets an
/// `Observation` with the estimates and returns the command. An exception, or anything but a finite
/// number, stops the run at that sample.
struct PyController<'py, F> {
    py: Python<'py>,
    target: Bound<'py, PyAny>,
    frontend: Frontend<F>,
    error: Option<PyErr>,
    interrupt: Interrupt,
    last: Command<F>,
}

impl<'py, F: Real> PyController<'py, F> {
    fn fail(&mut self, t: f64, reason: String, cause: Option<PyErr>) -> Command<F> {
        let e = ControllerError::new_err(format!("at t = {t:.6} s the controller {reason}"));
        if let Some(c) = cause {
            e.set_cause(self.py, Some(c));
        }
        self.error = Some(e);
        self.interrupt.request(0);
        self.last
    }

    fn call(&self, obs: Observation) -> PyResult<Bound<'py, PyAny>> {
        self.target.call1((Py::new(self.py, obs)?,))
    }
}

impl<F: Real> Controller<F> for PyController<'_, F> {
    fn step(&mut self, m: &Measurement<F>, r: &Reference<F>) -> Command<F> {
        if self.error.is_some() {
            return self.last;
        }
        let est = match self.frontend.accept(m, r) {
            Ok(e) => e,
            Err(why) => return Command { status: Status::Rejected(why), ..self.last },
        };
        let t = m.timestamp_us as f64 * 1e-6;
        let m64 = Measurement {
            timestamp_us: m.timestamp_us,
            hub_angle_rad: m.hub_angle_rad.to_f64(),
            tip_accel_mps2: m.tip_accel_mps2.to_f64(),
        };
        let r64 = Reference {
            pos_rad: r.pos_rad.to_f64(),
            vel_radps: r.vel_radps.to_f64(),
            acc_radps2: r.acc_radps2.to_f64(),
            jerk_radps3: r.jerk_radps3.to_f64(),
        };
        let obs = Observation::of(t, &m64, None, &r64, Some(est.into()), None);
        let value = match self.call(obs) {
            Ok(v) => v,
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(self.py) => {
                self.error = Some(e);
                self.interrupt.request(2);
                return self.last;
            }
            Err(e) => {
                let what = e.get_type(self.py).name().map_or_else(|_| "an exception".into(), |n| n.to_string());
                return self.fail(t, format!("raised {what}: {e}"), Some(e));
            }
        };
        let u = if value.is_none() {
            return self.fail(t, "returned None; expected a finite number".into(), None);
        } else if value.cast::<pyo3::types::PyBool>().is_ok() {
            return self.fail(t, "returned a bool; expected a finite number".into(), None);
        } else {
            match value.extract::<f64>() {
                Ok(u) if u.is_finite() => u,
                Ok(u) => return self.fail(t, format!("returned {u}; expected a finite number"), None),
                Err(_) => {
                    let repr = value.repr().map_or_else(|_| "a value".into(), |r| r.to_string());
                    let ty = value.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string());
                    return self.fail(t, format!("returned {repr} ({ty}); expected a finite number"), None);
                }
            }
        };
        self.last = Command {
            u: F::c(u),
            u_unlimited: F::c(u),
            saturated: false,
            status: Status::Ok,
            terms: Terms { estimates: est, ..Terms::default() },
        };
        self.last
    }

    fn reset(&mut self) {
        self.frontend.reset();
        self.last = Command::default();
    }
}

/// A closed-loop run's result: every column as an array, the metrics, the categories of text
/// columns.
#[pyclass(frozen, module = "flexlink", get_all)]
struct RunResult {
    /// `{name: numpy.ndarray}`: `time_s`, and `topic.field` for every field of the run's topics
    /// (`reference.*`, `state.*` (the truth), `sensors.*`, `control.*`, `actuator.*`).
    columns: Py<PyDict>,
    /// The metrics, as `flexlink run --json` prints them.
    metrics: Py<PyDict>,
    /// `{name: [category, ...]}` for columns of codes (`control.status`).
    categories: Py<PyDict>,
    /// Control samples.
    samples: usize,
}

#[pymethods]
impl RunResult {
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.columns.bind(py).get_item(name)?.ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!("{name:?}: not a column; see result.columns.keys()"))
        })
    }
    fn keys<'py>(&self, py: Python<'py>) -> Bound<'py, PyList> {
        self.columns.bind(py).keys()
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        let itae = self.metrics.bind(py).get_item("itae").ok().flatten().map_or_else(String::new, |v| v.to_string());
        format!("RunResult({} samples, {} columns, itae={itae})", self.samples, self.columns.bind(py).len())
    }
}

fn columns_dict<'py>(py: Python<'py>, cols: Columns) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let (d, cats) = (PyDict::new(py), PyDict::new(py));
    let n = cols.samples;
    for (name, data) in cols.columns {
        match data {
            ColumnData::Numbers(v) => d.set_item(&name, PyArray1::from_vec(py, v))?,
            ColumnData::Rows { width, values } => {
                let a = Array2::from_shape_vec((n, width), values).map_err(run_error)?;
                d.set_item(&name, a.into_pyarray(py))?
            }
            ColumnData::Categories { codes, categories } => {
                d.set_item(&name, PyArray1::from_vec(py, codes))?;
                cats.set_item(&name, categories)?;
            }
        }
    }
    Ok((d, cats))
}

fn summary_dict<'py>(py: Python<'py>, s: &flexlink::closed_loop::metrics::Summary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v = serde_json::to_value(s).map_err(run_error)?;
    if let Some(obj) = v.as_object() {
        for (k, x) in obj {
            match x.as_u64() {
                Some(i) if k == "samples" => d.set_item(k, i)?,
                _ => d.set_item(k, x.as_f64().unwrap_or(f64::NAN))?,
            }
        }
    }
    Ok(d)
}

/// The recorders a run asked for, staged until the run has succeeded.
struct Files {
    mcap: Option<McapRecorder>,
    csv: Option<CsvRecorder>,
}

impl Files {
    fn open(loaded: &Loaded, mcap: Option<&Path>, csv: Option<&Path>, existing: Existing) -> PyResult<Self> {
        let file = loaded.file.display().to_string();
        let info = RunInfo::of(loaded, &file);
        let mcap = mcap
            .map(|p| McapRecorder::create(p, existing, &loaded.model, &info, loaded.scenario.output.scene_hz))
            .transpose()
            .map_err(|e| run_error(format!("{e:#}")))?;
        let csv = csv.map(|p| CsvRecorder::create(p, existing)).transpose().map_err(|e| run_error(format!("{e:#}")))?;
        Ok(Self { mcap, csv })
    }

    fn commit(self) -> PyResult<()> {
        if let Some(m) = self.mcap {
            m.finish().map_err(|e| run_error(format!("{e:#}")))?;
        }
        if let Some(c) = self.csv {
            c.finish().map_err(|e| run_error(format!("{e:#}")))?;
        }
        Ok(())
    }
}

/// A closed-loop run of `scenario`: with its own controller, or with `controller`, a callable (or an
/// object with a `step` method) called at every control sample with an `Observation` (the encoder
/// and accelerometer as the hardware gives them, the reference, and `estimates` from the scenario's
/// estimators) and returning the command. `mcap` and `csv` name files to write (refused if they
/// exist, unless `force`); nothing is written if the run fails. With `columns=False` only the
/// metrics are kept (a faster run for sweeps of your own). Returns a `RunResult`.
#[pyfunction]
#[pyo3(signature = (scenario, controller = None, mcap = None, csv = None, force = false, columns = true))]
#[allow(clippy::fn_params_excessive_bools, clippy::too_many_arguments, reason = "Python keyword arguments")]
fn run(
    py: Python<'_>,
    scenario: &Scenario,
    controller: Option<Bound<'_, PyAny>>,
    mcap: Option<PathBuf>,
    csv: Option<PathBuf>,
    force: bool,
    columns: bool,
) -> PyResult<RunResult> {
    let loaded = scenario.loaded.clone();
    let mut files = Files::open(&loaded, mcap.as_deref(), csv.as_deref(), Existing::replace_if(force))?;
    let mut columns = Columns { keep: columns, ..Columns::default() };
    let interrupt = Interrupt::new();
    let (summary, failure) = match controller {
        None => {
            let hooks_interrupt = interrupt.clone();
            let result = interruptible(py, &interrupt, || {
                let mut recs: Vec<&mut dyn Recorder> = vec![&mut columns];
                if let Some(m) = files.mcap.as_mut() {
                    recs.push(m);
                }
                if let Some(c) = files.csv.as_mut() {
                    recs.push(c);
                }
                run_scenario(&loaded, &mut recs, Hooks::interruptible(&hooks_interrupt))
            })?;
            (result.map(|o| o.summary), None)
        }
        Some(target) => match loaded.scenario.controller_precision {
            Precision::F32 => run_python::<f32>(py, &loaded, target, &interrupt, &mut columns, &mut files),
            Precision::F64 => run_python::<f64>(py, &loaded, target, &interrupt, &mut columns, &mut files),
        },
    };
    if let Some(e) = failure {
        return Err(e);
    }
    let summary = match summary {
        Ok(s) => s,
        Err(SimError::Interrupted { .. }) => return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted")),
        Err(e) => return Err(run_error(format!("{}: {e}", loaded.file.display()))),
    };
    files.commit()?;
    let (cols, cats) = columns_dict(py, columns)?;
    Ok(RunResult {
        samples: summary.samples as usize,
        metrics: summary_dict(py, &summary)?.unbind(),
        columns: cols.unbind(),
        categories: cats.unbind(),
    })
}

type Outcome = (Result<flexlink::closed_loop::metrics::Summary, SimError>, Option<PyErr>);

/// A run with a Python controller, on this thread (the controller needs the interpreter), the
/// interpreter's signals checked at every 1% of the run.
fn run_python<F: Real>(
    py: Python<'_>,
    loaded: &Loaded,
    target: Bound<'_, PyAny>,
    interrupt: &Interrupt,
    columns: &mut Columns,
    files: &mut Files,
) -> Outcome {
    if let Ok(true) = target.hasattr("reset") {
        if let Err(e) = target.call_method0("reset") {
            return (Err(SimError::Interrupted { time_secs: 0.0 }), Some(e));
        }
    }
    // An object with a `step` method, or a callable.
    let target = match target.getattr("step") {
        Ok(step) if step.is_callable() => step,
        _ => target,
    };
    let mut c = PyController::<F> {
        py,
        target,
        frontend: Frontend::new(loaded.scenario.controller.estimator()),
        error: None,
        interrupt: interrupt.clone(),
        last: Command::default(),
    };
    let signal: std::cell::RefCell<Option<PyErr>> = Default::default();
    let mut progress = |_f: f64| {
        if let Err(e) = py.check_signals() {
            *signal.borrow_mut() = Some(e);
            interrupt.request(2);
        }
    };
    let result = {
        let mut recs: Vec<&mut dyn Recorder> = vec![columns];
        if let Some(m) = files.mcap.as_mut() {
            recs.push(m);
        }
        if let Some(csv) = files.csv.as_mut() {
            recs.push(csv);
        }
        run_with::<F>(loaded, &mut c, &mut recs, Hooks::interruptible(interrupt).with_progress(&mut progress))
    };
    let error = c.error.take().or_else(|| signal.borrow_mut().take());
    (result.map(|o| o.summary), error)
}

/// Runs `work` on a thread of its own while this one, detached from the interpreter, checks its
/// signals every 20 ms: Ctrl-C sets `interrupt` (the work stops at its next check) and is raised
/// as `KeyboardInterrupt` once the work has stopped.
fn interruptible<T: Send>(py: Python<'_>, interrupt: &Interrupt, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    use std::sync::{Condvar, Mutex};
    let finished = (Mutex::new(false), Condvar::new());
    std::thread::scope(|s| {
        let h = s.spawn(|| {
            let out = work();
            if let Ok(mut done) = finished.0.lock() {
                *done = true;
                finished.1.notify_all();
            }
            out
        });
        let mut pending: Option<PyErr> = None;
        loop {
            let done = py.detach(|| {
                let Ok(g) = finished.0.lock() else { return true };
                finished
                    .1
                    .wait_timeout_while(g, std::time::Duration::from_millis(20), |d| !*d)
                    .map_or(true, |(g, _)| *g)
            });
            if done {
                break;
            }
            if pending.is_none() {
                if let Err(e) = py.check_signals() {
                    interrupt.request(2);
                    pending = Some(e);
                }
            }
        }
        let out = h.join().map_err(|_| RunError::new_err("the run's thread panicked (a bug in flexlink)"))?;
        match pending {
            Some(e) => Err(e),
            None => Ok(out),
        }
    })
}

/// The closed loop stepped from Python: `reset(seed)` returns the first control sample's
/// `Observation`, `step(u)` applies a command and returns the next one (`None` at the end).
#[pyclass(module = "flexlink", unsendable)]
struct Sim {
    sim: LoopSim<Arc<Loaded>>,
}

#[pymethods]
impl Sim {
    #[new]
    fn new(scenario: &Scenario) -> PyResult<Self> {
        Ok(Self { sim: LoopSim::new(scenario.loaded.clone()).map_err(run_error)? })
    }

    /// Starts over from rest with `seed` (the scenario's when None); the same seed gives the same
    /// run. Returns the first observation.
    #[pyo3(signature = (seed = None))]
    fn reset(&mut self, seed: Option<u64>) -> PyResult<Option<Observation>> {
        let obs = self.sim.reset(seed).map_err(run_error)?;
        Ok(obs.as_ref().map(Observation::from_sim))
    }

    /// Applies command `u` at the current sample and runs to the next; `None` once the run has
    /// ended.
    fn step(&mut self, u: f64) -> PyResult<Option<Observation>> {
        let obs = self.sim.step(u).map_err(run_error)?;
        Ok(obs.as_ref().map(Observation::from_sim))
    }

    /// The sample waiting for a command, `None` at the end.
    #[getter]
    fn observation(&self) -> Option<Observation> {
        self.sim.observation().map(Observation::from_sim)
    }

    /// The metrics so far, as `run` gives them.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        summary_dict(py, &self.sim.summary())
    }
}

enum AnyFrontend {
    F32(Frontend<f32>),
    F64(Frontend<f64>),
}

/// The controller crate's estimators as the scenario's controller configures them (input filters,
/// differentiators, elastic estimator), in its arithmetic: `update(observation)` gives `Estimates`.
#[pyclass(module = "flexlink")]
struct Estimator {
    frontend: AnyFrontend,
}

#[pymethods]
impl Estimator {
    #[new]
    fn new(scenario: &Scenario) -> Self {
        let p = scenario.loaded.scenario.controller.estimator();
        let frontend = match scenario.loaded.scenario.controller_precision {
            Precision::F32 => AnyFrontend::F32(Frontend::new(p)),
            Precision::F64 => AnyFrontend::F64(Frontend::new(p)),
        };
        Self { frontend }
    }

    /// The estimates of one observation (its timestamp, angle and acceleration); a sample refused
    /// (non-finite, not after the last) raises.
    fn update(&mut self, obs: &Observation) -> PyResult<Estimates> {
        fn up<F: Real>(f: &mut Frontend<F>, o: &Observation) -> PyResult<Estimates> {
            let m = Measurement {
                timestamp_us: o.timestamp_us,
                hub_angle_rad: F::c(o.hub_angle_rad),
                tip_accel_mps2: F::c(o.tip_accel_mps2),
            };
            f.update(&m).map(Estimates::from).map_err(|why| {
                ControllerError::new_err(format!("at t = {:.6} s the sample was refused: {why:?}", o.t_secs))
            })
        }
        match &mut self.frontend {
            AnyFrontend::F32(f) => up(f, obs),
            AnyFrontend::F64(f) => up(f, obs),
        }
    }

    /// Forgets every state.
    fn reset(&mut self) {
        match &mut self.frontend {
            AnyFrontend::F32(f) => f.reset(),
            AnyFrontend::F64(f) => f.reset(),
        }
    }
}

fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> PyResult<Bound<'py, PyAny>> {
    let rows: Vec<f64> = (0..m.nrows()).flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)])).collect();
    let a = Array2::from_shape_vec((m.nrows(), m.ncols()), rows).map_err(run_error)?;
    Ok(a.into_pyarray(py).into_any())
}

/// The plant's linear model (`flexlink linearize`): a dict with `A`, `B`, `C`, `D` (continuous),
/// `Ad`, `Bd`, `Cd`, `Dd` (ZOH at the control period), `dt`, and the names of `states`, `inputs`,
/// `outputs`.
#[pyfunction]
fn linearize<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<Bound<'py, PyDict>> {
    let m = linear_model(&scenario.loaded).map_err(run_error)?;
    let d = PyDict::new(py);
    let (c, z) = (&m.continuous, &m.discrete);
    for (name, x) in
        [("A", &c.a), ("B", &c.b), ("C", &c.c), ("D", &c.d), ("Ad", &z.a), ("Bd", &z.b), ("Cd", &z.c), ("Dd", &z.d)]
    {
        d.set_item(name, matrix(py, x)?)?;
    }
    d.set_item("dt", m.dt_secs)?;
    d.set_item("states", m.states)?;
    d.set_item("inputs", m.inputs)?;
    d.set_item("outputs", m.outputs)?;
    Ok(d)
}

mod studies;

#[pymodule]
fn _flexlink(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FlexlinkError", py.get_type::<FlexlinkError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("ControllerError", py.get_type::<ControllerError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<Observation>()?;
    m.add_class::<Estimates>()?;
    m.add_class::<Truth>()?;
    m.add_class::<RunResult>()?;
    m.add_class::<Sim>()?;
    m.add_class::<Estimator>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    studies::register(m)?;
    Ok(())
}
