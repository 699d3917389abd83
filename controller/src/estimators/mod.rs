//! Estimators: what the controller knows beyond the raw samples.
//!
//! - [`Levant1`], [`Levant2`]: Levant's robust exact differentiators (sliding-mode observers),
//!   first and second order, in the discrete form of docs/physics.md#the-estimators, with the *measured* sample
//!   time each step (robust to jitter).
//! - [`FilteredDerivative`]: the classic `w s / (s + w)` dirty derivative, for comparison and for
//!   reproducing rigs that used one.
//! - [`ElasticEstimator`]: the elastic coordinate from the tip accelerometer,
//!   `phi'' = a_tip / L - theta''`, integrated twice without drift (see its docs).
//! - [`SensorLoop`]: the paper's rig's own chain in its own fixed-period loop (slipped-RK4
//!   filters, a tanh observer), as its logs show it (docs/rig-estimators.md).

use crate::real::Real;

mod sensor_loop;

pub use sensor_loop::{FilterStep, SensorLoop, SensorLoopParams, SensorStep, StepFilter, TanhObserver};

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
            HubDifferentiator::Levant2 { lipschitz_radps3 } => pos("estimator.hub.lipschitz_radps3", lipschitz_radps3)?,
            HubDifferentiator::Levant1Cascade { vel_lipschitz_radps2, acc_lipschitz_radps3 } => {
                pos("estimator.hub.vel_lipschitz_radps2", vel_lipschitz_radps2)?;
                pos("estimator.hub.acc_lipschitz_radps3", acc_lipschitz_radps3)?;
            }
            HubDifferentiator::Filtered { vel_bandwidth_radps, acc_bandwidth_radps } => {
                pos("estimator.hub.vel_bandwidth_radps", vel_bandwidth_radps)?;
                pos("estimator.hub.acc_bandwidth_radps", acc_bandwidth_radps)?;
            }
            HubDifferentiator::SensorLoop(p) => p.validate().map_err(|e| e.renamed(sensor_loop_key))?,
        }
        pos("estimator.link_length_m", self.link_length_m)?;
        pos("estimator.accel_dc_block_secs", self.accel_dc_block_secs)?;
        pos("estimator.elastic_leak_secs", self.elastic_leak_secs)?;
        nonneg("estimator.hub_filter_secs", self.hub_filter_secs)?;
        nonneg("estimator.accel_filter_secs", self.accel_filter_secs)
    }
}

/// A [`SensorLoopParams`] field's name as a key of the controller's parameters.
fn sensor_loop_key(name: &'static str) -> &'static str {
    match name {
        "period_secs" => "estimator.hub.period_secs",
        "phase_secs" => "estimator.hub.phase_secs",
        "angle_filter_per_s" => "estimator.hub.angle_filter_per_s",
        "observer_gain_per_s" => "estimator.hub.observer_gain_per_s",
        "observer_slope_per_rad" => "estimator.hub.observer_slope_per_rad",
        "acc_filter_per_s" => "estimator.hub.acc_filter_per_s",
        "tip_filter_per_s" => "estimator.hub.tip_filter_per_s",
        other => other,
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
