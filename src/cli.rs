//! The `flexlink` command line (parsing only; `main` calls [`run`]).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};

use crate::beam::{BeamSpec, Damping, Layout};
use crate::model::BeamProperties;
use crate::modes::{report, MeasureParams};
use crate::urdf::{load_urdf, write_urdf};

/// flexlink: simulate single-link flexible manipulators.
#[derive(Debug, Parser)]
#[command(name = "flexlink", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario in closed loop: writes an MCAP, prints the metrics.
    Run(RunArgs),
    /// Write models.
    #[command(subcommand)]
    Model(ModelCommand),
    /// Print the first four flexible modes (Hz) of a URDF: rapier engine, lumped model, beam.
    Modes(ModesArgs),
    /// Run a scenario over a grid of element counts and parameter values, in parallel.
    Sweep(SweepArgs),
    /// Join the CSV tables of sharded sweeps into one.
    SweepMerge(MergeArgs),
    /// Plot a run (MCAP or 10-column log) or a sweep table (CSV) as SVG.
    Plot(PlotArgs),
    /// Compare two runs (MCAP or 10-column logs): ITAE of each, RMS difference of the hub angle.
    Compare(CompareArgs),
    /// Fit plant parameters to logged experiments by closed-loop simulation.
    Calibrate(CalibrateArgs),
    /// Open-loop response to a hub torque pulse, as CSV on stdout (time, q, q').
    #[command(allow_negative_numbers = true)]
    Pulse(PulseArgs),
}

/// Arguments of `flexlink pulse`.
#[derive(Debug, Args)]
pub struct PulseArgs {
    /// The URDF model.
    pub model: PathBuf,
    /// Hub torque during the pulse (N m).
    #[arg(long, default_value_t = 0.01)]
    pub torque_nm: f64,
    /// Pulse length (s).
    #[arg(long, default_value_t = 0.05)]
    pub pulse_secs: f64,
    /// Record length (s).
    #[arg(long, default_value_t = 2.0)]
    pub duration_secs: f64,
    /// Backend: rapier (the nonlinear multibody chain) or lumped (the exact linear model).
    #[arg(long, default_value = "rapier")]
    pub backend: String,
    /// Physics step (s).
    #[arg(long, default_value_t = 1e-3)]
    pub dt_secs: f64,
}

/// `flexlink model ...`
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Write a URDF for a hub and a strip of N rigid segments from physical properties.
    #[command(allow_negative_numbers = true)]
    Beam(BeamArgs),
}

/// Arguments of `flexlink model beam`. Defaults: the default device (steel 0.5 m x 20 mm x 1 mm).
#[derive(Debug, Args)]
pub struct BeamArgs {
    /// Output URDF file (refuses to overwrite unless --force).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Number of elastic elements N.
    #[arg(long, default_value_t = 8)]
    pub elements: usize,
    /// Segment layout: midpoint (springs at segment midpoints, 2nd order), naive (first spring at the
    /// root, 1st order), root-2ei (naive with a 2EI/d root spring, 2nd order).
    #[arg(long, default_value = "midpoint")]
    pub layout: String,
    /// Link length (m).
    #[arg(long, default_value_t = 0.5)]
    pub length_m: f64,
    /// Strip width, out of the bending plane (m).
    #[arg(long, default_value_t = 0.020)]
    pub width_m: f64,
    /// Strip thickness, in the bending plane (m).
    #[arg(long, default_value_t = 0.001)]
    pub thickness_m: f64,
    /// Density (kg/m^3).
    #[arg(long, default_value_t = 7850.0)]
    pub density_kgpm3: f64,
    /// Young's modulus (Pa).
    #[arg(long, default_value_t = 200e9)]
    pub youngs_modulus_pa: f64,
    /// Hub inertia about the axis (kg m^2).
    #[arg(long, default_value_t = 2e-3)]
    pub hub_inertia_kgm2: f64,
    /// Tip point mass (kg).
    #[arg(long, default_value_t = 0.0)]
    pub tip_mass_kg: f64,
    /// Tip payload inertia about its centre (kg m^2).
    #[arg(long, default_value_t = 0.0)]
    pub tip_inertia_kgm2: f64,
    /// Structural damping as the damping ratio of the first free-hub mode (stiffness-proportional).
    #[arg(long, conflicts_with = "joint_damping_nms")]
    pub damping_ratio: Option<f64>,
    /// Structural damping as the same viscous damping on every elastic joint (N m s/rad).
    #[arg(long)]
    pub joint_damping_nms: Option<f64>,
}

/// Arguments of `flexlink run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario (TOML).
    pub scenario: PathBuf,
    /// MCAP output (default: the scenario's name with .mcap, in the current folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write no MCAP.
    #[arg(long, conflicts_with = "out")]
    pub no_mcap: bool,
    /// Also write the paper's 10-column log as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `flexlink sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The scenario (TOML); with --elements its model must be `beam = {...}`.
    pub scenario: PathBuf,
    /// Element counts, e.g. 1,2,4,8,16,32 (the outermost axis).
    #[arg(long, value_delimiter = ',')]
    pub elements: Vec<usize>,
    /// Any scenario key and its values, e.g. controller.varphi=0.1,0.25,0.5 (repeatable).
    #[arg(long = "set")]
    pub sets: Vec<String>,
    /// Parallel runs (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Also print the table as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Folder for the tables (default: sweep-<scenario name>).
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// Also write one MCAP per point into the folder.
    #[arg(long)]
    pub mcap: bool,
    /// Monte Carlo: vary a number of the scenario uniformly by +-PCT percent, e.g.
    /// actuator.friction.coulomb_nm=1 (repeatable; needs --runs).
    #[arg(long = "jitter")]
    pub jitters: Vec<String>,
    /// Monte Carlo runs per grid point.
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// Seed of the Monte Carlo draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only the points whose index is I mod N, e.g. 0/4 (for batch schedulers).
    #[arg(long)]
    pub shard: Option<String>,
    /// Overwrite existing tables.
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `flexlink sweep-merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard tables (CSV).
    #[arg(required = true)]
    pub tables: Vec<PathBuf>,
    /// The merged table (CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite it.
    #[arg(long)]
    pub force: bool,
}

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

/// Arguments of `flexlink compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Run A (MCAP or 10-column log).
    pub a: PathBuf,
    /// Run B (MCAP or 10-column log).
    pub b: PathBuf,
    /// Also draw the comparison (SVG).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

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

/// Writes `text` to `path` through a temporary file in the same folder and a rename, so a failure
/// never leaves a half-written file; refuses to replace an existing file unless `force`.
pub fn write_atomically(path: &Path, text: &[u8], force: bool) -> Result<()> {
    let staged = crate::record::Staged::new(path, force)?;
    std::fs::write(staged.path(), text).with_context(|| format!("writing {}", staged.path().display()))?;
    staged.commit()
}

fn model_beam(a: &BeamArgs) -> Result<()> {
    let layout = Layout::from_name(&a.layout)
        .with_context(|| format!("--layout {:?}: expected one of midpoint, naive, root-2ei", a.layout))?;
    let damping = match (a.damping_ratio, a.joint_damping_nms) {
        (Some(z), _) => Damping::FirstModeRatio(z),
        (_, Some(c)) => Damping::PerJoint(c),
        _ => Damping::None,
    };
    let spec = BeamSpec {
        props: BeamProperties {
            length_m: a.length_m,
            width_m: a.width_m,
            thickness_m: a.thickness_m,
            density_kgpm3: a.density_kgpm3,
            youngs_modulus_pa: a.youngs_modulus_pa,
            hub_inertia_kgm2: a.hub_inertia_kgm2,
            tip_mass_kg: a.tip_mass_kg,
            tip_inertia_kgm2: a.tip_inertia_kgm2,
        },
        elements: a.elements,
        layout,
        damping,
    };
    let model = spec.build().context("flexlink model beam")?;
    let comment = format!(
        "flexlink model beam: layout {}, {} elements, damping {:?}. Edit the properties, not the chain: regenerate with `flexlink model beam`.",
        layout.name(),
        a.elements,
        damping
    );
    write_atomically(&a.out, write_urdf(&model, &comment).as_bytes(), a.force)?;
    eprintln!("wrote {} ({} elements, layout {})", a.out.display(), a.elements, layout.name());
    Ok(())
}

fn modes(a: &ModesArgs) -> Result<()> {
    let model = load_urdf(&a.model)?;
    let r = report(&model, a.clamped, 4, &MeasureParams::default())
        .with_context(|| format!("measuring {}", a.model.display()))?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        let hub = if a.clamped { "clamped hub" } else { "free hub" };
        println!("{}: {} elements, {hub}", a.model.display(), r.elements);
        println!("{:>6} {:>12} {:>12} {:>12} {:>10}", "mode", "rapier Hz", "lumped Hz", "beam Hz", "vs beam");
        for i in 0..r.lumped_hz.len().max(r.rapier_hz.len()) {
            let cell = |v: Option<&f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
            let err = match (r.rapier_hz.get(i), r.beam_hz.get(i)) {
                (Some(a), Some(b)) => format!("{:+.3}%", 100.0 * (a / b - 1.0)),
                _ => "-".into(),
            };
            println!(
                "{:>6} {:>12} {:>12} {:>12} {:>10}",
                i + 1,
                cell(r.rapier_hz.get(i)),
                cell(r.lumped_hz.get(i)),
                cell(r.beam_hz.get(i)),
                err
            );
        }
    }
    Ok(())
}

fn pulse(a: &PulseArgs) -> Result<()> {
    use std::io::Write as _;
    let model = load_urdf(&a.model)?;
    for (name, v) in [
        ("--torque-nm", a.torque_nm),
        ("--pulse-secs", a.pulse_secs),
        ("--duration-secs", a.duration_secs),
        ("--dt-secs", a.dt_secs),
    ] {
        if !v.is_finite() || (name != "--torque-nm" && v < 0.0) {
            bail!("{name} {v}: must be finite{}", if name == "--torque-nm" { "" } else { " and >= 0" });
        }
    }
    let n = model.dofs();
    let steps = (a.duration_secs / a.dt_secs).round() as usize;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let header: Vec<String> = std::iter::once("time_s".to_string())
        .chain((0..n).map(|i| if i == 0 { "theta_rad".into() } else { format!("phi{i}_rad") }))
        .chain((0..n).map(|i| if i == 0 { "theta_radps".into() } else { format!("phi{i}_radps") }))
        .collect();
    writeln!(out, "{}", header.join(","))?;
    let mut write_row = |t: f64, q: &[f64], qd: &[f64]| -> std::io::Result<()> {
        let cells: Vec<String> =
            std::iter::once(t).chain(q.iter().copied()).chain(qd.iter().copied()).map(|v| format!("{v:e}")).collect();
        writeln!(out, "{}", cells.join(","))
    };
    let torque = |k: usize| {
        if (k as f64) * a.dt_secs < a.pulse_secs {
            a.torque_nm
        } else {
            0.0
        }
    };
    match a.backend.as_str() {
        "rapier" => {
            let params = crate::chain::ChainParams { dt_secs: a.dt_secs, ..Default::default() };
            let mut c = crate::chain::RapierChain::new(&model, params)?;
            for k in 0..steps {
                c.step(torque(k));
                write_row(c.state().time_secs, &c.state().q, &c.state().qd)?;
            }
        }
        "lumped" => {
            let mut s = crate::lumped::LumpedSim::new(crate::lumped::LumpedModel::from_model(&model), a.dt_secs);
            for k in 0..steps {
                s.step(torque(k));
                write_row(s.time_secs(), s.q(), s.qd())?;
            }
        }
        other => bail!("--backend {other:?}: expected rapier or lumped"),
    }
    out.flush()?;
    Ok(())
}

fn run_scenario(a: &RunArgs) -> Result<()> {
    use crate::record::{CsvRecorder, McapRecorder, RunInfo};
    use crate::run::Recorder;
    use std::io::IsTerminal as _;
    let loaded = crate::scenario::load(&a.scenario)?;
    let sc = &loaded.scenario;
    let out = if a.no_mcap {
        None
    } else {
        Some(a.out.clone().unwrap_or_else(|| {
            PathBuf::from(a.scenario.file_stem().map_or("run".into(), |s| s.to_string_lossy().into_owned()))
                .with_extension("mcap")
        }))
    };
    let file = a.scenario.display().to_string();
    let info =
        RunInfo { scenario_file: &file, scenario_text: &loaded.text, urdf_text: &loaded.urdf_text, seed: sc.seed };
    let mut mcap = match &out {
        Some(p) => Some(McapRecorder::create(p, a.force, &loaded.model, &info, sc.output.scene_hz)?),
        None => None,
    };
    let mut csv = match &a.csv {
        Some(p) => Some(CsvRecorder::create(p, a.force)?),
        None => None,
    };
    let mut recorders: Vec<&mut dyn Recorder> = Vec::new();
    if let Some(m) = mcap.as_mut() {
        recorders.push(m);
    }
    if let Some(c) = csv.as_mut() {
        recorders.push(c);
    }
    let started = std::time::Instant::now();
    let terminal = std::io::stderr().is_terminal();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let mut progress = |f: f64| {
        if terminal && bar.is_none() && started.elapsed().as_secs_f64() > 1.0 {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% sim {msg} eta {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
            b.set_message(format!("{:.1} s", f * sc.duration_secs));
        }
    };
    let outcome = crate::run::run(&loaded, &mut recorders, &mut progress).with_context(|| format!("running {file}"))?;
    drop(recorders);
    if let Some(m) = mcap {
        m.finish()?;
    }
    if let Some(c) = csv {
        c.finish()?;
    }
    let mut s = outcome.summary;
    s.wall_secs = started.elapsed().as_secs_f64();
    s.realtime_factor = s.sim_secs / s.wall_secs;
    if a.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!(
            "{file}: {} controller, {} elements, {} s, seed {}",
            controller_name(&sc.controller),
            loaded.model.elements(),
            sc.duration_secs,
            sc.seed
        );
        println!("  ITAE {:.4}  IAE {:.4}  ISE {:.4}  (true hub angle)", s.itae, s.iae, s.ise);
        println!("  ITAE {:.4} from the hub angle the controller used, as a log has it", s.itae_measured);
        println!("  max |u| {:.3}  final error {:+.4} rad", s.max_abs_u, s.final_error_rad);
        println!(
            "  tip deflection RMS {:.3} mm  tip acceleration RMS {:.3} m/s^2",
            1e3 * s.tip_deflection_rms_m,
            s.tip_accel_rms_mps2
        );
        println!("  wall {:.3} s, real-time factor {:.1}", s.wall_secs, s.realtime_factor);
        if let Some(p) = &out {
            println!("  wrote {}", p.display());
        }
    }
    Ok(())
}

fn sweep(a: &SweepArgs) -> Result<()> {
    use crate::sweep::{to_csv, to_markdown, Axis};
    let mut axes = Vec::new();
    if !a.elements.is_empty() {
        if a.elements.contains(&0) {
            bail!("--elements: element counts must be at least 1");
        }
        axes.push(Axis { key: "model.elements".into(), values: a.elements.iter().map(|n| n.to_string()).collect() });
    }
    for s in &a.sets {
        axes.push(Axis::parse(s)?);
    }
    let shard = match &a.shard {
        None => None,
        Some(s) => {
            let (i, n) = s.split_once('/').with_context(|| format!("--shard {s:?}: expected I/N"))?;
            let (i, n): (usize, usize) = (
                i.trim().parse().with_context(|| format!("--shard {s:?}: I"))?,
                n.trim().parse().with_context(|| format!("--shard {s:?}: N"))?,
            );
            if n == 0 || i >= n {
                bail!("--shard {s:?}: need 0 <= I < N");
            }
            Some((i, n))
        }
    };
    // Check the base scenario before starting anything.
    crate::scenario::load(&a.scenario)?;
    let stem = a.scenario.file_stem().map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let dir = a.out_dir.clone().unwrap_or_else(|| PathBuf::from(format!("sweep-{stem}")));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let suffix = shard.map_or(String::new(), |(i, n)| format!(".shard-{i}-of-{n}"));
    let csv_path = dir.join(format!("sweep{suffix}.csv"));
    let md_path = dir.join(format!("sweep{suffix}.md"));
    for p in [&csv_path, &md_path] {
        if p.exists() && !a.force {
            bail!("{} exists; pass --force to overwrite it", p.display());
        }
    }
    let jitters: Vec<crate::sweep::Jitter> =
        a.jitters.iter().map(|j| crate::sweep::Jitter::parse(j)).collect::<Result<_>>()?;
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    if !jitters.is_empty() && a.runs < 2 {
        bail!("--jitter needs --runs N (N >= 2)");
    }
    let base_text =
        std::fs::read_to_string(&a.scenario).with_context(|| format!("reading {}", a.scenario.display()))?;
    let points = if jitters.is_empty() {
        crate::sweep::grid(&axes)
    } else {
        crate::sweep::monte_carlo(&base_text, crate::sweep::grid(&axes), &jitters, a.runs, a.seed)?
    };
    let total = points.iter().filter(|p| shard.is_none_or(|(i, n)| p.index % n == i)).count();
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points, eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let jobs = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mcap_dir = if a.mcap { Some(dir.as_path()) } else { None };
    let rows = crate::sweep::run_points(&a.scenario, points, shard, jobs, mcap_dir, &|| bar.inc(1))?;
    bar.finish_and_clear();
    write_atomically(&csv_path, to_csv(&rows).as_bytes(), true)?;
    write_atomically(&md_path, to_markdown(&rows).as_bytes(), true)?;
    if a.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        print!("{}", to_markdown(&rows));
        eprintln!("wrote {} and {}", csv_path.display(), md_path.display());
    }
    if !jitters.is_empty() {
        let dist = crate::sweep::distributions_markdown(&rows);
        write_atomically(&dir.join(format!("distribution{suffix}.md")), dist.as_bytes(), true)?;
        if !a.json {
            println!("\nMonte Carlo, {} runs:\n{dist}", rows.len());
        }
    }
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    if failed > 0 {
        eprintln!("{failed} of {} points failed (see the error column)", rows.len());
    }
    Ok(())
}

fn sweep_merge(a: &MergeArgs) -> Result<()> {
    let tables: Vec<(String, String)> = a
        .tables
        .iter()
        .map(|p| {
            Ok((
                p.display().to_string(),
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            ))
        })
        .collect::<Result<_>>()?;
    let merged = crate::sweep::merge(&tables)?;
    write_atomically(&a.out, merged.as_bytes(), a.force)?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}

fn plot(a: &PlotArgs) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.input.with_extension("svg"));
    let text_head = std::fs::read(&a.input).with_context(|| format!("reading {}", a.input.display()))?;
    let is_sweep = text_head.starts_with(b"index,");
    let fig = if let (true, Some(m)) = (is_sweep, &a.histogram) {
        crate::plot::histogram_figure(&String::from_utf8_lossy(&text_head), m, 20)
            .with_context(|| format!("{}", a.input.display()))?
    } else if is_sweep {
        let metrics: Vec<&str> = a.metrics.iter().map(String::as_str).collect();
        crate::plot::sweep_figure(&String::from_utf8_lossy(&text_head), &metrics)
            .with_context(|| format!("{}", a.input.display()))?
    } else {
        crate::plot::run_figure(&crate::plot::read_run(&a.input)?)
    };
    crate::plot::write_svg(&fig, &out, a.force)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

fn compare_runs(a: &CompareArgs) -> Result<()> {
    let (ra, rb) = (crate::plot::read_run(&a.a)?, crate::plot::read_run(&a.b)?);
    let (na, nb) = (a.a.display().to_string(), a.b.display().to_string());
    let c = crate::plot::compare(&ra, &rb, &na, &nb)?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({"itae_a": c.itae_a, "itae_b": c.itae_b, "hub_angle_rms_diff_rad": c.hub_angle_rms_diff_rad})
        );
    } else {
        println!("A {na}: ITAE {:.4}", c.itae_a);
        println!("B {nb}: ITAE {:.4}", c.itae_b);
        println!("hub angle RMS difference {:.4} rad", c.hub_angle_rms_diff_rad);
    }
    if let Some(out) = &a.out {
        crate::plot::write_svg(&c.figure, out, a.force)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

fn calibrate_cmd(a: &CalibrateArgs) -> Result<()> {
    use crate::calibrate::{calibrate, FitParam, Target};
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
        let text = crate::sweep::apply(&targets[0].text, &overrides)?;
        let header = format!("# Calibrated by flexlink calibrate from {} (cost {:.5}).\n", a.targets.join(" "), c.cost);
        write_atomically(out, (header + &text).as_bytes(), true)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

fn controller_name(c: &crate::scenario::ControllerSpec) -> &'static str {
    match c {
        crate::scenario::ControllerSpec::Intelligent(_) => "intelligent",
        crate::scenario::ControllerSpec::Adaptive(_) => "adaptive",
        crate::scenario::ControllerSpec::Pid(_) => "pid",
    }
}

/// Runs a parsed command line.
pub fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Model(ModelCommand::Beam(a)) => model_beam(a),
        Command::Run(a) => run_scenario(a),
        Command::Sweep(a) => sweep(a),
        Command::Plot(a) => plot(a),
        Command::Calibrate(a) => calibrate_cmd(a),
        Command::Compare(a) => compare_runs(a),
        Command::SweepMerge(a) => sweep_merge(a),
        Command::Modes(a) => modes(a),
        Command::Pulse(a) => pulse(a),
    }
}
