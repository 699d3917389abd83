//! Studies from Python: sweeps (and Monte Carlo) as tables of arrays, calibration as a dict.

use std::path::PathBuf;

use flexlink::closed_loop::interrupt::Interrupt;
use flexlink::closed_loop::metrics::COLUMNS;
use flexlink::closed_loop::overrides::ELEMENTS_KEY;
use flexlink::studies::calibrate::{
    calibrate as fit_logs, CostKind, FitParam, Options, Span, Target, DEFAULT_WINDOW_SECS,
};
use flexlink::studies::monte_carlo::{monte_carlo, Jitter};
use flexlink::studies::sweep::{check_points, grid, run_points, Axis};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::run::interruptible;
use crate::scenario::overrides;
use crate::{run_error, scenario_error};

/// A Python value as a TOML literal for a sweep's axis.
fn literal(v: &Bound<'_, PyAny>) -> PyResult<String> {
    let d = PyDict::new(v.py());
    d.set_item("k", v)?;
    let o = overrides(Some(&d))?;
    Ok(o[0].value_text())
}

/// A sweep (or, with `runs` and `jitter`, a Monte Carlo) of `scenario`: the grid of `elements` and
/// `set={key: [values]}`, each point run in parallel on `jobs` threads. Every point's overrides are
/// checked before the first run. Returns the table as a dict of columns: `index`, one per key (as
/// TOML literals), `elements`, the metrics (NaN where a point failed), and `error` (None or why).
#[pyfunction]
#[allow(clippy::too_many_arguments, reason = "Python keyword arguments")]
#[pyo3(signature = (scenario, elements = None, set = None, runs = 1, jitter = None, seed = 1, jobs = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    elements: Option<Vec<usize>>,
    set: Option<&Bound<'py, PyDict>>,
    runs: usize,
    jitter: Option<&Bound<'py, PyDict>>,
    seed: u64,
    jobs: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut axes = Vec::new();
    if let Some(e) = elements {
        let values = e.iter().map(|n| n.to_string()).collect();
        axes.push(Axis::new(ELEMENTS_KEY, values).map_err(scenario_error)?);
    }
    if let Some(set) = set {
        for (k, vs) in set.iter() {
            let key: String = k.extract()?;
            let values = vs.try_iter()?.map(|v| literal(&v?)).collect::<PyResult<Vec<_>>>()?;
            axes.push(Axis::new(&key, values).map_err(scenario_error)?);
        }
    }
    let mut jitters = Vec::new();
    if let Some(j) = jitter {
        for (k, pct) in j.iter() {
            let (key, pct): (String, f64) = (k.extract()?, pct.extract()?);
            jitters.push(Jitter::new(&key, pct).map_err(scenario_error)?);
        }
    }
    let base = std::fs::read_to_string(&scenario)
        .map_err(|e| scenario_error(format!("{}: cannot read: {e}", scenario.display())))?;
    let g = grid(&axes).map_err(scenario_error)?;
    let points = if jitters.is_empty() {
        g
    } else {
        monte_carlo(&base, g, &jitters, runs.max(2), seed).map_err(scenario_error)?
    };
    check_points(&scenario, &points).map_err(scenario_error)?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let interrupt = Interrupt::new();
    let rows = interruptible(py, &interrupt, || run_points(&scenario, points, None, jobs, None, &interrupt, &|| {}))?
        .map_err(run_error)?;
    let d = PyDict::new(py);
    d.set_item("index", PyArray1::from_vec(py, rows.iter().map(|r| r.index as u64).collect()))?;
    if let Some(first) = rows.first() {
        for (i, (key, _)) in first.overrides.iter().enumerate() {
            let values: Vec<String> = rows.iter().map(|r| r.overrides[i].1.clone()).collect();
            d.set_item(key, PyList::new(py, values)?)?;
        }
    }
    d.set_item(
        "elements",
        PyArray1::from_vec(py, rows.iter().map(|r| r.elements.map_or(f64::NAN, |n| n as f64)).collect()),
    )?;
    for m in COLUMNS {
        let (name, metric) = (m.name, m.of);
        let v: Vec<f64> = rows.iter().map(|r| r.summary.as_ref().map_or(f64::NAN, metric)).collect();
        d.set_item(name, PyArray1::from_vec(py, v))?;
    }
    d.set_item("error", PyList::new(py, rows.iter().map(|r| r.error.clone()))?)?;
    Ok(d)
}

/// Fits scenario parameters to logged experiments (`flexlink calibrate`): `targets` and `validate`
/// are `(scenario, log)` pairs, `fit` is `{key: (lo, hi)}`, `cost` one of `windows`, `closed-loop`,
/// `both`, `law`. Returns the calibration (fitted values, identifiability, fits and predictions)
/// as a dict.
#[pyfunction]
#[allow(clippy::too_many_arguments, reason = "Python keyword arguments")]
#[pyo3(signature = (targets, fit, cost = "windows", window_secs = DEFAULT_WINDOW_SECS, validate = Vec::new(),
    fit_span = None, validate_span = None, starts = Options::default().starts, max_evals = Options::default().max_evals,
    budget_secs = Options::default().budget_secs, draws = Options::default().draws, set = None,
    deflection_weight = Options::default().deflection_weight, spectral_weight = Options::default().spectral_weight,
    chatter_span = None))]
pub fn calibrate<'py>(
    py: Python<'py>,
    targets: Vec<(PathBuf, PathBuf)>,
    fit: &Bound<'py, PyDict>,
    cost: &str,
    window_secs: f64,
    validate: Vec<(PathBuf, PathBuf)>,
    fit_span: Option<(f64, f64)>,
    validate_span: Option<(f64, f64)>,
    starts: usize,
    max_evals: usize,
    budget_secs: f64,
    draws: usize,
    set: Option<&Bound<'py, PyDict>>,
    deflection_weight: f64,
    spectral_weight: f64,
    chatter_span: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyAny>> {
    let fixed = overrides(set)?;
    let load = |(s, l): &(PathBuf, PathBuf)| -> PyResult<Target> {
        let mut t = Target::load(s, l).map_err(scenario_error)?;
        t.fixed = fixed.clone();
        Ok(t)
    };
    let targets = targets.iter().map(load).collect::<PyResult<Vec<_>>>()?;
    let held_out = validate.iter().map(load).collect::<PyResult<Vec<_>>>()?;
    let mut params = Vec::new();
    for (k, range) in fit.iter() {
        let (key, (lo, hi)): (String, (f64, f64)) = (k.extract()?, range.extract()?);
        params.push(FitParam::new(&key, lo, hi).map_err(scenario_error)?);
    }
    let cost = CostKind::named(cost, window_secs).map_err(scenario_error)?;
    let span = |s: Option<(f64, f64)>| -> PyResult<Span> {
        match s {
            None => Ok(Span::ALL),
            Some((a, b)) => Span::new(a, b).map_err(scenario_error),
        }
    };
    let options = Options {
        cost,
        starts,
        max_evals,
        budget_secs,
        fit_span: span(fit_span)?,
        validate_span: span(validate_span)?,
        draws,
        deflection_weight,
        spectral_weight,
        chatter_span: chatter_span.map(|s| span(Some(s))).transpose()?,
    };
    let interrupt = Interrupt::new();
    let c = interruptible(py, &interrupt, || fit_logs(&targets, &params, &held_out, &options, &interrupt, &|_, _| {}))?
        .map_err(run_error)?;
    let text = serde_json::to_string(&c).map_err(run_error)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The command's chatter of a record (flexlink's one definition, `closed_loop::metrics::chatter`):
/// the command `u` at times `time` (s, any clock) held on a 1 kHz grid over `span` (`(from, to)` in
/// seconds from the first sample; the whole record when `None`), less its 50-ms centred moving mean;
/// the residual's RMS, its Welch density and the density's peak between 5 and 60 Hz. Returns a dict
/// (`rms_u`, `peak_hz`, `freq_hz`, `psd`), or `None` where the span holds too few samples.
#[pyfunction]
#[pyo3(signature = (time, u, span = None))]
pub fn chatter<'py>(
    py: Python<'py>,
    time: Vec<f64>,
    u: Vec<f64>,
    span: Option<(f64, f64)>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    if time.len() != u.len() {
        return Err(scenario_error(format!("time has {} samples and u {}: they must match", time.len(), u.len())));
    }
    if time.iter().any(|t| !t.is_finite()) || time.windows(2).any(|w| w[1] < w[0]) {
        return Err(scenario_error("time must be finite and never decrease"));
    }
    let span = match span {
        None => Span::ALL,
        Some((a, b)) => Span::new(a, b).map_err(scenario_error)?,
    };
    let Some(c) = flexlink::closed_loop::metrics::chatter(&time, &u, span) else { return Ok(None) };
    let d = PyDict::new(py);
    d.set_item("rms_u", c.rms_u)?;
    d.set_item("peak_hz", c.peak_hz)?;
    d.set_item("freq_hz", PyArray1::from_vec(py, c.freq_hz))?;
    d.set_item("psd", PyArray1::from_vec(py, c.psd))?;
    Ok(Some(d))
}

/// Adds the studies to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(chatter, m)?)?;
    Ok(())
}
