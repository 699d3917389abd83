//! The one error for a parameter out of range, and the checks that give it, shared by every layer
//! (the chain's settings, the actuator, the controller section, the scenario file): the key named as
//! its section knows it, the reason with the value.

/// A parameter out of range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{key}`: {reason}")]
pub struct OutOfRange {
    /// The key, dotted below the section that checked it (e.g. `drive.gamma_per_s`).
    pub key: String,
    /// Why, with the value (e.g. `-1 must be finite and > 0`).
    pub reason: String,
}

impl OutOfRange {
    /// An error for `key`.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { key: key.into(), reason: reason.into() }
    }

    /// The same error with the key placed below `section` (`drive.x` below `actuator` is
    /// `actuator.drive.x`).
    pub fn below(mut self, section: &str) -> Self {
        self.key = if self.key.is_empty() { section.to_string() } else { format!("{section}.{}", self.key) };
        self
    }
}

/// `v` finite and `> 0`.
pub fn positive(key: &str, v: f64) -> Result<(), OutOfRange> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(OutOfRange::new(key, format!("{v} must be finite and > 0")))
    }
}

/// `v` finite and `>= 0`.
pub fn nonneg(key: &str, v: f64) -> Result<(), OutOfRange> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(OutOfRange::new(key, format!("{v} must be finite and >= 0")))
    }
}

/// `v` finite.
pub fn finite(key: &str, v: f64) -> Result<(), OutOfRange> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(OutOfRange::new(key, format!("{v} must be finite")))
    }
}

/// `v <= hi` (after a [`positive`] or [`nonneg`] check), `unit` for the message.
pub fn at_most(key: &str, v: f64, hi: f64, unit: &str) -> Result<(), OutOfRange> {
    if v > hi {
        return Err(OutOfRange::new(key, format!("{v} {unit} is above the largest accepted value, {hi} {unit}")));
    }
    Ok(())
}

/// `v >= lo` (after a [`positive`] check), `unit` for the message.
pub fn at_least(key: &str, v: f64, lo: f64, unit: &str) -> Result<(), OutOfRange> {
    if v < lo {
        return Err(OutOfRange::new(key, format!("{v} {unit} is below the smallest accepted value, {lo} {unit}")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_placed_below_its_section_reads_as_the_file_has_it() {
        let e = positive("drive.gamma_per_s", -1.0).unwrap_err().below("actuator");
        assert_eq!(e.key, "actuator.drive.gamma_per_s");
        assert_eq!(e.to_string(), "`actuator.drive.gamma_per_s`: -1 must be finite and > 0");
        assert_eq!(OutOfRange::new("", "no law").below("controller").key, "controller");
    }
}
