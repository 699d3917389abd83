//! The rig's estimator chain (`estimators::SensorLoop`: a 2-ms loop of its own, the slipped-RK4
//! filters, the tanh observer) against the authors' logs (docs/rig-estimators.md).
//!
//! Column 3 of a log is the angle after the rig's filter, read by the ~1 kHz control rows from the
//! latest completed sensor step (at `phase + k 2 ms` on the log's clock). Taking, for each sensor
//! step, the column-3 value its rows show, and stepping the observer and the acceleration filter
//! once per step, gives columns 6 (velocity) and 8 (acceleration). Now and then a row shows one
//! column of a neighbouring step (a torn read, the control loop reading while the sensor loop
//! writes): a step's first row still the step before, or its last row already the next one
//! ([`angles_per_step`] tells them apart). Taking every step's first row's angle puts 1.4% of the
//! velocity's range of RMS error into the intelligent log instead of 0.17%, its last row's 0.49%
//! into the adaptive log instead of 0.15%. About 9% of the sensor steps were read by no row (the
//! rows are irregular and stall up to 12 ms); their angle is interpolated.

mod common;

use flexlink::io::runlog::read_log;
use flexlink_controller::estimators::{FilterStep, SensorLoop, SensorLoopParams, StepFilter};

const H: f64 = 0.002;

/// A log's columns and its sensor loop's phase on its clock (s).
fn log(name: &str) -> (flexlink::closed_loop::runlog::RunLog, f64) {
    let path = common::root().join("data/paper-logs").join(name);
    let log = read_log(&std::fs::read_to_string(&path).unwrap(), name).unwrap();
    let phase = if name.contains("int") { 1.483e-3 } else { 1.683e-3 };
    (log, phase)
}

/// The sensor step each row read.
fn steps(t: &[f64], phase: f64) -> Vec<i64> {
    t.iter().map(|t| ((t - phase) / H).floor() as i64).collect()
}

/// Per sensor step from the first to the last a row read: the column-3 angle its rows show,
/// interpolated over the steps no row read. A torn read (a row whose angle is already the next
/// step's, or still the previous one's) sits at a step's first or last row: a value a middle row
/// shows is the step's own; where a step has no middle row and its rows disagree, a value that a
/// neighbouring step's middle rows show is the torn one; otherwise the last row's.
fn angles_per_step(log: &flexlink::closed_loop::runlog::RunLog, k: &[i64]) -> (i64, Vec<f64>) {
    let (k0, k1) = (k[0], *k.last().unwrap());
    let n = (k1 - k0 + 1) as usize;
    let mut rows: Vec<Vec<f64>> = vec![Vec::new(); n];
    for (i, &kk) in k.iter().enumerate() {
        rows[(kk - k0) as usize].push(log.hub_angle_rad[i]);
    }
    let middle: Vec<Option<f64>> = rows.iter().map(|r| (r.len() >= 3).then(|| r[1])).collect();
    let seen: Vec<Option<f64>> = (0..n)
        .map(|j| {
            let last = *rows[j].last()?;
            if rows[j].iter().all(|&v| v == last) {
                return Some(last);
            }
            if let Some(v) = middle[j] {
                return Some(v);
            }
            let neighbour = |v: f64| (j > 0 && middle[j - 1] == Some(v)) || (j + 1 < n && middle[j + 1] == Some(v));
            let own: Vec<f64> = rows[j].iter().copied().filter(|&v| !neighbour(v)).collect();
            Some(if own.len() == 1 { own[0] } else { last })
        })
        .collect();
    let known: Vec<(usize, f64)> = seen.iter().enumerate().filter_map(|(j, v)| v.map(|v| (j, v))).collect();
    let mut x = vec![0.0; n];
    for w in known.windows(2) {
        let ((a, va), (b, vb)) = (w[0], w[1]);
        for (j, xj) in x.iter_mut().enumerate().take(b + 1).skip(a) {
            *xj = va + (vb - va) * (j - a) as f64 / (b - a) as f64;
        }
    }
    (k0, x)
}

/// A column's range, max - min.
fn range(col: &[f64]) -> f64 {
    let (lo, hi) = col.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    hi - lo
}

/// RMS of `e` as a share of `col`'s range.
fn rms_share(e: &[f64], col: &[f64]) -> f64 {
    (e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64).sqrt() / range(col)
}

fn median_share(e: &[f64], col: &[f64]) -> f64 {
    let mut a: Vec<f64> = e.iter().map(|v| v.abs()).collect();
    a.sort_by(f64::total_cmp);
    a[a.len() / 2] / range(col)
}

/// The chain's velocity and acceleration at each row (the step it read), from column 3.
fn chain_on_log(log: &flexlink::closed_loop::runlog::RunLog, phase: f64) -> (Vec<f64>, Vec<f64>) {
    let k = steps(&log.time_s, phase);
    let (k0, x) = angles_per_step(log, &k);
    let mut chain = SensorLoop::<f64>::new(&SensorLoopParams::default());
    let out: Vec<_> = x.iter().map(|&xf| chain.step_filtered(xf, 0.0)).collect();
    let at = |i: usize| out[(k[i] - k0) as usize];
    (
        (0..log.time_s.len()).map(|i| at(i).theta_dot_radps).collect(),
        (0..log.time_s.len()).map(|i| at(i).theta_ddot_radps2).collect(),
    )
}

/// The filter the rig's VIs step: at rest the angle closes on the encoder by `1 - g` per 2-ms step,
/// 0.969545 for the slipped RK4 at 15 /s against 0.970446 for the exact step (the logs: 0.969541).
#[test]
fn the_slipped_rk4_step_is_e_to_the_z_minus_one() {
    let z: f64 = 15.0 * H;
    let g = FilterStep::SlippedRk4.gain(z);
    assert!((g - z.exp_m1()).abs() < 1e-8, "{g}");
    assert!((1.0 - g - 0.969545).abs() < 1e-6, "{}", 1.0 - g);
    assert!((1.0 - FilterStep::Exact.gain(z) - 0.970446).abs() < 1e-6);
    // The same, stepped.
    let mut f = StepFilter::<f64>::new(15.0, H, FilterStep::SlippedRk4);
    f.update(0.0);
    let y1 = f.update(1.0);
    let y2 = f.update(1.0);
    assert!(((1.0 - y2) / (1.0 - y1) - 0.969545).abs() < 1e-6);
}

/// Columns 6 and 8 of both logs from column 3 alone, over every row: the RMS error below 0.5% of
/// the column's range, the median below 0.05%. The dirty derivatives the
/// as-run scenarios use instead (100 rad/s, then 4.7 rad/s, on the rows' clock) are at least 20
/// times further off in the median.
#[test]
fn the_chain_gives_the_logged_velocity_and_acceleration() {
    for name in ["results_int.txt", "results_ada.txt"] {
        let (log, phase) = log(name);
        let (vel, acc) = chain_on_log(&log, phase);
        let ev: Vec<f64> = log.hub_rate_est_radps.as_deref().unwrap().iter().zip(&vel).map(|(a, b)| a - b).collect();
        let ea: Vec<f64> = log.hub_accel_est_radps2.as_deref().unwrap().iter().zip(&acc).map(|(a, b)| a - b).collect();
        let shares = [
            rms_share(&ev, log.hub_rate_est_radps.as_deref().unwrap()),
            rms_share(&ea, log.hub_accel_est_radps2.as_deref().unwrap()),
            median_share(&ev, log.hub_rate_est_radps.as_deref().unwrap()),
            median_share(&ea, log.hub_accel_est_radps2.as_deref().unwrap()),
        ];
        eprintln!(
            "{name}: RMS error / range: velocity {:.3}%, acceleration {:.3}%; median |error| / range: {:.4}%, {:.4}%",
            100.0 * shares[0],
            100.0 * shares[1],
            100.0 * shares[2],
            100.0 * shares[3]
        );
        assert!(shares[0] < 5e-3 && shares[1] < 5e-3, "{name}: {shares:?}");
        assert!(shares[2] < 5e-4 && shares[3] < 5e-4, "{name}: {shares:?}");
        // The dirty derivatives on the rows' clock.
        use flexlink_controller::estimators::FilteredDerivative;
        let (mut d1, mut d2) = (FilteredDerivative::<f64>::new(100.0), FilteredDerivative::<f64>::new(4.7));
        let mut last = log.time_s[0];
        let (mut dv, mut da) = (Vec::new(), Vec::new());
        for (i, &t) in log.time_s.iter().enumerate() {
            let v = d1.update(log.hub_angle_rad[i], t - last);
            dv.push(log.hub_rate_est_radps.as_deref().unwrap()[i] - v);
            da.push(log.hub_accel_est_radps2.as_deref().unwrap()[i] - d2.update(v, t - last));
            last = t;
        }
        let (mv, ma) = (
            median_share(&dv, log.hub_rate_est_radps.as_deref().unwrap()),
            median_share(&da, log.hub_accel_est_radps2.as_deref().unwrap()),
        );
        eprintln!(
            "{name}: dirty derivatives' RMS error / range: velocity {:.3}%, acceleration {:.3}%; median {:.3}%, {:.3}%",
            100.0 * rms_share(&dv, log.hub_rate_est_radps.as_deref().unwrap()),
            100.0 * rms_share(&da, log.hub_accel_est_radps2.as_deref().unwrap()),
            100.0 * mv,
            100.0 * ma
        );
        assert!(mv > 20.0 * shares[2] && ma > 20.0 * shares[3], "{name}: {mv} {ma}");
    }
}

fn correlation(a: &[f64], b: &[f64]) -> (f64, f64) {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    (cov / (va * vb).sqrt(), cov / va)
}

/// The law of a shipped scenario alone on a log's rows: angle (column 3) and tip acceleration
/// (column 9) as logged, velocity and acceleration as given, the rows' own sample times, the
/// scenario's reference and command limit.
fn law_on_log(scenario: &str, log: &flexlink::closed_loop::runlog::RunLog, vel: &[f64], acc: &[f64]) -> Vec<f64> {
    use flexlink::closed_loop::controllers::ControllerSpec;
    use flexlink_controller::smc::{AdaptiveSmc, Intelligent};
    use flexlink_controller::{Estimates, Reference};
    let loaded = flexlink::io::scenario_file::load(&common::root().join("scenarios").join(scenario)).unwrap();
    type Law = Box<dyn FnMut(&Estimates<f64>, &Reference<f64>) -> f64>;
    let (mut law, params): (Law, _) = match loaded.scenario.controller {
        ControllerSpec::Intelligent(p) => {
            let mut c = Intelligent::<f64, 7>::intelligent(p).unwrap();
            (Box::new(move |e, r| c.law(e, r).0), p)
        }
        ControllerSpec::Adaptive(p) => {
            let mut c = AdaptiveSmc::<f64>::adaptive(p).unwrap();
            (Box::new(move |e, r| c.law(e, r).0), p)
        }
        ControllerSpec::Pid(_) | ControllerSpec::OpenLoop(_) => {
            unreachable!("the as-run scenarios run the paper's laws")
        }
    };
    let (lo, hi) = params.u_limit.map_or((f64::NEG_INFINITY, f64::INFINITY), |l| l.bounds());
    (0..log.time_s.len())
        .map(|i| {
            let est = Estimates {
                dt_secs: if i == 0 { 0.0 } else { log.time_s[i] - log.time_s[i - 1] },
                theta_rad: log.hub_angle_rad[i],
                theta_dot_radps: vel[i],
                theta_ddot_radps2: acc[i],
                tip_accel_mps2: log.tip_accel_mps2(i, params.estimator.link_length_m).unwrap(),
                ..Estimates::default()
            };
            law(&est, &loaded.scenario.reference.sample::<f64>(log.time_s[i])).clamp(lo, hi)
        })
        .collect()
}

/// The shipped as-run laws (the law the logs reveal) fed each log's angle and tip acceleration, on
/// the log's own clock (column 2 is the reference there), give the logged command (column 10) with
/// correlation >= 0.997 (intelligent) and >= 0.9998 (adaptive) fed the rig's own logged estimates
/// (columns 6 and 8). Fed the chain's estimates instead: the same floors (measured 0.99724 /
/// 0.99982; a chain fed every step's last row's angle, torn or not, gives the adaptive law 0.99943:
/// it integrates `s`). Column 9 enters as the law's `a` (the paper's logs hold the tip acceleration
/// over the arm, rad/s^2): read as m/s^2 it would be divided by the arm once more, and the
/// correlations fall to 0.905 / 0.935.
#[test]
fn the_as_run_laws_see_the_same_through_the_chain_as_through_the_rig() {
    for (name, scenario, chain_floor, rig_floor) in [
        ("results_int.txt", "paper-as-run-intelligent.toml", 0.997, 0.997),
        ("results_ada.txt", "paper-as-run-adaptive.toml", 0.9998, 0.9998),
    ] {
        let (log, phase) = log(name);
        let (vel, acc) = chain_on_log(&log, phase);
        let through_chain = law_on_log(scenario, &log, &vel, &acc);
        let through_rig = law_on_log(
            scenario,
            &log,
            log.hub_rate_est_radps.as_deref().unwrap(),
            log.hub_accel_est_radps2.as_deref().unwrap(),
        );
        let (same, _) = correlation(&through_chain, &through_rig);
        let (chain, slope) = correlation(&through_chain, &log.command_u);
        let (rig, _) = correlation(&through_rig, &log.command_u);
        eprintln!(
            "{name}: {scenario}'s law against column 10: through the chain correlation {chain:.5} (slope {slope:.3}), through the logged estimates {rig:.5}; the two commands {same:.6}"
        );
        assert!(same > 0.999, "{name}: {same}");
        assert!(chain >= chain_floor && rig >= rig_floor, "{name}: {chain} {rig}");
        // The rig's reference is the paper's on the log's own clock: column 2 is it to the log's 6 decimals
        // (5e-7 rad, and 5e-7 s of time at up to 2.5 rad/s).
        let reference = flexlink::io::scenario_file::load(&common::root().join("scenarios").join(scenario))
            .unwrap()
            .scenario
            .reference;
        let off = (0..log.time_s.len())
            .map(|i| (reference.sample::<f64>(log.time_s[i]).pos_rad - log.reference_rad.as_deref().unwrap()[i]).abs())
            .fold(0.0, f64::max);
        assert!(off < 2e-6, "{name}: column 2 is {off} rad from the reference at the log's time");
    }
}

/// In a controller: the estimates change only when a sensor step falls due (every 2 ms at the
/// phase, whatever the control clock), equal those of the loop stepped by hand on the latest
/// measurement, and a scenario names the loop as `hub = { kind = "sensor-loop", ... }`; a phase
/// outside the period and a filter rate whose step diverges are refused by name.
#[test]
fn a_controller_reads_the_latest_completed_sensor_step() {
    use flexlink_controller::estimators::HubDifferentiator;
    use flexlink_controller::pid::{HubPid, PidParams};
    use flexlink_controller::{Controller, Measurement, Trajectory};
    let lp = SensorLoopParams { phase_secs: 0.0015, ..SensorLoopParams::default() };
    let mut p = PidParams::default();
    p.estimator.hub = HubDifferentiator::SensorLoop(lp);
    let mut c = HubPid::<f64>::new(p).unwrap();
    let mut by_hand = SensorLoop::<f64>::new(&lp);
    let (mut next_step_us, mut last) = (1500u64, None);
    // An irregular ~1.1 kHz clock over 50 ms.
    let mut t_us = 0u64;
    for i in 0..55u64 {
        let angle = 0.3 * (t_us as f64 * 1e-6 * 6.0).sin();
        let m =
            Measurement { timestamp_us: t_us, hub_angle_rad: angle, tip_accel_mps2: 0.1, link_deflection_rad: None };
        let e = c.step(&m, &Trajectory::PAPER.sample::<f64>(t_us as f64 * 1e-6)).terms.estimates;
        let mut stepped = false;
        while next_step_us <= t_us {
            by_hand.step(angle, 0.1);
            next_step_us += 2000;
            stepped = true;
        }
        if next_step_us > 1500 {
            assert_eq!(e.theta_dot_radps, by_hand.last.theta_dot_radps, "at {t_us} us");
            assert_eq!(e.theta_rad, by_hand.last.theta_rad);
        } else {
            assert_eq!((e.theta_rad, e.theta_dot_radps), (angle, 0.0), "at {t_us} us");
        }
        // Between sensor steps the law sees the same step (before the first, the raw angle).
        if let (Some((th, v, a)), false, true) = (last, stepped, next_step_us > 1500) {
            assert_eq!((th, v, a), (e.theta_rad, e.theta_dot_radps, e.theta_ddot_radps2), "at {t_us} us");
        }
        last = Some((e.theta_rad, e.theta_dot_radps, e.theta_ddot_radps2));
        t_us += 700 + 350 * (i % 3);
    }
    let text = r#"
duration_secs = 0.2
[model]
urdf = "models/steel-strip-n4.urdf"
[physics]
backend = "lumped"
[controller]
kind = "pid"
[controller.estimator]
hub = { kind = "sensor-loop", phase_secs = 0.001483, filter_step = "slipped-rk4" }
"#;
    let root = common::root();
    let l = flexlink::io::scenario_file::from_text(text, &root.join("s.toml"), &root).unwrap();
    let s = flexlink::closed_loop::run::run(&l, &mut [], flexlink::closed_loop::run::Hooks::default()).unwrap().summary;
    assert!(s.itae.is_finite() && s.samples > 200);
    let bad = text.replace("phase_secs = 0.001483", "phase_secs = 0.003");
    let e = flexlink::io::scenario_file::from_text(&bad, &root.join("s.toml"), &root).unwrap_err().to_string();
    assert!(e.contains("controller.estimator.hub.phase_secs") && e.contains("below the period"), "{e}");
    // A filter the rig's fixed step cannot run: at 1000 /s and 2 ms the slipped RK4's gain is 6.
    let bad = text.replace("phase_secs = 0.001483,", "phase_secs = 0.001483, tip_filter_per_s = 1000.0,");
    let e = flexlink::io::scenario_file::from_text(&bad, &root.join("s.toml"), &root).unwrap_err().to_string();
    assert!(e.contains("controller.estimator.hub.tip_filter_per_s") && e.contains("diverge"), "{e}");
    let fine = text.replace("phase_secs = 0.001483,", "phase_secs = 0.001483, tip_filter_per_s = 500.0,");
    assert!(flexlink::io::scenario_file::from_text(&fine, &root.join("s.toml"), &root).is_ok());
}
