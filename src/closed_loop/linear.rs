//! The plant as a linear model to design on: the lumped chain with the actuator's linear part,
//! about the straight link at rest, as `x' = A x + B w`, `y = C x + D w`, and its zero-order-hold
//! discretisation at the control period (docs/physics.md#the-linear-model).
//!
//! The state is `x = [q, q']` (the hub angle and the elastic angles, then their rates), with the
//! drive's torque appended when the drive has a lag. The inputs are `w = [u, tau]`: the command and
//! a torque applied at the hub (a disturbance, or a controller that commands torque). The outputs are
//! the hub angle, the tip deflection and the tangential tip acceleration at the accelerometer. What
//! is left out is what is not linear: the amplifier's saturation, dead band and DAC quantisation, and
//! Coulomb friction and stiction; viscous friction and the drive's damping are in. A lumped-backend
//! run with those parts switched off gives the discrete model's response to rounding.

use nalgebra::{DMatrix, DVector};

use super::actuator::{ActuatorParams, DriveParams};
use super::scenario::Loaded;
use crate::plant::kinematics::PlanarChain;
use crate::plant::lumped::LumpedModel;

/// Why a scenario has no linear model.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum LinearizeError {
    /// The lumped mass matrix is singular.
    #[error("the lumped mass matrix is singular")]
    SingularMass,
}

/// A linear time-invariant model in state space.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feedthrough.
    pub d: DMatrix<f64>,
}

/// The plant's linear model: continuous and discretised, with the names of its signals.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// `x' = A x + B w`, `y = C x + D w`.
    pub continuous: StateSpace,
    /// `x[k+1] = A x[k] + B w[k]`, `y[k] = C x[k] + D w[k]`, the input held over each period.
    pub discrete: StateSpace,
    /// The discretisation's period (s): the scenario's control period.
    pub dt_secs: f64,
    /// The states, in order (`theta_rad`, `phi1_rad`, ..., `theta_radps`, ..., and `drive_torque_nm`
    /// with a lagged drive).
    pub states: Vec<String>,
    /// The inputs: `u` (command units) and `hub_torque_nm`.
    pub inputs: Vec<String>,
    /// The outputs: `hub_angle_rad`, `tip_deflection_m`, `tip_accel_mps2`.
    pub outputs: Vec<String>,
}

/// The drive's linear part: `tau = gain u - damping omega` reached directly, or through a lag.
pub(crate) struct LinearDrive {
    /// Torque per unit command at steady state (N m), the polarity included.
    pub(crate) gain: f64,
    /// Damping on the hub rate (N m s/rad).
    pub(crate) damping: f64,
    /// Time constant of the lag (s); 0 = none.
    pub(crate) lag_secs: f64,
}

pub(crate) fn linear_drive(actuator: &ActuatorParams) -> LinearDrive {
    let sign = if actuator.invert { -1.0 } else { 1.0 };
    let drive = &actuator.drive;
    match *drive {
        DriveParams::FirstOrder { gamma_per_s, gain_nm_per_u } => {
            LinearDrive { gain: sign * gain_nm_per_u, damping: 0.0, lag_secs: 1.0 / gamma_per_s }
        }
        DriveParams::Linear { gain_nm_per_u, damping_nms_per_rad, lag_secs } => {
            LinearDrive { gain: sign * gain_nm_per_u, damping: damping_nms_per_rad, lag_secs }
        }
        DriveParams::DcMotor { .. } => {
            let (gain, damping) = drive.motor_constants();
            LinearDrive { gain: sign * gain, damping, lag_secs: 0.0 }
        }
    }
}

/// The linear model of a loaded scenario (its model with the drive's reflected rotor included).
pub fn linearize(loaded: &Loaded) -> Result<LinearModel, LinearizeError> {
    let sc = &loaded.scenario;
    let lumped = LumpedModel::from_model(&loaded.model);
    let n = lumped.dofs();
    let minv = lumped.mass.clone().try_inverse().ok_or(LinearizeError::SingularMass)?;
    let drive = linear_drive(&sc.actuator);
    let lagged = drive.lag_secs > 0.0;
    let nx = 2 * n + usize::from(lagged);
    // The hub's damping: its bearing, viscous friction, and the drive's when it acts directly.
    let mut damping = lumped.damping.clone();
    damping[0] += sc.actuator.friction.viscous_nms_per_rad + if lagged { 0.0 } else { drive.damping };
    // A restoring torque at the hub is a spring from the hub to the base.
    let mut stiffness = lumped.stiffness.clone();
    stiffness[0] += sc.actuator.restoring_nm_per_rad;
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, 2);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    for r in 0..n {
        for c in 0..n {
            a[(n + r, c)] = -minv[(r, c)] * stiffness[c];
            a[(n + r, n + c)] = -minv[(r, c)] * damping[c];
        }
        // Torque at the hub enters through M^-1 e_0.
        b[(n + r, 1)] = minv[(r, 0)];
        if lagged {
            a[(n + r, 2 * n)] = minv[(r, 0)];
        } else {
            b[(n + r, 0)] = minv[(r, 0)] * drive.gain;
        }
    }
    if lagged {
        // tau' = (gain u - damping theta' - tau) / T.
        let t = drive.lag_secs;
        a[(2 * n, 2 * n)] = -1.0 / t;
        a[(2 * n, n)] = -drive.damping / t;
        b[(2 * n, 0)] = drive.gain / t;
    }
    // Outputs: the hub angle, the deflection (a row over q), the tangential acceleration (a row
    // over q'', which is the q'' rows of A and B).
    let tip = PlanarChain::new(&loaded.model).linear_tip(sc.sensors.accel.inset_m);
    let mut c = DMatrix::zeros(3, nx);
    let mut d = DMatrix::zeros(3, 2);
    c[(0, 0)] = 1.0;
    for i in 0..n {
        c[(1, i)] = tip.deflection_per_q[i];
    }
    let accel = DVector::from_column_slice(&tip.tangential_per_qdd);
    for col in 0..nx {
        c[(2, col)] = (0..n).map(|r| accel[r] * a[(n + r, col)]).sum();
    }
    for col in 0..2 {
        d[(2, col)] = (0..n).map(|r| accel[r] * b[(n + r, col)]).sum();
    }
    let dt = sc.timing.period_secs;
    let continuous = StateSpace { a, b, c, d };
    let discrete = zero_order_hold(&continuous, dt);
    let mut states: Vec<String> =
        (0..n).map(|i| if i == 0 { "theta_rad".into() } else { format!("phi{i}_rad") }).collect();
    states.extend((0..n).map(|i| if i == 0 { "theta_radps".into() } else { format!("phi{i}_radps") }));
    if lagged {
        states.push("drive_torque_nm".into());
    }
    Ok(LinearModel {
        continuous,
        discrete,
        dt_secs: dt,
        states,
        inputs: vec!["u".into(), "hub_torque_nm".into()],
        outputs: vec!["hub_angle_rad".into(), "tip_deflection_m".into(), "tip_accel_mps2".into()],
    })
}

/// The exact discretisation for inputs held over each period: `[[A_d, B_d], [0, I]] =
/// exp([[A, B], [0, 0]] dt)`, `C` and `D` unchanged.
pub fn zero_order_hold(ss: &StateSpace, dt_secs: f64) -> StateSpace {
    let (nx, nu) = (ss.a.nrows(), ss.b.ncols());
    let mut m = DMatrix::zeros(nx + nu, nx + nu);
    m.view_mut((0, 0), (nx, nx)).copy_from(&ss.a);
    m.view_mut((0, nx), (nx, nu)).copy_from(&ss.b);
    let e = (m * dt_secs).exp();
    StateSpace {
        a: e.view((0, 0), (nx, nx)).into_owned(),
        b: e.view((0, nx), (nx, nu)).into_owned(),
        c: ss.c.clone(),
        d: ss.d.clone(),
    }
}
