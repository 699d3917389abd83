//! The combinations of a rig's values that a log of its hub determines when the single values trade
//! off: the drive's low-frequency time constant, its speed gain and the friction levels in units of
//! command. Each is evaluated on the fitted scenario, and its uncertainty propagated through the
//! fit's `2 dJ H^-1` (the single values' 10% convention): `sqrt(grad^T 2 dJ H^-1 grad)`.

use super::identifiability::Curvature;
use super::search::overrides;
use super::target::{FitParam, Target};
use crate::closed_loop::linear::linear_drive;
use crate::closed_loop::scenario::Loaded;
use crate::plant::lumped::LumpedModel;

/// One combination of the fitted values.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Combination {
    /// What it is, e.g. `J / c`.
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Its value with the fitted values.
    pub value: f64,
    /// How far it can move, relative to its value, before the cost rises by 10% (infinite where
    /// the fit's Hessian does not bound it).
    pub relative_uncertainty: f64,
}

/// The names, units and values of the combinations on a loaded scenario: `None` where the drive has
/// no damping on the hub rate (then there is no speed gain or time constant).
fn evaluate(l: &Loaded) -> Option<[(&'static str, &'static str, f64); 4]> {
    let a = &l.scenario.actuator;
    let drive = linear_drive(a);
    let g = drive.gain.abs();
    let c = drive.damping + a.friction.viscous_nms_per_rad;
    if !(g > 0.0 && c > 0.0) {
        return None;
    }
    // The whole inertia the drive turns at low frequency: the hub, the link, the reflected rotor.
    let j = LumpedModel::from_model(&l.model).mass[(0, 0)];
    Some([
        ("low-frequency time constant J / c", "s", j / c),
        ("speed gain g / c", "rad/s per u", g / c),
        ("breakaway stiction / g + dead band", "u", a.friction.stiction_nm / g + a.dead_band_u),
        ("sliding Coulomb / g + dead band", "u", a.friction.coulomb_nm / g + a.dead_band_u),
    ])
}

/// The combinations at the fitted point `best` (normalised) of target `t`'s scenario, each with
/// its uncertainty; those that no fitted value moves are left out.
pub(super) fn combinations(t: &Target, fit: &[FitParam], best: &[f64], c: &Curvature) -> Vec<Combination> {
    let at = |x: &[f64]| t.loaded(&overrides(fit, x)).ok().and_then(|l| evaluate(&l));
    let Some(centre) = at(best) else { return Vec::new() };
    // Gradients in the normalised coordinates, by central differences.
    let h = 1e-3;
    let grads: Vec<Option<[f64; 4]>> = (0..best.len())
        .map(|i| {
            let shifted = |d: f64| {
                let mut x = best.to_vec();
                x[i] += d;
                at(&x)
            };
            let (p, m) = (shifted(h)?, shifted(-h)?);
            Some(std::array::from_fn(|k| (p[k].2 - m[k].2) / (2.0 * h)))
        })
        .collect();
    let felt = c.spread.as_ref().map(|(felt, _)| felt.clone()).unwrap_or_default();
    (0..4)
        .filter_map(|k| {
            let (name, unit, value) = centre[k];
            let g: Vec<f64> = grads.iter().map(|g| g.map_or(f64::NAN, |g| g[k])).collect();
            let scale = value.abs().max(1e-300);
            if g.iter().all(|d| d.abs() < 1e-12 * scale) {
                return None;
            }
            // A value the combination moves with (or whose step failed, NaN) that the cost does not feel.
            let moves = |d: f64| d.is_nan() || d.abs() >= 1e-12 * scale;
            let unbounded = g.iter().enumerate().any(|(i, &d)| moves(d) && !felt.contains(&i));
            let relative_uncertainty = match &c.spread {
                Some((_, cov)) if !unbounded => {
                    let var: f64 = (0..felt.len())
                        .flat_map(|a| (0..felt.len()).map(move |b| (a, b)))
                        .map(|(a, b)| g[felt[a]] * cov[(a, b)] * g[felt[b]])
                        .sum();
                    if var.is_finite() && var >= 0.0 {
                        var.sqrt() / scale
                    } else {
                        f64::INFINITY
                    }
                }
                _ => f64::INFINITY,
            };
            Some(Combination { name, unit, value, relative_uncertainty })
        })
        .collect()
}
