//! The run loop: it owns the order and the clock.
//!
//! plant -> sensor models -> the controller crate's [`Device`] -> [`control_step`] -> actuator ->
//! plant. Events (control samples, accelerometer updates, delayed command application) are kept on
//! an integer-nanosecond clock; between two events the plant advances in equal steps no longer than
//! `physics.dt_max_secs`, with the actuator (back-EMF, friction) re-evaluated every step. Ground
//! truth goes to the recorders only; the controller sees nothing but [`Measurement`]s.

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
use super::scenario::{Backend, Loaded, Precision};
use super::sensors::AccelAxis;
use crate::plant::kinematics::{PlanarChain, TipKinematics};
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
    Plant(#[from] crate::plant::chain::ChainError),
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

/// Runs a loaded scenario with a given controller (the simulator never looks inside it).
pub fn run_with<F: Real>(
    loaded: &Loaded,
    controller: &mut dyn Controller<F>,
    recorders: &mut [&mut dyn Recorder],
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutcome, RunError> {
    let wall = Instant::now();
    let sc = &loaded.scenario;
    let model = &loaded.model;
    let lumped = LumpedModel::from_model(model);
    let mobility = lumped.mass.clone().try_inverse().map_or(1.0 / lumped.mass[(0, 0)], |m| m[(0, 0)]);
    let dt_max = sc.physics.dt_max_secs;
    let mut plant = match sc.physics.backend {
        Backend::Rapier => Plant::rapier(model, sc.chain_params(dt_max))?,
        Backend::Lumped => Plant::lumped(model, dt_max),
    };
    let planar = PlanarChain::new(model);
    let modes = lumped.modes(false);
    let mut actuator = Actuator::new(sc.actuator, mobility);
    let mut rng = ChaCha8Rng::seed_from_u64(sc.seed);
    let sensors = sc.sensors;
    let accel = sensors.accel;
    let enc = sensors.encoder;

    let end_ns = secs_to_ns(sc.duration_secs);
    let odr_ns = secs_to_ns(1.0 / accel.odr_hz).max(1);
    let mut t_ns: u64 = 0;
    // Replayed sample times (a logged experiment's), or the scenario's clock.
    let replay: Option<Vec<u64>> =
        loaded.sample_times_secs.as_ref().map(|v| v.iter().map(|&t| secs_to_ns(t.max(0.0))).collect());
    let mut replay_k = 0usize;
    let mut next_control: u64 = replay.as_ref().map_or(0, |r| r.first().copied().unwrap_or(u64::MAX));
    let mut next_accel: u64 = 0;
    // The encoder's own clock when it updates slower than the loop (u64::MAX: never an event).
    let enc_ns = if enc.update_hz > 0.0 { secs_to_ns(1.0 / enc.update_hz).max(1) } else { 0 };
    let mut next_encoder: u64 = if enc_ns > 0 { 0 } else { u64::MAX };
    let mut encoder_count: i64 = 0;
    let mut pending: VecDeque<(u64, f64)> = VecDeque::new();
    let latency_ns = secs_to_ns(sc.timing.latency_secs);
    let mut u_applied = 0.0;
    let mut accel_counts: i16 = 0;
    let mut last_act = ActuatorOutput::default();
    let mut device = SimDevice::<F> { next: Measurement::default(), applied: None };
    let mut metrics = Metrics::default();
    let mut last_progress = 0.0;

    let truth_at = |plant: &Plant| -> Truth {
        let (q, qd, qdd) = plant.state();
        Truth { q: q.to_vec(), qd: qd.to_vec(), qdd: qdd.to_vec(), tip: planar.tip_inset(q, qd, qdd, accel.inset_m) }
    };
    let read_axis = |tip: &TipKinematics| match accel.axis {
        AccelAxis::Tangential => tip.tangential_mps2,
        AccelAxis::Radial => tip.radial_mps2,
    };

    loop {
        // Accelerometer update (sample and hold at the output data rate).
        if t_ns == next_accel {
            let truth = truth_at(&plant);
            accel_counts = accel.sample_counts(read_axis(&truth.tip), &mut rng);
            next_accel += odr_ns;
        }
        if t_ns == next_encoder {
            encoder_count = enc.count(plant.state().0[0]);
            next_encoder += enc_ns;
        }
        // Delayed commands take effect.
        while pending.front().is_some_and(|&(at, _)| at <= t_ns) {
            if let Some((_, u)) = pending.pop_front() {
                u_applied = u;
            }
        }
        if t_ns == next_control {
            let truth = truth_at(&plant);
            let q = &truth.q;
            let t = t_ns as f64 * 1e-9;
            let sensor = if sensors.ideal {
                SensorSample {
                    timestamp_us: t_ns / 1000,
                    encoder_count: 0,
                    hub_angle_rad: q[0],
                    accel_counts: 0,
                    tip_accel_mps2: read_axis(&truth.tip),
                }
            } else {
                let count = if enc_ns > 0 { encoder_count } else { enc.count(q[0]) };
                SensorSample {
                    timestamp_us: t_ns / 1000,
                    encoder_count: count,
                    hub_angle_rad: enc.angle_rad(count),
                    accel_counts,
                    tip_accel_mps2: accel.counts_to_mps2(accel_counts),
                }
            };
            device.next = Measurement {
                timestamp_us: sensor.timestamp_us,
                hub_angle_rad: F::c(sensor.hub_angle_rad),
                tip_accel_mps2: F::c(sensor.tip_accel_mps2),
            };
            let cmd = match control_step(&mut device, controller, &sc.reference, 0) {
                Ok(c) => c,
                Err(never) => match never {},
            };
            let u = device.applied.take().map_or(0.0, |u| u.to_f64());
            if latency_ns == 0 {
                u_applied = u;
            } else {
                pending.push_back((t_ns + latency_ns, u));
            }
            let reference = sc.reference.sample::<f64>(t);
            let e = reference.pos_rad - q[0];
            metrics.push(t, e, u, truth.tip.deflection_m, truth.tip.tangential_mps2);
            metrics.push_measured(t, reference.pos_rad - cmd.terms.estimates.theta_rad.to_f64());
            metrics.push_modal(&modes.modal_energy_j(&lumped.mass, &truth.q, &truth.qd));
            let sample = LoopSample {
                t_secs: t,
                reference,
                sensors: sensor,
                command: cast_command(&cmd),
                weights: controller.weights().iter().map(|w| w.to_f64()).collect(),
                actuator: last_act,
                truth,
            };
            for r in recorders.iter_mut() {
                r.record(&sample).map_err(RunError::Record)?;
            }
            next_control = match &replay {
                None => next_control + secs_to_ns(sc.timing.next_period(&mut rng)).max(1),
                Some(r) => {
                    replay_k += 1;
                    r.get(replay_k).copied().filter(|&t| t > t_ns).unwrap_or(u64::MAX)
                }
            };
            let frac = t / sc.duration_secs;
            if frac - last_progress >= 0.01 {
                last_progress = frac;
                progress(frac);
            }
        }
        if t_ns >= end_ns {
            break;
        }
        // Advance to the next event.
        let next_event =
            next_control.min(next_accel).min(next_encoder).min(pending.front().map_or(u64::MAX, |p| p.0)).min(end_ns);
        let span = next_event - t_ns;
        let n = span.div_ceil(secs_to_ns(dt_max).max(1)).max(1);
        let h = span as f64 * 1e-9 / n as f64;
        for _ in 0..n {
            let omega = plant.state().1[0];
            last_act = actuator.step(u_applied, omega, h);
            plant.step(last_act.hub_torque_nm, h);
            let (q, qd, _) = plant.state();
            if let Some(reason) = diverged(q, qd) {
                return Err(RunError::Diverged { time_secs: t_ns as f64 * 1e-9 + h, reason });
            }
        }
        t_ns = next_event;
    }
    Ok(RunOutcome { summary: metrics.summary(wall.elapsed().as_secs_f64()) })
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
