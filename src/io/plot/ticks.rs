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

/// An axis's ticks: positions and labels, a power of ten the labels are in (`10^k`) and an offset
/// they are counted from.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// `(value, label)`.
    pub marks: Vec<(f64, String)>,
    /// The labels are values, less [`Ticks::offset`], divided by `10^exponent` (0: as they are).
    pub exponent: i32,
    /// Subtracted from the values before they are labelled (0: none).
    pub offset: f64,
}

/// The round steps, 1, 2 or 5 times a power of ten, in order: the step `k` places above 1.
fn ladder(k: i32) -> f64 {
    let (decade, rung) = (k.div_euclid(3), k.rem_euclid(3));
    [1.0, 2.0, 5.0][rung as usize] * 10f64.powi(decade)
}

/// The ladder's place of the round step nearest above `span / target`.
fn nice_rung(span: f64, target: usize) -> i32 {
    let raw = span / target.max(1) as f64;
    let decade = raw.log10().floor() as i32;
    let f = raw / 10f64.powi(decade);
    let rung = if f <= 1.0 {
        0
    } else if f <= 2.0 {
        1
    } else if f <= 5.0 {
        2
    } else {
        3
    };
    decade * 3 + rung
}

/// How many multiples of `step` lie in `[lo, hi]`.
fn count(lo: f64, hi: f64, step: f64) -> i64 {
    (hi / step).floor() as i64 - (lo / step).ceil() as i64 + 1
}

/// The most labels may take, in characters (the minus sign and the point included).
pub const MAX_LABEL_CHARS: usize = 8;

/// The fewest and the most ticks a linear axis gets.
pub const TICKS_PER_AXIS: std::ops::RangeInclusive<usize> = 3..=8;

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

/// The labels of `marks` as `(v - offset) / 10^exponent` with the decimals `step` needs, no `-0`.
fn labels(values: &[f64], step: f64, offset: f64, exponent: i32) -> Vec<String> {
    let scale = 10f64.powi(exponent);
    let decimals = ((-(step / scale).log10()).ceil().max(0.0)) as usize;
    values
        .iter()
        .map(|v| {
            let mut text = format!("{:.*}", decimals, (v - offset) / scale);
            if text.starts_with('-') && text.trim_start_matches(['-', '0', '.']).is_empty() {
                text.remove(0); // no "-0"
            }
            text.replace('-', "\u{2212}")
        })
        .collect()
}

/// The power of ten, a multiple of 3, labels of values up to `biggest` share when they would need
/// more than 4 digits before or after the point; 0 otherwise.
fn shared_exponent(biggest: f64) -> i32 {
    if biggest >= 1e4 || (biggest > 0.0 && biggest < 1e-2) {
        (biggest.log10().floor() as i32).div_euclid(3) * 3
    } else {
        0
    }
}

/// Linear ticks over `[lo, hi]`, about `target` of them and always 3 to 8 inside the range (an
/// empty or reversed range is widened about its value first): round steps, labels at most
/// [`MAX_LABEL_CHARS`] long, with a common power of ten when the values are large or small, and,
/// when the range is narrow beside its values (`1000.001` to `1000.002`), an offset subtracted.
pub fn linear(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        let d = lo.abs().max(1.0) * 0.04;
        (lo - d, hi + d)
    };
    let span = hi - lo;
    // The step nearest `target` ticks, moved along the ladder into 3..=8 ticks: going down from
    // too few, the first step with 3 has at most 8 (the ladder's steps are at most 2.5 apart); going
    // up from too many, the first with at most 8 has at least 3.
    let mut k = nice_rung(span, target);
    while count(lo, hi, ladder(k)) < *TICKS_PER_AXIS.start() as i64 {
        k -= 1;
    }
    while count(lo, hi, ladder(k)) > *TICKS_PER_AXIS.end() as i64 {
        k += 1;
    }
    let step = ladder(k);
    let values: Vec<f64> = ((lo / step).ceil() as i64..=(hi / step).floor() as i64).map(|i| i as f64 * step).collect();
    let fits = |l: &[String]| l.iter().all(|t| t.chars().count() <= MAX_LABEL_CHARS);
    let exponent = shared_exponent(lo.abs().max(hi.abs()));
    let plain = labels(&values, step, 0.0, exponent);
    if fits(&plain) {
        let marks = values.into_iter().zip(plain).collect();
        return Ticks { marks, exponent, offset: 0.0 };
    }
    // Narrow beside its values: a round offset at the range's own scale, below the range, so the
    // labels count up from it.
    let unit = 10f64.powf(span.log10().ceil());
    let offset = (lo / unit).floor() * unit;
    let exponent = shared_exponent((hi - offset).abs().max((lo - offset).abs()));
    let text = labels(&values, step, offset, exponent);
    let marks = values.into_iter().zip(text).collect();
    Ticks { marks, exponent, offset }
}

/// An offset as an axis label says it: with the decimals its scale needs, no float noise.
pub fn offset_text(t: &Ticks) -> String {
    let decimals =
        t.marks.windows(2).next().map_or(0, |w| ((-(w[1].0 - w[0].0).log10()).ceil() + 1.0).max(0.0) as usize);
    let text = format!("{:.*}", decimals, t.offset);
    let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text };
    text.replace('-', "\u{2212}")
}

/// Ticks on a log axis over `[lo, hi]` (both > 0): decades, all in one form, plain (`0.01`, `100`)
/// when every decade drawn reads so, else all as powers (`10⁻³`). Where fewer than 3 decades fall
/// inside (a range of less than about two decades), the 1-2-5 values between them are labelled
/// too, and where even those are fewer than 3 (less than about half a decade), the linear ticks
/// of the range.
pub fn log10(lo: f64, hi: f64) -> Ticks {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let inside = |v: f64| (lo * 0.999..=hi * 1.001).contains(&v);
    // Every decade inside, thinned to at most the most ticks an axis takes.
    let all: Vec<i32> = (a..=b).filter(|k| inside(10f64.powi(*k))).collect();
    let every = all.len().div_ceil(*TICKS_PER_AXIS.end()).max(1);
    let decades: Vec<i32> = all.into_iter().step_by(every).collect();
    if decades.len() >= *TICKS_PER_AXIS.start() {
        let plain = decades.iter().all(|k| (-2..=3).contains(k));
        let marks = decades
            .into_iter()
            .map(|k| (10f64.powi(k), if plain { power_of_ten(k) } else { format!("10{}", superscript(k)) }))
            .collect();
        return Ticks { marks, exponent: 0, offset: 0.0 };
    }
    let values: Vec<f64> = (a * 3..=b * 3 + 2).map(ladder).filter(|v| inside(*v)).collect();
    if (TICKS_PER_AXIS).contains(&values.len()) {
        let exponent = shared_exponent(hi);
        // Each label with the decimals its own value needs (0.2 beside 5), one power of ten.
        let marks = values.iter().map(|&v| (v, labels(&[v], v, 0.0, exponent).remove(0))).collect();
        return Ticks { marks, exponent, offset: 0.0 };
    }
    linear(lo, hi, 5)
}

/// Powers of two over `[lo, hi]` (element counts).
pub fn log2(lo: f64, hi: f64) -> Ticks {
    let (a, b) = (lo.log2().floor() as i32, hi.log2().ceil() as i32);
    let marks = (a.max(0)..=b)
        .map(|k| 2f64.powi(k))
        .filter(|v| *v >= lo * 0.999 && *v <= hi * 1.001)
        .map(|v| (v, format!("{v:.0}")))
        .collect();
    Ticks { marks, exponent: 0, offset: 0.0 }
}

/// The ticks of an axis.
pub fn ticks(scale: Scale, lo: f64, hi: f64, target: usize) -> Ticks {
    match scale {
        Scale::Linear => linear(lo, hi, target),
        Scale::Count => {
            let mut t = linear(lo, hi, target);
            if hi - lo < target as f64 {
                let marks = (lo.ceil() as i64..=hi.floor() as i64).map(|k| (k as f64, k.to_string())).collect();
                t = Ticks { marks, exponent: 0, offset: 0.0 };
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

    /// The axis's promise: 3 to 8 ticks inside the range, labels at most 8 characters and all
    /// different, and each label the value it stands at (less the offset, in the power of ten).
    fn check(t: &Ticks, lo: f64, hi: f64) -> Result<(), String> {
        let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - lo.abs().max(1.0) * 0.04, hi + hi.abs().max(1.0) * 0.04) };
        let n = t.marks.len();
        if !TICKS_PER_AXIS.contains(&n) {
            return Err(format!("{n} ticks over [{lo:e}, {hi:e}]: {t:?}"));
        }
        let mut seen = std::collections::BTreeSet::new();
        for (v, l) in &t.marks {
            if !(*v >= lo - 1e-9 * (hi - lo) && *v <= hi + 1e-9 * (hi - lo)) {
                return Err(format!("tick {v:e} outside [{lo:e}, {hi:e}]"));
            }
            if l.chars().count() > MAX_LABEL_CHARS {
                return Err(format!("label {l:?} over [{lo:e}, {hi:e}]"));
            }
            if !seen.insert(l.clone()) {
                return Err(format!("label {l:?} twice over [{lo:e}, {hi:e}]: {t:?}"));
            }
            let read: f64 = l.replace('\u{2212}', "-").parse().map_err(|_| format!("label {l:?} not a number"))?;
            let meant = (v - t.offset) / 10f64.powi(t.exponent);
            let step = (t.marks[1].0 - t.marks[0].0) / 10f64.powi(t.exponent);
            if (read - meant).abs() > 0.01 * step {
                return Err(format!("label {l:?} at {v:e} reads {read}, not {meant}"));
            }
        }
        Ok(())
    }

    #[test]
    fn the_spans_that_gave_one_tick_get_three_to_eight() {
        // The comparison's difference panel (the two-inertia run against its log), then tiny, huge, negative, straddling
        // zero, constant and narrow-beside-their-values ranges.
        for (lo, hi) in [
            (-0.0046, 0.0052),
            (-0.0021, 0.0019),
            (0.0, 1e-4),
            (-1e-12, 3e-12),
            (2e9, 7.5e9),
            (-350.0, -12.0),
            (-0.8, 0.8),
            (0.5, 0.5),
            (0.0, 0.0),
            (-7.0, -7.0),
            (1000.001, 1000.002),
            (-0.50001, -0.5),
            (0.999, 1.001),
        ] {
            check(&linear(lo, hi, 4), lo, hi).unwrap();
            check(&linear(lo, hi, 6), lo, hi).unwrap();
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]
        #[test]
        fn every_linear_axis_gets_three_to_eight_short_distinct_ticks(
            centre_exp in -15.0f64..15.0,
            sign in proptest::prop_oneof![proptest::strategy::Just(-1.0f64), proptest::strategy::Just(1.0f64), proptest::strategy::Just(0.0f64)],
            mantissa in 1.0f64..10.0,
            rel_exp in -9.0f64..2.0,
            target in 3usize..8,
        ) {
            let centre = sign * mantissa * 10f64.powf(centre_exp);
            let half = 10f64.powf(centre_exp + rel_exp) * 0.5;
            let (lo, hi) = (centre - half, centre + half);
            proptest::prop_assume!(lo.is_finite() && hi.is_finite() && hi > lo);
            check(&linear(lo, hi, target), lo, hi).map_err(proptest::test_runner::TestCaseError::fail)?;
        }

        #[test]
        fn a_log_axis_under_a_decade_gets_three_to_eight_ticks(
            lo_exp in -12.0f64..12.0,
            decades in 0.05f64..1.0,
        ) {
            let (lo, hi) = (10f64.powf(lo_exp), 10f64.powf(lo_exp + decades));
            let t = log10(lo, hi);
            proptest::prop_assert!(TICKS_PER_AXIS.contains(&t.marks.len()), "{} ticks over [{lo:e}, {hi:e}]: {t:?}", t.marks.len());
            let labels: std::collections::BTreeSet<&String> = t.marks.iter().map(|m| &m.1).collect();
            proptest::prop_assert_eq!(labels.len(), t.marks.len());
            for (v, l) in &t.marks {
                proptest::prop_assert!(*v >= lo * 0.999 && *v <= hi * 1.001 && l.chars().count() <= MAX_LABEL_CHARS, "{l:?} at {v:e}");
            }
        }
    }
}
