//! The loop stepped from Python: `Sim(scenario)`, `reset(seed)`, `step(u)`.

use std::sync::Arc;

use flexlink::closed_loop::scenario::Loaded;
use flexlink::closed_loop::sim::Sim as LoopSim;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::observation::Observation;
use crate::run::summary_dict;
use crate::run_error;
use crate::scenario::Scenario;

/// The closed loop stepped from Python: `reset(seed)` returns the first control sample's
/// `Observation`, `step(u)` applies a command and returns the next one (`None` at the end).
#[pyclass(module = "flexlink", unsendable)]
pub(crate) struct Sim {
    pub(crate) sim: LoopSim<Arc<Loaded>>,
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
