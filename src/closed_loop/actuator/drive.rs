//! The drive: what turns the amplifier's output into hub torque (the paper's first-order lag, a linear
//! drive identified from a rig, or a geared DC motor with back-EMF), with its state.

use serde::{Deserialize, Serialize};

use crate::plant::range::{finite, nonneg, positive, OutOfRange};

/// The drive that turns the amplifier's output into torque.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// `tau = eta_m eta_g K_g k_t (V - k_m K_g omega) / R_m` (docs/physics.md#the-actuator), its
    /// rotor inertia `eta_g K_g^2 J_m` added to the hub.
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
    /// A Quanser SRV02-class geared motor (docs/physics.md#the-actuator): `beta_m = 0.128 N m/V`,
    /// back-EMF damping 0.069 N m s/rad, reflected rotor inertia 1.7e-3 kg m^2.
    pub const SRV02: DriveParams = DriveParams::DcMotor {
        resistance_ohm: 2.6,
        torque_constant_nm_per_a: 7.68e-3,
        back_emf_v_per_radps: 7.68e-3,
        gear_ratio: 70.0,
        motor_efficiency: 0.69,
        gear_efficiency: 0.9,
        rotor_inertia_kgm2: 3.87e-7,
    };

    /// Checks ranges; keys are below `drive`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        match *self {
            DriveParams::FirstOrder { gamma_per_s, gain_nm_per_u } => {
                positive("gamma_per_s", gamma_per_s)?;
                finite("gain_nm_per_u", gain_nm_per_u)
            }
            DriveParams::Linear { gain_nm_per_u, damping_nms_per_rad, lag_secs } => {
                finite("gain_nm_per_u", gain_nm_per_u)?;
                nonneg("damping_nms_per_rad", damping_nms_per_rad)?;
                nonneg("lag_secs", lag_secs)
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
                positive("resistance_ohm", resistance_ohm)?;
                positive("torque_constant_nm_per_a", torque_constant_nm_per_a)?;
                nonneg("back_emf_v_per_radps", back_emf_v_per_radps)?;
                positive("gear_ratio", gear_ratio)?;
                for (key, v) in [("motor_efficiency", motor_efficiency), ("gear_efficiency", gear_efficiency)] {
                    if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                        return Err(OutOfRange::new(key, format!("{v} must lie in (0, 1]")));
                    }
                }
                nonneg("rotor_inertia_kgm2", rotor_inertia_kgm2)
            }
        }
    }

    /// A DC motor's `(beta_m, beta_m k_m K_g)`: torque per volt at rest (N m/V) and its back-EMF
    /// damping (N m s/rad); `(0, 0)` for the other drives.
    pub fn motor_constants(&self) -> (f64, f64) {
        match *self {
            DriveParams::DcMotor {
                resistance_ohm,
                torque_constant_nm_per_a,
                back_emf_v_per_radps,
                gear_ratio,
                motor_efficiency,
                gear_efficiency,
                ..
            } => {
                let beta = motor_efficiency * gear_efficiency * gear_ratio * torque_constant_nm_per_a / resistance_ohm;
                (beta, beta * back_emf_v_per_radps * gear_ratio)
            }
            DriveParams::FirstOrder { .. } | DriveParams::Linear { .. } => (0.0, 0.0),
        }
    }

    /// The damping the drive puts on the hub without a lag between (N m s/rad): a DC motor's
    /// back-EMF, a lag-free linear drive's damping; 0 when the drive's torque passes a lag.
    pub fn direct_damping_nms(&self) -> f64 {
        match *self {
            DriveParams::DcMotor { .. } => self.motor_constants().1,
            DriveParams::Linear { damping_nms_per_rad, lag_secs, .. } => {
                if lag_secs == 0.0 {
                    damping_nms_per_rad
                } else {
                    0.0
                }
            }
            DriveParams::FirstOrder { .. } => 0.0,
        }
    }

    /// Inertia the drive adds to the hub (kg m^2): the reflected rotor.
    pub fn reflected_inertia_kgm2(&self) -> f64 {
        match *self {
            DriveParams::FirstOrder { .. } | DriveParams::Linear { .. } => 0.0,
            DriveParams::DcMotor { gear_ratio, gear_efficiency, rotor_inertia_kgm2, .. } => {
                gear_efficiency * gear_ratio * gear_ratio * rotor_inertia_kgm2
            }
        }
    }
}

/// The drive with its state (the lagged torque).
#[derive(Clone, Debug)]
pub struct Drive {
    p: DriveParams,
    lag_torque_nm: f64,
    /// `1 - exp(-dt / lag)` of the last step length `lag_dt` (exact for a held input).
    lag_dt: f64,
    lag_gain: f64,
}

impl Drive {
    /// A drive at rest.
    pub fn new(p: DriveParams) -> Self {
        Self { p, lag_torque_nm: 0.0, lag_dt: f64::NAN, lag_gain: 0.0 }
    }

    /// Starts the drive as if it had been running on amplifier output `v` at hub rate `omega`: its lag
    /// settled.
    pub fn prime(&mut self, v: f64, omega: f64) {
        self.lag_torque_nm = match self.p {
            DriveParams::FirstOrder { gain_nm_per_u, .. } => gain_nm_per_u * v,
            DriveParams::Linear { gain_nm_per_u, damping_nms_per_rad, .. } => {
                gain_nm_per_u * v - damping_nms_per_rad * omega
            }
            DriveParams::DcMotor { .. } => 0.0,
        };
    }

    /// Torque on the hub over the next physics step of `dt` seconds for amplifier output `v` and hub
    /// rate `omega` (N m).
    pub fn torque_nm(&mut self, v: f64, omega: f64, dt: f64) -> f64 {
        match self.p {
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
        }
    }
}
