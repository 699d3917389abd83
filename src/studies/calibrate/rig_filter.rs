//! The rig's angle filter on the log's clock: the filter a logged angle went through and when each
//! row's angle was formed, and the same filter with its state for a simulated encoder.

use flexlink_controller::estimators::{EstimatorParams, HubDifferentiator, LowPass, SensorLoopParams, StepFilter};

/// The rig's angle filter as the scenario's estimator has it: the continuous first-order filter of
/// `hub_filter_secs`, or the sensor loop's stepped filter on its own clock.
#[derive(Clone, Copy, Debug)]
pub enum RigFilter {
    /// The continuous first-order filter of this time constant (s).
    Continuous(f64),
    /// The sensor loop's stepped filter on its own clock.
    Stepped(SensorLoopParams),
}

impl RigFilter {
    /// The filter of a scenario's estimator.
    pub fn of(est: &EstimatorParams) -> Self {
        match est.hub {
            HubDifferentiator::SensorLoop(p) => RigFilter::Stepped(p),
            _ => RigFilter::Continuous(est.hub_filter_secs),
        }
    }

    /// The time constant of the continuous filter it amounts to (s).
    pub(super) fn tau_secs(self) -> f64 {
        match self {
            RigFilter::Continuous(tau) => tau,
            RigFilter::Stepped(p) => {
                StepFilter::<f64>::equivalent_tau_secs(p.angle_filter_per_s, p.period_secs, p.filter_step)
            }
        }
    }

    /// When the angle a row logs at `t` was formed, on a log whose first sample is at `t0` (s):
    /// then, or at the stepped filter's latest step at or before it.
    pub fn formed_at(self, t0: f64, t: f64) -> f64 {
        match self {
            RigFilter::Stepped(p) if t - t0 >= p.phase_secs => {
                t0 + p.phase_secs + ((t - t0 - p.phase_secs) / p.period_secs).floor() * p.period_secs
            }
            _ => t,
        }
    }

    /// The filter at `y` for a run whose clock starts `from_secs` after the log's first sample.
    pub(super) fn settled(self, y: f64, from_secs: f64) -> AngleFilter {
        match self {
            RigFilter::Continuous(tau) => AngleFilter::Continuous(LowPass::settled(tau, y)),
            RigFilter::Stepped(p) => {
                let period_us = (p.period_secs * 1e6).round().max(1.0) as u64;
                let shift = ((from_secs * 1e6).round() as u64) % period_us;
                let phase_us = (p.phase_secs * 1e6).round() as u64;
                AngleFilter::Stepped {
                    filter: StepFilter::settled(p.angle_filter_per_s, p.period_secs, p.filter_step, y),
                    period_us,
                    next_us: (phase_us + period_us - shift) % period_us,
                }
            }
        }
    }
}

/// A [`RigFilter`] with its state.
pub(super) enum AngleFilter {
    Continuous(LowPass<f64>),
    Stepped { filter: StepFilter<f64>, period_us: u64, next_us: u64 },
}

impl AngleFilter {
    pub(super) fn update(&mut self, x: f64, now_us: u64, dt: f64) -> f64 {
        match self {
            AngleFilter::Continuous(f) => f.update(x, dt),
            AngleFilter::Stepped { filter, period_us, next_us } => {
                while *next_us <= now_us {
                    filter.update(x);
                    *next_us += *period_us;
                }
                filter.y
            }
        }
    }
}
