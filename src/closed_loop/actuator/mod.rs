//! Between the command and the hub torque: the amplifier ([`amplifier`]: saturation, dead band, DAC
//! quantisation), the drive ([`drive`]: the paper's first-order lag, a linear drive, or a geared DC
//! motor with back-EMF), and the hub's friction ([`friction`]: viscous, Coulomb, and stiction that
//! holds the hub until the torque breaks it free).

use serde::{Deserialize, Serialize};

use crate::plant::range::{nonneg, positive, OutOfRange};

pub mod amplifier;
pub mod drive;
pub mod friction;

use drive::Drive;
pub use drive::DriveParams;
use friction::Friction;
pub use friction::FrictionParams;

/// The whole actuator: amplifier, drive and friction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// A zero error of the amplifier (command units): added to the command at its input, before the
    /// polarity, saturation and dead band. (default: `0`)
    pub offset_u: f64,
    /// A restoring torque on the hub, `-restoring_nm_per_rad theta` (N m/rad): cables or a spring
    /// to the base pulling the hub back to its zero; friction holds against it like against the
    /// drive. (default: `0`, none)
    pub restoring_nm_per_rad: f64,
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
            offset_u: 0.0,
            restoring_nm_per_rad: 0.0,
        }
    }
}

impl ActuatorParams {
    /// Checks ranges; keys are below `actuator`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        self.drive.validate().map_err(|e| e.below("drive"))?;
        self.friction.validate().map_err(|e| e.below("friction"))?;
        positive("saturation_u", self.saturation_u)?;
        nonneg("dead_band_u", self.dead_band_u)?;
        if !self.offset_u.is_finite() {
            return Err(OutOfRange::new("offset_u", format!("{} must be finite", self.offset_u)));
        }
        nonneg("restoring_nm_per_rad", self.restoring_nm_per_rad)?;
        if self.dac_bits > 32 {
            return Err(OutOfRange::new("dac_bits", format!("{} must be at most 32", self.dac_bits)));
        }
        Ok(())
    }

    /// Inertia the drive adds to the hub (kg m^2): the reflected rotor.
    pub fn reflected_inertia_kgm2(&self) -> f64 {
        self.drive.reflected_inertia_kgm2()
    }

    /// The part of the hub torque linear in the hub rate, `-c omega` with this `c` (N m s/rad): the
    /// drive's damping when no lag stands between (back-EMF) and viscous friction. The lumped
    /// backend integrates it exactly inside the plant (docs/physics.md#the-actuator).
    pub fn rate_damping_nms(&self) -> f64 {
        self.drive.direct_damping_nms() + self.friction.viscous_nms_per_rad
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
    /// Net hub torque, drive plus friction plus the restoring torque (N m).
    pub hub_torque_nm: f64,
    /// The hub is held by stiction.
    pub stuck: bool,
}

/// The actuator with its state.
#[derive(Clone, Debug)]
pub struct Actuator {
    p: ActuatorParams,
    drive: Drive,
    friction: Friction,
}

impl Actuator {
    /// An actuator driving a hub whose impulse mobility is `hub_mobility` (`(M^-1)_00`).
    pub fn new(p: ActuatorParams, hub_mobility: f64) -> Self {
        Self { p, drive: Drive::new(p.drive), friction: Friction::new(p.friction, hub_mobility) }
    }

    /// Starts the actuator as if it had been running under command `u` at hub rate `omega`: the
    /// drive's lag settled, the hub sliding unless slower than the stick velocity.
    pub fn prime(&mut self, u: f64, omega: f64) {
        self.drive.prime(self.amplifier_output(u), omega);
        self.friction.prime(omega);
    }

    /// The amplifier: saturation, dead band, quantisation.
    pub fn amplifier_output(&self, u: f64) -> f64 {
        amplifier::amplifier_output(&self.p, u)
    }

    /// Torque on the hub over the next physics step of `dt` seconds, for command `u`, hub angle
    /// `theta` and hub rate `omega`.
    pub fn step(&mut self, u: f64, theta: f64, omega: f64, dt: f64) -> ActuatorOutput {
        let v = self.amplifier_output(u);
        let drive = self.drive.torque_nm(v, omega, dt);
        let applied = drive - self.p.restoring_nm_per_rad * theta;
        let friction = self.friction.torque_nm(applied, omega, dt);
        ActuatorOutput {
            voltage_v: v,
            drive_torque_nm: drive,
            friction_torque_nm: friction,
            hub_torque_nm: applied + friction,
            stuck: self.friction.stuck(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_amplifier_clips_subtracts_the_dead_band_and_quantises() {
        let a = Actuator::new(ActuatorParams { dac_bits: 0, ..ActuatorParams::default() }, 500.0);
        assert_eq!(a.amplifier_output(0.05), 0.0);
        assert!((a.amplifier_output(1.0) - 0.9).abs() < 1e-15);
        assert!((a.amplifier_output(-7.0) + 2.9).abs() < 1e-15);
        let q = Actuator::new(ActuatorParams { dac_bits: 4, dead_band_u: 0.0, ..ActuatorParams::default() }, 500.0);
        // 4 bits over +-3 V: lsb = 6/15 = 0.4 V.
        assert!((q.amplifier_output(1.0) - 1.2).abs() < 1e-12);
    }

    #[test]
    fn srv02_gain_and_damping_match_the_motor_equation() {
        // beta_m = eta_m eta_g k_t K_g / R_m = 0.128 N m/V; back-EMF damping beta_m k_m K_g = 0.069
        // N m s/rad (docs/physics.md#the-actuator).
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
        let t1 = a.step(1.0, 0.0, 1.0, 1e-3).drive_torque_nm;
        let t0 = a.step(1.0, 0.0, 0.0, 1e-3).drive_torque_nm;
        assert!((t0 - 0.1284).abs() < 1e-3, "{t0}");
        assert!(((t0 - t1) - 0.0690).abs() < 1e-3, "{}", t0 - t1);
    }

    #[test]
    fn the_offset_enters_before_the_dead_band_and_the_restoring_torque_is_held_by_stiction() {
        let p = ActuatorParams { dac_bits: 0, offset_u: 0.15, ..ActuatorParams::default() };
        let a = Actuator::new(p, 500.0);
        // 0.05 + 0.15 = 0.2, less the 0.1 dead band.
        assert!((a.amplifier_output(0.05) - 0.1).abs() < 1e-15);
        assert_eq!(a.amplifier_output(-0.15), 0.0);
        let friction = FrictionParams {
            coulomb_nm: 0.03,
            stiction_nm: 0.05,
            viscous_nms_per_rad: 0.0,
            ..FrictionParams::default()
        };
        let spring =
            |k: f64| ActuatorParams { dac_bits: 0, restoring_nm_per_rad: k, friction, ..ActuatorParams::default() };
        // At rest, no command, 0.2 rad from zero: 0.04 N m is held, 0.06 N m breaks free.
        let mut held = Actuator::new(spring(0.2), 500.0);
        let out = held.step(0.0, 0.2, 0.0, 1e-3);
        assert!(out.stuck && out.hub_torque_nm.abs() < 1e-12, "{out:?}");
        let mut moves = Actuator::new(spring(0.3), 500.0);
        let out = moves.step(0.0, 0.2, 0.0, 1e-3);
        assert!(!out.stuck && (out.hub_torque_nm + 0.06 - 0.03).abs() < 1e-12, "{out:?}");
    }
}
