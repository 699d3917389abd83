//! Properties over seeded random inputs, and the closed loop on an ideal plant.

mod common;
use common::{IdealPlant, Rng};
use flexlink_controller::pid::{HubPid, PidParams};
use flexlink_controller::smc::{AdaptiveSmc, Intelligent, SmcParams};
use flexlink_controller::{Controller, Measurement, Real, Reference, Reject, Status, Trajectory};

fn random_inputs(seed: u64, n: usize) -> Vec<(Measurement<f64>, Reference<f64>)> {
    let mut rng = Rng(seed);
    let mut t_us = 0u64;
    (0..n)
        .map(|_| {
            t_us += (rng.uniform(300.0, 3000.0)) as u64;
            let m = Measurement {
                timestamp_us: t_us,
                hub_angle_rad: rng.uniform(-3.0, 3.0),
                tip_accel_mps2: rng.uniform(-40.0, 40.0),
                link_deflection_rad: None,
            };
            let r = Reference {
                pos_rad: rng.uniform(-1.0, 1.0),
                vel_radps: rng.uniform(-3.0, 3.0),
                acc_radps2: rng.uniform(-10.0, 10.0),
                jerk_radps3: rng.uniform(-30.0, 30.0),
            };
            (m, r)
        })
        .collect()
}

fn all_controllers() -> Vec<Box<dyn Controller<f64>>> {
    vec![
        Box::new(Intelligent::<f64, 7>::intelligent(SmcParams::default()).unwrap()),
        Box::new(AdaptiveSmc::<f64>::adaptive(SmcParams::default()).unwrap()),
        Box::new(HubPid::<f64>::new(PidParams::default()).unwrap()),
    ]
}

/// Bounded inputs (angles within 3 rad, accelerations within 40 m/s^2, 2000 samples) give finite
/// output, and with a command limit the output never leaves it.
#[test]
fn bounded_inputs_give_bounded_finite_output() {
    for seed in 0..20 {
        let inputs = random_inputs(seed, 2000);
        for mut c in all_controllers() {
            for (m, r) in &inputs {
                let cmd = c.step(m, r);
                assert!(cmd.u.is_finite() && cmd.terms.s.is_finite(), "seed {seed}: {cmd:?}");
                assert!(cmd.u.abs() < 1e6, "seed {seed}: {}", cmd.u);
            }
        }
        let mut limited = Intelligent::<f64, 7>::intelligent(SmcParams {
            u_limit: Some(flexlink_controller::CommandLimit::Symmetric(3.0)),
            ..SmcParams::default()
        })
        .unwrap();
        for (m, r) in &inputs {
            let cmd = limited.step(m, r);
            assert!(cmd.u.abs() <= 3.0);
            assert_eq!(cmd.saturated, cmd.u_unlimited.abs() > 3.0);
        }
    }
}

/// Mirrored inputs (-theta, -a, -theta_d and its derivatives) give the mirrored command: the laws,
/// the differentiators, the symmetric published neurons and the estimators are all odd.
#[test]
fn mirrored_inputs_give_the_mirrored_response() {
    for seed in 0..10 {
        let inputs = random_inputs(100 + seed, 1000);
        for (mut a, mut b) in all_controllers().into_iter().zip(all_controllers()) {
            for (m, r) in &inputs {
                let mm = Measurement { hub_angle_rad: -m.hub_angle_rad, tip_accel_mps2: -m.tip_accel_mps2, ..*m };
                let mr = Reference {
                    pos_rad: -r.pos_rad,
                    vel_radps: -r.vel_radps,
                    acc_radps2: -r.acc_radps2,
                    jerk_radps3: -r.jerk_radps3,
                };
                let (ua, ub) = (a.step(m, r).u, b.step(&mm, &mr).u);
                assert!((ua + ub).abs() <= 1e-9 * ua.abs().max(1.0), "seed {seed}: {ua} vs {ub}");
            }
        }
    }
}

/// A NaN or infinite sample, a stale timestamp or a NaN reference is refused: the command says so,
/// repeats the last good output, and the controller carries on with the next good sample as if the
/// bad one had never come.
#[test]
fn non_finite_input_is_refused_and_never_reaches_the_output() {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for mut c in all_controllers() {
        let inputs = random_inputs(7, 400);
        let mut last_u = 0.0;
        for (k, (m, r)) in inputs.iter().enumerate() {
            if k % 37 == 5 {
                for v in bad {
                    let cmd = c.step(&Measurement { hub_angle_rad: v, ..*m }, r);
                    assert_eq!(cmd.status, Status::Rejected(Reject::NonFiniteMeasurement));
                    assert_eq!(cmd.u, last_u);
                    let cmd = c.step(&Measurement { tip_accel_mps2: v, ..*m }, r);
                    assert_eq!(cmd.status, Status::Rejected(Reject::NonFiniteMeasurement));
                    let cmd = c.step(m, &Reference { jerk_radps3: v, ..*r });
                    assert_eq!(cmd.status, Status::Rejected(Reject::NonFiniteReference));
                    assert!(cmd.u.is_finite());
                }
            }
            let cmd = c.step(m, r);
            assert_eq!(cmd.status, Status::Ok);
            last_u = cmd.u;
            // The same timestamp again is stale.
            let again = c.step(m, r);
            assert_eq!(again.status, Status::Rejected(Reject::NonMonotonicTime));
            assert_eq!(again.u, last_u);
        }
    }
    // Refused samples leave no trace: the same good samples with and without bad ones interleaved
    // give identical commands.
    let inputs = random_inputs(8, 300);
    let mut clean = Intelligent::<f64, 7>::intelligent(SmcParams::default()).unwrap();
    let mut dirty = Intelligent::<f64, 7>::intelligent(SmcParams::default()).unwrap();
    for (k, (m, r)) in inputs.iter().enumerate() {
        if k % 3 == 0 {
            dirty.step(&Measurement { tip_accel_mps2: f64::NAN, ..*m }, r);
        }
        assert_eq!(clean.step(m, r), dirty.step(m, r));
    }
}

/// Closed loop on the ideal plant of the paper's Lyapunov argument.
fn ideal_loop<F: Real, C: Controller<F>>(c: &mut C, ms_true: f64, duration: f64) -> (Vec<(f64, f64)>, f64, Vec<f64>) {
    let p = SmcParams::default();
    let mut plant = IdealPlant::with_ms(ms_true, p.alpha_a);
    let dt = 1e-3;
    let mut out = Vec::new();
    let mut us = Vec::new();
    let mut itae = 0.0;
    let steps = (duration / dt) as usize;
    for k in 0..=steps {
        let t = k as f64 * dt;
        let r = Trajectory::PAPER.sample::<F>(t);
        // A rigid link: the tip accelerometer reads L theta''.
        let m = Measurement {
            timestamp_us: k as u64 * 1000,
            hub_angle_rad: F::c(plant.x[0]),
            tip_accel_mps2: F::c(0.5 * plant.accel()),
            link_deflection_rad: None,
        };
        let cmd = c.step(&m, &r);
        // s from the true state (alpha_u terms vanish for a rigid link).
        let rf = Trajectory::PAPER.sample::<f64>(t);
        let (e, ed, edd) = (plant.x[0] - rf.pos_rad, plant.x[1] - rf.vel_radps, plant.accel() - rf.acc_radps2);
        let s_true = p.alpha_a * edd + 2.0 * p.lambda_a * ed + p.lambda_a * p.lambda_a * e;
        out.push((t, s_true));
        itae += t * e.abs() * dt;
        us.push(cmd.u.to_f64());
        plant.step(cmd.u.to_f64(), dt);
    }
    (out, itae, us)
}

/// A plant where the paper's assumptions hold, with true `Ms` = 12.5 = `Ms_hat` known: `s`
/// reaches the boundary layer `|s| <= varphi` and stays there (5% margin for the estimators' error).
/// (With a true Ms of 8 the effective switching gain is 0.64 kappa and |s| leaves the layer, to 0.31:
/// the argument needs the known Ms, and so does this test.)
#[test]
fn s_reaches_the_boundary_layer_and_stays_on_an_ideal_plant() {
    let p = SmcParams { alpha_u: 0.0, lambda_u: 0.0, ..SmcParams::default() };
    let ms = 12.5;
    let mut c = Intelligent::<f64, 7>::intelligent(p).unwrap();
    let (s, _, _) = ideal_loop(&mut c, ms, 10.0);
    let reach = s.iter().position(|(_, s)| s.abs() <= p.varphi).expect("s never reached the layer");
    let after = &s[reach..];
    let worst = after.iter().fold(0.0f64, |m, (_, s)| m.max(s.abs()));
    assert!(worst <= 1.05 * p.varphi, "Ms = {ms}: |s| left the layer after t = {:.3} s: max {worst}", s[reach].0);
    assert!(s[reach].0 < 1.0, "Ms = {ms}: reached only at {}", s[reach].0);
}

/// The controller runs in f32 on the device: the f32 and f64 closed loops must agree well enough that
/// no figure a user reports changes: ITAE and RMS command within 1% (measured 0.06% and 0.04%), the
/// peak command, a single-sample extreme, within 2% (measured 1.0%). (Sample by sample the
/// commands differ by up to 17% RMS: the differentiators' sign terms chatter, and rounding shifts the
/// chatter, not its statistics.)
#[test]
fn f32_and_f64_closed_loops_agree() {
    let p = SmcParams { alpha_u: 0.0, lambda_u: 0.0, ..SmcParams::default() };
    let mut c64 = Intelligent::<f64, 7>::intelligent(p).unwrap();
    let mut c32 = Intelligent::<f32, 7>::intelligent(p).unwrap();
    let (_, itae64, u64s) = ideal_loop(&mut c64, 12.5, 10.0);
    let (_, itae32, u32s) = ideal_loop(&mut c32, 12.5, 10.0);
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!((itae32 / itae64 - 1.0).abs() < 1e-2, "ITAE f32 {itae32} vs f64 {itae64}");
    assert!((rms(&u32s) / rms(&u64s) - 1.0).abs() < 1e-2);
    assert!((peak(&u32s) / peak(&u64s) - 1.0).abs() < 2e-2);
}
