//! The hub angle from a hardware quadrature counter.

/// A free-running hardware quadrature counter of `BITS` bits (a timer in encoder mode, an eQEP, a
/// kernel counter device): it wraps around, the [`Encoder`] unwraps it.
pub trait QuadratureCounter {
    /// What can go wrong reading it.
    type Error: core::fmt::Debug;
    /// Width of the counter in bits (16 for most MCU timers, up to 32).
    const BITS: u32;
    /// The raw count, in `[0, 2^BITS)`.
    fn raw_count(&mut self) -> Result<u32, Self::Error>;
}

/// Encoder configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncoderConfig {
    /// Quadrature counts per revolution of the encoder shaft. (default: 4096)
    pub counts_per_rev: u32,
    /// Encoder shaft turns per hub turn (1 if it sits on the hub, the gear ratio if on the motor).
    /// (default: 1)
    pub gear_ratio: f32,
    /// Count down for positive hub angles. (default: false)
    pub invert: bool,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self { counts_per_rev: 4096, gear_ratio: 1.0, invert: false }
    }
}

/// Unwraps a counter into a hub angle; the angle is 0 where [`Encoder::new`] first read it.
#[derive(Debug)]
pub struct Encoder<C> {
    counter: C,
    config: EncoderConfig,
    last: u32,
    total: i64,
}

impl<C: QuadratureCounter> Encoder<C> {
    /// Takes the counter and reads its starting value.
    pub fn new(mut counter: C, config: EncoderConfig) -> Result<Self, C::Error> {
        let last = counter.raw_count()?;
        Ok(Self { counter, config, last, total: 0 })
    }

    /// Gives the counter back.
    pub fn destroy(self) -> C {
        self.counter
    }

    /// Counts since start, unwrapped (valid while less than half the counter's range passes
    /// between two reads).
    pub fn counts(&mut self) -> Result<i64, C::Error> {
        let raw = self.counter.raw_count()?;
        let bits = C::BITS.clamp(1, 32);
        let modulus = 1u64 << bits;
        let mut d = (raw as u64 + modulus - self.last as u64) % modulus;
        if d >= modulus / 2 {
            d = d.wrapping_sub(modulus);
        }
        self.last = raw;
        self.total += d as i64;
        Ok(if self.config.invert { -self.total } else { self.total })
    }

    /// The hub angle (rad).
    pub fn angle_rad(&mut self) -> Result<f32, C::Error> {
        let c = self.counts()?;
        let per_rad = self.config.counts_per_rev as f64 * self.config.gear_ratio as f64 / core::f64::consts::TAU;
        Ok((c as f64 / per_rad) as f32)
    }
}
