//! Time per `step` of the controllers, estimators included (f32, as on the device).

use criterion::{criterion_group, criterion_main, Criterion};
use flexlink_controller::pid::{HubPid, PidParams};
use flexlink_controller::smc::{AdaptiveSmc, Intelligent, SmcParams};
use flexlink_controller::{Controller, Measurement, Trajectory};
use std::hint::black_box;

/// Inputs precomputed, so only `step` is timed: 10 s of samples at 1 kHz, cycled; timestamps keep
/// increasing across cycles.
fn bench<C: Controller<f32>>(c: &mut Criterion, name: &str, mut ctl: C) {
    let inputs: Vec<_> = (0..10_000u64)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let m = (0.7 * (3.0 * t).sin() as f32, (2.0 * (40.0 * t).sin()) as f32);
            (m, Trajectory::PAPER.sample::<f32>(t))
        })
        .collect();
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            let ((angle, accel), r) = &inputs[(k % 10_000) as usize];
            let m = Measurement { timestamp_us: k * 1000, hub_angle_rad: *angle, tip_accel_mps2: *accel };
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
    bench(c, "intelligent_f32_7_step", Intelligent::<f32, 7>::intelligent(SmcParams::default()).unwrap());
    bench(c, "adaptive_f32_step", AdaptiveSmc::<f32>::adaptive(SmcParams::default()).unwrap());
    bench(c, "pid_f32_step", HubPid::<f32>::new(PidParams::default()).unwrap());
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = steps
}
criterion_main!(benches);
