//! Wall time per physics step for the rapier chain (both spring schemes) and the lumped backend,
//! N = 1..32, on the default device with 1% first-mode damping at the closed loop's step (1/2400 s,
//! where the explicit springs are stable for every N here).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use flexlink::plant::beam::{BeamSpec, Damping};
use flexlink::plant::chain::{ChainParams, RapierChain, SpringScheme};
use flexlink::plant::lumped::LumpedModel;
use flexlink::plant::modal::ModalStepper;

fn steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("physics_step");
    for n in [1usize, 2, 4, 8, 16, 32] {
        let model = BeamSpec { damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(n) }.build().unwrap();
        let h = 1.0 / 2400.0;
        let mut k = 0u64;
        for (name, scheme) in [("rapier_explicit", SpringScheme::Explicit), ("rapier_implicit", SpringScheme::Implicit)]
        {
            let p = ChainParams { dt_secs: h, spring_scheme: scheme, ..ChainParams::default() };
            let mut chain = RapierChain::new(&model, p).unwrap();
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    k += 1;
                    chain.step(1e-3 * ((k % 1000) as f64 * 6.283e-3).sin());
                })
            });
        }
        let mut sim = ModalStepper::new(LumpedModel::from_model(&model), h).unwrap();
        g.bench_with_input(BenchmarkId::new("lumped", n), &n, |b, _| {
            b.iter(|| {
                k += 1;
                sim.step(1e-3 * ((k % 1000) as f64 * 6.283e-3).sin());
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = steps
}
criterion_main!(benches);
