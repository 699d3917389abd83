//! A whole run: the loop ([`Sim`]) driven by a controller of the controller crate through its
//! [`Device`] abstraction, from the first control sample to the end.
//!
//! plant -> sensor models -> [`Device::read`] -> [`control_step`] -> [`Device::apply`] -> actuator ->
//! plant. The controller sees nothing but [`flexlink_controller::Measurement`]s; the ground truth
//! goes to the metrics and, only when someone records, to the recorders.

use flexlink_controller::device::{control_step, Device};
use flexlink_controller::{Controller, Measurement, Real};

use super::controllers::{build_controller, cast_command};
use super::interrupt::Interrupt;
use super::metrics::Summary;
use super::sample::Recorder;
use super::scenario::{Loaded, Precision};
use super::sim::{Applied, RunError, Sim};

/// What a run hears from and tells its caller: stop requests (checked at every control sample) and
/// progress (the fraction of the run done, at every 1%).
#[derive(Default)]
pub struct Hooks<'a> {
    /// Stop requests.
    pub interrupt: Interrupt,
    /// Progress, when asked for.
    pub progress: Option<&'a mut dyn FnMut(f64)>,
}

impl<'a> Hooks<'a> {
    /// Hooks that stop when `interrupt` is set and report nothing.
    pub fn interruptible(interrupt: &Interrupt) -> Self {
        Self { interrupt: interrupt.clone(), progress: None }
    }

    /// The same, reporting progress to `progress`.
    pub fn with_progress(mut self, progress: &'a mut dyn FnMut(f64)) -> Self {
        self.progress = Some(progress);
        self
    }
}

/// The simulator's side of the device abstraction: the latest sensor outputs in, the command out.
struct SimDevice<F> {
    next: Measurement<F>,
    applied: Option<F>,
}

impl<F: Real> Device<F> for SimDevice<F> {
    type Error = core::convert::Infallible;
    fn read(&mut self) -> Result<Measurement<F>, Self::Error> {
        Ok(self.next)
    }
    fn apply(&mut self, u: F) -> Result<(), Self::Error> {
        self.applied = Some(u);
        Ok(())
    }
}

/// Result of a run.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The metrics.
    pub summary: Summary,
}

/// Runs a loaded scenario with the controller it names.
pub fn run(loaded: &Loaded, recorders: &mut [&mut dyn Recorder], hooks: Hooks) -> Result<RunOutcome, RunError> {
    match loaded.scenario.controller_precision {
        Precision::F32 => {
            let mut c = build_controller::<f32>(&loaded.scenario.controller).map_err(RunError::Controller)?;
            run_with(loaded, c.as_mut(), recorders, hooks)
        }
        Precision::F64 => {
            let mut c = build_controller::<f64>(&loaded.scenario.controller).map_err(RunError::Controller)?;
            run_with(loaded, c.as_mut(), recorders, hooks)
        }
    }
}

/// Runs a loaded scenario with a given controller, any implementation of the controller crate's
/// [`Controller`] (the simulator never looks inside it).
pub fn run_with<F: Real>(
    loaded: &Loaded,
    controller: &mut dyn Controller<F>,
    recorders: &mut [&mut dyn Recorder],
    mut hooks: Hooks,
) -> Result<RunOutcome, RunError> {
    let mut sim = Sim::new(loaded)?;
    let mut device = SimDevice { next: Measurement::default(), applied: None };
    let duration = loaded.scenario.duration_secs;
    let mut last_progress = 0.0;
    let mut weights = Vec::new();
    while let Some(obs) = sim.observation().copied() {
        if hooks.interrupt.is_requested() {
            return Err(RunError::Interrupted { time_secs: obs.t_secs });
        }
        device.next = obs.measurement();
        let cmd = match control_step(&mut device, controller, &loaded.scenario.reference, 0) {
            Ok(c) => c,
            Err(never) => match never {},
        };
        let u = device.applied.take().map_or(0.0, |u| u.to_f64());
        weights.clear();
        weights.extend(controller.weights().iter().map(|w| w.to_f64()));
        sim.apply(Applied { u, command: &cast_command(&cmd), weights: &weights }, recorders)?;
        let frac = obs.t_secs / duration;
        if frac - last_progress >= 0.01 {
            last_progress = frac;
            if let Some(p) = hooks.progress.as_mut() {
                p(frac);
            }
        }
    }
    Ok(RunOutcome { summary: sim.summary() })
}
