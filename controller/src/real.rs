//! The scalar type: `f32` on the microcontroller (Cortex-M4F has a single-precision FPU), `f64` where
//! a reference run is wanted. Math goes through `libm`, so host and target compute the same thing.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A floating-point scalar the controllers are generic over.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// `e^-x` for `x` above this is within 1% of the smallest normal number or below it
    /// (`ln 2^126 = 87.34` for `f32`, `ln 2^1022 = 708.40` for `f64`, rounded down).
    const EXP_NEG_NORMAL_LIMIT: Self;
    /// From an `f64` constant (rounded for `f32`).
    fn c(x: f64) -> Self;
    /// To `f64`.
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// `e^x`.
    fn exp(self) -> Self;
    /// `e^-x` for `x >= 0`, flushed to 0 where it would be subnormal (`x > EXP_NEG_NORMAL_LIMIT`:
    /// below about 1.2e-38 in `f32`, 2.2e-308 in `f64`). A Gaussian far from its centre then costs a compare
    /// instead of libm's underflow path, which divides into a subnormal (a microcode assist on
    /// x86, about 40 ns) to raise the underflow flag.
    #[inline]
    fn exp_neg(self) -> Self {
        if self > Self::EXP_NEG_NORMAL_LIMIT {
            Self::ZERO
        } else {
            (-self).exp()
        }
    }
    /// `x^y`.
    fn powf(self, y: Self) -> Self;
    /// Cube root.
    fn cbrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Finite (not NaN or infinite).
    fn is_finite(self) -> bool;
    /// `(sin x, cos x)` of an `f64` phase, computed at this type's precision: `libm::sincos` for
    /// `f64`; for `f32` the phase is reduced to `|r| <= pi/4` in `f64` arithmetic and the sine and
    /// cosine of `r` evaluated in `f32` ([`sin_cos_reduced_f32`]), so that a Cortex-M4F needs no
    /// soft-float `sin`/`cos` (about 10 KiB of code).
    fn sin_cos_phase(x: f64) -> (f64, f64);
    /// -1, 0 or 1 (0 at 0, unlike `f32::signum`).
    fn sign(self) -> Self {
        if self > Self::ZERO {
            Self::ONE
        } else if self < Self::ZERO {
            -Self::ONE
        } else {
            Self::ZERO
        }
    }
    /// The smaller of two (NaN-free inputs).
    fn min(self, o: Self) -> Self {
        if o < self {
            o
        } else {
            self
        }
    }
    /// The larger of two (NaN-free inputs).
    fn max(self, o: Self) -> Self {
        if o > self {
            o
        } else {
            self
        }
    }
    /// Clamp into `[lo, hi]`.
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
}

macro_rules! real_impl {
    ($t:ty, $limit:expr, $sqrt:path, $exp:path, $pow:path, $cbrt:path, $abs:path, $cos:path, $sin:path, $sincos:path) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const EXP_NEG_NORMAL_LIMIT: Self = $limit;
            #[inline]
            fn c(x: f64) -> Self {
                x as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn sqrt(self) -> Self {
                $sqrt(self)
            }
            #[inline]
            fn exp(self) -> Self {
                $exp(self)
            }
            #[inline]
            fn powf(self, y: Self) -> Self {
                $pow(self, y)
            }
            #[inline]
            fn cbrt(self) -> Self {
                $cbrt(self)
            }
            #[inline]
            fn abs(self) -> Self {
                $abs(self)
            }
            #[inline]
            fn cos(self) -> Self {
                $cos(self)
            }
            #[inline]
            fn sin(self) -> Self {
                $sin(self)
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline]
            fn sin_cos_phase(x: f64) -> (f64, f64) {
                $sincos(x)
            }
        }
    };
}

real_impl!(
    f32,
    87.33,
    libm::sqrtf,
    libm::expf,
    libm::powf,
    libm::cbrtf,
    libm::fabsf,
    libm::cosf,
    libm::sinf,
    sin_cos_f32
);
real_impl!(f64, 708.39, libm::sqrt, libm::exp, libm::pow, libm::cbrt, libm::fabs, libm::cos, libm::sin, libm::sincos);

fn sin_cos_f32(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_reduced_f32(x);
    (s as f64, c as f64)
}

/// `(sin x, cos x)` to `f32` precision (within 2 ulp of the rounded `f64` values, tested) for
/// `|x| < 2^20`: `x = k pi/2 + r`, with `k pi/2` subtracted in two `f64` parts (`P1` has 33
/// significant bits, so `k P1` is exact), then the Taylor series of `sin r` and `cos r` to `r^9`
/// and `r^10` in `f32`, whose truncation (`(pi/4)^11 / 11! = 1.7e-9`) is below `f32` rounding.
pub fn sin_cos_reduced_f32(x: f64) -> (f32, f32) {
    /// pi/2 to 33 significant bits, and the rest of it.
    const P1: f64 = 1.5707963267341256;
    const P2: f64 = core::f64::consts::FRAC_PI_2 - P1;
    let k = libm::round(x * core::f64::consts::FRAC_2_PI);
    let r = ((x - k * P1) - k * P2) as f32;
    let r2 = r * r;
    let s = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0)))));
    let c =
        1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0 + r2 * (-1.0 / 3_628_800.0)))));
    match (k as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `sat(x) = clamp(x, -1, 1)`, the boundary-layer saturation of the sliding-mode law.
#[inline]
pub fn sat<F: Real>(x: F) -> F {
    x.clamp_to(-F::ONE, F::ONE)
}

/// `|x|^p sign(x)`.
#[inline]
pub fn signed_pow<F: Real>(x: F, p: F) -> F {
    if x == F::ZERO {
        F::ZERO
    } else {
        x.abs().powf(p) * x.sign()
    }
}

#[cfg(test)]
mod tests {
    use super::Real;

    #[test]
    fn reduced_f32_sin_cos_is_within_two_ulp() {
        // Over the phases a 10-min run of the paper's reference reaches (pi t up to ~1900 rad) and
        // negative ones, against libm's f64 values rounded to f32.
        let ulp = |a: f32, b: f32| (a - b).abs() / f32::EPSILON / b.abs().max(0.5);
        let mut worst = 0.0f32;
        for i in 0..200_000 {
            let x = -50.0 + i as f64 * 0.00987654;
            let (s, c) = super::sin_cos_reduced_f32(x);
            let (s64, c64) = libm::sincos(x);
            worst = worst.max(ulp(s, s64 as f32)).max(ulp(c, c64 as f32));
        }
        let (s, c) = super::sin_cos_reduced_f32(1900.123);
        let (s64, c64) = libm::sincos(1900.123);
        assert!((s as f64 - s64).abs() < 3e-7 && (c as f64 - c64).abs() < 3e-7);
        assert!(worst <= 2.0, "worst {worst} ulp");
    }

    /// `exp_neg` is libm's `e^-x` up to the limit, where the result is still normal, and 0 beyond,
    /// where libm's result is within 1% of the smallest normal number or below it.
    #[test]
    fn exp_neg_flushes_only_what_is_about_subnormal() {
        for x in [0.0f32, 0.5, 10.0, 50.0, 87.0, 87.33] {
            assert_eq!(x.exp_neg(), libm::expf(-x));
            assert!(x.exp_neg().is_normal(), "{x}");
        }
        for x in [87.331f32, 87.34, 90.0, 103.9, 200.0, f32::INFINITY] {
            assert_eq!(x.exp_neg(), 0.0);
            assert!(libm::expf(-x) < f32::MIN_POSITIVE * 1.01, "{x}");
        }
        for x in [0.0f64, 100.0, 708.39] {
            assert_eq!(x.exp_neg(), libm::exp(-x));
            assert!(x.exp_neg().is_normal(), "{x}");
        }
        for x in [708.391f64, 708.4, 745.0, f64::INFINITY] {
            assert_eq!(x.exp_neg(), 0.0);
            assert!(libm::exp(-x) < f64::MIN_POSITIVE * 1.01, "{x}");
        }
    }
}
