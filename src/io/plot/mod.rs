//! Figures: the paper's plots of a run, metrics and frequency error against N from a sweep table, a
//! Monte Carlo histogram, and two runs side by side, as SVG, PNG or PDF (by the file's extension).
//!
//! Every figure is first built as data ([`Figure`]: panels of named traces with their axes'
//! quantities, units and scales; [`figures`]); [`render`] draws it as SVG sized for a journal,
//! [`ticks`] chooses ticks for people, [`export`] turns the SVG into PNG or PDF. The axis ranges and
//! tick labels used are returned, so tests check the data rather than pixels.

use std::path::Path;

use super::error::{IoError, Result};

use super::staged::{write_atomically, Existing};

pub mod export;
pub mod figures;
pub mod render;
pub mod ticks;

pub use figures::{bode_figure, comparison_figure, histogram_figure, run_figure, sweep_figure};
pub use render::Drawn;
pub use ticks::Scale;

/// How a trace is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A line.
    Line,
    /// Markers at the points.
    Points,
    /// A line with markers at the points (a sweep's few values).
    LinePoints,
}

/// One named curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Legend (short: the quantity's role, `measured`, `true`, a run's name).
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Colour and line style, as an index into the palette; `None`: the trace's place in its panel.
    pub colour: Option<usize>,
    /// How it is drawn.
    pub style: Style,
    /// Drawn a little heavier (the signal of interest over a noisy one).
    pub emphasis: bool,
}

/// An axis: its quantity with its unit, and its scale.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// `quantity (unit)`, e.g. `tip acceleration (m/s²)`.
    pub label: String,
    /// Linear or logarithmic.
    pub scale: Scale,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: &str) -> Self {
        Self { label: label.into(), scale: Scale::Linear }
    }
}

/// A vertical line marking a value (the logged one on a histogram).
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    /// Where.
    pub x: f64,
    /// Its label.
    pub label: String,
}

/// One panel: traces sharing axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// A short title.
    pub title: String,
    /// The abscissa.
    pub x: Axis,
    /// The ordinate.
    pub y: Axis,
    /// The curves.
    pub traces: Vec<Trace>,
    /// Values marked across the panel.
    pub marks: Vec<Mark>,
}

/// Axis ranges a panel was drawn with: `((x_min, x_max), (y_min, y_max))`.
pub type Ranges = ((f64, f64), (f64, f64));

impl Panel {
    /// The data's extent over all traces and marks (finite points only; positive only on log axes).
    pub fn ranges(&self) -> Ranges {
        let ok = |v: f64, s: Scale| v.is_finite() && (matches!(s, Scale::Linear | Scale::Count) || v > 0.0);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for t in &self.traces {
            for (&x, &y) in t.x.iter().zip(&t.y) {
                if ok(x, self.x.scale) && ok(y, self.y.scale) {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        for m in &self.marks {
            x0 = x0.min(m.x);
            x1 = x1.max(m.x);
        }
        ((x0, x1), (y0, y1))
    }
}

/// A figure's width on the page.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    /// One column, 8.5 cm.
    Single,
    /// Two columns, 17 cm.
    Double,
}

/// A figure: panels in rows of `columns`.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Its width on the page.
    pub width: Width,
}

/// The formats a figure is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Vectors, text as text.
    Svg,
    /// 300 dpi.
    Png,
    /// Vectors, text embedded.
    Pdf,
}

impl Format {
    /// The format a file name asks for.
    pub fn of(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            Some("pdf") => Ok(Format::Pdf),
            _ => {
                let expected = "a figure is written as .svg, .png or .pdf; name the file so";
                Err(IoError::Name { path: path.to_path_buf(), expected })
            }
        }
    }
}

/// Draws `fig` into `path` in the format its extension names (through a temporary file).
pub fn write(fig: &Figure, path: &Path, existing: Existing) -> Result<Drawn> {
    let format = Format::of(path)?;
    if fig.panels.is_empty() {
        return Err(IoError::content(path.display().to_string(), None, "nothing to plot"));
    }
    for p in &fig.panels {
        let r = p.ranges();
        if !(r.0 .0.is_finite() && r.1 .0.is_finite()) {
            let reason = format!("panel {:?} has no finite data to plot", p.title);
            return Err(IoError::content(path.display().to_string(), None, reason));
        }
    }
    let (svg, drawn) = render::svg(fig);
    let bytes = match format {
        Format::Svg => svg.into_bytes(),
        Format::Png => export::png(&svg)?,
        Format::Pdf => export::pdf(&svg)?,
    };
    write_atomically(path, &bytes, existing)?;
    Ok(drawn)
}
