//! Calibration: fit plant parameters so closed-loop simulation reproduces logged experiments.
//!
//! Each target is a scenario (the rig and the controller as logged) and a log (10-column format or
//! a run MCAP). An evaluation applies the candidate parameters to every scenario, replays the log's
//! own sample times, and measures the RMS difference of the hub angle the controller used against
//! the logged one; the cost is the mean over targets. Parameters are searched in `[0, 1]^n`
//! (each mapped linearly onto its bounds, outside them a quadratic penalty) by argmin's
//! Nelder-Mead, within an evaluation and a wall-time budget.
//!
//! Identifiability: at the optimum the Hessian H of the cost in the normalised parameters is taken
//! by central differences. With the others re-fitted, parameter i can move by
//! `sqrt(2 dJ (H^-1)_ii)` before the cost rises by dJ = 10% of its final value; relative to the
//! fitted value, above 10% the parameter is reported *not identifiable* (it trades off against the
//! others, or barely matters). Both 10% are conventions of this tool, stated so they can be judged.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;

use crate::closed_loop::overrides::apply;
use crate::closed_loop::runlog::{read_run, RunLog};
use crate::closed_loop::sample::{LoopSample, Recorder};
use crate::closed_loop::scenario::from_text;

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
}

impl Target {
    /// Reads a scenario and a log.
    pub fn load(scenario: &Path, log: &Path) -> Result<Target> {
        let text = std::fs::read_to_string(scenario).with_context(|| format!("reading {}", scenario.display()))?;
        Ok(Target { scenario: scenario.to_path_buf(), text, log: read_run(log)? })
    }
}

/// How one target fits.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TargetFit {
    /// RMS of the hub-angle difference, simulated vs logged (rad).
    pub hub_angle_rms_rad: f64,
    /// ITAE of the simulation (from the angle the controller saw, as the log has it).
    pub itae_sim: f64,
    /// ITAE of the log.
    pub itae_log: f64,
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
    /// Final cost (mean hub-angle RMS over targets, rad).
    pub cost: f64,
    /// Per target.
    pub targets: Vec<TargetFit>,
    /// Cost evaluations used (search and Hessian).
    pub evaluations: usize,
    /// Wall time (s).
    pub wall_secs: f64,
}

struct Traces(Vec<f64>, Vec<f64>);

impl Recorder for Traces {
    fn record(&mut self, s: &LoopSample) -> anyhow::Result<()> {
        self.0.push(s.command.terms.estimates.theta_rad);
        self.1.push(s.command.u);
        Ok(())
    }
}

/// Simulates target `t` with the overrides; returns the angles the controller saw and its
/// commands, at the log's sample times.
pub fn simulate(t: &Target, overrides: &[(String, String)]) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = apply(&t.text, overrides)?;
    let dir = t.scenario.parent().unwrap_or(Path::new("."));
    let mut loaded = from_text(&text, &t.scenario, dir)?;
    loaded.scenario.duration_secs = f64::INFINITY;
    loaded.replay(&t.log.t);
    let mut rec = Traces(Vec::with_capacity(t.log.t.len()), Vec::with_capacity(t.log.t.len()));
    crate::closed_loop::run::run(&loaded, &mut [&mut rec], &mut |_| {})?;
    Ok((rec.0, rec.1))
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

/// The trace error of one target: hub-angle RMS difference over the logged angle's spread plus
/// control RMS difference over the logged control's spread. The angle alone is piecewise constant
/// in the parameters (the encoder quantises it); the control adds the many small changes a simplex
/// needs to move.
fn trace_error(t: &Target, angle: &[f64], u: &[f64]) -> f64 {
    rms_diff(angle, &t.log.theta) / spread(&t.log.theta) + rms_diff(u, &t.log.u) / spread(&t.log.u)
}

struct Problem<'a> {
    targets: &'a [Target],
    fit: &'a [FitParam],
    evals: AtomicUsize,
    started: Instant,
    budget_secs: f64,
    tick: &'a (dyn Fn(usize, f64) + Sync),
}

impl Problem<'_> {
    fn overrides(&self, x: &[f64]) -> Vec<(String, String)> {
        self.fit.iter().zip(x).map(|(p, &v)| (p.key.clone(), format!("{:?}", p.value(v)))).collect()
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
            .map(|t| match simulate(t, &o) {
                Ok((a, u)) => trace_error(t, &a, &u),
                // An invalid combination (e.g. stiction below Coulomb) or a diverged run: a wall.
                Err(_) => 1e3,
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
        if self.started.elapsed().as_secs_f64() > self.budget_secs {
            // Out of time: a flat high cost makes the simplex stop moving.
            return Ok(1e6);
        }
        Ok(self.eval(x))
    }
}

/// Fits `fit` to `targets` from the middle of the bounds, with at most `max_evals` evaluations and
/// `budget_secs` of wall time for the search; `tick(evaluations, cost)` after each evaluation.
pub fn calibrate(
    targets: &[Target],
    fit: &[FitParam],
    max_evals: usize,
    budget_secs: f64,
    tick: &(dyn Fn(usize, f64) + Sync),
) -> Result<Calibration> {
    if fit.is_empty() || targets.is_empty() {
        bail!("nothing to fit: give at least one --fit and one log");
    }
    let started = Instant::now();
    let n = fit.len();
    let start = vec![0.5; n];
    // Nelder-Mead restarted three times around the best point with a shrinking simplex (0.25, 0.08,
    // 0.025 of each range): the cost has flat steps, and a restart gets a stalled simplex moving.
    // A global look first: the centre and 10 n Halton points over the box; the best seeds the
    // simplex (a simplex alone settles on the first flat step of a stick-slip cost).
    let primes = [2u32, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    let halton = |mut i: u32, b: u32| {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    };
    let seeding = Problem { targets, fit, evals: AtomicUsize::new(0), started, budget_secs, tick };
    // The points are independent: evaluated in parallel, the best taken in order (the first of
    // equals), so the result does not depend on the threads.
    let points: Vec<Vec<f64>> = std::iter::once(start.clone())
        .chain((1..=(10 * n) as u32).map(|k| (0..n).map(|d| halton(k, primes[d % primes.len()])).collect()))
        .collect();
    let costs: Vec<f64> = points.par_iter().map(|x| seeding.eval(x)).collect();
    let mut best = start.clone();
    let mut best_cost = f64::INFINITY;
    for (x, c) in points.into_iter().zip(costs) {
        if c < best_cost {
            best_cost = c;
            best = x;
        }
    }
    let mut search_evals = seeding.evals.load(Ordering::Relaxed);
    let iters = (max_evals.saturating_sub(search_evals) / 6).max(1) as u64;
    for size in [0.25, 0.08, 0.025] {
        let mut simplex = vec![best.clone()];
        for i in 0..n {
            let mut p = best.clone();
            p[i] = if p[i] + size <= 1.0 { p[i] + size } else { p[i] - size };
            simplex.push(p);
        }
        let solver = NelderMead::new(simplex).with_sd_tolerance(1e-9)?;
        let search = Problem { targets, fit, evals: AtomicUsize::new(0), started, budget_secs, tick };
        let res = Executor::new(search, solver)
            .configure(|s| s.max_iters(iters))
            .run()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        best = res.state().get_best_param().cloned().unwrap_or(best).iter().map(|v| v.clamp(0.0, 1.0)).collect();
        search_evals += res.problem.problem.as_ref().map_or(0, |p| p.evals.load(Ordering::Relaxed));
    }
    // The Hessian and the final report are not cut by the budget.
    let problem = Problem { targets, fit, evals: AtomicUsize::new(0), started, budget_secs: f64::INFINITY, tick };
    // Hessian in normalised coordinates by central differences (step 0.05 of the range).
    let h = 0.05;
    let shifted = |i: usize, di: f64, j: usize, dj: f64| {
        let mut x = best.clone();
        x[i] += di;
        x[j] += dj;
        x
    };
    // Every point of the stencil, evaluated in parallel: the centre, then per i the two axial
    // points and per j < i the four diagonal ones.
    let mut stencil = vec![best.clone()];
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
    // A singular or indefinite Hessian (a flat direction) gives an unbounded uncertainty.
    let dj = 0.1 * c0.max(1e-12);
    // Parameters the cost does not feel at all (zero curvature) are unbounded; the others use the
    // inverse of their sub-Hessian.
    let dmax = (0..n).map(|i| hess[(i, i)].abs()).fold(0.0f64, f64::max);
    let felt: Vec<usize> = (0..n).filter(|&i| hess[(i, i)] > 1e-9 * dmax.max(f64::MIN_POSITIVE)).collect();
    let sub = nalgebra::DMatrix::from_fn(felt.len(), felt.len(), |a, b| hess[(felt[a], felt[b])]);
    let sub_inv = sub.clone().try_inverse();
    let mut relative_uncertainty = vec![f64::INFINITY; n];
    if let Some(h) = &sub_inv {
        for (a, &i) in felt.iter().enumerate() {
            if h[(a, a)] > 0.0 {
                let v = fit[i].value(best[i]).abs().max(1e-12);
                relative_uncertainty[i] = (2.0 * dj * h[(a, a)]).sqrt() * (fit[i].hi - fit[i].lo) / v;
            }
        }
    }
    let identifiable: Vec<bool> = relative_uncertainty.iter().map(|u| *u <= 0.1).collect();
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
    let overrides = problem.overrides(&best);
    let fits = targets
        .par_iter()
        .map(|t| {
            let (a, u) = simulate(t, &overrides)?;
            let sim = RunLog { theta: a.clone(), u, ..t.log.clone() };
            Ok(TargetFit {
                hub_angle_rms_rad: rms_diff(&a, &t.log.theta),
                itae_sim: sim.itae(),
                itae_log: t.log.itae(),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Calibration {
        params: fit.iter().zip(&best).map(|(p, &x)| (p.key.clone(), p.value(x))).collect(),
        identifiable,
        curvature: (0..n).map(|i| hess[(i, i)]).collect(),
        relative_uncertainty,
        weakest_combination,
        weakest_uncertainty,
        cost: c0,
        targets: fits,
        evaluations: search_evals + problem.evals.load(Ordering::Relaxed),
        wall_secs: started.elapsed().as_secs_f64(),
    })
}
