//! The costs a calibration minimises, and the simulations behind them: the plant alone driven by
//! the logged command in windows, the whole closed loop on the logged clock, and the law alone fed
//! the log's own inputs.

use flexlink_controller::estimators::LowPass;
use flexlink_controller::{Command, Controller, Estimates, Measurement, Reference};

use super::law::law_commands;
use super::rig_filter::{AngleFilter, RigFilter};
use super::target::{in_span, windows, Span, Target};
use crate::closed_loop::metrics::{chatter, Chatter, CHATTER_BAND_HZ};
use crate::closed_loop::overrides::Override;
use crate::closed_loop::run::{run, run_with, Hooks};
use crate::closed_loop::sample::{LoopSample, RecordError, Recorder};
use crate::closed_loop::scenario::Start;
use crate::plant::lumped::LumpedModel;
use crate::studies::error::{Result, StudyError};

/// Which comparison the fit minimises.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CostKind {
    /// The plant driven by the logged command over windows of this length (s).
    Windows(f64),
    /// The whole closed loop.
    ClosedLoop,
    /// Both: the closed-loop error plus the windows' hub-angle RMS over the logged angle's spread.
    Both(f64),
    /// The controller alone, fed the log's own angle and tip acceleration: its command against the
    /// logged one, for fitting the law's own parameters (no plant is simulated).
    Law,
}

impl CostKind {
    /// The costs' names, as the command line and Python take them.
    pub const NAMES: [&'static str; 4] = ["windows", "closed-loop", "both", "law"];

    /// The cost of that name (one of [`CostKind::NAMES`]), the windows of `window_secs` where it
    /// has them (positive, finite).
    pub fn named(name: &str, window_secs: f64) -> Result<CostKind> {
        let cost = match name {
            "windows" => CostKind::Windows(window_secs),
            "closed-loop" => CostKind::ClosedLoop,
            "both" => CostKind::Both(window_secs),
            "law" => CostKind::Law,
            other => {
                let reason = format!("expected one of {}", CostKind::NAMES.join(", "));
                return Err(StudyError::Value { option: "cost", value: format!("{other:?}"), reason });
            }
        };
        if matches!(cost, CostKind::Windows(_) | CostKind::Both(_)) && !(window_secs.is_finite() && window_secs > 0.0) {
            let reason = "must be a positive number".into();
            return Err(StudyError::Value { option: "window_secs", value: window_secs.to_string(), reason });
        }
        Ok(cost)
    }
}

/// The angle the controller used, its command and the strain gauge's reading (where the scenario
/// has one), at every sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Traces {
    /// The hub angle the controller used (rad).
    pub angle: Vec<f64>,
    /// The command.
    pub u: Vec<f64>,
    /// The link deflection the gauge read (rad), with a gauge.
    pub deflection: Option<Vec<f64>>,
}

impl Recorder for Traces {
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        self.angle.push(s.command.terms.estimates.theta_rad);
        self.u.push(s.command.u);
        if let Some(alpha) = s.sensors.link_deflection_rad {
            self.deflection.get_or_insert_with(Vec::new).push(alpha);
        }
        Ok(())
    }

    fn reads_truth(&self) -> bool {
        false
    }
}

/// Simulates target `t` closed loop (or, for an open-loop scenario, playing its command) with the
/// overrides; returns the angles the controller saw, its commands and the gauge's readings, at the
/// log's sample times.
pub fn simulate(t: &Target, overrides: &[Override]) -> Result<Traces> {
    let mut loaded = t.loaded(overrides)?;
    loaded.scenario.duration_secs = f64::INFINITY;
    loaded.replay(&t.log.time_s);
    // The run plays this log (an open-loop scenario's command) and is compared with it.
    loaded.replayed_log = Some((t.log_file.clone(), std::sync::Arc::clone(&t.log)));
    let n = t.log.len();
    let mut rec = Traces { angle: Vec::with_capacity(n), u: Vec::with_capacity(n), deflection: None };
    run(&loaded, &mut [&mut rec], Hooks::default())?;
    Ok(rec)
}

/// The rig's own filter on the simulated encoder, and the logged command in place of the law: the
/// plant alone, seen the way the log saw it.
struct LoggedCommand {
    u: Vec<f64>,
    k: usize,
    hub: AngleFilter,
    accel: LowPass<f64>,
    last_us: Option<u64>,
}

impl Controller<f64> for LoggedCommand {
    fn step(&mut self, m: &Measurement<f64>, _r: &Reference<f64>) -> Command<f64> {
        let dt = self.last_us.map_or(0.0, |l| m.timestamp_us.saturating_sub(l) as f64 * 1e-6);
        self.last_us = Some(m.timestamp_us);
        let theta = self.hub.update(m.hub_angle_rad, m.timestamp_us, dt);
        let accel = self.accel.update(m.tip_accel_mps2, dt);
        let u = self.u.get(self.k).copied().unwrap_or(0.0);
        self.k += 1;
        let estimates = Estimates { dt_secs: dt, theta_rad: theta, tip_accel_mps2: accel, ..Estimates::default() };
        Command::bare(u, estimates)
    }

    fn reset(&mut self) {
        self.k = 0;
        self.last_us = None;
    }
}

/// Link modes above this are left out of the link's state at a window's start (Hz).
const ELASTIC_MAX_HZ: f64 = 60.0;

/// A hub rate estimated from the log below this is taken as rest (rad/s).
const STILL_RADPS: f64 = 0.02;

/// The plant driven by the logged command, window by window.
struct WindowRuns {
    /// The rig's filter on the angle (s), as the scenario gives it.
    tau: f64,
    /// Per window its first sample and the simulated filtered hub angles.
    runs: Vec<(usize, Vec<f64>)>,
}

/// The filtered hub angle of the plant driven by the logged command, window by window.
fn window_runs(t: &Target, overrides: &[Override], span: Span, secs: f64) -> Result<WindowRuns> {
    let base = t.loaded(overrides)?;
    // The rig's hub and accelerometer filters and its link, from the scenario's estimator.
    let est = *base.scenario.controller.estimator();
    let filter = RigFilter::of(&est);
    let (tau, tau_a, link) = (filter.tau_secs(), est.accel_filter_secs, est.link_length_m);
    // The link's state at each window's start, from its response to the logged hub motion since the
    // log began (at rest): a smoother of sorts that needs no friction or drive parameter.
    let theta_ddot: Vec<f64> = t.angle_derivatives().iter().map(|(d2, d3)| d2 + tau * d3).collect();
    let elastic = LumpedModel::from_model(&base.model).elastic_response(&t.log.time_s, &theta_ddot, ELASTIC_MAX_HZ);
    let mut out = Vec::new();
    for (i0, i1) in windows(t, span, secs) {
        let mut l = base.clone();
        l.scenario.duration_secs = f64::INFINITY;
        l.replay(&t.log.time_s[i0..i1]);
        let (d1, d2) = t.angle_slope_curvature(i0);
        // The commands logged before the window that act in it, the loop's latency after they
        // were sampled; the one in effect at its start.
        let latency = l.scenario.timing.latency_secs;
        let t_start = t.log.time_s[i0];
        let acting_at = |j: usize| t.log.time_s[j] + latency - t_start;
        let first_pending = (0..i0).rev().take_while(|&j| acting_at(j) > 0.0).last().unwrap_or(i0);
        let held = if first_pending > 0 { t.log.command_u[first_pending - 1] } else { 0.0 };
        let pending = (first_pending..i0).map(|j| (acting_at(j), t.log.command_u[j])).collect();
        // A hub the log shows at rest starts stuck: the slope of a settling filter output and its
        // curvature cancel only to within the log's resolution.
        let rate = d1 + tau * d2;
        let rate = if rate.abs() < STILL_RADPS { 0.0 } else { rate };
        l.start = Some(Start {
            hub_angle_rad: t.log.hub_angle_rad[i0] + tau * d1,
            hub_rate_radps: rate,
            u: held,
            pending,
            elastic: Some(elastic[i0].clone()),
        });
        let mut c = LoggedCommand {
            u: t.log.command_u[i0..i1].to_vec(),
            k: 0,
            hub: filter.settled(t.log.hub_angle_rad[i0], t.log.time_s[i0] - t.log.time_s[0]),
            accel: LowPass::settled(tau_a, t.log.tip_accel_mps2(i0, link).unwrap_or(0.0)),
            last_us: None,
        };
        let mut rec = Traces { angle: Vec::with_capacity(i1 - i0), ..Traces::default() };
        run_with::<f64>(&l, &mut c, &mut [&mut rec], Hooks::default())?;
        out.push((i0, rec.angle));
    }
    Ok(WindowRuns { tau, runs: out })
}

/// The simulated and logged filtered hub angles of every sample the windows score. The hub angle at
/// a window's start is known only as well as the logged filter output and its slope tell it, and an
/// error there stays as an offset, reaching the filtered angle as `e (1 - exp(-t / tau))`; that term
/// is fitted per window in closed form and taken out of the simulated angle (the window's start
/// angle is a nuisance parameter fitted with it).
pub(super) fn simulate_windows(
    t: &Target,
    overrides: &[Override],
    span: Span,
    secs: f64,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let WindowRuns { tau, runs } = window_runs(t, overrides, span, secs)?;
    let (mut sim, mut log) = (Vec::new(), Vec::new());
    for (i0, a) in runs {
        let l = &t.log.hub_angle_rad[i0..i0 + a.len()];
        let g: Vec<f64> = (0..a.len())
            .map(|j| {
                let dt = t.log.time_s[i0 + j] - t.log.time_s[i0];
                if tau > 0.0 {
                    1.0 - (-dt / tau).exp()
                } else {
                    1.0
                }
            })
            .collect();
        let gg: f64 = g.iter().map(|x| x * x).sum();
        let offset =
            if gg > 0.0 { a.iter().zip(l).zip(&g).map(|((s, l), g)| (s - l) * g).sum::<f64>() / gg } else { 0.0 };
        log.extend_from_slice(l);
        sim.extend(a.iter().zip(&g).map(|(s, g)| s - offset * g));
    }
    Ok((sim, log))
}

/// The plant driven by the logged command, window by window, as CSV: per sample the log's time,
/// the window's number, the logged and simulated filtered hub angle, and the logged command.
pub fn window_residuals(t: &Target, overrides: &[Override], secs: f64) -> Result<String> {
    let mut out = String::from("time_s,window,theta_log_rad,theta_sim_rad,u\n");
    for (w, (i0, sim)) in window_runs(t, overrides, Span::ALL, secs)?.runs.into_iter().enumerate() {
        for (j, s) in sim.iter().enumerate() {
            let i = i0 + j;
            out += &format!("{},{w},{},{s},{}\n", t.log.time_s[i], t.log.hub_angle_rad[i], t.log.command_u[i]);
        }
    }
    Ok(out)
}

pub(super) fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return f64::INFINITY;
    }
    (a.iter().zip(b).take(n).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n as f64).sqrt()
}

pub(super) fn spread(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt().max(1e-12)
}

/// The closed-loop trace error of one target over `span`: hub-angle RMS difference over the
/// logged angle's spread plus control RMS difference over the logged control's spread, plus, where
/// the log has a link deflection and the scenario a gauge, `deflection_weight` times the
/// deflection's RMS difference over the logged deflection's spread. The angle alone is piecewise constant in the parameters (the encoder
/// quantises it); the control adds the many small changes a simplex needs to move (an open-loop
/// run plays the logged command, so there it adds nothing). Each term is relative to its own
/// spread, so the hub and the link weigh alike whatever their units and amplitudes.
pub(super) fn closed_loop_error(t: &Target, sim: &Traces, span: Span, deflection_weight: f64) -> f64 {
    let idx: Vec<usize> = in_span(t, span).into_iter().filter(|&i| i < sim.angle.len()).collect();
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let (a, la, s, ls) = (pick(&sim.angle), pick(&t.log.hub_angle_rad), pick(&sim.u), pick(&t.log.command_u));
    let link = match (&sim.deflection, &t.log.link_deflection_rad) {
        (Some(d), Some(ld)) if d.len() >= sim.angle.len() && deflection_weight > 0.0 => {
            let (d, ld) = (pick(d), pick(ld));
            deflection_weight * rms_diff(&d, &ld) / spread(&ld)
        }
        _ => 0.0,
    };
    rms_diff(&a, &la) / spread(&la) + rms_diff(&s, &ls) / spread(&ls) + link
}

/// The spectral term of the closed-loop cost: how far the simulated command's chatter spectrum is
/// from the logged one over `span` ([`crate::closed_loop::metrics::chatter`], each on the log's own
/// clock; [`spectral_distance`]). `None` where the log's span is too short to have a spectrum.
pub fn spectral_error(t: &Target, sim_u: &[f64], span: Span) -> Option<f64> {
    let log = t.log_chatter(span)?;
    let n = sim_u.len().min(t.log.len());
    Some(spectral_distance(&log, chatter(&t.log.time_s[..n], &sim_u[..n], span).as_ref()))
}

/// The RMS over the bins from 5 to 60 Hz of the natural logarithm of two chatter densities' ratio,
/// simulated over logged, plus their peak frequencies' relative difference `|f_sim / f_log - 1|`.
/// A simulation without chatter (its density below a millionth of the log's mean in the band)
/// counts as that floor; one without a spectrum (too short), or on other bins, is infinitely far.
pub fn spectral_distance(log: &Chatter, sim: Option<&Chatter>) -> f64 {
    let Some(sim) = sim else { return f64::INFINITY };
    let band: Vec<usize> = (0..log.psd.len().min(sim.psd.len()))
        .filter(|&k| log.freq_hz[k] >= CHATTER_BAND_HZ.0 && log.freq_hz[k] <= CHATTER_BAND_HZ.1)
        .collect();
    if band.is_empty() || sim.freq_hz.len() != log.freq_hz.len() {
        return f64::INFINITY;
    }
    let floor = 1e-6 * band.iter().map(|&k| log.psd[k]).sum::<f64>() / band.len() as f64;
    let ms = band.iter().map(|&k| ((sim.psd[k] + floor) / (log.psd[k] + floor)).ln().powi(2)).sum::<f64>()
        / band.len() as f64;
    ms.sqrt() + (sim.peak_hz / log.peak_hz - 1.0).abs()
}

/// What a target's cost compares: the search's options that shape it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Scoring {
    /// The cost.
    pub cost: CostKind,
    /// The part of the log it sees.
    pub span: Span,
    /// The link deflection's weight in the closed-loop costs.
    pub deflection_weight: f64,
    /// The spectral term's weight in the closed-loop costs.
    pub spectral_weight: f64,
    /// The part of the log the spectral term compares; `span` when `None`.
    pub chatter_span: Option<Span>,
}

/// The cost of one target with the overrides, as `options` ask: its cost over its span, the
/// deflection's weight, and the spectral term's weight over the chatter span.
pub(super) fn target_cost(t: &Target, o: &[Override], options: &Scoring) -> Result<f64> {
    let (cost, span, deflection_weight) = (options.cost, options.span, options.deflection_weight);
    let spectral = |sim: &Traces| -> f64 {
        if options.spectral_weight > 0.0 {
            let span = options.chatter_span.unwrap_or(span);
            options.spectral_weight * spectral_error(t, &sim.u, span).unwrap_or(0.0)
        } else {
            0.0
        }
    };
    Ok(match cost {
        CostKind::Windows(secs) => {
            let (s, l) = simulate_windows(t, o, span, secs)?;
            rms_diff(&s, &l)
        }
        CostKind::ClosedLoop => {
            let sim = simulate(t, o)?;
            closed_loop_error(t, &sim, span, deflection_weight) + spectral(&sim)
        }
        CostKind::Both(secs) => {
            let sim = simulate(t, o)?;
            let (s, l) = simulate_windows(t, o, span, secs)?;
            closed_loop_error(t, &sim, span, deflection_weight) + rms_diff(&s, &l) / spread(&l) + spectral(&sim)
        }
        CostKind::Law => {
            let u = law_commands(t, o)?;
            let idx = in_span(t, span);
            let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
            let (s, l) = (pick(&u), pick(&t.log.command_u));
            rms_diff(&s, &l) / spread(&l)
        }
    })
}
