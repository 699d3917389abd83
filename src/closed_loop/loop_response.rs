//! The loop's frequency response, broken at the command: the plant's linear model from the command
//! to the hub angle and to the tip acceleration ([`linearize`]), times the scenario's own
//! controller's response to each, measured by driving the controller with small sinusoids on its
//! control clock (its estimators, its sensor loop and its law inside the boundary layer, as they
//! run), times the command's hold over a period and the loop's latency.
//!
//! `L(jw) = -[C_theta(jw) P_theta(jw) + C_a(jw) P_a(jw)] H(jw) e^(-jw latency)`, `H` the zero-order
//! hold `e^(-jw T/2) sin(w T/2) / (w T/2)`, so that the loop with the gain the law has inside its
//! boundary layer is unstable where `|L| > 1` as the phase of `L` reaches -180 degrees: a
//! sliding-mode law's limit cycle sits near that crossover (its switching lowers the gain as the
//! amplitude grows until the loop just closes). Left out: what is not linear (friction, dead band,
//! saturation, the encoder's resolution; [`linearize`]'s list), and the accelerometer's own output
//! rate.

use nalgebra::{Complex, DMatrix};

use super::controllers::build_controller;
use super::linear::{linearize, LinearizeError};
use super::scenario::Loaded;
use flexlink_controller::{Measurement, ParamError, Reference};

/// Why a loop has no response.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoopError {
    /// The plant has no linear model.
    #[error(transparent)]
    Linearize(#[from] LinearizeError),
    /// The controller cannot be built.
    #[error("the controller: {0}")]
    Controller(#[from] ParamError),
    /// A frequency the loop cannot be measured at.
    #[error("frequency {freq_hz} Hz: {reason}")]
    Frequency {
        /// The frequency.
        freq_hz: f64,
        /// Why.
        reason: &'static str,
    },
}

/// The loop at one frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopPoint {
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// The plant from the command to the hub angle (rad per u).
    pub plant_angle: Complex<f64>,
    /// The plant from the command to the tangential tip acceleration (m/s^2 per u).
    pub plant_accel: Complex<f64>,
    /// The controller's command per radian of hub angle.
    pub law_angle: Complex<f64>,
    /// The controller's command per m/s^2 of tip acceleration.
    pub law_accel: Complex<f64>,
    /// The loop `L` (dimensionless).
    pub open_loop: Complex<f64>,
}

impl LoopPoint {
    /// The loop's phase (degrees, in `(-360, 0]`: wrapped below zero).
    pub fn phase_deg(&self) -> f64 {
        let p = self.open_loop.arg().to_degrees();
        if p > 0.0 {
            p - 360.0
        } else {
            p
        }
    }
}

/// Where the loop's phase passes -180 degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossover {
    /// Frequency (Hz), interpolated on a logarithmic axis.
    pub freq_hz: f64,
    /// `|L|` there.
    pub gain: f64,
    /// Whether the phase falls through -180 degrees going up in frequency (the sense a lag gives).
    pub falling: bool,
}

/// The loop's response at `freqs_hz` (increasing), and its -180-degree crossovers.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopResponse {
    /// Per frequency.
    pub points: Vec<LoopPoint>,
    /// Every crossing of -180 degrees between neighbouring frequencies, lowest first.
    pub crossovers: Vec<Crossover>,
}

impl LoopResponse {
    /// The loop's phase at each frequency (degrees), unwrapped from the lowest.
    pub fn unwrapped_phase_deg(&self) -> Vec<f64> {
        unwrapped_phase_deg(&self.points)
    }

    /// The crossover where the loop can oscillate: the lowest one with `|L| > 1`; `None` if none.
    pub fn oscillation(&self) -> Option<Crossover> {
        self.crossovers.iter().copied().find(|c| c.gain > 1.0)
    }
}

/// A controller's input.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Input {
    /// The hub angle (rad).
    Angle,
    /// The tangential tip acceleration (m/s^2).
    Accel,
}

/// The controller's command per unit of one input, a sinusoid at `freq_hz` on the scenario's
/// control clock, the other input held at zero. Measured over whole periods after the estimators'
/// and the law's transients have settled, its mean taken out.
fn law_response(loaded: &Loaded, freq_hz: f64, input: Input) -> Result<Complex<f64>, LoopError> {
    let angle = input == Input::Angle;
    let sc = &loaded.scenario;
    let period = sc.timing.period_secs;
    if !(freq_hz > 0.0 && freq_hz < 0.5 / period) {
        return Err(LoopError::Frequency { freq_hz, reason: "must lie above zero and below half the control rate" });
    }
    let mut c = build_controller::<f64>(&sc.controller)?;
    // Small enough that the law stays inside its boundary layer and its network stays linear.
    let amplitude = if angle { 1e-6 } else { 1e-5 };
    let w = std::f64::consts::TAU * freq_hz;
    // Settle for 3 s or 6 cycles, then measure over whole cycles for at least 2 s.
    let settle = (3.0f64).max(6.0 / freq_hz);
    let cycles = (2.0 * freq_hz).ceil().max(4.0);
    let measure = cycles / freq_hz;
    let n = ((settle + measure) / period).round() as usize;
    let n0 = ((settle / period).round() as usize).min(n);
    let (mut re, mut im, mut mean, mut count) = (0.0, 0.0, 0.0, 0usize);
    let mut us = Vec::with_capacity(n - n0);
    for k in 0..n {
        let t = k as f64 * period;
        let x = amplitude * (w * t).sin();
        let m = Measurement {
            timestamp_us: (t * 1e6).round() as u64,
            hub_angle_rad: if angle { x } else { 0.0 },
            tip_accel_mps2: if angle { 0.0 } else { x },
            link_deflection_rad: None,
        };
        let u = c.step(&m, &Reference::default()).u;
        if k >= n0 {
            us.push((t, u));
            mean += u;
            count += 1;
        }
    }
    mean /= count.max(1) as f64;
    for (t, u) in us {
        re += (u - mean) * (w * t).cos();
        im -= (u - mean) * (w * t).sin();
    }
    // The input's phasor is `-j A` (a sine); the output's `2/N sum u e^(-jwt)`.
    let out = Complex::new(re, im) * (2.0 / count.max(1) as f64);
    Ok(out / Complex::new(0.0, -amplitude))
}

/// The plant's response from the command to outputs 0 (hub angle) and 2 (tip acceleration).
fn plant_response(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: &DMatrix<f64>, w: f64) -> [Complex<f64>; 2] {
    let n = a.nrows();
    let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| Complex::new(-a[(i, j)], if i == j { w } else { 0.0 }));
    let bu = DMatrix::<Complex<f64>>::from_fn(n, 1, |i, _| Complex::new(b[(i, 0)], 0.0));
    let x = m.lu().solve(&bu).unwrap_or_else(|| DMatrix::zeros(n, 1));
    let y = |row: usize| (0..n).map(|j| x[(j, 0)] * c[(row, j)]).sum::<Complex<f64>>() + d[(row, 0)];
    [y(0), y(2)]
}

/// The loop's response at `freqs_hz` (increasing, below half the control rate).
pub fn loop_response(loaded: &Loaded, freqs_hz: &[f64]) -> Result<LoopResponse, LoopError> {
    let lin = linearize(loaded)?;
    let ss = &lin.continuous;
    let sc = &loaded.scenario;
    let (period, latency) = (sc.timing.period_secs, sc.timing.latency_secs);
    let mut points = Vec::with_capacity(freqs_hz.len());
    for &f in freqs_hz {
        let w = std::f64::consts::TAU * f;
        let [pa, pt] = plant_response(&ss.a, &ss.b, &ss.c, &ss.d, w);
        let (ca, ct) = (law_response(loaded, f, Input::Angle)?, law_response(loaded, f, Input::Accel)?);
        let x = 0.5 * w * period;
        let hold = Complex::from_polar(x.sin() / x, -x - w * latency);
        let open_loop = -(ca * pa + ct * pt) * hold;
        points.push(LoopPoint {
            freq_hz: f,
            plant_angle: pa,
            plant_accel: pt,
            law_angle: ca,
            law_accel: ct,
            open_loop,
        });
    }
    Ok(LoopResponse { crossovers: crossovers(&points), points })
}

/// The -180-degree crossings between neighbouring points: the phase unwrapped from the first
/// point, every pass of `-180 - 360 k`, interpolated linearly in phase against log frequency.
fn crossovers(points: &[LoopPoint]) -> Vec<Crossover> {
    let phase = unwrapped_phase_deg(points);
    let mut out = Vec::new();
    for i in 1..points.len() {
        let (p0, p1) = (phase[i - 1], phase[i]);
        // The -180 + 360 k levels between the two phases.
        let lo = ((p0.min(p1) + 180.0) / 360.0).ceil() as i64;
        let hi = ((p0.max(p1) + 180.0) / 360.0).floor() as i64;
        for k in lo..=hi {
            let level = -180.0 + 360.0 * k as f64;
            if p0 == p1 || (level == p1 && i + 1 < points.len()) {
                continue;
            }
            let s = (level - p0) / (p1 - p0);
            let (f0, f1) = (points[i - 1].freq_hz.ln(), points[i].freq_hz.ln());
            let (g0, g1) = (points[i - 1].open_loop.norm().ln(), points[i].open_loop.norm().ln());
            out.push(Crossover {
                freq_hz: (f0 + s * (f1 - f0)).exp(),
                gain: (g0 + s * (g1 - g0)).exp(),
                falling: p1 < p0,
            });
        }
    }
    out
}

/// The loop's phase at each point (degrees), unwrapped from the first: each within 180 degrees of
/// the one before.
fn unwrapped_phase_deg(points: &[LoopPoint]) -> Vec<f64> {
    let mut phase: Vec<f64> = Vec::with_capacity(points.len());
    for p in points {
        let v = p.phase_deg();
        phase.push(match phase.last() {
            Some(&prev) => v - 360.0 * ((v - prev) / 360.0).round(),
            None => v,
        });
    }
    phase
}

/// `count` frequencies spaced evenly on a logarithmic axis from `lo_hz` to `hi_hz`.
pub fn log_frequencies(lo_hz: f64, hi_hz: f64, count: usize) -> Vec<f64> {
    let n = count.max(2);
    (0..n).map(|i| lo_hz * (hi_hz / lo_hz).powf(i as f64 / (n - 1) as f64)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(f: f64, gain: f64, phase_deg: f64) -> LoopPoint {
        let z = Complex::from_polar(gain, phase_deg.to_radians());
        LoopPoint { freq_hz: f, plant_angle: z, plant_accel: z, law_angle: z, law_accel: z, open_loop: z }
    }

    #[test]
    fn a_crossing_is_interpolated_on_log_frequency_through_the_wrap() {
        // Phase -170 at 10 Hz, -190 (drawn as +170) at 20 Hz: the crossing is halfway in log f,
        // sqrt(200) Hz, at the geometric mean of the gains.
        let c = crossovers(&[point(10.0, 2.0, -170.0), point(20.0, 0.5, 170.0)]);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!((c[0].freq_hz - 200f64.sqrt()).abs() < 1e-9 && (c[0].gain - 1.0).abs() < 1e-9, "{c:?}");
        assert!(c[0].falling);
    }
}
