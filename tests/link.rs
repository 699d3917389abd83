//! The flexible link against its closed forms (docs/physics.md, from the lumped chain to its convergence to the beam). Each test states the
//! expected value and why.

use flexlink::plant::beam::{BeamSpec, Damping, Layout};
use flexlink::plant::chain::{explicit_step_limit, resolve_scheme, ChainError, ChainParams, RapierChain, SpringScheme};
use flexlink::plant::continuum::{EulerBernoulli, HubCondition};
use flexlink::plant::lumped::{LumpedModel, StiffnessRule, TwoDof};
use flexlink::plant::modal::ModalStepper;
use flexlink::plant::model::{BeamProperties, LinkModel};
use flexlink::plant::modes::{engine_damping_ratios, rapier_frequencies_hz, MeasureParams};

fn spec(n: usize, layout: Layout) -> BeamSpec {
    BeamSpec { layout, ..BeamSpec::default_device(n) }
}

fn fine(hub: HubCondition) -> ChainParams {
    ChainParams { dt_secs: 1e-4, solver_iterations: 4, hub, ..ChainParams::default() }
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n as f64).sqrt()
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// One naive element (spring at the hub root, `k = EI/L`) is exactly the paper's two-DOF
/// model: `J_l = rho A L^3 / 3`. A 50 ms torque pulse of 5 mN m, 2 s: the engine's hub and elastic
/// angles must follow the exact (ZOH) two-DOF solution within 1% of their peaks (RMS), its frequency
/// within 0.1% of `sqrt(k (J_h + J_l) / (J_h J_l))`. The step (h = 2.5e-5 s) keeps the numerical
/// damping at `beta omega h / 2 = 1.3e-4`, which costs 0.5% of amplitude over 2 s.
#[test]
fn one_element_chain_follows_the_two_dof_model() {
    let props = BeamProperties::default_device();
    let model = spec(1, Layout::Naive).build().unwrap();
    let two = TwoDof::from_beam(&props, StiffnessRule::EiOverL);
    assert!((model.elastic[0].stiffness_nm_per_rad / two.stiffness_nm_per_rad - 1.0).abs() < 1e-12);

    let p = fine(HubCondition::Free);
    let mut chain = RapierChain::new(&model, p).unwrap();
    let mut sim = ModalStepper::new(two.lumped(), p.dt_secs).unwrap();
    let steps = (2.0 / p.dt_secs) as usize;
    let (mut th_c, mut th_l, mut ph_c, mut ph_l) = (vec![], vec![], vec![], vec![]);
    for s in 0..steps {
        let tau = if (s as f64) * p.dt_secs < 0.05 { 5e-3 } else { 0.0 };
        chain.step(tau);
        sim.step(tau);
        th_c.push(chain.state().q[0]);
        ph_c.push(chain.state().q[1]);
        th_l.push(sim.hub_angle_rad());
        ph_l.push(sim.state().0[1]);
    }
    let e_th = rms(th_c.iter().zip(&th_l).map(|(a, b)| a - b)) / peak(&th_l);
    let e_ph = rms(ph_c.iter().zip(&ph_l).map(|(a, b)| a - b)) / peak(&ph_l);
    assert!(e_th < 0.01, "hub angle RMS error {e_th:.2e} of peak");
    assert!(e_ph < 0.01, "elastic angle RMS error {e_ph:.2e} of peak");

    let f = rapier_frequencies_hz(&model, &MeasureParams::default(), 1).unwrap();
    let want = two.omega_radps() / (2.0 * std::f64::consts::PI);
    assert!((f[0] / want - 1.0).abs() < 1e-3, "{} Hz vs {want} Hz", f[0]);
}

/// The engine's chain and the linear N-element model are the same discrete system, so their
/// first three modes must agree within 0.2% for N = 2..16 (what is left is the integrator's period
/// error, about `(omega h)^2 / 12`).
#[test]
fn engine_modes_match_the_linear_model() {
    for n in [2, 3, 4, 8, 16] {
        for hub in [HubCondition::Free, HubCondition::Clamped] {
            let model = spec(n, Layout::Midpoint).build().unwrap();
            let mut mp = MeasureParams::default();
            mp.chain.hub = hub;
            let got = rapier_frequencies_hz(&model, &mp, 3).unwrap();
            let want = LumpedModel::from_model(&model).modes(hub).hz();
            assert_eq!(got.len(), n.min(3), "N={n}: found {got:?}");
            for (g, w) in got.iter().zip(&want) {
                assert!((g / w - 1.0).abs() < 2e-3, "N={n} {hub:?}: {g} vs {w}");
            }
        }
    }
}

fn rel_errors(layout: Layout, n: usize, hub: HubCondition) -> Vec<f64> {
    let model = spec(n, layout).build().unwrap();
    let lumped = LumpedModel::from_model(&model).modes(hub).hz();
    let beam = EulerBernoulli { props: model.beam.unwrap() }.frequencies_hz(3, hub);
    lumped.iter().zip(&beam).map(|(l, b)| l / b - 1.0).collect()
}

/// docs/physics.md#how-the-chain-converges-to-the-beam: the midpoint layout converges from above as `+c_n / N^2`
/// (clamped c_1 = 0.23: +0.36% at N = 8, +0.09% at N = 16); the naive layout as `-1/N`, from below.
/// The observed order `log2(e_8 / e_16)` must be 1.8..2.2 (midpoint) and about 1 (naive).
#[test]
fn chain_converges_to_the_beam_at_the_expected_order() {
    for hub in [HubCondition::Clamped, HubCondition::Free] {
        let e8 = rel_errors(Layout::Midpoint, 8, hub);
        let e16 = rel_errors(Layout::Midpoint, 16, hub);
        assert!(e8[0] > 0.0 && e8[0] < 4e-3, "{hub:?} N=8 mode-1 error {:+.3e}", e8[0]);
        assert!(e16[0] > 0.0 && e16[0] < 1e-3, "{hub:?} N=16 mode-1 error {:+.3e}", e16[0]);
        for m in 0..3 {
            let order = (e8[m] / e16[m]).log2();
            assert!((1.8..=2.2).contains(&order), "{hub:?} midpoint mode {} order {order:.3}", m + 1);
        }
        let n8 = rel_errors(Layout::Naive, 8, hub);
        let n16 = rel_errors(Layout::Naive, 16, hub);
        for m in 0..3 {
            assert!(n8[m] < 0.0 && n16[m] < 0.0, "{hub:?} naive mode {} must be too soft", m + 1);
            let order = (n8[m] / n16[m]).log2();
            assert!((0.8..=1.2).contains(&order), "{hub:?} naive mode {} order {order:.3}", m + 1);
        }
        // Root-2EI layout: second order from below.
        let b8 = rel_errors(Layout::RootDouble, 8, hub);
        let b16 = rel_errors(Layout::RootDouble, 16, hub);
        assert!(b8[0] < 0.0 && (1.8..=2.2).contains(&(b8[0] / b16[0]).log2()), "{hub:?} root-2EI {b8:?} {b16:?}");
    }
    // And the engine itself, not only the lumped model: clamped N = 8 and 16, mode 1.
    for (n, bound) in [(8, 4e-3), (16, 1e-3)] {
        let model = spec(n, Layout::Midpoint).build().unwrap();
        let mut mp = MeasureParams::default();
        mp.chain.hub = HubCondition::Clamped;
        let f = rapier_frequencies_hz(&model, &mp, 1).unwrap()[0];
        let b = EulerBernoulli { props: model.beam.unwrap() }.frequencies_hz(1, HubCondition::Clamped)[0];
        let e = f / b - 1.0;
        assert!(e > 0.0 && e < bound, "engine N={n}: {e:+.3e}");
    }
}

/// docs/physics.md#how-the-chain-converges-to-the-beam check values: clamped-free relative error at N = 8, layout C
/// +3.6e-3, +1.3e-2, +2.0e-2; layout B -7.1e-3, -2.4e-2, -3.9e-2.
#[test]
fn layout_errors_match_the_published_check_values() {
    let c = rel_errors(Layout::Midpoint, 8, HubCondition::Clamped);
    let b = rel_errors(Layout::RootDouble, 8, HubCondition::Clamped);
    for (got, want) in c.iter().zip([3.6e-3, 1.3e-2, 2.0e-2]).chain(b.iter().zip([-7.1e-3, -2.4e-2, -3.9e-2])) {
        assert!((got / want - 1.0).abs() < 0.06, "{got:+.3e} vs {want:+.3e}");
    }
}

/// No physical damping: the work done by the hub torque, the power `tau theta'` integrated
/// by trapezoid, equals the energy the integrator keeps just after a 20 ms pulse, within 0.5%, under
/// either spring scheme. The implicit springs keep kinetic + spring energy but for their numerical
/// damping (zeta_1 = 5e-3 at the default step, about `2 zeta omega t_pulse` = 0.02% over the pulse;
/// measured 0.1-0.2%); the explicit springs keep it less `(h / 2) sum k q' q`
/// ([`RapierChain::discrete_energy_j`]: the kinetic + spring energy itself swings by 1% at N = 1
/// and 1 ms). (`tau (theta[k+1] - theta[k])` is not the work of this integrator: its positions lead
/// by a substep, a bias of `1/n` over n substeps.)
#[test]
fn work_in_equals_energy_after_a_pulse() {
    for scheme in [SpringScheme::Explicit, SpringScheme::Implicit] {
        for n in [1, 4, 8] {
            let model = spec(n, Layout::Midpoint).build().unwrap();
            let mut p = ChainParams { spring_scheme: scheme, ..ChainParams::default() };
            if scheme == SpringScheme::Explicit {
                p.dt_secs = p.dt_secs.min(0.5 * explicit_step_limit(&model, HubCondition::Free).h_max_secs);
            }
            let mut chain = RapierChain::new(&model, p).unwrap();
            let mut work = 0.0;
            for _ in 0..(0.02 / p.dt_secs).round() as usize {
                let before = chain.state().qd[0];
                chain.step(0.02);
                work += 0.02 * 0.5 * (before + chain.state().qd[0]) * p.dt_secs;
            }
            let e = chain.discrete_energy_j();
            assert!((e / work - 1.0).abs() < 5e-3, "{scheme:?} N={n}: energy {e:.6e} vs work {work:.6e}");
        }
    }
}

/// With structural damping (zeta_1 = 1%) the energy the integrator keeps never rises after the
/// pulse, under either spring scheme (the scenario's default step, 5e-4 s), to rounding for the
/// implicit springs and to 1e-7 of it for the explicit ones.
#[test]
fn damped_energy_falls_monotonically() {
    let model = BeamSpec { damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(8) }.build().unwrap();
    for scheme in [SpringScheme::Explicit, SpringScheme::Implicit] {
        let p = ChainParams { dt_secs: 5e-4, spring_scheme: scheme, ..ChainParams::default() };
        let mut chain = RapierChain::new(&model, p).unwrap();
        for _ in 0..40 {
            chain.step(0.02);
        }
        let mut last = chain.discrete_energy_j();
        for s in 0..6000 {
            chain.step(0.0);
            let e = chain.discrete_energy_j();
            // The explicit springs' kept energy is exact for the linearised chain; the chain's own
            // kinematics (its mass matrix turns with it) leave rises of 1e-8 of it (measured).
            let slack = if scheme == SpringScheme::Explicit { 1e-7 } else { 1e-12 };
            assert!(e <= last * (1.0 + slack), "{scheme:?}: energy rose at step {s}: {last} -> {e}");
            last = e;
        }
    }
}

/// The generator's modal damping lands where it was asked: the lumped model's first mode has
/// zeta = 0.02 exactly (stiffness-proportional damping is classical).
#[test]
fn modal_damping_ratio_is_honoured() {
    let model = BeamSpec { damping: Damping::FirstModeRatio(0.02), ..BeamSpec::default_device(8) }.build().unwrap();
    let z = LumpedModel::from_model(&model).modes(HubCondition::Free).damping_ratio;
    assert!((z[0] - 0.02).abs() < 1e-12, "{z:?}");
}

/// The numerical damping of the implicit springs at the chain's default step, which
/// docs/validation.md quotes: `zeta_n = beta omega_n h / 2`
/// with `h = dt / iterations` (about 5.1e-3 and 1.7e-2 for the default device's first two modes at
/// N = 8). Pins the claim that the spring compensation turns rapier's backward Euler (beta = 1) into
/// a scheme with half the damping.
#[test]
fn numerical_damping_is_beta_omega_h_over_two() {
    let model = spec(8, Layout::Midpoint).build().unwrap();
    let w = LumpedModel::from_model(&model).modes(HubCondition::Free).omega_radps;
    let implicit = ChainParams { spring_scheme: SpringScheme::Implicit, ..ChainParams::default() };
    for p in [implicit, ChainParams { spring_theta: 1.0, ..implicit }] {
        let h = p.dt_secs / p.solver_iterations as f64;
        let z = engine_damping_ratios(&model, p, 3.0, 2).unwrap();
        for m in 0..2 {
            let want = p.spring_theta * w[m] * h / 2.0;
            assert!(
                (z[m] / want - 1.0).abs() < 0.03,
                "beta={} mode {}: {:.3e} vs {want:.3e}",
                p.spring_theta,
                m + 1,
                z[m]
            );
        }
    }
}

/// Centrifugal potential of a chain spinning at `omega` with the hub held: `V = -omega^2/2 sum m |c|^2`;
/// its Hessian in the elastic angles at the straight configuration is the geometric stiffness.
fn geometric_stiffness(model: &LinkModel, omega: f64) -> nalgebra::DMatrix<f64> {
    let chain = flexlink::plant::kinematics::PlanarChain::new(model);
    let n = model.elements();
    let v = |q: &[f64]| -> f64 {
        let c = chain.com_positions_m(q);
        -0.5 * omega * omega * c.iter().zip(&chain.mass_kg).map(|(c, m)| m * (c[0] * c[0] + c[1] * c[1])).sum::<f64>()
    };
    let h = 1e-4;
    let mut k = nalgebra::DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            let at = |di: f64, dj: f64| {
                let mut q = vec![0.0; n + 1];
                q[i + 1] += di;
                q[j + 1] += dj;
                v(&q)
            };
            k[(i, j)] = (at(h, h) - at(h, -h) - at(-h, h) + at(-h, -h)) / (4.0 * h * h);
        }
    }
    k
}

/// Spinning at 12 rad/s (hub inertia made 1e3 kg m^2 so the rate stays constant), the
/// chain's first frequency rises above the linear model's. Hand estimates of the rise: the rotating
/// cantilever's Southwell coefficient for bending *in the plane of rotation* (lead-lag), where the
/// centrifugal softening `-Omega^2` takes most of the flapwise stiffening `1.193 Omega^2` back:
/// `omega^2 = omega_0^2 + (1.193 - 1) Omega^2`; and the chain's own geometric stiffness (Hessian of
/// the centrifugal potential). The engine must land within 10% of the latter's frequency rise and 20%
/// of the Southwell one.
#[test]
fn spinning_link_stiffens() {
    let mut model = spec(8, Layout::Midpoint).build().unwrap();
    model.bodies[0].mass.inertia_kgm2[2][2] = 1e3;
    let omega = 12.0;
    let lumped = LumpedModel::from_model(&model);
    let f0 = lumped.modes(HubCondition::Clamped).hz()[0];
    let mut mp = MeasureParams { duration_secs: 3.0, ..MeasureParams::default() };
    let still = rapier_frequencies_hz(&model, &mp, 1).unwrap()[0];
    mp.hub_rate_radps = omega;
    let spinning = rapier_frequencies_hz(&model, &mp, 1).unwrap()[0];
    assert!(spinning > still * 1.02, "no stiffening: {still} -> {spinning} Hz");

    let n = model.elements();
    let m = lumped.mass.view((1, 1), (n, n)).into_owned();
    let k = nalgebra::DMatrix::from_diagonal(&lumped.stiffness.rows(1, n).into_owned())
        + geometric_stiffness(&model, omega);
    let chol = m.cholesky().unwrap();
    let linv = chol.l().try_inverse().unwrap();
    let a = &linv * k * linv.transpose();
    let w2 = a.symmetric_eigen().eigenvalues.iter().cloned().fold(f64::INFINITY, f64::min);
    let f_hand = w2.sqrt() / (2.0 * std::f64::consts::PI);
    let w0 = 2.0 * std::f64::consts::PI * f0;
    let f_southwell = (w0 * w0 + (1.193 - 1.0) * omega * omega).sqrt() / (2.0 * std::f64::consts::PI);
    let rise = spinning - still;
    assert!(
        (rise / (f_hand - f0) - 1.0).abs() < 0.10,
        "rise {rise:.4} Hz vs geometric-stiffness {:.4} Hz",
        f_hand - f0
    );
    assert!(
        (rise / (f_southwell - f0) - 1.0).abs() < 0.20,
        "rise {rise:.4} Hz vs Southwell {:.4} Hz",
        f_southwell - f0
    );
}

/// In one process: The same model and input give bit-identical trajectories twice.
#[test]
fn trajectories_are_bit_identical_in_one_process() {
    let model = spec(8, Layout::Midpoint).build().unwrap();
    let run = || {
        let mut c = RapierChain::new(&model, ChainParams::default()).unwrap();
        let mut out = Vec::new();
        for s in 0..2000 {
            c.step(0.01 * (s as f64 * 0.01).sin());
            out.extend(c.state().q.iter().chain(&c.state().qd).map(|v| v.to_bits()));
        }
        out
    };
    assert_eq!(run(), run());
}

/// The engine's bodies carry exactly the generated mass properties, and their colliders are the
/// segment boxes the URDF shows.
#[test]
fn engine_bodies_carry_the_model_mass_properties() {
    let model = spec(4, Layout::Midpoint).build().unwrap();
    let mut chain = RapierChain::new(&model, ChainParams::default()).unwrap();
    // Rapier settles a body's mass properties at the start of its first step.
    chain.step(0.0);
    for (b, (body, (m, com, izz))) in model.bodies.iter().zip(chain.body_mass_properties()).enumerate() {
        let origin = model.joint_position_m(b);
        assert!((m / body.mass.mass_kg - 1.0).abs() < 1e-12, "body {b}");
        assert!((com[0] - (body.mass.com_m[0] - origin[0])).abs() < 1e-12, "body {b}");
        assert!((izz / body.mass.inertia_kgm2[2][2] - 1.0).abs() < 1e-9, "body {b}");
        let boxes = chain.collider_half_extents(b);
        assert_eq!(boxes.len(), body.visuals.len());
        for (h, v) in boxes.iter().zip(&body.visuals) {
            for (half, full) in h.iter().zip(&v.size_m) {
                assert!((2.0 * half - full).abs() < 1e-15);
            }
        }
    }
}

/// The engine's link poses agree with the planar kinematics the rest of flexlink uses.
#[test]
fn engine_poses_agree_with_planar_kinematics() {
    let model = spec(4, Layout::Midpoint).build().unwrap();
    let mut chain = RapierChain::new(&model, ChainParams::default()).unwrap();
    for _ in 0..300 {
        chain.step(0.05);
    }
    let fk = chain.planar().poses(&chain.state().q);
    for (b, (r, k)) in chain.body_poses().iter().zip(&fk).enumerate() {
        assert!(
            (r[0] - k.position_m[0]).abs() < 1e-9 && (r[1] - k.position_m[1]).abs() < 1e-9,
            "body {b}: {r:?} vs {k:?}"
        );
        let d =
            (r[2] - k.angle_rad + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        assert!(d.abs() < 1e-9, "body {b} angle {} vs {}", r[2], k.angle_rad);
    }
}

/// The run loop does not split a physics step at a sensor update; the rapier chain's sample inside
/// a step is interpolated (cubic Hermite in q between the step's ends, q'' the step's mean). What
/// that costs, against stepping to the sample (the first version's way: the step split there), on
/// the closed-loop step (two of 1/2400 s per 1/1200 s period) of the default device at N = 8 with
/// 1% damping, under a torque with 3 Hz and 21 Hz parts (mode 2), 1 s, a sample at a different
/// sixteenth of every step: both against a reference stepped at h/16 (numerical damping 16 times
/// smaller), read at the same instants. Measured, RMS of the difference over RMS of the reference:
/// hub angle 7.3e-4 interpolated, 4.6e-4 stepped to; tip acceleration 9.0% interpolated, 6.3%
/// stepped to. Both are dominated by the integrator at h (its numerical damping of the modes the
/// accelerometer sees); the interpolation adds about half again. Tried and worse: the cubic's own
/// q'' (77%), q'' linear between the step's ends (9.9%). The bounds below guard those figures.
#[test]
fn samples_inside_a_rapier_step_cost_little_against_stepping_to_them() {
    use flexlink::plant::backend::Axis;
    use flexlink::plant::backend::StepStart;
    use flexlink::plant::Plant;
    let model = BeamSpec { damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(8) }.build().unwrap();
    let h = 1.0 / 2400.0;
    let p = ChainParams { dt_secs: h, ..ChainParams::default() };
    let mut inside = Plant::rapier(&model, p, 0.0).unwrap();
    let mut split = Plant::rapier(&model, p, 0.0).unwrap();
    let mut fine = Plant::rapier(&model, p, 0.0).unwrap();
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    let (mut th, mut a) = (vec![], vec![]);
    for k in 0..2400 {
        let t = k as f64 * h;
        let w = 2.0 * std::f64::consts::PI;
        let tau = 0.05 * (w * 3.0 * t).sin() + 0.01 * (w * 21.0 * t).sin();
        let j = 1 + ((k as f64 * golden) % 1.0 * 15.0) as usize; // 1..=15 sixteenths
        let o = h * j as f64 / 16.0;
        inside.step(tau, h, StepStart::Keep);
        let read = inside.sample_in_step(o, Axis::Tangential);
        let (th_i, a_i) = (read.hub_angle_rad, read.accel_mps2);
        split.step(tau, o, StepStart::Forget);
        let (th_s, a_s) = (split.hub_angle_rad(), split.accel_mps2(Axis::Tangential));
        split.step(tau, h - o, StepStart::Forget);
        let mut at = (0.0, 0.0);
        for m in 1..=16 {
            fine.step(tau, h / 16.0, StepStart::Forget);
            if m == j {
                at = (fine.hub_angle_rad(), fine.accel_mps2(Axis::Tangential));
            }
        }
        th.push((th_i, th_s, at.0));
        a.push((a_i, a_s, at.1));
    }
    let rel = |v: &[(f64, f64, f64)], pick: fn(&(f64, f64, f64)) -> f64| {
        rms(v.iter().map(|x| pick(x) - x.2)) / rms(v.iter().map(|x| x.2))
    };
    let (th_i, th_s) = (rel(&th, |x| x.0), rel(&th, |x| x.1));
    let (a_i, a_s) = (rel(&a, |x| x.0), rel(&a, |x| x.1));
    println!("against h/16: hub interpolated {th_i:.3e}, stepped to {th_s:.3e}; tip accel interpolated {a_i:.3e}, stepped to {a_s:.3e}");
    assert!(th_i < 1.5e-3 && a_i < 0.12, "interpolated: hub {th_i:e}, tip accel {a_i:e}");
    assert!(th_i < 2.0 * th_s && a_i < 2.0 * a_s, "interpolated against stepped to");
}

/// The explicit springs (spring torques from the step's start, implicit joint damping, one
/// iteration) leave a mode's damping as the model has it: numerically `zeta (1 - zeta omega h)` to
/// first order, a few 1e-6 here. Measured on the default device with 1% first-mode damping at the
/// scenario's default step (5e-4 s) for N = 8 and 16, and undamped at N = 8 at half its stability
/// limit: mode 1 within 1e-4 of the model's ratio (the implicit springs add about 5e-3 at 1e-3 s,
/// `numerical_damping_is_beta_omega_h_over_two`).
#[test]
fn explicit_springs_add_no_measurable_damping_to_mode_one() {
    for n in [8, 16] {
        let model = BeamSpec { damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(n) }.build().unwrap();
        let want = LumpedModel::from_model(&model).modes(HubCondition::Free).damping_ratio[0];
        let p = ChainParams { dt_secs: 5e-4, spring_scheme: SpringScheme::Explicit, ..ChainParams::default() };
        let z = engine_damping_ratios(&model, p, 3.0, 1).unwrap();
        println!("N = {n}, 1% damping, explicit at 5e-4 s: mode 1 {:.6e} against {want:.6e}", z[0]);
        assert!((z[0] - want).abs() < 1e-4, "N = {n}: {:.3e} against {want:.3e}", z[0]);
    }
    let model = spec(8, Layout::Midpoint).build().unwrap();
    let h = 0.5 * explicit_step_limit(&model, HubCondition::Free).h_max_secs;
    let p = ChainParams { dt_secs: h, spring_scheme: SpringScheme::Explicit, ..ChainParams::default() };
    let z = engine_damping_ratios(&model, p, 3.0, 2).unwrap();
    println!("N = 8 undamped, explicit at {h:.3e} s: modes 1, 2 {:.3e}, {:.3e}", z[0], z[1]);
    assert!(z[0].abs() < 1e-4 && z[1].abs() < 1e-4, "{z:?}");
}

/// Where a mode would be unstable under explicit springs (the undamped N = 16 device at the shipped
/// 1/2400 s: its highest modes need a step under about 0.1 ms), `explicit` is refused with the
/// reason and `auto` falls back to the implicit springs, saying why once, and runs.
#[test]
fn the_stability_check_refuses_the_explicit_springs_and_auto_falls_back() {
    let model = spec(16, Layout::Midpoint).build().unwrap();
    let h = 1.0 / 2400.0;
    let limit = explicit_step_limit(&model, HubCondition::Free);
    assert!(limit.h_max_secs < h, "{limit:?}");
    let explicit = ChainParams { dt_secs: h, spring_scheme: SpringScheme::Explicit, ..ChainParams::default() };
    match RapierChain::new(&model, explicit) {
        Err(ChainError::Unstable(why)) => assert!(why.contains("mode") && why.contains("unstable"), "{why}"),
        other => panic!("explicit springs at an unstable step: {:?}", other.map(|c| c.spring_scheme())),
    }
    let auto = ChainParams { spring_scheme: SpringScheme::Auto, ..explicit };
    let (scheme, note) = resolve_scheme(&model, &auto).unwrap();
    assert_eq!(scheme, SpringScheme::Implicit);
    assert!(note.as_deref().is_some_and(|n| n.contains("implicitly")), "{note:?}");
    let mut c = RapierChain::new(&model, auto).unwrap();
    assert_eq!(c.spring_scheme(), SpringScheme::Implicit);
    assert_eq!(c.scheme_note(), note.as_deref());
    for k in 0..2400 {
        c.step(if k < 100 { 0.01 } else { 0.0 });
    }
    assert!(c.state().q.iter().chain(&c.state().qd).all(|v| v.is_finite() && v.abs() < 10.0));
    // With 1% damping the same chain is stable at that step: auto takes the explicit springs.
    let damped = BeamSpec { damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(16) }.build().unwrap();
    assert_eq!(resolve_scheme(&damped, &auto).unwrap(), (SpringScheme::Explicit, None));
    // A longer step than the check saw turns the explicit springs implicit, with the note.
    let mut c = RapierChain::new(&damped, ChainParams { dt_secs: 2e-4, ..auto }).unwrap();
    assert_eq!(c.spring_scheme(), SpringScheme::Explicit);
    c.set_dt(2e-3);
    assert_eq!(c.spring_scheme(), SpringScheme::Implicit);
    assert!(c.scheme_note().is_some());
}

/// The closed loop's step (1/2400 s) on the default device at N = 8 with 1% damping, under a torque
/// with 3 Hz and 21 Hz parts for 1 s: the tip deflection against a reference stepped at h/16 (with
/// either scheme, both shown), RMS of the difference over RMS of the reference, for the explicit
/// and the implicit springs. Measured: against the explicit reference 4.1e-3 explicit, 1.4e-2
/// implicit (3.5x); against the implicit one 4.5e-3 and 1.3e-2 (3.0x); the hub angle 3.6e-4 and
/// 7.7e-4. What is left of the explicit error is not numerical damping (below 1e-5 on mode 1,
/// `explicit_springs_add_no_measurable_damping_to_mode_one`); where it comes from is not measured.
/// The test asks 2.5x and a hub angle within 1e-3.
#[test]
fn explicit_springs_track_a_fine_reference_better_than_the_implicit_ones() {
    let model = BeamSpec { damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(8) }.build().unwrap();
    let h = 1.0 / 2400.0;
    let run = |scheme: SpringScheme, dt: f64| {
        let mut c =
            RapierChain::new(&model, ChainParams { dt_secs: dt, spring_scheme: scheme, ..ChainParams::default() })
                .unwrap();
        let per = (h / dt).round() as usize;
        let mut out = Vec::with_capacity(2400);
        for k in 0..2400 {
            let t = k as f64 * h;
            let w = 2.0 * std::f64::consts::PI;
            let tau = 0.05 * (w * 3.0 * t).sin() + 0.01 * (w * 21.0 * t).sin();
            for _ in 0..per {
                c.step(tau);
            }
            out.push((c.tip().deflection_m, c.state().q[0]));
        }
        out
    };
    let explicit = run(SpringScheme::Explicit, h);
    let implicit = run(SpringScheme::Implicit, h);
    for (name, reference) in
        [("explicit", run(SpringScheme::Explicit, h / 16.0)), ("implicit", run(SpringScheme::Implicit, h / 16.0))]
    {
        let err = |v: &[(f64, f64)], pick: fn(&(f64, f64)) -> f64| {
            rms(v.iter().zip(&reference).map(|(a, b)| pick(a) - pick(b))) / rms(reference.iter().map(pick))
        };
        let (e_tip, i_tip) = (err(&explicit, |x| x.0), err(&implicit, |x| x.0));
        let (e_hub, i_hub) = (err(&explicit, |x| x.1), err(&implicit, |x| x.1));
        println!("against the {name} springs at h/16: tip deflection explicit {e_tip:.3e}, implicit {i_tip:.3e}; hub angle explicit {e_hub:.3e}, implicit {i_hub:.3e}");
        assert!(2.5 * e_tip < i_tip, "tip: explicit {e_tip:.3e}, implicit {i_tip:.3e}");
        assert!(e_hub < 1e-3, "hub: explicit {e_hub:.3e}");
    }
}
