//! Monte Carlo over parameter uncertainty: copies of every grid point with jittered parameters, and
//! the distribution of each metric over them (a bistable result shows as two clusters, not one
//! number).

use super::error::{Result, StudyError};
use rand::{RngExt as _, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::sweep::{Point, Row};
use super::table::short;
use crate::closed_loop::metrics::COLUMNS;
use crate::closed_loop::overrides::{number_at, Override};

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
        let (key, pct) = s.split_once('=').ok_or_else(|| StudyError::syntax(s, "key=PCT (a jitter)"))?;
        let pct: f64 = pct.trim().parse().map_err(|_| StudyError::syntax(s, "key=PCT with PCT a number (a jitter)"))?;
        Jitter::new(key.trim(), pct)
    }

    /// A jitter of `pct` percent on `key`; `pct` must be finite and at least 0.
    pub fn new(key: &str, pct: f64) -> Result<Jitter> {
        if !(pct.is_finite() && pct >= 0.0) {
            let reason = "the percentage must be finite and >= 0".into();
            return Err(StudyError::Value { option: "jitter", value: format!("{key}={pct}"), reason });
        }
        Ok(Jitter { key: key.trim().to_string(), pct })
    }

    /// One draw of the parameter around `base`: `base (1 + pct/100 U(-1, 1))`.
    pub fn draw(&self, base: f64, rng: &mut impl rand::Rng) -> f64 {
        let d: f64 = rng.random_range(-1.0..1.0);
        base * (1.0 + self.pct / 100.0 * d)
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
    let doc: toml::Table = toml::from_str(base).map_err(|e| StudyError::Refused {
        file: "the base scenario".into(),
        reason: format!("not valid TOML: {e}"),
    })?;
    let mut bases = Vec::with_capacity(jitters.len());
    for j in jitters {
        let b = number_at(&doc, &j.key).ok_or_else(|| StudyError::Value {
            option: "jitter",
            value: j.key.clone(),
            reason: "the scenario sets no number at this key (write it in the file to jitter it)".into(),
        })?;
        bases.push(b);
    }
    let mut out = Vec::with_capacity(grid_points.len() * runs);
    for p in grid_points {
        for r in 0..runs {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (r as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let mut overrides = p.overrides.clone();
            for (j, b) in jitters.iter().zip(&bases) {
                overrides.push(Override::number(&j.key, j.draw(*b, &mut rng)));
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
    let metric = crate::closed_loop::metrics::metric(metric_name)?.of;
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
    for m in COLUMNS.iter().map(|m| m.name) {
        if let Some(d) = distribution(rows, m) {
            let cells = [d.min, d.q1, d.median, d.q3, d.max].map(short).join(" | ");
            out += &format!("| {m} | {cells} |\n");
        }
    }
    out
}
