//! The law alone on a log: the scenario's controller fed the log's own inputs, its command against
//! the logged one, for fitting the law's own parameters (no plant is simulated).

use flexlink_controller::estimators::HubDifferentiator;
use flexlink_controller::Measurement;

use super::target::Target;
use crate::closed_loop::controllers::build_controller;
use crate::closed_loop::overrides::Override;
use crate::studies::error::{Result, StudyError};

/// The law alone on a log: the scenario's controller (with the overrides, in f64) fed the log's own
/// angle and tip acceleration (in m/s^2, [`crate::closed_loop::runlog::RunLog::tip_accel_mps2`]) at
/// its sample times. Those are the inputs after the rig's filters, so the scenario's input filters
/// (`hub_filter_secs`, `accel_filter_secs`) are taken out. Returns the law's command at each
/// logged sample. Refused for a scenario whose estimator is the rig's sensor loop: its log holds
/// only the latest completed step at each row, and a replay cannot run the steps no row shows
/// (9% of them in the paper's logs; on flexlink's own log of the two-inertia rig a replay with the
/// loop's input filters taken out is 0.19 of the command's spread off).
pub fn law_commands(t: &Target, overrides: &[Override]) -> Result<Vec<f64>> {
    let loaded = t.loaded(overrides)?;
    let mut spec = loaded.scenario.controller;
    let estimator = spec.estimator_mut();
    if matches!(estimator.hub, HubDifferentiator::SensorLoop(_)) {
        return Err(StudyError::Refused {
            file: t.scenario.display().to_string(),
            reason: "the law cost replays the law on the logged angle, and this scenario's estimator is the rig's \
                     sensor loop (`controller.estimator.hub`), whose steps a log shows only where a row read them; fit \
                     the law with an estimator that runs on every sample, or fit the plant with the windows or \
                     closed-loop cost"
                .into(),
        });
    }
    estimator.hub_filter_secs = 0.0;
    estimator.accel_filter_secs = 0.0;
    let link = estimator.link_length_m;
    let mut c = build_controller::<f64>(&spec)
        .map_err(|e| StudyError::Refused { file: t.scenario.display().to_string(), reason: e.to_string() })?;
    if t.log.tip_accel.is_none() {
        let reason = "the law cost feeds the law the log's tip acceleration, and this log has none".into();
        return Err(StudyError::Refused { file: t.log_file.display().to_string(), reason });
    }
    let t0 = t.t0();
    Ok((0..t.log.time_s.len())
        .map(|i| {
            let time = t.log.time_s[i] - t0;
            let m = Measurement {
                timestamp_us: (time * 1e6).round() as u64,
                hub_angle_rad: t.log.hub_angle_rad[i],
                tip_accel_mps2: t.log.tip_accel_mps2(i, link).unwrap_or(0.0),
                link_deflection_rad: None,
            };
            c.step(&m, &loaded.scenario.reference.sample::<f64>(time)).u
        })
        .collect())
}
