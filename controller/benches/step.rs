//! Time per `step` of the controllers, estimators included (f32, as on the device).

use criterion::{criterion_group, criterion_main, Criterion};
use flexlink_controller::pid::{HubPid, PidParams};
use flexlink_controller::smc::{AdaptiveSmc, Intelligent, SmcParams};
use flexlink_controller::{Controller, Measurement, Trajectory};
use std::hint::black_box;

/// The inputs a controller is timed on.
#[derive(Clone, Copy)]
enum Inputs {
    /// A hub angle unrelated to the reference (0.7 sin 3t) and a 40 rad/s tip ringing: `s` swings
    /// far outside the boundary layer, so most neurons sit far from it.
    Wide,
    /// The hub tracking the reference to within 0.02 rad, a small tip ringing: `s` stays near the
    /// boundary layer and every neuron is active (every `exp` takes its full path).
    Tracking,
}

/// Inputs precomputed, so only `step` is timed: 10 s of samples at 1 kHz, cycled; timestamps keep
/// increasing across cycles.
fn bench<C: Controller<f32>>(c: &mut Criterion, name: &str, inputs: Inputs, mut ctl: C) {
    let inputs: Vec<_> = (0..10_000u64)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let r = Trajectory::PAPER.sample::<f64>(t);
            let m = match inputs {
                Inputs::Wide => (0.7 * (3.0 * t).sin(), 2.0 * (40.0 * t).sin()),
                Inputs::Tracking => (r.pos_rad + 0.02 * (7.0 * t).sin(), 0.2 * (40.0 * t).sin()),
            };
            ((m.0 as f32, m.1 as f32), Trajectory::PAPER.sample::<f32>(t))
        })
        .collect();
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            let ((angle, accel), r) = &inputs[(k % 10_000) as usize];
            let m = Measurement {
                timestamp_us: k * 1000,
                hub_angle_rad: *angle,
                tip_accel_mps2: *accel,
                link_deflection_rad: None,
            };
            black_box(ctl.step(black_box(&m), black_box(r)))
        })
    });
}

fn steps(c: &mut Criterion) {
    eprintln!(
        "size_of: Intelligent<f32, 7> = {} B, AdaptiveSmc<f32> = {} B, HubPid<f32> = {} B",
        std::mem::size_of::<Intelligent<f32, 7>>(),
        std::mem::size_of::<AdaptiveSmc<f32>>(),
        std::mem::size_of::<HubPid<f32>>()
    );
    let intelligent = || Intelligent::<f32, 7>::intelligent(SmcParams::default()).unwrap();
    bench(c, "intelligent_f32_7_step", Inputs::Wide, intelligent());
    bench(c, "intelligent_f32_7_step_tracking", Inputs::Tracking, intelligent());
    bench(c, "adaptive_f32_step", Inputs::Wide, AdaptiveSmc::<f32>::adaptive(SmcParams::default()).unwrap());
    bench(c, "pid_f32_step", Inputs::Wide, HubPid::<f32>::new(PidParams::default()).unwrap());
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = steps
}
criterion_main!(benches);
