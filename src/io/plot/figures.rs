//! The figures flexlink draws, as data: a run's (the paper's panels and the tip's spectrum), a
//! sweep's (each metric against N, the modes' error against the beam), a Monte Carlo histogram and
//! two runs compared. Every axis says its quantity and unit.

use crate::closed_loop::overrides::ELEMENTS_KEY;
use crate::io::error::{IoError, Result};

use super::{Axis, Figure, Mark, Panel, Scale, Style, Trace, Width};
use crate::closed_loop::loop_response::LoopResponse;
use crate::closed_loop::metrics::{metric, Chatter, COLUMNS};
use crate::closed_loop::runlog::{RunLog, TipAccel};

fn trace(name: &str, x: &[f64], y: &[f64]) -> Trace {
    Trace { name: name.into(), x: x.to_vec(), y: y.to_vec(), colour: None, style: Style::Line, emphasis: false }
}

/// A trace in a colour of its own, the same in every panel it appears in.
fn coloured(name: &str, x: &[f64], y: &[f64], colour: usize) -> Trace {
    Trace { colour: Some(colour), ..trace(name, x, y) }
}

fn time_panel(title: &str, y_label: &str, traces: Vec<Trace>) -> Panel {
    Panel { title: title.into(), x: Axis::linear("time (s)"), y: Axis::linear(y_label), traces, marks: vec![] }
}

/// The paper's figures for a run: hub angle, reference and error; velocity and acceleration,
/// estimated against true (when known); tip acceleration, measured and true; the command; and the
/// measured tip acceleration's spectrum. Two columns, 17 cm wide.
pub fn run_figure(log: &RunLog) -> Figure {
    let t = &log.time_s;
    let (c_ref, c_meas, c_true, c_err) = (6, 0, 1, 2);
    let some = |v: &Option<Vec<f64>>, name: &str, c: usize| v.as_deref().map(|v| coloured(name, t, v, c));
    let mut p1: Vec<Trace> = some(&log.reference_rad, "reference", c_ref).into_iter().collect();
    p1.push(coloured("measured", t, &log.hub_angle_rad, c_meas));
    if let Some(r) = &log.reference_rad {
        let err: Vec<f64> = r.iter().zip(&log.hub_angle_rad).map(|(a, b)| a - b).collect();
        p1.push(coloured("error", t, &err, c_err));
    }
    let mut p2: Vec<Trace> =
        [some(&log.reference_radps, "reference", c_ref), some(&log.hub_rate_est_radps, "estimated", c_meas)]
            .into_iter()
            .flatten()
            .collect();
    let mut p3: Vec<Trace> =
        [some(&log.reference_radps2, "reference", c_ref), some(&log.hub_accel_est_radps2, "estimated", c_meas)]
            .into_iter()
            .flatten()
            .collect();
    let mut p4 = Vec::new();
    if let Some(truth) = &log.truth {
        let at = p1.len().min(2);
        p1.insert(at, coloured("true", t, &truth.hub_angle_rad, c_true));
        p2.push(coloured("true", t, &truth.hub_rate_radps, c_true));
        p3.push(coloured("true", t, &truth.hub_accel_radps2, c_true));
        // The true signal under the measured one, which is noisier: the measured is drawn on top.
        p4.push(coloured("true", t, &truth.tip_accel_mps2, c_true));
    }
    let mut panels = vec![time_panel("hub angle", "angle (rad)", p1)];
    if !p2.is_empty() {
        panels.push(time_panel("hub rate", "rate (rad/s)", p2));
    }
    if !p3.is_empty() {
        panels.push(time_panel("hub acceleration", "acceleration (rad/s²)", p3));
    }
    if let Some(tip) = &log.tip_accel {
        p4.push(Trace { emphasis: true, ..coloured("measured", t, tip.values(), c_meas) });
        let tip_label = match tip {
            TipAccel::Mps2(_) => "acceleration (m/s²)",
            TipAccel::PerArmRadps2(_) => "over the arm a/L (rad/s²)",
        };
        panels.push(time_panel("tip acceleration", tip_label, p4));
    }
    if let Some(alpha) = &log.link_deflection_rad {
        panels.push(time_panel("link deflection", "angle (rad)", vec![coloured("gauge", t, alpha, c_meas)]));
    }
    panels.push(time_panel("command", "command (u)", vec![coloured("u", t, &log.command_u, c_meas)]));
    if let Some(tip) = &log.tip_accel {
        panels.push(tip_spectrum(t, tip));
    }
    Figure { panels, columns: 2, width: Width::Double }
}

/// Power spectral density of the measured tip acceleration (log-log), at the mean sample time.
fn tip_spectrum(t: &[f64], tip: &TipAccel) -> Panel {
    let n = t.len();
    let dt = if n > 1 { (t[n - 1] - t[0]) / (n - 1) as f64 } else { 1.0 };
    let (f, p) = crate::spectral::power_spectral_density(tip.values(), dt);
    Panel {
        title: "tip acceleration spectrum".into(),
        x: Axis { label: "frequency (Hz)".into(), scale: Scale::Log10 },
        y: Axis { label: format!("PSD (({})²/Hz)", tip.unit()), scale: Scale::Log10 },
        traces: vec![Trace { name: String::new(), ..trace("", &f, &p) }],
        marks: vec![],
    }
}

/// A sweep table's columns, parsed.
struct Table<'a> {
    header: Vec<&'a str>,
    rows: Vec<Vec<&'a str>>,
}

impl<'a> Table<'a> {
    fn parse(csv: &'a str) -> Result<Self> {
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().ok_or_else(|| table_error("empty table"))?.split(',').collect();
        if !header.contains(&"itae") {
            return Err(table_error("not a flexlink sweep table (no `itae` column)"));
        }
        let error = header.iter().position(|h| *h == "error");
        let rows = lines
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|cells| error.is_none_or(|c| cells.get(c).is_none_or(|e| e.is_empty())))
            .collect();
        Ok(Self { header, rows })
    }

    fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| *h == name)
    }

    /// The metric columns, named for an error that lists them.
    fn metric_names(&self) -> String {
        COLUMNS.iter().filter(|m| self.col(m.name).is_some()).map(|m| m.name).collect::<Vec<_>>().join(", ")
    }

    fn metric_col(&self, name: &str) -> Result<(usize, &'static str)> {
        match (self.col(name), metric(name)) {
            (Some(c), Some(m)) => Ok((c, m.label)),
            _ => Err(table_error(format!("no metric column `{name}`; the table has: {}", self.metric_names()))),
        }
    }
}

fn num(s: &str) -> f64 {
    s.parse::<f64>().unwrap_or(f64::NAN)
}

/// Figures for a sweep table (CSV from `flexlink sweep`): each metric against N (log-2 axis, a
/// marker at every point), one curve per combination of the other overrides, and the modes'
/// relative error against the beam (log-log). One column, 8.5 cm wide.
pub fn sweep_figure(csv: &str, metrics: &[&str]) -> Result<Figure> {
    let table = Table::parse(csv)?;
    let n_col = table.col("elements").ok_or_else(|| table_error("the table has no `elements` column"))?;
    let group_cols: Vec<usize> =
        (1..n_col).filter(|&c| table.header[c] != ELEMENTS_KEY && table.header[c] != "elements").collect();
    let mut groups: std::collections::BTreeMap<String, Vec<&Vec<&str>>> = Default::default();
    for r in &table.rows {
        // Legends name the value, the key once if there is one axis.
        let key = group_cols
            .iter()
            .map(|&c| {
                let short = table.header[c].rsplit('.').next().unwrap_or(table.header[c]);
                format!("{short}={}", r[c].trim_matches('"'))
            })
            .collect::<Vec<_>>()
            .join(", ");
        groups.entry(key).or_default().push(r);
    }
    if groups.is_empty() {
        return Err(table_error("the table has no successful points"));
    }
    let elements_axis = Axis { label: "elements N".into(), scale: Scale::Log2 };
    let mut panels = Vec::new();
    for m in metrics {
        let (c, label) = table.metric_col(m)?;
        let traces = groups
            .iter()
            .map(|(k, rows)| Trace {
                name: k.clone(),
                x: rows.iter().map(|r| num(r[n_col])).collect(),
                y: rows.iter().map(|r| num(r[c])).collect(),
                colour: None,
                style: Style::LinePoints,
                emphasis: false,
            })
            .collect();
        let title = label.split(" (").next().unwrap_or(label).to_string();
        panels.push(Panel { title, x: elements_axis.clone(), y: Axis::linear(label), traces, marks: vec![] });
    }
    let rows = groups.values().next().cloned().unwrap_or_default();
    let mut traces = Vec::new();
    for k in 1..=3 {
        if let (Some(f), Some(b)) = (table.col(&format!("f{k}_hz")), table.col(&format!("beam_f{k}_hz"))) {
            traces.push(Trace {
                name: format!("mode {k}"),
                x: rows.iter().map(|r| num(r[n_col])).collect(),
                y: rows.iter().map(|r| (num(r[f]) / num(r[b]) - 1.0).abs()).collect(),
                colour: None,
                style: Style::LinePoints,
                emphasis: false,
            });
        }
    }
    panels.push(Panel {
        title: "frequency error against the beam".into(),
        x: elements_axis,
        y: Axis { label: "|f / f_beam − 1|".into(), scale: Scale::Log10 },
        traces,
        marks: vec![],
    });
    Ok(Figure { panels, columns: 1, width: Width::Single })
}

/// A histogram (as a step curve) of one metric over a sweep table's rows, with `marks` (the logged
/// value) drawn across it. One column wide.
pub fn histogram_figure(csv: &str, name: &str, bins: usize, marks: &[Mark]) -> Result<Figure> {
    let table = Table::parse(csv)?;
    let (c, label) = table.metric_col(name)?;
    let v: Vec<f64> = table.rows.iter().filter_map(|r| r.get(c).map(|x| num(x))).filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Err(table_error(format!("no values of `{name}`")));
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
        title: format!("{} runs", v.len()),
        x: Axis::linear(label),
        y: Axis { label: "runs".into(), scale: Scale::Count },
        traces: vec![Trace { emphasis: true, ..trace("", &xs, &ys) }],
        marks: marks.to_vec(),
    };
    Ok(Figure { panels: vec![panel], columns: 1, width: Width::Single })
}

/// The command's chatter spectra of two runs ([`crate::closed_loop::metrics::chatter`]), 2-100 Hz
/// on logarithmic axes, each run's peak marked and named with its RMS in the legend: the panel
/// [`comparison_figure`] ends with.
pub fn chatter_panel(a: Option<&Chatter>, b: Option<&Chatter>, name_a: &str, name_b: &str) -> Panel {
    let mut traces = Vec::new();
    let mut marks = Vec::new();
    for (c, name, colour) in [(a, name_a, 0), (b, name_b, 1)] {
        let Some(c) = c else { continue };
        let keep: Vec<usize> = (0..c.freq_hz.len()).filter(|&k| (2.0..=100.0).contains(&c.freq_hz[k])).collect();
        let pick = |v: &[f64]| keep.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let legend = format!("{name}: peak {:.1} Hz, RMS {:.3} u", c.peak_hz, c.rms_u);
        traces.push(coloured(&legend, &pick(&c.freq_hz), &pick(&c.psd), colour));
        marks.push(Mark { x: c.peak_hz, label: String::new() });
    }
    Panel {
        title: "command chatter spectrum".into(),
        x: Axis { label: "frequency (Hz)".into(), scale: Scale::Log10 },
        y: Axis { label: "density (u²/Hz)".into(), scale: Scale::Log10 },
        traces,
        marks,
    }
}

/// Two runs on shared axes: hub angles (A's reference too), their difference `diff` at times
/// `diff_t`, both commands, and, where `chatter` holds a spectrum, the commands' chatter spectra.
/// `name_a`, `name_b` are short (a file's stem).
pub fn comparison_figure(
    a: &RunLog,
    b: &RunLog,
    names: (&str, &str),
    diff: (&[f64], &[f64]),
    chatter: (Option<&Chatter>, Option<&Chatter>),
) -> Figure {
    let ((name_a, name_b), (diff_t, diff)) = (names, diff);
    // One colour per run across every panel: A, B, the reference; the difference solid and heavier,
    // as legible as the traces above it.
    let (ca, cb, cref, cdiff) = (0, 1, 6, 4);
    Figure {
        panels: vec![
            time_panel(
                "hub angle",
                "angle (rad)",
                a.reference_rad
                    .as_deref()
                    .map(|r| coloured("reference", &a.time_s, r, cref))
                    .into_iter()
                    .chain([
                        coloured(name_a, &a.time_s, &a.hub_angle_rad, ca),
                        coloured(name_b, &b.time_s, &b.hub_angle_rad, cb),
                    ])
                    .collect(),
            ),
            time_panel(
                "difference",
                &format!("{name_a} − {name_b} (rad)"),
                vec![Trace { emphasis: true, ..coloured("", diff_t, diff, cdiff) }],
            ),
            time_panel(
                "command",
                "command (u)",
                vec![coloured(name_a, &a.time_s, &a.command_u, ca), coloured(name_b, &b.time_s, &b.command_u, cb)],
            ),
        ]
        .into_iter()
        .chain(
            (chatter.0.is_some() || chatter.1.is_some()).then(|| chatter_panel(chatter.0, chatter.1, name_a, name_b)),
        )
        .collect(),
        columns: 1,
        width: Width::Double,
    }
}

/// Loops' Bode plots ([`crate::closed_loop::loop_response`]), each named (a scenario's stem): `|L|`
/// with the unit gain, and the phase of `L` (unwrapped from the lowest frequency) with -180
/// degrees; each loop's oscillation crossover ([`LoopResponse::oscillation`]) and `marks` (a logged
/// chatter frequency) drawn across both. One column wide.
pub fn bode_figure(loops: &[(&str, &LoopResponse)], marks: &[Mark]) -> Figure {
    let mut gains = Vec::new();
    let mut phases = Vec::new();
    let mut all_marks: Vec<Mark> = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, (name, r)) in loops.iter().enumerate() {
        let f: Vec<f64> = r.points.iter().map(|p| p.freq_hz).collect();
        let gain: Vec<f64> = r.points.iter().map(|p| p.open_loop.norm()).collect();
        let phase = r.unwrapped_phase_deg();
        lo = lo.min(f.first().copied().unwrap_or(lo));
        hi = hi.max(f.last().copied().unwrap_or(hi));
        gains.push(Trace { emphasis: true, ..coloured(name, &f, &gain, i) });
        phases.push(Trace { emphasis: true, ..coloured(name, &f, &phase, i) });
        if let Some(c) = r.oscillation() {
            all_marks.push(Mark { x: c.freq_hz, label: format!("{:.1} Hz", c.freq_hz) });
        }
    }
    all_marks.extend(marks.iter().cloned());
    let ends = [lo, hi];
    let level = |name: &str, v: f64| coloured(name, &ends, &[v, v], 6);
    gains.push(level("|L| = 1", 1.0));
    phases.push(level("−180°", -180.0));
    let panel = |title: &str, y: Axis, traces: Vec<Trace>| Panel {
        title: title.into(),
        x: Axis { label: "frequency (Hz)".into(), scale: Scale::Log10 },
        y,
        traces,
        marks: all_marks.clone(),
    };
    Figure {
        panels: vec![
            panel("loop gain", Axis { label: "|L|".into(), scale: Scale::Log10 }, gains),
            panel("loop phase", Axis::linear("phase of L (deg)"), phases),
        ],
        columns: 1,
        width: Width::Single,
    }
}

/// A sweep table (or a column of one) refused: the caller knows its file.
fn table_error(reason: impl Into<String>) -> IoError {
    IoError::content("the table", None, reason)
}
