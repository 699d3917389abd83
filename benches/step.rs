//! One control sample of the loop, `Sim::step`, on the shipped hub PD scenario (the steel strip,
//! N = 8, 1.2 kHz) on the lumped backend: with the run's metrics kept (as `run` and `flexlink.Sim`
//! keep them) and skipped (as the learning environments skip them: their reward scores the run).
//! tools/bench/vector_env.py compares the environments' steps with these medians.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use flexlink::closed_loop::overrides::Override;
use flexlink::closed_loop::sim::{MetricsMode, Sim};
use flexlink::io::scenario_file::load_with;

fn steps(c: &mut Criterion) {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/hub-pd.toml");
    let set = [Override::parse("physics.backend=\"lumped\"").unwrap(), Override::parse("duration_secs=1e5").unwrap()];
    let loaded = load_with(&file, &set).unwrap();
    let mut g = c.benchmark_group("hub_pd_lumped_one_sample");
    for (name, mode) in [("metrics_kept", MetricsMode::Kept), ("metrics_skipped", MetricsMode::Skipped)] {
        let mut sim = Sim::new(&loaded).unwrap();
        sim.set_metrics(mode);
        let mut k = 0u64;
        g.bench_function(name, |b| {
            b.iter(|| {
                k += 1;
                sim.step(if k % 2400 < 1200 { 0.5 } else { -0.5 }).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
