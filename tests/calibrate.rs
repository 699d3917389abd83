//! Calibration recovers known plant parameters from logs that flexlink itself wrote (noise on),
//! and says which ones the logs cannot pin down.

mod common;

use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::io::csv::CsvRecorder;
use flexlink::io::scenario_file::from_text;
use flexlink::io::staged::Existing;
use flexlink::studies::calibrate::{calibrate, law_commands, CostKind, FitParam, Options, Span, Target};

const RIG: &str = r#"
duration_secs = 4.0
seed = 5
[model]
beam = {}
elements = 2
damping_ratio = 0.01
[physics]
backend = "lumped"
[actuator]
drive = { kind = "dc-motor", resistance_ohm = 2.6, torque_constant_nm_per_a = 7.68e-3, back_emf_v_per_radps = 7.68e-3, gear_ratio = 70.0, motor_efficiency = 0.69, gear_efficiency = 0.9, rotor_inertia_kgm2 = 3.87e-7 }
[actuator.friction]
coulomb_nm = 0.03
stiction_nm = 0.06
viscous_nms_per_rad = 0.001
[controller]
kind = "pid"
"#;

/// The true plant: R = 2.6 ohm, Coulomb friction 0.03 N m. Fitted closed loop from the middle of
/// their bounds, with a third parameter the logs cannot see (the accelerometer offset: the PD loop
/// never reads the accelerometer): R and Coulomb within 5% and identifiable, the offset flagged.
/// (Fitting the 1e-3 N m s/rad viscous term as well, it came back 55% high while its local
/// uncertainty said 7%: on a stick-slip cost the Hessian underestimates the Coulomb-viscous valley.
/// The note reports it; this test does not pretend otherwise.)
#[test]
fn calibration_recovers_known_parameters_and_flags_the_rest() {
    let (_scratch, dir) = common::scratch("cal");
    let scenario = dir.join("rig.toml");
    std::fs::write(&scenario, RIG).unwrap();
    let log = dir.join("log.csv");
    let loaded = from_text(RIG, &scenario, &dir).unwrap();
    let mut csv = CsvRecorder::create(&log, Existing::Replace).unwrap();
    run(&loaded, &mut [&mut csv], Hooks::default()).unwrap();
    csv.finish().unwrap();

    let target = Target::load(&scenario, &log).unwrap();
    let fit = vec![
        "actuator.drive.resistance_ohm=1.5..4.0".parse::<FitParam>().unwrap(),
        "actuator.friction.coulomb_nm=0.01..0.05".parse::<FitParam>().unwrap(),
        "sensors.accel.offset_g=0.0..0.05".parse::<FitParam>().unwrap(),
    ];
    let options = Options { cost: CostKind::ClosedLoop, draws: 0, ..Options::default() };
    let c = calibrate(&[target], &fit, &[], &options, &Default::default(), &|_, _| {}).unwrap();
    let (r, coulomb) = (c.params[0].value, c.params[1].value);
    assert!((r / 2.6 - 1.0).abs() < 0.05, "R = {r}");
    assert!((coulomb / 0.03 - 1.0).abs() < 0.05, "Coulomb = {coulomb}");
    assert!(c.params[0].identifiable && c.params[1].identifiable, "{:?}", c.params);
    assert!(!c.params[2].identifiable, "the offset should not be identifiable: {:?}", c.params);
    assert!(c.targets[0].hub_angle_rms_rad < 2e-3, "{:?}", c.targets);
    // The least-determined combination is a unit vector over the parameters the cost feels; the
    // offset, which it does not feel (zero curvature), takes no part in it.
    let norm = c.weakest_combination.iter().map(|w| w * w).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-9, "{:?}", c.weakest_combination);
    if c.params[2].curvature == 0.0 {
        assert_eq!(c.weakest_combination[2], 0.0);
    }
}

/// `calibrate --out` edits the user's scenario in place of its values: the
/// written file is the note the calibration adds on top, then the source line for line, the lines
/// of the fitted keys differing only in their value (comments, order, inline tables kept).
#[test]
fn a_calibrated_scenario_differs_from_its_source_only_in_the_fitted_values() {
    let (_scratch, dir) = common::scratch("cal-out");
    // The logged rig (the truth: R = 2.6 ohm, Coulomb 0.03 N m) and the user's file, which
    // believes otherwise, with comments and an inline table.
    let truth = dir.join("truth.toml");
    std::fs::write(&truth, RIG).unwrap();
    let log = dir.join("log.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .arg("run")
        .arg(&truth)
        .args(["--no-mcap", "--csv"])
        .arg(&log)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let source = format!("#:schema ./scenario.schema.json{RIG}")
        .replace("duration_secs = 4.0", "# my rig, as I believe it is\nduration_secs = 4.0 # seconds")
        .replace("resistance_ohm = 2.6", "resistance_ohm = 2.0")
        .replace("coulomb_nm = 0.03", "# from the datasheet\ncoulomb_nm = 0.045 # N m");
    let mine = dir.join("mine.toml");
    std::fs::write(&mine, &source).unwrap();
    let out = dir.join("calibrated.toml");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .arg("calibrate")
        .arg("--target")
        .arg(format!("{},{}", mine.display(), log.display()))
        .args(["--fit", "actuator.drive.resistance_ohm=1.5..4.0", "--fit", "actuator.friction.coulomb_nm=0.01..0.05"])
        .args(["--cost", "closed-loop", "--starts", "2", "--max-evals", "80", "--draws", "0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = std::fs::read_to_string(&out).unwrap();
    // The note, below the editor's `#:schema` line, which stays the first: a header and one line
    // per fitted value, with the value it replaces.
    let lines: Vec<&str> = written.lines().collect();
    assert_eq!(lines[0], "#:schema ./scenario.schema.json", "{written}");
    assert!(lines[1].starts_with("# flexlink calibrate (closed-loop cost"), "{written}");
    assert!(
        lines[2].starts_with("#   actuator.drive.resistance_ohm = ")
            && lines[2].ends_with("(was 2.0; fitted within 1.5..4.0)"),
        "{written}"
    );
    assert!(
        lines[3].starts_with("#   actuator.friction.coulomb_nm = ")
            && lines[3].ends_with("(was 0.045; fitted within 0.01..0.05)"),
        "{written}"
    );
    let body = &lines[4..];
    let src: Vec<&str> = source.lines().skip(1).collect();
    assert_eq!(body.len(), src.len(), "{written}");
    let value = |l: &str, key: &str| -> f64 {
        let rest = &l[l.find(&format!("{key} = ")).unwrap() + key.len() + 3..];
        rest.split([',', ' ', '}']).next().unwrap().parse().unwrap()
    };
    let mut changed = 0;
    for (s, w) in src.iter().zip(body) {
        if s == w {
            continue;
        }
        changed += 1;
        let key = ["resistance_ohm", "coulomb_nm"]
            .into_iter()
            .find(|k| s.contains(&format!("{k} = ")))
            .unwrap_or_else(|| panic!("a line that holds no fitted value changed:\n  {s}\n  {w}"));
        // The line is the source line with its old value replaced by the fitted one.
        let (old, new) = (value(s, key), value(w, key));
        assert_eq!(*w, s.replacen(&format!("{key} = {old:?}"), &format!("{key} = {new:?}"), 1), "{key}");
        assert!(written.contains(&format!("= {new:?} (was {old:?};")), "the note names {key}");
    }
    assert_eq!(changed, 2, "{written}");
    // The fit found the truth the log came from.
    let cal: toml::Table = toml::from_str(&written).unwrap();
    let r = cal["actuator"]["drive"]["resistance_ohm"].as_float().unwrap();
    assert!((r / 2.6 - 1.0).abs() < 0.05, "R = {r}");
}

/// A log flexlink writes from a shipped scenario (its values the truth, noise on), in `dir`, as
/// a calibration target with that scenario.
fn flexlink_log(dir: &std::path::Path, scenario: &str) -> Target {
    flexlink_log_with(dir, scenario, "", "")
}

/// The windows cost recovers the rig from a log flexlink made of it: the as-run
/// intelligent experiment (the facts' rig as the truth, noise on, the real log's clock, 6 s), all six
/// actuator parameters fitted from docs/calibration.md's box, whose centre is 2-6% off the truth (the case
/// the closed-loop cost failed: it stopped 4-9% off, in a local minimum). The logs determine the
/// combinations the hub's motion feels (the drive's velocity gain, each friction level and the dead
/// band in units of the drive gain, the saturation) and those come back within 1%; the single
/// values move 3-7% along the valleys between them, and the test does not claim them. The default
/// search is needed: with 2 starts and 900 evaluations the stiction combination came back 1.3% low
/// and the saturation 5% high (a 6-s log: the drive's velocity gain 1.5% low).
#[test]
fn the_windows_cost_recovers_the_rig_from_a_flexlink_log() {
    let (_scratch, dir) = common::scratch("cal-windows");
    let target = flexlink_log(&dir, "paper-as-run-intelligent-facts.toml");
    let fit: Vec<FitParam> = [
        "actuator.drive.gain_nm_per_u=7.5..12",
        "actuator.drive.damping_nms_per_rad=2.8..4.8",
        "actuator.friction.coulomb_nm=7..13",
        "actuator.friction.stiction_nm=14..22",
        "actuator.dead_band_u=0.3..0.6",
        "actuator.saturation_u=3..4.4",
    ]
    .iter()
    .map(|f| f.parse::<FitParam>().unwrap())
    .collect();
    let options = Options { cost: CostKind::Windows(0.5), draws: 0, ..Options::default() };
    let c = calibrate(&[target], &fit, &[], &options, &Default::default(), &|_, _| {}).unwrap();
    let p: Vec<f64> = c.params.iter().map(|p| p.value).collect();
    let (g, d, fc, fs, db, sat) = (p[0], p[1], p[2], p[3], p[4], p[5]);
    let (g0, d0, fc0, fs0, db0, sat0) = (9.2405, 3.5845, 9.5177, 17.6078, 0.43, 3.6);
    for (name, got, want) in [
        ("gain / damping", g / d, g0 / d0),
        ("Coulomb / gain + dead band", fc / g + db, fc0 / g0 + db0),
        ("stiction / gain + dead band", fs / g + db, fs0 / g0 + db0),
        ("saturation", sat, sat0),
    ] {
        assert!((got / want - 1.0).abs() < 0.01, "{name}: {got} against the truth {want} ({p:?})");
    }
    // The report's combinations are those, evaluated on the fitted scenario. (Its time constant,
    // the whole inertia over the damping, 5.6 ms on this heavy-hub rig whose drive is nearly a
    // velocity source, is the damping alone here, which moves along the valley.)
    let combination = |prefix: &str| c.combinations.iter().find(|k| k.name.starts_with(prefix)).unwrap();
    for (name, got, want) in [
        ("speed gain", combination("speed gain").value, g0 / d0),
        ("breakaway", combination("breakaway").value, fs0 / g0 + db0),
        ("sliding", combination("sliding").value, fc0 / g0 + db0),
    ] {
        assert!((got / want - 1.0).abs() < 0.01, "{name}: {got} against the truth {want} ({:?})", c.combinations);
    }
    eprintln!("{:#?}", c.combinations);
    for prefix in ["speed gain", "breakaway", "sliding"] {
        assert!(combination(prefix).relative_uncertainty < 0.1, "{:?}", c.combinations);
    }
}

/// The law cost (`--cost law`: the controller alone, fed a log's own angle and acceleration, its
/// command against the logged one) recovers the law's own gains from a log flexlink wrote with the
/// as-run adaptive law (noise on, the controller in f32 as the scenario has it, the fit in f64):
/// `ms_hat`, `nu` and `kappa` from a box whose centre is 4-8% off the truth, within 1% (no plant:
/// the fit takes about a second).
#[test]
fn the_law_cost_recovers_the_laws_gains_from_a_flexlink_log() {
    let (_scratch, dir) = common::scratch("cal-law");
    let target = flexlink_log(&dir, "paper-as-run-adaptive-facts.toml");
    let fit: Vec<FitParam> = ["controller.ms_hat=10..16", "controller.nu=80..150", "controller.kappa=15..28"]
        .iter()
        .map(|f| f.parse::<FitParam>().unwrap())
        .collect();
    let options = Options { cost: CostKind::Law, draws: 0, ..Options::default() };
    let c = calibrate(&[target], &fit, &[], &options, &Default::default(), &|_, _| {}).unwrap();
    for (p, want) in c.params.iter().zip([12.5, 109.0, 20.0]) {
        let (name, got) = (&p.key, p.value);
        assert!((got / want - 1.0).abs() < 0.01, "{name}: {got} against the truth {want}");
    }
}

/// A log flexlink writes from a shipped scenario with one piece of its text replaced, as a target.
fn flexlink_log_with(dir: &std::path::Path, scenario: &str, from: &str, to: &str) -> Target {
    let root = common::root();
    let text = std::fs::read_to_string(root.join("scenarios").join(scenario)).unwrap();
    assert!(text.contains(from), "{scenario} has no {from:?}");
    let text = text.replace(from, to).replace("../", &format!("{}/", root.display()));
    let truth = dir.join("truth.toml");
    std::fs::write(&truth, &text).unwrap();
    let log = dir.join("made.csv");
    let loaded = flexlink::io::scenario_file::load(&truth).unwrap();
    let mut csv = CsvRecorder::create(&log, Existing::Replace).unwrap();
    run(&loaded, &mut [&mut csv], Hooks::default()).unwrap();
    csv.finish().unwrap();
    Target::load(&truth, &log).unwrap()
}

/// With the rig's own estimator chain (`paper-as-run-intelligent-two-inertia-facts.toml`, its
/// values the truth, noise on, the real log's clock), the costs that read a log's filtered angle
/// see it as the rig formed it. The plant alone, driven by the logged command in windows, is filtered by the
/// sensor loop's stepped filter on the loop's own clock, and its start states come from the logged
/// angle on the loop's step times (on the rows' clock the 2-ms staircase puts its noise into the
/// start rates: 0.0155 rad at the truth on the heavy hub below, against 0.0025). The law cost,
/// which would replay the law on the logged rows, is refused with a reason: the rows show only
/// the latest completed sensor step, and a replay misses the steps no row shows.
///
/// On the light hub itself the windows stay 0.0165 rad off at the truth: its coupled mode
/// (the hub swinging against the link) is in no window's start state, as the 65-ms filter and the
/// start states' polynomials take it out of the logged angle. That is the floor under the windows
/// cost on this rig, asserted here so that a change to it is seen.
#[test]
fn the_costs_see_a_log_through_the_sensor_loops_own_filters() {
    let (_scratch, dir) = common::scratch("cal-sensor-loop");
    let scenario = "paper-as-run-intelligent-two-inertia-facts.toml";
    let heavy = flexlink_log_with(&dir, scenario, "hub_inertia_kgm2 = 1.6198e-4", "hub_inertia_kgm2 = 1.8e-2");
    let windows = |t: &Target| {
        flexlink::studies::calibrate::assess(t, &[], Span::ALL, 0.5, Span::ALL).unwrap().windows_hub_angle_rms_rad
    };
    let w = windows(&heavy);
    eprintln!("windows at the truth, heavy hub: {w:.5} rad");
    assert!(w < 0.004, "{w}");
    let light = flexlink_log_with(&dir, scenario, "", "");
    let w = windows(&light);
    eprintln!("windows at the truth, the rig's light hub: {w:.5} rad");
    assert!(w < 0.02, "{w}");
    let refused = law_commands(&light, &[]).unwrap_err().to_string();
    assert!(refused.contains("truth.toml") && refused.contains("sensor loop"), "{refused}");
}

/// The spectral term recovers a hub inertia the time-domain cost alone does not. The truth: the
/// shipped two-inertia rig (`paper-as-run-intelligent-two-inertia.toml`, the real log's clock,
/// noise on) with a hub 7.5x heavier (8e-4 kg m^2), a 6-ms drive lag, and an amplifier offset of
/// +0.15 u where the fitted scenario keeps its -0.06 u: a model error the fit cannot take up, as on
/// a real rig. Fitted closed loop from the same box, the hub inertia, the drive's gain, damping
/// and lag free: the time-domain cost alone ends at a hub 5-10x too light whose loop chatters near
/// 30 Hz (the log: 15 Hz); with the spectral term over 4-10 s the hub inertia and the lag come
/// back within 10% and the chatter's peak within 3%.
#[test]
fn the_spectral_term_recovers_a_hub_inertia_the_time_domain_cost_does_not() {
    let (_scratch, dir) = common::scratch("cal-spectral");
    let root = common::root();
    let shipped = root.join("scenarios/paper-as-run-intelligent-two-inertia.toml");
    let text = std::fs::read_to_string(&shipped).unwrap().replace("../", &format!("{}/", root.display()));
    let fitted = dir.join("fitted.toml");
    std::fs::write(&fitted, &text).unwrap();
    let o = |k: &str, v: &str| flexlink::closed_loop::overrides::Override::parse(&format!("{k}={v}")).unwrap();
    let truth = [
        o("model.beam.hub_inertia_kgm2", "8e-4"),
        o("actuator.drive.lag_secs", "6e-3"),
        o("actuator.offset_u", "0.15"),
        o("seed", "7"),
    ];
    let loaded = flexlink::io::scenario_file::load_with(&fitted, &truth).unwrap();
    let log = dir.join("made.csv");
    let mut csv = CsvRecorder::create(&log, Existing::Replace).unwrap();
    run(&loaded, &mut [&mut csv], Hooks::default()).unwrap();
    csv.finish().unwrap();
    let fit = vec![
        "model.beam.hub_inertia_kgm2=0.5e-4..2e-3".parse::<FitParam>().unwrap(),
        "actuator.drive.gain_nm_per_u=0.05..0.14".parse::<FitParam>().unwrap(),
        "actuator.drive.damping_nms_per_rad=0.01..0.04".parse::<FitParam>().unwrap(),
        "actuator.drive.lag_secs=1e-3..1e-2".parse::<FitParam>().unwrap(),
    ];
    let span = Span { from_secs: 4.0, to_secs: 10.0 };
    let fit_with = |spectral_weight: f64| {
        let options = Options {
            cost: CostKind::ClosedLoop,
            draws: 0,
            spectral_weight,
            chatter_span: Some(span),
            ..Options::default()
        };
        let target = Target::load(&fitted, &log).unwrap();
        calibrate(&[target], &fit, &[], &options, &Default::default(), &|_, _| {}).unwrap()
    };
    let report = |name: &str, c: &flexlink::studies::calibrate::Calibration| {
        let f = &c.targets[0];
        eprintln!(
            "{name}: J_h {:.3e}, lag {:.2} ms; chatter peak {:.2} Hz (log {:.2})",
            c.params[0].value,
            1e3 * c.params[3].value,
            f.chatter_peak_hz_sim.unwrap(),
            f.chatter_peak_hz_log.unwrap()
        );
        (c.params[0].value, c.params[3].value, f.chatter_peak_hz_sim.unwrap() / f.chatter_peak_hz_log.unwrap())
    };
    let (j_time, _, _) = report("time domain alone", &fit_with(0.0));
    let (j, lag, peak) = report("with the spectral term", &fit_with(1.0));
    assert!(j_time < 8e-4 / 3.0, "time domain alone: J_h = {j_time}");
    assert!((j / 8e-4 - 1.0).abs() < 0.1, "with the spectral term: J_h = {j}");
    assert!((lag / 6e-3 - 1.0).abs() < 0.1, "with the spectral term: lag = {lag}");
    assert!((peak - 1.0).abs() < 0.03, "with the spectral term: peak ratio {peak}");
}
