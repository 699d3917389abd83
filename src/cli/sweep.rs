//! `flexlink sweep` and `flexlink sweep-merge`: a grid (or Monte Carlo) of runs, and the join of shard tables.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;

use crate::closed_loop::scenario::load;
use crate::io::staged::write_atomically;
use crate::studies::monte_carlo::{distributions_markdown, monte_carlo, Jitter};
use crate::studies::sweep::{grid, run_points, Axis};
use crate::studies::table::{merge, to_csv, to_markdown};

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

pub(super) fn sweep(a: &SweepArgs) -> Result<()> {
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
    load(&a.scenario)?;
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
    let jitters: Vec<Jitter> = a.jitters.iter().map(|j| Jitter::parse(j)).collect::<Result<_>>()?;
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    if !jitters.is_empty() && a.runs < 2 {
        bail!("--jitter needs --runs N (N >= 2)");
    }
    let base_text =
        std::fs::read_to_string(&a.scenario).with_context(|| format!("reading {}", a.scenario.display()))?;
    let points =
        if jitters.is_empty() { grid(&axes) } else { monte_carlo(&base_text, grid(&axes), &jitters, a.runs, a.seed)? };
    let total = points.iter().filter(|p| shard.is_none_or(|(i, n)| p.index % n == i)).count();
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points, eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let jobs = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mcap_dir = if a.mcap { Some(dir.as_path()) } else { None };
    let rows = run_points(&a.scenario, points, shard, jobs, mcap_dir, &|| bar.inc(1))?;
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
        let dist = distributions_markdown(&rows);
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

pub(super) fn sweep_merge(a: &MergeArgs) -> Result<()> {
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
    let merged = merge(&tables)?;
    write_atomically(&a.out, merged.as_bytes(), a.force)?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
