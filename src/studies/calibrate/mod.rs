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
//!   `tau` (`controller.estimator.hub_filter_secs`; for the rig's sensor loop, its stepped filter,
//!   run on the loop's clock, and the `tau` it amounts to), so the hub at a window's start is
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

//!
//! The folder: [`target`] (experiments, parameters, spans), [`rig_filter`] (the rig's angle filter
//! on the log's clock), [`costs`] (the costs and the plant's simulations), [`law`] (the law alone on
//! a log), [`search`] (the multi-start simplex), [`identifiability`] (the Hessian and what it
//! says), [`combinations`] (the rig's determined combinations), [`validation`] (scoring fits and
//! held-out draws), [`derivatives`] (a log's local derivatives).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

pub mod combinations;
pub mod costs;
pub mod derivatives;
pub mod identifiability;
pub mod law;
pub mod rig_filter;
pub mod search;
pub mod target;
pub mod validation;

pub use combinations::Combination;
pub use costs::{simulate, window_residuals, CostKind};
pub use law::law_commands;
pub use search::Options;
pub use target::{FitParam, Span, Target};
pub use validation::{assess, Spread, TargetFit};

use crate::closed_loop::interrupt::Interrupt;
use crate::studies::error::{Result, StudyError};
use identifiability::hessian;
use search::{multi_start, Descent, Problem};
use validation::uncertainty_spread;

/// The windows cost's window length unless one is given (s).
pub const DEFAULT_WINDOW_SECS: f64 = 0.5;

/// The rise of the cost, relative to its final value, that the uncertainties are measured to (`dJ`).
pub const COST_RISE: f64 = 0.1;

/// A parameter whose relative uncertainty (to [`COST_RISE`]) is above this is not identifiable.
pub const IDENTIFIABLE_BELOW: f64 = 0.1;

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

/// One fitted parameter and what the logs say of it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FittedParam {
    /// Its dotted scenario key.
    pub key: String,
    /// The fitted value.
    pub value: f64,
    /// Identifiable from these logs: `relative_uncertainty` at most [`IDENTIFIABLE_BELOW`].
    pub identifiable: bool,
    /// Curvature of the cost along its normalised coordinate (the Hessian's diagonal entry).
    pub curvature: f64,
    /// How far it can move (relative to its value), the others re-fitted, before the cost rises by
    /// [`COST_RISE`] of its final value: `sqrt(2 dJ (H^-1)_ii)`.
    pub relative_uncertainty: f64,
    /// The range of its fitted values over the starts that ended in the best basin, relative to the
    /// best: `(low, high)`.
    pub basin_spread: (f64, f64),
}

/// The result of a calibration.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// The fitted parameters, in the order given.
    pub params: Vec<FittedParam>,
    /// The combination of the felt parameters the logs determine least: a unit vector over the
    /// parameters in relative changes (0 for those not felt), from the Hessian's smallest
    /// eigenvalue. Parameters that trade off against each other show up here together.
    pub weakest_combination: Vec<f64>,
    /// How far the parameters can move along that combination (relative, the norm of the move)
    /// before the cost rises by 10%; infinite if the Hessian is not positive there.
    pub weakest_uncertainty: f64,
    /// The rig's combinations a hub's log determines (time constant, speed gain, friction levels in
    /// units of command) on the first target's scenario with the fitted values, those the fitted
    /// values move.
    pub combinations: Vec<Combination>,
    /// Final cost.
    pub cost: f64,
    /// The starts of the search, in order.
    pub starts: Vec<StartResult>,
    /// Starts that ended within 2% of the best start's cost.
    pub starts_in_best_basin: usize,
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

/// Refuses a spectral term over a span where a fitted log has too few samples for a spectrum
/// (the search would otherwise see no term at all).
fn check_chatter_spans(targets: &[Target], options: &Options) -> Result<()> {
    if options.spectral_weight <= 0.0 {
        return Ok(());
    }
    let span = options.chatter_span.unwrap_or(options.fit_span);
    match targets.iter().find(|t| t.log_chatter(span).is_none()) {
        Some(t) => Err(StudyError::Value {
            option: "chatter_span",
            value: format!("{}..{}", span.from_secs, span.to_secs),
            reason: format!("{} holds too few samples there for a chatter spectrum", t.log_file.display()),
        }),
        None => Ok(()),
    }
}

/// The span the report's chatter is measured over for a log scored over `span`: the chatter span
/// within it where the two overlap (a held-out span after the fitted one is scored over itself).
fn chatter_over(options: &Options, span: Span) -> Span {
    match options.chatter_span {
        Some(c) if c.from_secs.max(span.from_secs) < c.to_secs.min(span.to_secs) => {
            Span { from_secs: c.from_secs.max(span.from_secs), to_secs: c.to_secs.min(span.to_secs) }
        }
        _ => span,
    }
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
        return Err(StudyError::Nothing { what: "fit", reason: "give at least one parameter and one logged target" });
    }
    options.check()?;
    check_chatter_spans(targets, options)?;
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
    let searched = multi_start(&problem, options, n)?;
    if interrupt.is_requested() {
        return Err(StudyError::Interrupted { study: "calibration", when: "during its search".into() });
    }
    let best = searched.best;
    // The Hessian and the reports are not cut by the budget.
    let report = problem(f64::INFINITY);
    let curvature = hessian(&report, &best);
    let c0 = curvature.c0;
    // The best basin: the starts that ended within 2% of the best of them (the polish may go
    // deeper from the best one).
    let best_start_cost = searched.descents[searched.best_start].cost;
    let within: Vec<&Descent> = searched.descents.iter().filter(|d| d.cost <= best_start_cost * 1.02 + 1e-12).collect();
    let basin_spread: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let v = fit[i].value(best[i]).abs().max(1e-12);
            let rel: Vec<f64> = within.iter().map(|d| fit[i].value(d.to[i]) / v - 1.0).collect();
            (rel.iter().copied().fold(f64::INFINITY, f64::min), rel.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        })
        .collect();
    let o = report.overrides(&best);
    let window = match options.cost {
        CostKind::Windows(s) | CostKind::Both(s) => s,
        CostKind::ClosedLoop | CostKind::Law => DEFAULT_WINDOW_SECS,
    };
    let scored = |ts: &[Target], span: Span| {
        ts.par_iter().map(|t| assess(t, &o, span, window, chatter_over(options, span))).collect::<Result<Vec<_>>>()
    };
    let fits: Vec<_> = scored(targets, options.fit_span)?;
    let validations: Vec<_> = scored(held_out, options.validate_span)?;
    let spreads = held_out
        .iter()
        .map(|t| uncertainty_spread(t, fit, &best, &curvature, options.draws, options.validate_span))
        .collect();
    Ok(Calibration {
        params: (0..n)
            .map(|i| FittedParam {
                key: fit[i].key.clone(),
                value: fit[i].value(best[i]),
                identifiable: curvature.relative_uncertainty[i] <= IDENTIFIABLE_BELOW,
                curvature: curvature.h[(i, i)],
                relative_uncertainty: curvature.relative_uncertainty[i],
                basin_spread: basin_spread[i],
            })
            .collect(),
        weakest_combination: curvature.weakest_combination.clone(),
        weakest_uncertainty: curvature.weakest_uncertainty,
        combinations: combinations::combinations(&targets[0], fit, &best, &curvature),
        cost: c0,
        starts: searched
            .descents
            .iter()
            .map(|d| StartResult {
                from: fit.iter().zip(&d.from).map(|(p, &x)| p.value(x)).collect(),
                to: fit.iter().zip(&d.to).map(|(p, &x)| p.value(x)).collect(),
                cost: d.cost,
            })
            .collect(),
        starts_in_best_basin: within.len(),
        targets: fits,
        validations,
        spreads,
        evaluations: searched.evals + report.evals.load(Ordering::Relaxed),
        wall_secs: started.elapsed().as_secs_f64(),
    })
}

/// Normalised coordinates of values (for tests and callers that start from known values).
pub fn normalise(fit: &[FitParam], values: &[f64]) -> Vec<f64> {
    fit.iter().zip(values).map(|(p, &v)| p.normalised(v)).collect()
}
