//! Parameter sweeps: one scenario, a grid of overrides, every point run in parallel, one table.
//!
//! A point is the base scenario with some keys replaced (`model.elements = 8`,
//! `controller.varphi = 0.1`, ...) through [`crate::closed_loop::overrides::apply`], so a sweep point
//! is exactly the single run it names. Points are numbered in a fixed order (elements outermost, then
//! each `--set` in the order given); the table is sorted by that number whatever order the threads
//! finish in. `--shard I/N` runs the points whose number is `I mod N`; [`super::table::merge`] joins
//! shard tables back into the full one.

use crate::io::staged::Existing;
use std::path::Path;

use super::error::{Result, StudyError};
use rayon::prelude::*;
use serde::Serialize;

use crate::closed_loop::interrupt::Interrupt;
use crate::closed_loop::metrics::Summary;
use crate::closed_loop::overrides::{apply, Override, OverrideError};
use crate::closed_loop::run::{run, Hooks};
use crate::closed_loop::scenario::{Loaded, ScenarioError};
use crate::io::mcap::{McapRecorder, RunInfo};
use crate::io::scenario_file::{from_text, from_text_without_replay};
use crate::plant::continuum::{EulerBernoulli, HubCondition};
use crate::plant::lumped::LumpedModel;

/// One axis of the grid: a dotted scenario key and its values (TOML literals).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Dotted key, e.g. `controller.varphi`.
    pub key: String,
    /// Values as written (`0.1`, `"naive"`, `true`).
    pub values: Vec<String>,
}

impl Axis {
    /// Parses `key=v1,v2,...`.
    pub fn parse(s: &str) -> Result<Axis> {
        let (key, vals) = s.split_once('=').ok_or_else(|| StudyError::syntax(s, "key=v1,v2,..."))?;
        Axis::new(key, vals.split(',').map(str::to_string).collect())
    }

    /// An axis over `key` (a dotted scenario key) taking `values` (TOML literals; blank ones are
    /// dropped, at least one must remain).
    pub fn new(key: &str, values: Vec<String>) -> Result<Axis> {
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            let reason = "the key must be a dotted scenario key such as controller.varphi".into();
            return Err(StudyError::Value { option: "sweep axis", value: format!("{key:?}"), reason });
        }
        let values: Vec<String> = values.into_iter().map(|v| v.trim().to_string()).filter(|v| !v.is_empty()).collect();
        if values.is_empty() {
            return Err(StudyError::Value { option: "sweep axis", value: key.to_string(), reason: "no values".into() });
        }
        Ok(Axis { key: key.to_string(), values })
    }

    /// The override of each value.
    fn overrides(&self) -> Result<Vec<Override>, OverrideError> {
        self.values.iter().map(|v| Override::literal(&self.key, v)).collect()
    }
}

/// One point of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Position in the full grid.
    pub index: usize,
    /// Its overrides, elements first.
    pub overrides: Vec<Override>,
}

/// Every point of the grid of `axes`, in order (the first axis outermost).
pub fn grid(axes: &[Axis]) -> Result<Vec<Point>, OverrideError> {
    let mut points = vec![Vec::<Override>::new()];
    for a in axes {
        let values = a.overrides()?;
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(v.clone());
                    q
                })
            })
            .collect();
    }
    Ok(points.into_iter().enumerate().map(|(index, overrides)| Point { index, overrides }).collect())
}

/// One row of a sweep table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Position in the full grid.
    pub index: usize,
    /// The overrides of this point: key and value as written.
    pub overrides: Vec<(String, String)>,
    /// Number of elements of the model run.
    pub elements: Option<usize>,
    /// Closed-loop metrics (wall time set to 0 so tables compare).
    pub summary: Option<Summary>,
    /// First three free-hub modes of the plant's lumped model (Hz).
    pub modes_hz: Vec<f64>,
    /// The same modes of the Euler-Bernoulli beam with the plant's hub (Hz), when known.
    pub beam_hz: Vec<f64>,
    /// Why the point failed.
    pub error: Option<String>,
}

fn modes(l: &Loaded) -> (Vec<f64>, Vec<f64>) {
    let lumped: Vec<f64> =
        LumpedModel::from_model(&l.model).modes(HubCondition::Free).hz().into_iter().take(3).collect();
    let beam = l.model.beam.map(|mut p| {
        // The plant's hub carries the drive's reflected rotor too.
        p.hub_inertia_kgm2 += l.scenario.actuator.reflected_inertia_kgm2();
        EulerBernoulli { props: p }.frequencies_hz(3, HubCondition::Free)
    });
    (lumped, beam.unwrap_or_default())
}

/// Runs one point: the single run it names; with `mcap_dir`, also writes `point-<index>.mcap` there.
pub fn run_point(
    base: &str,
    file: &Path,
    dir: &Path,
    p: &Point,
    mcap_dir: Option<&Path>,
    interrupt: &Interrupt,
) -> Row {
    let mut row = Row {
        index: p.index,
        overrides: p.overrides.iter().map(|o| (o.key.clone(), o.value_display())).collect(),
        elements: None,
        summary: None,
        modes_hz: vec![],
        beam_hz: vec![],
        error: None,
    };
    match simulate_point(base, file, dir, p, mcap_dir, interrupt) {
        Ok((loaded, mut s)) => {
            s.wall_secs = 0.0;
            s.realtime_factor = 0.0;
            row.summary = Some(s);
            row.elements = Some(loaded.model.elements());
            (row.modes_hz, row.beam_hz) = modes(&loaded);
        }
        Err(e) => row.error = Some(e.to_string()),
    }
    row
}

/// The scenario of point `p` and its closed-loop summary (and MCAP, with `mcap_dir`).
fn simulate_point(
    base: &str,
    file: &Path,
    dir: &Path,
    p: &Point,
    mcap_dir: Option<&Path>,
    interrupt: &Interrupt,
) -> Result<(Loaded, Summary)> {
    let text = apply(base, &p.overrides)?;
    let loaded = from_text(&text, file, dir)?;
    let Some(d) = mcap_dir else {
        let s = run(&loaded, &mut [], Hooks::interruptible(interrupt))?.summary;
        return Ok((loaded, s));
    };
    let name = file.display().to_string();
    let info = RunInfo::of(&loaded, &name);
    let path = d.join(format!("point-{}.mcap", p.index));
    let mut rec =
        McapRecorder::create(&path, Existing::Replace, &loaded.model, &info, loaded.scenario.output.scene_hz)?;
    let s = run(&loaded, &mut [&mut rec], Hooks::interruptible(interrupt))?.summary;
    rec.finish()?;
    Ok((loaded, s))
}

/// The text of a scenario file.
pub(crate) fn read_scenario(path: &Path) -> Result<String> {
    std::fs::read_to_string(path)
        .map_err(|reason| StudyError::Scenario(ScenarioError::Io { file: path.display().to_string(), reason }))
}

/// Checks every point before any runs: its overrides apply to the base scenario (keys that are
/// tables, `--elements` against a URDF model) and the result is a valid scenario (unknown keys,
/// wrong types, ranges), with the same error a scenario file would get, prefixed by the point.
/// Nothing is run and nothing is written.
pub fn check_points(scenario: &Path, points: &[Point]) -> Result<()> {
    let base = read_scenario(scenario)?;
    let dir = scenario.parent().unwrap_or(Path::new("."));
    let describe = |p: &Point| {
        p.overrides.iter().map(|o| format!("{}={}", o.key, o.value_display())).collect::<Vec<_>>().join(" ")
    };
    for p in points {
        let at_point = |e: StudyError| StudyError::Point { index: p.index, point: describe(p), source: Box::new(e) };
        let text = apply(&base, &p.overrides)
            .map_err(|e| ScenarioError::Override { file: scenario.display().to_string(), source: e })
            .map_err(|e| at_point(e.into()))?;
        from_text_without_replay(&text, scenario, dir).map_err(|e| at_point(e.into()))?;
    }
    Ok(())
}

/// Runs the points of `grid(axes)` that belong to `shard = (i, n)` on `jobs` threads; `tick` is
/// called after each point.
pub fn run_sweep(
    scenario: &Path,
    axes: &[Axis],
    shard: Option<(usize, usize)>,
    jobs: usize,
    mcap_dir: Option<&Path>,
    interrupt: &Interrupt,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Row>> {
    run_points(scenario, grid(axes)?, shard, jobs, mcap_dir, interrupt, tick)
}

/// Runs the given points (those of `shard = (i, n)`) on `jobs` threads; rows sorted by index.
pub fn run_points(
    scenario: &Path,
    points: Vec<Point>,
    shard: Option<(usize, usize)>,
    jobs: usize,
    mcap_dir: Option<&Path>,
    interrupt: &Interrupt,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Row>> {
    let base = read_scenario(scenario)?;
    let dir = scenario.parent().unwrap_or(Path::new("."));
    let points: Vec<Point> = points.into_iter().filter(|p| shard.is_none_or(|(i, n)| p.index % n == i)).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| StudyError::Search { reason: format!("starting {jobs} threads: {e}") })?;
    let mut rows: Vec<Row> = pool.install(|| {
        points
            .par_iter()
            .filter(|_| !interrupt.is_requested())
            .map(|p| {
                let r = run_point(&base, scenario, dir, p, mcap_dir, interrupt);
                tick();
                r
            })
            .collect()
    });
    // An interrupted sweep writes no table: the points it finished keep their MCAPs, the others
    // left nothing.
    if interrupt.is_requested() {
        let when = format!("after {} of {} points", rows.iter().filter(|r| r.error.is_none()).count(), points.len());
        return Err(StudyError::Interrupted { study: "sweep", when });
    }
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_the_cartesian_product_in_order() {
        let g =
            grid(&[Axis::parse("model.elements=1,2").unwrap(), Axis::parse("controller.varphi=0.1,0.2,0.3").unwrap()])
                .unwrap();
        assert_eq!(g.len(), 6);
        assert_eq!(
            g[4].overrides,
            vec![Override::literal("model.elements", "2").unwrap(), Override::number("controller.varphi", 0.2)]
        );
    }
}
