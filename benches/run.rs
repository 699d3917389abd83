//! Wall time of whole 10-s closed-loop runs:
//! - the paper scenario (default model N = 8) on the rapier chain, with and without the MCAP, and on
//!   the lumped backend, alone, with the MCAP and with the live view (no client, unpaced);
//! - the hub PD on the default device against N (lumped 1..64, rapier 1..32) and against the loop
//!   rate (300, 1200, 4800 Hz at N = 8);
//! - the as-run intelligent experiment (rig model N = 16) on the lumped backend, its clock replayed
//!   from the published log.
//!
//! `python3 tools/bench/cost_table.py` turns the medians into docs/performance.md's cost table with fitted
//! growth exponents.

use flexlink::io::staged::Existing;
use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::closed_loop::scenario::{Backend, Loaded};
use flexlink::io::live::{LiveOptions, LiveView};
use flexlink::io::mcap::{McapRecorder, Profile, RunInfo};
use flexlink::io::scenario_file::{from_text, load};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One run of the paper scenario writing its MCAP (Foxglove's profile) to `out`.
fn run_with_mcap(loaded: &Loaded, out: &Path) {
    run_with_profile(loaded, out, Profile::Foxglove);
}

/// One run of the paper scenario writing its MCAP in `profile` to `out`.
fn run_with_profile(loaded: &Loaded, out: &Path, profile: Profile) {
    let info = RunInfo { profile, ..RunInfo::of(loaded, "paper-intelligent.toml") };
    let mut rec = McapRecorder::create(out, Existing::Replace, &loaded.model, &info, 60.0).unwrap();
    run(loaded, &mut [&mut rec], Hooks::default()).unwrap();
    rec.finish().unwrap();
}

fn paper(c: &mut Criterion) {
    let loaded = load(&root().join("scenarios/paper-intelligent.toml")).unwrap();
    let mut g = c.benchmark_group("paper_intelligent_10s_n8");
    g.sample_size(10);
    g.bench_function("no_output", |b| b.iter(|| run(&loaded, &mut [], Hooks::default()).unwrap()));
    let out = std::env::temp_dir().join(format!("flexlink-bench-{}.mcap", std::process::id()));
    g.bench_function("with_mcap", |b| b.iter(|| run_with_mcap(&loaded, &out)));
    eprintln!("MCAP of the rapier run: {} bytes", std::fs::metadata(&out).map_or(0, |m| m.len()));
    let mut lumped = loaded.clone();
    lumped.scenario.physics.backend = Backend::Lumped;
    g.bench_function("lumped_backend", |b| b.iter(|| run(&lumped, &mut [], Hooks::default()).unwrap()));
    // Where the physics is cheap, the recorders' own cost shows.
    g.bench_function("lumped_with_mcap", |b| b.iter(|| run_with_mcap(&lumped, &out)));
    eprintln!("MCAP of the lumped run: {} bytes", std::fs::metadata(&out).map_or(0, |m| m.len()));
    // The ROS 2 profile instead (CDR, written here).
    g.bench_function("with_ros2_mcap", |b| b.iter(|| run_with_profile(&loaded, &out, Profile::Ros2)));
    g.bench_function("lumped_with_ros2_mcap", |b| b.iter(|| run_with_profile(&lumped, &out, Profile::Ros2)));
    eprintln!("ROS 2 MCAP of the lumped run: {} bytes", std::fs::metadata(&out).map_or(0, |m| m.len()));
    // The live view with no client, unpaced: the server's start and stop and the publishing.
    let live = LiveOptions {
        host: "127.0.0.1".into(),
        port: 0,
        speed: 1e9,
        wait_secs: 0.0,
        scene_hz: 60.0,
        interrupt: Default::default(),
    };
    g.bench_function("lumped_with_live", |b| {
        b.iter(|| {
            let mut view = LiveView::start(&lumped.model, &live).unwrap();
            run(&lumped, &mut [&mut view], Hooks::default()).unwrap();
            view.finish();
        })
    });
    g.finish();
    let _ = std::fs::remove_file(&out);
}

/// The hub PD on the default device built with `n` elements, 10 s.
fn pd(n: usize, backend: &str, period_secs: f64) -> Loaded {
    let text = format!(
        "duration_secs = 10.0\n[model]\nbeam = {{}}\nelements = {n}\ndamping_ratio = 0.01\n\
         [physics]\nbackend = \"{backend}\"\n[timing]\nperiod_secs = {period_secs:?}\n\
         [controller]\nkind = \"pid\"\nkp = 6.0\nkd = 0.4\nki = 0.0\n"
    );
    from_text(&text, Path::new("pd.toml"), &root()).unwrap()
}

fn against_n(c: &mut Criterion) {
    let mut g = c.benchmark_group("pd_10s_vs_n");
    g.sample_size(10);
    // To N = 64: at N = 128 the lumped backend refuses the default device (its one coupled block of
    // 258 states is not diagonalisable to working accuracy; docs/performance.md).
    for n in [1usize, 2, 4, 8, 16, 32, 64] {
        let l = pd(n, "lumped", 1.0 / 1200.0);
        g.bench_with_input(BenchmarkId::new("lumped", n), &n, |b, _| {
            b.iter(|| run(&l, &mut [], Hooks::default()).unwrap())
        });
    }
    for n in [1usize, 2, 4, 8, 16, 32] {
        let l = pd(n, "rapier", 1.0 / 1200.0);
        g.bench_with_input(BenchmarkId::new("rapier", n), &n, |b, _| {
            b.iter(|| run(&l, &mut [], Hooks::default()).unwrap())
        });
    }
    g.finish();
}

fn against_rate(c: &mut Criterion) {
    let mut g = c.benchmark_group("pd_10s_n8_vs_loop_hz");
    g.sample_size(10);
    for hz in [300usize, 1200, 4800] {
        for backend in ["lumped", "rapier"] {
            let l = pd(8, backend, 1.0 / hz as f64);
            g.bench_with_input(BenchmarkId::new(backend, hz), &hz, |b, _| {
                b.iter(|| run(&l, &mut [], Hooks::default()).unwrap())
            });
        }
    }
    g.finish();
}

fn as_run_replay(c: &mut Criterion) {
    let dir = root().join("scenarios");
    let base = std::fs::read_to_string(dir.join("paper-as-run-intelligent.toml")).unwrap();
    let mut g = c.benchmark_group("as_run_intelligent_10s_n16");
    g.sample_size(20);
    // The shipped scenario runs on the lumped backend and replays its log's clock; the regular
    // clock is the same file without `timing.replay_log` (its 1 kHz period, no stalls).
    assert!(base.contains("backend = \"lumped\""), "the as-run scenario runs on the lumped backend");
    let replayed = base.clone();
    let lumped: String = base.lines().filter(|l| !l.starts_with("replay_log")).map(|l| format!("{l}\n")).collect();
    assert!(lumped.len() < replayed.len(), "the as-run scenario replays a log");
    for (name, text) in [("lumped_regular_clock", &lumped), ("lumped_replayed_log_clock", &replayed)] {
        let l = from_text(text, &dir.join("as-run.toml"), &dir).unwrap();
        g.bench_function(name, |b| b.iter(|| run(&l, &mut [], Hooks::default()).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, paper, against_n, against_rate, as_run_replay);
criterion_main!(benches);
