//! The paper's published rig logs in `data/paper-logs/`: unchanged copies, readable, and replayable
//! as a run's clock.

mod common;
use common::root;

use std::path::Path;

use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::io::runlog::read_run;
use flexlink::io::scenario_file::from_text;
use sha2::{Digest, Sha256};

#[test]
fn the_logs_are_the_published_ones() {
    // data/paper-logs/README.md gives the checksums of the authors' files; the rows and the ITAE
    // of each log from its own columns are those data/paper-logs/README.md states.
    for (file, sha, rows, itae) in [
        ("results_int.txt", "21cf9e0ba57b3f48c1f99ccd661393d46d6c9a44693662c19f04397d8fa7e014", 9280, 3.441),
        ("results_ada.txt", "7d90286544f978a80315cc25e3cbf8b75b3c80971bbb57151d9056eff87bcd0b", 10166, 8.196),
    ] {
        let path = root().join("data/paper-logs").join(file);
        let bytes = std::fs::read(&path).unwrap();
        let got: String = Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(got, sha, "{file} differs from the published log");
        let log = read_run(&path).unwrap();
        assert_eq!(log.time_s.len(), rows);
        assert!((log.itae().unwrap() - itae).abs() < 5e-4, "{file}: ITAE {:?}", log.itae());
    }
}

#[test]
fn a_scenario_replays_a_logs_clock() {
    // `timing.replay_log` puts the control samples at the log's own times, from 0, and ends the
    // run at the last one.
    let dir = root().join("scenarios");
    let text =
        "duration_secs = 20.0\n[model]\nurdf = \"../models/steel-strip-n4.urdf\"\n[physics]\nbackend = \"lumped\"\n\
                [timing]\nreplay_log = \"../data/paper-logs/results_int.txt\"\n[controller]\nkind = \"pid\"\n";
    let loaded = from_text(text, Path::new("replay.toml"), &dir).unwrap();
    let log = read_run(&root().join("data/paper-logs/results_int.txt")).unwrap();
    let times = loaded.sample_times_secs.as_ref().unwrap();
    assert_eq!(times.len(), log.time_s.len());
    assert_eq!(times[0], 0.0);
    assert!((loaded.scenario.duration_secs - (log.time_s[log.time_s.len() - 1] - log.time_s[0])).abs() < 1e-12);
    let s = run(&loaded, &mut [], Hooks::default()).unwrap().summary;
    assert_eq!(s.samples as usize, log.time_s.len());
    assert!((s.sim_secs - loaded.scenario.duration_secs).abs() < 1e-6, "{}", s.sim_secs);
    // A missing log is refused at load, naming the key.
    let bad = text.replace("results_int.txt", "nope.txt");
    let e = from_text(&bad, Path::new("replay.toml"), &dir).unwrap_err().to_string();
    assert!(e.contains("timing.replay_log") && e.contains("nope.txt"), "{e}");
}

/// the shipped as-run scenarios (calibrated jointly on both logs, docs/calibration.md) run on the logs' own clocks and stay within the trace errors measured
/// when they were fitted: hub angle 0.0279 / 0.0195 rad RMS, ITAE as logged -5.4% / -3.5%.
#[test]
fn the_shipped_as_run_scenarios_stay_within_their_measured_trace_errors() {
    use flexlink::closed_loop::runlog::RunLog;
    use flexlink::io::scenario_file::load;
    for (k, log, rms_max, itae_tol) in
        [("intelligent", "results_int.txt", 0.030, 0.07), ("adaptive", "results_ada.txt", 0.021, 0.05)]
    {
        let l = load(&root().join(format!("scenarios/paper-as-run-{k}.toml"))).unwrap();
        assert!(l.sample_times_secs.is_some(), "{k}: the shipped scenario replays its log's clock");
        let mut rec = RunLog::default();
        run(&l, &mut [&mut rec], Hooks::default()).unwrap();
        let logged = read_run(&root().join("data/paper-logs").join(log)).unwrap();
        let c = flexlink::studies::compare::compare(&rec, &logged, k, log, flexlink::closed_loop::metrics::Span::ALL)
            .unwrap();
        assert!(c.hub_angle_rms_diff_rad < rms_max, "{k}: hub angle RMS {} rad", c.hub_angle_rms_diff_rad);
        assert!(
            (c.itae_a.unwrap() / c.itae_b.unwrap() - 1.0).abs() < itae_tol,
            "{k}: ITAE {} against {}",
            c.itae_a.unwrap(),
            c.itae_b.unwrap()
        );
    }
}

/// a short cross-validation on the real logs. The drive gain and Coulomb
/// friction fitted by the windows cost on the first 5 s of the adaptive log (the other values from
/// the facts), then the intelligent experiment predicted, closed loop, over its whole log.
/// Measured: gain 8.50, Coulomb 7.00 (the box's lower end: the plant-alone windows want less
/// friction than the closed loop shows, docs/calibration.md); the intelligent log
/// predicted within 0.120 rad RMS closed loop (0.037 rad plant alone in windows), ITAE 2.90 against
/// 3.44. The bounds below are those figures with a margin: a prediction that gets worse fails.
#[test]
fn a_short_cross_validation_on_the_real_logs() {
    use flexlink::studies::calibrate::{calibrate, CostKind, FitParam, Options, Span, Target};
    let s = |k: &str, log: &str| {
        Target::load(
            &root().join(format!("scenarios/paper-as-run-{k}-facts.toml")),
            &root().join("data/paper-logs").join(log),
        )
        .unwrap()
    };
    let fit = vec![
        "actuator.drive.gain_nm_per_u=7.5..12".parse::<FitParam>().unwrap(),
        "actuator.friction.coulomb_nm=7..13".parse::<FitParam>().unwrap(),
    ];
    let options = Options {
        cost: CostKind::Windows(0.5),
        starts: 3,
        max_evals: 200,
        fit_span: "..5".parse::<Span>().unwrap(),
        draws: 0,
        ..Options::default()
    };
    let c = calibrate(
        &[s("adaptive", "results_ada.txt")],
        &fit,
        &[s("intelligent", "results_int.txt")],
        &options,
        &Default::default(),
        &|_, _| {},
    )
    .unwrap();
    let v = &c.validations[0];
    assert!(v.hub_angle_rms_rad < 0.14, "{:?} {v:?}", c.params);
    assert!(v.windows_hub_angle_rms_rad < 0.042, "{:?} {v:?}", c.params);
    assert!((v.itae_sim.unwrap() / v.itae_log.unwrap() - 1.0).abs() < 0.22, "{:?} {v:?}", c.params);
}

/// The logs' columns are aligned in time: the as-run laws, fed each log's own angle and tip
/// acceleration (the inputs after the rig's filters, so with flexlink's input filters off),
/// reproduce its command best at no shift (adaptive) or a few samples (intelligent: 6, about 6 ms),
/// and its velocity estimate within 5 samples; shifts of up to 200 samples either way were tried.
/// So the 45-68 ms command-to-angle lag the plant-alone (windows) residuals ask for is in the rig,
/// not in how the log was written. Measured RMS differences at the best shift: command 0.66 / 1.05
/// against a spread of 1.9, velocity 0.14 / 0.19 rad/s against 1.5 / 2.1. Through these dirty
/// derivatives the law gives the logged command at 0.89 / 0.84 times (correlation 0.98 / 0.97,
/// printed with `--nocapture`); through the rig's own estimator chain at 0.997 / 0.999
/// (`tests/rig_chain.rs`).
#[test]
fn the_logged_command_follows_the_logged_angle_without_a_shift() {
    use flexlink::closed_loop::controllers::build_controller;
    use flexlink::io::scenario_file::load;
    use flexlink_controller::Measurement;
    for (name, log, most) in [("intelligent", "results_int.txt", 10), ("adaptive", "results_ada.txt", 10)] {
        let l = load(&root().join(format!("scenarios/paper-as-run-{name}.toml"))).unwrap();
        let mut spec = l.scenario.controller;
        spec.estimator_mut().hub_filter_secs = 0.0;
        spec.estimator_mut().accel_filter_secs = 0.0;
        let mut c = build_controller::<f64>(&spec).unwrap();
        let r = read_run(&root().join("data/paper-logs").join(log)).unwrap();
        let (mut u, mut vel) = (vec![], vec![]);
        for i in 0..r.time_s.len() {
            let t = r.time_s[i] - r.time_s[0];
            let m = Measurement {
                timestamp_us: (t * 1e6).round() as u64,
                hub_angle_rad: r.hub_angle_rad[i],
                tip_accel_mps2: r.tip_accel_mps2(i, spec.estimator().link_length_m).unwrap(),
                link_deflection_rad: None,
            };
            let cmd = c.step(&m, &l.scenario.reference.sample::<f64>(t));
            u.push(cmd.u);
            vel.push(cmd.terms.estimates.theta_dot_radps);
        }
        // RMS difference with the log shifted by `lag` samples, over the samples 1 s in from either end.
        let n = u.len();
        let diff = |a: &[f64], b: &[f64], lag: i64| {
            let range = 1000..n - 1000;
            let k = range.len() as f64;
            (range.map(|i| (a[i] - b[(i as i64 + lag) as usize]).powi(2)).sum::<f64>() / k).sqrt()
        };
        let best = |a: &[f64], b: &[f64]| {
            (-200i64..=200).map(|lag| (lag, diff(a, b, lag))).min_by(|x, y| x.1.total_cmp(&y.1)).unwrap()
        };
        let (lag_u, e_u) = best(&u, &r.command_u);
        let (lag_v, e_v) = best(&vel, r.hub_rate_est_radps.as_deref().unwrap());
        // How much of the logged command the law gives: the logged command against the law's by least
        // squares over 1-9 s (slope, offset), and the mean difference over each second.
        let range: Vec<usize> =
            (0..n).filter(|&i| r.time_s[i] - r.time_s[0] > 1.0 && r.time_s[i] - r.time_s[0] < 9.0).collect();
        let k = range.len() as f64;
        let (mx, my) =
            (range.iter().map(|&i| u[i]).sum::<f64>() / k, range.iter().map(|&i| r.command_u[i]).sum::<f64>() / k);
        let sxy: f64 = range.iter().map(|&i| (u[i] - mx) * (r.command_u[i] - my)).sum();
        let sxx: f64 = range.iter().map(|&i| (u[i] - mx).powi(2)).sum();
        let syy: f64 = range.iter().map(|&i| (r.command_u[i] - my).powi(2)).sum();
        let slope = sxy / sxx;
        let per_second: Vec<String> = (0..10)
            .map(|sec| {
                let idx: Vec<usize> = (0..n).filter(|&i| ((r.time_s[i] - r.time_s[0]) as usize) == sec).collect();
                format!("{:+.2}", idx.iter().map(|&i| r.command_u[i] - u[i]).sum::<f64>() / idx.len().max(1) as f64)
            })
            .collect();
        println!(
            "{name}: command best at {lag_u} samples ({e_u:.3}), velocity at {lag_v} ({e_v:.3}); logged = {slope:.3} law {:+.3}, \
             correlation {:.3}; logged - law per second: {}",
            my - slope * mx,
            sxy / (sxx * syy).sqrt(),
            per_second.join(" ")
        );
        assert!(lag_u.abs() <= most && lag_v.abs() <= most, "{name}: command {lag_u}, velocity {lag_v} samples");
        assert!(e_u < 0.6 * 1.9 && e_v < 0.2 * 1.45, "{name}: {e_u}, {e_v}");
    }
}
