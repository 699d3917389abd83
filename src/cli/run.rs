//! `flexlink run`: one scenario in closed loop, its metrics printed, its MCAP and log written.

use crate::io::staged::Existing;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use crate::closed_loop::interrupt::Interrupt;
use crate::closed_loop::run::{run, Hooks};
use crate::closed_loop::runlog::RunLog;
use crate::closed_loop::sample::Recorder;
use crate::io::csv::CsvRecorder;
use crate::io::live::{LiveOptions, LiveView};
use crate::io::mcap::{McapRecorder, RunInfo};
use crate::io::scenario_file::load;
use crate::studies::compare::compare;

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
    /// Serve the run live over the Foxglove WebSocket protocol on ADDR (HOST:PORT, :PORT or PORT;
    /// default 127.0.0.1:8765), paced by --speed. Open it in Foxglove with "Open connection".
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
    pub live: Option<String>,
    /// With --live: simulated seconds per wall second (1 is real time).
    #[arg(long, default_value_t = 1.0, requires = "live")]
    pub speed: f64,
    /// With --live: wait up to SECS for a client to subscribe before the run starts.
    #[arg(long, value_name = "SECS", default_value_t = 0.0, requires = "live")]
    pub live_wait: f64,
}

pub(super) fn run_scenario(a: &RunArgs, interrupt: &Interrupt) -> Result<()> {
    use std::io::IsTerminal as _;
    let loaded = load(&a.scenario)?;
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
        Some(p) => {
            Some(McapRecorder::create(p, Existing::replace_if(a.force), &loaded.model, &info, sc.output.scene_hz)?)
        }
        None => None,
    };
    let mut csv = match &a.csv {
        Some(p) => Some(CsvRecorder::create(p, Existing::replace_if(a.force))?),
        None => None,
    };
    let mut live = match &a.live {
        Some(addr) => {
            let (host, port) = LiveOptions::parse_addr(addr)?;
            let o = LiveOptions {
                host,
                port,
                speed: a.speed,
                wait_secs: a.live_wait,
                scene_hz: sc.output.scene_hz,
                interrupt: interrupt.clone(),
            };
            Some(LiveView::start(&loaded.model, &o)?)
        }
        None => None,
    };
    let mut recorders: Vec<&mut dyn Recorder> = Vec::new();
    if let Some(l) = live.as_mut() {
        recorders.push(l);
    }
    if let Some(m) = mcap.as_mut() {
        recorders.push(m);
    }
    if let Some(c) = csv.as_mut() {
        recorders.push(c);
    }
    // A run on a logged clock is compared with that log (read once, by the loading).
    let logged = loaded.replayed_log.clone();
    let mut record = RunLog::default();
    if logged.is_some() {
        recorders.push(&mut record);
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
    let outcome = run(&loaded, &mut recorders, Hooks::interruptible(interrupt).with_progress(&mut progress))
        .with_context(|| format!("running {file}"))?;
    drop(recorders);
    if let Some(l) = live {
        l.finish();
    }
    if let Some(m) = mcap {
        m.finish()?;
    }
    if let Some(c) = csv {
        c.finish()?;
    }
    let mut s = outcome.summary;
    s.wall_secs = started.elapsed().as_secs_f64();
    s.realtime_factor = s.sim_secs / s.wall_secs;
    let against = match &logged {
        Some((path, log)) => Some((path, compare(&record, log, &file, &path.display().to_string())?)),
        None => None,
    };
    if a.json {
        let mut v = serde_json::to_value(s)?;
        if let (Some((path, c)), Some(obj)) = (&against, v.as_object_mut()) {
            obj.insert(
                "against_log".into(),
                serde_json::json!({"log": path.display().to_string(), "hub_angle_rms_diff_rad": c.hub_angle_rms_diff_rad,
                    "itae_run": c.itae_a, "itae_log": c.itae_b}),
            );
        }
        println!("{v}");
    } else {
        println!(
            "{file}: {} controller, {} elements, {:.3} s, seed {}",
            sc.controller.kind(),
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
        if let Some((path, c)) = &against {
            println!(
                "  against the logged run {}: hub angle RMS difference {:.4} rad; ITAE {:.3} here, {:.3} logged ({:+.1}%)",
                path.display(),
                c.hub_angle_rms_diff_rad,
                c.itae_a,
                c.itae_b,
                100.0 * (c.itae_a / c.itae_b - 1.0)
            );
        }
        println!("  wall {:.3} s, real-time factor {:.1}", s.wall_secs, s.realtime_factor);
        if let Some(p) = &out {
            println!("  wrote {}", p.display());
        }
    }
    Ok(())
}
