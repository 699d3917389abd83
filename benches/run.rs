//! Wall time of the paper scenario (10 s, default model N = 8), with and without MCAP output, and
//! of the lumped backend.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use flexlink::closed_loop::run::run;
use flexlink::closed_loop::scenario::{load, Backend};
use flexlink::io::mcap::{McapRecorder, RunInfo};

fn runs(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let loaded = load(&root.join("scenarios/paper-intelligent.toml")).unwrap();
    let mut g = c.benchmark_group("paper_intelligent_10s_n8");
    g.sample_size(10);
    g.bench_function("no_output", |b| b.iter(|| run(&loaded, &mut [], &mut |_| {}).unwrap()));
    let out = std::env::temp_dir().join(format!("flexlink-bench-{}.mcap", std::process::id()));
    g.bench_function("with_mcap", |b| {
        b.iter(|| {
            let info = RunInfo {
                scenario_file: "paper-intelligent.toml",
                scenario_text: &loaded.text,
                urdf_text: &loaded.urdf_text,
                seed: 1,
            };
            let mut rec = McapRecorder::create(&out, true, &loaded.model, &info, 60.0).unwrap();
            run(&loaded, &mut [&mut rec], &mut |_| {}).unwrap();
            rec.finish().unwrap();
        })
    });
    let mut lumped = loaded.clone();
    lumped.scenario.physics.backend = Backend::Lumped;
    g.bench_function("lumped_backend", |b| b.iter(|| run(&lumped, &mut [], &mut |_| {}).unwrap()));
    g.finish();
    let _ = std::fs::remove_file(&out);
}

criterion_group!(benches, runs);
criterion_main!(benches);
