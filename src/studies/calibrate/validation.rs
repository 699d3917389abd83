//! Scoring a fit: a target's trace and ITAE against its log (closed loop and the plant alone), and a
//! held-out experiment run over draws from the fitted parameters' uncertainty.

use crate::studies::error::Result;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use super::costs::{rms_diff, simulate, simulate_windows, spectral_distance, Traces};
use super::identifiability::Curvature;
use super::search::overrides;
use super::target::{in_span, FitParam, Span, Target};
use crate::closed_loop::metrics::chatter;
use crate::closed_loop::overrides::Override;
use crate::closed_loop::runlog::RunLog;

/// How one simulation compares with its log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TargetFit {
    /// The log.
    pub log: String,
    /// RMS of the hub-angle difference, simulated vs logged, closed loop (rad).
    pub hub_angle_rms_rad: f64,
    /// RMS of the command difference, closed loop.
    pub u_rms: f64,
    /// RMS of the link-deflection difference, simulated gauge vs logged, closed loop (rad); where the
    /// log has a deflection and the scenario a gauge.
    pub deflection_rms_rad: Option<f64>,
    /// RMS of the logged hub angle itself over the part compared (rad), the scale of the errors.
    pub log_hub_angle_rms_rad: f64,
    /// RMS of the logged link deflection over the part compared (rad).
    pub log_deflection_rms_rad: Option<f64>,
    /// The same hub-angle RMS, the plant alone driven by the logged command in windows (rad).
    pub windows_hub_angle_rms_rad: f64,
    /// ITAE of the simulation (from the angle the controller saw, as the log has it); `None` for a
    /// log without a reference (an open-loop experiment).
    pub itae_sim: Option<f64>,
    /// ITAE of the log.
    pub itae_log: Option<f64>,
    /// The closed loop's command chatter over the chatter span: RMS (`None` where too short).
    pub chatter_rms_sim: Option<f64>,
    /// The log's.
    pub chatter_rms_log: Option<f64>,
    /// The closed loop's chatter peak (Hz).
    pub chatter_peak_hz_sim: Option<f64>,
    /// The log's.
    pub chatter_peak_hz_log: Option<f64>,
    /// The spectral term ([`super::costs::spectral_error`]) of the closed loop against the log.
    pub spectral_error: Option<f64>,
    /// The chatter span (s from the log's start; its end may be infinite: the log's end).
    pub chatter_from_secs: f64,
    /// Its end.
    pub chatter_to_secs: f64,
    /// The part of the log compared.
    pub from_secs: f64,
    /// End of the part compared.
    pub to_secs: f64,
}

/// A held-out experiment run over the fitted parameters' uncertainty.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    /// Draws that ran.
    pub draws: usize,
    /// 10%, 50% and 90% points of the ITAE (as logged) over the draws (`None` without a
    /// reference, as for the other ITAE figures).
    pub itae_p10: Option<f64>,
    /// Median ITAE.
    pub itae_p50: Option<f64>,
    /// 90% point.
    pub itae_p90: Option<f64>,
    /// The same points of the closed-loop hub-angle RMS against the log (rad).
    pub hub_angle_rms_p10_rad: f64,
    /// Median.
    pub hub_angle_rms_p50_rad: f64,
    /// 90% point.
    pub hub_angle_rms_p90_rad: f64,
    /// Draws whose ITAE is within 20% of the logged one.
    pub within_20pct: Option<usize>,
}

/// The samples of target `t`'s log over `span` that a simulation of `len` samples reaches.
fn span_samples(t: &Target, span: Span, len: usize) -> Vec<usize> {
    in_span(t, span).into_iter().filter(|&i| i < len).collect()
}

/// The log's samples `idx` with the hub angle `theta` (already picked), as a run whose ITAE is the
/// span's: the one definition both a fit's ITAE and its draws' use.
fn span_run(t: &Target, idx: &[usize], theta: &[f64]) -> RunLog {
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    RunLog {
        time_s: pick(&t.log.time_s),
        reference_rad: t.log.reference_rad.as_deref().map(pick),
        hub_angle_rad: theta.to_vec(),
        command_u: pick(&t.log.command_u),
        ..RunLog::default()
    }
}

/// How target `t` fits with `overrides` over `span`: closed loop, and the plant alone in windows;
/// the command's chatter over `chatter_span`.
pub fn assess(
    t: &Target,
    overrides: &[Override],
    span: Span,
    window_secs: f64,
    chatter_span: Span,
) -> Result<TargetFit> {
    let sim = simulate(t, overrides)?;
    let (a, u) = (&sim.angle, &sim.u);
    let idx = span_samples(t, span, a.len());
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let (ws, wl) = simulate_windows(t, overrides, span, window_secs)?;
    let sub = |theta: &[f64]| span_run(t, &idx, theta);
    let t0 = t.t0();
    let last = idx.last().map_or(0.0, |&i| t.log.time_s[i] - t0);
    let n = u.len().min(t.log.len());
    let sim_chatter = chatter(&t.log.time_s[..n], &u[..n], chatter_span);
    let log_chatter = t.log_chatter(chatter_span);
    Ok(TargetFit {
        chatter_rms_sim: sim_chatter.as_ref().map(|c| c.rms_u),
        chatter_rms_log: log_chatter.as_ref().map(|c| c.rms_u),
        chatter_peak_hz_sim: sim_chatter.as_ref().map(|c| c.peak_hz),
        chatter_peak_hz_log: log_chatter.as_ref().map(|c| c.peak_hz),
        spectral_error: log_chatter
            .as_ref()
            .map(|l| spectral_distance(l, sim_chatter.as_ref()))
            .filter(|e| e.is_finite()),
        chatter_from_secs: chatter_span.from_secs,
        chatter_to_secs: chatter_span.to_secs,
        log: t.log_file.display().to_string(),
        hub_angle_rms_rad: rms_diff(&pick(a), &pick(&t.log.hub_angle_rad)),
        u_rms: rms_diff(&pick(u), &pick(&t.log.command_u)),
        deflection_rms_rad: match (&sim.deflection, &t.log.link_deflection_rad) {
            (Some(d), Some(ld)) if d.len() >= a.len() => Some(rms_diff(&pick(d), &pick(ld))),
            _ => None,
        },
        log_hub_angle_rms_rad: rms(&pick(&t.log.hub_angle_rad)),
        log_deflection_rms_rad: t.log.link_deflection_rad.as_deref().map(|ld| rms(&pick(ld))),
        windows_hub_angle_rms_rad: rms_diff(&ws, &wl),
        itae_sim: sub(&pick(a)).itae(),
        itae_log: sub(&pick(&t.log.hub_angle_rad)).itae(),
        from_secs: idx.first().map_or(0.0, |&i| t.log.time_s[i] - t0),
        to_secs: last,
    })
}

/// A held-out experiment over `draws` draws of the fitted parameters from their uncertainty
/// (normal, covariance `2 dJ H^-1` over the felt parameters, clamped to the box; a fixed seed),
/// each scored over `span` as [`assess`] scores the fit (the logged ITAE it is held against too).
pub(super) fn uncertainty_spread(
    t: &Target,
    fit: &[FitParam],
    best: &[f64],
    c: &Curvature,
    draws: usize,
    span: Span,
) -> Option<Spread> {
    let (felt, cov) = c.covariance.as_ref()?;
    if draws == 0 {
        return None;
    }
    // A zero covariance (no uncertainty) draws the fitted values themselves.
    let l = match cov.clone().cholesky() {
        Some(ch) => ch.l(),
        None if cov.iter().all(|v| *v == 0.0) => cov.clone(),
        None => return None,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let points: Vec<Vec<f64>> = (0..draws)
        .map(|_| {
            let g = nalgebra::DVector::from_fn(felt.len(), |_, _| StandardNormal.sample(&mut rng));
            let d = &l * g;
            let mut x = best.to_vec();
            for (a, &i) in felt.iter().enumerate() {
                x[i] = (x[i] + d[a]).clamp(0.0, 1.0);
            }
            x
        })
        .collect();
    let results: Vec<(Option<f64>, f64)> = points
        .par_iter()
        .filter_map(|x| {
            let f = assess_closed_loop(t, &overrides(fit, x), span).ok()?;
            Some((f.0, f.1))
        })
        .collect();
    if results.is_empty() {
        return None;
    }
    let q = |mut v: Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        let x = p * (v.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x - x.floor());
        v[i] + f * (v[(i + 1).min(v.len() - 1)] - v[i])
    };
    let itae: Option<Vec<f64>> = results.iter().map(|r| r.0).collect();
    let rms: Vec<f64> = results.iter().map(|r| r.1).collect();
    let logged = {
        let idx = span_samples(t, span, t.log.time_s.len());
        span_run(t, &idx, &idx.iter().map(|&i| t.log.hub_angle_rad[i]).collect::<Vec<f64>>()).itae()
    };
    let at = |p: f64| itae.clone().map(|v| q(v, p));
    Some(Spread {
        draws: results.len(),
        itae_p10: at(0.1),
        itae_p50: at(0.5),
        itae_p90: at(0.9),
        hub_angle_rms_p10_rad: q(rms.clone(), 0.1),
        hub_angle_rms_p50_rad: q(rms.clone(), 0.5),
        hub_angle_rms_p90_rad: q(rms, 0.9),
        within_20pct: itae
            .as_ref()
            .zip(logged)
            .map(|(v, logged)| v.iter().filter(|&&v| (v / logged - 1.0).abs() <= 0.2).count()),
    })
}

/// `(ITAE as logged, hub-angle RMS against the log)` of a closed-loop replay over `span`, as
/// [`assess`] scores it.
fn assess_closed_loop(t: &Target, o: &[Override], span: Span) -> Result<(Option<f64>, f64)> {
    let Traces { angle, .. } = simulate(t, o)?;
    let idx = span_samples(t, span, angle.len());
    let theta: Vec<f64> = idx.iter().map(|&i| angle[i]).collect();
    let logged: Vec<f64> = idx.iter().map(|&i| t.log.hub_angle_rad[i]).collect();
    Ok((span_run(t, &idx, &theta).itae(), rms_diff(&theta, &logged)))
}

/// Root mean square.
fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::calibrate::identifiability::Curvature;
    use crate::studies::calibrate::DEFAULT_WINDOW_SECS;
    use nalgebra::DMatrix;

    /// With no uncertainty every draw is the fit itself, so the draws' ITAE and hub-angle RMS over a
    /// validation span are the span's own, as `assess` scores it, not the whole log's.
    #[test]
    fn the_draws_are_scored_over_the_validation_span() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let t = Target::load(
            &root.join("scenarios/paper-as-run-intelligent-two-inertia.toml"),
            &root.join("data/paper-logs/results_int.txt"),
        )
        .unwrap();
        let fit = vec![FitParam::new("actuator.dead_band_u", 0.0, 0.3).unwrap()];
        let best = vec![fit[0].normalised(0.07680237030368227)];
        let zero = DMatrix::zeros(1, 1);
        let c = Curvature {
            c0: 0.0,
            h: zero.clone(),
            covariance: Some((vec![0], zero)),
            spread: None,
            relative_uncertainty: vec![0.0],
            weakest_combination: vec![0.0],
            weakest_uncertainty: 0.0,
        };
        let span = Span::new(6.0, f64::INFINITY).unwrap();
        let o = overrides(&fit, &best);
        let on_span = assess(&t, &o, span, DEFAULT_WINDOW_SECS, span).unwrap();
        let s = uncertainty_spread(&t, &fit, &best, &c, 3, span).unwrap();
        assert_eq!(s.draws, 3);
        assert_eq!(s.itae_p10, on_span.itae_sim);
        assert_eq!(s.itae_p90, on_span.itae_sim);
        assert_eq!(s.hub_angle_rms_p50_rad, on_span.hub_angle_rms_rad);
        // The whole log's ITAE is another number: the one the draws were scored on before.
        let whole = assess(&t, &o, Span::ALL, DEFAULT_WINDOW_SECS, Span::ALL).unwrap();
        let (a, b) = (on_span.itae_sim.unwrap(), whole.itae_sim.unwrap());
        assert!((a / b - 1.0).abs() > 0.2, "span {a}, whole {b}");
        // Held against the span's logged ITAE too.
        let within = (a / on_span.itae_log.unwrap() - 1.0).abs() <= 0.2;
        assert_eq!(s.within_20pct, Some(if within { 3 } else { 0 }));
    }
}
