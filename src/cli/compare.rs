//! `flexlink compare`: two runs side by side.

use flexlink::io::staged::Existing;
use std::path::PathBuf;

use super::output::outln;
use anyhow::Result;
use clap::Args;

use flexlink::closed_loop::metrics::Chatter;
use flexlink::io::plot::write;
use flexlink::io::runlog::read_run;
use flexlink::studies::calibrate::target::Span;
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
    /// The part of each run the command's chatter is measured over, FROM..TO in seconds from its
    /// first sample (e.g. 4..10); the whole run by default.
    #[arg(long, value_name = "FROM..TO")]
    pub span: Option<Span>,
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
    let span = a.span.unwrap_or(Span::ALL);
    let c = compare(&ra, &rb, &short(&a.a), &short(&a.b), span)?;
    let rms = |c: &Option<Chatter>| c.as_ref().map(|c| c.rms_u);
    let peak = |c: &Option<Chatter>| c.as_ref().map(|c| c.peak_hz);
    if a.json {
        outln!(
            "{}",
            serde_json::json!({"itae_a": c.itae_a, "itae_b": c.itae_b, "hub_angle_rms_diff_rad": c.hub_angle_rms_diff_rad,
                "chatter_rms_u_a": rms(&c.chatter_a), "chatter_peak_hz_a": peak(&c.chatter_a),
                "chatter_rms_u_b": rms(&c.chatter_b), "chatter_peak_hz_b": peak(&c.chatter_b)})
        )?;
    } else {
        let itae = |v: Option<f64>| v.map_or("none (no reference)".to_string(), |v| format!("{v:.4}"));
        let chat = |c: &Option<Chatter>| {
            c.as_ref().map_or("too short to measure".to_string(), |c| {
                format!("{:.3} u RMS, peak {:.2} Hz", c.rms_u, c.peak_hz)
            })
        };
        let over = match (span.from_secs, span.to_secs) {
            (f, t) if f == 0.0 && t.is_infinite() => "the whole run".to_string(),
            (f, t) if t.is_infinite() => format!("{f} s to the end"),
            (f, t) => format!("{f}-{t} s"),
        };
        outln!("A {na}: ITAE {}; command chatter over {over}: {}", itae(c.itae_a), chat(&c.chatter_a))?;
        outln!("B {nb}: ITAE {}; command chatter over {over}: {}", itae(c.itae_b), chat(&c.chatter_b))?;
        outln!("hub angle RMS difference {:.4} rad", c.hub_angle_rms_diff_rad)?;
    }
    if let Some(out) = &a.out {
        write(&c.figure, out, Existing::replace_if(a.force))?;
        s.note(format!("wrote {}", out.display()));
    }
    Ok(())
}
