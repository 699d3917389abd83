//! Wall time per physics step for the rapier chain and the lumped backend, N = 1..32, at the default
//! step (dt = 1 ms: real-time factor = 1 ms / time per step).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use flexlink::plant::beam::BeamSpec;
use flexlink::plant::chain::{ChainParams, RapierChain};
use flexlink::plant::lumped::LumpedModel;
use flexlink::plant::modal::ModalStepper;

fn steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("physics_step");
    for n in [1usize, 2, 4, 8, 16, 32] {
        let model = BeamSpec::default_device(n).build().unwrap();
        let mut chain = RapierChain::new(&model, ChainParams::default()).unwrap();
        let mut k = 0u64;
        g.bench_with_input(BenchmarkId::new("rapier", n), &n, |b, _| {
            b.iter(|| {
                k += 1;
                chain.step(1e-3 * ((k % 1000) as f64 * 6.283e-3).sin());
            })
        });
        let mut sim = ModalStepper::new(LumpedModel::from_model(&model), 1e-3).unwrap();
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
