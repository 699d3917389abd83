//! The two-inertia rig (a light hub with back-EMF damping carrying the link, the rig's own
//! estimator chain) against the published logs: the plant alone fitted on each log, the shipped
//! calibrated scenarios, the prediction across controllers and across time. The fitted values
//! below are what the commands in docs/rig-prediction.md printed; these tests evaluate the model at
//! them against the logs (one evaluation each, no search), so a change to the model shows here.
//! Which data each fit saw is named at each.

mod common;

use flexlink::closed_loop::overrides::Override;
use flexlink::studies::calibrate::{assess, Span, Target, TargetFit};

const KEYS: [&str; 7] = [
    "model.beam.hub_inertia_kgm2",
    "actuator.drive.gain_nm_per_u",
    "actuator.drive.damping_nms_per_rad",
    "actuator.friction.coulomb_nm",
    "actuator.friction.stiction_nm",
    "actuator.dead_band_u",
    "actuator.saturation_u",
];

fn target(name: &str) -> Target {
    let root = common::root();
    let log = if name == "intelligent" { "results_int.txt" } else { "results_ada.txt" };
    Target::load(
        &root.join(format!("scenarios/paper-as-run-{name}-two-inertia-facts.toml")),
        &root.join("data/paper-logs").join(log),
    )
    .unwrap()
}

fn with(values: &[f64]) -> Vec<Override> {
    KEYS.iter().zip(values).map(|(k, &v)| Override::number(k, v)).collect()
}

fn report(what: &str, f: &TargetFit) {
    eprintln!(
        "{what}: {:.1}-{:.1} s: closed loop {:.4} rad, ITAE {:.3} vs {:.3} ({:+.1}%); plant alone in windows {:.4} rad",
        f.from_secs,
        f.to_secs,
        f.hub_angle_rms_rad,
        f.itae_sim.unwrap(),
        f.itae_log.unwrap(),
        100.0 * (f.itae_sim.unwrap() / f.itae_log.unwrap() - 1.0),
        f.windows_hub_angle_rms_rad
    );
}

/// The plant alone fitted on each log by itself (`--cost windows`, seven values: the hub inertia,
/// the drive's gain and damping, Coulomb friction, stiction, dead band, saturation; the drive's
/// 2.4 ms lag, the link, the laws and the estimator chain as the scenarios have them): within
/// 0.03 rad of the intelligent log and 0.045 rad of the adaptive one in 0.5-s windows, with no
/// delay and no longer filter (measured 0.0133 / 0.0342). Saw: each log its own. The same values
/// run closed loop on the log they were fitted to, which the rigid-hub rig's windows fits could not
/// do (their 45-68 ms of lag broke the laws): 0.0226 / 0.0163 rad, ITAE +2.4% / -0.2% at the
/// printed values (at the fit's own digits the sensitive intelligent run gave 0.0242, +3.2%).
#[test]
fn the_plant_alone_fits_each_log_within_its_bound() {
    for (name, values, bound) in [
        ("intelligent", [0.000396, 0.092587, 0.024868, 0.147814, 0.189096, 0.006352, 3.227054], 0.03),
        ("adaptive", [0.000598, 0.108333, 0.053430, 0.095367, 0.234573, 0.120071, 3.393346], 0.045),
    ] {
        let f = assess(&target(name), &with(&values), Span::ALL, 0.5, Span::ALL).unwrap();
        report(name, &f);
        assert!(f.windows_hub_angle_rms_rad <= bound, "{name}: {f:?}");
        assert!(
            f.hub_angle_rms_rad < 0.03 && (f.itae_sim.unwrap() / f.itae_log.unwrap() - 1.0).abs() < 0.05,
            "{name}: {f:?}"
        );
    }
}

/// The offset and restoring keys after the seven.
fn with_offset_restoring(values: &[f64; 9]) -> Vec<Override> {
    let mut o = with(&values[..7]);
    o.push(Override::number("actuator.offset_u", values[7]));
    o.push(Override::number("actuator.restoring_nm_per_rad", values[8]));
    o
}

/// Across time: fitted closed loop on 0-6 s of both logs (the seven values, the amplifier's offset and
/// the restoring torque; `--fit-span ..6`), the unseen 6-10 s of both predicted within 0.02 rad:
/// 0.0091 / 0.0142 rad, ITAE over the span -1.4% / +4.1% at these printed values (0.0096 / 0.0152
/// rad, -0.7% / +4.2% at the fit's own digits). Saw: 0-6 s of each log.
#[test]
fn fitted_on_the_first_six_seconds_the_last_four_are_predicted() {
    let values = [0.000327, 0.105276, 0.027431, 0.162004, 0.216938, 0.124696, 3.435632, -0.030240, 0.007901];
    let span: Span = "6..".parse().unwrap();
    for name in ["intelligent", "adaptive"] {
        let f = assess(&target(name), &with_offset_restoring(&values), span, 0.5, span).unwrap();
        report(name, &f);
        assert!(f.hub_angle_rms_rad <= 0.02, "{name}: {f:?}");
        assert!((f.itae_sim.unwrap() / f.itae_log.unwrap() - 1.0).abs() < 0.1, "{name}: {f:?}");
    }
}

/// Across controllers: the plant alone fitted on the intelligent log only (the values of the first
/// test above), run closed loop with the adaptive law on the adaptive log's clock, predicts that
/// run within 0.05 rad and its ITAE within 20%: 0.0320 rad, ITAE 9.33 against 8.20 (+13.9%) at
/// these printed values (0.0310 rad, +13.1% at the fit's own digits). Saw: the intelligent log only.
#[test]
fn fitted_on_the_intelligent_log_the_adaptive_run_is_predicted() {
    let values = [0.000396, 0.092587, 0.024868, 0.147814, 0.189096, 0.006352, 3.227054];
    let f = assess(&target("adaptive"), &with(&values), Span::ALL, 0.5, Span::ALL).unwrap();
    report("adaptive, predicted", &f);
    assert!(f.hub_angle_rms_rad <= 0.05 && (f.itae_sim.unwrap() / f.itae_log.unwrap() - 1.0).abs() <= 0.2, "{f:?}");
}

/// `flexlink run SCENARIO --json` from the repository's root: the hub angle's RMS difference from
/// the scenario's log and the run's ITAE as logged.
fn run_against_log(scenario: &str) -> (f64, f64) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .current_dir(common::root())
        .args(["run", scenario, "--no-mcap", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (rms, itae) =
        (v["against_log"]["hub_angle_rms_diff_rad"].as_f64().unwrap(), v["against_log"]["itae_run"].as_f64().unwrap());
    eprintln!("{scenario}: {rms:.4} rad, ITAE {itae:.3} (log {})", v["against_log"]["itae_log"]);
    (rms, itae)
}

/// The two-inertia rig as an analysis outside flexlink found it (one fit on the intelligent log;
/// `scenarios/paper-as-run-*-two-inertia-facts.toml`, nothing fitted here), run on flexlink's
/// 16-element chain: the figures docs/paper-experiment.md reports, measured, not targets. On its
/// own log it misses by 0.065 rad (ITAE -24%); on the adaptive log, a prediction, 0.012 rad (ITAE +1.0%).
#[test]
fn the_two_inertia_rig_as_found() {
    runs_as_measured("-two-inertia-facts", [("intelligent", 0.0654, 2.606), ("adaptive", 0.0122, 8.279)]);
}

/// `scenarios/paper-as-run-<name><suffix>.toml` for each `(name, RMS, ITAE)`: its hub-angle RMS
/// from its log within 5e-4 rad and its ITAE within 5e-3 of the figures given.
fn runs_as_measured(suffix: &str, figures: [(&str, f64, f64); 2]) {
    for (name, rms, itae) in figures {
        let (got_rms, got_itae) = run_against_log(&format!("scenarios/paper-as-run-{name}{suffix}.toml"));
        assert!(
            (got_rms - rms).abs() < 5e-4 && (got_itae - itae).abs() < 5e-3,
            "{name}: {got_rms} rad, ITAE {got_itae}"
        );
    }
}

/// The shipped `paper-as-run-<name>-two-inertia.toml` (the joint closed-loop fit on both logs,
/// the seven values, the amplifier's offset and the restoring torque), run with `flexlink run`: the
/// figures docs/rig-prediction.md reports, measured, not targets. 0.0134 / 0.0222 rad from the logs,
/// ITAE +5.8% / +6.7%: the intelligent trace within 0.02 rad, the adaptive one and both ITAEs short
/// of the 0.02 rad and 5% asked of them. Saw: both logs.
#[test]
fn the_shipped_two_inertia_scenarios_against_their_logs() {
    runs_as_measured("-two-inertia", [("intelligent", 0.0134, 3.641), ("adaptive", 0.0222, 8.746)]);
}
