//! The search: a multi-start Nelder-Mead (argmin's) over the parameters normalised to `[0, 1]^n`,
//! the centre of the box and Halton points as starts, a quadratic wall outside the box.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;

use super::costs::{target_cost, CostKind, Scoring};
use super::target::{FitParam, Span, Target};
use crate::closed_loop::interrupt::Interrupt;
use crate::closed_loop::overrides::Override;
use crate::studies::error::{Result, StudyError};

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
    /// The weight of the link deflection's term in the closed-loop cost, where a log has a
    /// deflection and its scenario a strain gauge: 1 weighs it as the hub angle, 0 fits the hub
    /// alone (and the gauge only validates).
    pub deflection_weight: f64,
    /// The weight of the spectral term ([`super::costs::spectral_error`]) in the closed-loop costs
    /// (`closed-loop`, `both`): 0 leaves it out.
    pub spectral_weight: f64,
    /// The part of each fitted log the spectral term compares; the fit span when `None`. The
    /// report's chatter is over it within the span scored (a held-out span it does not overlap is
    /// scored over itself).
    pub chatter_span: Option<Span>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            cost: CostKind::Windows(super::DEFAULT_WINDOW_SECS),
            starts: 8,
            max_evals: 1200,
            budget_secs: 600.0,
            fit_span: Span::ALL,
            validate_span: Span::ALL,
            draws: 32,
            deflection_weight: 1.0,
            spectral_weight: 0.0,
            chatter_span: None,
        }
    }
}

impl Options {
    /// What they make a fitted target's cost compare.
    pub(super) fn scoring(&self) -> Scoring {
        Scoring {
            cost: self.cost,
            span: self.fit_span,
            deflection_weight: self.deflection_weight,
            spectral_weight: self.spectral_weight,
            chatter_span: self.chatter_span,
        }
    }

    /// Checks the options a caller assembled: a positive finite budget, a windows cost's window
    /// positive and finite (no start is taken as one).
    pub fn check(&self) -> Result<()> {
        let refuse = |option: &'static str, v: f64, reason: &str| {
            Err(StudyError::Value { option, value: v.to_string(), reason: reason.into() })
        };
        let positive = |option: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                refuse(option, v, "must be a positive number")
            }
        };
        let weight = |option: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                refuse(option, v, "must be a number >= 0")
            }
        };
        positive("budget_secs", self.budget_secs)?;
        weight("deflection_weight", self.deflection_weight)?;
        weight("spectral_weight", self.spectral_weight)?;
        if self.spectral_weight > 0.0 && !matches!(self.cost, CostKind::ClosedLoop | CostKind::Both(_)) {
            let reason = "the spectral term compares the closed loop's command: use the closed-loop or both cost";
            return refuse("spectral_weight", self.spectral_weight, reason);
        }
        if let CostKind::Windows(w) | CostKind::Both(w) = self.cost {
            positive("window_secs", w)?;
        }
        Ok(())
    }
}

/// The search problem: the cost over the targets of the overrides a point of `[0, 1]^n` gives.
pub(super) struct Problem<'a> {
    pub(super) targets: &'a [Target],
    pub(super) fit: &'a [FitParam],
    pub(super) options: Options,
    pub(super) evals: AtomicUsize,
    pub(super) started: Instant,
    pub(super) budget_secs: f64,
    pub(super) tick: &'a (dyn Fn(usize, f64) + Sync),
    pub(super) interrupt: &'a Interrupt,
}

impl Problem<'_> {
    pub(super) fn overrides(&self, x: &[f64]) -> Vec<Override> {
        overrides(self.fit, x)
    }

    pub(super) fn eval(&self, x: &[f64]) -> f64 {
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
            .map(|t| {
                match target_cost(t, &o, &self.options.scoring()) {
                    Ok(e) if e.is_finite() => e,
                    // An invalid combination (e.g. stiction below Coulomb) or a diverged run: a wall.
                    _ => 1e3,
                }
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

/// The overrides of the point `x`: each fitted key set to its value, a typed number.
pub(super) fn overrides(fit: &[FitParam], x: &[f64]) -> Vec<Override> {
    fit.iter().zip(x).map(|(p, &v)| Override::number(&p.key, p.value(v))).collect()
}

pub(super) fn halton(mut i: u32, b: u32) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// Nelder-Mead from `start` with a simplex of `size` (normalised units), at most `iters` iterations.
pub(super) fn simplex_search(problem: Problem, start: &[f64], size: f64, iters: u64) -> Result<(Vec<f64>, f64, usize)> {
    let n = start.len();
    let mut simplex = vec![start.to_vec()];
    for i in 0..n {
        let mut p = start.to_vec();
        p[i] = if p[i] + size <= 1.0 { p[i] + size } else { p[i] - size };
        simplex.push(p);
    }
    let search_error = |e: argmin::core::Error| StudyError::Search { reason: e.to_string() };
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-10).map_err(search_error)?;
    let res = Executor::new(problem, solver).configure(|s| s.max_iters(iters)).run().map_err(search_error)?;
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

/// One start's descent, in normalised coordinates.
pub(super) struct Descent {
    /// Where it started.
    pub(super) from: Vec<f64>,
    /// Where it ended.
    pub(super) to: Vec<f64>,
    /// Its final cost.
    pub(super) cost: f64,
}

/// What the multi-start search found.
pub(super) struct Searched {
    /// Every start's descent, in order.
    pub(super) descents: Vec<Descent>,
    /// The index of the best descent.
    pub(super) best_start: usize,
    /// The best descent's end polished by a second, finer simplex.
    pub(super) best: Vec<f64>,
    /// Evaluations the search used.
    pub(super) evals: usize,
}

/// The multi-start search: from the centre of the box and Halton points over it, each start's
/// simplex within its share of the evaluations (a fifth kept for the polish), in parallel; then
/// the best end point polished. `problem(budget)` makes the problem with a wall-time budget.
pub(super) fn multi_start<'a>(
    problem: &(dyn Fn(f64) -> Problem<'a> + Sync),
    options: &Options,
    n: usize,
) -> Result<Searched> {
    let primes = [2u32, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    let starts: Vec<Vec<f64>> = std::iter::once(vec![0.5; n])
        .chain((1..options.starts.max(1) as u32).map(|k| (0..n).map(|d| halton(k, primes[d % primes.len()])).collect()))
        .collect();
    // Nelder-Mead takes about two evaluations an iteration.
    let share = (options.max_evals * 4 / 5 / starts.len()).max(2 * n + 2);
    let runs: Vec<Result<(Vec<f64>, f64, usize)>> =
        starts.par_iter().map(|s| simplex_search(problem(options.budget_secs), s, 0.15, (share / 2) as u64)).collect();
    let mut descents = Vec::with_capacity(starts.len());
    let mut evals = 0;
    for (from, r) in starts.into_iter().zip(runs) {
        let (to, cost, e) = r?;
        evals += e;
        descents.push(Descent { from, to, cost });
    }
    let best_start = (0..descents.len()).min_by(|&a, &b| descents[a].cost.total_cmp(&descents[b].cost)).unwrap_or(0);
    let polish_iters = ((options.max_evals.saturating_sub(evals)) / 2).max(n + 1) as u64;
    let (best, _, e) = simplex_search(problem(options.budget_secs), &descents[best_start].to, 0.02, polish_iters)?;
    Ok(Searched { descents, best_start, best, evals: evals + e })
}
