//! `flexlink bode`: the loop's frequency response broken at the command (the plant's linear model
//! times the scenario's own controller, measured inside its boundary layer), its -180-degree
//! crossovers, and its Bode plot.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::output::outln;
use super::Session;
use flexlink::closed_loop::loop_response::{log_frequencies, loop_response, LoopPoint, LoopResponse};
use flexlink::closed_loop::overrides::Override;
use flexlink::io::plot::{bode_figure, write, Mark};
use flexlink::io::scenario_file::load_with;
use flexlink::io::staged::Existing;

/// Arguments of `flexlink bode`.
#[derive(Debug, Args)]
pub struct BodeArgs {
    /// The scenarios (TOML): each one's plant, actuator, control period and controller (one loop
    /// each, drawn together).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Lowest frequency (Hz).
    #[arg(long, default_value_t = 1.0)]
    pub from_hz: f64,
    /// Highest frequency (Hz), below half the control rate.
    #[arg(long, default_value_t = 100.0)]
    pub to_hz: f64,
    /// Frequencies, spaced evenly on a logarithmic axis.
    #[arg(long, default_value_t = 120)]
    pub points: usize,
    /// Draw the Bode plot: FILE.svg, FILE.png or FILE.pdf.
    #[arg(long, value_name = "FILE.svg|png|pdf")]
    pub out: Option<PathBuf>,
    /// A frequency to mark across the plot, e.g. a log's chatter: HZ or HZ=LABEL (repeatable).
    #[arg(long, value_name = "HZ[=LABEL]")]
    pub mark: Vec<String>,
    /// Override a key of every scenario (repeatable), as `run --set`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Override::parse)]
    pub sets: Vec<Override>,
    /// Print JSON: the crossovers, and per frequency the loop's gain and phase.
    #[arg(long)]
    pub json: bool,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

fn mark(s: &str) -> Result<Mark> {
    let (v, label) = s.split_once('=').unwrap_or((s, ""));
    let x = v.trim().parse::<f64>().ok().filter(|x| x.is_finite() && *x > 0.0);
    let x = x.with_context(|| format!("--mark {s:?}: {v:?} is not a positive frequency (Hz)"))?;
    Ok(Mark { x, label: if label.is_empty() { format!("{x} Hz") } else { label.trim().to_string() } })
}

fn loop_json(path: &std::path::Path, r: &LoopResponse) -> serde_json::Value {
    let crossovers: Vec<_> = r
        .crossovers
        .iter()
        .map(|c| serde_json::json!({"freq_hz": c.freq_hz, "gain": c.gain, "falling": c.falling}))
        .collect();
    let points: Vec<_> = r
        .points
        .iter()
        .map(|p| serde_json::json!({"freq_hz": p.freq_hz, "gain": p.open_loop.norm(), "phase_deg": p.phase_deg()}))
        .collect();
    let oscillation = r.oscillation().map(|c| c.freq_hz);
    serde_json::json!({"scenario": path.display().to_string(), "crossovers": crossovers, "oscillation_hz": oscillation, "points": points})
}

fn print_loop(path: &std::path::Path, r: &LoopResponse, a: &BodeArgs, marks: &[Mark]) -> std::io::Result<()> {
    outln!("{}: the loop broken at the command, {} to {} Hz", path.display(), a.from_hz, a.to_hz)?;
    if r.crossovers.is_empty() {
        outln!("  the phase does not reach -180 degrees in this range")?;
    }
    for c in &r.crossovers {
        let sense = if c.falling { "falling" } else { "rising" };
        outln!("  phase -180 deg at {:.2} Hz ({sense}), |L| = {:.3}", c.freq_hz, c.gain)?;
    }
    match r.oscillation() {
        Some(c) => outln!("  the loop can oscillate at {:.2} Hz: the lowest crossover with |L| > 1", c.freq_hz)?,
        None => outln!("  no crossover has |L| > 1: the linear loop does not oscillate")?,
    }
    for m in marks {
        let near = |p: &&LoopPoint| (p.freq_hz / m.x).ln().abs();
        if let Some(p) = r.points.iter().min_by(|x, y| near(x).total_cmp(&near(y))) {
            outln!(
                "  at {} ({:.2} Hz): |L| = {:.3}, phase {:.1} deg",
                m.label,
                p.freq_hz,
                p.open_loop.norm(),
                p.phase_deg()
            )?;
        }
    }
    Ok(())
}

pub(super) fn bode(a: &BodeArgs, s: &Session) -> Result<()> {
    let marks = a.mark.iter().map(|m| mark(m)).collect::<Result<Vec<_>>>()?;
    if let Some(out) = &a.out {
        flexlink::io::plot::Format::of(out)?;
    }
    if !(a.from_hz > 0.0 && a.to_hz > a.from_hz && a.to_hz.is_finite()) || a.points < 2 {
        anyhow::bail!(
            "--from-hz {} --to-hz {} --points {}: need 0 < FROM < TO and at least 2 points",
            a.from_hz,
            a.to_hz,
            a.points
        );
    }
    let freqs = log_frequencies(a.from_hz, a.to_hz, a.points);
    let mut loops = Vec::new();
    for path in &a.scenarios {
        let loaded = load_with(path, &a.sets)?;
        let nyquist = 0.5 / loaded.scenario.timing.period_secs;
        if a.to_hz >= nyquist {
            anyhow::bail!(
                "--to-hz {}: must lie below half the control rate of {} ({nyquist} Hz)",
                a.to_hz,
                path.display()
            );
        }
        let r = loop_response(&loaded, &freqs).with_context(|| format!("the loop of {}", path.display()))?;
        loops.push((path, r));
    }
    if a.json {
        let all: Vec<_> = loops.iter().map(|(path, r)| loop_json(path, r)).collect();
        outln!("{}", serde_json::Value::Array(all))?;
    } else {
        for (path, r) in &loops {
            print_loop(path, r, a, &marks)?;
        }
    }
    if let Some(out) = &a.out {
        let stem = |p: &std::path::Path| {
            p.file_stem().map_or_else(|| p.display().to_string(), |s| s.to_string_lossy().into_owned())
        };
        let names: Vec<String> = loops.iter().map(|(p, _)| stem(p)).collect();
        let named: Vec<(&str, &LoopResponse)> =
            names.iter().map(String::as_str).zip(loops.iter().map(|(_, r)| r)).collect();
        write(&bode_figure(&named, &marks), out, Existing::replace_if(a.force))?;
        s.note(format!("wrote {}", out.display()));
    }
    Ok(())
}
