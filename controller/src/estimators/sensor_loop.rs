//! The rig's estimators in their own fixed-period loop: first-order filters stepped as the rig
//! steps them, the tanh observer, and the loop that runs them on the controller's clock
//! (docs/rig-estimators.md).

use crate::real::Real;

/// How a first-order filter `y' = d (x - y)` advances over one fixed step `h`, with `z = d h`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FilterStep {
    /// Exact for an input held over the step: `y += (1 - e^-z) (x - y)`.
    #[default]
    Exact,
    /// The rig's (the authors' LabVIEW formula nodes): classical RK4 with each stage's state offset
    /// taken with the wrong sign (`k2 = h d (x - y + k1/2)` for `h d (x - (y + k1/2))`, and so on),
    /// which makes the step's gain `z + z^2/2 + z^3/6 + z^4/24`, `e^z - 1` to fourth order, instead
    /// of `1 - e^-z`: 0.030455 for 0.029554 at `d = 15 /s`, `h = 2 ms`.
    SlippedRk4,
}

impl FilterStep {
    /// The step's gain `g` in `y += g (x - y)` for `z = d h`.
    pub fn gain(self, z: f64) -> f64 {
        match self {
            FilterStep::Exact => 1.0 - libm::exp(-z),
            FilterStep::SlippedRk4 => z * (1.0 + z / 2.0 + z * z / 6.0 + z * z * z / 24.0),
        }
    }
}

/// A first-order filter stepped at a fixed period: `y += g (x - y)` with `g` from [`FilterStep`].
/// The first sample sets `y = x`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepFilter<F> {
    gain: F,
    /// Output.
    pub y: F,
    started: bool,
}

impl<F: Real> StepFilter<F> {
    /// A filter at rate `d_per_s` (1/s) stepped every `h_secs`.
    pub fn new(d_per_s: f64, h_secs: f64, step: FilterStep) -> Self {
        Self { gain: F::c(step.gain(d_per_s * h_secs)), y: F::ZERO, started: false }
    }

    /// A filter already at `y`, as if it had run there.
    pub fn settled(d_per_s: f64, h_secs: f64, step: FilterStep, y: F) -> Self {
        Self { y, started: true, ..Self::new(d_per_s, h_secs, step) }
    }

    /// The time constant of the continuous first-order filter that closes on a held input by the
    /// same factor a step (s): `-h / ln(1 - g)` for gain `g`; 64.7 ms for the rig's angle filter
    /// (`d = 15 /s`, `h = 2 ms`, slipped RK4).
    pub fn equivalent_tau_secs(d_per_s: f64, h_secs: f64, step: FilterStep) -> f64 {
        -h_secs / libm::log(1.0 - step.gain(d_per_s * h_secs))
    }

    /// One step.
    pub fn update(&mut self, x: F) -> F {
        if self.started {
            self.y += self.gain * (x - self.y);
        } else {
            self.started = true;
            self.y = x;
        }
        self.y
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.y = F::ZERO;
        self.started = false;
    }
}

/// `tanh x`, from one `e^-2|x|` (no overflow at any `x`).
fn tanh<F: Real>(x: F) -> F {
    let e = (F::c(2.0) * x.abs()).exp_neg();
    x.sign() * (F::ONE - e) / (F::ONE + e)
}

/// The rig's velocity and acceleration observer: `y1' = -k tanh(s (y1 - x))`,
/// `y2' = -k (y2 + k tanh(s (y1 - x)))`, one classical RK4 step per sample at a fixed `h` with `x`
/// held. `y1` follows `x` at a slope bounded by `k`; `y2` is that slope low-passed at `k`. The
/// velocity is the step's RK4 mean slope of `y1`, the (unfiltered) acceleration that of `y2`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TanhObserver<F> {
    k: F,
    s: F,
    h: F,
    y1: F,
    y2: F,
    started: bool,
}

impl<F: Real> TanhObserver<F> {
    /// An observer with gain `k_per_s` (1/s, the slope bound in rad/s), tanh slope `s_per_rad` and step
    /// `h_secs`.
    pub fn new(k_per_s: f64, s_per_rad: f64, h_secs: f64) -> Self {
        Self { k: F::c(k_per_s), s: F::c(s_per_rad), h: F::c(h_secs), ..Self::default() }
    }

    fn slopes(&self, y1: F, y2: F, x: F) -> (F, F) {
        let t = tanh(self.s * (y1 - x));
        (-self.k * t, -self.k * (y2 + self.k * t))
    }

    /// One step on the input `x`: `(velocity, acceleration)`. The first sample starts `y1` at `x`.
    pub fn update(&mut self, x: F) -> (F, F) {
        if !self.started {
            self.started = true;
            self.y1 = x;
            self.y2 = F::ZERO;
        }
        let (h, half, two, six) = (self.h, F::c(0.5) * self.h, F::c(2.0), F::c(6.0));
        let k1 = self.slopes(self.y1, self.y2, x);
        let k2 = self.slopes(self.y1 + half * k1.0, self.y2 + half * k1.1, x);
        let k3 = self.slopes(self.y1 + half * k2.0, self.y2 + half * k2.1, x);
        let k4 = self.slopes(self.y1 + h * k3.0, self.y2 + h * k3.1, x);
        let m1 = (k1.0 + two * k2.0 + two * k3.0 + k4.0) / six;
        let m2 = (k1.1 + two * k2.1 + two * k3.1 + k4.1) / six;
        self.y1 += h * m1;
        self.y2 += h * m2;
        (m1, m2)
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        *self = Self { y1: F::ZERO, y2: F::ZERO, started: false, ..*self };
    }
}

/// The rig's sensor loop, as the paper's logs and the authors' VIs show it: its own loop, strictly
/// every `period_secs` at `phase_secs` on the controller's clock, with that period as `dt` in every
/// formula. Per step: the angle through a first-order filter (`angle_filter_per_s`), velocity and
/// acceleration from a [`TanhObserver`] on the filtered angle, the acceleration through a second
/// filter (`acc_filter_per_s`), the tip acceleration through a third (`tip_filter_per_s`); the
/// filters stepped as `filter_step` says (the rig's is [`FilterStep::SlippedRk4`]). The control law
/// reads the latest completed step.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SensorLoopParams {
    /// The loop's period (s). (default: `0.002`)
    pub period_secs: f64,
    /// Its first step's time on the controller's clock (s), in `[0, period_secs)`. (default: `0`)
    pub phase_secs: f64,
    /// Rate of the angle filter (1/s). (default: `15`)
    pub angle_filter_per_s: f64,
    /// Observer gain `k` (1/s). (default: `100`)
    pub observer_gain_per_s: f64,
    /// Observer tanh slope `s` (1/rad). (default: `2.5`)
    pub observer_slope_per_rad: f64,
    /// Rate of the acceleration filter (1/s). (default: `5`)
    pub acc_filter_per_s: f64,
    /// Rate of the tip acceleration filter (1/s). (default: `15`)
    pub tip_filter_per_s: f64,
    /// How the filters step. (default: `slipped-rk4`, the rig's)
    pub filter_step: FilterStep,
}

impl Default for SensorLoopParams {
    fn default() -> Self {
        Self {
            period_secs: 0.002,
            phase_secs: 0.0,
            angle_filter_per_s: 15.0,
            observer_gain_per_s: 100.0,
            observer_slope_per_rad: 2.5,
            acc_filter_per_s: 5.0,
            tip_filter_per_s: 15.0,
            filter_step: FilterStep::SlippedRk4,
        }
    }
}

impl SensorLoopParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), crate::ParamError> {
        use crate::ParamError as E;
        for (name, v) in [
            ("period_secs", self.period_secs),
            ("angle_filter_per_s", self.angle_filter_per_s),
            ("observer_gain_per_s", self.observer_gain_per_s),
            ("observer_slope_per_rad", self.observer_slope_per_rad),
            ("acc_filter_per_s", self.acc_filter_per_s),
            ("tip_filter_per_s", self.tip_filter_per_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(E::NotPositive(name));
            }
        }
        if !(self.phase_secs.is_finite() && self.phase_secs >= 0.0 && self.phase_secs < self.period_secs) {
            return Err(E::PhaseOutsidePeriod("phase_secs"));
        }
        // `y += g (x - y)` is stable for 0 < g < 2; the slipped RK4's gain passes 2 at d h = 1.105.
        for (name, d) in [
            ("angle_filter_per_s", self.angle_filter_per_s),
            ("acc_filter_per_s", self.acc_filter_per_s),
            ("tip_filter_per_s", self.tip_filter_per_s),
        ] {
            if self.filter_step.gain(d * self.period_secs) >= 2.0 {
                return Err(E::UnstableStep(name));
            }
        }
        Ok(())
    }
}

/// What one step of the [`SensorLoop`] gives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorStep<F> {
    /// Filtered angle (rad).
    pub theta_rad: F,
    /// Velocity (rad/s).
    pub theta_dot_radps: F,
    /// Filtered acceleration (rad/s^2).
    pub theta_ddot_radps2: F,
    /// Filtered tip acceleration (m/s^2).
    pub tip_accel_mps2: F,
}

/// The rig's sensor loop ([`SensorLoopParams`]), advanced by the controller's clock: each
/// [`SensorLoop::advance_to`] runs every step due since the last one, on the latest measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorLoop<F> {
    angle: StepFilter<F>,
    observer: TanhObserver<F>,
    acc: StepFilter<F>,
    tip: StepFilter<F>,
    period_us: u64,
    phase_us: u64,
    next_us: Option<u64>,
    /// The latest completed step.
    pub last: SensorStep<F>,
}

impl<F: Real> SensorLoop<F> {
    /// A loop with validated parameters.
    pub fn new(p: &SensorLoopParams) -> Self {
        let h = p.period_secs;
        Self {
            angle: StepFilter::new(p.angle_filter_per_s, h, p.filter_step),
            observer: TanhObserver::new(p.observer_gain_per_s, p.observer_slope_per_rad, h),
            acc: StepFilter::new(p.acc_filter_per_s, h, p.filter_step),
            tip: StepFilter::new(p.tip_filter_per_s, h, p.filter_step),
            period_us: (libm::round(h * 1e6) as u64).max(1),
            phase_us: libm::round(p.phase_secs * 1e6) as u64,
            next_us: None,
            last: SensorStep::default(),
        }
    }

    /// One step on the raw angle and tip acceleration.
    pub fn step(&mut self, angle_rad: F, tip_accel_mps2: F) -> SensorStep<F> {
        let theta = self.angle.update(angle_rad);
        self.step_filtered(theta, tip_accel_mps2)
    }

    /// One step on an angle already through the angle filter (a log's angle column).
    pub fn step_filtered(&mut self, theta_rad: F, tip_accel_mps2: F) -> SensorStep<F> {
        let (v, a) = self.observer.update(theta_rad);
        self.last = SensorStep {
            theta_rad,
            theta_dot_radps: v,
            theta_ddot_radps2: self.acc.update(a),
            tip_accel_mps2: self.tip.update(tip_accel_mps2),
        };
        self.last
    }

    /// Runs every step due at or before `now_us` (the steps at `phase + k period`) on this
    /// measurement, and gives the latest completed one. Before the first step is due, the measurement
    /// as it is, at rest.
    pub fn advance_to(&mut self, now_us: u64, angle_rad: F, tip_accel_mps2: F) -> SensorStep<F> {
        let mut next = self.next_us.unwrap_or(self.phase_us);
        if next == self.phase_us && next > now_us {
            // No step has completed yet.
            self.last = SensorStep { theta_rad: angle_rad, tip_accel_mps2, ..SensorStep::default() };
        }
        while next <= now_us {
            self.step(angle_rad, tip_accel_mps2);
            next += self.period_us;
        }
        self.next_us = Some(next);
        self.last
    }

    /// Forgets every state.
    pub fn reset(&mut self) {
        self.angle.reset();
        self.observer.reset();
        self.acc.reset();
        self.tip.reset();
        self.next_us = None;
        self.last = SensorStep::default();
    }
}
