//! Spectral peak fitting: natural frequencies measured from free-vibration records.
//!
//! Each channel is de-meaned and windowed with a 4-term Blackman-Harris window (sidelobes below
//! -92 dB, so a strong mode's leakage is never taken for a weak one); the summed power spectrum of
//! all channels (zero-padded FFT) is searched for local maxima, and each is refined by a golden-section
//! search of the windowed DTFT, which puts the estimate well inside one frequency bin.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

fn blackman_harris(n: usize) -> Vec<f64> {
    let (a0, a1, a2, a3) = (0.35875, 0.48829, 0.14128, 0.01168);
    let m = (n - 1).max(1) as f64;
    (0..n)
        .map(|i| {
            let x = 2.0 * std::f64::consts::PI * i as f64 / m;
            a0 - a1 * x.cos() + a2 * (2.0 * x).cos() - a3 * (3.0 * x).cos()
        })
        .collect()
}

fn prepare(channels: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = channels.first().map_or(0, Vec::len);
    let w = blackman_harris(n);
    channels
        .iter()
        .map(|c| {
            let mean = c.iter().sum::<f64>() / n as f64;
            let rms = (c.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
            let scale = if rms > 0.0 { 1.0 / rms } else { 0.0 };
            c.iter().zip(&w).map(|(v, w)| (v - mean) * scale * w).collect()
        })
        .collect()
}

fn dtft_power(signals: &[Vec<f64>], f_hz: f64, dt_secs: f64) -> f64 {
    // Goertzel-like direct sum by a rotating phasor (recomputed every 1024 samples to bound drift).
    let w = 2.0 * std::f64::consts::PI * f_hz * dt_secs;
    let mut total = 0.0;
    for s in signals {
        let (mut re, mut im) = (0.0, 0.0);
        for (chunk_i, chunk) in s.chunks(1024).enumerate() {
            let start = (chunk_i * 1024) as f64 * w;
            let (mut ps, mut pc) = (-start).sin_cos();
            let (ds, dc) = (-w).sin_cos();
            for v in chunk {
                re += v * pc;
                im += v * ps;
                let npc = pc * dc - ps * ds;
                ps = ps * dc + pc * ds;
                pc = npc;
            }
        }
        total += re * re + im * im;
    }
    total
}

/// The lowest `count` spectral peaks (Hz) of the channels, sampled every `dt_secs`, between
/// `min_hz` and `max_hz`. Peaks below `1e-8` of the strongest are ignored.
pub fn peak_frequencies_hz(channels: &[Vec<f64>], dt_secs: f64, min_hz: f64, max_hz: f64, count: usize) -> Vec<f64> {
    let n = channels.first().map_or(0, Vec::len);
    if n < 16 || count == 0 {
        return vec![];
    }
    let signals = prepare(channels);
    let pad = (4 * n).next_power_of_two();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(pad);
    let mut power = vec![0.0; pad / 2];
    let mut buf = vec![Complex::new(0.0, 0.0); pad];
    for s in &signals {
        buf.iter_mut().for_each(|c| *c = Complex::new(0.0, 0.0));
        for (b, v) in buf.iter_mut().zip(s) {
            b.re = *v;
        }
        fft.process(&mut buf);
        for (p, c) in power.iter_mut().zip(&buf) {
            *p += c.norm_sqr();
        }
    }
    let df = 1.0 / (pad as f64 * dt_secs);
    let duration = n as f64 * dt_secs;
    // The Blackman-Harris main lobe is +-4 bins of 1/duration wide.
    let half = ((4.0 / duration) / df).ceil() as usize;
    let lo = ((min_hz / df).floor() as usize).max(half + 1);
    let hi = ((max_hz / df).ceil() as usize).min(power.len().saturating_sub(half + 1));
    if lo >= hi {
        return vec![];
    }
    let strongest = power[lo..hi].iter().cloned().fold(0.0, f64::max);
    let mut peaks = Vec::new();
    let mut i = lo;
    while i < hi && peaks.len() < count {
        let p = power[i];
        let is_max = p > 1e-8 * strongest && (i - half..=i + half).all(|j| j == i || power[j] < p);
        if is_max {
            // Golden-section refinement of the DTFT power within one padded bin.
            let (mut a, mut b) = ((i as f64 - 1.0) * df, (i as f64 + 1.0) * df);
            let g = 0.5 * (5f64.sqrt() - 1.0);
            let mut c = b - g * (b - a);
            let mut d = a + g * (b - a);
            let mut fc = dtft_power(&signals, c, dt_secs);
            let mut fd = dtft_power(&signals, d, dt_secs);
            for _ in 0..60 {
                if fc > fd {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - g * (b - a);
                    fc = dtft_power(&signals, c, dt_secs);
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + g * (b - a);
                    fd = dtft_power(&signals, d, dt_secs);
                }
                if b - a < 1e-9 * b {
                    break;
                }
            }
            peaks.push(0.5 * (a + b));
            i += half;
        } else {
            i += 1;
        }
    }
    peaks
}

/// One-sided power spectrum of a uniformly sampled signal (mean removed, Hann window):
/// `(frequencies in Hz, power)`, DC excluded.
pub fn power_spectrum(signal: &[f64], dt_secs: f64) -> (Vec<f64>, Vec<f64>) {
    let n = signal.len();
    if n < 4 {
        return (vec![], vec![]);
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = signal
        .iter()
        .enumerate()
        .map(|(i, v)| {
            Complex::new((v - mean) * (0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (n - 1) as f64).cos()), 0.0)
        })
        .collect();
    FftPlanner::<f64>::new().plan_fft_forward(n).process(&mut buf);
    let df = 1.0 / (n as f64 * dt_secs);
    (1..n / 2).map(|k| (k as f64 * df, buf[k].norm_sqr() / n as f64)).unzip()
}

/// One-sided power spectral density of a uniformly sampled signal (mean removed, Hann window),
/// in the signal's unit squared per hertz: `(frequencies in Hz, density)`, DC excluded. Its sum
/// times the bin width is the signal's variance (the window's power taken out).
pub fn power_spectral_density(signal: &[f64], dt_secs: f64) -> (Vec<f64>, Vec<f64>) {
    let n = signal.len();
    let (f, p) = power_spectrum(signal, dt_secs);
    // power_spectrum gives |X_k|^2 / n; the density is 2 |X_k|^2 dt / sum(w^2).
    let w2: f64 =
        (0..n).map(|i| (0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (n.max(2) - 1) as f64).cos()).powi(2)).sum();
    let scale = if w2 > 0.0 { 2.0 * n as f64 * dt_secs / w2 } else { 0.0 };
    (f, p.into_iter().map(|v| v * scale).collect())
}

/// Welch's average of modified periodograms, as `scipy.signal.welch` computes it with its defaults:
/// segments of `segment` samples (the whole signal if it is shorter) overlapping by half, each
/// de-meaned and tapered by a periodic Hann window, their one-sided densities averaged (unit squared
/// per hertz). Returns `(frequencies in Hz, density)` from DC to Nyquist; empty below 2 samples.
pub fn welch_psd(signal: &[f64], sample_hz: f64, segment: usize) -> (Vec<f64>, Vec<f64>) {
    let m = segment.min(signal.len());
    if m < 2 {
        return (vec![], vec![]);
    }
    let step = m - m / 2;
    let count = (signal.len() - m) / step + 1;
    let w: Vec<f64> = (0..m).map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / m as f64).cos()).collect();
    let scale = 1.0 / (sample_hz * w.iter().map(|v| v * v).sum::<f64>());
    let fft = FftPlanner::<f64>::new().plan_fft_forward(m);
    let bins = m / 2 + 1;
    let mut psd = vec![0.0; bins];
    let mut buf = vec![Complex::new(0.0, 0.0); m];
    for k in 0..count {
        let seg = &signal[k * step..k * step + m];
        let mean = seg.iter().sum::<f64>() / m as f64;
        for ((b, v), w) in buf.iter_mut().zip(seg).zip(&w) {
            *b = Complex::new((v - mean) * w, 0.0);
        }
        fft.process(&mut buf);
        for (j, p) in psd.iter_mut().enumerate() {
            // One-sided: every bin but DC (and Nyquist, for an even segment) counts twice.
            let twice = j > 0 && !(m.is_multiple_of(2) && j == m / 2);
            *p += buf[j].norm_sqr() * scale * if twice { 2.0 } else { 1.0 };
        }
    }
    psd.iter_mut().for_each(|p| *p /= count as f64);
    ((0..bins).map(|j| j as f64 * sample_hz / m as f64).collect(), psd)
}

/// Fraction of the power of `(f, p)` in each band `[lo, hi)` (Hz).
pub fn band_fractions(f: &[f64], p: &[f64], bands: &[(f64, f64)]) -> Vec<f64> {
    let total: f64 = p.iter().sum();
    bands
        .iter()
        .map(|&(lo, hi)| {
            f.iter().zip(p).filter(|(f, _)| **f >= lo && **f < hi).map(|(_, p)| p).sum::<f64>()
                / total.max(f64::MIN_POSITIVE)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn power_spectrum_peaks_at_the_tone() {
        // 17 Hz sampled at 1.2 kHz for 2 s: the largest bin is within one bin (0.5 Hz) of 17 Hz,
        // and over 99% of the power lies in 15..19 Hz.
        let s: Vec<f64> = (0..2400).map(|i| (std::f64::consts::TAU * 17.0 * i as f64 / 1200.0).sin()).collect();
        let (f, p) = super::power_spectrum(&s, 1.0 / 1200.0);
        let k = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
        assert!((f[k] - 17.0).abs() <= 0.5, "{}", f[k]);
        assert!(super::band_fractions(&f, &p, &[(15.0, 19.0)])[0] > 0.99);
    }

    use super::*;

    #[test]
    fn recovers_two_decaying_sinusoids_to_a_small_fraction_of_a_bin() {
        // 6.4 Hz and 21.3 Hz, lightly damped, 2 s at 1 kHz: bins are 0.5 Hz wide; the fit must land
        // within 1e-4 relative.
        let dt = 1e-3;
        let s: Vec<f64> = (0..2000)
            .map(|i| {
                let t = i as f64 * dt;
                (-0.2 * t).exp() * (2.0 * std::f64::consts::PI * 6.4 * t).sin()
                    + 0.1 * (-0.5 * t).exp() * (2.0 * std::f64::consts::PI * 21.3 * t + 0.3).sin()
            })
            .collect();
        let f = peak_frequencies_hz(&[s], dt, 1.0, 100.0, 4);
        assert_eq!(f.len(), 2, "{f:?}");
        assert!((f[0] / 6.4 - 1.0).abs() < 1e-4, "{f:?}");
        assert!((f[1] / 21.3 - 1.0).abs() < 1e-4, "{f:?}");
    }

    #[test]
    fn welch_density_integrates_to_the_variance_and_peaks_at_the_tone() {
        // A 13 Hz sine of amplitude 0.5 (variance 0.125) at 1 kHz for 6 s: Welch's density, 2048-sample
        // segments, sums times its bin width to the variance within the window's leakage, and its
        // largest bin is the one nearest 13 Hz.
        let s: Vec<f64> = (0..6000).map(|i| 0.5 * (std::f64::consts::TAU * 13.0 * i as f64 / 1000.0).sin()).collect();
        let (f, p) = super::welch_psd(&s, 1000.0, 2048);
        assert_eq!(f.len(), 1025);
        let var: f64 = p.iter().sum::<f64>() * (f[1] - f[0]);
        assert!((var / 0.125 - 1.0).abs() < 2e-2, "{var}");
        let k = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
        assert!((f[k] - 13.0).abs() <= 0.5 * (f[1] - f[0]), "{}", f[k]);
    }

    #[test]
    fn a_density_integrates_to_the_variance() {
        // A 17 Hz sine of amplitude 2 (variance 2) over whole periods: the density summed times the
        // bin width gives 2, within the Hann window's leakage at the ends.
        let dt = 1.0 / 1200.0;
        let s: Vec<f64> = (0..12000).map(|i| 2.0 * (std::f64::consts::TAU * 17.0 * i as f64 * dt).sin()).collect();
        let (f, p) = super::power_spectral_density(&s, dt);
        let var: f64 = p.iter().sum::<f64>() * (f[1] - f[0]);
        assert!((var / 2.0 - 1.0).abs() < 1e-3, "{var}");
    }
}
