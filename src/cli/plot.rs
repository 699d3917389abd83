//! `flexlink plot`: a run or a sweep table as SVG.

use crate::io::staged::Existing;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use crate::io::plot::{histogram_figure, run_figure, sweep_figure, write_svg};
use crate::io::runlog::read_run;

/// Arguments of `flexlink plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A run MCAP, a 10-column log, or a sweep table (sweep.csv).
    pub input: PathBuf,
    /// Output SVG (default: the input's name with .svg).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// For sweep tables: a histogram of this metric over the rows instead (Monte Carlo).
    #[arg(long)]
    pub histogram: Option<String>,
    /// For sweep tables: the metrics to plot against N.
    #[arg(long, value_delimiter = ',', default_value = "itae,tip_accel_rms_mps2,max_abs_u")]
    pub metrics: Vec<String>,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

pub(super) fn plot(a: &PlotArgs, s: &super::Session) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.input.with_extension("svg"));
    let text_head = std::fs::read(&a.input).with_context(|| format!("reading {}", a.input.display()))?;
    let is_sweep = text_head.starts_with(b"index,");
    let fig = if let (true, Some(m)) = (is_sweep, &a.histogram) {
        histogram_figure(&String::from_utf8_lossy(&text_head), m, 20)
            .with_context(|| format!("{}", a.input.display()))?
    } else if is_sweep {
        let metrics: Vec<&str> = a.metrics.iter().map(String::as_str).collect();
        sweep_figure(&String::from_utf8_lossy(&text_head), &metrics)
            .with_context(|| format!("{}", a.input.display()))?
    } else {
        run_figure(&read_run(&a.input)?)
    };
    write_svg(&fig, &out, Existing::replace_if(a.force))?;
    s.note(format!("wrote {}", out.display()));
    Ok(())
}
