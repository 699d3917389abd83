//! `flexlink run`: one scenario in closed loop, its metrics printed, its MCAP and log written.
//!
//! Outputs are staged and committed only when everything has succeeded (the run and, on a
//! replayed clock, the comparison with the log): a failure anywhere leaves no output and the
//! files that were there before.

use std::path::{Path, PathBuf};

use super::output::outln;
use anyhow::{bail, Context, Result};
use clap::Args;

use super::progress::{Milestone, Progress};
use super::Session;
use flexlink::closed_loop::metrics::Summary;
use flexlink::closed_loop::overrides::Override;
use flexlink::closed_loop::pil::{run_pil, PilOptions, PilReport, FAR_RAD};
use flexlink::closed_loop::run::{run, Hooks};
use flexlink::closed_loop::scenario::{Backend, Loaded};
use flexlink::io::live::LiveOptions;
use flexlink::io::mcap::Profile;
use flexlink::io::outputs::{OutputSpec, Outputs};
use flexlink::io::scenario_file::load_with;
use flexlink::io::staged::Existing;
use flexlink::plant::chain::resolve_scheme;
use flexlink::studies::compare::{compare, Comparison};
use flexlink_controller::ControllerSpec;

/// Arguments of `flexlink run`.
#[derive(Debug, Args)]
// Switches on the command line are flags; clap gives them as bools.
#[allow(clippy::struct_excessive_bools)]
pub struct RunArgs {
    /// The scenario (TOML).
    pub scenario: PathBuf,
    /// The run's MCAP (default: the scenario's name with .mcap, in the current folder).
    #[arg(long, visible_alias = "mcap", value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
    /// Write no MCAP.
    #[arg(long, conflicts_with = "out")]
    pub no_mcap: bool,
    /// The MCAP's messages: foxglove (JSON and Foxglove's 3D messages) or ros2 (CDR, for
    /// `ros2 bag play` and RViz).
    #[arg(long, value_enum, default_value_t = Profile::Foxglove, conflicts_with = "no_mcap")]
    pub profile: Profile,
    /// Also write the paper's 10-column log as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Override a scenario key, as if the file said so (repeatable): --set controller.kp=8.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Override::parse)]
    pub sets: Vec<Override>,
    /// The run's seed (the same as --set seed=N).
    #[arg(long)]
    pub seed: Option<u64>,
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
    /// Run the controller on an emulated Cortex-M4F (processor-in-the-loop: the firmware of
    /// controller/pil in QEMU's mps2-an386, fed the simulated samples over its UART); the run's
    /// outputs are as without, and the target's step costs, stack and sizes are reported.
    #[arg(long)]
    pub pil: bool,
    /// With --pil: the firmware image (default: the workspace's build of controller/pil).
    #[arg(long, value_name = "FILE.elf", requires = "pil")]
    pub pil_image: Option<PathBuf>,
}

impl RunArgs {
    /// The overrides of `--set` and `--seed`, in that order.
    fn overrides(&self) -> Vec<Override> {
        let mut o = self.sets.clone();
        if let Some(seed) = self.seed {
            o.push(Override::literal("seed", &seed.to_string()).expect("`seed` is a key"));
        }
        o
    }

    /// Where the MCAP goes, if anywhere.
    fn mcap_path(&self) -> Option<PathBuf> {
        if self.no_mcap {
            return None;
        }
        Some(self.out.clone().unwrap_or_else(|| {
            PathBuf::from(self.scenario.file_stem().map_or("run".into(), |s| s.to_string_lossy().into_owned()))
                .with_extension("mcap")
        }))
    }
}

impl RunArgs {
    /// The outputs the arguments ask for.
    fn outputs(&self, s: &Session) -> Result<OutputSpec> {
        let live = match &self.live {
            Some(addr) => {
                // The library checks these too; here they are named by their flags.
                if !(self.speed.is_finite() && self.speed > 0.0) {
                    bail!("--speed {}: must be a positive number (1 is real time)", self.speed);
                }
                if !(self.live_wait.is_finite() && self.live_wait >= 0.0) {
                    bail!("--live-wait {}: must be zero or more seconds", self.live_wait);
                }
                let (host, port) = LiveOptions::parse_addr(addr).with_context(|| format!("--live {addr}"))?;
                let interrupt = s.interrupt.clone();
                Some(LiveOptions { host, port, speed: self.speed, wait_secs: self.live_wait, scene_hz: 0.0, interrupt })
            }
            None => None,
        };
        let existing = Existing::replace_if(self.force);
        Ok(OutputSpec { mcap: self.mcap_path(), profile: self.profile, csv: self.csv.clone(), live, existing })
    }
}

pub(super) fn run_scenario(a: &RunArgs, s: &Session) -> Result<()> {
    let loaded = load_with(&a.scenario, &a.overrides())?;
    let sc = &loaded.scenario;
    let file = a.scenario.display().to_string();
    if sc.physics.backend == Backend::Rapier {
        // Once per run: where `auto` could not take the explicit springs, why.
        if let Ok((_, Some(why))) = resolve_scheme(&loaded.model, &sc.chain_params(sc.physics.dt_max_secs)) {
            s.note(format!("{file}: {why}"));
        }
    }
    let mut outputs = Outputs::open(&loaded, &a.outputs(s)?)?;
    let started = std::time::Instant::now();
    let bar = Progress::new(format!("run {file}"), s.verbosity);
    let mut progress =
        |f: f64| bar.update(f, Milestone::No, || format!("{:.1} of {:.1} s", f * sc.duration_secs, sc.duration_secs));
    let (outcome, pil) = {
        let mut recorders = outputs.recorders();
        let hooks = Hooks::interruptible(&s.interrupt).with_progress(&mut progress);
        if a.pil {
            let opts = PilOptions::new(a.pil_image.clone(), Path::new(env!("CARGO_MANIFEST_DIR")));
            let (o, r) = run_pil(&loaded, &opts, &mut recorders, hooks).with_context(|| format!("running {file}"))?;
            (o, Some(r))
        } else {
            (run(&loaded, &mut recorders, hooks).with_context(|| format!("running {file}"))?, None)
        }
    };
    bar.finish();
    let mut summary = outcome.summary;
    summary.wall_secs = started.elapsed().as_secs_f64();
    summary.realtime_factor = summary.sim_secs / summary.wall_secs;
    // Compared before anything is committed: a failure here too leaves no output.
    let against = match (&loaded.replayed_log, &outputs.record) {
        (Some((path, log)), Some(record)) => {
            let span = loaded.scenario.metrics.chatter_span();
            Some((path.clone(), compare(record, log, &file, &path.display().to_string(), span)?))
        }
        _ => None,
    };
    let mcap = outputs.commit()?;
    if a.json {
        outln!("{}", summary_json(&summary, against.as_ref(), pil.as_ref())?)?;
    } else {
        print_summary(&file, &loaded, &summary, against.as_ref(), mcap.as_ref())?;
        if let Some(r) = &pil {
            print_pil(r)?;
        }
    }
    Ok(())
}

fn print_pil(r: &PilReport) -> std::io::Result<()> {
    outln!(
        "  on the emulated Cortex-M4F: {} samples; commands equal to the host f32 build's in {} of them (max |du| {:.3e}), references in {}",
        r.samples,
        r.samples - r.host_mismatches,
        r.max_abs_du,
        r.samples - r.reference_mismatches
    )?;
    for (name, c) in [("far", &r.far), ("tracking", &r.tracking)] {
        if c.steps > 0 {
            outln!(
                "  {name} (|e| {} {} rad, {} steps): median {:.0} instructions per step ({:.0} of them the reference), max {:.0}: {:.1} us at 120 MHz and 1 cycle per instruction",
                if name == "far" { ">" } else { "<=" },
                FAR_RAD,
                c.steps,
                c.median_instructions,
                c.median_reference_instructions,
                c.max_instructions,
                c.max_instructions / 120.0
            )?;
        }
    }
    if r.dwt_cycles_per_1000_nops == 0 {
        outln!("  DWT cycle counter: reads 0 (QEMU does not model it); the counts above are instructions")?;
    }
    if r.overruns_at_120mhz > 0 {
        outln!(
            "  OVERRUN: {} steps longer than the {:.0} us period at 120 MHz",
            r.overruns_at_120mhz,
            r.period_secs * 1e6
        )?;
    }
    outln!(
        "  stack high-water {} of {} bytes ({} the main loop's frame); .text {} B, .rodata {} B, .data {} B, .bss {} B",
        r.target.stack_used_bytes,
        r.target.stack_size_bytes,
        r.target.main_frame_bytes,
        r.target.text_bytes,
        r.target.rodata_bytes,
        r.target.data_bytes,
        r.target.bss_bytes
    )
}

fn summary_json(s: &Summary, against: Option<&(PathBuf, Comparison)>, pil: Option<&PilReport>) -> Result<String> {
    let mut v = serde_json::to_value(s)?;
    if let (Some(r), Some(obj)) = (pil, v.as_object_mut()) {
        obj.insert("pil".into(), serde_json::to_value(r)?);
    }
    if let (Some((path, c)), Some(obj)) = (against, v.as_object_mut()) {
        obj.insert(
            "against_log".into(),
            serde_json::json!({"log": path.display().to_string(), "hub_angle_rms_diff_rad": c.hub_angle_rms_diff_rad,
                "itae_run": c.itae_a, "itae_log": c.itae_b,
                "chatter_rms_u_log": c.chatter_b.as_ref().map(|c| c.rms_u),
                "chatter_peak_hz_log": c.chatter_b.as_ref().map(|c| c.peak_hz)}),
        );
    }
    Ok(v.to_string())
}

fn print_summary(
    file: &str,
    loaded: &Loaded,
    s: &Summary,
    against: Option<&(PathBuf, Comparison)>,
    mcap: Option<&PathBuf>,
) -> std::io::Result<()> {
    let sc = &loaded.scenario;
    outln!(
        "{file}: {} controller, {} elements, {:.3} s, seed {}",
        sc.controller.kind(),
        loaded.model.elements(),
        sc.duration_secs,
        sc.seed
    )?;
    if matches!(sc.controller, ControllerSpec::OpenLoop(_)) {
        outln!("  open loop: the logged command played (no reference is tracked)")?;
    } else {
        outln!("  ITAE {:.4}  IAE {:.4}  ISE {:.4}  (true hub angle)", s.itae, s.iae, s.ise)?;
        outln!("  ITAE {:.4} from the hub angle the controller used, as a log has it", s.itae_measured)?;
    }
    outln!("  max |u| {:.3}  final error {:+.4} rad", s.max_abs_u, s.final_error_rad)?;
    outln!(
        "  tip deflection RMS {:.3} mm  tip acceleration RMS {:.3} m/s^2",
        1e3 * s.tip_deflection_rms_m,
        s.tip_accel_rms_mps2
    )?;
    if s.chatter_rms_u.is_finite() {
        let m = &sc.metrics;
        let to = m.chatter_to_secs.map_or("the end".to_string(), |t| format!("{t} s"));
        outln!(
            "  command chatter {:.3} u RMS, peak {:.2} Hz (from {} s to {to})",
            s.chatter_rms_u,
            s.chatter_peak_hz,
            m.chatter_from_secs
        )?;
    }
    if let Some((path, c)) = against {
        let chat = c
            .chatter_b
            .as_ref()
            .map_or(String::new(), |c| format!("; the log's chatter {:.3} u RMS, peak {:.2} Hz", c.rms_u, c.peak_hz));
        let itae = match (c.itae_a, c.itae_b) {
            (Some(a), Some(b)) => format!("; ITAE {a:.3} here, {b:.3} logged ({:+.1}%)", 100.0 * (a / b - 1.0)),
            _ => String::new(),
        };
        outln!(
            "  against the logged run {}: hub angle RMS difference {:.4} rad{itae}{chat}",
            path.display(),
            c.hub_angle_rms_diff_rad,
        )?;
    }
    outln!("  wall {:.3} s, real-time factor {:.1}", s.wall_secs, s.realtime_factor)?;
    if let Some(p) = mcap {
        outln!("  wrote {}", p.display())?;
    }
    Ok(())
}
