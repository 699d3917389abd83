//! Between the command and the hub torque: the driver (saturation, dead band, DAC quantisation), the
//! drive (the paper's first-order lag, or a geared DC motor with back-EMF), and the hub's friction
//! (viscous, Coulomb, and stiction that holds the hub until the torque breaks it free).

use serde::{Deserialize, Serialize};

/// The drive that turns the driver output into torque.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DriveParams {
    /// The paper's actuator, eq. 2: `tau' = -gamma (tau - k u)`.
    FirstOrder {
        /// Bandwidth `gamma` (1/s).
        gamma_per_s: f64,
        /// Static gain `k` (N m per unit of command).
        gain_nm_per_u: f64,
    },
    /// A drive identified from a rig's logs: `tau = gain u - damping omega`, reached through a
    /// first-order lag `lag_secs` (0 = none). A geared motor behind a voltage amplifier is this with
    /// `damping = gain * back-EMF`; high damping makes it a velocity source (`gain / damping` rad/s
    /// per unit of command).
    Linear {
        /// Torque per unit of command (N m).
        gain_nm_per_u: f64,
        /// Viscous damping of the drive (N m s/rad).
        damping_nms_per_rad: f64,
        /// Lag (s).
        lag_secs: f64,
    },
    /// A geared DC motor driven by a voltage (electrical time constant neglected):
    /// `tau = eta_m eta_g K_g k_t (V - k_m K_g omega) / R_m` (physics.md section 5), its rotor inertia
    /// `eta_g K_g^2 J_m` added to the hub.
    DcMotor {
        /// Armature resistance `R_m` (ohm).
        resistance_ohm: f64,
        /// Torque constant `k_t` (N m/A).
        torque_constant_nm_per_a: f64,
        /// Back-EMF constant `k_m` (V s/rad).
        back_emf_v_per_radps: f64,
        /// Gear ratio `K_g` (motor turns per hub turn).
        gear_ratio: f64,
        /// Motor efficiency `eta_m`.
        motor_efficiency: f64,
        /// Gearbox efficiency `eta_g`.
        gear_efficiency: f64,
        /// Rotor inertia `J_m` on the motor side (kg m^2).
        rotor_inertia_kgm2: f64,
    },
}

impl DriveParams {
    /// A Quanser SRV02-class geared motor (physics.md section 5): `beta_m = 0.128 N m/V`, back-EMF
    /// damping 0.069 N m s/rad, reflected rotor inertia 1.7e-3 kg m^2.
    pub const SRV02: DriveParams = DriveParams::DcMotor {
        resistance_ohm: 2.6,
        torque_constant_nm_per_a: 7.68e-3,
        back_emf_v_per_radps: 7.68e-3,
        gear_ratio: 70.0,
        motor_efficiency: 0.69,
        gear_efficiency: 0.9,
        rotor_inertia_kgm2: 3.87e-7,
    };
}

/// Friction at the hub (gearbox and bearing), on the output side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrictionParams {
    /// Viscous friction (N m s/rad). (default: `1e-3`)
    pub viscous_nms_per_rad: f64,
    /// Coulomb (sliding) friction (N m). (default: `0.03`)
    pub coulomb_nm: f64,
    /// Static friction: the torque that breaks a stuck hub free (N m), `>= coulomb_nm`.
    /// (default: `0.05`)
    pub stiction_nm: f64,
    /// Below this hub rate (or when the rate changes sign) the hub may stick (rad/s).
    /// (default: `1e-3`)
    pub stick_velocity_radps: f64,
    /// Stribeck velocity (rad/s): when set, sliding friction falls from the static level to the
    /// Coulomb level as the hub speeds up, `F = F_c + (F_s - F_c) exp(-(omega / w_s)^2)`; unset,
    /// it is `F_c` at any speed. (default: none)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stribeck_velocity_radps: Option<f64>,
    /// Coulomb friction when the hub turns negative, if it differs (N m); `coulomb_nm` is then the
    /// positive direction's. (default: none, the same both ways)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulomb_negative_nm: Option<f64>,
    /// Static friction for breaking free in the negative direction, if it differs (N m).
    /// (default: none, the same both ways)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiction_negative_nm: Option<f64>,
}

impl Default for FrictionParams {
    fn default() -> Self {
        Self {
            viscous_nms_per_rad: 1e-3,
            coulomb_nm: 0.03,
            stiction_nm: 0.05,
            stick_velocity_radps: 1e-3,
            stribeck_velocity_radps: None,
            coulomb_negative_nm: None,
            stiction_negative_nm: None,
        }
    }
}

impl FrictionParams {
    /// Coulomb friction for motion in the direction of `sign` (N m).
    pub fn coulomb_towards(&self, sign: f64) -> f64 {
        if sign < 0.0 {
            self.coulomb_negative_nm.unwrap_or(self.coulomb_nm)
        } else {
            self.coulomb_nm
        }
    }

    /// Sliding friction at hub rate `omega` (N m, the magnitude): Coulomb, with the Stribeck
    /// fall from the static level when set.
    pub fn sliding(&self, omega: f64) -> f64 {
        let fc = self.coulomb_towards(omega);
        match self.stribeck_velocity_radps {
            Some(ws) => {
                let fs = self.stiction_towards(omega);
                fc + (fs - fc) * (-(omega / ws).powi(2)).exp()
            }
            None => fc,
        }
    }

    /// Static friction for breaking free in the direction of `sign` (N m).
    pub fn stiction_towards(&self, sign: f64) -> f64 {
        if sign < 0.0 {
            self.stiction_negative_nm.unwrap_or(self.stiction_nm)
        } else {
            self.stiction_nm
        }
    }
}

/// The whole actuator: driver, drive and friction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorParams {
    /// The drive. (default: the SRV02-class DC motor, command in volts)
    pub drive: DriveParams,
    /// Hub friction. (default: [`FrictionParams::default`])
    pub friction: FrictionParams,
    /// Driver saturation: the command is clipped to `+-saturation_u`. (default: `3.0`, volts)
    pub saturation_u: f64,
    /// Driver dead band: `v = sign(u) max(|u| - dead_band_u, 0)`. (default: `0.1`)
    pub dead_band_u: f64,
    /// Output quantisation over `[-saturation_u, saturation_u]` (DAC or PWM bits); 0 = none.
    /// (default: `12`, the myRIO's analog outputs)
    pub dac_bits: u32,
    /// Motor polarity: a positive command turns the hub negative. (default: `false`)
    pub invert: bool,
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Self {
            drive: DriveParams::SRV02,
            friction: FrictionParams::default(),
            saturation_u: 3.0,
            dead_band_u: 0.1,
            dac_bits: 12,
            invert: false,
        }
    }
}

/// What the actuator did over one physics step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ActuatorOutput {
    /// Driver output after saturation, dead band and quantisation (command units, V for a motor).
    pub voltage_v: f64,
    /// Drive torque on the hub (N m).
    pub drive_torque_nm: f64,
    /// Friction torque on the hub (N m).
    pub friction_torque_nm: f64,
    /// Net hub torque, drive plus friction (N m).
    pub hub_torque_nm: f64,
    /// The hub is held by stiction.
    pub stuck: bool,
}

/// Why actuator parameters were refused.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("`{field}` = {value}: {reason}")]
pub struct ActuatorError {
    /// The parameter (dotted path below `actuator`).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// Why.
    pub reason: &'static str,
}

impl ActuatorParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        let err = |field, value, reason| Err(ActuatorError { field, value, reason });
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                err(field, v, "must be finite and > 0")
            }
        };
        let nonneg = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                err(field, v, "must be finite and >= 0")
            }
        };
        match self.drive {
            DriveParams::FirstOrder { gamma_per_s, gain_nm_per_u } => {
                positive("drive.gamma_per_s", gamma_per_s)?;
                if !gain_nm_per_u.is_finite() {
                    return err("drive.gain_nm_per_u", gain_nm_per_u, "must be finite");
                }
            }
            DriveParams::Linear { gain_nm_per_u, damping_nms_per_rad, lag_secs } => {
                if !gain_nm_per_u.is_finite() {
                    return err("drive.gain_nm_per_u", gain_nm_per_u, "must be finite");
                }
                nonneg("drive.damping_nms_per_rad", damping_nms_per_rad)?;
                nonneg("drive.lag_secs", lag_secs)?;
            }
            DriveParams::DcMotor {
                resistance_ohm,
                torque_constant_nm_per_a,
                back_emf_v_per_radps,
                gear_ratio,
                motor_efficiency,
                gear_efficiency,
                rotor_inertia_kgm2,
            } => {
                positive("drive.resistance_ohm", resistance_ohm)?;
                positive("drive.torque_constant_nm_per_a", torque_constant_nm_per_a)?;
                nonneg("drive.back_emf_v_per_radps", back_emf_v_per_radps)?;
                positive("drive.gear_ratio", gear_ratio)?;
                for (f, v) in [("drive.motor_efficiency", motor_efficiency), ("drive.gear_efficiency", gear_efficiency)]
                {
                    if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                        return err(f, v, "must lie in (0, 1]");
                    }
                }
                nonneg("drive.rotor_inertia_kgm2", rotor_inertia_kgm2)?;
            }
        }
        let f = &self.friction;
        nonneg("friction.viscous_nms_per_rad", f.viscous_nms_per_rad)?;
        nonneg("friction.coulomb_nm", f.coulomb_nm)?;
        nonneg("friction.stiction_nm", f.stiction_nm)?;
        if f.stiction_nm < f.coulomb_nm {
            return err("friction.stiction_nm", f.stiction_nm, "must be >= friction.coulomb_nm");
        }
        if let Some(w) = f.stribeck_velocity_radps {
            positive("friction.stribeck_velocity_radps", w)?;
        }
        if let Some(c) = f.coulomb_negative_nm {
            nonneg("friction.coulomb_negative_nm", c)?;
        }
        if let Some(st) = f.stiction_negative_nm {
            nonneg("friction.stiction_negative_nm", st)?;
        }
        if f.stiction_towards(-1.0) < f.coulomb_towards(-1.0) {
            return err(
                "friction.stiction_negative_nm",
                f.stiction_towards(-1.0),
                "must be >= the negative direction's Coulomb friction",
            );
        }
        positive("friction.stick_velocity_radps", f.stick_velocity_radps)?;
        positive("saturation_u", self.saturation_u)?;
        nonneg("dead_band_u", self.dead_band_u)?;
        if self.dac_bits > 32 {
            return err("dac_bits", self.dac_bits as f64, "must be at most 32");
        }
        Ok(())
    }

    /// Inertia the drive adds to the hub (kg m^2): the reflected rotor.
    pub fn reflected_inertia_kgm2(&self) -> f64 {
        match self.drive {
            DriveParams::FirstOrder { .. } | DriveParams::Linear { .. } => 0.0,
            DriveParams::DcMotor { gear_ratio, gear_efficiency, rotor_inertia_kgm2, .. } => {
                gear_efficiency * gear_ratio * gear_ratio * rotor_inertia_kgm2
            }
        }
    }
}

/// The actuator with its state.
#[derive(Clone, Debug)]
pub struct Actuator {
    p: ActuatorParams,
    /// `1 / J` seen by an impulse at the hub, `(M^-1)_00` of the lumped model (1/(kg m^2)).
    hub_mobility: f64,
    lag_torque_nm: f64,
    /// `1 - exp(-dt / lag)` of the last step length `lag_dt` (exact for a held input).
    lag_dt: f64,
    lag_gain: f64,
    stuck: bool,
    last_velocity: f64,
}

impl Actuator {
    /// An actuator driving a hub whose impulse mobility is `hub_mobility` (`(M^-1)_00`).
    pub fn new(p: ActuatorParams, hub_mobility: f64) -> Self {
        Self { p, hub_mobility, lag_torque_nm: 0.0, lag_dt: f64::NAN, lag_gain: 0.0, stuck: true, last_velocity: 0.0 }
    }

    /// Starts the actuator as if it had been running under command `u` at hub rate `omega`: the
    /// drive's lag settled, the hub sliding unless slower than the stick velocity.
    pub fn prime(&mut self, u: f64, omega: f64) {
        let v = self.driver_output(u);
        self.lag_torque_nm = match self.p.drive {
            DriveParams::FirstOrder { gain_nm_per_u, .. } => gain_nm_per_u * v,
            DriveParams::Linear { gain_nm_per_u, damping_nms_per_rad, .. } => {
                gain_nm_per_u * v - damping_nms_per_rad * omega
            }
            DriveParams::DcMotor { .. } => 0.0,
        };
        self.last_velocity = omega;
        self.stuck = omega.abs() < self.p.friction.stick_velocity_radps;
    }

    /// The driver: saturation, dead band, quantisation.
    pub fn driver_output(&self, u: f64) -> f64 {
        let u = if self.p.invert { -u } else { u };
        let s = self.p.saturation_u;
        let clipped = u.clamp(-s, s);
        let v = clipped.signum() * (clipped.abs() - self.p.dead_band_u).max(0.0);
        if self.p.dac_bits == 0 {
            return v;
        }
        let lsb = 2.0 * s / ((1u64 << self.p.dac_bits) as f64 - 1.0);
        (v / lsb).round() * lsb
    }

    /// Torque on the hub over the next physics step of `dt` seconds, for command `u` and hub rate
    /// `omega`.
    pub fn step(&mut self, u: f64, omega: f64, dt: f64) -> ActuatorOutput {
        let v = self.driver_output(u);
        let drive = match self.p.drive {
            DriveParams::FirstOrder { gamma_per_s, gain_nm_per_u } => {
                // Exact for a held input.
                self.lag_torque_nm += (1.0 - (-gamma_per_s * dt).exp()) * (gain_nm_per_u * v - self.lag_torque_nm);
                self.lag_torque_nm
            }
            DriveParams::Linear { gain_nm_per_u, damping_nms_per_rad, lag_secs } => {
                let target = gain_nm_per_u * v - damping_nms_per_rad * omega;
                if lag_secs > 0.0 {
                    if dt != self.lag_dt {
                        self.lag_dt = dt;
                        self.lag_gain = 1.0 - (-dt / lag_secs).exp();
                    }
                    self.lag_torque_nm += self.lag_gain * (target - self.lag_torque_nm);
                } else {
                    self.lag_torque_nm = target;
                }
                self.lag_torque_nm
            }
            DriveParams::DcMotor {
                resistance_ohm,
                torque_constant_nm_per_a,
                back_emf_v_per_radps,
                gear_ratio,
                motor_efficiency,
                gear_efficiency,
                ..
            } => {
                motor_efficiency
                    * gear_efficiency
                    * gear_ratio
                    * torque_constant_nm_per_a
                    * (v - back_emf_v_per_radps * gear_ratio * omega)
                    / resistance_ohm
            }
        };
        let f = &self.p.friction;
        let crossed = omega * self.last_velocity < 0.0;
        self.last_velocity = omega;
        let friction = if omega.abs() < f.stick_velocity_radps || crossed {
            // Karnopp: the torque that would stop the hub within this step, held if stiction allows.
            // It breaks free towards where the rest of the torque pushes it.
            let hold = -drive - omega / (self.hub_mobility * dt);
            if hold.abs() <= f.stiction_towards(-hold) {
                self.stuck = true;
                hold
            } else {
                self.stuck = false;
                -f.coulomb_towards(drive) * drive.signum()
            }
        } else {
            self.stuck = false;
            -f.sliding(omega) * omega.signum() - f.viscous_nms_per_rad * omega
        };
        ActuatorOutput {
            voltage_v: v,
            drive_torque_nm: drive,
            friction_torque_nm: friction,
            hub_torque_nm: drive + friction,
            stuck: self.stuck,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn driver_clips_subtracts_the_dead_band_and_quantises() {
        let a = Actuator::new(ActuatorParams { dac_bits: 0, ..ActuatorParams::default() }, 500.0);
        assert_eq!(a.driver_output(0.05), 0.0);
        assert!((a.driver_output(1.0) - 0.9).abs() < 1e-15);
        assert!((a.driver_output(-7.0) + 2.9).abs() < 1e-15);
        let q = Actuator::new(ActuatorParams { dac_bits: 4, dead_band_u: 0.0, ..ActuatorParams::default() }, 500.0);
        // 4 bits over +-3 V: lsb = 6/15 = 0.4 V.
        assert!((q.driver_output(1.0) - 1.2).abs() < 1e-12);
    }

    #[test]
    fn srv02_gain_and_damping_match_physics_md() {
        // beta_m = 0.128 N m/V, back-EMF damping 0.069 N m s/rad.
        let p = ActuatorParams {
            dead_band_u: 0.0,
            dac_bits: 0,
            friction: FrictionParams {
                coulomb_nm: 0.0,
                stiction_nm: 0.0,
                viscous_nms_per_rad: 0.0,
                stick_velocity_radps: 1e-9,
                ..FrictionParams::default()
            },
            ..ActuatorParams::default()
        };
        let mut a = Actuator::new(p, 500.0);
        let t1 = a.step(1.0, 1.0, 1e-3).drive_torque_nm;
        let t0 = a.step(1.0, 0.0, 1e-3).drive_torque_nm;
        assert!((t0 - 0.1284).abs() < 1e-3, "{t0}");
        assert!(((t0 - t1) - 0.0690).abs() < 1e-3, "{}", t0 - t1);
    }
}
