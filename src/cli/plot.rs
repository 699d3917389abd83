//! `flexlink plot`: a run or a sweep table as a figure (SVG, PNG or PDF, by the file's extension).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::Session;
use flexlink::io::plot::{histogram_figure, run_figure, sweep_figure, write, Mark};
use flexlink::io::runlog::read_run;
use flexlink::io::staged::Existing;

/// Arguments of `flexlink plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A run MCAP, a 10-column log, or a sweep table (sweep.csv).
    pub input: PathBuf,
    /// The figure: FILE.svg, FILE.png (300 dpi) or FILE.pdf (default: the input's name with .svg).
    #[arg(long, value_name = "FILE.svg|png|pdf")]
    pub out: Option<PathBuf>,
    /// For sweep tables: a histogram of this metric over the rows instead (Monte Carlo).
    #[arg(long, value_name = "METRIC")]
    pub histogram: Option<String>,
    /// With --histogram: a value to mark across it, e.g. the logged one: VALUE or VALUE=LABEL.
    #[arg(long, value_name = "VALUE[=LABEL]", requires = "histogram")]
    pub mark: Vec<String>,
    /// For sweep tables: the metrics to plot against N.
    #[arg(long, value_delimiter = ',', default_value = "itae,tip_accel_rms_mps2,max_abs_u")]
    pub metrics: Vec<String>,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

fn mark(s: &str) -> Result<Mark> {
    let (v, label) = s.split_once('=').unwrap_or((s, "logged"));
    let x = v.trim().parse::<f64>().with_context(|| format!("--mark {s:?}: {v:?} is not a number"))?;
    Ok(Mark { x, label: label.trim().to_string() })
}

pub(super) fn plot(a: &PlotArgs, s: &Session) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.input.with_extension("svg"));
    flexlink::io::plot::Format::of(&out)?;
    let head = std::fs::read(&a.input).with_context(|| format!("reading {}", a.input.display()))?;
    let is_sweep = head.starts_with(b"index,");
    let fig = if let (true, Some(m)) = (is_sweep, &a.histogram) {
        let marks = a.mark.iter().map(|m| mark(m)).collect::<Result<Vec<_>>>()?;
        histogram_figure(&String::from_utf8_lossy(&head), m, 20, &marks)
            .with_context(|| format!("{}", a.input.display()))?
    } else if is_sweep {
        let metrics: Vec<&str> = a.metrics.iter().map(String::as_str).collect();
        sweep_figure(&String::from_utf8_lossy(&head), &metrics).with_context(|| format!("{}", a.input.display()))?
    } else {
        run_figure(&read_run(&a.input)?)
    };
    write(&fig, &out, Existing::replace_if(a.force))?;
    s.note(format!("wrote {}", out.display()));
    Ok(())
}
