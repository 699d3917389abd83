//! The only path from the plant to the controller: the hub encoder, the MMA8452Q at the tip, and
//! the loop's timing. Every random draw comes from the run's one seeded generator.

use flexlink_controller::driver::mma8452q::Range;
use rand::RngExt as _;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::plant::range::{at_least, at_most, nonneg, positive, OutOfRange};

/// Standard gravity (m/s^2).
pub const G0: f64 = 9.80665;

/// Incremental encoder on the hub.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EncoderParams {
    /// Counts per hub revolution (quadrature counts). (default: `4096`)
    pub counts_per_rev: u32,
    /// Rate at which the count reaches the controller, held between updates (Hz); 0 = fresh at
    /// every control sample. (default: `0`)
    pub update_hz: f64,
}

impl Default for EncoderParams {
    fn default() -> Self {
        Self { counts_per_rev: 4096, update_hz: 0.0 }
    }
}

impl EncoderParams {
    /// The count for a true angle (rounded towards minus infinity, as a counter from 0 at rest).
    pub fn count(&self, theta_rad: f64) -> i64 {
        (theta_rad * self.counts_per_rev as f64 / std::f64::consts::TAU).floor() as i64
    }

    /// The angle a count stands for (rad).
    pub fn angle_rad(&self, count: i64) -> f64 {
        count as f64 * std::f64::consts::TAU / self.counts_per_rev as f64
    }
}

/// Which accelerometer axis the controller reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum AccelAxis {
    /// Tangent to the link (the bending direction). The paper's.
    #[default]
    Tangential,
    /// Along the link (centripetal).
    Radial,
}

/// MMA8452Q at the tip.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AccelParams {
    /// Full scale: `2`, `4` or `8` (g), the MMA8452Q's ranges. (default: `2`)
    pub range_g: Range,
    /// Output data rate (Hz), at most 800; samples are held between updates. (default: `800`)
    pub odr_hz: f64,
    /// Noise density (ug/sqrt(Hz)); the RMS noise is `density sqrt(odr/2)`. (default: `99`)
    pub noise_density_ug_per_sqrt_hz: f64,
    /// Zero-g offset of the read axis (g). (default: `0.02`)
    pub offset_g: f64,
    /// Distance of the sensor inwards from the tip, along the link (m). (default: `0`)
    pub inset_m: f64,
    /// The axis the controller reads. (default: `tangential`)
    pub axis: AccelAxis,
}

impl Default for AccelParams {
    fn default() -> Self {
        Self {
            range_g: Range::G2,
            odr_hz: 800.0,
            noise_density_ug_per_sqrt_hz: 99.0,
            offset_g: 0.02,
            inset_m: 0.0,
            axis: AccelAxis::Tangential,
        }
    }
}

impl EncoderParams {
    /// Checks ranges; keys are below `encoder`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        if self.counts_per_rev == 0 {
            return Err(OutOfRange::new("counts_per_rev", "must be > 0"));
        }
        let hz = self.update_hz;
        if hz != 0.0 && !(hz.is_finite() && (1.0..=1e6).contains(&hz)) {
            return Err(OutOfRange::new(
                "update_hz",
                format!("{hz} must be 0 (a fresh count at every control sample) or lie in [1, 1e6] Hz"),
            ));
        }
        Ok(())
    }
}

impl AccelParams {
    /// Checks ranges; keys are below `accel`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        positive("odr_hz", self.odr_hz)?;
        if self.odr_hz > 800.0 {
            return Err(OutOfRange::new("odr_hz", format!("{} exceeds the MMA8452Q's 800 Hz", self.odr_hz)));
        }
        at_least("odr_hz", self.odr_hz, 1.0, "Hz")?;
        nonneg("noise_density_ug_per_sqrt_hz", self.noise_density_ug_per_sqrt_hz)?;
        if !self.offset_g.is_finite() {
            return Err(OutOfRange::new("offset_g", "must be finite"));
        }
        nonneg("inset_m", self.inset_m)
    }

    /// Counts per g of the 12-bit output at this range (1024, 512, 256).
    pub fn counts_per_g(&self) -> f64 {
        f64::from(self.range_g.counts_per_g())
    }

    /// RMS noise of one sample (g).
    pub fn noise_rms_g(&self) -> f64 {
        self.noise_density_ug_per_sqrt_hz * 1e-6 * (0.5 * self.odr_hz).sqrt()
    }

    /// One 12-bit sample (counts) of a true acceleration (m/s^2): offset, noise, rounding,
    /// saturation at the range.
    pub fn sample_counts(&self, accel_mps2: f64, rng: &mut ChaCha8Rng) -> i16 {
        let noise: f64 = StandardNormal.sample(rng);
        let g = accel_mps2 / G0 + self.offset_g + self.noise_rms_g() * noise;
        (g * self.counts_per_g()).round().clamp(-2048.0, 2047.0) as i16
    }

    /// The acceleration a count stands for (m/s^2).
    pub fn counts_to_mps2(&self, counts: i16) -> f64 {
        counts as f64 / self.counts_per_g() * G0
    }
}

/// A strain gauge at the link's root, calibrated (as Quanser's rotary flexible link reports it) to
/// the link's deflection angle `alpha`: the tip's angle seen from the hub, from the hub's line,
/// `alpha = asin(w / r)` for the tip's deflection `w` and its radius `r` with the link straight
/// (docs/physics.md#the-strain-gauge).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DeflectionParams {
    /// White noise on each reading, RMS (rad). (default: `0`)
    pub noise_rad: f64,
    /// The reading is rounded to a multiple of this (rad), its converter's step; 0 = none.
    /// (default: `0`)
    pub resolution_rad: f64,
    /// Sample rate (Hz); the reading is held between samples. (default: `1000`)
    pub rate_hz: f64,
}

impl Default for DeflectionParams {
    fn default() -> Self {
        Self { noise_rad: 0.0, resolution_rad: 0.0, rate_hz: 1000.0 }
    }
}

impl DeflectionParams {
    /// Checks ranges; keys are below `deflection`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        nonneg("noise_rad", self.noise_rad)?;
        nonneg("resolution_rad", self.resolution_rad)?;
        at_most("resolution_rad", self.resolution_rad, 0.1, "rad")?;
        positive("rate_hz", self.rate_hz)?;
        at_most("rate_hz", self.rate_hz, 1e6, "Hz")
    }

    /// A reading of the true deflection angle `alpha_rad`: noise from `rng`, then the resolution.
    pub fn sample(&self, alpha_rad: f64, rng: &mut ChaCha8Rng) -> f64 {
        let noisy = if self.noise_rad > 0.0 {
            let n: f64 = StandardNormal.sample(rng);
            alpha_rad + self.noise_rad * n
        } else {
            alpha_rad
        };
        if self.resolution_rad > 0.0 {
            (noisy / self.resolution_rad).round() * self.resolution_rad
        } else {
            noisy
        }
    }
}

/// The link's deflection angle of a deflection `deflection_m` at `radius_m` from the hub axis (rad).
pub fn deflection_angle_rad(deflection_m: f64, radius_m: f64) -> f64 {
    (deflection_m / radius_m).clamp(-1.0, 1.0).asin()
}

/// The sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SensorParams {
    /// Hub encoder.
    pub encoder: EncoderParams,
    /// Tip accelerometer.
    pub accel: AccelParams,
    /// A strain gauge reading the link's deflection angle. (default: none)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deflection: Option<DeflectionParams>,
    /// Ideal sensors: the controller sees the true hub angle and tip acceleration at every sample
    /// (no quantisation, noise, offset or hold). For checks, not for results. (default: `false`)
    pub ideal: bool,
}

impl SensorParams {
    /// Checks ranges; keys are below `sensors`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        self.encoder.validate().map_err(|e| e.below("encoder"))?;
        if let Some(d) = &self.deflection {
            d.validate().map_err(|e| e.below("deflection"))?;
        }
        self.accel.validate().map_err(|e| e.below("accel"))
    }
}

/// The control loop's clock.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TimingParams {
    /// Nominal control period (s). (default: `1/1200`, the paper's ~1.2 kHz)
    pub period_secs: f64,
    /// Each period is drawn uniformly from `period +- jitter` (s). (default: `0`)
    pub jitter_secs: f64,
    /// Delay from taking a sample to applying its command (s). (default: `0`)
    pub latency_secs: f64,
    /// Mean time between loop stalls (s): each period stalls with probability
    /// `period / stall_every_secs`; 0 = never. (default: `0`)
    pub stall_every_secs: f64,
    /// A stall adds a delay drawn uniformly from `[0, stall_max_secs]` to its period, the command
    /// held meanwhile (s). (default: `0`)
    pub stall_max_secs: f64,
    /// A logged run (10-column log or run MCAP, relative to the scenario file) whose sample times
    /// the loop replays, from its first sample at `t = 0`, instead of the clock above; the run ends
    /// at its last sample if that comes before `duration_secs`. (default: none)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay_log: Option<std::path::PathBuf>,
}

impl Default for TimingParams {
    fn default() -> Self {
        Self {
            period_secs: 1.0 / 1200.0,
            jitter_secs: 0.0,
            latency_secs: 0.0,
            stall_every_secs: 0.0,
            stall_max_secs: 0.0,
            replay_log: None,
        }
    }
}

impl TimingParams {
    /// Checks ranges; keys are below `timing`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        positive("period_secs", self.period_secs)?;
        if self.period_secs < 1e-5 {
            return Err(OutOfRange::new("period_secs", "shorter than 10 us"));
        }
        at_most("period_secs", self.period_secs, 1.0, "s")?;
        nonneg("jitter_secs", self.jitter_secs)?;
        if self.jitter_secs >= self.period_secs {
            return Err(OutOfRange::new("jitter_secs", "must be smaller than timing.period_secs"));
        }
        nonneg("latency_secs", self.latency_secs)?;
        at_most("latency_secs", self.latency_secs, 1.0, "s")?;
        nonneg("stall_every_secs", self.stall_every_secs)?;
        nonneg("stall_max_secs", self.stall_max_secs)?;
        at_most("stall_max_secs", self.stall_max_secs, 1.0, "s")?;
        if self.replay_log.is_some() && (self.jitter_secs > 0.0 || self.stall_every_secs > 0.0) {
            return Err(OutOfRange::new(
                "replay_log",
                "a replayed clock has its own jitter and stalls: set no jitter_secs or stall_every_secs",
            ));
        }
        if self.stall_every_secs > 0.0 && self.stall_every_secs < self.period_secs {
            return Err(OutOfRange::new("stall_every_secs", "must be 0 (no stalls) or at least timing.period_secs"));
        }
        Ok(())
    }

    /// The next period. Draws from `rng` only for what is switched on (jitter, stalls), so a
    /// scenario without them keeps its random stream.
    pub fn next_period(&self, rng: &mut ChaCha8Rng) -> f64 {
        let mut p = self.period_secs;
        if self.jitter_secs > 0.0 {
            p += self.jitter_secs * rng.random_range(-1.0..1.0);
        }
        if self.stall_every_secs > 0.0 && rng.random::<f64>() < self.period_secs / self.stall_every_secs {
            p += self.stall_max_secs * rng.random::<f64>();
        }
        p
    }
}
