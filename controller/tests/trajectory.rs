//! Every reference gives position and three derivatives that are consistent: each derivative equals
//! the central difference of the one before (error O(h^2), h = 1e-5 s).

use flexlink_controller::{Reference, Trajectory};

#[test]
fn derivatives_are_consistent() {
    let trajs = [
        Trajectory::PAPER,
        Trajectory::MinJerk { from_rad: 0.0, to_rad: 1.0, start_secs: 0.5, duration_secs: 2.0 },
        Trajectory::Chirp { amplitude_rad: 0.2, f0_hz: 0.2, f1_hz: 3.0, duration_secs: 8.0 },
    ];
    let h = 1e-5;
    for tr in trajs {
        for k in 1..200 {
            let t = k as f64 * 0.049;
            let (a, b): (Reference<f64>, Reference<f64>) = (tr.sample(t - h), tr.sample(t + h));
            let c: Reference<f64> = tr.sample(t);
            let scale = 1.0 + c.vel_radps.abs() + c.acc_radps2.abs() + c.jerk_radps3.abs();
            for (num, ana) in [
                ((b.pos_rad - a.pos_rad) / (2.0 * h), c.vel_radps),
                ((b.vel_radps - a.vel_radps) / (2.0 * h), c.acc_radps2),
                ((b.acc_radps2 - a.acc_radps2) / (2.0 * h), c.jerk_radps3),
            ] {
                assert!((num - ana).abs() < 1e-4 * scale, "{tr:?} at t = {t}: {num} vs {ana}");
            }
        }
    }
    // The paper's reference starts at pi/4 with zero rate.
    let r: Reference<f64> = Trajectory::PAPER.sample(0.0);
    assert_eq!(r.pos_rad, std::f64::consts::FRAC_PI_4);
    assert_eq!(r.vel_radps, 0.0);
}
