//! The one set of closed-loop metric definitions, used by `run`, sweeps and tests.
//!
//! Every metric is computed from the loop's samples (one per control step) by the trapezoid rule
//! over the sample times. The tracking error is `e = theta_d - theta` with the *true* hub angle
//! (ground truth, not the encoder); `itae_measured` uses instead the hub angle the controller used
//! (the encoder after the controller's input filter), which is what a logged experiment's ITAE is
//! computed from.
//!
//! The command's chatter ([`chatter`]) is measured on the samples' own clock over a span of the run:
//! the command held between samples (zero-order hold) on a 1 kHz grid, its 51-sample (50 ms) centred
//! moving mean taken out, the residual's RMS and the peak of its Welch spectrum between 5 and 60 Hz.

use serde::Serialize;

/// Closed-loop figures of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// `integral t |e| dt` (rad s^2).
    pub itae: f64,
    /// ITAE of `theta_d` minus the hub angle the controller used (rad s^2): what a log gives.
    pub itae_measured: f64,
    /// `integral |e| dt` (rad s).
    pub iae: f64,
    /// `integral e^2 dt` (rad^2 s).
    pub ise: f64,
    /// Largest applied command `|u|`.
    pub max_abs_u: f64,
    /// RMS tip deflection (m).
    pub tip_deflection_rms_m: f64,
    /// RMS true tangential acceleration at the sensor (m/s^2).
    pub tip_accel_rms_mps2: f64,
    /// Error at the last sample (rad).
    pub final_error_rad: f64,
    /// Mean energy in flexible modes 2 and above over the run (J): the ground truth projected on
    /// the plant's lumped mode shapes (`eta = Phi^T M q`), `(eta'^2 + omega^2 eta^2) / 2` summed.
    pub higher_mode_energy_j: f64,
    /// Mean energy in the first flexible mode (J), the same way.
    pub first_mode_energy_j: f64,
    /// RMS of the command's chatter over the scenario's chatter span, in command units
    /// ([`chatter`]); NaN where the span holds too few samples.
    pub chatter_rms_u: f64,
    /// Peak frequency of the chatter's spectrum between 5 and 60 Hz (Hz); NaN as above.
    pub chatter_peak_hz: f64,
    /// Control samples taken.
    pub samples: u64,
    /// Simulated time (s).
    pub sim_secs: f64,
    /// Wall time of the run (s).
    pub wall_secs: f64,
    /// `sim_secs / wall_secs`.
    pub realtime_factor: f64,
}

/// `integral t |e| dt` over one interval, by the trapezoid rule.
fn itae_step(tp: f64, ep: f64, t: f64, e: f64) -> f64 {
    0.5 * (t - tp) * (tp * ep.abs() + t * e.abs())
}

/// Accumulates [`Summary`] from samples.
#[derive(Clone, Debug, Default)]
pub struct Metrics {
    /// Where the chatter is measured; `None` (the default): it is not.
    chatter_span: Option<Span>,
    /// The commands from the last sample at or before the chatter span's start: `(time since the
    /// first sample, u)`.
    commands: Vec<(f64, f64)>,
    last: Option<(f64, f64)>,
    last_measured: Option<(f64, f64)>,
    s: Summary,
    defl2: f64,
    acc2: f64,
    t0: f64,
    e1: f64,
    e_hi: f64,
}

impl Metrics {
    /// Metrics whose chatter is measured over `span` (the default measures none: its two figures
    /// are NaN and no command is kept).
    pub fn with_chatter_span(span: Span) -> Self {
        Self { chatter_span: Some(span), ..Self::default() }
    }

    /// Adds the modal energies of one sample (J): the first flexible mode's and the others' sum.
    pub fn push_modal(&mut self, first_j: f64, rest_j: f64) {
        self.e1 += first_j;
        self.e_hi += rest_j;
    }

    /// Adds one sample: time (s), error (rad), applied command, tip deflection (m), tip acceleration
    /// (m/s^2).
    pub fn push(&mut self, t: f64, e: f64, u: f64, deflection_m: f64, accel_mps2: f64) {
        if let Some((tp, ep)) = self.last {
            let h = t - tp;
            self.s.itae += itae_step(tp, ep, t, e);
            self.s.iae += 0.5 * h * (ep.abs() + e.abs());
            self.s.ise += 0.5 * h * (ep * ep + e * e);
        } else {
            self.t0 = t;
        }
        self.last = Some((t, e));
        let rel = t - self.t0;
        if let Some(span) = self.chatter_span.filter(|span| rel <= span.to_secs) {
            // Before the span only the latest command matters: it is the one held at its start.
            if rel <= span.from_secs && self.commands.len() == 1 {
                self.commands[0] = (rel, u);
            } else {
                self.commands.push((rel, u));
            }
        }
        self.s.max_abs_u = self.s.max_abs_u.max(u.abs());
        self.defl2 += deflection_m * deflection_m;
        self.acc2 += accel_mps2 * accel_mps2;
        self.s.samples += 1;
        self.s.final_error_rad = e;
        self.s.sim_secs = t - self.t0;
    }

    /// Adds one sample of the error the controller saw: time (s), `theta_d` minus the hub angle it
    /// used (rad).
    pub fn push_measured(&mut self, t: f64, e: f64) {
        if let Some((tp, ep)) = self.last_measured {
            self.s.itae_measured += itae_step(tp, ep, t, e);
        }
        self.last_measured = Some((t, e));
    }

    /// The summary so far, with the wall time filled in.
    pub fn summary(&self, wall_secs: f64) -> Summary {
        let n = self.s.samples.max(1) as f64;
        // The commands kept are timed from the first sample, which may be gone.
        let c = self.chatter_span.and_then(|span| {
            let (t, u): (Vec<f64>, Vec<f64>) = self.commands.iter().copied().unzip();
            chatter_from(&t, &u, 0.0, span)
        });
        Summary {
            chatter_rms_u: c.as_ref().map_or(f64::NAN, |c| c.rms_u),
            chatter_peak_hz: c.as_ref().map_or(f64::NAN, |c| c.peak_hz),
            tip_deflection_rms_m: (self.defl2 / n).sqrt(),
            tip_accel_rms_mps2: (self.acc2 / n).sqrt(),
            first_mode_energy_j: self.e1 / n,
            higher_mode_energy_j: self.e_hi / n,
            wall_secs,
            realtime_factor: if wall_secs > 0.0 { self.s.sim_secs / wall_secs } else { f64::INFINITY },
            ..self.s
        }
    }
}

/// A metric column of tables and figures.
#[derive(Clone, Copy, Debug)]
pub struct Metric {
    /// Its name in tables and JSON.
    pub name: &'static str,
    /// Its quantity and unit, as a figure's axis says it.
    pub label: &'static str,
    /// Its field of [`Summary`].
    pub of: fn(&Summary) -> f64,
}

/// Every metric of a [`Summary`], in the order tables print them.
pub const COLUMNS: [Metric; 12] = [
    Metric { name: "itae", label: "ITAE (rad s²)", of: |s| s.itae },
    Metric { name: "itae_measured", label: "ITAE, measured angle (rad s²)", of: |s| s.itae_measured },
    Metric { name: "iae", label: "IAE (rad s)", of: |s| s.iae },
    Metric { name: "ise", label: "ISE (rad² s)", of: |s| s.ise },
    Metric { name: "max_abs_u", label: "max |u| (command units)", of: |s| s.max_abs_u },
    Metric { name: "tip_deflection_rms_m", label: "tip deflection RMS (m)", of: |s| s.tip_deflection_rms_m },
    Metric { name: "tip_accel_rms_mps2", label: "tip accel. RMS (m/s²)", of: |s| s.tip_accel_rms_mps2 },
    Metric { name: "final_error_rad", label: "final error (rad)", of: |s| s.final_error_rad },
    Metric { name: "first_mode_energy_j", label: "mode 1 energy (J)", of: |s| s.first_mode_energy_j },
    Metric { name: "higher_mode_energy_j", label: "modes 2+ energy (J)", of: |s| s.higher_mode_energy_j },
    Metric { name: "chatter_rms_u", label: "chatter RMS (command units)", of: |s| s.chatter_rms_u },
    Metric { name: "chatter_peak_hz", label: "chatter peak (Hz)", of: |s| s.chatter_peak_hz },
];

/// A time range of a record, in its own seconds from its first sample (`FROM..TO` on the command
/// line, `studies::calibrate::target`): where the chatter is measured, and a fit's span.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Start (s).
    pub from_secs: f64,
    /// End (s); infinite for the record's end.
    pub to_secs: f64,
}

impl Span {
    /// The whole record.
    pub const ALL: Span = Span { from_secs: 0.0, to_secs: f64::INFINITY };

    /// Whether a time from the record's start lies in the span.
    pub fn contains(&self, t_from_start: f64) -> bool {
        t_from_start >= self.from_secs && t_from_start < self.to_secs
    }
}

impl Default for Span {
    fn default() -> Self {
        Span::ALL
    }
}

/// The chatter's resampling grid (Hz).
pub const CHATTER_GRID_HZ: f64 = 1000.0;
/// The centred moving mean taken out of the resampled command (samples of the grid: 50 ms).
pub const CHATTER_MEAN_SAMPLES: usize = 51;
/// Welch's segment (samples of the grid: 2.048 s, bins 0.49 Hz apart).
pub const CHATTER_SEGMENT: usize = 2048;
/// The band the chatter's peak is sought in (Hz).
pub const CHATTER_BAND_HZ: (f64, f64) = (5.0, 60.0);

/// The command's chatter over a span, and its spectrum.
#[derive(Clone, Debug, PartialEq)]
pub struct Chatter {
    /// RMS of the residual (command units).
    pub rms_u: f64,
    /// The spectrum's peak in [`CHATTER_BAND_HZ`], refined by a parabola through the logarithm of
    /// the largest bin and its neighbours (Hz).
    pub peak_hz: f64,
    /// The residual's Welch density: frequencies (Hz) ...
    pub freq_hz: Vec<f64>,
    /// ... and density (command units squared per Hz).
    pub psd: Vec<f64>,
}

/// The command's residual over `span` of a record: the command `u` at times `time_s` (any clock;
/// the span counts from the first sample) held on a [`CHATTER_GRID_HZ`] grid from the span's start
/// to its end (or the last sample), less its [`CHATTER_MEAN_SAMPLES`]-point centred moving mean
/// (so the first and last 25 grid points have no residual). `None` if fewer than 64 remain.
pub fn chatter_residual(time_s: &[f64], u: &[f64], span: Span) -> Option<Vec<f64>> {
    residual_from(time_s, u, *time_s.first()?, span)
}

/// [`chatter_residual`] with the span counted from `t0` (at or before the first sample).
fn residual_from(time_s: &[f64], u: &[f64], t0: f64, span: Span) -> Option<Vec<f64>> {
    let last = *time_s.last()?;
    let to = span.to_secs.min(last - t0);
    let n = ((to - span.from_secs) * CHATTER_GRID_HZ + 1e-9).floor();
    if n.is_nan() || n < 0.0 {
        return None;
    }
    let rel: Vec<f64> = time_s.iter().map(|t| t - t0).collect();
    let mut i = 0usize;
    let grid: Vec<f64> = (0..=n as usize)
        .map(|k| {
            let g = span.from_secs + k as f64 / CHATTER_GRID_HZ;
            while i + 1 < rel.len() && rel[i + 1] <= g {
                i += 1;
            }
            u[i]
        })
        .collect();
    let h = CHATTER_MEAN_SAMPLES / 2;
    if grid.len() < CHATTER_MEAN_SAMPLES + 64 {
        return None;
    }
    let mut sum: f64 = grid[..CHATTER_MEAN_SAMPLES].iter().sum();
    let mut out = Vec::with_capacity(grid.len() - 2 * h);
    for c in h..grid.len() - h {
        if c > h {
            sum += grid[c + h] - grid[c - h - 1];
        }
        out.push(grid[c] - sum / CHATTER_MEAN_SAMPLES as f64);
    }
    Some(out)
}

/// The chatter of a record over `span` ([`chatter_residual`]): its RMS, its Welch spectrum
/// ([`CHATTER_SEGMENT`]-sample segments) and the spectrum's peak. `None` where the residual is.
pub fn chatter(time_s: &[f64], u: &[f64], span: Span) -> Option<Chatter> {
    chatter_from(time_s, u, *time_s.first()?, span)
}

/// [`chatter`] with the span counted from `t0` (at or before the first sample).
fn chatter_from(time_s: &[f64], u: &[f64], t0: f64, span: Span) -> Option<Chatter> {
    let r = residual_from(time_s, u, t0, span)?;
    let rms_u = (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
    let (freq_hz, psd) = crate::spectral::welch_psd(&r, CHATTER_GRID_HZ, CHATTER_SEGMENT);
    let band = |f: f64| f >= CHATTER_BAND_HZ.0 && f <= CHATTER_BAND_HZ.1;
    let k = (0..psd.len()).filter(|&k| band(freq_hz[k])).max_by(|&a, &b| psd[a].total_cmp(&psd[b]))?;
    let peak_hz = if k > 0 && k + 1 < psd.len() && psd[k - 1] > 0.0 && psd[k + 1] > 0.0 && psd[k] > 0.0 {
        let (a, b, c) = (psd[k - 1].ln(), psd[k].ln(), psd[k + 1].ln());
        let den = a - 2.0 * b + c;
        let d = if den < 0.0 { 0.5 * (a - c) / den } else { 0.0 };
        freq_hz[k] + d * (freq_hz[1] - freq_hz[0])
    } else {
        freq_hz[k]
    };
    Some(Chatter { rms_u, peak_hz, freq_hz, psd })
}

/// The metric of a name.
pub fn metric(name: &str) -> Option<&'static Metric> {
    COLUMNS.iter().find(|m| m.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn itae_of_a_constant_error_is_t_squared_over_two() {
        // |e| = 0.5 over [0, 2]: ITAE = 0.5 * 2^2 / 2 = 1, IAE = 1, ISE = 0.5 (trapezoid is exact).
        let mut m = Metrics::default();
        for k in 0..=2000 {
            m.push(k as f64 * 1e-3, -0.5, 0.0, 0.0, 0.0);
        }
        let s = m.summary(1.0);
        assert!((s.itae - 1.0).abs() < 1e-12 && (s.iae - 1.0).abs() < 1e-12 && (s.ise - 0.5).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn the_chatter_of_a_tone_is_what_the_moving_mean_leaves_of_it() {
        // u = 0.5 sin(2 pi 13 t) plus a slow ramp, sampled every 0.8 ms: the 51-ms centred mean passes
        // sin(pi f T) / (pi f T) = 0.4174 of the tone (and all of the ramp), so the residual is the
        // tone times 0.5826, RMS 0.5 * 0.5826 / sqrt(2) = 0.2060; its peak is at 13 Hz.
        let t: Vec<f64> = (0..12_500).map(|i| i as f64 * 8e-4).collect();
        let u: Vec<f64> = t.iter().map(|t| 0.5 * (std::f64::consts::TAU * 13.0 * t).sin() + 0.3 * t).collect();
        let c = chatter(&t, &u, Span { from_secs: 2.0, to_secs: 9.0 }).unwrap();
        let x = std::f64::consts::PI * 13.0 * 0.051;
        let rms = 0.5 * (1.0 - x.sin() / x) / 2f64.sqrt();
        // The hold on the 1 kHz grid of a 1.25 kHz record adds a little of its own.
        assert!((c.rms_u / rms - 1.0).abs() < 0.01, "{} vs {rms}", c.rms_u);
        assert!((c.peak_hz - 13.0).abs() < 0.05, "{}", c.peak_hz);
        // The span is on the record's clock: the same record 100 s later has the same chatter (to
        // the rounding of its times, which moves the hold where a sample falls on the grid).
        let later: Vec<f64> = t.iter().map(|t| t + 100.0).collect();
        let c_later = chatter(&later, &u, Span { from_secs: 2.0, to_secs: 9.0 }).unwrap();
        assert!((c_later.rms_u / c.rms_u - 1.0).abs() < 1e-3, "{} vs {}", c_later.rms_u, c.rms_u);
        // Too short a span has none.
        assert!(chatter(&t, &u, Span { from_secs: 2.0, to_secs: 2.1 }).is_none());
    }

    #[test]
    fn a_runs_metrics_measure_the_chatter_over_their_span_only() {
        // A 20 Hz square-ish chatter only after 5 s: the span 0..5 sees none, 5..10 all of it.
        let mut quiet = Metrics::with_chatter_span(Span { from_secs: 0.0, to_secs: 5.0 });
        let mut loud = Metrics::with_chatter_span(Span { from_secs: 5.0, to_secs: 10.0 });
        for k in 0..=10_000 {
            let t = k as f64 * 1e-3;
            let u = if t > 5.0 { (std::f64::consts::TAU * 20.0 * t).sin().signum() } else { 0.0 };
            quiet.push(t, 0.0, u, 0.0, 0.0);
            loud.push(t, 0.0, u, 0.0, 0.0);
        }
        let (q, l) = (quiet.summary(1.0), loud.summary(1.0));
        assert!(q.chatter_rms_u < 1e-12, "{q:?}");
        assert!(l.chatter_rms_u > 0.5 && (l.chatter_peak_hz - 20.0).abs() < 0.1, "{l:?}");
        // Only the span's commands (and the one held at its start) are kept.
        assert!(loud.commands.len() <= 5002, "{}", loud.commands.len());
    }
}
