//! A figure drawn as SVG, sized for a journal: one column (8.5 cm) or two (17 cm) wide, lengths in
//! points so that text is its size in print (tick labels 7 pt, axis labels and legends 7.5 pt),
//! the legend above each panel's data, never on it. Colours are the Okabe-Ito palette (safe for
//! the common colour-vision deficiencies) and every trace also has a line style of its own, so a
//! figure reads in grey too. Long traces are thinned to what the width can show (the extremes of
//! every quarter point kept), which keeps a 10-s run's figure small.

use std::fmt::Write as _;

use super::ticks::{ticks, Scale, Ticks};
use super::{Figure, Panel, Ranges, Style, Width};

/// Okabe and Ito's colour-blind-safe palette without its yellow (too light on white).
const PALETTE: [&str; 7] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"];
/// Line styles, cycled with the colours: solid, dashed, dotted, dash-dot.
const DASHES: [&str; 4] = ["", "3.2 1.6", "0.9 1.3", "4 1.4 0.9 1.4"];

const TICK_PT: f64 = 7.0;
const LABEL_PT: f64 = 7.5;
const LEFT: f64 = 40.0;
const RIGHT: f64 = 8.0;
const BOTTOM: f64 = 25.0;
const TITLE_H: f64 = 10.0;
const LEGEND_ROW: f64 = 9.0;
const PLOT_H: f64 = 74.0;

/// What drawing a figure produced besides the SVG: each panel's data ranges and every tick label.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drawn {
    /// Each panel's data extent.
    pub ranges: Vec<Ranges>,
    /// Every tick label, as drawn.
    pub tick_labels: Vec<String>,
    /// Each panel's tick labels, `[x, y]`.
    pub axis_ticks: Vec<[Vec<String>; 2]>,
}

/// A text's width in points (DejaVu Sans averages about 0.6 em a character).
fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * 0.6 * size
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn padded(lo: f64, hi: f64, scale: Scale) -> (f64, f64) {
    match scale {
        Scale::Log10 | Scale::Log2 => {
            let (lo, hi) = if hi > lo { (lo, hi) } else { (lo / 2.0, hi * 2.0) };
            let pad = (hi / lo).powf(0.04);
            (lo / pad, hi * pad)
        }
        Scale::Linear | Scale::Count => {
            let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
            (lo - 0.04 * span, hi + 0.04 * span)
        }
    }
}

/// Maps data to the panel's points.
struct Map {
    scale: Scale,
    lo: f64,
    hi: f64,
    from: f64,
    to: f64,
}

impl Map {
    fn of(&self, v: f64) -> f64 {
        let f = match self.scale {
            Scale::Linear | Scale::Count => (v - self.lo) / (self.hi - self.lo),
            Scale::Log10 | Scale::Log2 => (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln()),
        };
        self.from + f * (self.to - self.from)
    }
}

/// The legend's rows: `(x offset, text)` per entry, packed into `width`.
fn legend_rows(panel: &Panel, width: f64) -> Vec<Vec<(usize, f64)>> {
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new()];
    let mut x = 0.0;
    for (i, t) in panel.traces.iter().enumerate() {
        if t.name.is_empty() {
            continue;
        }
        let w = 16.0 + text_width(&t.name, LABEL_PT) + 8.0;
        if x + w > width && x > 0.0 {
            rows.push(Vec::new());
            x = 0.0;
        }
        if let Some(row) = rows.last_mut() {
            row.push((i, x));
        }
        x += w;
    }
    rows.retain(|r| !r.is_empty());
    rows
}

/// The points of a trace thinned to what `width` points can show: per quarter point of x, the
/// first, the lowest, the highest and the last sample, in order.
fn thinned(xs: &[f64], ys: &[f64]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut bucket: Vec<(f64, f64)> = Vec::new();
    let mut key = f64::NAN;
    let flush = |bucket: &mut Vec<(f64, f64)>, out: &mut Vec<(f64, f64)>| {
        if bucket.len() <= 4 {
            out.append(bucket);
            return;
        }
        let lo = bucket.iter().enumerate().min_by(|a, b| a.1 .1.total_cmp(&b.1 .1)).map_or(0, |m| m.0);
        let hi = bucket.iter().enumerate().max_by(|a, b| a.1 .1.total_cmp(&b.1 .1)).map_or(0, |m| m.0);
        let mut keep = vec![0, lo, hi, bucket.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|i| bucket[i]));
        bucket.clear();
    };
    for (&x, &y) in xs.iter().zip(ys) {
        let k = (x * 4.0).floor();
        if k != key {
            flush(&mut bucket, &mut out);
            key = k;
        }
        bucket.push((x, y));
    }
    flush(&mut bucket, &mut out);
    out
}

/// An axis's label with what its tick labels leave out: the offset they count from (`angle −
/// 0.5 (rad)`) and the power of ten they are in (`angle (×10⁻³ rad)`).
fn axis_label(label: &str, t: &Ticks) -> String {
    let (quantity, unit) = match label.rfind('(') {
        Some(i) => (label[..i].trim_end(), Some(label[i + 1..].trim_end_matches(')'))),
        None => (label, None),
    };
    let quantity =
        if t.offset == 0.0 { quantity.to_string() } else { format!("{quantity} − {}", super::ticks::offset_text(t)) };
    let power = (t.exponent != 0).then(|| format!("×{}", super::ticks::power_of_ten(t.exponent)));
    match (power, unit) {
        (None, None) => quantity,
        (None, Some(u)) => format!("{quantity} ({u})"),
        (Some(p), None) => format!("{quantity} ({p})"),
        (Some(p), Some(u)) => format!("{quantity} ({p} {u})"),
    }
}

/// One panel at `(x0, y0)`, `w` wide; returns its height.
/// Where a panel is drawn: its box on the page, its frame, the maps from data to page and the ticks.
struct Frame {
    x0: f64,
    y0: f64,
    px0: f64,
    px1: f64,
    py0: f64,
    py1: f64,
    mx: Map,
    my: Map,
    xt: Ticks,
    yt: Ticks,
}

fn panel_svg(out: &mut String, p: &Panel, id: usize, (x0, y0, w): (f64, f64, f64), drawn: &mut Drawn) -> f64 {
    let r = p.ranges();
    drawn.ranges.push(r);
    let (px0, px1) = (x0 + LEFT, x0 + w - RIGHT);
    let rows = legend_rows(p, px1 - px0);
    let top = y0 + TITLE_H + rows.len() as f64 * LEGEND_ROW + 2.0;
    let (py0, py1) = (top, top + PLOT_H);
    let (xl, xh) = padded(r.0 .0, r.0 .1, p.x.scale);
    let (yl, yh) = padded(r.1 .0, r.1 .1, p.y.scale);
    let f = Frame {
        x0,
        y0,
        px0,
        px1,
        py0,
        py1,
        mx: Map { scale: p.x.scale, lo: xl, hi: xh, from: px0, to: px1 },
        my: Map { scale: p.y.scale, lo: yl, hi: yh, from: py1, to: py0 },
        xt: ticks(p.x.scale, xl, xh, 6),
        yt: ticks(p.y.scale, yl, yh, 4),
    };
    let _ = writeln!(
        out,
        r##"<text x="{:.2}" y="{:.2}" font-size="{LABEL_PT}" font-weight="bold">{}</text>"##,
        x0 + 2.0,
        y0 + 7.5,
        esc(&p.title)
    );
    axes_svg(out, p, &f, drawn);
    data_svg(out, p, id, &f);
    legend_svg(out, p, &rows, &f);
    py1 + BOTTOM - y0
}

/// Grid, frame, ticks and their labels, and the axis labels.
fn axes_svg(out: &mut String, p: &Panel, f: &Frame, drawn: &mut Drawn) {
    let Frame { x0, y0, px0, px1, py0, py1, ref mx, ref my, ref xt, ref yt } = *f;
    // Grid, frame, ticks.
    let _ = write!(out, r##"<g stroke="#e3e3e3" stroke-width="0.4">"##);
    for (v, _) in &xt.marks {
        let x = mx.of(*v);
        let _ = write!(out, r##"<line x1="{x:.2}" y1="{py0:.2}" x2="{x:.2}" y2="{py1:.2}"/>"##);
    }
    for (v, _) in &yt.marks {
        let y = my.of(*v);
        let _ = write!(out, r##"<line x1="{px0:.2}" y1="{y:.2}" x2="{px1:.2}" y2="{y:.2}"/>"##);
    }
    let _ = writeln!(out, "</g>");
    let _ = writeln!(
        out,
        r##"<rect x="{px0:.2}" y="{py0:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="#000" stroke-width="0.6"/>"##,
        px1 - px0,
        py1 - py0
    );
    let _ = write!(out, r##"<g font-size="{TICK_PT}" fill="#000">"##);
    for (v, l) in &xt.marks {
        let x = mx.of(*v);
        let _ = write!(
            out,
            r##"<line x1="{x:.2}" y1="{py1:.2}" x2="{x:.2}" y2="{:.2}" stroke="#000" stroke-width="0.6"/>"##,
            py1 + 2.5
        );
        let _ = write!(out, r##"<text x="{x:.2}" y="{:.2}" text-anchor="middle">{}</text>"##, py1 + 10.0, esc(l));
        drawn.tick_labels.push(l.clone());
    }
    for (v, l) in &yt.marks {
        let y = my.of(*v);
        let _ = write!(
            out,
            r##"<line x1="{:.2}" y1="{y:.2}" x2="{px0:.2}" y2="{y:.2}" stroke="#000" stroke-width="0.6"/>"##,
            px0 - 2.5
        );
        let _ = write!(out, r##"<text x="{:.2}" y="{:.2}" text-anchor="end">{}</text>"##, px0 - 4.0, y + 2.4, esc(l));
        drawn.tick_labels.push(l.clone());
    }
    drawn
        .axis_ticks
        .push([xt.marks.iter().map(|m| m.1.clone()).collect(), yt.marks.iter().map(|m| m.1.clone()).collect()]);
    let _ = writeln!(out, "</g>");
    let _ = writeln!(
        out,
        r##"<text x="{:.2}" y="{:.2}" font-size="{LABEL_PT}" text-anchor="middle">{}</text>"##,
        (px0 + px1) / 2.0,
        py1 + 20.0,
        esc(&axis_label(&p.x.label, xt))
    );
    // The y label is centred on the frame, or, when longer than the frame is tall, on the room
    // between the title and the x tick labels, and set smaller only when that is not enough.
    let y_label = axis_label(&p.y.label, yt);
    let long = text_width(&y_label, LABEL_PT);
    let (room_top, room_bottom) = (y0 + 10.0, py1 + 8.0);
    let (ly, size) = if long <= py1 - py0 {
        ((py0 + py1) / 2.0, LABEL_PT)
    } else {
        ((room_top + room_bottom) / 2.0, LABEL_PT.min(LABEL_PT * (room_bottom - room_top) / long).max(5.0))
    };
    let lx = x0 + 8.0;
    let _ = writeln!(
        out,
        r##"<text x="{lx:.2}" y="{ly:.2}" font-size="{size:.2}" text-anchor="middle" transform="rotate(-90 {lx:.2} {ly:.2})">{}</text>"##,
        esc(&y_label)
    );
}

/// The traces and the marks, clipped to the frame.
fn data_svg(out: &mut String, p: &Panel, id: usize, f: &Frame) {
    let Frame { px0, px1, py0, py1, ref mx, ref my, .. } = *f;
    // Data, clipped to the frame.
    let _ = writeln!(
        out,
        r##"<clipPath id="c{id}"><rect x="{px0:.2}" y="{py0:.2}" width="{:.2}" height="{:.2}"/></clipPath><g clip-path="url(#c{id})" fill="none">"##,
        px1 - px0,
        py1 - py0
    );
    let ok = |v: f64, s: Scale| v.is_finite() && (matches!(s, Scale::Linear | Scale::Count) || v > 0.0);
    for (i, t) in p.traces.iter().enumerate() {
        let k = t.colour.unwrap_or(i);
        let (colour, dash) = (PALETTE[k % PALETTE.len()], DASHES[k % DASHES.len()]);
        let pts: Vec<(f64, f64)> =
            t.x.iter()
                .zip(&t.y)
                .filter(|(x, y)| ok(**x, p.x.scale) && ok(**y, p.y.scale))
                .map(|(x, y)| (mx.of(*x), my.of(*y)))
                .collect();
        let (xs, ys): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        let pts = if t.style == Style::Line { thinned(&xs, &ys) } else { pts };
        if matches!(t.style, Style::Line | Style::LinePoints) && pts.len() > 1 {
            let mut d = String::with_capacity(pts.len() * 14);
            for (j, (x, y)) in pts.iter().enumerate() {
                let _ = write!(d, "{}{x:.2} {y:.2}", if j == 0 { "M" } else { "L" });
            }
            let dash_attr = if dash.is_empty() { String::new() } else { format!(r#" stroke-dasharray="{dash}""#) };
            let _ = writeln!(
                out,
                r##"<path d="{d}" stroke="{colour}" stroke-width="{}"{dash_attr} stroke-linejoin="round" opacity="{}"/>"##,
                if t.emphasis { 0.9 } else { 0.6 },
                if t.emphasis { 1.0 } else { 0.85 }
            );
        }
        if matches!(t.style, Style::Points | Style::LinePoints) {
            for (x, y) in &pts {
                let _ = write!(out, r##"<circle cx="{x:.2}" cy="{y:.2}" r="1.7" fill="{colour}" stroke="none"/>"##);
            }
            let _ = writeln!(out);
        }
    }
    for m in &p.marks {
        let x = mx.of(m.x);
        let _ = writeln!(
            out,
            r##"<line x1="{x:.2}" y1="{py0:.2}" x2="{x:.2}" y2="{py1:.2}" stroke="#000" stroke-width="0.8" stroke-dasharray="2 1.2"/>"##
        );
    }
    let _ = writeln!(out, "</g>");
    // Labels of marks close together go on rows below one another, so none overlaps another.
    let mut placed: Vec<(f64, f64, usize)> = Vec::new();
    for m in &p.marks {
        if m.label.is_empty() {
            continue;
        }
        let x = mx.of(m.x);
        let width = 0.6 * TICK_PT * m.label.chars().count() as f64 + 4.0;
        // A label runs to the right of its mark: two overlap when the left one reaches the other.
        let clear =
            |&(px, pw, pr): &(f64, f64, usize), r: usize| pr != r || if x >= px { x - px > pw } else { px - x > width };
        let row = (0..).find(|&r| placed.iter().all(|p| clear(p, r))).unwrap_or(0);
        placed.push((x, width, row));
        let _ = writeln!(
            out,
            r##"<text x="{:.2}" y="{:.2}" font-size="{TICK_PT}">{}</text>"##,
            x + 2.0,
            py0 + 8.0 + row as f64 * (TICK_PT + 2.0),
            esc(&m.label)
        );
    }
}

/// The legend, above the data: a sample of each trace's line or marker and its name.
fn legend_svg(out: &mut String, p: &Panel, rows: &[Vec<(usize, f64)>], f: &Frame) {
    let Frame { y0, px0, .. } = *f;
    for (row_i, row) in rows.iter().enumerate() {
        let y = y0 + TITLE_H + row_i as f64 * LEGEND_ROW + 5.5;
        for &(i, dx) in row {
            let t = &p.traces[i];
            let k = t.colour.unwrap_or(i);
            let (colour, dash) = (PALETTE[k % PALETTE.len()], DASHES[k % DASHES.len()]);
            let x = px0 + dx;
            if t.style == Style::Points {
                let _ = write!(out, r##"<circle cx="{:.2}" cy="{:.2}" r="1.7" fill="{colour}"/>"##, x + 6.0, y - 2.2);
            } else {
                let dash_attr = if dash.is_empty() { String::new() } else { format!(r#" stroke-dasharray="{dash}""#) };
                let _ = write!(
                    out,
                    r##"<line x1="{x:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{colour}" stroke-width="1"{dash_attr}/>"##,
                    y - 2.2,
                    x + 13.0,
                    y - 2.2
                );
            }
            let _ = writeln!(
                out,
                r##"<text x="{:.2}" y="{y:.2}" font-size="{LABEL_PT}">{}</text>"##,
                x + 16.0,
                esc(&t.name)
            );
        }
    }
}

/// The figure as SVG text.
pub fn svg(fig: &Figure) -> (String, Drawn) {
    let width = match fig.width {
        Width::Single => 241.0,
        Width::Double => 482.0,
    };
    let cols = fig.columns.max(1);
    let pw = width / cols as f64;
    let mut body = String::new();
    let mut drawn = Drawn::default();
    let (mut y, mut row_h) = (4.0, 0.0f64);
    for (i, p) in fig.panels.iter().enumerate() {
        let c = i % cols;
        if c == 0 && i > 0 {
            y += row_h;
            row_h = 0.0;
        }
        let h = panel_svg(&mut body, p, i, (c as f64 * pw, y, pw), &mut drawn);
        row_h = row_h.max(h);
    }
    let height = (y + row_h + 4.0).ceil();
    let cm = |pt: f64| pt / 72.0 * 2.54;
    let mut out = format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{:.2}cm" height="{:.2}cm" viewBox="0 0 {width} {height}" font-family="DejaVu Sans">
<rect width="100%" height="100%" fill="#ffffff"/>
"##,
        cm(width),
        cm(height)
    );
    out.push_str(&body);
    out.push_str("</svg>\n");
    (out, drawn)
}
