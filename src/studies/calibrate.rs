//! Calibration: fit plant parameters to logged experiments, and predict the ones held out.
//!
//! Each target is a scenario (the rig and the controller as logged) and a log (10-column format or
//! a run MCAP). Two costs compare a candidate with the logs:
//!
//! - **windows** (the default): the plant alone. The log is cut into windows (0.5 s by default);
//!   each is simulated driven by the *logged* command at the logged sample times, restarted from the
//!   hub state the log implies at its start, and its filtered hub angle is compared with the logged
//!   one. The controller is out of the loop, so the cost is as smooth as the plant: a stick-slip
//!   branch change or the intelligent run's bistability moves one window, not the rest of the run.
//!   The logged angle is the rig's encoder angle after a first-order filter of time constant
//!   `tau` (`controller.estimator.hub_filter_secs`), so the hub at a window's start is
//!   `theta = theta_f + tau theta_f'` and its rate `theta_f' + tau theta_f''`, the derivatives of
//!   the logged angle from a local quadratic fit (8 ms either side); the simulated filter starts at
//!   the logged `theta_f`, the link straight, the drive settled at the command held.
//! - **closed loop**: the whole experiment replayed with the logged controller at the logged
//!   sample times: the RMS difference of the hub angle the controller used over its spread, plus
//!   that of the command over its spread.
//!
//! Parameters are searched in `[0, 1]^n` (each mapped linearly onto its bounds, outside them a
//! quadratic penalty). The search is a multi-start: argmin's Nelder-Mead from the centre of the box
//! and from Halton points over it, in parallel, each within its share of the evaluations; the best
//! end point is polished by a second simplex. The report says how many starts ended in the best
//! basin (within 2% of the best cost) and how far apart their fitted values are.
//!
//! Identifiability: at the optimum the Hessian H of the cost in the normalised parameters is taken
//! by central differences. With the others re-fitted, parameter i can move by
//! `sqrt(2 dJ (H^-1)_ii)` before the cost rises by dJ = 10% of its final value; relative to the
//! fitted value, above 10% the parameter is reported *not identifiable* (it trades off against the
//! others, or barely matters). Both 10% are conventions of this tool, stated so they can be judged.
//!
//! Validation: held-out experiments are run closed loop with the fitted values and compared with
//! their logs (trace error, ITAE); and, over the fitted parameters' uncertainty (draws from a normal
//! distribution with covariance `2 dJ H^-1`, the same 10% convention), the spread of their ITAE, so a
//! bistable experiment shows how often its logged branch comes out instead of one trace.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use flexlink_controller::estimators::LowPass;
use flexlink_controller::{Command, Controller, Estimates, Measurement, Reference, Status, Terms};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::closed_loop::controllers::build_controller;
use crate::closed_loop::interrupt::Interrupt;
use crate::closed_loop::overrides::apply;
use crate::closed_loop::run::{run, run_with, Hooks};
use crate::closed_loop::runlog::RunLog;
use crate::closed_loop::sample::{LoopSample, Recorder};
use crate::closed_loop::scenario::{Loaded, Start};
use crate::io::runlog::read_run;
use crate::io::scenario_file::{from_text, from_text_without_replay};
use crate::plant::lumped::LumpedModel;

/// A parameter to fit: a dotted scenario key and its bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParam {
    /// Dotted key.
    pub key: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl FitParam {
    /// Parses `key=lo..hi`.
    pub fn parse(s: &str) -> Result<FitParam> {
        let (key, range) = s.split_once('=').with_context(|| format!("--fit {s:?}: expected key=lo..hi"))?;
        let (lo, hi) = range.split_once("..").with_context(|| format!("--fit {s:?}: expected key=lo..hi"))?;
        let (lo, hi): (f64, f64) = (
            lo.trim().parse().with_context(|| format!("--fit {s:?}: lo"))?,
            hi.trim().parse().with_context(|| format!("--fit {s:?}: hi"))?,
        );
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            bail!("--fit {s:?}: need finite lo < hi");
        }
        Ok(FitParam { key: key.trim().to_string(), lo, hi })
    }

    fn value(&self, x: f64) -> f64 {
        self.lo + x.clamp(0.0, 1.0) * (self.hi - self.lo)
    }

    fn normalised(&self, v: f64) -> f64 {
        (v - self.lo) / (self.hi - self.lo)
    }
}

/// A time range of a log, in its own seconds from its first sample: `FROM..TO`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Start (s).
    pub from_secs: f64,
    /// End (s).
    pub to_secs: f64,
}

impl Span {
    /// Parses `from..to` (either side may be left out: `..6`, `6..`).
    pub fn parse(s: &str, flag: &str) -> Result<Span> {
        let (a, b) = s.split_once("..").with_context(|| format!("{flag} {s:?}: expected FROM..TO (s)"))?;
        let num = |x: &str, d: f64| -> Result<f64> {
            if x.trim().is_empty() {
                Ok(d)
            } else {
                x.trim().parse().with_context(|| format!("{flag} {s:?}: {x:?} is not a number"))
            }
        };
        let span = Span { from_secs: num(a, 0.0)?, to_secs: num(b, f64::INFINITY)? };
        if !(span.from_secs >= 0.0 && span.from_secs < span.to_secs) {
            bail!("{flag} {s:?}: need 0 <= FROM < TO");
        }
        Ok(span)
    }

    /// The whole log.
    pub const ALL: Span = Span { from_secs: 0.0, to_secs: f64::INFINITY };

    fn contains(&self, t_from_start: f64) -> bool {
        t_from_start >= self.from_secs && t_from_start < self.to_secs
    }
}

/// One logged experiment and the scenario that describes it.
#[derive(Clone, Debug)]
pub struct Target {
    /// The scenario file (its folder resolves the model).
    pub scenario: PathBuf,
    /// Its text.
    pub text: String,
    /// The log.
    pub log: RunLog,
    /// The log file, for reports.
    pub log_file: PathBuf,
    /// Overrides applied to the scenario before the fitted values (e.g. `physics.backend`).
    pub fixed: Vec<(String, String)>,
    /// The logged angle's second and third derivatives at every sample, from the log alone
    /// (formed on first use, then shared by every evaluation of the windows cost).
    angle_derivatives: std::sync::OnceLock<Vec<(f64, f64)>>,
}

impl Target {
    /// Reads a scenario and a log; the scenario is checked whole here, once (its own
    /// `timing.replay_log` included, though every run of the fit replays the target's log).
    pub fn load(scenario: &Path, log: &Path) -> Result<Target> {
        let text = std::fs::read_to_string(scenario).with_context(|| format!("reading {}", scenario.display()))?;
        from_text(&text, scenario, scenario.parent().unwrap_or(Path::new(".")))?;
        Ok(Target {
            scenario: scenario.to_path_buf(),
            text,
            log: read_run(log)?,
            log_file: log.to_path_buf(),
            fixed: Vec::new(),
            angle_derivatives: std::sync::OnceLock::new(),
        })
    }

    /// Parses `SCENARIO,LOG`.
    pub fn parse(s: &str, flag: &str) -> Result<Target> {
        let (sc, log) = s.split_once(',').with_context(|| format!("{flag} {s:?}: expected SCENARIO,LOG"))?;
        Target::load(Path::new(sc.trim()), Path::new(log.trim()))
    }

    fn loaded(&self, overrides: &[(String, String)]) -> Result<Loaded> {
        let text = apply(&apply(&self.text, &self.fixed)?, overrides)?;
        let dir = self.scenario.parent().unwrap_or(Path::new("."));
        // The fit replays the target's log itself: the scenario's own replay_log is not read again.
        Ok(from_text_without_replay(&text, &self.scenario, dir)?)
    }

    fn t0(&self) -> f64 {
        self.log.t[0]
    }

    /// Second and third derivatives of the logged angle at each sample (a cubic over 15 ms either
    /// side).
    fn angle_derivatives(&self) -> &[(f64, f64)] {
        self.angle_derivatives.get_or_init(|| {
            (0..self.log.t.len())
                .map(|i| {
                    let [_, _, d2, d3] = local_derivatives::<4>(&self.log.t, &self.log.theta, i, 0.015, 6);
                    (d2, d3)
                })
                .collect()
        })
    }
}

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

/// How to fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The cost.
    pub cost: CostKind,
    /// Starts of the multi-start search (the centre of the box is one of them).
    pub starts: usize,
    /// Most cost evaluations for the search, all starts together.
    pub max_evals: usize,
    /// Wall-time budget of the search (s).
    pub budget_secs: f64,
    /// The part of each log the fit sees.
    pub fit_span: Span,
    /// The part of each held-out log the prediction is scored on.
    pub validate_span: Span,
    /// Draws over the fitted uncertainty for each held-out experiment (0: none).
    pub draws: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            cost: CostKind::Windows(0.5),
            starts: 8,
            max_evals: 1200,
            budget_secs: 600.0,
            fit_span: Span::ALL,
            validate_span: Span::ALL,
            draws: 32,
        }
    }
}

/// How one simulation compares with its log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TargetFit {
    /// The log.
    pub log: String,
    /// RMS of the hub-angle difference, simulated vs logged, closed loop (rad).
    pub hub_angle_rms_rad: f64,
    /// RMS of the command difference, closed loop.
    pub u_rms: f64,
    /// The same hub-angle RMS, the plant alone driven by the logged command in windows (rad).
    pub windows_hub_angle_rms_rad: f64,
    /// ITAE of the simulation (from the angle the controller saw, as the log has it).
    pub itae_sim: f64,
    /// ITAE of the log.
    pub itae_log: f64,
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
    /// 10%, 50% and 90% points of the ITAE (as logged) over the draws.
    pub itae_p10: f64,
    /// Median ITAE.
    pub itae_p50: f64,
    /// 90% point.
    pub itae_p90: f64,
    /// The same points of the closed-loop hub-angle RMS against the log (rad).
    pub hub_angle_rms_p10_rad: f64,
    /// Median.
    pub hub_angle_rms_p50_rad: f64,
    /// 90% point.
    pub hub_angle_rms_p90_rad: f64,
    /// Draws whose ITAE is within 20% of the logged one.
    pub within_20pct: usize,
}

/// One start of the multi-start search.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StartResult {
    /// Where it started (fitted-parameter values).
    pub from: Vec<f64>,
    /// Where it ended.
    pub to: Vec<f64>,
    /// Its final cost.
    pub cost: f64,
}

/// The result of a calibration.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// Fitted values, in the order given.
    pub params: Vec<(String, f64)>,
    /// Per parameter: identifiable from these logs.
    pub identifiable: Vec<bool>,
    /// Curvature of the cost along each normalised parameter (diagonal of the Hessian).
    pub curvature: Vec<f64>,
    /// How far each parameter can move (relative to its value), the others re-fitted, before the
    /// cost rises by 10%: `sqrt(2 dJ (H^-1)_ii)`. Above 0.1 the parameter is not identifiable.
    pub relative_uncertainty: Vec<f64>,
    /// The combination of the felt parameters the logs determine least: a unit vector over the
    /// parameters in relative changes (0 for those not felt), from the Hessian's smallest
    /// eigenvalue. Parameters that trade off against each other show up here together.
    pub weakest_combination: Vec<f64>,
    /// How far the parameters can move along that combination (relative, the norm of the move)
    /// before the cost rises by 10%; infinite if the Hessian is not positive there.
    pub weakest_uncertainty: f64,
    /// Final cost.
    pub cost: f64,
    /// The starts of the search, in order.
    pub starts: Vec<StartResult>,
    /// Starts that ended within 2% of the best start's cost.
    pub starts_in_best_basin: usize,
    /// Per parameter, the range of the fitted values over those starts, relative to the best.
    pub basin_spread: Vec<(f64, f64)>,
    /// The fitted targets, over the part of their logs the fit saw.
    pub targets: Vec<TargetFit>,
    /// The held-out experiments, with the fitted values.
    pub validations: Vec<TargetFit>,
    /// The held-out experiments over the fitted uncertainty (in the order of `validations`).
    pub spreads: Vec<Option<Spread>>,
    /// Cost evaluations used (search and Hessian).
    pub evaluations: usize,
    /// Wall time (s).
    pub wall_secs: f64,
}

struct Traces {
    angle: Vec<f64>,
    u: Vec<f64>,
}

impl Recorder for Traces {
    fn record(&mut self, s: &LoopSample) -> anyhow::Result<()> {
        self.angle.push(s.command.terms.estimates.theta_rad);
        self.u.push(s.command.u);
        Ok(())
    }

    fn reads_truth(&self) -> bool {
        false
    }
}

/// Simulates target `t` closed loop with the overrides; returns the angles the controller saw and
/// its commands, at the log's sample times.
pub fn simulate(t: &Target, overrides: &[(String, String)]) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut loaded = t.loaded(overrides)?;
    loaded.scenario.duration_secs = f64::INFINITY;
    loaded.replay(&t.log.t);
    let mut rec = Traces { angle: Vec::with_capacity(t.log.t.len()), u: Vec::with_capacity(t.log.t.len()) };
    run(&loaded, &mut [&mut rec], Hooks::default())?;
    Ok((rec.angle, rec.u))
}

/// The law alone on a log: the scenario's controller (with the overrides, in f64) fed the log's own
/// angle and tip acceleration at its sample times. Those are the inputs after the rig's filters, so
/// the scenario's input filters (`hub_filter_secs`, `accel_filter_secs`) are taken out. Returns the
/// law's command at each logged sample.
pub fn law_commands(t: &Target, overrides: &[(String, String)]) -> Result<Vec<f64>> {
    let loaded = t.loaded(overrides)?;
    let mut spec = loaded.scenario.controller;
    let estimator = spec.estimator_mut();
    estimator.hub_filter_secs = 0.0;
    estimator.accel_filter_secs = 0.0;
    let mut c = build_controller::<f64>(&spec).map_err(|e| anyhow::anyhow!("{}: {e}", t.scenario.display()))?;
    let t0 = t.t0();
    Ok((0..t.log.t.len())
        .map(|i| {
            let time = t.log.t[i] - t0;
            let m = Measurement {
                timestamp_us: (time * 1e6).round() as u64,
                hub_angle_rad: t.log.theta[i],
                tip_accel_mps2: t.log.tip_accel[i],
            };
            c.step(&m, &loaded.scenario.reference.sample::<f64>(time)).u
        })
        .collect())
}

/// The rig's own filter on the simulated encoder, and the logged command in place of the law: the
/// plant alone, seen the way the log saw it.
struct LoggedCommand {
    u: Vec<f64>,
    k: usize,
    hub: LowPass<f64>,
    accel: LowPass<f64>,
    last_us: Option<u64>,
}

impl Controller<f64> for LoggedCommand {
    fn step(&mut self, m: &Measurement<f64>, _r: &Reference<f64>) -> Command<f64> {
        let dt = self.last_us.map_or(0.0, |l| m.timestamp_us.saturating_sub(l) as f64 * 1e-6);
        self.last_us = Some(m.timestamp_us);
        let theta = self.hub.update(m.hub_angle_rad, dt);
        let accel = self.accel.update(m.tip_accel_mps2, dt);
        let u = self.u.get(self.k).copied().unwrap_or(0.0);
        self.k += 1;
        let estimates = Estimates { dt_secs: dt, theta_rad: theta, tip_accel_mps2: accel, ..Estimates::default() };
        Command {
            u,
            u_unlimited: u,
            saturated: false,
            status: Status::Ok,
            terms: Terms { estimates, ..Terms::default() },
        }
    }

    fn reset(&mut self) {
        self.k = 0;
        self.last_us = None;
    }
}

/// The rig's hub filter and accelerometer filter time constants and link length, from the
/// scenario's controller.
fn filters(loaded: &Loaded) -> (f64, f64, f64) {
    let p = loaded.scenario.controller.estimator();
    (p.hub_filter_secs, p.accel_filter_secs, p.link_length_m)
}

/// Derivatives 1 to `D - 1` of the logged angle at sample `i` from a least-squares polynomial of
/// degree `D - 1` over the samples within `half_secs` either side; zeros where fewer than
/// `min_samples` fall there or the fit is singular.
fn local_derivatives<const D: usize>(t: &[f64], y: &[f64], i: usize, half_secs: f64, min_samples: usize) -> [f64; D] {
    let (lo, hi) = (t[i] - half_secs, t[i] + half_secs);
    let (a, b) = (t.partition_point(|&x| x < lo), t.partition_point(|&x| x <= hi));
    // Normal equations of y = sum c_j s^j, s = t - t_i.
    let mut m = nalgebra::SMatrix::<f64, D, D>::zeros();
    let mut r = nalgebra::SVector::<f64, D>::zeros();
    for k in a..b {
        let s = t[k] - t[i];
        let mut p = nalgebra::SVector::<f64, D>::zeros();
        let mut sj = 1.0;
        for j in 0..D {
            p[j] = sj;
            sj *= s;
        }
        m += p * p.transpose();
        r += p * y[k];
    }
    let mut out = [0.0; D];
    if let Some(inv) = m.try_inverse().filter(|_| b - a >= min_samples) {
        let c = inv * r;
        let mut factorial = 1.0;
        for j in 1..D {
            factorial *= j as f64;
            out[j] = factorial * c[j];
        }
    }
    out
}

/// Slope and curvature of the logged angle at sample `i` (a quadratic over 8 ms either side).
fn local_slope_curvature(t: &[f64], y: &[f64], i: usize) -> (f64, f64) {
    let [_, d1, d2] = local_derivatives::<3>(t, y, i, 0.008, 4);
    (d1, d2)
}

/// Link modes above this are left out of the link's state at a window's start (Hz).
const ELASTIC_MAX_HZ: f64 = 60.0;

/// A hub rate estimated from the log below this is taken as rest (rad/s).
const STILL_RADPS: f64 = 0.02;

/// The windows of a log within `span`: `[i0, i1)` sample ranges of about `secs` each.
fn windows(t: &Target, span: Span, secs: f64) -> Vec<(usize, usize)> {
    let t0 = t.t0();
    let idx: Vec<usize> = (0..t.log.t.len()).filter(|&i| span.contains(t.log.t[i] - t0)).collect();
    let mut out = Vec::new();
    let mut start = match idx.first() {
        Some(&i) => i,
        None => return out,
    };
    for w in idx.windows(2) {
        let (i, next) = (w[0], w[1]);
        if t.log.t[next] - t.log.t[start] >= secs || next != i + 1 {
            out.push((start, i + 1));
            start = next;
        }
    }
    if let Some(&last) = idx.last() {
        if last + 1 - start >= 8 {
            out.push((start, last + 1));
        }
    }
    out
}

/// The plant driven by the logged command, window by window.
struct WindowRuns {
    /// The rig's filter on the angle (s), as the scenario gives it.
    tau: f64,
    /// Per window its first sample and the simulated filtered hub angles.
    runs: Vec<(usize, Vec<f64>)>,
}

/// The filtered hub angle of the plant driven by the logged command, window by window.
fn window_runs(t: &Target, overrides: &[(String, String)], span: Span, secs: f64) -> Result<WindowRuns> {
    let base = t.loaded(overrides)?;
    let (tau, tau_a, link) = filters(&base);
    // The link's state at each window's start, from its response to the logged hub motion since the
    // log began (at rest): a smoother of sorts that needs no friction or drive parameter.
    let theta_ddot: Vec<f64> = t.angle_derivatives().iter().map(|(d2, d3)| d2 + tau * d3).collect();
    let elastic = LumpedModel::from_model(&base.model).elastic_response(&t.log.t, &theta_ddot, ELASTIC_MAX_HZ);
    let mut out = Vec::new();
    for (i0, i1) in windows(t, span, secs) {
        let mut l = base.clone();
        l.scenario.duration_secs = f64::INFINITY;
        l.replay(&t.log.t[i0..i1]);
        let (d1, d2) = local_slope_curvature(&t.log.t, &t.log.theta, i0);
        // The commands logged before the window that act in it, the loop's latency after they
        // were sampled; the one in effect at its start.
        let latency = l.scenario.timing.latency_secs;
        let t_start = t.log.t[i0];
        let acting_at = |j: usize| t.log.t[j] + latency - t_start;
        let first_pending = (0..i0).rev().take_while(|&j| acting_at(j) > 0.0).last().unwrap_or(i0);
        let held = if first_pending > 0 { t.log.u[first_pending - 1] } else { 0.0 };
        let pending = (first_pending..i0).map(|j| (acting_at(j), t.log.u[j])).collect();
        // A hub the log shows at rest starts stuck: the slope of a settling filter output and its
        // curvature cancel only to within the log's resolution.
        let rate = d1 + tau * d2;
        let rate = if rate.abs() < STILL_RADPS { 0.0 } else { rate };
        l.start = Some(Start {
            hub_angle_rad: t.log.theta[i0] + tau * d1,
            hub_rate_radps: rate,
            u: held,
            pending,
            elastic: Some(elastic[i0].clone()),
        });
        let mut c = LoggedCommand {
            u: t.log.u[i0..i1].to_vec(),
            k: 0,
            hub: LowPass::settled(tau, t.log.theta[i0]),
            accel: LowPass::settled(tau_a, t.log.tip_accel[i0] * link),
            last_us: None,
        };
        let mut rec = Traces { angle: Vec::with_capacity(i1 - i0), u: Vec::new() };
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
fn simulate_windows(t: &Target, overrides: &[(String, String)], span: Span, secs: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    let WindowRuns { tau, runs } = window_runs(t, overrides, span, secs)?;
    let (mut sim, mut log) = (Vec::new(), Vec::new());
    for (i0, a) in runs {
        let l = &t.log.theta[i0..i0 + a.len()];
        let g: Vec<f64> = (0..a.len())
            .map(|j| {
                let dt = t.log.t[i0 + j] - t.log.t[i0];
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
pub fn window_residuals(t: &Target, overrides: &[(String, String)], secs: f64) -> Result<String> {
    let mut out = String::from("time_s,window,theta_log_rad,theta_sim_rad,u\n");
    for (w, (i0, sim)) in window_runs(t, overrides, Span::ALL, secs)?.runs.into_iter().enumerate() {
        for (j, s) in sim.iter().enumerate() {
            let i = i0 + j;
            out += &format!("{},{w},{},{s},{}\n", t.log.t[i], t.log.theta[i], t.log.u[i]);
        }
    }
    Ok(out)
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return f64::INFINITY;
    }
    (a.iter().zip(b).take(n).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n as f64).sqrt()
}

fn spread(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt().max(1e-12)
}

/// Indices of the log within `span`.
fn in_span(t: &Target, span: Span) -> Vec<usize> {
    let t0 = t.t0();
    (0..t.log.t.len()).filter(|&i| span.contains(t.log.t[i] - t0)).collect()
}

/// The closed-loop trace error of one target over `span`: hub-angle RMS difference over the
/// logged angle's spread plus control RMS difference over the logged control's spread. The angle
/// alone is piecewise constant in the parameters (the encoder quantises it); the control adds the
/// many small changes a simplex needs to move.
fn closed_loop_error(t: &Target, angle: &[f64], u: &[f64], span: Span) -> f64 {
    let idx: Vec<usize> = in_span(t, span).into_iter().filter(|&i| i < angle.len()).collect();
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let (a, la, s, ls) = (pick(angle), pick(&t.log.theta), pick(u), pick(&t.log.u));
    rms_diff(&a, &la) / spread(&la) + rms_diff(&s, &ls) / spread(&ls)
}

/// How target `t` fits with `overrides` over `span`: closed loop, and the plant alone in windows.
pub fn assess(t: &Target, overrides: &[(String, String)], span: Span, window_secs: f64) -> Result<TargetFit> {
    let (a, u) = simulate(t, overrides)?;
    let idx: Vec<usize> = in_span(t, span).into_iter().filter(|&i| i < a.len()).collect();
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let (ws, wl) = simulate_windows(t, overrides, span, window_secs)?;
    let sub = |theta: &[f64]| RunLog {
        t: pick(&t.log.t),
        theta_d: pick(&t.log.theta_d),
        theta: theta.to_vec(),
        u: pick(&t.log.u),
        ..RunLog::default()
    };
    let t0 = t.t0();
    let last = idx.last().map_or(0.0, |&i| t.log.t[i] - t0);
    Ok(TargetFit {
        log: t.log_file.display().to_string(),
        hub_angle_rms_rad: rms_diff(&pick(&a), &pick(&t.log.theta)),
        u_rms: rms_diff(&pick(&u), &pick(&t.log.u)),
        windows_hub_angle_rms_rad: rms_diff(&ws, &wl),
        itae_sim: sub(&pick(&a)).itae(),
        itae_log: sub(&pick(&t.log.theta)).itae(),
        from_secs: idx.first().map_or(0.0, |&i| t.log.t[i] - t0),
        to_secs: last,
    })
}

struct Problem<'a> {
    targets: &'a [Target],
    fit: &'a [FitParam],
    options: Options,
    evals: AtomicUsize,
    started: Instant,
    budget_secs: f64,
    tick: &'a (dyn Fn(usize, f64) + Sync),
    interrupt: &'a Interrupt,
}

impl Problem<'_> {
    fn overrides(&self, x: &[f64]) -> Vec<(String, String)> {
        overrides(self.fit, x)
    }

    fn target_cost(&self, t: &Target, o: &[(String, String)]) -> Result<f64> {
        let span = self.options.fit_span;
        Ok(match self.options.cost {
            CostKind::Windows(secs) => {
                let (s, l) = simulate_windows(t, o, span, secs)?;
                rms_diff(&s, &l)
            }
            CostKind::ClosedLoop => {
                let (a, u) = simulate(t, o)?;
                closed_loop_error(t, &a, &u, span)
            }
            CostKind::Both(secs) => {
                let (a, u) = simulate(t, o)?;
                let (s, l) = simulate_windows(t, o, span, secs)?;
                closed_loop_error(t, &a, &u, span) + rms_diff(&s, &l) / spread(&l)
            }
            CostKind::Law => {
                let u = law_commands(t, o)?;
                let idx = in_span(t, span);
                let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
                let (s, l) = (pick(&u), pick(&t.log.u));
                rms_diff(&s, &l) / spread(&l)
            }
        })
    }

    fn eval(&self, x: &[f64]) -> f64 {
        let n = self.evals.fetch_add(1, Ordering::Relaxed) + 1;
        let penalty: f64 = x
            .iter()
            .map(|&v| {
                if v < 0.0 {
                    v * v
                } else if v > 1.0 {
                    (v - 1.0).powi(2)
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            * 1e3;
        let o = self.overrides(x);
        // Targets in parallel; summed in their order, so the cost does not depend on the threads.
        let errors: Vec<f64> = self
            .targets
            .par_iter()
            .map(|t| match self.target_cost(t, &o) {
                Ok(e) if e.is_finite() => e,
                // An invalid combination (e.g. stiction below Coulomb) or a diverged run: a wall.
                _ => 1e3,
            })
            .collect();
        let c = errors.iter().sum::<f64>() / self.targets.len() as f64 + penalty;
        (self.tick)(n, c);
        c
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        if self.started.elapsed().as_secs_f64() > self.budget_secs || self.interrupt.is_requested() {
            // Out of time: a flat high cost makes the simplex stop moving.
            return Ok(1e6);
        }
        Ok(self.eval(x))
    }
}

fn overrides(fit: &[FitParam], x: &[f64]) -> Vec<(String, String)> {
    fit.iter().zip(x).map(|(p, &v)| (p.key.clone(), format!("{:?}", p.value(v)))).collect()
}

fn halton(mut i: u32, b: u32) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// Nelder-Mead from `start` with a simplex of `size` (normalised units), at most `iters` iterations.
fn simplex_search(problem: Problem, start: &[f64], size: f64, iters: u64) -> Result<(Vec<f64>, f64, usize)> {
    let n = start.len();
    let mut simplex = vec![start.to_vec()];
    for i in 0..n {
        let mut p = start.to_vec();
        p[i] = if p[i] + size <= 1.0 { p[i] + size } else { p[i] - size };
        simplex.push(p);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-10)?;
    let res =
        Executor::new(problem, solver).configure(|s| s.max_iters(iters)).run().map_err(|e| anyhow::anyhow!("{e}"))?;
    let best: Vec<f64> = res
        .state()
        .get_best_param()
        .cloned()
        .unwrap_or_else(|| start.to_vec())
        .iter()
        .map(|v| v.clamp(0.0, 1.0))
        .collect();
    let cost = res.state().get_best_cost();
    let evals = res.problem.problem.as_ref().map_or(0, |p| p.evals.load(Ordering::Relaxed));
    Ok((best, cost, evals))
}

/// Fits `fit` to `targets` and predicts `held_out`; `tick(evaluations, cost)` after each
/// evaluation.
pub fn calibrate(
    targets: &[Target],
    fit: &[FitParam],
    held_out: &[Target],
    options: &Options,
    interrupt: &Interrupt,
    tick: &(dyn Fn(usize, f64) + Sync),
) -> Result<Calibration> {
    if fit.is_empty() || targets.is_empty() {
        bail!("nothing to fit: give at least one --fit and one log");
    }
    let started = Instant::now();
    let problem = |budget_secs: f64| Problem {
        targets,
        fit,
        options: *options,
        evals: AtomicUsize::new(0),
        started,
        budget_secs,
        tick,
        interrupt,
    };
    let n = fit.len();
    // The starts: the centre, then Halton points over the box.
    let primes = [2u32, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    let starts: Vec<Vec<f64>> = std::iter::once(vec![0.5; n])
        .chain((1..options.starts.max(1) as u32).map(|k| (0..n).map(|d| halton(k, primes[d % primes.len()])).collect()))
        .collect();
    // Each start's share of the evaluations, a fifth kept for the polish; Nelder-Mead takes about
    // two evaluations an iteration.
    let share = (options.max_evals * 4 / 5 / starts.len()).max(2 * n + 2);
    let runs: Vec<Result<(Vec<f64>, f64, usize)>> =
        starts.par_iter().map(|s| simplex_search(problem(options.budget_secs), s, 0.15, (share / 2) as u64)).collect();
    let mut results = Vec::with_capacity(starts.len());
    let mut search_evals = 0;
    for (s, r) in starts.iter().zip(runs) {
        let (to, cost, evals) = r?;
        search_evals += evals;
        results.push((s.clone(), to, cost));
    }
    if interrupt.is_requested() {
        bail!("the calibration was interrupted during its search");
    }
    let best_start = (0..results.len()).min_by(|&a, &b| results[a].2.total_cmp(&results[b].2)).unwrap_or(0);
    let polish_iters = ((options.max_evals.saturating_sub(search_evals)) / 2).max(n + 1) as u64;
    let (best, _, evals) = simplex_search(problem(options.budget_secs), &results[best_start].1, 0.02, polish_iters)?;
    search_evals += evals;
    // The Hessian and the reports are not cut by the budget.
    let report = problem(f64::INFINITY);
    let curvature = hessian(&report, &best);
    let c0 = curvature.c0;
    // The best basin: the starts that ended within 2% of the best of them (the polish may go
    // deeper from the best one).
    let best_start_cost = results[best_start].2;
    let within: Vec<&(Vec<f64>, Vec<f64>, f64)> =
        results.iter().filter(|r| r.2 <= best_start_cost * 1.02 + 1e-12).collect();
    let basin_spread = (0..n)
        .map(|i| {
            let v = fit[i].value(best[i]).abs().max(1e-12);
            let rel: Vec<f64> = within.iter().map(|r| fit[i].value(r.1[i]) / v - 1.0).collect();
            (rel.iter().copied().fold(f64::INFINITY, f64::min), rel.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        })
        .collect();
    let o = report.overrides(&best);
    let window = match options.cost {
        CostKind::Windows(s) | CostKind::Both(s) => s,
        CostKind::ClosedLoop | CostKind::Law => 0.5,
    };
    let fits = targets.par_iter().map(|t| assess(t, &o, options.fit_span, window)).collect::<Result<Vec<_>>>()?;
    let validations =
        held_out.par_iter().map(|t| assess(t, &o, options.validate_span, window)).collect::<Result<Vec<_>>>()?;
    let spreads = held_out.iter().map(|t| uncertainty_spread(t, fit, &best, &curvature, options.draws)).collect();
    Ok(Calibration {
        params: fit.iter().zip(&best).map(|(p, &x)| (p.key.clone(), p.value(x))).collect(),
        identifiable: curvature.relative_uncertainty.iter().map(|u| *u <= 0.1).collect(),
        curvature: (0..n).map(|i| curvature.h[(i, i)]).collect(),
        relative_uncertainty: curvature.relative_uncertainty.clone(),
        weakest_combination: curvature.weakest_combination.clone(),
        weakest_uncertainty: curvature.weakest_uncertainty,
        cost: c0,
        starts: results
            .iter()
            .map(|(s, to, c)| StartResult {
                from: fit.iter().zip(s).map(|(p, &x)| p.value(x)).collect(),
                to: fit.iter().zip(to).map(|(p, &x)| p.value(x)).collect(),
                cost: *c,
            })
            .collect(),
        starts_in_best_basin: within.len(),
        basin_spread,
        targets: fits,
        validations,
        spreads,
        evaluations: search_evals + report.evals.load(Ordering::Relaxed),
        wall_secs: started.elapsed().as_secs_f64(),
    })
}

/// The Hessian of the cost at `best` and what it says about the parameters.
struct Curvature {
    c0: f64,
    h: nalgebra::DMatrix<f64>,
    /// `2 dJ H^-1` over the felt parameters, in normalised units (indices into the fit).
    covariance: Option<(Vec<usize>, nalgebra::DMatrix<f64>)>,
    relative_uncertainty: Vec<f64>,
    weakest_combination: Vec<f64>,
    weakest_uncertainty: f64,
}

/// Central differences (step 0.05 of each range), every stencil point in parallel.
fn hessian(problem: &Problem, best: &[f64]) -> Curvature {
    let n = best.len();
    let fit = problem.fit;
    let h = 0.05;
    let shifted = |i: usize, di: f64, j: usize, dj: f64| {
        let mut x = best.to_vec();
        x[i] += di;
        x[j] += dj;
        x
    };
    // The centre, then per i the two axial points and per j < i the four diagonal ones.
    let mut stencil = vec![best.to_vec()];
    for i in 0..n {
        stencil.push(shifted(i, h, i, 0.0));
        stencil.push(shifted(i, -h, i, 0.0));
        for j in 0..i {
            for (di, dj) in [(h, h), (h, -h), (-h, h), (-h, -h)] {
                stencil.push(shifted(i, di, j, dj));
            }
        }
    }
    let values: Vec<f64> = stencil.par_iter().map(|x| problem.eval(x)).collect();
    let c0 = values[0];
    let mut next = values[1..].iter().copied();
    let mut take = || next.next().unwrap_or(f64::NAN);
    let mut hess = nalgebra::DMatrix::zeros(n, n);
    for i in 0..n {
        let (p, m) = (take(), take());
        hess[(i, i)] = (p - 2.0 * c0 + m) / (h * h);
        for j in 0..i {
            let (pp, pm, mp, mm) = (take(), take(), take(), take());
            let v = (pp - pm - mp + mm) / (4.0 * h * h);
            hess[(i, j)] = v;
            hess[(j, i)] = v;
        }
    }
    // How far each parameter can move, the others re-fitted, before the cost rises by 10% of its
    // final value: delta_i = sqrt(2 dJ (H^-1)_ii) in normalised units, then relative to the value.
    // Parameters the cost does not feel at all (zero curvature) are unbounded; the others use the
    // inverse of their sub-Hessian.
    let dj = 0.1 * c0.max(1e-12);
    let dmax = (0..n).map(|i| hess[(i, i)].abs()).fold(0.0f64, f64::max);
    let felt: Vec<usize> = (0..n).filter(|&i| hess[(i, i)] > 1e-9 * dmax.max(f64::MIN_POSITIVE)).collect();
    let sub = nalgebra::DMatrix::from_fn(felt.len(), felt.len(), |a, b| hess[(felt[a], felt[b])]);
    let sub_inv = sub.clone().try_inverse();
    let mut relative_uncertainty = vec![f64::INFINITY; n];
    let mut covariance = None;
    if let Some(hi) = &sub_inv {
        for (a, &i) in felt.iter().enumerate() {
            if hi[(a, a)] > 0.0 {
                let v = fit[i].value(best[i]).abs().max(1e-12);
                relative_uncertainty[i] = (2.0 * dj * hi[(a, a)]).sqrt() * (fit[i].hi - fit[i].lo) / v;
            }
        }
        if hi.clone().cholesky().is_some() {
            covariance = Some((felt.clone(), hi * (2.0 * dj)));
        }
    }
    // The same Hessian in relative changes (dx_i = d(value_i) / value_i): H_rel = S H S with
    // S = diag(value_i / range_i); its smallest eigenvalue's vector is the least-determined move.
    let scale: Vec<f64> =
        felt.iter().map(|&i| fit[i].value(best[i]).abs().max(1e-12) / (fit[i].hi - fit[i].lo)).collect();
    let rel = nalgebra::DMatrix::from_fn(felt.len(), felt.len(), |a, b| sub[(a, b)] * scale[a] * scale[b]);
    let mut weakest_combination = vec![0.0; n];
    let mut weakest_uncertainty = f64::INFINITY;
    if !felt.is_empty() {
        let eig = rel.symmetric_eigen();
        let k = (0..felt.len()).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b])).unwrap_or(0);
        let v = eig.eigenvectors.column(k);
        // Sign: largest component positive, so the report reads the same every time.
        let big = (0..v.len()).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(0);
        let sign = if v[big] < 0.0 { -1.0 } else { 1.0 };
        for (a, &i) in felt.iter().enumerate() {
            weakest_combination[i] = sign * v[a];
        }
        if eig.eigenvalues[k] > 0.0 {
            weakest_uncertainty = (2.0 * dj / eig.eigenvalues[k]).sqrt();
        }
    }
    Curvature { c0, h: hess, covariance, relative_uncertainty, weakest_combination, weakest_uncertainty }
}

/// A held-out experiment over `draws` draws of the fitted parameters from their uncertainty
/// (normal, covariance `2 dJ H^-1` over the felt parameters, clamped to the box; a fixed seed).
fn uncertainty_spread(t: &Target, fit: &[FitParam], best: &[f64], c: &Curvature, draws: usize) -> Option<Spread> {
    let (felt, cov) = c.covariance.as_ref()?;
    if draws == 0 {
        return None;
    }
    let l = cov.clone().cholesky()?.l();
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
    let results: Vec<(f64, f64)> = points
        .par_iter()
        .filter_map(|x| {
            let f = assess_closed_loop(t, &overrides(fit, x)).ok()?;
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
    let itae: Vec<f64> = results.iter().map(|r| r.0).collect();
    let rms: Vec<f64> = results.iter().map(|r| r.1).collect();
    let logged = t.log.itae();
    Some(Spread {
        draws: results.len(),
        itae_p10: q(itae.clone(), 0.1),
        itae_p50: q(itae.clone(), 0.5),
        itae_p90: q(itae.clone(), 0.9),
        hub_angle_rms_p10_rad: q(rms.clone(), 0.1),
        hub_angle_rms_p50_rad: q(rms.clone(), 0.5),
        hub_angle_rms_p90_rad: q(rms, 0.9),
        within_20pct: itae.iter().filter(|&&v| (v / logged - 1.0).abs() <= 0.2).count(),
    })
}

/// `(ITAE as logged, hub-angle RMS against the log)` of a closed-loop replay.
fn assess_closed_loop(t: &Target, o: &[(String, String)]) -> Result<(f64, f64)> {
    let (a, u) = simulate(t, o)?;
    let sim = RunLog { theta: a.clone(), u, ..t.log.clone() };
    Ok((sim.itae(), rms_diff(&a, &t.log.theta)))
}

/// Normalised coordinates of values (for tests and callers that start from known values).
pub fn normalise(fit: &[FitParam], values: &[f64]) -> Vec<f64> {
    fit.iter().zip(values).map(|(p, &v)| p.normalised(v)).collect()
}
