//! A whole run: the loop ([`Sim`]) driven by a controller of the controller crate through its
//! [`Device`] abstraction, from the first control sample to the end.
//!
//! plant -> sensor models -> [`Device::read`] -> [`control_step`] -> [`Device::apply`] -> actuator ->
//! plant. The controller sees nothing but [`flexlink_controller::Measurement`]s; the ground truth
//! goes to the metrics and, only when someone records, to the recorders.

use flexlink_controller::device::{control_step, Device};
use flexlink_controller::estimators::EstimatorParams;
use flexlink_controller::frontend::Frontend;
use flexlink_controller::{Command, Controller, ControllerSpec, Estimates, Measurement, Real, Trajectory};

use super::controllers::build_controller;
use super::interrupt::Interrupt;
use super::metrics::Summary;
use super::runlog::RunLog;
use super::sample::Recorder;
use super::scenario::{Loaded, Precision};
use super::sim::{Applied, Observation, RunError, Sim};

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

/// The simulator's side of the device abstraction: the latest sensor outputs in; the command it
/// applies is the one `control_step` returns, which the loop takes from there.
struct SimDevice<F> {
    next: Measurement<F>,
}

impl<F: Real> Device<F> for SimDevice<F> {
    type Error = core::convert::Infallible;
    fn read(&mut self) -> Result<Measurement<F>, Self::Error> {
        Ok(self.next)
    }
    fn apply(&mut self, _u: F) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Result of a run.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The metrics.
    pub summary: Summary,
}

/// Runs a loaded scenario with the controller it names (an open-loop scenario plays its replayed
/// log's command, [`LogPlayer`]).
pub fn run(loaded: &Loaded, recorders: &mut [&mut dyn Recorder], hooks: Hooks) -> Result<RunOutcome, RunError> {
    if let ControllerSpec::OpenLoop(p) = &loaded.scenario.controller {
        let Some((_, log)) = &loaded.replayed_log else { return Err(RunError::NoLog) };
        return match loaded.scenario.controller_precision {
            Precision::F32 => run_from(loaded, &mut LogPlayer::<f32>::new(log, &p.estimator), recorders, hooks),
            Precision::F64 => run_from(loaded, &mut LogPlayer::<f64>::new(log, &p.estimator), recorders, hooks),
        };
    }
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

/// Where a run's commands come from: a controller in this process ([`run_with`]), or one that runs
/// elsewhere and can fail (on an emulated target: [`super::pil`]).
pub trait CommandSource<F: Real> {
    /// The command for one control sample: the measurement as the controller sees it, the reference
    /// it evaluates at the measurement's time.
    fn command(&mut self, obs: &Observation, reference: &Trajectory) -> Result<Command<F>, RunError>;
    /// The learned parameters after the last command, for the recorders.
    fn weights(&self) -> &[F];
}

/// An open-loop experiment: the log's command, held from each of its samples to the next on the
/// log's own clock (its first sample at the run's `t = 0`), and before the first 0; the scenario's
/// estimators run on every measurement, for what is recorded.
pub struct LogPlayer<'a, F> {
    log: &'a RunLog,
    k: usize,
    frontend: Frontend<F>,
    last: Estimates<F>,
}

impl<'a, F: Real> LogPlayer<'a, F> {
    /// The player of `log`'s command, with the estimators of `estimator`.
    pub fn new(log: &'a RunLog, estimator: &EstimatorParams) -> Self {
        Self { log, k: 0, frontend: Frontend::new(estimator), last: Estimates::default() }
    }

    /// The command held at `t_secs` after the log's first sample. A sample counts from its own time
    /// (to within half a microsecond: the loop's clock is whole nanoseconds of the log's seconds).
    pub fn command_at(&mut self, t_secs: f64) -> f64 {
        let times = &self.log.time_s;
        let at = times[0] + t_secs + 5e-7;
        while self.k + 1 < times.len() && times[self.k + 1] <= at {
            self.k += 1;
        }
        if times[self.k] <= at {
            self.log.command_u[self.k]
        } else {
            0.0
        }
    }
}

impl<F: Real> CommandSource<F> for LogPlayer<'_, F> {
    fn command(&mut self, obs: &Observation, reference: &Trajectory) -> Result<Command<F>, RunError> {
        let u = self.command_at(obs.t_secs);
        let m = obs.measurement::<F>();
        if let Ok(e) = self.frontend.accept(&m, &reference.sample(m.timestamp_us as f64 * 1e-6)) {
            self.last = e;
        }
        Ok(Command::bare(F::c(u), self.last))
    }
    fn weights(&self) -> &[F] {
        &[]
    }
}

/// A controller in this process, through the device abstraction.
struct InProcess<'c, F> {
    controller: &'c mut dyn Controller<F>,
    device: SimDevice<F>,
}

impl<F: Real> CommandSource<F> for InProcess<'_, F> {
    fn command(&mut self, obs: &Observation, reference: &Trajectory) -> Result<Command<F>, RunError> {
        self.device.next = obs.measurement();
        let cmd = match control_step(&mut self.device, self.controller, reference, 0) {
            Ok(c) => c,
            Err(never) => match never {},
        };
        Ok(cmd)
    }
    fn weights(&self) -> &[F] {
        self.controller.weights()
    }
}

/// Runs a loaded scenario with a given controller, any implementation of the controller crate's
/// [`Controller`] (the simulator never looks inside it).
pub fn run_with<F: Real>(
    loaded: &Loaded,
    controller: &mut dyn Controller<F>,
    recorders: &mut [&mut dyn Recorder],
    hooks: Hooks,
) -> Result<RunOutcome, RunError> {
    let mut source = InProcess { controller, device: SimDevice { next: Measurement::default() } };
    run_from(loaded, &mut source, recorders, hooks)
}

/// Runs a loaded scenario with the commands of `source`: the one loop behind [`run`] and
/// [`run_with`], and processor-in-the-loop runs.
pub fn run_from<F: Real>(
    loaded: &Loaded,
    source: &mut dyn CommandSource<F>,
    recorders: &mut [&mut dyn Recorder],
    mut hooks: Hooks,
) -> Result<RunOutcome, RunError> {
    let mut sim = Sim::new(loaded)?;
    let duration = loaded.scenario.duration_secs;
    let mut last_progress = 0.0;
    let mut weights = Vec::new();
    while let Some(obs) = sim.observation().copied() {
        if hooks.interrupt.is_requested() {
            return Err(RunError::Interrupted { time_secs: obs.t_secs });
        }
        let cmd = source.command(&obs, &loaded.scenario.reference)?;
        weights.clear();
        weights.extend(source.weights().iter().map(|w| w.to_f64()));
        sim.apply(Applied { u: cmd.u.to_f64(), command: &cmd.cast::<f64>(), weights: &weights }, recorders)?;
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
