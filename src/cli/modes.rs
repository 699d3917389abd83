//! `flexlink modes`: natural frequencies of a URDF from the engine, the lumped model and the beam.

use std::path::PathBuf;

use super::output::outln;
use anyhow::{Context, Result};
use clap::Args;

use flexlink::plant::model::HubCondition;
use flexlink::plant::modes::{report, MeasureParams};
use flexlink::plant::urdf::load_urdf;

/// Arguments of `flexlink modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// The URDF model.
    pub model: PathBuf,
    /// Print JSON: {"elements", "rapier_hz", "lumped_hz", "beam_hz"}.
    #[arg(long)]
    pub json: bool,
    /// Hold the hub still.
    #[arg(long)]
    pub clamped: bool,
}

pub(super) fn modes(a: &ModesArgs) -> Result<()> {
    let model = load_urdf(&a.model)?;
    let hub = if a.clamped { HubCondition::Clamped } else { HubCondition::Free };
    let r = report(&model, hub, 4, &MeasureParams::default())
        .with_context(|| format!("measuring {}", a.model.display()))?;
    if a.json {
        outln!("{}", serde_json::to_string(&r)?)?;
    } else {
        let hub = if a.clamped { "clamped hub" } else { "free hub" };
        outln!("{}: {} elements, {hub}", a.model.display(), r.elements)?;
        outln!("{:>6} {:>12} {:>12} {:>12} {:>10}", "mode", "rapier Hz", "lumped Hz", "beam Hz", "vs beam")?;
        for i in 0..r.lumped_hz.len().max(r.rapier_hz.len()) {
            let cell = |v: Option<&f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
            let err = match (r.rapier_hz.get(i), r.beam_hz.get(i)) {
                (Some(a), Some(b)) => format!("{:+.3}%", 100.0 * (a / b - 1.0)),
                _ => "-".into(),
            };
            outln!(
                "{:>6} {:>12} {:>12} {:>12} {:>10}",
                i + 1,
                cell(r.rapier_hz.get(i)),
                cell(r.lumped_hz.get(i)),
                cell(r.beam_hz.get(i)),
                err
            )?;
        }
    }
    Ok(())
}
