//! The run loop: it owns the order and the clock.
//!
//! plant -> sensor models -> the controller crate's [`Device`] -> [`control_step`] -> actuator ->
//! plant. Events are kept on an integer-nanosecond clock. The held torque can change only at a control
//! sample or when a delayed command takes effect: between two such times the plant advances in equal
//! steps no longer than `physics.dt_max_secs`, the actuator (back-EMF, friction) re-evaluated at each.
//! Sensor updates (accelerometer, encoder) do not split a step: they are read inside it (exactly on
//! the lumped model, interpolated on the rapier chain; see [`crate::plant::backend`]). Ground truth
//! goes to the metrics and, only when someone records, to the recorders; the controller sees
//! nothing but [`Measurement`]s.

use std::collections::VecDeque;
use std::time::Instant;

use flexlink_controller::device::{control_step, Device};
use flexlink_controller::{Controller, Measurement, ParamError, Real};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::actuator::{Actuator, ActuatorOutput};
use super::controllers::{build_controller, cast_command};
use super::metrics::{Metrics, Summary};
use super::sample::{LoopSample, Recorder, SensorSample, Truth};
use super::scenario::{Backend, Loaded, Precision, Scenario};
use super::sensors::AccelAxis;
use crate::plant::backend::{Axis, PlantError};
use crate::plant::lumped::LumpedModel;
use crate::plant::Plant;

/// Why a run stopped.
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
    #[error("recording: {0:#}")]
    Record(anyhow::Error),
    /// A stop was asked for ([`stop::request`]: Ctrl-C, a termination signal).
    #[error("interrupted at t = {time_secs:.3} s")]
    Interrupted {
        /// Where the run had got to (s).
        time_secs: f64,
    },
}

/// Stopping runs from outside: a process-wide request (signals are process-wide too) that every
/// running loop sees at its next control sample, and that sweeps and calibrations check between
/// runs.
pub mod stop {
    use std::sync::atomic::{AtomicI32, Ordering};

    static REQUESTED: AtomicI32 = AtomicI32::new(0);

    /// Asks every run to stop; `signal` is the signal number that asked (0 for none).
    pub fn request(signal: i32) {
        let _ = REQUESTED.compare_exchange(0, signal.max(1), Ordering::SeqCst, Ordering::SeqCst);
    }

    /// The signal that asked for a stop, if one did.
    pub fn requested() -> Option<i32> {
        match REQUESTED.load(Ordering::Relaxed) {
            0 => None,
            s => Some(s),
        }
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

/// Runs a loaded scenario; `progress(fraction)` is called now and then.
pub fn run(
    loaded: &Loaded,
    recorders: &mut [&mut dyn Recorder],
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutcome, RunError> {
    match loaded.scenario.controller_precision {
        Precision::F32 => {
            let mut c = build_controller::<f32>(&loaded.scenario.controller).map_err(RunError::Controller)?;
            run_with(loaded, c.as_mut(), recorders, progress)
        }
        Precision::F64 => {
            let mut c = build_controller::<f64>(&loaded.scenario.controller).map_err(RunError::Controller)?;
            run_with(loaded, c.as_mut(), recorders, progress)
        }
    }
}

fn secs_to_ns(s: f64) -> u64 {
    (s * 1e9).round() as u64
}

/// A sensor's update times: update `k` at `round(k / rate)` ns, so the rate does not drift.
struct Periodic {
    period_secs: f64,
    k: u64,
}

impl Periodic {
    fn next(&mut self) -> u64 {
        self.k += 1;
        secs_to_ns(self.k as f64 * self.period_secs)
    }
}

/// The loop's clock: integer nanoseconds, so events meant to coincide do.
struct Clock {
    t_ns: u64,
    end_ns: u64,
    next_control: u64,
    /// Replayed control times (a logged experiment's), or `None` for the scenario's clock.
    replay: Option<Vec<u64>>,
    replay_k: usize,
    /// The control clock's time before rounding (s): periods are summed here, so a period that is
    /// not a whole number of nanoseconds does not drift.
    control_secs: f64,
    next_accel: u64,
    accel: Periodic,
    /// `u64::MAX`: the encoder is read fresh at each control sample instead.
    next_encoder: u64,
    encoder: Periodic,
    /// Commands sampled but not yet applied (latency), in time order.
    pending: VecDeque<(u64, f64)>,
    latency_ns: u64,
}

impl Clock {
    fn new(loaded: &Loaded) -> Self {
        let sc = &loaded.scenario;
        let replay: Option<Vec<u64>> =
            loaded.sample_times_secs.as_ref().map(|v| v.iter().map(|&t| secs_to_ns(t.max(0.0))).collect());
        let enc_hz = sc.sensors.encoder.update_hz;
        Self {
            t_ns: 0,
            end_ns: secs_to_ns(sc.duration_secs),
            next_control: replay.as_ref().map_or(0, |r| r.first().copied().unwrap_or(u64::MAX)),
            control_secs: 0.0,
            replay,
            replay_k: 0,
            next_accel: 0,
            accel: Periodic { period_secs: 1.0 / sc.sensors.accel.odr_hz, k: 0 },
            next_encoder: if enc_hz > 0.0 { 0 } else { u64::MAX },
            encoder: Periodic { period_secs: if enc_hz > 0.0 { 1.0 / enc_hz } else { 0.0 }, k: 0 },
            pending: VecDeque::new(),
            latency_ns: secs_to_ns(sc.timing.latency_secs),
        }
    }

    /// The next time the held torque may change (a control sample or a command taking effect), or
    /// the end: the physics steps between two such times are equal.
    fn next_boundary(&self) -> u64 {
        self.next_control.min(self.pending.front().map_or(u64::MAX, |p| p.0)).min(self.end_ns)
    }

    /// The next sensor update (accelerometer or encoder), and whether it is the accelerometer's
    /// (the accelerometer first when both fall together).
    fn next_sensor(&self) -> (u64, bool) {
        if self.next_accel <= self.next_encoder {
            (self.next_accel, true)
        } else {
            (self.next_encoder, false)
        }
    }

    fn schedule_next_control(&mut self, timing: &super::sensors::TimingParams, rng: &mut ChaCha8Rng) {
        self.next_control = match &self.replay {
            None => {
                self.control_secs += timing.next_period(rng);
                secs_to_ns(self.control_secs).max(self.next_control + 1)
            }
            Some(r) => {
                self.replay_k += 1;
                r.get(self.replay_k).copied().filter(|&t| t > self.t_ns).unwrap_or(u64::MAX)
            }
        };
    }
}

/// Everything one run holds: the plant, the actuator, the sensors' held outputs, the clock, the
/// random generator, the metrics.
struct Loop<'a, F> {
    sc: &'a Scenario,
    plant: Plant,
    actuator: Actuator,
    rng: ChaCha8Rng,
    clock: Clock,
    axis: Axis,
    accel_counts: i16,
    encoder_count: i64,
    u_applied: f64,
    last_act: ActuatorOutput,
    device: SimDevice<F>,
    metrics: Metrics,
    dt_max_ns: u64,
    /// The tip's distance from the hub axis (the lumped model's range check).
    reach_m: f64,
}

impl<'a, F: Real> Loop<'a, F> {
    fn new(loaded: &'a Loaded) -> Result<Self, RunError> {
        let sc = &loaded.scenario;
        let model = &loaded.model;
        let lumped = LumpedModel::from_model(model);
        let mobility = lumped.mass.clone().try_inverse().map_or(1.0 / lumped.mass[(0, 0)], |m| m[(0, 0)]);
        let dt_max = sc.physics.dt_max_secs;
        let inset = sc.sensors.accel.inset_m;
        let mut plant = match sc.physics.backend {
            Backend::Rapier => Plant::rapier(model, sc.chain_params(dt_max), inset)?,
            Backend::Lumped => Plant::lumped(model, dt_max, inset)?,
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
        Ok(Self {
            sc,
            plant,
            actuator,
            rng: ChaCha8Rng::seed_from_u64(sc.seed),
            clock,
            axis: match sc.sensors.accel.axis {
                AccelAxis::Tangential => Axis::Tangential,
                AccelAxis::Radial => Axis::Radial,
            },
            accel_counts: 0,
            encoder_count: 0,
            u_applied,
            last_act: ActuatorOutput::default(),
            device: SimDevice { next: Measurement::default(), applied: None },
            metrics: Metrics::default(),
            dt_max_ns: secs_to_ns(dt_max).max(1),
            reach_m: (model.tip_m[0].powi(2) + model.tip_m[1].powi(2)).sqrt(),
        })
    }

    fn run(
        &mut self,
        controller: &mut dyn Controller<F>,
        recorders: &mut [&mut dyn Recorder],
        progress: &mut dyn FnMut(f64),
    ) -> Result<(), RunError> {
        let mut last_progress = 0.0;
        let truth_read = recorders.iter().any(|r| r.reads_truth());
        // Sensor updates due at the start, from the state at rest.
        while self.clock.next_sensor().0 == 0 {
            self.sensor_update(None);
        }
        loop {
            self.apply_due_commands();
            let t = self.clock.t_ns;
            if t == self.clock.next_control {
                if stop::requested().is_some() {
                    return Err(RunError::Interrupted { time_secs: t as f64 * 1e-9 });
                }
                self.control_sample(controller, recorders, truth_read)?;
                let frac = t as f64 * 1e-9 / self.sc.duration_secs;
                if frac - last_progress >= 0.01 {
                    last_progress = frac;
                    progress(frac);
                }
            }
            if t >= self.clock.end_ns {
                return Ok(());
            }
            self.advance_to(self.clock.next_boundary())?;
        }
    }

    fn apply_due_commands(&mut self) {
        while let Some(&(at, u)) = self.clock.pending.front() {
            if at > self.clock.t_ns {
                break;
            }
            self.u_applied = u;
            self.clock.pending.pop_front();
        }
    }

    /// Takes the next sensor update: from the current state, or `offset` seconds into the last
    /// physics step.
    fn sensor_update(&mut self, offset: Option<f64>) {
        let (_, accel) = self.clock.next_sensor();
        let (angle, a) = match offset {
            Some(o) => self.plant.sample_in_step(o, self.axis),
            None => (self.plant.hub_angle_rad(), if accel { self.plant.accel_mps2(self.axis) } else { 0.0 }),
        };
        if accel {
            self.accel_counts = self.sc.sensors.accel.sample_counts(a, &mut self.rng);
            self.clock.next_accel = self.clock.accel.next();
        } else {
            self.encoder_count = self.sc.sensors.encoder.count(angle);
            self.clock.next_encoder = self.clock.encoder.next();
        }
    }

    /// Steps the plant to `target_ns` in equal steps no longer than `physics.dt_max_secs`, the
    /// actuator re-evaluated at each; sensor updates inside a step are read there, not stepped to.
    fn advance_to(&mut self, target_ns: u64) -> Result<(), RunError> {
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
            let keep = at(self.clock.next_sensor().0) < end;
            let omega = self.plant.hub_rate_radps();
            self.last_act = self.actuator.step(self.u_applied, omega, h);
            self.plant.step(self.last_act.hub_torque_nm, h, keep);
            if self.sc.physics.backend == Backend::Rapier {
                let (theta, omega) = (self.plant.hub_angle_rad(), self.plant.hub_rate_radps());
                self.check_divergence(t0 as f64 * 1e-9 + k as f64 * h, theta, omega)?;
            }
            while at(self.clock.next_sensor().0) <= end {
                let ts = self.clock.next_sensor().0;
                let offset = (ts - t0) as f64 * 1e-9 - (k - 1) as f64 * h;
                self.sensor_update(if at(ts) == end { None } else { Some(offset) });
            }
        }
        self.clock.t_ns = target_ns;
        Ok(())
    }

    /// After every rapier step, the whole state; on the linear lumped model (which cannot blow up
    /// between two samples under a bounded torque), the hub at each control sample.
    fn check_divergence(&mut self, time_secs: f64, theta: f64, omega: f64) -> Result<(), RunError> {
        let reason = if !(theta.is_finite() && omega.is_finite()) {
            Some("non-finite state".to_string())
        } else if omega.abs() > 1e4 {
            Some(format!("hub rate {omega:.3e} rad/s"))
        } else if self.sc.physics.backend == Backend::Rapier {
            let (q, qd, _) = self.plant.state();
            diverged(q, qd)
        } else {
            None
        };
        match reason {
            Some(reason) => Err(RunError::Diverged { time_secs, reason }),
            None => Ok(()),
        }
    }

    /// One control sample: what the sensors hold goes to the controller, its command to the
    /// actuator (now or after the latency), the truth to the metrics and the recorders (the full
    /// state only when one of them reads it: `truth_read`).
    fn control_sample(
        &mut self,
        controller: &mut dyn Controller<F>,
        recorders: &mut [&mut dyn Recorder],
        truth_read: bool,
    ) -> Result<(), RunError> {
        let sc = self.sc;
        let t_ns = self.clock.t_ns;
        let t = t_ns as f64 * 1e-9;
        let reads = self.plant.reads();
        let theta = reads.hub_angle_rad;
        if self.sc.physics.backend == Backend::Lumped {
            self.check_divergence(t, theta, reads.hub_rate_radps)?;
            if reads.deflection_m.is_nan() || reads.deflection_m.abs() > self.reach_m {
                let reason = format!(
                    "tip deflection {:.3e} m beyond the link's reach: the linear model left its range",
                    reads.deflection_m
                );
                return Err(RunError::Diverged { time_secs: t, reason });
            }
        }
        let sensor = self.read_sensors(t_ns, theta);
        self.device.next = Measurement {
            timestamp_us: sensor.timestamp_us,
            hub_angle_rad: F::c(sensor.hub_angle_rad),
            tip_accel_mps2: F::c(sensor.tip_accel_mps2),
        };
        let cmd = match control_step(&mut self.device, controller, &sc.reference, 0) {
            Ok(c) => c,
            Err(never) => match never {},
        };
        let u = self.device.applied.take().map_or(0.0, |u| u.to_f64());
        if self.clock.latency_ns == 0 {
            self.u_applied = u;
        } else {
            self.clock.pending.push_back((t_ns + self.clock.latency_ns, u));
        }
        let reference = sc.reference.sample::<f64>(t);
        self.metrics.push(t, reference.pos_rad - theta, u, reads.deflection_m, reads.tangential_mps2);
        self.metrics.push_measured(t, reference.pos_rad - cmd.terms.estimates.theta_rad.to_f64());
        let (first, rest) = self.plant.modal_energies_j();
        self.metrics.push_modal(first, rest);
        if !recorders.is_empty() {
            let truth = if truth_read {
                let tip = self.plant.tip(true);
                let (q, qd, qdd) = self.plant.state();
                Truth { q: q.to_vec(), qd: qd.to_vec(), qdd: qdd.to_vec(), tip }
            } else {
                Truth::default()
            };
            let sample = LoopSample {
                t_secs: t,
                reference,
                truth,
                sensors: sensor,
                command: cast_command(&cmd),
                weights: controller.weights().iter().map(|w| w.to_f64()).collect(),
                actuator: self.last_act,
            };
            for r in recorders.iter_mut() {
                r.record(&sample).map_err(RunError::Record)?;
            }
        }
        self.clock.schedule_next_control(&sc.timing, &mut self.rng);
        Ok(())
    }

    /// What the controller gets at `t_ns`: the held encoder count (or a fresh one) and accelerometer
    /// sample, or with ideal sensors the true angle and acceleration.
    fn read_sensors(&mut self, t_ns: u64, theta: f64) -> SensorSample {
        let s = &self.sc.sensors;
        if s.ideal {
            return SensorSample {
                timestamp_us: t_ns / 1000,
                encoder_count: 0,
                hub_angle_rad: theta,
                accel_counts: 0,
                tip_accel_mps2: self.plant.accel_mps2(self.axis),
            };
        }
        let count = if s.encoder.update_hz > 0.0 { self.encoder_count } else { s.encoder.count(theta) };
        SensorSample {
            timestamp_us: t_ns / 1000,
            encoder_count: count,
            hub_angle_rad: s.encoder.angle_rad(count),
            accel_counts: self.accel_counts,
            tip_accel_mps2: s.accel.counts_to_mps2(self.accel_counts),
        }
    }
}

/// Runs a loaded scenario with a given controller (the simulator never looks inside it).
pub fn run_with<F: Real>(
    loaded: &Loaded,
    controller: &mut dyn Controller<F>,
    recorders: &mut [&mut dyn Recorder],
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutcome, RunError> {
    let wall = Instant::now();
    let mut lp = Loop::<F>::new(loaded)?;
    lp.run(controller, recorders, progress)?;
    Ok(RunOutcome { summary: lp.metrics.summary(wall.elapsed().as_secs_f64()) })
}

/// A non-finite state, a hub spinning faster than 1e4 rad/s, or a joint folded past 90 degrees.
fn diverged(q: &[f64], qd: &[f64]) -> Option<String> {
    if q.iter().chain(qd).any(|v| !v.is_finite()) {
        return Some("non-finite state".into());
    }
    if qd[0].abs() > 1e4 {
        return Some(format!("hub rate {:.3e} rad/s", qd[0]));
    }
    if let Some((i, p)) = q.iter().enumerate().skip(1).find(|(_, p)| p.abs() > std::f64::consts::FRAC_PI_2) {
        return Some(format!("elastic joint {i} folded to {p:.3} rad"));
    }
    None
}
