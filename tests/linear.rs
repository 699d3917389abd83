//! The plant as a linear model: its poles are the lumped model's modes, and its discretisation is
//! what the lumped backend computes when the actuator's nonlinear parts are off.

mod common;

use std::path::Path;

use flexlink::closed_loop::linear::linearize;
use flexlink::closed_loop::sim::Sim;
use flexlink::io::scenario_file::from_text;
use flexlink::plant::lumped::LumpedModel;
use flexlink::plant::model::HubCondition;
use nalgebra::{DMatrix, DVector};

/// The default device at N = 8 with 1% first-mode damping on the lumped backend, the actuator's
/// nonlinear parts off (no Coulomb friction or stiction, no dead band, no saturation to speak of, no
/// DAC), `drive` and viscous friction as given.
fn scenario(drive: &str, viscous: f64) -> flexlink::closed_loop::scenario::Loaded {
    scenario_with(drive, viscous, "", 0.5)
}

/// [`scenario`] with more `[actuator]` keys and another duration.
fn scenario_with(
    drive: &str,
    viscous: f64,
    actuator: &str,
    duration_secs: f64,
) -> flexlink::closed_loop::scenario::Loaded {
    let text = format!(
        r#"duration_secs = {duration_secs}
[model]
beam = {{}}
elements = 8
damping_ratio = 0.01
[physics]
backend = "lumped"
[actuator]
drive = {drive}
saturation_u = 1e6
dead_band_u = 0.0
dac_bits = 0
{actuator}
[actuator.friction]
viscous_nms_per_rad = {viscous}
coulomb_nm = 0.0
stiction_nm = 0.0
[sensors.accel]
inset_m = 0.02
[timing]
# A whole number of nanoseconds, which the loop's integer clock keeps exactly (1/1200 s is not).
period_secs = 1e-3
[controller]
kind = "pid"
"#
    );
    from_text(&text, Path::new("linear.toml"), &common::root()).unwrap()
}

/// With no damping at the hub the state matrix is the chain's own: a double zero (the rigid hub
/// angle), and one pair `-zeta w +- i w sqrt(1 - zeta^2)` per mode of the lumped model (its
/// undamped frequency and damping ratio, exact for the stiffness-proportional damping used here).
#[test]
fn the_poles_are_the_lumped_models_modes() {
    let loaded =
        scenario(r#"{ kind = "linear", gain_nm_per_u = 0.1, damping_nms_per_rad = 0.0, lag_secs = 0.0 }"#, 0.0);
    let m = linearize(&loaded).unwrap();
    let modes = LumpedModel::from_model(&loaded.model).modes(HubCondition::Free);
    let mut poles: Vec<_> = m.continuous.a.complex_eigenvalues().iter().copied().collect();
    poles.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    assert!(poles[0].norm() < 1e-6 && poles[1].norm() < 1e-6, "the rigid mode: {:?}", &poles[..2]);
    let upper: Vec<_> = poles.iter().filter(|p| p.im > 1e-9).collect();
    assert_eq!(upper.len(), modes.omega_radps.len());
    for (p, (w, z)) in upper.iter().zip(modes.omega_radps.iter().zip(&modes.damping_ratio)) {
        assert!((p.norm() / w - 1.0).abs() < 1e-9, "{} rad/s vs {w}", p.norm());
        assert!((-p.re / p.norm() - z).abs() < 1e-9 * (1.0 + z), "zeta {} vs {z}", -p.re / p.norm());
    }
    // The first is the free-hub first mode the modes command reports (6.4 Hz on this device).
    assert!((modes.hz()[0] - 6.42).abs() < 0.05, "{}", modes.hz()[0]);
}

/// The response to a small command step, the discrete model against the lumped backend stepped by
/// `Sim::step` at the control clock, friction off and the DC motor's back-EMF on: hub angle and
/// tip deflection at every sample within 1e-9 of their largest value. (The tip acceleration a sample
/// sees comes from the command held before it, `y = C x + D u_previous`.)
#[test]
fn the_discrete_model_is_what_the_lumped_backend_computes() {
    let loaded = scenario(
        r#"{ kind = "dc-motor", resistance_ohm = 2.6, torque_constant_nm_per_a = 7.68e-3, back_emf_v_per_radps = 7.68e-3, gear_ratio = 70.0, motor_efficiency = 0.69, gear_efficiency = 0.9, rotor_inertia_kgm2 = 3.87e-7 }"#,
        0.0,
    );
    let m = linearize(&loaded).unwrap();
    let d = &m.discrete;
    let mut sim = Sim::new(&loaded).unwrap();
    let mut x = DVector::zeros(d.a.nrows());
    let (mut worst, mut scale) = ([0.0f64; 3], [0.0f64; 3]);
    let u = 0.1;
    let mut previous_u = 0.0;
    while let Some(obs) = sim.observation().copied() {
        let y = &d.c * &x + &d.d * DVector::from_vec(vec![previous_u, 0.0]);
        let got = [obs.truth.hub_angle_rad, obs.truth.tip_deflection_m, obs.truth.tip_accel_mps2];
        for i in 0..3 {
            worst[i] = worst[i].max((got[i] - y[i]).abs());
            scale[i] = scale[i].max(y[i].abs());
        }
        x = &d.a * &x + &d.b * DVector::from_vec(vec![u, 0.0]);
        previous_u = u;
        sim.step(u).unwrap();
    }
    for i in 0..3 {
        eprintln!("{}: {:e} of {:e} ({:e})", m.outputs[i], worst[i], scale[i], worst[i] / scale[i]);
        assert!(scale[i] > 0.0 && worst[i] <= 1e-9 * scale[i], "{}: {:e} of {:e}", m.outputs[i], worst[i], scale[i]);
    }
}

/// A lagged drive is a state of the linear model, `tau' = (g u - c theta' - tau) / T`; its DC gain
/// is the lag-free drive's: the same final hub rate under a held command (`g u / c` when the drive's
/// damping dominates).
#[test]
fn a_lagged_drive_adds_its_torque_as_a_state() {
    let direct = linearize(&scenario(
        r#"{ kind = "linear", gain_nm_per_u = 0.5, damping_nms_per_rad = 0.2, lag_secs = 0.0 }"#,
        0.0,
    ))
    .unwrap();
    let lagged = linearize(&scenario(
        r#"{ kind = "linear", gain_nm_per_u = 0.5, damping_nms_per_rad = 0.2, lag_secs = 0.01 }"#,
        0.0,
    ))
    .unwrap();
    assert_eq!(lagged.states.len(), direct.states.len() + 1);
    assert_eq!(lagged.states.last().map(String::as_str), Some("drive_torque_nm"));
    // Steady hub rate under u = 1: the rate row of (-A)^-1 B restricted to the rates (the rigid angle
    // drifts, so solve for the rates with the angle left out).
    let rate = |m: &flexlink::closed_loop::linear::LinearModel| -> f64 {
        let a = &m.continuous.a;
        let n = m.states.iter().filter(|s| s.ends_with("_rad")).count();
        let keep: Vec<usize> = (1..a.nrows()).collect();
        let sub = DMatrix::from_fn(keep.len(), keep.len(), |r, c| a[(keep[r], keep[c])]);
        let rhs = DVector::from_fn(keep.len(), |r, _| -m.continuous.b[(keep[r], 0)]);
        let x = sub.lu().solve(&rhs).unwrap();
        x[n - 1] // theta' sits right after the n - 1 elastic angles
    };
    let (a, b) = (rate(&direct), rate(&lagged));
    assert!((a / b - 1.0).abs() < 1e-9, "{a} vs {b}");
    assert!((a - 0.5 / 0.2).abs() < 1e-6, "{a}");
}

/// A restoring torque `-k theta` at the hub: in the linear model the rigid mode's double zero
/// becomes the pendulum `+- i sqrt(k / J)` with `J = M_00` the whole link's inertia about the hub
/// (for `k` far below the joints' stiffness: 1.0e-3 low at 0.01 N m/rad, the link's own give); in
/// the simulator, driven by a held command through the amplifier's offset, the hub settles where the
/// spring balances the drive, `theta = g (u + offset) / k` (friction off, within 1e-6 rad after 30
/// time constants).
#[test]
fn a_restoring_torque_makes_the_hub_a_pendulum_and_balances_the_drive() {
    let base = scenario(r#"{ kind = "linear", gain_nm_per_u = 0.1, damping_nms_per_rad = 0.0, lag_secs = 0.0 }"#, 0.0);
    let j = LumpedModel::from_model(&base.model).mass[(0, 0)];
    let k = 1e-2;
    let with = |drive: &str| scenario_with(drive, 0.0, &format!("restoring_nm_per_rad = {k}\noffset_u = 0.05"), 30.0);
    let undamped = with(r#"{ kind = "linear", gain_nm_per_u = 0.1, damping_nms_per_rad = 0.0, lag_secs = 0.0 }"#);
    let m = linearize(&undamped).unwrap();
    let mut poles: Vec<_> = m.continuous.a.complex_eigenvalues().iter().copied().collect();
    poles.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let w = (k / j).sqrt();
    assert!((poles[0].norm() / w - 1.0).abs() < 2e-3 && poles[0].re.abs() < 1e-6 * w, "{:?} vs {w}", poles[0]);
    // Critically damped by the drive: c = 2 sqrt(k J), time constant sqrt(J / k).
    let c = 2.0 * (k * j).sqrt();
    let damped =
        with(&format!(r#"{{ kind = "linear", gain_nm_per_u = 0.1, damping_nms_per_rad = {c}, lag_secs = 0.0 }}"#));
    assert!(30.0 / w < 30.0, "{}", 30.0 / w);
    let mut sim = Sim::new(&damped).unwrap();
    let u = 0.15;
    let mut last = None;
    while let Some(obs) = sim.observation().copied() {
        last = Some(obs.truth.hub_angle_rad);
        sim.step(u).unwrap();
    }
    let want = 0.1 * (u + 0.05) / k;
    let got = last.unwrap();
    assert!((got - want).abs() < 1e-6, "{got} vs {want}");
}

/// The loop's response measures the controller on its own clock: a proportional hub law through
/// the front end's first-order angle filter (`hub_filter_secs = 20 ms`, stepped exactly every
/// 1 ms; at the default 1/1200 s the loop's whole-microsecond timestamps would jitter its step) gives `-kp a / (1 - (1 - a) e^(-jwT))`, `a = 1 - e^(-T/tau)`, at every frequency, and
/// nothing from the accelerometer it does not read.
#[test]
fn the_loop_response_measures_a_filtered_proportional_law_exactly() {
    use flexlink::closed_loop::loop_response::loop_response;
    use nalgebra::Complex;
    let text = r#"
[model]
beam = {}
elements = 4
[physics]
backend = "lumped"
[controller]
kind = "pid"
kp = 6.0
kd = 0.0
ki = 0.0
[controller.estimator]
hub_filter_secs = 0.02
[timing]
period_secs = 1e-3
"#;
    let loaded = from_text(text, Path::new("pid.toml"), Path::new(".")).unwrap();
    let r = loop_response(&loaded, &[2.0, 13.0, 60.0, 200.0]).unwrap();
    let (t, tau) = (1e-3_f64, 0.02_f64);
    let a = 1.0 - (-t / tau).exp();
    for p in &r.points {
        let z1 = Complex::from_polar(1.0, -std::f64::consts::TAU * p.freq_hz * t);
        let want = -6.0 * a / (Complex::new(1.0, 0.0) - z1 * (1.0 - a));
        assert!((p.law_angle - want).norm() < 1e-9 * want.norm(), "{} Hz: {} against {want}", p.freq_hz, p.law_angle);
        assert!(p.law_accel.norm() < 1e-9, "{} Hz: {}", p.freq_hz, p.law_accel);
    }
}

/// The loop's -180-degree crossover, with the law's gain inside its boundary layer, is where the
/// simulated rig chatters (the describing-function argument of docs/rig-prediction.md): for the
/// two-inertia rig (`paper-as-run-intelligent-two-inertia.toml`) at its fitted hub and at two
/// heavier ones, the crossover lies within 1 Hz of the simulated command's chatter peak over 4-10 s
/// (measured: 28.3 / 28.9 Hz, 21.7 / 22.1 Hz, 14.9 / 15.4 Hz). At the logged 13 Hz the fitted
/// rig's loop is near -75 degrees: its light hub leads there.
#[test]
fn the_loops_crossover_is_where_the_two_inertia_rig_chatters() {
    use flexlink::closed_loop::loop_response::{log_frequencies, loop_response};
    use flexlink::closed_loop::overrides::Override;
    use flexlink::closed_loop::run::{run, Hooks};
    let path = common::root().join("scenarios/paper-as-run-intelligent-two-inertia.toml");
    for hub in [None, Some("3e-4"), Some("8e-4")] {
        let sets: Vec<Override> =
            hub.map(|j| Override::parse(&format!("model.beam.hub_inertia_kgm2={j}")).unwrap()).into_iter().collect();
        let loaded = flexlink::io::scenario_file::load_with(&path, &sets).unwrap();
        let r = loop_response(&loaded, &log_frequencies(5.0, 60.0, 80)).unwrap();
        let cross = r.oscillation().expect("a crossover with |L| > 1").freq_hz;
        let summary = run(&loaded, &mut [], Hooks::default()).unwrap().summary;
        eprintln!("hub {hub:?}: crossover {cross:.2} Hz, simulated chatter {:.2} Hz", summary.chatter_peak_hz);
        assert!(
            (cross - summary.chatter_peak_hz).abs() < 1.0,
            "hub {hub:?}: {cross} against {}",
            summary.chatter_peak_hz
        );
        if hub.is_none() {
            let p =
                r.points.iter().min_by(|a, b| (a.freq_hz - 13.0).abs().total_cmp(&(b.freq_hz - 13.0).abs())).unwrap();
            assert!((-90.0..-60.0).contains(&p.phase_deg()), "{} deg at {} Hz", p.phase_deg(), p.freq_hz);
        }
    }
}
