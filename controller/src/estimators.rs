//! Estimators: what the controller knows beyond the raw samples.
//!
//! - [`Levant1`], [`Levant2`]: Levant's robust exact differentiators (sliding-mode observers),
//!   first and second order, in the discrete form of docs/physics.md#the-estimators, with the *measured* sample
//!   time each step (robust to jitter).
//! - [`FilteredDerivative`]: the classic `w s / (s + w)` dirty derivative, for comparison and for
//!   reproducing rigs that used one.
//! - [`ElasticEstimator`]: the elastic coordinate from the tip accelerometer,
//!   `phi'' = a_tip / L - theta''`, integrated twice without drift (see its docs).

use crate::real::Real;

/// First-order robust exact differentiator: `z0 -> f`, `z1 -> f'`, for `|f''| <= L`.
///
/// `sigma = z0 - f`; `z0 += T (-1.5 sqrt(L) sqrt|sigma| sign(sigma) + z1)`;
/// `z1 -= T 1.1 L sign(sigma)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Levant1<F> {
    /// Lipschitz constant of the derivative, `L >= sup |f''|`.
    pub lipschitz: F,
    /// Estimate of f.
    pub z0: F,
    /// Estimate of f'.
    pub z1: F,
    started: bool,
}

impl<F: Real> Levant1<F> {
    /// A differentiator for signals with `|f''| <= lipschitz`.
    pub fn new(lipschitz: F) -> Self {
        Self { lipschitz, z0: F::ZERO, z1: F::ZERO, started: false }
    }

    /// Takes the sample `f` taken `dt` after the previous one; returns `(f, f')` estimates. The first
    /// sample initialises `z0 = f`, `z1 = 0`.
    pub fn update(&mut self, f: F, dt: F) -> (F, F) {
        if !self.started {
            self.started = true;
            self.z0 = f;
            self.z1 = F::ZERO;
            return (self.z0, self.z1);
        }
        let l = self.lipschitz;
        let sigma = self.z0 - f;
        let z1 = self.z1;
        self.z0 += dt * (-F::c(1.5) * l.sqrt() * sigma.abs().sqrt() * sigma.sign() + z1);
        self.z1 -= dt * F::c(1.1) * l * sigma.sign();
        (self.z0, self.z1)
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        *self = Self::new(self.lipschitz);
    }
}

/// Second-order robust exact differentiator: `z0 -> f`, `z1 -> f'`, `z2 -> f''`, for
/// `|f'''| <= L`.
///
/// `z0 += T (-2 L^(1/3) |sigma|^(2/3) sign(sigma) + z1) + T^2/2 z2`,
/// `z1 += T (-2.12 L^(2/3) |sigma|^(1/3) sign(sigma) + z2)`, `z2 -= T 1.1 L sign(sigma)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Levant2<F> {
    /// Lipschitz constant of the second derivative, `L >= sup |f'''|`.
    pub lipschitz: F,
    l13: F,
    l23: F,
    /// Estimate of f.
    pub z0: F,
    /// Estimate of f'.
    pub z1: F,
    /// Estimate of f''.
    pub z2: F,
    started: bool,
}

impl<F: Real> Levant2<F> {
    /// A differentiator for signals with `|f'''| <= lipschitz`.
    pub fn new(lipschitz: F) -> Self {
        let l13 = lipschitz.cbrt();
        Self { lipschitz, l13, l23: l13 * l13, z0: F::ZERO, z1: F::ZERO, z2: F::ZERO, started: false }
    }

    /// Takes the sample `f` taken `dt` after the previous one; returns `(f, f', f'')` estimates.
    pub fn update(&mut self, f: F, dt: F) -> (F, F, F) {
        if !self.started {
            self.started = true;
            self.z0 = f;
            self.z1 = F::ZERO;
            self.z2 = F::ZERO;
            return (self.z0, self.z1, self.z2);
        }
        let sigma = self.z0 - f;
        let (z1, z2) = (self.z1, self.z2);
        // |sigma|^(1/3) sign(sigma) and |sigma|^(2/3) sign(sigma) from one cube root.
        let r13 = sigma.cbrt();
        let r23 = r13 * r13 * sigma.sign();
        self.z0 += dt * (-F::c(2.0) * self.l13 * r23 + z1) + F::c(0.5) * dt * dt * z2;
        self.z1 += dt * (-F::c(2.12) * self.l23 * r13 + z2);
        self.z2 -= dt * F::c(1.1) * self.lipschitz * sigma.sign();
        (self.z0, self.z1, self.z2)
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        *self = Self::new(self.lipschitz);
    }
}

/// First-order low-pass `y' = (x - y) / tau`, discretised exactly for a held input:
/// `y += (1 - exp(-dt/tau)) (x - y)`. The first sample initialises `y = x`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LowPass<F> {
    /// Time constant (s); 0 passes the input through.
    pub tau_secs: F,
    /// Output.
    pub y: F,
    started: bool,
}

impl<F: Real> LowPass<F> {
    /// A filter with time constant `tau_secs`.
    pub fn new(tau_secs: F) -> Self {
        Self { tau_secs, y: F::ZERO, started: false }
    }

    /// A filter already running, its output at `y` (to continue a logged filter).
    pub fn settled(tau_secs: F, y: F) -> Self {
        Self { tau_secs, y, started: true }
    }

    /// Filters one sample.
    pub fn update(&mut self, x: F, dt: F) -> F {
        if !self.started || self.tau_secs <= F::ZERO {
            self.started = true;
            self.y = x;
        } else {
            let a = F::ONE - (-dt / self.tau_secs).exp();
            self.y += a * (x - self.y);
        }
        self.y
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        *self = Self::new(self.tau_secs);
    }
}

/// Dirty derivative `w s / (s + w)`: `y = w (x - x_f)` with `x_f` the input low-passed at `w`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilteredDerivative<F> {
    /// Bandwidth (rad/s).
    pub bandwidth_radps: F,
    lp: LowPass<F>,
}

impl<F: Real> FilteredDerivative<F> {
    /// A derivative filtered at `bandwidth_radps`.
    pub fn new(bandwidth_radps: F) -> Self {
        Self { bandwidth_radps, lp: LowPass::new(F::ONE / bandwidth_radps) }
    }

    /// Takes one sample; returns the derivative estimate.
    pub fn update(&mut self, x: F, dt: F) -> F {
        let xf = self.lp.update(x, dt);
        // The first sample gives x_f = x, so 0.
        self.bandwidth_radps * (x - xf)
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.lp.reset();
    }
}

/// How the hub's velocity and acceleration are estimated from the encoder angle.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum HubDifferentiator {
    /// One second-order Levant differentiator on theta (the paper's choice).
    Levant2 {
        /// `L >= sup |theta'''|` (rad/s^3).
        lipschitz_radps3: f64,
    },
    /// Two first-order Levant differentiators in cascade (theta -> theta' -> theta'').
    Levant1Cascade {
        /// `L >= sup |theta''|` (rad/s^2).
        vel_lipschitz_radps2: f64,
        /// `L >= sup |theta'''|` (rad/s^3).
        acc_lipschitz_radps3: f64,
    },
    /// Dirty derivatives: theta' filtered at one bandwidth, theta'' as the filtered derivative of it.
    Filtered {
        /// Velocity bandwidth (rad/s).
        vel_bandwidth_radps: f64,
        /// Acceleration bandwidth (rad/s).
        acc_bandwidth_radps: f64,
    },
    /// The rig's own chain in its own fixed-period loop ([`SensorLoop`]): the angle and tip filters,
    /// the tanh observer and the acceleration filter, the law reading the latest completed step.
    /// It filters the angle and the tip acceleration itself (`hub_filter_secs` and
    /// `accel_filter_secs` then act before it and are normally 0).
    SensorLoop(SensorLoopParams),
}

impl Default for HubDifferentiator {
    fn default() -> Self {
        HubDifferentiator::Levant2 { lipschitz_radps3: 200.0 }
    }
}

/// Parameters of the estimator front end.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct EstimatorParams {
    /// Hub velocity/acceleration estimator. (default: second-order Levant, `L = 200 rad/s^3`)
    pub hub: HubDifferentiator,
    /// Distance from the hub axis to the accelerometer (m). (default: `0.5`)
    pub link_length_m: f64,
    /// Time constant of the DC blocker on the elastic acceleration, removing accelerometer bias (s).
    /// (default: `2.0`)
    pub accel_dc_block_secs: f64,
    /// Leak time constant of the two integrators that give phi' and phi (s). (default: `1.0`)
    pub elastic_leak_secs: f64,
    /// First-order filter on the encoder angle before differentiation (s); 0 = none. (default: `0`)
    pub hub_filter_secs: f64,
    /// First-order filter on the accelerometer (s); 0 = none. (default: `0`)
    pub accel_filter_secs: f64,
}

impl Default for EstimatorParams {
    fn default() -> Self {
        Self {
            hub: HubDifferentiator::default(),
            link_length_m: 0.5,
            accel_dc_block_secs: 2.0,
            elastic_leak_secs: 1.0,
            hub_filter_secs: 0.0,
            accel_filter_secs: 0.0,
        }
    }
}

impl EstimatorParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), crate::ParamError> {
        use crate::ParamError as E;
        let pos = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(E::NotPositive(name))
            }
        };
        let nonneg = |name: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(E::Negative(name))
            }
        };
        match self.hub {
            HubDifferentiator::Levant2 { lipschitz_radps3 } => pos("lipschitz_radps3", lipschitz_radps3)?,
            HubDifferentiator::Levant1Cascade { vel_lipschitz_radps2, acc_lipschitz_radps3 } => {
                pos("vel_lipschitz_radps2", vel_lipschitz_radps2)?;
                pos("acc_lipschitz_radps3", acc_lipschitz_radps3)?;
            }
            HubDifferentiator::Filtered { vel_bandwidth_radps, acc_bandwidth_radps } => {
                pos("vel_bandwidth_radps", vel_bandwidth_radps)?;
                pos("acc_bandwidth_radps", acc_bandwidth_radps)?;
            }
            HubDifferentiator::SensorLoop(p) => p.validate()?,
        }
        pos("link_length_m", self.link_length_m)?;
        pos("accel_dc_block_secs", self.accel_dc_block_secs)?;
        pos("elastic_leak_secs", self.elastic_leak_secs)?;
        nonneg("hub_filter_secs", self.hub_filter_secs)?;
        nonneg("accel_filter_secs", self.accel_filter_secs)
    }
}

/// The elastic coordinate from the tip accelerometer.
///
/// `phi'' = a_tip / L - theta''` (absolute tangential tip acceleration over the arm, minus the hub's
/// angular acceleration). Plain double integration of a biased MEMS signal drifts as `b t^2 / 2`;
/// here the acceleration first passes a DC blocker (a first-order high-pass with time constant
/// `accel_dc_block_secs`), and each of the two integrations leaks with time constant
/// `elastic_leak_secs`:
///
/// `phi' += dt (phi''_hp - phi' / tau)`, `phi += dt (phi' - phi / tau)`.
///
/// A constant bias therefore decays out instead of accumulating, and any bounded input gives a bounded
/// estimate. The price is a phase lead at low frequency: at the first link mode (about 40 rad/s here)
/// each leak shifts the phase by `atan(1 / (omega tau))`, about 1.4 degrees for `tau = 1 s`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElasticEstimator<F> {
    link_length_m: F,
    dc_block_secs: F,
    leak_secs: F,
    mean: F,
    /// phi (rad).
    pub phi: F,
    /// phi' (rad/s).
    pub phi_dot: F,
    /// phi'' (rad/s^2), DC-blocked.
    pub phi_ddot: F,
    started: bool,
}

impl<F: Real> ElasticEstimator<F> {
    /// An estimator for an accelerometer `link_length_m` from the axis.
    pub fn new(link_length_m: F, dc_block_secs: F, leak_secs: F) -> Self {
        Self { link_length_m, dc_block_secs, leak_secs, ..Default::default() }
    }

    /// Takes the tangential tip acceleration (m/s^2) and the hub acceleration estimate (rad/s^2).
    pub fn update(&mut self, tip_accel_mps2: F, theta_ddot: F, dt: F) -> (F, F, F) {
        let raw = tip_accel_mps2 / self.link_length_m - theta_ddot;
        if !self.started {
            self.started = true;
            self.mean = raw;
        } else {
            self.mean += dt / self.dc_block_secs * (raw - self.mean);
        }
        let x = raw - self.mean;
        self.phi_ddot = x;
        self.phi_dot += dt * (x - self.phi_dot / self.leak_secs);
        self.phi += dt * (self.phi_dot - self.phi / self.leak_secs);
        (self.phi, self.phi_dot, self.phi_ddot)
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        *self = Self::new(self.link_length_m, self.dc_block_secs, self.leak_secs);
    }
}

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
