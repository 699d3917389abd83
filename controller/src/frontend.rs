//! What every controller does first: check the sample, take the measured sample time, run the
//! estimators.

use crate::estimators::{
    ElasticEstimator, EstimatorParams, FilteredDerivative, HubDifferentiator, Levant1, Levant2, LowPass, SensorLoop,
};
use crate::real::Real;
use crate::{Measurement, Reject};

/// The state estimate behind a command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimates<F> {
    /// Sample time used (s): time since the previous accepted sample (0 for the first).
    pub dt_secs: F,
    /// Hub angle, after the optional filter (rad).
    pub theta_rad: F,
    /// Hub velocity estimate (rad/s).
    pub theta_dot_radps: F,
    /// Hub acceleration estimate (rad/s^2).
    pub theta_ddot_radps2: F,
    /// Tip accelerometer reading used, after the optional filter (m/s^2).
    pub tip_accel_mps2: F,
    /// Elastic angle estimate (rad).
    pub phi_rad: F,
    /// Elastic rate estimate (rad/s).
    pub phi_dot_radps: F,
    /// Elastic acceleration estimate (rad/s^2).
    pub phi_ddot_radps2: F,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Hub<F> {
    Levant2(Levant2<F>),
    Cascade(Levant1<F>, Levant1<F>),
    Filtered(FilteredDerivative<F>, FilteredDerivative<F>),
    SensorLoop(SensorLoop<F>),
}

/// Sample checks, timing and estimators, shared by all controllers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frontend<F> {
    hub: Hub<F>,
    hub_filter: LowPass<F>,
    accel_filter: LowPass<F>,
    elastic: ElasticEstimator<F>,
    last_us: Option<u64>,
    /// The latest estimates.
    pub estimates: Estimates<F>,
}

impl<F: Real> Frontend<F> {
    /// A front end with validated parameters.
    pub fn new(p: &EstimatorParams) -> Self {
        let hub = match p.hub {
            HubDifferentiator::Levant2 { lipschitz_radps3 } => Hub::Levant2(Levant2::new(F::c(lipschitz_radps3))),
            HubDifferentiator::Levant1Cascade { vel_lipschitz_radps2, acc_lipschitz_radps3 } => {
                Hub::Cascade(Levant1::new(F::c(vel_lipschitz_radps2)), Levant1::new(F::c(acc_lipschitz_radps3)))
            }
            HubDifferentiator::Filtered { vel_bandwidth_radps, acc_bandwidth_radps } => Hub::Filtered(
                FilteredDerivative::new(F::c(vel_bandwidth_radps)),
                FilteredDerivative::new(F::c(acc_bandwidth_radps)),
            ),
            HubDifferentiator::SensorLoop(l) => Hub::SensorLoop(SensorLoop::new(&l)),
        };
        Self {
            hub,
            hub_filter: LowPass::new(F::c(p.hub_filter_secs)),
            accel_filter: LowPass::new(F::c(p.accel_filter_secs)),
            elastic: ElasticEstimator::new(
                F::c(p.link_length_m),
                F::c(p.accel_dc_block_secs),
                F::c(p.elastic_leak_secs),
            ),
            last_us: None,
            estimates: Estimates::default(),
        }
    }

    /// Checks a sample and its reference, then updates the estimates; a refused sample leaves every
    /// state untouched.
    pub fn accept(&mut self, m: &Measurement<F>, r: &crate::Reference<F>) -> Result<Estimates<F>, Reject> {
        if !r.is_finite() {
            return Err(Reject::NonFiniteReference);
        }
        self.update(m)
    }

    /// Checks a sample and updates the estimates; a refused sample leaves every state untouched.
    pub fn update(&mut self, m: &Measurement<F>) -> Result<Estimates<F>, Reject> {
        if !(m.hub_angle_rad.is_finite() && m.tip_accel_mps2.is_finite()) {
            return Err(Reject::NonFiniteMeasurement);
        }
        let dt_us = match self.last_us {
            None => 0,
            Some(last) if m.timestamp_us > last => m.timestamp_us - last,
            Some(_) => return Err(Reject::NonMonotonicTime),
        };
        self.last_us = Some(m.timestamp_us);
        let dt = F::c(dt_us as f64 * 1e-6);
        let mut theta = self.hub_filter.update(m.hub_angle_rad, dt);
        let mut accel = self.accel_filter.update(m.tip_accel_mps2, dt);
        let (theta_dot, theta_ddot) = match &mut self.hub {
            Hub::SensorLoop(l) => {
                let step = l.advance_to(m.timestamp_us, theta, accel);
                (theta, accel) = (step.theta_rad, step.tip_accel_mps2);
                (step.theta_dot_radps, step.theta_ddot_radps2)
            }
            Hub::Levant2(d) => {
                let (_, v, a) = d.update(theta, dt);
                (v, a)
            }
            Hub::Cascade(d1, d2) => {
                let (_, v) = d1.update(theta, dt);
                let (_, a) = d2.update(v, dt);
                (v, a)
            }
            Hub::Filtered(d1, d2) => {
                let v = d1.update(theta, dt);
                (v, d2.update(v, dt))
            }
        };
        let (phi, phi_dot, phi_ddot) = self.elastic.update(accel, theta_ddot, dt);
        self.estimates = Estimates {
            dt_secs: dt,
            theta_rad: theta,
            theta_dot_radps: theta_dot,
            theta_ddot_radps2: theta_ddot,
            tip_accel_mps2: accel,
            phi_rad: phi,
            phi_dot_radps: phi_dot,
            phi_ddot_radps2: phi_ddot,
        };
        Ok(self.estimates)
    }

    /// Forgets every state.
    pub fn reset(&mut self) {
        match &mut self.hub {
            Hub::Levant2(d) => d.reset(),
            Hub::Cascade(a, b) => {
                a.reset();
                b.reset();
            }
            Hub::Filtered(a, b) => {
                a.reset();
                b.reset();
            }
            Hub::SensorLoop(l) => l.reset(),
        }
        self.hub_filter.reset();
        self.accel_filter.reset();
        self.elastic.reset();
        self.last_us = None;
        self.estimates = Estimates::default();
    }
}
