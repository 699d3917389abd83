//! `flexlink calibrate`: fit plant parameters to logged experiments.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;

use crate::closed_loop::overrides::apply;
use crate::io::staged::write_atomically;
use crate::studies::calibrate::{calibrate, FitParam, Target};

/// Arguments of `flexlink calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// A logged experiment: SCENARIO,LOG (the scenario describes the rig and controller as logged;
    /// the log is a 10-column file or a run MCAP). Repeatable.
    #[arg(long = "target", required = true)]
    pub targets: Vec<String>,
    /// A parameter to fit and its bounds: KEY=LO..HI, e.g. actuator.friction.coulomb_nm=5..15.
    #[arg(long = "fit", required = true)]
    pub fits: Vec<String>,
    /// Most cost evaluations for the search.
    #[arg(long, default_value_t = 600)]
    pub max_evals: usize,
    /// Wall-time budget of the search (s).
    #[arg(long, default_value_t = 600.0)]
    pub budget_secs: f64,
    /// Write the first target's scenario with the fitted values here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite it.
    #[arg(long)]
    pub force: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn calibrate_cmd(a: &CalibrateArgs) -> Result<()> {
    let targets: Vec<Target> = a
        .targets
        .iter()
        .map(|t| {
            let (sc, log) = t.split_once(',').with_context(|| format!("--target {t:?}: expected SCENARIO,LOG"))?;
            Target::load(Path::new(sc.trim()), Path::new(log.trim()))
        })
        .collect::<Result<_>>()?;
    let fit: Vec<FitParam> = a.fits.iter().map(|f| FitParam::parse(f)).collect::<Result<_>>()?;
    if !(a.budget_secs.is_finite() && a.budget_secs > 0.0) {
        bail!("--budget-secs must be > 0");
    }
    if let Some(out) = &a.out {
        if out.exists() && !a.force {
            bail!("{} exists; pass --force to overwrite it", out.display());
        }
    }
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    let tick = |n: usize, c: f64| {
        bar.set_message(format!("{n} evaluations, cost {c:.5}"));
        bar.tick();
    };
    let c = calibrate(&targets, &fit, a.max_evals, a.budget_secs, &tick)?;
    bar.finish_and_clear();
    if a.json {
        println!("{}", serde_json::to_string(&c)?);
    } else {
        println!("calibrated in {:.1} s, {} evaluations, cost {:.5}", c.wall_secs, c.evaluations, c.cost);
        for (((k, v), ok), u) in c.params.iter().zip(&c.identifiable).zip(&c.relative_uncertainty) {
            let note = if *ok { format!("+-{:.1}%", 100.0 * u) } else { "NOT identifiable from these logs".into() };
            println!("  {k} = {v:.6}   {note}");
        }
        let parts: Vec<String> = c
            .params
            .iter()
            .zip(&c.weakest_combination)
            .filter(|(_, w)| w.abs() >= 0.2)
            .map(|((k, _), w)| format!("{w:+.2} {k}"))
            .collect();
        if parts.len() > 1 {
            let how = if c.weakest_uncertainty.is_finite() {
                format!("+-{:.1}% along it", 100.0 * c.weakest_uncertainty)
            } else {
                "no curvature along it".into()
            };
            println!("  least determined together (relative changes): {} ({how})", parts.join(", "));
        }
        for (t, f) in a.targets.iter().zip(&c.targets) {
            println!(
                "  {t}: hub angle RMS {:.4} rad, ITAE sim {:.3} vs log {:.3}",
                f.hub_angle_rms_rad, f.itae_sim, f.itae_log
            );
        }
    }
    if let Some(out) = &a.out {
        let overrides: Vec<(String, String)> = c.params.iter().map(|(k, v)| (k.clone(), format!("{v:?}"))).collect();
        let text = apply(&targets[0].text, &overrides)?;
        let header = format!("# Calibrated by flexlink calibrate from {} (cost {:.5}).\n", a.targets.join(" "), c.cost);
        write_atomically(out, (header + &text).as_bytes(), true)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}
