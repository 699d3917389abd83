//! The paper's sliding-mode law (eqs. 6-7) with a learned disturbance estimate: the intelligent
//! controller (Gaussian network, eqs. 8 and 12) and the adaptive baseline.
//!
//! With `e_x = sigma_e (x - x_d)` (`sigma_e = +1` in the paper, see [`ErrorSign`]) and `phi_d = 0`:
//!
//! - `s = alpha_a e_th'' + 2 lambda_a e_th' + lambda_a^2 e_th + alpha_u e_ph'' + 2 lambda_u e_ph' + lambda_u^2 e_ph` (eq. 6),
//!   split as `s = sigma_e (alpha_a theta'' + alpha_u phi'') + s_r`;
//! - `s_r' = -sigma_e alpha_a theta_d''' + 2 lambda_a e_th'' + lambda_a^2 e_th' + 2 lambda_u e_ph'' + lambda_u^2 e_ph'`;
//! - `u = -Ms_hat^-1 [fs_hat + d_hat + s_r' + kappa sat(s / varphi)]` (eq. 7).
//!
//! `Ms_hat` is the published constant estimate; it is never derived from a plant model (for a chain
//! measured relative to the hub the true `Ms` is exactly zero: see docs/physics.md#the-controllers).

use crate::estimators::EstimatorParams;
use crate::frontend::{Estimates, Frontend};
use crate::network::{Adaptive, DisturbanceEstimate, GaussianNetwork, NeuronLayout};
use crate::real::{sat, Real};
use crate::{finish, Command, CommandLimit, Controller, Measurement, ParamError, Reference, Status, Terms};

/// Sign convention of the tracking error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum ErrorSign {
    /// `e = q - q_d`, as the paper writes it.
    #[default]
    ActualMinusDesired,
    /// `e = q_d - q`.
    DesiredMinusActual,
}

impl ErrorSign {
    /// `+1` for `q - q_d`, `-1` for `q_d - q`.
    pub fn factor(self) -> f64 {
        match self {
            ErrorSign::ActualMinusDesired => 1.0,
            ErrorSign::DesiredMinusActual => -1.0,
        }
    }
}

/// The sliding surface and its `s_r'`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum Surface {
    /// Eq. 6 with `alpha_a`, `lambda_a`, `alpha_u`, `lambda_u`, and `s_r'` its derivative.
    #[default]
    Paper,
    /// A linear surface on the hub errors and the tip acceleration, with its own `s_r'`
    /// coefficients (how a rig's law may have been written, e.g. the as-run law of the paper's logs):
    /// `s = e_coef e + e_dot_coef e' + e_ddot_coef e'' + accel_coef a`,
    /// `s_r' = sr_e_dot_coef e' + sr_e_ddot_coef e'' + sr_accel_coef a`, where e' and e'' use the hub
    /// estimates and `a = a_tip / link_length_m` (rad/s^2). `s_r` is reported as
    /// `e_coef e + e_dot_coef e'`.
    Linear {
        /// Coefficient of e.
        e_coef: f64,
        /// Coefficient of e'.
        e_dot_coef: f64,
        /// Coefficient of e''.
        e_ddot_coef: f64,
        /// Coefficient of the tip acceleration a.
        accel_coef: f64,
        /// `s_r'` coefficient of e'.
        sr_e_dot_coef: f64,
        /// `s_r'` coefficient of e''.
        sr_e_ddot_coef: f64,
        /// `s_r'` coefficient of a.
        sr_accel_coef: f64,
    },
}

impl Surface {
    fn validate(&self) -> Result<(), ParamError> {
        if let Surface::Linear {
            e_coef,
            e_dot_coef,
            e_ddot_coef,
            accel_coef,
            sr_e_dot_coef,
            sr_e_ddot_coef,
            sr_accel_coef,
        } = *self
        {
            for (name, v) in [
                ("surface.e_coef", e_coef),
                ("surface.e_dot_coef", e_dot_coef),
                ("surface.e_ddot_coef", e_ddot_coef),
                ("surface.accel_coef", accel_coef),
                ("surface.sr_e_dot_coef", sr_e_dot_coef),
                ("surface.sr_e_ddot_coef", sr_e_ddot_coef),
                ("surface.sr_accel_coef", sr_accel_coef),
            ] {
                if !v.is_finite() {
                    return Err(ParamError::NotFinite(name));
                }
            }
        }
        Ok(())
    }
}

/// Parameters of the sliding-mode controllers. `Default` gives the published values.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SmcParams {
    /// Constant estimate of `Ms` (the input gain of s''' ... s'). (default: `12.5`)
    pub ms_hat: f64,
    /// Constant estimate of `fs`. (default: `0`)
    pub fs_hat: f64,
    /// Switching gain `kappa`. (default: `20`)
    pub kappa: f64,
    /// Boundary-layer width `varphi`. (default: `0.25`)
    pub varphi: f64,
    /// Weight of the hub acceleration error `alpha_a` (s^2). (default: `0.017`)
    pub alpha_a: f64,
    /// Hub bandwidth `lambda_a` (rad/s). (default: `1.3`)
    pub lambda_a: f64,
    /// Weight of the elastic acceleration error `alpha_u` (s^2). (default: `0.017`)
    pub alpha_u: f64,
    /// Elastic bandwidth `lambda_u` (rad/s). (default: `1.3`)
    pub lambda_u: f64,
    /// Learning rate `nu` of the network weights, or adaptation rate of `d_hat`. (default: `1.8`)
    pub nu: f64,
    /// Error sign convention. (default: `actual-minus-desired`, the paper's)
    pub error_sign: ErrorSign,
    /// Neuron layout of the network (intelligent controller only). (default: `published`)
    pub neurons: NeuronLayout,
    /// Number of neurons N (intelligent controller only). The controller type fixes N at compile
    /// time; this field must agree with it (the simulator uses it to pick the type). (default: `7`)
    pub neuron_count: usize,
    /// Clip of `d_hat` to `+-limit`; `None` = no clip. (default: `None`)
    pub d_hat_limit: Option<f64>,
    /// Clip of the command: `+-limit`, or one-sided / asymmetric bounds; `None` = no clip.
    /// (default: `None`)
    pub u_limit: Option<CommandLimit>,
    /// The surface. (default: `paper`, eq. 6)
    pub surface: Surface,
    /// Estimators. (default: [`EstimatorParams::default`])
    pub estimator: EstimatorParams,
}

impl Default for SmcParams {
    fn default() -> Self {
        Self {
            ms_hat: 12.5,
            fs_hat: 0.0,
            kappa: 20.0,
            varphi: 0.25,
            alpha_a: 0.017,
            lambda_a: 1.3,
            alpha_u: 0.017,
            lambda_u: 1.3,
            nu: 1.8,
            error_sign: ErrorSign::ActualMinusDesired,
            neurons: NeuronLayout::Published,
            neuron_count: 7,
            d_hat_limit: None,
            u_limit: None,
            surface: Surface::Paper,
            estimator: EstimatorParams::default(),
        }
    }
}

impl SmcParams {
    /// Checks ranges: finite values, `nu >= 0`, `varphi > 0`, `kappa >= 0`, `Ms_hat != 0`, positive
    /// limits and neuron widths.
    pub fn validate(&self) -> Result<(), ParamError> {
        use ParamError as E;
        for (name, v) in [
            ("ms_hat", self.ms_hat),
            ("fs_hat", self.fs_hat),
            ("kappa", self.kappa),
            ("varphi", self.varphi),
            ("alpha_a", self.alpha_a),
            ("lambda_a", self.lambda_a),
            ("alpha_u", self.alpha_u),
            ("lambda_u", self.lambda_u),
            ("nu", self.nu),
        ] {
            if !v.is_finite() {
                return Err(E::NotFinite(name));
            }
        }
        if self.ms_hat == 0.0 {
            return Err(E::Zero("ms_hat"));
        }
        for (name, v) in
            [("kappa", self.kappa), ("nu", self.nu), ("lambda_a", self.lambda_a), ("lambda_u", self.lambda_u)]
        {
            if v < 0.0 {
                return Err(E::Negative(name));
            }
        }
        if self.varphi <= 0.0 {
            return Err(E::NotPositive("varphi"));
        }
        if let Some(l) = self.d_hat_limit {
            if !(l.is_finite() && l > 0.0) {
                return Err(E::NotPositive("d_hat_limit"));
            }
        }
        if let Some(l) = self.u_limit {
            l.validate("u_limit")?;
        }
        if let NeuronLayout::Uniform { span_varphi, width_varphi } = self.neurons {
            if !span_varphi.is_finite() || span_varphi < 0.0 {
                return Err(E::Negative("span_varphi"));
            }
            if !(width_varphi.is_finite() && width_varphi > 0.0) {
                return Err(E::NotPositive("width_varphi"));
            }
        }
        self.surface.validate()?;
        self.estimator.validate()
    }
}

/// The sliding-mode law with disturbance estimate `D`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingMode<F, D> {
    params: SmcParams,
    sign: F,
    inv_ms: F,
    frontend: Frontend<F>,
    estimate: D,
    last: Command<F>,
}

/// The paper's intelligent controller: `N` Gaussian neurons (7 published).
pub type Intelligent<F = f32, const N: usize = 7> = SlidingMode<F, GaussianNetwork<F, N>>;
/// The paper's adaptive sliding-mode baseline.
pub type AdaptiveSmc<F = f32> = SlidingMode<F, Adaptive<F>>;

impl<F: Real, const N: usize> SlidingMode<F, GaussianNetwork<F, N>> {
    /// The intelligent controller; the neuron layout must fit N.
    pub fn intelligent(params: SmcParams) -> Result<Self, ParamError> {
        params.validate()?;
        if params.neuron_count != N {
            return Err(ParamError::NeuronCount { expected: params.neuron_count, got: N });
        }
        let (c, w) = GaussianNetwork::<F, N>::layout(params.neurons, F::c(params.varphi))
            .ok_or(ParamError::PublishedLayoutNeedsSeven { got: N })?;
        Ok(Self::with_estimate(params, GaussianNetwork::new(F::c(params.nu), c, w)))
    }
}

impl<F: Real> SlidingMode<F, Adaptive<F>> {
    /// The adaptive baseline.
    pub fn adaptive(params: SmcParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self::with_estimate(params, Adaptive::new(F::c(params.nu))))
    }
}

impl<F: Real, D: DisturbanceEstimate<F>> SlidingMode<F, D> {
    /// The law with any disturbance estimate (parameters must be valid: see [`SmcParams::validate`]).
    pub fn with_estimate(params: SmcParams, estimate: D) -> Self {
        Self {
            params,
            sign: F::c(params.error_sign.factor()),
            inv_ms: F::c(1.0 / params.ms_hat),
            frontend: Frontend::new(&params.estimator),
            estimate,
            last: Command::default(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &SmcParams {
        &self.params
    }

    /// The disturbance estimate (network or adaptive state).
    pub fn estimate(&self) -> &D {
        &self.estimate
    }

    /// The law itself, from estimates: what [`Controller::step`] runs after the front end.
    pub fn law(&mut self, est: &Estimates<F>, r: &Reference<F>) -> (F, Terms<F>) {
        let p = &self.params;
        let (aa, la, au, lu) = (F::c(p.alpha_a), F::c(p.lambda_a), F::c(p.alpha_u), F::c(p.lambda_u));
        let two = F::c(2.0);
        let sg = self.sign;
        let e = sg * (est.theta_rad - r.pos_rad);
        let ed = sg * (est.theta_dot_radps - r.vel_radps);
        let edd = sg * (est.theta_ddot_radps2 - r.acc_radps2);
        let (ep, epd, epdd) = (sg * est.phi_rad, sg * est.phi_dot_radps, sg * est.phi_ddot_radps2);
        let (s, s_r, s_r_dot) = match p.surface {
            Surface::Paper => {
                let s_r = -sg * aa * r.acc_radps2 + two * la * ed + la * la * e + two * lu * epd + lu * lu * ep;
                let s = sg * (aa * est.theta_ddot_radps2 + au * est.phi_ddot_radps2) + s_r;
                let s_r_dot =
                    -sg * aa * r.jerk_radps3 + two * la * edd + la * la * ed + two * lu * epdd + lu * lu * epd;
                (s, s_r, s_r_dot)
            }
            Surface::Linear {
                e_coef,
                e_dot_coef,
                e_ddot_coef,
                accel_coef,
                sr_e_dot_coef,
                sr_e_ddot_coef,
                sr_accel_coef,
            } => {
                let a = est.tip_accel_mps2 / F::c(p.estimator.link_length_m);
                let s_r = F::c(e_coef) * e + F::c(e_dot_coef) * ed;
                let s = s_r + F::c(e_ddot_coef) * edd + F::c(accel_coef) * a;
                let s_r_dot = F::c(sr_e_dot_coef) * ed + F::c(sr_e_ddot_coef) * edd + F::c(sr_accel_coef) * a;
                (s, s_r, s_r_dot)
            }
        };
        let mut d_hat = self.estimate.update(s, est.dt_secs);
        if let Some(l) = p.d_hat_limit {
            d_hat = d_hat.clamp_to(-F::c(l), F::c(l));
        }
        let switching = F::c(p.kappa) * sat(s / F::c(p.varphi));
        let fs = F::c(p.fs_hat);
        let u = -self.inv_ms * (fs + d_hat + s_r_dot + switching);
        let terms = Terms {
            s,
            s_r,
            s_r_dot,
            u_equivalent: -self.inv_ms * (fs + s_r_dot),
            switching,
            d_hat,
            e,
            e_dot: ed,
            e_ddot: edd,
            estimates: *est,
        };
        (u, terms)
    }
}

impl<F: Real, D: DisturbanceEstimate<F>> Controller<F> for SlidingMode<F, D> {
    fn step(&mut self, m: &Measurement<F>, r: &Reference<F>) -> Command<F> {
        let est = match self.frontend.accept(m, r) {
            Ok(e) => e,
            Err(why) => return self.last.rejected(why),
        };
        let (u, terms) = self.law(&est, r);
        self.last = finish(u, self.params.u_limit, terms);
        if self.last.status == Status::Fault {
            // A non-finite law output means the learned state is unusable: start learning afresh.
            self.estimate.reset();
        }
        self.last
    }

    fn reset(&mut self) {
        self.frontend.reset();
        self.estimate.reset();
        self.last = Command::default();
    }

    fn weights(&self) -> &[F] {
        self.estimate.weights()
    }
}
