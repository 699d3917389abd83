//! `flexlink compare`: two runs side by side.

use flexlink::io::staged::Existing;
use std::path::PathBuf;

use super::output::outln;
use anyhow::Result;
use clap::Args;

use flexlink::io::plot::write;
use flexlink::io::runlog::read_run;
use flexlink::studies::compare::compare;

/// Arguments of `flexlink compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Run A (MCAP or 10-column log).
    pub a: PathBuf,
    /// Run B (MCAP or 10-column log).
    pub b: PathBuf,
    /// Also draw the comparison: FILE.svg, FILE.png or FILE.pdf.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

pub(super) fn compare_runs(a: &CompareArgs, s: &super::Session) -> Result<()> {
    let (ra, rb) = (read_run(&a.a)?, read_run(&a.b)?);
    let (na, nb) = (a.a.display().to_string(), a.b.display().to_string());
    // The figure's legend names each run by its file's stem.
    let short = |p: &std::path::Path| {
        p.file_stem().map_or_else(|| p.display().to_string(), |s| s.to_string_lossy().into_owned())
    };
    let c = compare(&ra, &rb, &short(&a.a), &short(&a.b))?;
    if a.json {
        outln!(
            "{}",
            serde_json::json!({"itae_a": c.itae_a, "itae_b": c.itae_b, "hub_angle_rms_diff_rad": c.hub_angle_rms_diff_rad})
        )?;
    } else {
        let itae = |v: Option<f64>| v.map_or("none (no reference)".to_string(), |v| format!("{v:.4}"));
        outln!("A {na}: ITAE {}", itae(c.itae_a))?;
        outln!("B {nb}: ITAE {}", itae(c.itae_b))?;
        outln!("hub angle RMS difference {:.4} rad", c.hub_angle_rms_diff_rad)?;
    }
    if let Some(out) = &a.out {
        write(&c.figure, out, Existing::replace_if(a.force))?;
        s.note(format!("wrote {}", out.display()));
    }
    Ok(())
}
