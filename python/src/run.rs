//! Runs from Python: `run(scenario, controller=..., mcap=, csv=)`, a Python controller in the loop,
//! the result as NumPy arrays, and long calls that Ctrl-C can stop.

use std::path::PathBuf;

use flexlink::closed_loop::interrupt::{Interrupt, Stop};
use flexlink::closed_loop::run::{run as run_scenario, run_with, Hooks};
use flexlink::closed_loop::scenario::{Loaded, Precision};
use flexlink::closed_loop::sim::RunError as SimError;
use flexlink::io::columns::{ColumnData, Columns};
use flexlink::io::error::IoError;
use flexlink::io::outputs::{OutputSpec, Outputs};
use flexlink::io::staged::Existing;
use flexlink_controller::frontend::Frontend;
use flexlink_controller::{Command, Controller, Measurement, Real, Reference, Status};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::observation::Observation;
use crate::scenario::Scenario;
use crate::{run_error, ControllerError, RunError};

/// A Python controller in the run loop: the scenario's estimators run on each sample (the
/// controller crate's, in its arithmetic), then the callable (or the object's `step`) gets an
/// `Observation` with the estimates and returns the command. An exception, or anything but a finite
/// number, stops the run at that sample.
pub(crate) struct PyController<'py, F> {
    pub(crate) py: Python<'py>,
    pub(crate) target: Bound<'py, PyAny>,
    pub(crate) frontend: Frontend<F>,
    pub(crate) error: Option<PyErr>,
    pub(crate) interrupt: Interrupt,
    pub(crate) last: Command<F>,
}

impl<'py, F: Real> PyController<'py, F> {
    fn fail(&mut self, t: f64, reason: String, cause: Option<PyErr>) -> Command<F> {
        let e = ControllerError::new_err(format!("at t = {t:.6} s the controller {reason}"));
        if let Some(c) = cause {
            e.set_cause(self.py, Some(c));
        }
        self.error = Some(e);
        self.interrupt.request(Stop::Caller);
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
        let obs = Observation::of(t, &m.cast(), None, &r.cast(), Some(est.into()), None);
        let value = match self.call(obs) {
            Ok(v) => v,
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(self.py) => {
                self.error = Some(e);
                self.interrupt.request(Stop::Interrupt);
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
        self.last = Command::bare(F::c(u), est);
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
pub(crate) struct RunResult {
    /// `{name: numpy.ndarray}`: `time_s`, and `topic.field` for every field of the run's topics
    /// (`reference.*`, `state.*` (the truth), `sensors.*`, `control.*`, `actuator.*`).
    pub(crate) columns: Py<PyDict>,
    /// The metrics, as `flexlink run --json` prints them.
    pub(crate) metrics: Py<PyDict>,
    /// `{name: [category, ...]}` for columns of codes (`control.status`).
    pub(crate) categories: Py<PyDict>,
    /// Control samples.
    pub(crate) samples: usize,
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

pub(crate) fn columns_dict<'py>(py: Python<'py>, cols: Columns) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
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

pub(crate) fn summary_dict<'py>(
    py: Python<'py>,
    s: &flexlink::closed_loop::metrics::Summary,
) -> PyResult<Bound<'py, PyDict>> {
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

/// The outputs a run asked for (`mcap`, `csv`), staged until the run has succeeded.
fn open_outputs(loaded: &Loaded, mcap: Option<PathBuf>, csv: Option<PathBuf>, existing: Existing) -> PyResult<Outputs> {
    let spec = OutputSpec { mcap, csv, existing, ..OutputSpec::default() };
    Outputs::open(loaded, &spec).map_err(io_error)
}

/// A file error as Python raises it: an existing output names the keyword that replaces it.
pub(crate) fn io_error(e: IoError) -> PyErr {
    match e {
        IoError::Exists { .. } => run_error(format!("{e}; pass force=True to overwrite it")),
        e => run_error(e),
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
pub(crate) fn run(
    py: Python<'_>,
    scenario: &Scenario,
    controller: Option<Bound<'_, PyAny>>,
    mcap: Option<PathBuf>,
    csv: Option<PathBuf>,
    force: bool,
    columns: bool,
) -> PyResult<RunResult> {
    let loaded = scenario.loaded.clone();
    let mut files = open_outputs(&loaded, mcap, csv, Existing::replace_if(force))?;
    let mut columns = Columns { keep: columns, ..Columns::default() };
    let interrupt = Interrupt::new();
    let (summary, failure) = match controller {
        None => {
            let hooks_interrupt = interrupt.clone();
            let result = interruptible(py, &interrupt, || {
                let mut recs = files.recorders();
                recs.push(&mut columns);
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
    files.commit().map_err(io_error)?;
    let (cols, cats) = columns_dict(py, columns)?;
    Ok(RunResult {
        samples: summary.samples as usize,
        metrics: summary_dict(py, &summary)?.unbind(),
        columns: cols.unbind(),
        categories: cats.unbind(),
    })
}

pub(crate) type Outcome = (Result<flexlink::closed_loop::metrics::Summary, SimError>, Option<PyErr>);

/// A run with a Python controller, on this thread (the controller needs the interpreter), the
/// interpreter's signals checked at every 1% of the run.
pub(crate) fn run_python<F: Real>(
    py: Python<'_>,
    loaded: &Loaded,
    target: Bound<'_, PyAny>,
    interrupt: &Interrupt,
    columns: &mut Columns,
    files: &mut Outputs,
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
            interrupt.request(Stop::Interrupt);
        }
    };
    let result = {
        let mut recs = files.recorders();
        recs.push(columns);
        run_with::<F>(loaded, &mut c, &mut recs, Hooks::interruptible(interrupt).with_progress(&mut progress))
    };
    let error = c.error.take().or_else(|| signal.borrow_mut().take());
    (result.map(|o| o.summary), error)
}

/// Runs `work` on a thread of its own while this one, detached from the interpreter, checks its
/// signals every 20 ms: Ctrl-C sets `interrupt` (the work stops at its next check) and is raised
/// as `KeyboardInterrupt` once the work has stopped.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    interrupt: &Interrupt,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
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
                    interrupt.request(Stop::Interrupt);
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
