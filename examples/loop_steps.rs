//! Steps the shipped hub PD on the lumped backend (N = 8, 1.2 kHz), metrics skipped, for the number
//! of control samples given: what `tools/bench/instructions.py` counts the instructions of under
//! callgrind (the run at two lengths, so that the start cancels).
//!
//!     cargo run --release --example loop_steps -- 20000

use flexlink::closed_loop::overrides::Override;
use flexlink::closed_loop::sim::{MetricsMode, Sim};
use flexlink::io::scenario_file::load_with;

fn main() -> anyhow::Result<()> {
    let n: u64 = std::env::args().nth(1).unwrap_or_else(|| "1000".into()).parse()?;
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hub-pd.toml");
    let set = [Override::parse("physics.backend=\"lumped\"")?, Override::parse("duration_secs=1e5")?];
    let loaded = load_with(&file, &set)?;
    let mut sim = Sim::new(&loaded)?;
    sim.set_metrics(MetricsMode::Skipped);
    let mut angle = 0.0;
    for k in 0..n {
        let o = sim.step(if k % 2400 < 1200 { 0.5 } else { -0.5 })?.ok_or_else(|| anyhow::anyhow!("the run ended"))?;
        angle = o.sensors.hub_angle_rad;
    }
    println!("{n} samples, hub angle {angle:.6} rad");
    Ok(())
}
