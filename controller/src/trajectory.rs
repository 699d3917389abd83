//! Reference trajectories: each gives position and its first three derivatives (the law needs the
//! derivative of `s_r`, which holds the reference's third derivative).

use crate::real::Real;

/// The reference at one instant: hub angle and its derivatives (rad, rad/s, rad/s^2, rad/s^3).
/// The elastic reference is zero (`phi_d = 0`), as in the paper.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference<F> {
    /// `theta_d` (rad).
    pub pos_rad: F,
    /// `theta_d'` (rad/s).
    pub vel_radps: F,
    /// `theta_d''` (rad/s^2).
    pub acc_radps2: F,
    /// `theta_d'''` (rad/s^3).
    pub jerk_radps3: F,
}

impl<F: Real> Reference<F> {
    /// All four values finite.
    pub fn is_finite(&self) -> bool {
        self.pos_rad.is_finite()
            && self.vel_radps.is_finite()
            && self.acc_radps2.is_finite()
            && self.jerk_radps3.is_finite()
    }
}

/// A reference trajectory, evaluated in `f64` time (seconds since the run started).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum Trajectory {
    /// `theta_d = offset + amplitude cos(omega t)`; the paper's is amplitude pi/4, omega pi.
    Cosine {
        /// Amplitude (rad).
        amplitude_rad: f64,
        /// Angular frequency (rad/s).
        omega_radps: f64,
        /// Offset (rad).
        #[cfg_attr(feature = "serde", serde(default))]
        offset_rad: f64,
    },
    /// Minimum-jerk point-to-point move from `from_rad` to `to_rad`, starting at `start_secs`,
    /// lasting `duration_secs` (a smoothed step): `x = x0 + (x1 - x0)(10 u^3 - 15 u^4 + 6 u^5)`.
    MinJerk {
        /// Start angle (rad).
        from_rad: f64,
        /// End angle (rad).
        to_rad: f64,
        /// When the move starts (s).
        #[cfg_attr(feature = "serde", serde(default))]
        start_secs: f64,
        /// How long it lasts (s).
        duration_secs: f64,
    },
    /// Linear chirp `amplitude sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T)))` for `t` in `[0, T]`, then
    /// held at zero rate.
    Chirp {
        /// Amplitude (rad).
        amplitude_rad: f64,
        /// Start frequency (Hz).
        f0_hz: f64,
        /// End frequency (Hz).
        f1_hz: f64,
        /// Sweep time T (s).
        duration_secs: f64,
    },
}

impl Trajectory {
    /// The paper's reference: `(pi/4) cos(pi t)`.
    pub const PAPER: Trajectory = Trajectory::Cosine {
        amplitude_rad: core::f64::consts::FRAC_PI_4,
        omega_radps: core::f64::consts::PI,
        offset_rad: 0.0,
    };

    /// Evaluates at `t_secs`, in `f64` with sines and cosines at `F`'s precision
    /// ([`Real::sin_cos_phase`]), delivered in `F`.
    pub fn sample<F: Real>(&self, t_secs: f64) -> Reference<F> {
        let [p, v, a, j] = self.sample_f64::<F>(t_secs);
        Reference { pos_rad: F::c(p), vel_radps: F::c(v), acc_radps2: F::c(a), jerk_radps3: F::c(j) }
    }

    fn sample_f64<F: Real>(&self, t: f64) -> [f64; 4] {
        match *self {
            Trajectory::Cosine { amplitude_rad: a, omega_radps: w, offset_rad } => {
                let (s, c) = F::sin_cos_phase(w * t);
                [offset_rad + a * c, -a * w * s, -a * w * w * c, a * w * w * w * s]
            }
            Trajectory::MinJerk { from_rad, to_rad, start_secs, duration_secs: d } => {
                let u = ((t - start_secs) / d).clamp(0.0, 1.0);
                let dx = to_rad - from_rad;
                if t <= start_secs {
                    return [from_rad, 0.0, 0.0, 0.0];
                }
                if t >= start_secs + d {
                    return [to_rad, 0.0, 0.0, 0.0];
                }
                let (u2, u3) = (u * u, u * u * u);
                [
                    from_rad + dx * (10.0 * u3 - 15.0 * u3 * u + 6.0 * u3 * u2),
                    dx / d * (30.0 * u2 - 60.0 * u3 + 30.0 * u2 * u2),
                    dx / (d * d) * (60.0 * u - 180.0 * u2 + 120.0 * u3),
                    dx / (d * d * d) * (60.0 - 360.0 * u + 360.0 * u2),
                ]
            }
            Trajectory::Chirp { amplitude_rad: a, f0_hz, f1_hz, duration_secs: d } => {
                let tau = core::f64::consts::TAU;
                let k = (f1_hz - f0_hz) / d;
                if t >= d {
                    // Hold the phase reached at T, at rest.
                    let ph = tau * (f0_hz * d + 0.5 * k * d * d);
                    return [a * F::sin_cos_phase(ph).0, 0.0, 0.0, 0.0];
                }
                let t = t.max(0.0);
                let ph = tau * (f0_hz * t + 0.5 * k * t * t);
                let w = tau * (f0_hz + k * t);
                let wd = tau * k;
                let (s, c) = F::sin_cos_phase(ph);
                [a * s, a * c * w, a * (-s * w * w + c * wd), a * (-c * w * w * w - 3.0 * s * w * wd)]
            }
        }
    }

    /// Checks the parameters: finite, durations positive.
    pub fn validate(&self) -> Result<(), crate::ParamError> {
        use crate::ParamError as E;
        let finite = |name: &'static str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(E::NotFinite(name))
            }
        };
        match *self {
            Trajectory::Cosine { amplitude_rad, omega_radps, offset_rad } => {
                finite("amplitude_rad", amplitude_rad)?;
                finite("omega_radps", omega_radps)?;
                finite("offset_rad", offset_rad)
            }
            Trajectory::MinJerk { from_rad, to_rad, start_secs, duration_secs } => {
                finite("from_rad", from_rad)?;
                finite("to_rad", to_rad)?;
                finite("start_secs", start_secs)?;
                if !(duration_secs.is_finite() && duration_secs > 0.0) {
                    return Err(E::NotPositive("duration_secs"));
                }
                Ok(())
            }
            Trajectory::Chirp { amplitude_rad, f0_hz, f1_hz, duration_secs } => {
                finite("amplitude_rad", amplitude_rad)?;
                finite("f0_hz", f0_hz)?;
                finite("f1_hz", f1_hz)?;
                if !(duration_secs.is_finite() && duration_secs > 0.0) {
                    return Err(E::NotPositive("duration_secs"));
                }
                Ok(())
            }
        }
    }
}
