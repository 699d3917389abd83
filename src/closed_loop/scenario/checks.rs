//! The scenario's range checks: each section checks itself (the actuator, the sensors and timing,
//! the controller, the reference, the chain's settings) with the one range error
//! ([`OutOfRange`]); here they are placed below their section's key, the work a scenario implies is
//! bounded before anything runs, and the file is named.

use super::{Scenario, ScenarioError};
use crate::plant::chain::ChainParams;
use crate::plant::range::{at_least, at_most, nonneg, positive, OutOfRange};

/// The scenario error for `key` of `file`.
pub(crate) fn invalid(file: &str, key: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid { file: file.into(), key: key.into(), reason: reason.into() }
}

/// The loop, sensor and physics events a scenario implies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Work {
    /// Events in all.
    pub events: f64,
    /// The key of the largest share.
    pub largest_key: &'static str,
}

impl Scenario {
    /// Checks every range, naming the key, and the work the scenario implies.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        self.check().map_err(|e| invalid(file, e.key, e.reason))
    }

    /// The checks, with keys from the scenario's root.
    fn check(&self) -> Result<(), OutOfRange> {
        positive("duration_secs", self.duration_secs)?;
        at_most("duration_secs", self.duration_secs, 1e5, "s")?;
        self.check_physics().map_err(|e| e.below("physics"))?;
        self.actuator.validate().map_err(|e| e.below("actuator"))?;
        self.sensors.validate().map_err(|e| e.below("sensors"))?;
        self.timing.validate().map_err(|e| e.below("timing"))?;
        crate::closed_loop::controllers::validate(&self.controller).map_err(|e| e.below("controller"))?;
        self.reference.validate().map_err(|e| OutOfRange::new("reference", e.to_string()))?;
        self.log.validate().map_err(|e| e.below("log"))?;
        positive("output.scene_hz", self.output.scene_hz)?;
        at_most("output.scene_hz", self.output.scene_hz, 1e3, "Hz")?;
        nonneg("metrics.chatter_from_secs", self.metrics.chatter_from_secs)?;
        if let Some(to) = self.metrics.chatter_to_secs {
            if to.is_nan() || to <= self.metrics.chatter_from_secs {
                let reason = format!("must be above metrics.chatter_from_secs ({})", self.metrics.chatter_from_secs);
                return Err(OutOfRange::new("metrics.chatter_to_secs", reason));
            }
        }
        self.check_work()
    }

    fn check_physics(&self) -> Result<(), OutOfRange> {
        let ph = &self.physics;
        positive("dt_max_secs", ph.dt_max_secs)?;
        at_least("dt_max_secs", ph.dt_max_secs, 1e-7, "s")?;
        at_most("dt_max_secs", ph.dt_max_secs, 1e-2, "s")?;
        // The chain's own rules for its settings (the step is checked above, with its bounds).
        ChainParams { dt_secs: ph.dt_max_secs, ..self.chain_params(ph.dt_max_secs) }.validate()
    }

    /// The loop, sensor and physics events the scenario implies.
    pub fn estimated_events(&self) -> Work {
        let d = self.duration_secs;
        let shares = [
            (d / self.timing.period_secs, "timing.period_secs"),
            (d * self.sensors.accel.odr_hz, "sensors.accel.odr_hz"),
            (d * self.sensors.encoder.update_hz, "sensors.encoder.update_hz"),
            (d / self.physics.dt_max_secs, "physics.dt_max_secs"),
            (d * self.output.scene_hz, "output.scene_hz"),
            (d * self.sensors.deflection.map_or(0.0, |g| g.rate_hz), "sensors.deflection.rate_hz"),
        ];
        let events = shares.iter().map(|s| s.0).sum();
        let largest_key = shares.iter().max_by(|a, b| a.0.total_cmp(&b.0)).map_or("duration_secs", |s| s.1);
        Work { events, largest_key }
    }

    /// Refuses a scenario whose events exceed `limits.max_events`, before anything runs.
    fn check_work(&self) -> Result<(), OutOfRange> {
        positive("limits.max_events", self.limits.max_events)?;
        let work = self.estimated_events();
        if work.events > self.limits.max_events {
            return Err(OutOfRange::new(
                work.largest_key,
                format!(
                    "with duration_secs = {} the scenario implies about {:.2e} loop, sensor and physics events, above the limit of {:.2e}; \
                     if you mean it, raise `limits.max_events` in the scenario",
                    self.duration_secs, work.events, self.limits.max_events
                ),
            ));
        }
        Ok(())
    }
}
