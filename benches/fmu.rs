//! What the FMU costs over the loop it wraps: one communication step of one control period on the
//! lumped backend (the default device, N = 8, 1.2 kHz), as `fmi2DoStep` does it (the instance's
//! checks, then the loop), against one `Sim::step` of the same scenario; and the same on the rapier
//! chain. docs/performance.md quotes the medians.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use flexlink::closed_loop::sim::Sim;
use flexlink::fmu::instance::Instance;
use flexlink::fmu::variables::{of_signal, Signal, Value};
use flexlink::fmu::{guid, SCENARIO_RESOURCE};
use flexlink::io::scenario_file::from_text;

/// A PD scenario's text long enough never to end inside a measurement.
fn text(backend: &str) -> String {
    format!(
        "duration_secs = 100000.0\n[model]\nbeam = {{}}\nelements = 8\ndamping_ratio = 0.01\n\
         [physics]\nbackend = \"{backend}\"\n[controller]\nkind = \"pid\"\nkp = 6.0\nkd = 0.4\nki = 0.0\n"
    )
}

fn steps(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    for backend in ["lumped", "rapier"] {
        let mut g = c.benchmark_group(format!("one_control_period_{backend}_n8"));
        let text = text(backend);
        let loaded = from_text(&text, Path::new("pd.toml"), dir.path()).unwrap();
        let mut sim = Sim::new(loaded).unwrap();
        let mut k = 0u64;
        g.bench_function("sim_step", |b| {
            b.iter(|| {
                k += 1;
                sim.step(if k % 2400 < 1200 { 0.5 } else { -0.5 }).unwrap()
            })
        });
        std::fs::write(dir.path().join(SCENARIO_RESOURCE), &text).unwrap();
        let mut fmu = Instance::new(dir.path(), &guid(&text)).unwrap();
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        let u = of_signal(fmu.variables(), Signal::CommandU).unwrap().value_reference;
        let h = 1.0 / 1200.0;
        let mut t = 0.0;
        let mut k = 0u64;
        g.bench_function("fmu_do_step", |b| {
            b.iter(|| {
                k += 1;
                fmu.set(u, Value::Real(if k % 2400 < 1200 { 0.5 } else { -0.5 })).unwrap();
                fmu.do_step(t, h).unwrap();
                t = fmu.time_secs();
            })
        });
        g.finish();
    }
}

criterion_group!(benches, steps);
criterion_main!(benches);
