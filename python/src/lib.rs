//! Python bindings of flexlink (`import flexlink`): a thin layer over the library, one to one.
//!
//! - `load(path, set={...})`: a scenario, overrides as on the command line;
//! - `run(scenario, controller=None, mcap=None, csv=None)`: a closed-loop run, with the scenario's
//!   controller or a Python one, its every column as a NumPy array and its metrics;
//! - `Sim(scenario)`: the same loop, stepped from Python (`reset(seed)`, `step(u)`);
//! - `VecSim(scenario, K)`: K copies of it stepped in one call, scored for learning (the gym
//!   environments' core);
//! - `Estimator(scenario)`: the controller crate's estimators, as the scenario configures them;
//! - `linearize(scenario)`: the plant as a linear model (A, B, C, D), continuous and discrete;
//! - `sweep(...)`, `calibrate(...)`: studies, as tables and dicts.
//!
//! Errors are Python exceptions carrying flexlink's messages (file, key, reason); Ctrl-C stops a
//! long call with `KeyboardInterrupt`; every call starts with a stop request of its own.

use flexlink::closed_loop::linear::linearize as linear_model;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod lanes;
mod observation;
mod run;
mod scenario;
mod sim;
mod studies;
mod vector;

use observation::{Estimates, Estimator, Observation, Truth};
use run::RunResult;
use scenario::Scenario;
use sim::Sim;
use vector::VecSim;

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

pub(crate) fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

pub(crate) fn run_error(e: impl std::fmt::Display) -> PyErr {
    RunError::new_err(e.to_string())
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
    m.add_class::<VecSim>()?;
    m.add_function(wrap_pyfunction!(scenario::load, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    studies::register(m)?;
    Ok(())
}
