//! The loop, steppable from outside: one control sample at a time.
//!
//! plant -> sensor models -> (the caller's controller) -> actuator -> plant. [`Sim`] owns the plant,
//! the actuator, the sensors' held outputs, the clock, the run's one random generator and the
//! metrics; it stops at each control sample with an [`Observation`] (what the controller may see,
//! and the truth apart) and goes on to the next one when given a command. [`crate::closed_loop::run`]
//! drives it with a controller of the controller crate; the Python package and a Rust user drive the
//! same code with their own.
//!
//! The held torque can change only at a control sample or when a delayed command takes effect:
//! between two such times the plant advances in equal steps no longer than `physics.dt_max_secs`,
//! the actuator (back-EMF, friction) re-evaluated at each. Sensor updates (accelerometer, encoder)
//! do not split a step: they are read inside it (exactly on the lumped model, interpolated on the
//! rapier chain; see [`crate::plant::backend`]).

use std::borrow::Borrow;
use std::time::Instant;

use flexlink_controller::{Command, Estimates, Measurement, ParamError, Real, Reference};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::actuator::{Actuator, ActuatorOutput};
use super::clock::{secs_to_ns, Clock, SensorKind};
use super::metrics::{Metrics, Summary};
use super::sample::{LoopSample, Recorder, SensorSample, Truth};
use super::scenario::{Backend, Loaded, Scenario};
use super::sensors::{deflection_angle_rad, AccelAxis};
use crate::plant::backend::{Axis, InStep, PlantError, StepStart, TipAxes};
use crate::plant::lumped::LumpedModel;
use crate::plant::Plant;

/// Why a run stopped before its end.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The controller's parameters were refused.
    #[error("controller: {0}")]
    Controller(ParamError),
    /// The plant could not be built.
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    /// The state blew up.
    #[error("the simulation diverged at t = {time_secs:.6} s ({reason}); try a smaller physics.dt_max_secs or more physics.solver_iterations")]
    Diverged {
        /// When.
        time_secs: f64,
        /// What was seen.
        reason: String,
    },
    /// A recorder failed.
    #[error("recording: {0}")]
    Record(#[from] crate::closed_loop::sample::RecordError),
    /// The command given at a control sample was refused.
    #[error("at t = {time_secs:.6} s the command {value} was refused: {reason}")]
    Command {
        /// The sample's time (s).
        time_secs: f64,
        /// The command as given.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// The caller asked for a control step after the run ended.
    #[error("the run has ended at t = {time_secs:.6} s: reset it to run again")]
    Ended {
        /// The end (s).
        time_secs: f64,
    },
    /// A stop was asked for ([`crate::closed_loop::interrupt::Interrupt`]: Ctrl-C, a termination
    /// signal, a caller).
    #[error("interrupted at t = {time_secs:.3} s")]
    Interrupted {
        /// Where the run had got to (s).
        time_secs: f64,
    },
    /// An open-loop scenario without a log to play.
    #[error("an open-loop run plays a logged command: set `timing.replay_log` to the log")]
    NoLog,
    /// The controller on its target (processor-in-the-loop) failed.
    #[error("processor-in-the-loop: {0}")]
    Target(String),
}

pub use crate::plant::backend::TrueSample;

/// One control sample, as the loop stops at it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observation {
    /// Simulation time (s).
    pub t_secs: f64,
    /// What the controller may see: the encoder and the accelerometer as the hardware gives them.
    pub sensors: SensorSample,
    /// The reference as a controller gets it: at the measurement's own time (whole microseconds),
    /// as the controller crate's `control_step` evaluates it on the rig.
    pub reference: Reference<f64>,
    /// The truth, apart.
    pub truth: TrueSample,
}

impl Observation {
    /// The sample as the controller crate's [`Measurement`], in the controller's arithmetic.
    pub fn measurement<F: Real>(&self) -> Measurement<F> {
        Measurement {
            timestamp_us: self.sensors.timestamp_us,
            hub_angle_rad: F::c(self.sensors.hub_angle_rad),
            tip_accel_mps2: F::c(self.sensors.tip_accel_mps2),
            link_deflection_rad: self.sensors.link_deflection_rad.map(F::c),
        }
    }
}

/// A command given at a control sample and what to record of it.
#[derive(Clone, Copy, Debug)]
pub struct Applied<'a> {
    /// The command the actuator receives.
    pub u: f64,
    /// What the controller reports (every term of its law), for the recorders; the hub angle it
    /// used (`terms.estimates.theta_rad`) gives `itae_measured`.
    pub command: &'a Command<f64>,
    /// The controller's learned parameters.
    pub weights: &'a [f64],
}

/// The record of a command from a controller that reports no terms: the command itself, and the
/// sensor outputs as the angle and acceleration it used.
pub fn bare_command(u: f64, obs: &Observation, dt_secs: f64) -> Command<f64> {
    let estimates = Estimates {
        dt_secs,
        theta_rad: obs.sensors.hub_angle_rad,
        tip_accel_mps2: obs.sensors.tip_accel_mps2,
        ..Estimates::default()
    };
    Command::bare(u, estimates)
}

/// Whether the loop keeps the run's metrics ([`Sim::summary`]): a caller that scores the run itself
/// (a learning environment's reward) skips them and their modal energies, a quarter of a lumped
/// step's cost at N = 8.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MetricsMode {
    /// Kept, as every run keeps them.
    #[default]
    Kept,
    /// Not kept: [`Sim::summary`] reports no samples.
    Skipped,
}

/// Everything one run holds but the scenario: plant, actuator, sensors' held outputs, clock, random
/// generator, metrics.
struct State {
    plant: Plant,
    actuator: Actuator,
    rng: ChaCha8Rng,
    clock: Clock,
    axis: Axis,
    accel_counts: i16,
    encoder_count: i64,
    /// The strain gauge's held reading (rad), and its own noise stream (so a gauge added to a
    /// scenario leaves the other sensors' draws as they were).
    gauge_rad: f64,
    gauge_rng: ChaCha8Rng,
    /// The tip's radius the gauge's angle is measured at (m).
    tip_radius_m: f64,
    u_applied: f64,
    /// A torque on the hub from outside the loop (N m): an FMU's `hub_torque_nm` input.
    external_nm: f64,
    last_act: ActuatorOutput,
    metrics: Metrics,
    metrics_mode: MetricsMode,
    dt_max_ns: u64,
    /// The tip's distance from the hub axis (the lumped model's range check).
    reach_m: f64,
    /// The hub damping the plant integrates itself (N m s/rad): see [`State::new`].
    plant_damping: f64,
    /// The control sample waiting for its command.
    current: Option<Observation>,
    /// The previous control sample's time (s), for a bare command's sample time.
    last_sample_secs: Option<f64>,
    started: Instant,
}

/// Mixed into the run's seed for the strain gauge's noise stream.
const GAUGE_STREAM: u64 = 0x6761_7567_655f_6e6f;

/// The closed loop, stopped at a control sample. `L` is the scenario, owned or borrowed.
pub struct Sim<L: Borrow<Loaded>> {
    loaded: L,
    st: State,
}

impl<L: Borrow<Loaded>> Sim<L> {
    /// The loop of a loaded scenario, at rest at `t = 0` and then run to its first control sample
    /// ([`Sim::observation`]), with the scenario's seed.
    pub fn new(loaded: L) -> Result<Self, RunError> {
        let seed = loaded.borrow().scenario.seed;
        let st = State::new(loaded.borrow(), seed)?;
        let mut sim = Self { loaded, st };
        sim.start()?;
        Ok(sim)
    }

    /// Starts over from rest with `seed` (the scenario's when `None`): the same seed gives the same
    /// run. Returns the first control sample.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Option<Observation>, RunError> {
        let loaded = self.loaded.borrow();
        let mode = self.st.metrics_mode;
        self.st = State::new(loaded, seed.unwrap_or(loaded.scenario.seed))?;
        self.st.metrics_mode = mode;
        self.start()?;
        Ok(self.st.current)
    }

    /// The scenario being run.
    pub fn loaded(&self) -> &Loaded {
        self.loaded.borrow()
    }

    /// The control sample waiting for a command; `None` once the run has ended.
    pub fn observation(&self) -> Option<&Observation> {
        self.st.current.as_ref()
    }

    /// Keeps the run's metrics or skips them, from the next sample on (and over resets).
    pub fn set_metrics(&mut self, mode: MetricsMode) {
        self.st.metrics_mode = mode;
    }

    /// The metrics so far.
    pub fn summary(&self) -> Summary {
        self.st.metrics.summary(self.st.started.elapsed().as_secs_f64())
    }

    /// Applies command `u` at the current sample and runs to the next one, which it returns (`None`
    /// when the run has ended). For a controller outside the controller crate: the record shows `u`
    /// and takes the sensor outputs as what it used.
    pub fn step(&mut self, u: f64) -> Result<Option<Observation>, RunError> {
        Ok(self.step_ref(u)?.copied())
    }

    /// [`Sim::step`], the next sample lent rather than copied out (a caller that reads a few of its
    /// values at every sample: the learning environments).
    pub fn step_ref(&mut self, u: f64) -> Result<Option<&Observation>, RunError> {
        let obs = self.st.current.as_ref().ok_or_else(|| RunError::Ended { time_secs: self.st.clock.t_secs() })?;
        let dt = self.st.last_sample_secs.map_or(0.0, |t| obs.t_secs - t);
        let command = bare_command(u, obs, dt);
        self.apply_in_place(Applied { u, command: &command, weights: &[] }, &mut [])?;
        Ok(self.st.current.as_ref())
    }

    /// Applies a command at the current sample, hands the sample to the recorders, and runs to the
    /// next control sample, which it returns (`None` when the run has ended).
    pub fn apply(
        &mut self,
        applied: Applied,
        recorders: &mut [&mut dyn Recorder],
    ) -> Result<Option<Observation>, RunError> {
        self.apply_in_place(applied, recorders)?;
        Ok(self.st.current)
    }

    /// [`Sim::apply`], the next sample left in `current`.
    fn apply_in_place(&mut self, applied: Applied, recorders: &mut [&mut dyn Recorder]) -> Result<(), RunError> {
        let sc = &self.loaded.borrow().scenario;
        let st = &mut self.st;
        let obs = st.current.take().ok_or_else(|| RunError::Ended { time_secs: st.clock.t_secs() })?;
        if !applied.u.is_finite() {
            st.current = Some(obs);
            return Err(RunError::Command { time_secs: obs.t_secs, value: applied.u, reason: "not a finite number" });
        }
        st.record_sample(sc, &obs, &applied, recorders)?;
        st.last_sample_secs = Some(obs.t_secs);
        st.clock.schedule_next_control(&sc.timing, &mut st.rng);
        st.run_to_next_sample(sc)
    }

    /// Applies command `u` at the current sample and runs, the command held, to `until_ns` (the
    /// clock's nanoseconds since the start), which becomes the next sample: the loop clocked from
    /// outside (an FMU's master) instead of by the scenario's `[timing]`. The physics between the
    /// two is as [`Sim::step`]'s: equal steps no longer than `physics.dt_max_secs`, the sensors
    /// read at their own times inside them. `None` when the run's end comes first.
    pub fn step_until(&mut self, u: f64, until_ns: u64) -> Result<Option<Observation>, RunError> {
        let st = &mut self.st;
        let obs = st.current.ok_or_else(|| RunError::Ended { time_secs: st.clock.t_secs() })?;
        if until_ns <= st.clock.t_ns {
            return Err(RunError::Command { time_secs: obs.t_secs, value: u, reason: "the next sample is not later" });
        }
        if !u.is_finite() {
            return Err(RunError::Command { time_secs: obs.t_secs, value: u, reason: "not a finite number" });
        }
        let sc = &self.loaded.borrow().scenario;
        let dt = st.last_sample_secs.map_or(0.0, |t| obs.t_secs - t);
        let command = bare_command(u, &obs, dt);
        st.current = None;
        st.record_sample(sc, &obs, &Applied { u, command: &command, weights: &[] }, &mut [])?;
        st.last_sample_secs = Some(obs.t_secs);
        st.clock.next_control = until_ns;
        st.run_to_next_sample(sc)?;
        Ok(st.current)
    }

    /// Sets a torque on the hub from outside the loop (N m), added to the actuator's from the next
    /// physics step on, until set again.
    pub fn set_external_torque(&mut self, torque_nm: f64) {
        self.st.external_nm = torque_nm;
    }

    /// Moves the run's end to `end_ns` (the clock's nanoseconds; `u64::MAX`: no end), for a caller
    /// whose own clock ends the run (an FMU's stop time).
    pub fn set_end_ns(&mut self, end_ns: u64) {
        self.st.clock.end_ns = end_ns;
    }

    fn start(&mut self) -> Result<(), RunError> {
        let sc = &self.loaded.borrow().scenario;
        // Sensor updates due at the start, from the state at rest.
        while self.st.clock.next_sensor().0 == 0 {
            self.st.sensor_update(sc, None);
        }
        self.st.run_to_next_sample(sc)
    }
}

impl State {
    fn new(loaded: &Loaded, seed: u64) -> Result<Self, RunError> {
        let sc = &loaded.scenario;
        let model = &loaded.model;
        let lumped = LumpedModel::from_model(model);
        let mobility = lumped.mass.clone().try_inverse().map_or(1.0 / lumped.mass[(0, 0)], |m| m[(0, 0)]);
        let dt_max = sc.physics.dt_max_secs;
        let inset = sc.sensors.accel.inset_m;
        let mut plant = match sc.physics.backend {
            Backend::Rapier => Plant::rapier(model, sc.chain_params(dt_max), inset)?,
            Backend::Lumped => Plant::lumped(model, dt_max, inset, sc.actuator.rate_damping_nms())?,
        };
        // The lumped plant integrates the actuator's rate-linear torque itself: the torque handed to
        // it gets that part back, so that at each step's start the two add up to the actuator's.
        let plant_damping = match sc.physics.backend {
            Backend::Lumped => sc.actuator.rate_damping_nms(),
            Backend::Rapier => 0.0,
        };
        let mut actuator = Actuator::new(sc.actuator, mobility);
        let mut u_applied = 0.0;
        let mut clock = Clock::new(loaded);
        if let Some(start) = &loaded.start {
            plant.set_hub_state(start.hub_angle_rad, start.hub_rate_radps, start.elastic.as_ref())?;
            actuator.prime(start.u, start.hub_rate_radps);
            u_applied = start.u;
            clock.pending.extend(start.pending.iter().map(|&(t, u)| (secs_to_ns(t.max(0.0)), u)));
        }
        let tip_radius_m = plant.tip_radius_m();
        Ok(Self {
            plant,
            actuator,
            rng: ChaCha8Rng::seed_from_u64(seed),
            clock,
            axis: match sc.sensors.accel.axis {
                AccelAxis::Tangential => Axis::Tangential,
                AccelAxis::Radial => Axis::Radial,
            },
            accel_counts: 0,
            encoder_count: 0,
            gauge_rad: 0.0,
            gauge_rng: ChaCha8Rng::seed_from_u64(seed ^ GAUGE_STREAM),
            tip_radius_m,
            u_applied,
            external_nm: 0.0,
            last_act: ActuatorOutput::default(),
            metrics: Metrics::with_chatter_span(sc.metrics.chatter_span()),
            metrics_mode: MetricsMode::Kept,
            dt_max_ns: secs_to_ns(dt_max).max(1),
            reach_m: (model.tip_m[0].powi(2) + model.tip_m[1].powi(2)).sqrt(),
            plant_damping,
            current: None,
            last_sample_secs: None,
            started: Instant::now(),
        })
    }

    /// Advances to the next control sample and observes it; leaves `current` empty at the end.
    fn run_to_next_sample(&mut self, sc: &Scenario) -> Result<(), RunError> {
        loop {
            if let Some(u) = self.clock.take_due_command() {
                self.u_applied = u;
            }
            if self.clock.t_ns == self.clock.next_control {
                self.current = Some(self.observe(sc)?);
                return Ok(());
            }
            if self.clock.t_ns >= self.clock.end_ns {
                self.current = None;
                return Ok(());
            }
            self.advance_to(sc, self.clock.next_boundary())?;
        }
    }

    /// Takes the next sensor update: from the current state, or `offset` seconds into the last
    /// physics step.
    fn sensor_update(&mut self, sc: &Scenario, offset: Option<f64>) {
        let (_, kind) = self.clock.next_sensor();
        let accel = kind == SensorKind::Accelerometer;
        let read = match offset {
            Some(o) => self.plant.sample_in_step(o, self.axis),
            None => InStep {
                hub_angle_rad: self.plant.hub_angle_rad(),
                accel_mps2: if accel { self.plant.accel_mps2(self.axis) } else { 0.0 },
                deflection_m: if kind == SensorKind::Gauge { self.plant.reads().tip_deflection_m } else { 0.0 },
            },
        };
        match kind {
            SensorKind::Accelerometer => {
                self.accel_counts = sc.sensors.accel.sample_counts(read.accel_mps2, &mut self.rng)
            }
            SensorKind::Encoder => self.encoder_count = sc.sensors.encoder.count(read.hub_angle_rad),
            SensorKind::Gauge => {
                if let Some(g) = &sc.sensors.deflection {
                    let alpha = deflection_angle_rad(read.deflection_m, self.tip_radius_m);
                    self.gauge_rad = g.sample(alpha, &mut self.gauge_rng);
                }
            }
        }
        self.clock.sensor_taken(kind);
    }

    /// Steps the plant to `target_ns` in equal steps no longer than `physics.dt_max_secs`, the
    /// actuator re-evaluated at each; sensor updates inside a step are read there, not stepped to.
    fn advance_to(&mut self, sc: &Scenario, target_ns: u64) -> Result<(), RunError> {
        let t0 = self.clock.t_ns;
        let span = target_ns - t0;
        let n = span.div_ceil(self.dt_max_ns).max(1);
        let h = span as f64 * 1e-9 / n as f64;
        // Step k covers (t0 + (k-1) span/n, t0 + k span/n]: in units of 1/n ns, t sits at
        // n (t - t0) and the step ends at k span (exact integers).
        let at = |t: u64| u128::from(t - t0) * u128::from(n);
        for k in 1..=n {
            let end = u128::from(k) * u128::from(span);
            // Earlier updates are taken, so the next one is at or after t0.
            let keep = if at(self.clock.next_sensor().0) < end { StepStart::Keep } else { StepStart::Forget };
            let omega = self.plant.hub_rate_radps();
            // The hub angle only where a restoring torque reads it (an output row over every mode).
            let theta = if sc.actuator.restoring_nm_per_rad != 0.0 { self.plant.hub_angle_rad() } else { 0.0 };
            self.last_act = self.actuator.step(self.u_applied, theta, omega, h);
            let mut torque = self.last_act.hub_torque_nm + self.plant_damping * omega;
            if self.external_nm != 0.0 {
                torque += self.external_nm;
            }
            self.plant.step(torque, h, keep);
            if sc.physics.backend == Backend::Rapier {
                self.check_divergence(sc, t0 as f64 * 1e-9 + k as f64 * h, None)?;
            }
            while at(self.clock.next_sensor().0) <= end {
                let ts = self.clock.next_sensor().0;
                let offset = (ts - t0) as f64 * 1e-9 - (k - 1) as f64 * h;
                self.sensor_update(sc, if at(ts) == end { None } else { Some(offset) });
            }
        }
        self.clock.t_ns = target_ns;
        Ok(())
    }

    /// The one divergence check: a non-finite state or a hub spinning faster than 1e4 rad/s; on the
    /// rapier chain (checked after every step) a joint folded past 90 degrees; on the linear lumped
    /// model (checked at every control sample: it cannot blow up between two under a bounded
    /// torque) a tip deflected beyond the link's reach, where the linear model has left its range.
    /// `lumped_reads`: the lumped model's outputs now, where the caller has them already.
    fn check_divergence(
        &mut self,
        sc: &Scenario,
        time_secs: f64,
        lumped_reads: Option<&TrueSample>,
    ) -> Result<(), RunError> {
        let reason = match sc.physics.backend {
            Backend::Rapier => {
                let (q, qd, _) = self.plant.state();
                if q.iter().chain(qd).any(|v| !v.is_finite()) {
                    Some("non-finite state".to_string())
                } else if qd[0].abs() > 1e4 {
                    Some(format!("hub rate {:.3e} rad/s", qd[0]))
                } else {
                    q.iter()
                        .enumerate()
                        .skip(1)
                        .find(|(_, p)| p.abs() > std::f64::consts::FRAC_PI_2)
                        .map(|(i, p)| format!("elastic joint {i} folded to {p:.3} rad"))
                }
            }
            Backend::Lumped => {
                let r = match lumped_reads {
                    Some(r) => *r,
                    None => self.plant.reads(),
                };
                if !(r.hub_angle_rad.is_finite() && r.hub_rate_radps.is_finite()) {
                    Some("non-finite state".to_string())
                } else if r.hub_rate_radps.abs() > 1e4 {
                    Some(format!("hub rate {:.3e} rad/s", r.hub_rate_radps))
                } else if r.tip_deflection_m.is_nan() || r.tip_deflection_m.abs() > self.reach_m {
                    Some(format!(
                        "tip deflection {:.3e} m beyond the link's reach: the linear model left its range",
                        r.tip_deflection_m
                    ))
                } else {
                    None
                }
            }
        };
        match reason {
            Some(reason) => Err(RunError::Diverged { time_secs, reason }),
            None => Ok(()),
        }
    }

    /// The control sample now: the truth, and what the sensors hold for the controller.
    fn observe(&mut self, sc: &Scenario) -> Result<Observation, RunError> {
        let t_ns = self.clock.t_ns;
        let t = t_ns as f64 * 1e-9;
        let reads = self.plant.reads();
        if sc.physics.backend == Backend::Lumped {
            self.check_divergence(sc, t, Some(&reads))?;
        }
        let sensors = self.read_sensors(sc, t_ns, reads.hub_angle_rad);
        let reference = sc.reference.sample::<f64>(sensors.timestamp_us as f64 * 1e-6);
        Ok(Observation { t_secs: t, sensors, reference, truth: reads })
    }

    /// The command of a control sample to the actuator (now or after the latency), the truth to
    /// the metrics and the sample to the recorders (the full state only when one of them reads it).
    fn record_sample(
        &mut self,
        sc: &Scenario,
        obs: &Observation,
        applied: &Applied,
        recorders: &mut [&mut dyn Recorder],
    ) -> Result<(), RunError> {
        let (t_ns, t) = (self.clock.t_ns, obs.t_secs);
        let u = applied.u;
        if self.clock.latency_ns == 0 {
            self.u_applied = u;
        } else {
            self.clock.pending.push_back((t_ns + self.clock.latency_ns, u));
        }
        if self.metrics_mode == MetricsMode::Skipped && recorders.is_empty() {
            return Ok(());
        }
        // The metrics and the record take the reference at the sample's exact time.
        let reference = sc.reference.sample::<f64>(t);
        if self.metrics_mode == MetricsMode::Kept {
            let truth = &obs.truth;
            let e = reference.pos_rad - truth.hub_angle_rad;
            self.metrics.push(t, e, u, truth.tip_deflection_m, truth.tip_accel_mps2);
            self.metrics.push_measured(t, reference.pos_rad - applied.command.terms.estimates.theta_rad);
            let energies = self.plant.modal_energies_j();
            self.metrics.push_modal(energies.first_j, energies.higher_j);
        }
        if recorders.is_empty() {
            return Ok(());
        }
        let truth = if recorders.iter().any(|r| r.reads_truth()) {
            let tip = self.plant.tip(TipAxes::WithRadial);
            let (q, qd, qdd) = self.plant.state();
            Truth { q: q.to_vec(), qd: qd.to_vec(), qdd: qdd.to_vec(), tip }
        } else {
            Truth::default()
        };
        let sample = LoopSample {
            t_secs: t,
            reference,
            truth,
            sensors: obs.sensors,
            command: *applied.command,
            weights: applied.weights.to_vec(),
            actuator: self.last_act,
        };
        for r in recorders.iter_mut() {
            r.record(&sample).map_err(RunError::Record)?;
        }
        Ok(())
    }

    /// What the controller gets at `t_ns`: the held encoder count (or a fresh one) and accelerometer
    /// sample, or with ideal sensors the true angle and acceleration.
    fn read_sensors(&mut self, sc: &Scenario, t_ns: u64, theta: f64) -> SensorSample {
        let s = &sc.sensors;
        if s.ideal {
            let gauge =
                s.deflection.map(|_| deflection_angle_rad(self.plant.reads().tip_deflection_m, self.tip_radius_m));
            return SensorSample {
                timestamp_us: t_ns / 1000,
                encoder_count: 0,
                hub_angle_rad: theta,
                accel_counts: 0,
                tip_accel_mps2: self.plant.accel_mps2(self.axis),
                link_deflection_rad: gauge,
            };
        }
        let count = if s.encoder.update_hz > 0.0 { self.encoder_count } else { s.encoder.count(theta) };
        SensorSample {
            timestamp_us: t_ns / 1000,
            encoder_count: count,
            hub_angle_rad: s.encoder.angle_rad(count),
            accel_counts: self.accel_counts,
            tip_accel_mps2: s.accel.counts_to_mps2(self.accel_counts),
            link_deflection_rad: s.deflection.map(|_| self.gauge_rad),
        }
    }
}
