//! Friction at the hub (gearbox and bearing): viscous, Coulomb with an optional Stribeck fall and
//! asymmetry, and stiction that holds the hub until the torque breaks it free (Karnopp's model,
//! decided per physics step).

use serde::{Deserialize, Serialize};

use crate::plant::range::{nonneg, positive, OutOfRange};

/// Friction at the hub (gearbox and bearing), on the output side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// Checks ranges; keys are below `friction`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        nonneg("viscous_nms_per_rad", self.viscous_nms_per_rad)?;
        nonneg("coulomb_nm", self.coulomb_nm)?;
        nonneg("stiction_nm", self.stiction_nm)?;
        if self.stiction_nm < self.coulomb_nm {
            return Err(OutOfRange::new("stiction_nm", format!("{} must be >= friction.coulomb_nm", self.stiction_nm)));
        }
        if let Some(w) = self.stribeck_velocity_radps {
            positive("stribeck_velocity_radps", w)?;
        }
        if let Some(c) = self.coulomb_negative_nm {
            nonneg("coulomb_negative_nm", c)?;
        }
        if let Some(st) = self.stiction_negative_nm {
            nonneg("stiction_negative_nm", st)?;
        }
        if self.stiction_towards(-1.0) < self.coulomb_towards(-1.0) {
            return Err(OutOfRange::new(
                "stiction_negative_nm",
                format!("{} must be >= the negative direction's Coulomb friction", self.stiction_towards(-1.0)),
            ));
        }
        positive("stick_velocity_radps", self.stick_velocity_radps)
    }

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

/// The friction with its state (stuck or sliding, the last rate's sign).
#[derive(Clone, Debug)]
pub struct Friction {
    p: FrictionParams,
    /// `1 / J` seen by an impulse at the hub, `(M^-1)_00` of the lumped model (1/(kg m^2)).
    hub_mobility: f64,
    stuck: bool,
    last_velocity: f64,
}

impl Friction {
    /// Friction on a hub whose impulse mobility is `hub_mobility`, stuck at rest.
    pub fn new(p: FrictionParams, hub_mobility: f64) -> Self {
        Self { p, hub_mobility, stuck: true, last_velocity: 0.0 }
    }

    /// Starts as if the hub had been turning at `omega`: sliding unless slower than the stick
    /// velocity.
    pub fn prime(&mut self, omega: f64) {
        self.last_velocity = omega;
        self.stuck = omega.abs() < self.p.stick_velocity_radps;
    }

    /// Whether stiction holds the hub.
    pub fn stuck(&self) -> bool {
        self.stuck
    }

    /// The friction torque over the next physics step of `dt` (N m), for the drive torque `drive`
    /// and hub rate `omega`.
    pub fn torque_nm(&mut self, drive: f64, omega: f64, dt: f64) -> f64 {
        let f = &self.p;
        let crossed = omega * self.last_velocity < 0.0;
        self.last_velocity = omega;
        if omega.abs() < f.stick_velocity_radps || crossed {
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
        }
    }
}
