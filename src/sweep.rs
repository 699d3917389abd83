//! Parameter sweeps: one scenario, a grid of overrides, every point run in parallel, one table.
//!
//! A point is the base scenario with some keys replaced (`model.elements = 8`,
//! `controller.varphi = 0.1`, ...): the override is applied to the TOML document, and the result is
//! loaded and checked like any scenario file, so a sweep point is exactly the single run it names.
//! Points are numbered in a fixed order (elements outermost, then each `--set` in the order given);
//! the table is sorted by that number whatever order the threads finish in. `--shard I/N` runs the
//! points whose number is `I mod N`; [`merge`] joins shard tables back into the full one.

use std::path::Path;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::Serialize;

use crate::beam::{EulerBernoulli, HubCondition};
use crate::lumped::LumpedModel;
use crate::metrics::Summary;
use crate::scenario::{from_text, Loaded};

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
        let (key, vals) = s.split_once('=').with_context(|| format!("--set {s:?}: expected key=v1,v2,..."))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            bail!("--set {s:?}: the key must be a dotted scenario key such as controller.varphi");
        }
        let values: Vec<String> = vals.split(',').map(|v| v.trim().to_string()).filter(|v| !v.is_empty()).collect();
        if values.is_empty() {
            bail!("--set {s:?}: no values");
        }
        Ok(Axis { key: key.to_string(), values })
    }
}

/// A parameter drawn per Monte Carlo run: `value = base (1 + pct/100 U(-1, 1))`.
#[derive(Clone, Debug, PartialEq)]
pub struct Jitter {
    /// Dotted key of a number set in the scenario.
    pub key: String,
    /// Half-width of the uniform variation (% of the base value).
    pub pct: f64,
}

impl Jitter {
    /// Parses `key=PCT`.
    pub fn parse(s: &str) -> Result<Jitter> {
        let (key, pct) = s.split_once('=').with_context(|| format!("--jitter {s:?}: expected key=PCT"))?;
        let pct: f64 = pct.trim().parse().with_context(|| format!("--jitter {s:?}: PCT must be a number"))?;
        if !(pct.is_finite() && pct >= 0.0) {
            bail!("--jitter {s:?}: PCT must be finite and >= 0");
        }
        Ok(Jitter { key: key.trim().to_string(), pct })
    }
}

/// The number at a dotted key of a TOML document.
fn number_at(doc: &toml::Table, key: &str) -> Option<f64> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = doc;
    for p in &parts[..parts.len() - 1] {
        table = table.get(*p)?.as_table()?;
    }
    match table.get(parts[parts.len() - 1])? {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `runs` Monte Carlo copies of every grid point, each with its own draws of the jittered
/// parameters (a generator seeded from `seed` and the run number, so any run can be redone alone).
pub fn monte_carlo(
    base: &str,
    grid_points: Vec<Point>,
    jitters: &[Jitter],
    runs: usize,
    seed: u64,
) -> Result<Vec<Point>> {
    use rand::{RngExt as _, SeedableRng};
    let doc: toml::Table = toml::from_str(base).context("the base scenario is not valid TOML")?;
    let mut bases = Vec::with_capacity(jitters.len());
    for j in jitters {
        let b = number_at(&doc, &j.key).with_context(|| {
            format!("--jitter {}: the scenario sets no number at this key (write it in the file to jitter it)", j.key)
        })?;
        bases.push(b);
    }
    let mut out = Vec::with_capacity(grid_points.len() * runs);
    for p in grid_points {
        for r in 0..runs {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ (r as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let mut overrides = p.overrides.clone();
            for (j, b) in jitters.iter().zip(&bases) {
                let d: f64 = rng.random_range(-1.0..1.0);
                overrides.push((j.key.clone(), format!("{:?}", b * (1.0 + j.pct / 100.0 * d))));
            }
            out.push(Point { index: out.len(), overrides });
        }
    }
    Ok(out)
}

/// Median, quartiles and extremes of one metric over rows.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Distribution {
    /// Smallest.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest.
    pub max: f64,
}

/// The distribution of a metric over the successful rows (linear interpolation between order
/// statistics); `None` when there are none or `metric_name` is not a metric column.
pub fn distribution(rows: &[Row], metric_name: &str) -> Option<Distribution> {
    let (_, metric) = METRIC_COLUMNS.iter().find(|(name, _)| *name == metric_name)?;
    let mut v: Vec<f64> =
        rows.iter().filter_map(|r| r.summary.as_ref()).map(metric).filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let x = p * (v.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x - x.floor());
        v[i] + f * (v[(i + 1).min(v.len() - 1)] - v[i])
    };
    Some(Distribution { min: v[0], q1: q(0.25), median: q(0.5), q3: q(0.75), max: v[v.len() - 1] })
}

/// The distributions of every metric, as Markdown.
pub fn distributions_markdown(rows: &[Row]) -> String {
    let mut out = String::from("| metric | min | q1 | median | q3 | max |\n|---|---|---|---|---|---|\n");
    for (m, _) in METRIC_COLUMNS {
        if let Some(d) = distribution(rows, m) {
            let cells = [d.min, d.q1, d.median, d.q3, d.max].map(short).join(" | ");
            out += &format!("| {m} | {cells} |\n");
        }
    }
    out
}

/// A number for a Markdown table: four decimals, or four significant digits when it is small
/// (modal energies in J).
fn short(v: f64) -> String {
    if v != 0.0 && v.abs() < 0.01 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// One point of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Position in the full grid.
    pub index: usize,
    /// `(key, value)` overrides, elements first.
    pub overrides: Vec<(String, String)>,
}

/// Every point of the grid of `axes`, in order (the first axis outermost).
pub fn grid(axes: &[Axis]) -> Vec<Point> {
    let mut points = vec![Vec::<(String, String)>::new()];
    for a in axes {
        points = points
            .into_iter()
            .flat_map(|p| {
                a.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((a.key.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    points.into_iter().enumerate().map(|(index, overrides)| Point { index, overrides }).collect()
}

fn literal(v: &str) -> toml::Value {
    // A TOML literal if it is one (number, bool, quoted string, inline table), else a bare string.
    match toml::from_str::<toml::Table>(&format!("x = {v}")) {
        Ok(mut t) => t.remove("x").unwrap_or_else(|| toml::Value::String(v.into())),
        Err(_) => toml::Value::String(v.to_string()),
    }
}

/// The base scenario text with the overrides applied (tables created as needed).
pub fn apply(base: &str, overrides: &[(String, String)]) -> Result<String> {
    let mut doc: toml::Table = toml::from_str(base).context("the base scenario is not valid TOML")?;
    for (key, value) in overrides {
        let parts: Vec<&str> = key.split('.').collect();
        let mut table = &mut doc;
        for p in &parts[..parts.len() - 1] {
            let entry = table.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                _ => bail!("--set {key}: `{p}` is not a table in the scenario"),
            };
        }
        let last = parts[parts.len() - 1];
        table.insert(last.to_string(), literal(value));
        // A model given by URDF cannot take an element count: say so plainly.
        if key == "model.elements" && doc.get("model").and_then(|m| m.get("urdf")).is_some() {
            bail!("--elements needs a scenario whose [model] is `beam = {{...}}`, not a URDF file");
        }
    }
    Ok(toml::to_string(&doc)?)
}

/// One row of a sweep table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Position in the full grid.
    pub index: usize,
    /// The overrides of this point.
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
    let lumped: Vec<f64> = LumpedModel::from_model(&l.model).modes(false).hz().into_iter().take(3).collect();
    let beam = l.model.beam.map(|mut p| {
        // The plant's hub carries the drive's reflected rotor too.
        p.hub_inertia_kgm2 += l.scenario.actuator.reflected_inertia_kgm2();
        EulerBernoulli { props: p }.frequencies_hz(3, HubCondition::Free)
    });
    (lumped, beam.unwrap_or_default())
}

/// Runs one point: the single run it names; with `mcap_dir`, also writes `point-<index>.mcap` there.
pub fn run_point(base: &str, file: &Path, dir: &Path, p: &Point, mcap_dir: Option<&Path>) -> Row {
    let mut row = Row {
        index: p.index,
        overrides: p.overrides.clone(),
        elements: None,
        summary: None,
        modes_hz: vec![],
        beam_hz: vec![],
        error: None,
    };
    let result = (|| -> Result<(Summary, usize, (Vec<f64>, Vec<f64>))> {
        let text = apply(base, &p.overrides)?;
        let loaded = from_text(&text, file, dir)?;
        let s = match mcap_dir {
            None => crate::run::run(&loaded, &mut [], &mut |_| {})?.summary,
            Some(d) => {
                let name = file.display().to_string();
                let info = crate::record::RunInfo {
                    scenario_file: &name,
                    scenario_text: &text,
                    urdf_text: &loaded.urdf_text,
                    seed: loaded.scenario.seed,
                };
                let mut rec = crate::record::McapRecorder::create(
                    &d.join(format!("point-{}.mcap", p.index)),
                    true,
                    &loaded.model,
                    &info,
                    loaded.scenario.output.scene_hz,
                )?;
                let s = crate::run::run(&loaded, &mut [&mut rec], &mut |_| {})?.summary;
                rec.finish()?;
                s
            }
        };
        Ok((s, loaded.model.elements(), modes(&loaded)))
    })();
    match result {
        Ok((mut s, n, (m, b))) => {
            s.wall_secs = 0.0;
            s.realtime_factor = 0.0;
            row.summary = Some(s);
            row.elements = Some(n);
            row.modes_hz = m;
            row.beam_hz = b;
        }
        Err(e) => row.error = Some(format!("{e:#}")),
    }
    row
}

/// Runs the points of `grid(axes)` that belong to `shard = (i, n)` on `jobs` threads; `tick` is
/// called after each point.
pub fn run_sweep(
    scenario: &Path,
    axes: &[Axis],
    shard: Option<(usize, usize)>,
    jobs: usize,
    mcap_dir: Option<&Path>,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Row>> {
    run_points(scenario, grid(axes), shard, jobs, mcap_dir, tick)
}

/// Runs the given points (those of `shard = (i, n)`) on `jobs` threads; rows sorted by index.
pub fn run_points(
    scenario: &Path,
    points: Vec<Point>,
    shard: Option<(usize, usize)>,
    jobs: usize,
    mcap_dir: Option<&Path>,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Row>> {
    let base = std::fs::read_to_string(scenario).with_context(|| format!("reading {}", scenario.display()))?;
    let dir = scenario.parent().unwrap_or(Path::new("."));
    let points: Vec<Point> = points.into_iter().filter(|p| shard.is_none_or(|(i, n)| p.index % n == i)).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build()?;
    let mut rows: Vec<Row> = pool.install(|| {
        points
            .par_iter()
            .map(|p| {
                let r = run_point(&base, scenario, dir, p, mcap_dir);
                tick();
                r
            })
            .collect()
    });
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}

/// A metric column: its name and its field of [`Summary`].
type MetricColumn = (&'static str, fn(&Summary) -> f64);

/// The metric columns of a sweep table, in order.
const METRIC_COLUMNS: [MetricColumn; 10] = [
    ("itae", |s| s.itae),
    ("itae_measured", |s| s.itae_measured),
    ("iae", |s| s.iae),
    ("ise", |s| s.ise),
    ("max_abs_u", |s| s.max_abs_u),
    ("tip_deflection_rms_m", |s| s.tip_deflection_rms_m),
    ("tip_accel_rms_mps2", |s| s.tip_accel_rms_mps2),
    ("final_error_rad", |s| s.final_error_rad),
    ("first_mode_energy_j", |s| s.first_mode_energy_j),
    ("higher_mode_energy_j", |s| s.higher_mode_energy_j),
];

fn header(axes: &[String]) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    h.extend(axes.iter().cloned());
    h.push("elements".into());
    h.extend(METRIC_COLUMNS.iter().map(|(name, _)| name.to_string()));
    h.extend(["f1_hz", "f2_hz", "f3_hz", "beam_f1_hz", "beam_f2_hz", "beam_f3_hz", "error"].map(String::from));
    h
}

fn keys(rows: &[Row]) -> Vec<String> {
    rows.first().map(|r| r.overrides.iter().map(|(k, _)| k.clone()).collect()).unwrap_or_default()
}

fn cells(r: &Row) -> Vec<String> {
    let mut c = vec![r.index.to_string()];
    c.extend(r.overrides.iter().map(|(_, v)| v.clone()));
    c.push(r.elements.map_or(String::new(), |n| n.to_string()));
    for (_, metric) in METRIC_COLUMNS {
        c.push(r.summary.as_ref().map_or(String::new(), |s| format!("{}", metric(s))));
    }
    for list in [&r.modes_hz, &r.beam_hz] {
        for i in 0..3 {
            c.push(list.get(i).map_or(String::new(), |v| format!("{v}")));
        }
    }
    c.push(r.error.clone().unwrap_or_default());
    c
}

fn csv_escape(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table as CSV (full precision: a merged table equals the unsharded one).
pub fn to_csv(rows: &[Row]) -> String {
    let mut out = header(&keys(rows)).join(",") + "\n";
    for r in rows {
        out += &(cells(r).iter().map(|c| csv_escape(c)).collect::<Vec<_>>().join(",") + "\n");
    }
    out
}

/// The table as Markdown (4 significant digits).
pub fn to_markdown(rows: &[Row]) -> String {
    let h = header(&keys(rows));
    let mut out = format!("| {} |\n|{}|\n", h.join(" | "), vec!["---"; h.len()].join("|"));
    for r in rows {
        let c: Vec<String> = cells(r)
            .into_iter()
            .map(|c| match c.parse::<f64>() {
                Ok(v) if c.contains('.') || c.contains('e') => short(v),
                _ => c.replace('|', "\\|"),
            })
            .collect();
        out += &format!("| {} |\n", c.join(" | "));
    }
    out
}

fn split_csv_line(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Joins shard tables (CSV text, each with its header) into one, sorted by point index; refuses
/// tables with different columns or a point that appears twice.
pub fn merge(tables: &[(String, String)]) -> Result<String> {
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for (name, text) in tables {
        let mut lines = text.lines();
        let h = lines.next().with_context(|| format!("{name}: empty table"))?.to_string();
        match &header {
            None => header = Some(h),
            Some(prev) if *prev != h => bail!("{name}: its columns differ from the first table's"),
            _ => {}
        }
        for (n, line) in lines.enumerate() {
            if line.is_empty() {
                continue;
            }
            let idx: usize =
                split_csv_line(line)[0].parse().with_context(|| format!("{name}:{}: no point index", n + 2))?;
            if rows.iter().any(|(i, _)| *i == idx) {
                bail!("{name}:{}: point {idx} appears in two tables", n + 2);
            }
            rows.push((idx, line.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    let mut out = header.context("no tables")? + "\n";
    for (_, l) in rows {
        out += &l;
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_the_cartesian_product_in_order() {
        let g =
            grid(&[Axis::parse("model.elements=1,2").unwrap(), Axis::parse("controller.varphi=0.1,0.2,0.3").unwrap()]);
        assert_eq!(g.len(), 6);
        assert_eq!(
            g[4].overrides,
            vec![("model.elements".into(), "2".into()), ("controller.varphi".into(), "0.2".into())]
        );
    }

    #[test]
    fn overrides_keep_types_and_create_tables() {
        let t = apply(
            "seed = 1\n[controller]\nkind = \"pid\"\n",
            &[
                ("controller.kp".into(), "3.5".into()),
                ("sensors.accel.range_g".into(), "4".into()),
                ("model.layout".into(), "naive".into()),
            ],
        )
        .unwrap();
        let v: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(v["controller"]["kp"].as_float(), Some(3.5));
        assert_eq!(v["sensors"]["accel"]["range_g"].as_integer(), Some(4));
        assert_eq!(v["model"]["layout"].as_str(), Some("naive"));
    }

    #[test]
    fn csv_round_trips_through_the_splitter() {
        assert_eq!(split_csv_line("1,\"a,b\",\"say \"\"x\"\"\",3"), vec!["1", "a,b", "say \"x\"", "3"]);
    }
}
