//! The laws against values computed by hand from the paper's equations.

use flexlink_controller::network::{Adaptive, DisturbanceEstimate, GaussianNetwork, NeuronLayout};
use flexlink_controller::real::sat;
use flexlink_controller::smc::{AdaptiveSmc, ErrorSign, Intelligent, SmcParams};
use flexlink_controller::{Bounds, CommandLimit, Controller, Estimates, Reference, Trajectory};

fn est(theta: f64, dtheta: f64, ddtheta: f64, phi: f64, dphi: f64, ddphi: f64) -> Estimates<f64> {
    Estimates {
        dt_secs: 1e-3,
        theta_rad: theta,
        theta_dot_radps: dtheta,
        theta_ddot_radps2: ddtheta,
        tip_accel_mps2: 0.0,
        phi_rad: phi,
        phi_dot_radps: dphi,
        phi_ddot_radps2: ddphi,
    }
}

const R: Reference<f64> = Reference { pos_rad: 0.05, vel_radps: 0.1, acc_radps2: -0.2, jerk_radps3: 1.0 };

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12 * b.abs().max(1.0), "{a} vs {b}");
}

#[test]
fn sat_at_its_corners() {
    assert_eq!(sat(1.0f64), 1.0);
    assert_eq!(sat(-1.0f64), -1.0);
    assert_eq!(sat(1.0 + 1e-12f64), 1.0);
    assert_eq!(sat(-7.0f64), -1.0);
    assert_eq!(sat(0.5f64), 0.5);
    assert_eq!(sat(0.0f64), 0.0);
}

/// Outside the boundary layer, published gains. By hand (e = q - q_d):
/// e = 0.05, e' = 0.1, e'' = 0.5, phi = 0.01, phi' = 0.02, phi'' = 0.5;
/// s_r = -0.017(-0.2) + 2(1.3)(0.1) + 1.69(0.05) + 2(1.3)(0.02) + 1.69(0.01) = 0.4168;
/// s = 0.017(0.3) + 0.017(0.5) + 0.4168 = 0.4304 > varphi, so sat = 1 and the switching term is 20;
/// s_r' = -0.017(1) + 2(1.3)(0.5) + 1.69(0.1) + 2(1.3)(0.5) + 1.69(0.02) = 2.7858;
/// adaptive, first sample: d_hat = 0, so u = -(0 + 2.7858 + 20) / 12.5 = -1.82286.
#[test]
fn adaptive_law_outside_the_boundary_layer() {
    let mut c = AdaptiveSmc::<f64>::adaptive(SmcParams::default()).unwrap();
    let (u, t) = c.law(&est(0.1, 0.2, 0.3, 0.01, 0.02, 0.5), &R);
    close(t.s_r, 0.4168);
    close(t.s, 0.4304);
    close(t.s_r_dot, 2.7858);
    close(t.switching, 20.0);
    close(t.d_hat, 0.0);
    close(u, -(2.7858 + 20.0) / 12.5);
    // Next sample: d_hat[1] = 0 + 1.8 * 0.4304 * 1e-3.
    let (_, t) = c.law(&est(0.1, 0.2, 0.3, 0.01, 0.02, 0.5), &R);
    close(t.d_hat, 1.8 * 0.4304e-3);
}

/// Inside the boundary layer: theta = 0.05 (e = 0), theta' = 0.1 (e' = 0), theta'' = 0.1, no
/// elastic motion. s_r = 0.0034, s = 0.017(0.1) + 0.0034 = 0.0051; sat = 0.0051/0.25 = 0.0204, the
/// switching term 20 * 0.0204 = 0.408; e'' = 0.3, s_r' = -0.017 + 2.6(0.3) = 0.763.
/// Intelligent, first sample: w_i = 1.8 s psi_i dt, d_hat = sum w_i psi_i.
#[test]
fn intelligent_law_inside_the_boundary_layer() {
    let mut c = Intelligent::<f64, 7>::intelligent(SmcParams::default()).unwrap();
    let (u, t) = c.law(&est(0.05, 0.1, 0.1, 0.0, 0.0, 0.0), &R);
    close(t.s_r, 0.0034);
    close(t.s, 0.0051);
    close(t.switching, 0.408);
    close(t.s_r_dot, 0.763);
    let vp: f64 = 0.25;
    let mu = [-1.2 * vp, -vp / 1.5, -vp / 3.0, 0.0, vp / 3.0, vp / 1.5, 1.2 * vp];
    let sg = [vp / 2.0, vp / 2.0, vp / 4.0, vp / 4.0, vp / 4.0, vp / 2.0, vp / 2.0];
    let psi: Vec<f64> = (0..7).map(|i| (-0.5 * ((0.0051 - mu[i]) / sg[i]).powi(2)).exp()).collect();
    let d: f64 = psi.iter().map(|p| 1.8 * 0.0051 * p * 1e-3 * p).sum();
    close(t.d_hat, d);
    close(u, -(d + 0.763 + 0.408) / 12.5);
}

/// On the corners of the boundary layer: s = +-varphi exactly gives sat = +-1.
#[test]
fn switching_term_at_the_layer_edges() {
    let mut c = AdaptiveSmc::<f64>::adaptive(SmcParams {
        alpha_a: 0.0,
        alpha_u: 0.0,
        lambda_u: 0.0,
        lambda_a: 1.0,
        ..SmcParams::default()
    })
    .unwrap();
    // With alpha = 0 and lambda_a = 1: s = 2 e' + e; choose e' = 0, e = +-0.25.
    for (theta, want) in [(0.05 + 0.25, 20.0), (0.05 - 0.25, -20.0), (0.05 + 0.125, 10.0)] {
        let (_, t) = c.law(&est(theta, 0.1, 0.0, 0.0, 0.0, 0.0), &R);
        close(t.switching, want);
    }
}

/// The other error sign flips e, s and s_r' (and so the command) exactly.
#[test]
fn desired_minus_actual_flips_the_law() {
    let p = SmcParams { error_sign: ErrorSign::DesiredMinusActual, ..SmcParams::default() };
    let mut a = AdaptiveSmc::<f64>::adaptive(p).unwrap();
    let mut b = AdaptiveSmc::<f64>::adaptive(SmcParams::default()).unwrap();
    let x = est(0.1, 0.2, 0.3, 0.01, 0.02, 0.5);
    let (ua, ta) = a.law(&x, &R);
    let (ub, tb) = b.law(&x, &R);
    close(ta.s, -tb.s);
    close(ta.s_r_dot, -tb.s_r_dot);
    close(ua, -ub);
}

/// Eq. 12 by Euler over a sequence of (s, dt): each step `w += nu s psi(s) dt` then
/// `d_hat = w . psi(s)`, written out independently here (to rounding: 1e-12 relative).
#[test]
fn network_update_matches_eq_12_exactly() {
    let vp = 0.25;
    let (c, w) = GaussianNetwork::<f64, 7>::layout(NeuronLayout::Published, vp).unwrap();
    let mut net = GaussianNetwork::new(1.8, c, w);
    let mu = [-1.2 * vp, -vp / 1.5, -vp / 3.0, 0.0, vp / 3.0, vp / 1.5, 1.2 * vp];
    let sg = [vp / 2.0, vp / 2.0, vp / 4.0, vp / 4.0, vp / 4.0, vp / 2.0, vp / 2.0];
    let mut weights = [0.0f64; 7];
    for k in 0..200 {
        let s = 0.4 * (k as f64 * 0.07).sin();
        let dt = 8e-4 + 1e-4 * (k % 5) as f64;
        let mut d = 0.0;
        for i in 0..7 {
            let psi = (-0.5 * ((s - mu[i]) / sg[i]) * ((s - mu[i]) / sg[i])).exp();
            weights[i] += 1.8 * s * psi * dt;
            d += weights[i] * psi;
        }
        let got = net.update(s, dt);
        assert!((got - d).abs() <= 1e-12 * d.abs().max(1e-12), "step {k}: {got} vs {d}");
    }
    for (got, want) in net.weights.iter().zip(&weights) {
        assert!((got - want).abs() <= 1e-12 * want.abs().max(1e-12));
    }
}

#[test]
fn network_with_zero_rate_stays_zero() {
    let (c, w) = GaussianNetwork::<f64, 7>::layout(NeuronLayout::Published, 0.25).unwrap();
    let mut net = GaussianNetwork::new(0.0, c, w);
    for k in 0..100 {
        assert_eq!(net.update(0.3 * k as f64, 1e-3), 0.0);
    }
    assert_eq!(net.weights, [0.0; 7]);
}

#[test]
fn adaptive_matches_its_recurrence() {
    let mut a = Adaptive::new(1.8f64);
    let mut d = 0.0;
    for k in 0..100 {
        let s = (k as f64 * 0.3).cos();
        let dt = 1e-3 * (1.0 + 0.1 * (k % 3) as f64);
        assert_eq!(a.update(s, dt), d, "uses d_hat[k]");
        d += 1.8 * s * dt;
    }
}

#[test]
fn published_layout_needs_seven_neurons_and_params_are_checked() {
    use flexlink_controller::ParamError;
    assert_eq!(
        Intelligent::<f32, 5>::intelligent(SmcParams::default()).err(),
        Some(ParamError::NeuronCount { expected: 7, got: 5 })
    );
    let uniform = SmcParams {
        neurons: NeuronLayout::Uniform { span_varphi: 1.2, width_varphi: 0.4 },
        neuron_count: 5,
        ..SmcParams::default()
    };
    assert!(Intelligent::<f32, 5>::intelligent(uniform).is_ok());
    let five = SmcParams { neuron_count: 5, ..SmcParams::default() };
    assert_eq!(Intelligent::<f32, 5>::intelligent(five).err(), Some(ParamError::PublishedLayoutNeedsSeven { got: 5 }));
    for (p, e) in [
        (SmcParams { nu: -1.0, ..SmcParams::default() }, ParamError::Negative("nu")),
        (SmcParams { varphi: 0.0, ..SmcParams::default() }, ParamError::NotPositive("varphi")),
        (SmcParams { kappa: f64::NAN, ..SmcParams::default() }, ParamError::NotFinite("kappa")),
        (SmcParams { ms_hat: 0.0, ..SmcParams::default() }, ParamError::Zero("ms_hat")),
        (
            SmcParams {
                neurons: NeuronLayout::Uniform { span_varphi: 1.0, width_varphi: 0.0 },
                ..SmcParams::default()
            },
            ParamError::NotPositive("width_varphi"),
        ),
        (
            SmcParams { u_limit: Some(CommandLimit::Symmetric(-1.0)), ..SmcParams::default() },
            ParamError::NotPositive("u_limit"),
        ),
        (bounded(None, None), ParamError::EmptyBounds("u_limit")),
        (bounded(Some(1.0), Some(-1.0)), ParamError::EmptyBounds("u_limit")),
        (bounded(Some(f64::NAN), Some(1.0)), ParamError::NotFinite("u_limit")),
    ] {
        assert_eq!(p.validate(), Err(e));
    }
}

fn bounded(lower: Option<f64>, upper: Option<f64>) -> SmcParams {
    SmcParams { u_limit: Some(CommandLimit::Bounds(Bounds { lower, upper })), ..SmcParams::default() }
}

/// A one-sided limit clips one side only: with `upper = 2.8` and no lower side, a law output of
/// +5 is applied as 2.8 (saturated), -5 as -5; with `lower = -1` as well, -5 becomes -1. A
/// symmetric limit of 2.8 clips both. The law output itself (`u_unlimited`) is reported unchanged.
#[test]
fn command_limits_clip_the_sides_they_name() {
    // A hub at +-1 rad from a reference at 0, Ms_hat = 1: the switching term alone is
    // kappa sat(s/varphi) = +-20, far beyond +-5 either way, so the clip decides.
    let run = |limit: CommandLimit, hub_rad: f64| {
        let p = SmcParams { u_limit: Some(limit), ms_hat: 1.0, ..SmcParams::default() };
        let mut c = AdaptiveSmc::<f64>::adaptive(p).unwrap();
        let r = Reference { pos_rad: 0.0, vel_radps: 0.0, acc_radps2: 0.0, jerk_radps3: 0.0 };
        let m = |t_us| flexlink_controller::Measurement {
            timestamp_us: t_us,
            hub_angle_rad: hub_rad,
            tip_accel_mps2: 0.0,
            link_deflection_rad: None,
        };
        c.step(&m(0), &r);
        c.step(&m(1000), &r)
    };
    let upper = CommandLimit::Bounds(Bounds { lower: None, upper: Some(2.8) });
    let both = CommandLimit::Bounds(Bounds { lower: Some(-1.0), upper: Some(2.8) });
    for (hub, limit, want) in [
        (1.0, upper, None),
        (-1.0, upper, Some(2.8)),
        (1.0, both, Some(-1.0)),
        (-1.0, both, Some(2.8)),
        (1.0, CommandLimit::Symmetric(2.8), Some(-2.8)),
        (-1.0, CommandLimit::Symmetric(2.8), Some(2.8)),
    ] {
        let cmd = run(limit, hub);
        assert!(cmd.u_unlimited.abs() > 5.0, "the law output {} must exceed the limits", cmd.u_unlimited);
        match want {
            Some(w) => assert!(cmd.u == w && cmd.saturated, "hub {hub} {limit:?}: {cmd:?}"),
            None => assert!(cmd.u == cmd.u_unlimited && !cmd.saturated, "hub {hub} {limit:?}: {cmd:?}"),
        }
    }
}

/// The as-run law of the paper's logs (data/paper-logs/README.md), as parameters of the
/// same controller: `e = theta_d - theta`, `s = 3.67 e + 0.493 e' + 0.0160 e'' - 0.0051 a`,
/// `s_r' = 3.54 e' + 0.524 e'' - 0.135 a` (a = tip acceleration / L), `u = -(d_hat + s_r')/12.5 -
/// 1.6 sat(s/0.25)`; adaptive `d_hat += 109 s dt`; intelligent `w += 94 s psi(s) dt`,
/// `d_hat = clip(w . psi, +-15.06)`.
fn as_run(nu: f64, d_hat_limit: Option<f64>) -> SmcParams {
    SmcParams {
        error_sign: ErrorSign::DesiredMinusActual,
        surface: flexlink_controller::smc::Surface::Linear {
            e_coef: 3.67,
            e_dot_coef: 0.493,
            e_ddot_coef: 0.0160,
            accel_coef: -0.0051,
            sr_e_dot_coef: 3.54,
            sr_e_ddot_coef: 0.524,
            sr_accel_coef: -0.135,
        },
        ms_hat: 12.5,
        kappa: 20.0,
        varphi: 0.25,
        nu,
        d_hat_limit,
        ..SmcParams::default()
    }
}

#[test]
fn as_run_configuration_gives_the_hand_written_law() {
    let l = 0.5;
    let inputs: Vec<(Estimates<f64>, Reference<f64>)> = (0..300)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut x = est(0.3 * (2.1 * t).sin(), 0.6 * (2.1 * t).cos(), -1.3 * (2.1 * t).sin(), 0.0, 0.0, 0.0);
            x.tip_accel_mps2 = 2.0 * (40.0 * t).sin();
            x.dt_secs = 1e-3 * (1.0 + 0.2 * ((k % 3) as f64 - 1.0));
            (x, Trajectory::PAPER.sample::<f64>(t))
        })
        .collect();
    let mut adaptive = AdaptiveSmc::<f64>::adaptive(as_run(109.0, None)).unwrap();
    let mut intelligent = Intelligent::<f64, 7>::intelligent(as_run(94.0, Some(15.06))).unwrap();
    let vp: f64 = 0.25;
    let mu = [-1.2 * vp, -vp / 1.5, -vp / 3.0, 0.0, vp / 3.0, vp / 1.5, 1.2 * vp];
    let sg = [vp / 2.0, vp / 2.0, vp / 4.0, vp / 4.0, vp / 4.0, vp / 2.0, vp / 2.0];
    let (mut d_adaptive, mut w) = (0.0f64, [0.0f64; 7]);
    for (k, (x, r)) in inputs.iter().enumerate() {
        let e = r.pos_rad - x.theta_rad;
        let ed = r.vel_radps - x.theta_dot_radps;
        let edd = r.acc_radps2 - x.theta_ddot_radps2;
        let a = x.tip_accel_mps2 / l;
        let s = 3.67 * e + 0.493 * ed + 0.0160 * edd - 0.0051 * a;
        let sr_dot = 3.54 * ed + 0.524 * edd - 0.135 * a;
        let sat = (s / 0.25).clamp(-1.0, 1.0);
        let u_adaptive = -(d_adaptive + sr_dot) / 12.5 - 1.6 * sat;
        d_adaptive += 109.0 * s * x.dt_secs;
        let psi: Vec<f64> = (0..7).map(|i| (-0.5 * ((s - mu[i]) / sg[i]).powi(2)).exp()).collect();
        let mut d = 0.0;
        for i in 0..7 {
            w[i] += 94.0 * s * psi[i] * x.dt_secs;
            d += w[i] * psi[i];
        }
        let u_intelligent = -(d.clamp(-15.06, 15.06) + sr_dot) / 12.5 - 1.6 * sat;
        let (ua, _) = adaptive.law(x, r);
        let (ui, _) = intelligent.law(x, r);
        assert!(
            (ua - u_adaptive).abs() < 1e-12 * u_adaptive.abs().max(1.0),
            "adaptive, sample {k}: {ua} vs {u_adaptive}"
        );
        assert!(
            (ui - u_intelligent).abs() < 1e-12 * u_intelligent.abs().max(1.0),
            "intelligent, sample {k}: {ui} vs {u_intelligent}"
        );
    }
}
