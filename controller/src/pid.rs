//! The collocated hub PID: what a user tries first. `u = -(kp e + kd e' + ki int e)`, with
//! `e = sigma_e (theta - theta_d)` and the hub rate from the same estimator front end.

use crate::estimators::EstimatorParams;
use crate::frontend::Frontend;
use crate::real::Real;
use crate::smc::ErrorSign;
use crate::{finish, Command, CommandLimit, Controller, Measurement, ParamError, Reference, Terms};

/// Parameters of the hub PID. `Default` is a stiff-ish PD for the default device.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PidParams {
    /// Proportional gain (command units per rad). (default: `6`)
    pub kp: f64,
    /// Derivative gain (command units per rad/s). (default: `0.4`)
    pub kd: f64,
    /// Integral gain (command units per rad s). (default: `0`)
    pub ki: f64,
    /// Anti-windup: `|int e|` is held below this (rad s). (default: `0.5`)
    pub integral_limit: f64,
    /// Error sign convention. (default: `actual-minus-desired`)
    pub error_sign: ErrorSign,
    /// Clip of the command: `+-limit`, or one-sided / asymmetric bounds. (default: `None`)
    pub u_limit: Option<CommandLimit>,
    /// Estimators. (default: [`EstimatorParams::default`])
    pub estimator: EstimatorParams,
}

impl Default for PidParams {
    fn default() -> Self {
        Self {
            kp: 6.0,
            kd: 0.4,
            ki: 0.0,
            integral_limit: 0.5,
            error_sign: ErrorSign::ActualMinusDesired,
            u_limit: None,
            estimator: EstimatorParams::default(),
        }
    }
}

impl PidParams {
    /// Checks ranges: finite, non-negative gains.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, v) in [("kp", self.kp), ("kd", self.kd), ("ki", self.ki), ("integral_limit", self.integral_limit)] {
            if !v.is_finite() {
                return Err(ParamError::NotFinite(name));
            }
            if v < 0.0 {
                return Err(ParamError::Negative(name));
            }
        }
        if let Some(l) = self.u_limit {
            l.validate("u_limit")?;
        }
        self.estimator.validate()
    }
}

/// Hub PID controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HubPid<F> {
    params: PidParams,
    frontend: Frontend<F>,
    integral: F,
    last: Command<F>,
}

impl<F: Real> HubPid<F> {
    /// A PID with validated parameters.
    pub fn new(params: PidParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self { params, frontend: Frontend::new(&params.estimator), integral: F::ZERO, last: Command::default() })
    }
}

impl<F: Real> Controller<F> for HubPid<F> {
    fn step(&mut self, m: &Measurement<F>, r: &Reference<F>) -> Command<F> {
        let est = match self.frontend.accept(m, r) {
            Ok(e) => e,
            Err(why) => return self.last.rejected(why),
        };
        let p = &self.params;
        let sg = F::c(p.error_sign.factor());
        let e = sg * (est.theta_rad - r.pos_rad);
        let ed = sg * (est.theta_dot_radps - r.vel_radps);
        let edd = sg * (est.theta_ddot_radps2 - r.acc_radps2);
        let lim = F::c(p.integral_limit);
        self.integral = (self.integral + e * est.dt_secs).clamp_to(-lim, lim);
        let u = -(F::c(p.kp) * e + F::c(p.kd) * ed + F::c(p.ki) * self.integral);
        let terms = Terms { e, e_dot: ed, e_ddot: edd, u_equivalent: u, estimates: est, ..Terms::default() };
        self.last = finish(u, p.u_limit, terms);
        if self.last.status == crate::Status::Fault {
            self.integral = F::ZERO;
        }
        self.last
    }

    fn reset(&mut self) {
        self.frontend.reset();
        self.integral = F::ZERO;
        self.last = Command::default();
    }
}
