//! `flexlink calibrate`: fit plant parameters to logged experiments and predict held-out ones.

use flexlink::io::staged::Existing;
use std::path::PathBuf;

use super::output::outln;
use anyhow::{bail, Context, Result};
use clap::Args;

use super::progress::{Milestone, Progress};
use flexlink::closed_loop::overrides::{apply, number_at, Override};
use flexlink::io::staged::write_atomically;
use flexlink::studies::calibrate::{
    calibrate, window_residuals, Calibration, CostKind, FitParam, Options, Span, Target, TargetFit,
    DEFAULT_WINDOW_SECS, IDENTIFIABLE_BELOW,
};

/// Arguments of `flexlink calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// A logged experiment to fit: SCENARIO,LOG (the scenario describes the rig and controller as
    /// logged; the log is a 10-column file or a run MCAP). Repeatable.
    #[arg(long = "target", required = true, value_name = "SCENARIO,LOG", value_parser = experiment)]
    pub targets: Vec<Experiment>,
    /// A held-out experiment to predict with the fitted values: SCENARIO,LOG. Repeatable.
    #[arg(long = "validate", value_name = "SCENARIO,LOG", value_parser = experiment)]
    pub validate: Vec<Experiment>,
    /// A parameter to fit and its bounds: KEY=LO..HI, e.g. actuator.friction.coulomb_nm=5..15.
    #[arg(long = "fit", required = true, value_name = "KEY=LO..HI")]
    pub fits: Vec<FitParam>,
    /// The cost: `windows` (the plant driven by the logged command over windows restarted from the
    /// logged hub state), `closed-loop` (the whole experiment with its controller), `both`, or
    /// `law` (the controller alone fed the log's own angle and acceleration, its command against
    /// the logged one: for the law's own parameters).
    #[arg(long, value_enum, default_value_t = Cost::Windows)]
    pub cost: Cost,
    /// Window length of the `windows` cost (s).
    #[arg(long, default_value_t = DEFAULT_WINDOW_SECS)]
    pub window_secs: f64,
    /// The part of each fitted log the fit sees, FROM..TO in seconds from its start (e.g. ..6).
    #[arg(long, value_name = "FROM..TO")]
    pub fit_span: Option<Span>,
    /// The part of each held-out log the prediction is scored on, FROM..TO (e.g. 6..).
    #[arg(long, value_name = "FROM..TO")]
    pub validate_span: Option<Span>,
    /// Starts of the multi-start search (the centre of the box and Halton points over it).
    #[arg(long, default_value_t = Options::default().starts)]
    pub starts: usize,
    /// Most cost evaluations for the search, all starts together.
    #[arg(long, default_value_t = Options::default().max_evals)]
    pub max_evals: usize,
    /// Wall-time budget of the search (s).
    #[arg(long, default_value_t = Options::default().budget_secs)]
    pub budget_secs: f64,
    /// Draws over the fitted uncertainty for each held-out experiment (0: none).
    #[arg(long, default_value_t = Options::default().draws)]
    pub draws: usize,
    /// The weight of the link deflection in the closed-loop cost, where a log has a deflection and
    /// its scenario a strain gauge (1: as the hub angle; 0: the hub alone, the gauge only validates).
    #[arg(long, default_value_t = Options::default().deflection_weight)]
    pub deflection_weight: f64,
    /// The weight of the spectral term in the closed-loop costs: the RMS log-ratio of the
    /// simulated and logged command-chatter spectra over 5-60 Hz plus their peaks' relative
    /// difference (docs/calibration.md); 0 leaves it out.
    #[arg(long, default_value_t = Options::default().spectral_weight)]
    pub spectral_weight: f64,
    /// The part of each log the spectral term and the reported chatter compare, FROM..TO (e.g.
    /// 4..10), within the fit span (for held-out logs, within the validation span, or that span
    /// where they do not overlap); the fit span (the validation span) by default.
    #[arg(long, value_name = "FROM..TO")]
    pub chatter_span: Option<Span>,
    /// An override of every target's and held-out scenario before fitting, KEY=VALUE, e.g.
    /// physics.backend=lumped (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Override::parse)]
    pub sets: Vec<Override>,
    /// Write each target's plant-alone residuals (window by window, with the fitted values) as CSV
    /// into this folder: `residuals-<i>.csv`.
    #[arg(long)]
    pub residuals: Option<PathBuf>,
    /// Write the scenario of the i-th target with the fitted values to the i-th --out (repeatable;
    /// the user's file is edited in place of its values: comments, order and layout stay).
    #[arg(long = "out")]
    pub outs: Vec<PathBuf>,
    /// Overwrite it.
    #[arg(long)]
    pub force: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A logged experiment as named on the command line: `SCENARIO,LOG`.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// The scenario that describes the rig and controller as logged.
    pub scenario: PathBuf,
    /// The log.
    pub log: PathBuf,
}

impl std::fmt::Display for Experiment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.scenario.display(), self.log.display())
    }
}

fn experiment(s: &str) -> Result<Experiment> {
    let (sc, log) = s.split_once(',').with_context(|| format!("{s:?}: expected SCENARIO,LOG"))?;
    Ok(Experiment { scenario: PathBuf::from(sc.trim()), log: PathBuf::from(log.trim()) })
}

/// The cost, as `--cost` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Cost {
    /// The plant alone, driven by the logged command over windows restarted from the logged hub state.
    Windows,
    /// The whole experiment with its controller.
    ClosedLoop,
    /// Both.
    Both,
    /// The controller alone fed the log's own angle and acceleration, its command against the
    /// logged one: for the law's own parameters.
    Law,
}

impl std::fmt::Display for Cost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use clap::ValueEnum as _;
        match self.to_possible_value() {
            Some(v) => f.write_str(v.get_name()),
            None => write!(f, "{self:?}"),
        }
    }
}

pub(super) fn calibrate_cmd(a: &CalibrateArgs, s: &super::Session) -> Result<()> {
    let interrupt = &s.interrupt;
    let load = |e: &Experiment| -> Result<Target> {
        let mut t = Target::load(&e.scenario, &e.log)?;
        t.fixed = a.sets.clone();
        Ok(t)
    };
    let targets: Vec<Target> = a.targets.iter().map(load).collect::<Result<_>>()?;
    let held_out: Vec<Target> = a.validate.iter().map(load).collect::<Result<_>>()?;
    let fit = &a.fits;
    let cost = CostKind::named(&a.cost.to_string(), a.window_secs).context("--cost, --window-secs")?;
    if a.outs.len() > a.targets.len() {
        bail!("{} --out for {} --target: one scenario is written per target", a.outs.len(), a.targets.len());
    }
    for out in &a.outs {
        if out.exists() && !a.force {
            bail!("{} exists; pass --force to overwrite it", out.display());
        }
    }
    let options = Options {
        cost,
        starts: a.starts,
        max_evals: a.max_evals,
        budget_secs: a.budget_secs,
        fit_span: a.fit_span.unwrap_or(Span::ALL),
        validate_span: a.validate_span.unwrap_or(Span::ALL),
        draws: a.draws,
        deflection_weight: a.deflection_weight,
        spectral_weight: a.spectral_weight,
        chatter_span: a.chatter_span,
    };
    let progress = Progress::new("calibrate", s.verbosity);
    let budget = options.max_evals.max(1) as f64;
    let tick = |n: usize, c: f64| {
        progress.update(n as f64 / budget, Milestone::No, || format!("{n} evaluations, cost {c:.5}"));
    };
    options.check().context("--budget-secs, --deflection-weight, --spectral-weight")?;
    let c = calibrate(&targets, fit, &held_out, &options, interrupt, &tick)?;
    progress.finish();
    if a.json {
        outln!("{}", serde_json::to_string(&c)?)?;
    } else {
        print_report(&c, a)?;
    }
    if let Some(dir) = &a.residuals {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let o: Vec<Override> = c.params.iter().map(|p| Override::number(&p.key, p.value)).collect();
        for (i, t) in targets.iter().enumerate() {
            let csv = window_residuals(t, &o, a.window_secs)?;
            write_atomically(&dir.join(format!("residuals-{i}.csv")), csv.as_bytes(), Existing::Replace)?;
        }
        s.note(format!("wrote the residuals into {}", dir.display()));
    }
    for (out, t) in a.outs.iter().zip(&targets) {
        let overrides: Vec<Override> = c.params.iter().map(|p| Override::number(&p.key, p.value)).collect();
        let text = apply(&t.text, &overrides)?;
        let note = calibration_note(&t.text, &c, fit, a);
        // An editor's `#:schema` line stays the first.
        let written = match text.split_once('\n') {
            Some((first, rest)) if first.starts_with("#:schema") => format!("{first}\n{note}{rest}"),
            _ => note + &text,
        };
        write_atomically(out, written.as_bytes(), Existing::Replace)?;
        s.note(format!("wrote {}", out.display()));
    }
    Ok(())
}

/// The comment put at the top of a calibrated scenario: what was fitted to what, and each value
/// changed with the one it replaces.
fn calibration_note(source: &str, c: &Calibration, fit: &[FitParam], a: &CalibrateArgs) -> String {
    let doc: Option<toml::Table> = toml::from_str(source).ok();
    let targets: Vec<String> = a.targets.iter().map(|t| t.to_string()).collect();
    let mut note = format!("# flexlink calibrate ({} cost, {:.5}) on {}:\n", a.cost, c.cost, targets.join(" "));
    for (p, f) in c.params.iter().zip(fit) {
        let (k, v) = (&p.key, p.value);
        let was = doc.as_ref().and_then(|d| number_at(d, k)).map_or("unset".to_string(), |w| format!("{w:?}"));
        note += &format!("#   {k} = {v:?} (was {was}; fitted within {:?}..{:?})\n", f.lo, f.hi);
    }
    note
}

fn fit_line(name: &str, f: &TargetFit) -> String {
    let itae = match (f.itae_sim, f.itae_log) {
        (Some(s), Some(l)) => format!("ITAE sim {s:.3} vs log {l:.3} ({:+.1}%)", 100.0 * (s / l - 1.0)),
        _ => "no ITAE (the log has no reference)".to_string(),
    };
    let deflection = f.deflection_rms_rad.map_or(String::new(), |d| format!(", link deflection RMS {d:.5} rad"));
    let chatter = match (f.chatter_rms_sim, f.chatter_rms_log, f.chatter_peak_hz_sim, f.chatter_peak_hz_log) {
        (Some(rs), Some(rl), Some(ps), Some(pl)) => {
            let to = if f.chatter_to_secs.is_finite() { format!("{:.1}", f.chatter_to_secs) } else { "end".into() };
            format!(
                "; chatter over {:.1}-{to} s: {rs:.3} vs {rl:.3} u RMS ({:+.0}%), peak {ps:.2} vs {pl:.2} Hz ({:+.1}%)",
                f.chatter_from_secs,
                100.0 * (rs / rl - 1.0),
                100.0 * (ps / pl - 1.0)
            )
        }
        _ => String::new(),
    };
    format!(
        "  {name} {}: {:.1}-{:.1} s: hub angle RMS {:.4} rad closed loop ({:.4} rad plant alone, in windows){deflection}, \
         {itae}{chatter}",
        f.log, f.from_secs, f.to_secs, f.hub_angle_rms_rad, f.windows_hub_angle_rms_rad,
    )
}

fn print_report(c: &Calibration, a: &CalibrateArgs) -> std::io::Result<()> {
    outln!("calibrated in {:.1} s, {} evaluations, cost {:.5} ({})", c.wall_secs, c.evaluations, c.cost, a.cost)?;
    for p in &c.params {
        let note = if p.identifiable {
            format!("+-{:.1}%", 100.0 * p.relative_uncertainty)
        } else {
            "NOT identifiable from these logs".into()
        };
        let (lo, hi) = p.basin_spread;
        outln!("  {} = {:.6}   {note}   (good starts {:+.1}%..{:+.1}%)", p.key, p.value, 100.0 * lo, 100.0 * hi)?;
    }
    outln!("  {} of {} starts ended in the best basin (within 2% of the best start's cost; the polish from there gave the values above)", c.starts_in_best_basin, c.starts.len())?;
    let parts: Vec<String> = c
        .params
        .iter()
        .zip(&c.weakest_combination)
        .filter(|(_, w)| w.abs() >= 0.2)
        .map(|(p, w)| format!("{w:+.2} {}", p.key))
        .collect();
    if parts.len() > 1 {
        let how = if c.weakest_uncertainty.is_finite() {
            format!("+-{:.1}% along it", 100.0 * c.weakest_uncertainty)
        } else {
            "no curvature along it".into()
        };
        outln!("  least determined together (relative changes): {} ({how})", parts.join(", "))?;
    }
    for k in &c.combinations {
        let how = if k.relative_uncertainty <= IDENTIFIABLE_BELOW {
            format!("+-{:.1}%", 100.0 * k.relative_uncertainty)
        } else if k.relative_uncertainty.is_finite() {
            format!("+-{:.1}%, NOT determined by these logs", 100.0 * k.relative_uncertainty)
        } else {
            "NOT determined by these logs".into()
        };
        outln!("  combination: {} = {:.4} {}   {how}", k.name, k.value, k.unit)?;
    }
    for f in &c.targets {
        outln!("{}", fit_line("fitted", f))?;
    }
    for (f, s) in c.validations.iter().zip(&c.spreads) {
        outln!("{}", fit_line("predicted", f))?;
        if let Some(s) = s {
            let itae = match (s.itae_p10, s.itae_p50, s.itae_p90, s.within_20pct) {
                (Some(a), Some(b), Some(c), Some(w)) => {
                    format!("ITAE {a:.3} / {b:.3} / {c:.3} (10/50/90%), {w} of {} within 20% of the log; ", s.draws)
                }
                _ => String::new(),
            };
            // Scored over the validation span, as the line above; said where it is not the whole log.
            let over = if a.validate_span.is_some() {
                format!(", over {:.2}-{:.2} s", f.from_secs, f.to_secs)
            } else {
                String::new()
            };
            outln!(
                "    over the fitted uncertainty ({} draws{over}): {itae}hub angle RMS {:.4} / {:.4} / {:.4} rad",
                s.draws,
                s.hub_angle_rms_p10_rad,
                s.hub_angle_rms_p50_rad,
                s.hub_angle_rms_p90_rad
            )?;
        }
    }
    Ok(())
}
