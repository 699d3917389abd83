//! Levant's differentiators on a sampled, quantised, jittered encoder signal (docs/physics.md#the-estimators).

mod common;
use common::Rng;
use flexlink_controller::estimators::{Levant1, Levant2};

/// theta = (pi/4) sin(pi t): |theta''| <= (pi/4) pi^2 = 7.75, |theta'''| <= (pi/4) pi^3 = 24.4.
fn truth(t: f64) -> [f64; 3] {
    let (a, w) = (std::f64::consts::FRAC_PI_4, std::f64::consts::PI);
    [a * (w * t).sin(), a * w * (w * t).cos(), -a * w * w * (w * t).sin()]
}

struct Errors {
    lev1_vel: f64,
    lev2_vel: f64,
    lev2_acc: f64,
    fd_vel: f64,
    cd_vel: f64,
    fd_acc: f64,
    max_lev1_vel: f64,
    max_lev2_vel: f64,
    max_lev2_acc: f64,
}

/// 1 kHz nominal, period jittered uniformly by +-20%, 4096 counts/rev; RMS and max errors over
/// t in [1, 10] s (after the transient).
fn run(seed: u64) -> Errors {
    let q = 2.0 * std::f64::consts::PI / 4096.0;
    let quant = |x: f64| (x / q).round() * q;
    let mut rng = Rng(seed);
    let mut l1 = Levant1::new(2.0 * 7.75);
    let mut l2 = Levant2::new(2.0 * 24.4);
    let mut t = 0.0;
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let mut est: Vec<(f64, f64, f64)> = Vec::new();
    while t < 10.0 {
        let dt = if samples.is_empty() { 0.0 } else { 1e-3 * rng.uniform(0.8, 1.2) };
        t += dt;
        let y = quant(truth(t)[0]);
        let (_, v1) = l1.update(y, dt);
        let (_, v2, a2) = l2.update(y, dt);
        samples.push((t, y));
        est.push((v1, v2, a2));
    }
    let mut acc = [0.0f64; 6];
    let mut mx = [0.0f64; 3];
    let mut n = 0.0;
    for k in 1..samples.len() - 1 {
        let (t, _) = samples[k];
        if t < 1.0 {
            continue;
        }
        let tr = truth(t);
        let (tp, yp) = samples[k - 1];
        let (tn, yn) = samples[k + 1];
        let y = samples[k].1;
        let fd = (y - yp) / (t - tp);
        let cd = (yn - yp) / (tn - tp);
        let fda = ((yn - y) / (tn - t) - (y - yp) / (t - tp)) / (0.5 * (tn - tp));
        let (v1, v2, a2) = est[k];
        for (i, e) in [v1 - tr[1], v2 - tr[1], a2 - tr[2], fd - tr[1], cd - tr[1], fda - tr[2]].iter().enumerate() {
            acc[i] += e * e;
        }
        mx[0] = mx[0].max((v1 - tr[1]).abs());
        mx[1] = mx[1].max((v2 - tr[1]).abs());
        mx[2] = mx[2].max((a2 - tr[2]).abs());
        n += 1.0;
    }
    let r = |i: usize| (acc[i] / n).sqrt();
    Errors {
        lev1_vel: r(0),
        lev2_vel: r(1),
        lev2_acc: r(2),
        fd_vel: r(3),
        cd_vel: r(4),
        fd_acc: r(5),
        max_lev1_vel: mx[0],
        max_lev2_vel: mx[1],
        max_lev2_acc: mx[2],
    }
}

/// After the transient, Levant's accuracy scales with the measurement error `eps` (half a count,
/// 7.7e-4 rad) as `|f' - z1| <= mu sqrt(L eps)` (first order) and `mu L^(1/3) eps^(2/3)`,
/// `mu L^(2/3) eps^(1/3)` (second order, velocity and acceleration). Measured here: mu = 1.4-1.9;
/// the test allows mu = 3. And both beat finite differences: docs/physics.md#the-estimators says the central difference
/// is about 6x worse in velocity than the first-order differentiator (measured 5.8x; the test asks
/// 4x); the second difference's acceleration is over 1000x worse than the second-order one's.
#[test]
fn differentiators_on_a_quantised_jittered_encoder() {
    let eps = 0.5 * 2.0 * std::f64::consts::PI / 4096.0;
    let (l1, l2): (f64, f64) = (2.0 * 7.75, 2.0 * 24.4);
    let mu = 3.0;
    for seed in [1, 2, 3] {
        let e = run(seed);
        assert!(e.max_lev1_vel < mu * (l1 * eps).sqrt(), "seed {seed}: levant1 velocity max error {}", e.max_lev1_vel);
        assert!(
            e.max_lev2_vel < mu * l2.powf(1.0 / 3.0) * eps.powf(2.0 / 3.0),
            "seed {seed}: levant2 velocity max error {}",
            e.max_lev2_vel
        );
        assert!(
            e.max_lev2_acc < mu * l2.powf(2.0 / 3.0) * eps.powf(1.0 / 3.0),
            "seed {seed}: levant2 acceleration max error {}",
            e.max_lev2_acc
        );
        assert!(e.cd_vel > 4.0 * e.lev1_vel, "seed {seed}: central {} vs levant1 {}", e.cd_vel, e.lev1_vel);
        assert!(e.fd_vel > e.cd_vel && e.cd_vel > e.lev2_vel, "seed {seed}");
        assert!(e.fd_acc > 100.0 * e.lev2_acc, "seed {seed}: second difference {} vs levant2 {}", e.fd_acc, e.lev2_acc);
    }
}
