//! Figures: the paper's plots from a run, metric and frequency error against N from a sweep table,
//! and two runs side by side. SVG through plotters (pure Rust, no system fonts needed).
//!
//! Every figure is first built as data ([`Figure`]: panels of named traces); the SVG is drawn from
//! it, and the axis ranges it used are returned, so tests check the data rather than pixels.

use std::path::Path;

use anyhow::{bail, Context, Result};
use plotters::prelude::*;

use super::staged::{Existing, Staged};
use crate::closed_loop::runlog::RunLog;

/// One named curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Legend.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Colour, as an index into the palette; `None`: the trace's place in its panel.
    pub colour: Option<usize>,
}

/// One panel: traces sharing axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Log-log axes.
    pub log: bool,
    /// The curves.
    pub traces: Vec<Trace>,
}

/// Axis ranges a panel was drawn with: `((x_min, x_max), (y_min, y_max))`.
pub type Ranges = ((f64, f64), (f64, f64));

impl Panel {
    /// The data's extent over all traces (finite points only; positive only on log axes).
    pub fn ranges(&self) -> Ranges {
        let ok = |v: f64| v.is_finite() && (!self.log || v > 0.0);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for t in &self.traces {
            for (&x, &y) in t.x.iter().zip(&t.y) {
                if ok(x) && ok(y) {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        ((x0, x1), (y0, y1))
    }
}

/// How an axis maps its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scale {
    Linear,
    Log,
}

/// A figure: panels stacked vertically.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The panels.
    pub panels: Vec<Panel>,
}

fn padded(r: (f64, f64), scale: Scale) -> (f64, f64) {
    let (a, b) = r;
    if scale == Scale::Log {
        return (a / 1.2, b * 1.2);
    }
    let span = if b > a { b - a } else { a.abs().max(1.0) };
    (a - 0.05 * span, b + 0.05 * span)
}

/// Draws `fig` as SVG at `path` (through a temporary file); returns each panel's data ranges.
pub fn write_svg(fig: &Figure, path: &Path, existing: Existing) -> Result<Vec<Ranges>> {
    if path.extension().and_then(|e| e.to_str()) != Some("svg") {
        bail!("{}: only SVG output is supported (give a .svg file name)", path.display());
    }
    if fig.panels.is_empty() {
        bail!("nothing to plot");
    }
    let staged = Staged::new(path, existing)?;
    let mut ranges = Vec::with_capacity(fig.panels.len());
    {
        let root = SVGBackend::new(staged.path(), (1000, 260 * fig.panels.len() as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e:?}"))?;
        let areas = root.split_evenly((fig.panels.len(), 1));
        for (area, panel) in areas.iter().zip(&fig.panels) {
            let r = panel.ranges();
            if !(r.0 .0.is_finite() && r.1 .0.is_finite()) {
                bail!("panel {:?} has no finite data to plot", panel.title);
            }
            ranges.push(r);
            let scale = if panel.log { Scale::Log } else { Scale::Linear };
            let (x, y) = (padded(r.0, scale), padded(r.1, scale));
            let mut b = ChartBuilder::on(area);
            b.caption(&panel.title, ("sans-serif", 18)).margin(8).x_label_area_size(35).y_label_area_size(70);
            macro_rules! draw {
                ($chart:expr) => {{
                    let mut chart = $chart.map_err(|e| anyhow::anyhow!("{e:?}"))?;
                    chart
                        .configure_mesh()
                        .x_desc(panel.x_label.as_str())
                        .y_desc(panel.y_label.as_str())
                        .draw()
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                    for (i, t) in panel.traces.iter().enumerate() {
                        let color = Palette99::pick(t.colour.unwrap_or(i)).to_rgba();
                        let pts: Vec<(f64, f64)> = t
                            .x
                            .iter()
                            .zip(&t.y)
                            .map(|(a, b)| (*a, *b))
                            .filter(|(a, b)| a.is_finite() && b.is_finite() && (!panel.log || (*a > 0.0 && *b > 0.0)))
                            .collect();
                        chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                            .map_err(|e| anyhow::anyhow!("{e:?}"))?
                            .label(t.name.as_str())
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                    }
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.8))
                        .border_style(BLACK)
                        .draw()
                        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                }};
            }
            if panel.log {
                draw!(b.build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale()));
            } else {
                draw!(b.build_cartesian_2d(x.0..x.1, y.0..y.1));
            }
        }
        root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    staged.commit()?;
    Ok(ranges)
}

fn trace(name: &str, x: &[f64], y: &[f64]) -> Trace {
    Trace { name: name.into(), x: x.to_vec(), y: y.to_vec(), colour: None }
}

/// A trace in a colour of its own, the same in every panel it appears in.
fn coloured(name: &str, x: &[f64], y: &[f64], colour: usize) -> Trace {
    Trace { colour: Some(colour), ..trace(name, x, y) }
}

fn panel(title: &str, y_label: &str, traces: Vec<Trace>) -> Panel {
    Panel { title: title.into(), x_label: "time (s)".into(), y_label: y_label.into(), log: false, traces }
}

/// The paper's figures for a run: hub angle, reference and error; velocity and acceleration,
/// estimated against true (when known); tip acceleration; control signal.
pub fn run_figure(log: &RunLog) -> Figure {
    let t = &log.t;
    let err: Vec<f64> = log.theta_d.iter().zip(&log.theta).map(|(a, b)| a - b).collect();
    let mut p1 = vec![trace("desired", t, &log.theta_d), trace("measured", t, &log.theta), trace("error", t, &err)];
    let mut p2 = vec![trace("desired", t, &log.vel_d), trace("estimated", t, &log.vel_est)];
    let mut p3 = vec![trace("desired", t, &log.acc_d), trace("estimated", t, &log.acc_est)];
    let mut p4 = vec![trace("measured", t, &log.tip_accel)];
    if let Some(truth) = &log.truth {
        p1.insert(2, trace("true", t, &truth.hub_angle_rad));
        p2.push(trace("true", t, &truth.hub_rate_radps));
        p3.push(trace("true", t, &truth.hub_accel_radps2));
        p4.push(trace("true", t, &truth.tip_accel_mps2));
    }
    Figure {
        panels: vec![
            panel("hub angle", "rad", p1),
            panel("hub velocity", "rad/s", p2),
            panel("hub acceleration", "rad/s^2", p3),
            panel("tip acceleration", "m/s^2", p4),
            panel("control signal", "u", vec![trace("u", t, &log.u)]),
            tip_spectrum(log),
        ],
    }
}

/// Power spectrum of the measured tip acceleration (log-log), taken at the mean sample time.
fn tip_spectrum(log: &RunLog) -> Panel {
    let n = log.t.len();
    let dt = if n > 1 { (log.t[n - 1] - log.t[0]) / (n - 1) as f64 } else { 1.0 };
    let (f, p) = crate::spectral::power_spectrum(&log.tip_accel, dt);
    Panel {
        title: "tip acceleration spectrum (measured)".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "power".into(),
        log: true,
        traces: vec![Trace { name: "tip accel".into(), x: f, y: p, colour: None }],
    }
}

/// Figures for a sweep table (CSV from `flexlink sweep`): each metric column against N, one curve
/// per combination of the other overrides, and the modes' relative error against the beam
/// (log-log).
pub fn sweep_figure(csv: &str, metrics: &[&str]) -> Result<Figure> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().context("empty table")?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let n_col = col("elements").context("the table has no `elements` column")?;
    let err_col = col("error");
    let first_metric = col("itae").context("not a flexlink sweep table")?;
    let group_cols: Vec<usize> = (1..n_col).filter(|&c| header[c] != "model.elements").collect();
    let mut groups: std::collections::BTreeMap<String, Vec<Vec<String>>> = Default::default();
    for l in lines {
        let cells: Vec<String> = l.split(',').map(String::from).collect();
        if err_col.is_some_and(|c| cells.get(c).is_some_and(|e| !e.is_empty())) {
            continue;
        }
        let key = group_cols.iter().map(|&c| format!("{}={}", header[c], cells[c])).collect::<Vec<_>>().join(" ");
        groups.entry(key).or_default().push(cells);
    }
    if groups.is_empty() {
        bail!("the table has no successful points");
    }
    let num = |s: &String| s.parse::<f64>().unwrap_or(f64::NAN);
    let mut panels = Vec::new();
    for m in metrics {
        let c = col(m).with_context(|| format!("no column `{m}` (columns from {:?})", header[first_metric]))?;
        let traces = groups
            .iter()
            .map(|(k, rows)| Trace {
                name: if k.is_empty() { m.to_string() } else { k.clone() },
                x: rows.iter().map(|r| num(&r[n_col])).collect(),
                y: rows.iter().map(|r| num(&r[c])).collect(),
                colour: None,
            })
            .collect();
        panels.push(Panel {
            title: format!("{m} vs elements"),
            x_label: "elements N".into(),
            y_label: m.to_string(),
            log: false,
            traces,
        });
    }
    let rows = groups.values().next().cloned().unwrap_or_default();
    let mut traces = Vec::new();
    for k in 1..=3 {
        if let (Some(f), Some(b)) = (col(&format!("f{k}_hz")), col(&format!("beam_f{k}_hz"))) {
            traces.push(Trace {
                name: format!("mode {k}"),
                x: rows.iter().map(|r| num(&r[n_col])).collect(),
                y: rows.iter().map(|r| (num(&r[f]) / num(&r[b]) - 1.0).abs()).collect(),
                colour: None,
            });
        }
    }
    panels.push(Panel {
        title: "frequency error vs elements".into(),
        x_label: "elements N".into(),
        y_label: "|f / f_beam - 1|".into(),
        log: true,
        traces,
    });
    Ok(Figure { panels })
}

/// A histogram (as a step curve) of one metric column over a sweep table's rows.
pub fn histogram_figure(csv: &str, metric: &str, bins: usize) -> Result<Figure> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().context("empty table")?.split(',').collect();
    let c = header.iter().position(|h| *h == metric).with_context(|| format!("no column `{metric}`"))?;
    let v: Vec<f64> = lines
        .filter_map(|l| l.split(',').nth(c).and_then(|x| x.parse::<f64>().ok()))
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        bail!("no values of `{metric}`");
    }
    let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
    let mut counts = vec![0usize; bins];
    for x in &v {
        counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let (mut xs, mut ys) = (vec![lo], vec![0.0]);
    for (i, n) in counts.iter().enumerate() {
        let (a, b) = (lo + i as f64 * width, lo + (i + 1) as f64 * width);
        xs.extend([a, b]);
        ys.extend([*n as f64, *n as f64]);
    }
    xs.push(lo + bins as f64 * width);
    ys.push(0.0);
    let panel = Panel {
        title: format!("{metric} over {} runs", v.len()),
        x_label: metric.to_string(),
        y_label: "runs".into(),
        log: false,
        traces: vec![Trace { name: metric.to_string(), x: xs, y: ys, colour: None }],
    };
    Ok(Figure { panels: vec![panel] })
}

/// Two runs on shared axes: hub angles (A's reference too), their difference `diff` at times
/// `diff_t`, and both control signals.
pub fn comparison_figure(a: &RunLog, b: &RunLog, name_a: &str, name_b: &str, diff_t: &[f64], diff: &[f64]) -> Figure {
    // One colour per run across every panel: A, B, A's reference, the difference.
    let (ca, cb, cref, cdiff) = (0, 1, 2, 3);
    Figure {
        panels: vec![
            panel(
                "hub angle",
                "rad",
                vec![
                    coloured(&format!("{name_a} desired"), &a.t, &a.theta_d, cref),
                    coloured(name_a, &a.t, &a.theta, ca),
                    coloured(name_b, &b.t, &b.theta, cb),
                ],
            ),
            panel("hub angle difference (A - B)", "rad", vec![coloured("difference", diff_t, diff, cdiff)]),
            panel("control signal", "u", vec![coloured(name_a, &a.t, &a.u, ca), coloured(name_b, &b.t, &b.u, cb)]),
        ],
    }
}
