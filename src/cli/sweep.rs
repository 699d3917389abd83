//! `flexlink sweep` and `flexlink sweep-merge`: a grid (or Monte Carlo) of runs, and the join of shard tables.

use std::path::{Path, PathBuf};

use super::output::outln;
use anyhow::{bail, Context, Result};
use clap::Args;

use std::sync::atomic::{AtomicUsize, Ordering};

use super::progress::{Milestone, Progress};
use super::Session;
use flexlink::closed_loop::overrides::ELEMENTS_KEY;
use flexlink::io::scenario_file::load;
use flexlink::io::staged::{write_atomically, Existing};

/// Where outputs go that the user did not place: one folder, ignored by git in a clone.
const OUT: &str = "flexlink-out";
use flexlink::studies::monte_carlo::{distributions_markdown, monte_carlo, Jitter};
use flexlink::studies::sweep::{check_points, grid, run_points, Axis, Point};
use flexlink::studies::table::{
    check_shards, failed_rows, fingerprint, merge, row_indices, to_csv, to_markdown, ShardManifest,
};

/// Arguments of `flexlink sweep`.
#[derive(Debug, Args)]
#[allow(clippy::struct_excessive_bools, reason = "command-line flags")]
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
    /// Folder for the tables (default: `flexlink-out/sweep-<scenario name>`, in the working folder).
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
    /// Run only the points whose index is I mod N, e.g. 0/4, or `slurm`: I and N from a Slurm job
    /// array (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_COUNT). Each shard writes
    /// sweep.shard-I-of-N.csv/.md/.json; `sweep-merge` joins them.
    #[arg(long)]
    pub shard: Option<String>,
    /// Overwrite existing tables.
    #[arg(long)]
    pub force: bool,
    /// Exit 0 when points fail (a stability map, a Monte Carlo probing divergence): the table with
    /// its error column is the result. Without it a failed point makes the exit status 1.
    #[arg(long)]
    pub allow_failed_points: bool,
}

/// Arguments of `flexlink sweep-merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard tables (CSV, each with its .json manifest), or folders holding them
    /// (sweep.shard-I-of-N.csv); unsharded tables (no manifest) are joined by point index.
    #[arg(required = true)]
    pub tables: Vec<PathBuf>,
    /// The merged table (CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite it.
    #[arg(long)]
    pub force: bool,
    /// Exit 0 when the merged table has failed points.
    #[arg(long)]
    pub allow_failed_points: bool,
}

/// The sweep's points, its shard, and where its tables go, as the arguments give them.
struct Plan {
    axes: Vec<Axis>,
    points: Vec<Point>,
    shard: Option<(usize, usize)>,
    base_text: String,
    dir: PathBuf,
    suffix: String,
}

impl Plan {
    fn new(a: &SweepArgs) -> Result<Self> {
        let mut axes = Vec::new();
        if !a.elements.is_empty() {
            if a.elements.contains(&0) {
                bail!("--elements: element counts must be at least 1");
            }
            let values = a.elements.iter().map(|n| n.to_string()).collect();
            axes.push(Axis::new(ELEMENTS_KEY, values)?);
        }
        for s in &a.sets {
            axes.push(Axis::parse(s).context("--set")?);
        }
        let shard = match a.shard.as_deref() {
            None => None,
            Some("slurm") => Some(slurm_shard(&|k| std::env::var(k).ok())?),
            Some(s) => Some(parse_shard(s)?),
        };
        let jitters: Vec<Jitter> =
            a.jitters.iter().map(|j| Jitter::parse(j).context("--jitter")).collect::<Result<_>>()?;
        if a.runs == 0 {
            bail!("--runs must be at least 1");
        }
        if !jitters.is_empty() && a.runs < 2 {
            bail!("--jitter needs --runs N (N >= 2)");
        }
        // The base scenario and every point checked before anything runs or is written.
        load(&a.scenario)?;
        let base_text =
            std::fs::read_to_string(&a.scenario).with_context(|| format!("reading {}", a.scenario.display()))?;
        let grid = grid(&axes).context("--set")?;
        let points = if jitters.is_empty() { grid } else { monte_carlo(&base_text, grid, &jitters, a.runs, a.seed)? };
        let mine: Vec<Point> = points.iter().filter(|p| shard.is_none_or(|(i, n)| p.index % n == i)).cloned().collect();
        check_points(&a.scenario, &mine)?;
        let stem = a.scenario.file_stem().map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
        let dir = a.out_dir.clone().unwrap_or_else(|| Path::new(OUT).join(format!("sweep-{stem}")));
        let suffix = shard.map_or(String::new(), |(i, n)| format!(".shard-{i}-of-{n}"));
        Ok(Self { axes, points, shard, base_text, dir, suffix })
    }

    fn file(&self, name: &str, ext: &str) -> PathBuf {
        self.dir.join(format!("{name}{}.{ext}", self.suffix))
    }
}

pub(super) fn sweep(a: &SweepArgs, s: &Session) -> Result<()> {
    let plan = Plan::new(a)?;
    let (csv_path, md_path) = (plan.file("sweep", "csv"), plan.file("sweep", "md"));
    for p in [&csv_path, &md_path, &plan.file("sweep", "json")] {
        if p.exists() && !a.force {
            bail!("{} exists; pass --force to overwrite it", p.display());
        }
    }
    std::fs::create_dir_all(&plan.dir).with_context(|| format!("creating {}", plan.dir.display()))?;
    let total = plan.points.iter().filter(|p| plan.shard.is_none_or(|(i, n)| p.index % n == i)).count();
    // Under Slurm, the cores the job was given; elsewhere every core.
    let jobs = a
        .jobs
        .or_else(|| std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|v| v.parse().ok()))
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mcap_dir = if a.mcap { Some(plan.dir.as_path()) } else { None };
    let progress = Progress::new(format!("sweep {}", a.scenario.display()), s.verbosity);
    let done = AtomicUsize::new(0);
    let tick = || {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress.update(d as f64 / total.max(1) as f64, Milestone::Yes, || format!("{d} of {total} points"));
    };
    let rows = run_points(&a.scenario, plan.points.clone(), plan.shard, jobs, mcap_dir, &s.interrupt, &tick)?;
    progress.finish();
    if let Some((i, n)) = plan.shard {
        // The manifest first: a table is only ever seen with the manifest that says what it is.
        let m = ShardManifest {
            shard: i,
            shards: n,
            points: plan.points.len(),
            indices: rows.iter().map(|r| r.index).collect(),
            sweep: definition(a, &plan),
        };
        write_atomically(&plan.file("sweep", "json"), serde_json::to_string_pretty(&m)?.as_bytes(), Existing::Replace)?;
    }
    write_atomically(&csv_path, to_csv(&rows).as_bytes(), Existing::Replace)?;
    write_atomically(&md_path, to_markdown(&rows).as_bytes(), Existing::Replace)?;
    if a.json {
        outln!("{}", serde_json::to_string(&rows)?)?;
    } else {
        super::output::text(&to_markdown(&rows))?;
        s.note(format!("wrote {} and {}", csv_path.display(), md_path.display()));
    }
    if !a.jitters.is_empty() {
        let dist = distributions_markdown(&rows);
        write_atomically(&plan.file("distribution", "md"), dist.as_bytes(), Existing::Replace)?;
        if !a.json {
            outln!("\nMonte Carlo, {} runs:\n{dist}", rows.len())?;
        }
    }
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    failures(failed, rows.len(), &csv_path, FailedPoints::from_flag(a.allow_failed_points), s)
}

/// The sweep's definition, as a shard's manifest records it.
fn definition(a: &SweepArgs, plan: &Plan) -> String {
    format!(
        "{} {} | {} | jitter {} | runs {} seed {}",
        a.scenario.file_name().map_or(String::new(), |f| f.to_string_lossy().into_owned()),
        fingerprint(plan.base_text.as_bytes()),
        plan.axes.iter().map(|x| format!("{}={}", x.key, x.values.join(","))).collect::<Vec<_>>().join(" "),
        a.jitters.join(" "),
        a.runs,
        a.seed
    )
}

/// Whether failed points fail the command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FailedPoints {
    /// A failed point makes the exit status 1.
    Fail,
    /// The failures are the result (`--allow-failed-points`).
    Allow,
}

impl FailedPoints {
    #[allow(clippy::fn_params_excessive_bools, reason = "the boundary from a command-line flag")]
    fn from_flag(allow: bool) -> Self {
        if allow {
            FailedPoints::Allow
        } else {
            FailedPoints::Fail
        }
    }
}

/// A table with failed points is an error (non-zero exit) unless the failures are the result.
fn failures(failed: usize, rows: usize, table: &std::path::Path, rule: FailedPoints, s: &Session) -> Result<()> {
    if failed == 0 {
        return Ok(());
    }
    if rule == FailedPoints::Allow {
        s.note(format!(
            "{failed} of {rows} points failed (the error column of {} says why); --allow-failed-points: exit 0",
            table.display()
        ));
        return Ok(());
    }
    bail!(
        "{failed} of {rows} points failed: the error column of {} says why (pass --allow-failed-points when failures are the result, e.g. a stability map)",
        table.display()
    )
}

pub(super) fn sweep_merge(a: &MergeArgs, s: &Session) -> Result<()> {
    let mut files = Vec::new();
    for p in &a.tables {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("reading {}", p.display()))?
                .flatten()
                .map(|e| e.path())
                .filter(|f| {
                    let n = f.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
                    n.starts_with("sweep.shard-") && n.ends_with(".csv")
                })
                .collect();
            if found.is_empty() {
                bail!("{}: no shard tables (sweep.shard-I-of-N.csv) in this folder", p.display());
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(p.clone());
        }
    }
    let mut tables = Vec::new();
    let mut shards = Vec::new();
    for p in &files {
        let name = p.display().to_string();
        let text = std::fs::read_to_string(p).with_context(|| format!("reading {name}"))?;
        let manifest = p.with_extension("json");
        if manifest.exists() {
            let m: ShardManifest = serde_json::from_str(
                &std::fs::read_to_string(&manifest).with_context(|| format!("reading {}", manifest.display()))?,
            )
            .with_context(|| format!("{}: not a shard manifest", manifest.display()))?;
            shards.push((name.clone(), m, row_indices(&name, &text)?));
        }
        tables.push((name, text));
    }
    if !shards.is_empty() {
        if shards.len() != tables.len() {
            let plain: Vec<&str> =
                tables.iter().map(|t| t.0.as_str()).filter(|n| !shards.iter().any(|s| s.0 == *n)).collect();
            bail!(
                "{} ha{} no shard manifest (.json) while the other tables do",
                plain.join(", "),
                if plain.len() > 1 { "ve" } else { "s" }
            );
        }
        check_shards(&shards)?;
    }
    let merged = merge(&tables)?;
    write_atomically(&a.out, merged.as_bytes(), Existing::replace_if(a.force))?;
    s.note(format!("wrote {} ({} tables)", a.out.display(), tables.len()));
    let (failed, rows) = failed_rows(&merged);
    failures(failed, rows, &a.out, FailedPoints::from_flag(a.allow_failed_points), s)
}

/// `I/N` as the user wrote it.
fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s.split_once('/').with_context(|| format!("--shard {s:?}: expected I/N or slurm"))?;
    let (i, n): (usize, usize) = (
        i.trim().parse().with_context(|| format!("--shard {s:?}: I"))?,
        n.trim().parse().with_context(|| format!("--shard {s:?}: N"))?,
    );
    if n == 0 || i >= n {
        bail!("--shard {s:?}: need 0 <= I < N");
    }
    Ok((i, n))
}

/// The shard of a Slurm job array task, from its environment (`var`).
fn slurm_shard(var: &dyn Fn(&str) -> Option<String>) -> Result<(usize, usize)> {
    let get = |k: &str| -> Result<usize> {
        let v = var(k).with_context(|| {
            format!("--shard slurm: {k} is not set (submit the sweep as a job array, e.g. sbatch --array=0-3)")
        })?;
        v.trim().parse().with_context(|| format!("--shard slurm: {k}={v:?} is not a number"))
    };
    let (id, count) = (get("SLURM_ARRAY_TASK_ID")?, get("SLURM_ARRAY_TASK_COUNT")?);
    let min = if var("SLURM_ARRAY_TASK_MIN").is_some() { get("SLURM_ARRAY_TASK_MIN")? } else { 0 };
    if var("SLURM_ARRAY_TASK_STEP").is_some() && get("SLURM_ARRAY_TASK_STEP")? != 1 {
        bail!("--shard slurm: the array must be contiguous (--array=0-{}, no :step)", count.saturating_sub(1));
    }
    if id < min || id - min >= count {
        bail!("--shard slurm: task {id} is outside the array of {count} tasks from {min}");
    }
    Ok((id - min, count))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_shards_come_from_the_array_environment() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
        };
        let ok = env(&[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_COUNT", "4"), ("SLURM_ARRAY_TASK_MIN", "0")]);
        assert_eq!(slurm_shard(&ok).unwrap(), (2, 4));
        let offset =
            env(&[("SLURM_ARRAY_TASK_ID", "11"), ("SLURM_ARRAY_TASK_COUNT", "4"), ("SLURM_ARRAY_TASK_MIN", "10")]);
        assert_eq!(slurm_shard(&offset).unwrap(), (1, 4));
        let none = env(&[]);
        assert!(format!("{:#}", slurm_shard(&none).unwrap_err()).contains("SLURM_ARRAY_TASK_ID is not set"));
        let stepped =
            env(&[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_COUNT", "2"), ("SLURM_ARRAY_TASK_STEP", "2")]);
        assert!(format!("{:#}", slurm_shard(&stepped).unwrap_err()).contains("contiguous"));
        assert!(parse_shard("4/4").is_err() && parse_shard("1/4").unwrap() == (1, 4));
    }
}
