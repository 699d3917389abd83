//! Ticks for people: round steps (1, 2 or 5 times a power of ten), labels without float noise, a
//! common power of ten taken into the axis label when the numbers would be long, decades on log
//! axes (`0.01`, `1`, `100`, or `10⁻⁶` beyond), whole element counts on log-2 axes.

/// How an axis maps its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Logarithmic, ticks at decades.
    Log10,
    /// Logarithmic, ticks at powers of two (element counts).
    Log2,
    /// Linear, whole-number ticks (counts).
    Count,
}

/// An axis's ticks: positions and labels, and a power of ten the labels are in (`10^k`).
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// `(value, label)`.
    pub marks: Vec<(f64, String)>,
    /// The labels are values divided by `10^exponent` (0: as they are).
    pub exponent: i32,
}

fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Superscript digits and minus for `10^k` labels.
fn superscript(k: i32) -> String {
    k.to_string()
        .chars()
        .map(|c| match c {
            '-' => '\u{207B}',
            '0' => '\u{2070}',
            '1' => '\u{00B9}',
            '2' => '\u{00B2}',
            '3' => '\u{00B3}',
            d => char::from_u32(0x2070 + d.to_digit(10).unwrap_or(0)).unwrap_or(d),
        })
        .collect()
}

/// `10^k` as a person writes it: plain from 0.01 to 1000, `10⁻⁶` beyond.
pub fn power_of_ten(k: i32) -> String {
    if (-2..=3).contains(&k) {
        let v = 10f64.powi(k);
        if k < 0 {
            format!("{v:.*}", (-k) as usize)
        } else {
            format!("{v:.0}")
        }
    } else {
        format!("10{}", superscript(k))
    }
}

/// Linear ticks over `[lo, hi]`, about `target` of them.
pub fn linear(lo: f64, hi: f64, target: usize) -> Ticks {
    let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    let step = nice_step(span, target);
    let biggest = lo.abs().max(hi.abs());
    // A common power of ten when labels would need more than 4 digits before or after the point.
    let exponent = if biggest >= 1e4 || (biggest > 0.0 && biggest < 1e-2) {
        (biggest.log10().floor() as i32).div_euclid(3) * 3
    } else {
        0
    };
    let scale = 10f64.powi(exponent);
    let decimals = ((-(step / scale).log10()).ceil().max(0.0)) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let marks = (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            let mut text = format!("{:.*}", decimals, v / scale);
            if text.starts_with('-') && text.trim_start_matches(['-', '0', '.']).is_empty() {
                text.remove(0); // no "-0"
            }
            (v, text.replace('-', "\u{2212}"))
        })
        .collect();
    Ticks { marks, exponent }
}

/// Decade ticks over `[lo, hi]` (both > 0), all in one form: plain (`0.01`, `100`) when every
/// decade drawn reads so, else all as powers (`10⁻³`).
pub fn log10(lo: f64, hi: f64) -> Ticks {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let every = ((b - a) / 6 + 1).max(1);
    let decades: Vec<i32> = (a..=b)
        .filter(|k| (k - a) % every == 0)
        .filter(|k| (lo * 0.999..=hi * 1.001).contains(&10f64.powi(*k)))
        .collect();
    let plain = decades.iter().all(|k| (-2..=3).contains(k));
    let marks = decades
        .into_iter()
        .map(|k| (10f64.powi(k), if plain { power_of_ten(k) } else { format!("10{}", superscript(k)) }))
        .collect();
    Ticks { marks, exponent: 0 }
}

/// Powers of two over `[lo, hi]` (element counts).
pub fn log2(lo: f64, hi: f64) -> Ticks {
    let (a, b) = (lo.log2().floor() as i32, hi.log2().ceil() as i32);
    let marks = (a.max(0)..=b)
        .map(|k| 2f64.powi(k))
        .filter(|v| *v >= lo * 0.999 && *v <= hi * 1.001)
        .map(|v| (v, format!("{v:.0}")))
        .collect();
    Ticks { marks, exponent: 0 }
}

/// The ticks of an axis.
pub fn ticks(scale: Scale, lo: f64, hi: f64, target: usize) -> Ticks {
    match scale {
        Scale::Linear => linear(lo, hi, target),
        Scale::Count => {
            let mut t = linear(lo, hi, target);
            if hi - lo < target as f64 {
                let marks = (lo.ceil() as i64..=hi.floor() as i64).map(|k| (k as f64, k.to_string())).collect();
                t = Ticks { marks, exponent: 0 };
            }
            t
        }
        Scale::Log10 => log10(lo, hi),
        Scale::Log2 => log2(lo, hi),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_have_no_float_noise_and_stay_short() {
        let t = linear(0.0, 1e-4, 5);
        assert_eq!(t.exponent, -6);
        assert!(t.marks.iter().all(|(_, l)| l.chars().count() <= 8), "{t:?}");
        assert_eq!(t.marks[1].1, "20");
        let t = linear(-0.8, 0.8, 5);
        assert_eq!(t.marks.iter().map(|m| m.1.as_str()).collect::<Vec<_>>(), ["\u{2212}0.5", "0.0", "0.5"]);
        assert_eq!(power_of_ten(-6), "10\u{207B}\u{2076}");
        assert_eq!(power_of_ten(-2), "0.01");
        assert_eq!(log2(1.0, 32.0).marks.len(), 6);
        assert_eq!(
            log10(0.05, 600.0).marks.iter().map(|m| m.1.as_str()).collect::<Vec<_>>(),
            ["0.1", "1", "10", "100"]
        );
        // One form on an axis: not `0.1, 0.01, 10⁻³`.
        let got: Vec<String> = log10(4e-4, 0.3).marks.into_iter().map(|m| m.1).collect();
        assert_eq!(got, ["10\u{207B}\u{00B3}", "10\u{207B}\u{00B2}", "10\u{207B}\u{00B9}"]);
    }
}
