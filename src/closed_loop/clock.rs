//! The loop's clock: integer nanoseconds, so events meant to coincide do.
//!
//! It keeps the times of the next control sample (the scenario's period with its jitter and
//! stalls, or a replayed log's sample times), of the next accelerometer and encoder updates, and
//! of the commands sampled but not yet applied (latency). The loop asks it what comes next; it
//! steps nothing itself.

use std::collections::VecDeque;

use rand_chacha::ChaCha8Rng;

use super::scenario::Loaded;
use super::sensors::TimingParams;

/// Seconds to the clock's nanoseconds, rounded.
pub fn secs_to_ns(s: f64) -> u64 {
    (s * 1e9).round() as u64
}

/// A sensor's update times: update `k` at `round(k / rate)` ns, so the rate does not drift.
#[derive(Clone, Debug)]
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

/// Which sensor updates next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorKind {
    /// The tip accelerometer.
    Accelerometer,
    /// The hub encoder (when it updates at its own rate).
    Encoder,
    /// The strain gauge (where the scenario has one).
    Gauge,
}

/// The loop's clock.
#[derive(Clone, Debug)]
pub struct Clock {
    /// Now (ns).
    pub t_ns: u64,
    /// The end of the run (ns).
    pub end_ns: u64,
    /// The next control sample (ns); `u64::MAX` when a replayed clock has no more.
    pub next_control: u64,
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
    /// `u64::MAX`: no gauge.
    next_gauge: u64,
    gauge: Periodic,
    /// Commands sampled but not yet applied (latency), in time order: `(due ns, command)`.
    pub pending: VecDeque<(u64, f64)>,
    /// Delay from a sample to its command taking effect (ns).
    pub latency_ns: u64,
}

impl Clock {
    /// The clock of a loaded scenario at `t = 0`.
    pub fn new(loaded: &Loaded) -> Self {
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
            next_gauge: if sc.sensors.deflection.is_some() { 0 } else { u64::MAX },
            gauge: Periodic { period_secs: sc.sensors.deflection.map_or(0.0, |d| 1.0 / d.rate_hz), k: 0 },
            pending: VecDeque::new(),
            latency_ns: secs_to_ns(sc.timing.latency_secs),
        }
    }

    /// Now (s).
    pub fn t_secs(&self) -> f64 {
        self.t_ns as f64 * 1e-9
    }

    /// The next time the held torque may change (a control sample or a command taking effect), or
    /// the end: the physics steps between two such times are equal.
    pub fn next_boundary(&self) -> u64 {
        self.next_control.min(self.pending.front().map_or(u64::MAX, |p| p.0)).min(self.end_ns)
    }

    /// The next sensor update and which sensor it is (the accelerometer first, the gauge last, when
    /// they fall together).
    pub fn next_sensor(&self) -> (u64, SensorKind) {
        let first = if self.next_accel <= self.next_encoder {
            (self.next_accel, SensorKind::Accelerometer)
        } else {
            (self.next_encoder, SensorKind::Encoder)
        };
        if self.next_gauge < first.0 {
            (self.next_gauge, SensorKind::Gauge)
        } else {
            first
        }
    }

    /// Moves the given sensor's next update one period on.
    pub fn sensor_taken(&mut self, kind: SensorKind) {
        match kind {
            SensorKind::Accelerometer => self.next_accel = self.accel.next(),
            SensorKind::Encoder => self.next_encoder = self.encoder.next(),
            SensorKind::Gauge => self.next_gauge = self.gauge.next(),
        }
    }

    /// The command due to take effect now or earlier, the last of them, if any (taken off the
    /// queue).
    pub fn take_due_command(&mut self) -> Option<f64> {
        let mut u = None;
        while let Some(&(at, v)) = self.pending.front() {
            if at > self.t_ns {
                break;
            }
            u = Some(v);
            self.pending.pop_front();
        }
        u
    }

    /// Schedules the control sample after the current one: one period on (drawing jitter and
    /// stalls from `rng` when the scenario has them), or the replayed log's next sample time.
    pub fn schedule_next_control(&mut self, timing: &TimingParams, rng: &mut ChaCha8Rng) {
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
