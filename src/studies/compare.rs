//! Two runs side by side: the ITAE of each (from the hub angle the controller used, as a log has it),
//! the RMS difference of their hub angles over their common time, and each command's chatter.

use super::error::{Result, StudyError};

use crate::closed_loop::metrics::{chatter, Chatter, Span};
use crate::closed_loop::runlog::RunLog;
use crate::io::plot::{comparison_figure, Figure};

/// Two runs compared: ITAE of each and the RMS difference of the hub angle over their common time
/// (B interpolated at A's samples).
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// ITAE of A (`None` for a log without a reference).
    pub itae_a: Option<f64>,
    /// ITAE of B.
    pub itae_b: Option<f64>,
    /// RMS of `theta_A - theta_B` (rad).
    pub hub_angle_rms_diff_rad: f64,
    /// A's command chatter over the span compared (`None` where it holds too few samples).
    pub chatter_a: Option<Chatter>,
    /// B's.
    pub chatter_b: Option<Chatter>,
    /// The figure: hub angles and their difference; control signals.
    pub figure: Figure,
}

fn interp(t: &[f64], y: &[f64], at: f64) -> Option<f64> {
    if at < t[0] || at > t[t.len() - 1] {
        return None;
    }
    let i = t.partition_point(|&x| x < at);
    if i == 0 {
        return Some(y[0]);
    }
    let (t0, t1) = (t[i - 1], t[i.min(t.len() - 1)]);
    let w = if t1 > t0 { (at - t0) / (t1 - t0) } else { 0.0 };
    Some(y[i - 1] + w * (y[i.min(t.len() - 1)] - y[i - 1]))
}

/// Compares two runs; their command chatter over `span` (each on its own clock, from its first
/// sample).
pub fn compare(a: &RunLog, b: &RunLog, name_a: &str, name_b: &str, span: Span) -> Result<Comparison> {
    let mut diff_t = Vec::new();
    let mut diff = Vec::new();
    for (i, &t) in a.time_s.iter().enumerate() {
        if let Some(tb) = interp(&b.time_s, &b.hub_angle_rad, t) {
            diff_t.push(t);
            diff.push(a.hub_angle_rad[i] - tb);
        }
    }
    if diff.is_empty() {
        return Err(StudyError::Nothing { what: "compare", reason: "the two runs do not overlap in time" });
    }
    let rms = (diff.iter().map(|d| d * d).sum::<f64>() / diff.len() as f64).sqrt();
    let (chatter_a, chatter_b) = (chatter(&a.time_s, &a.command_u, span), chatter(&b.time_s, &b.command_u, span));
    let figure = comparison_figure(a, b, (name_a, name_b), (&diff_t, &diff), (chatter_a.as_ref(), chatter_b.as_ref()));
    Ok(Comparison { itae_a: a.itae(), itae_b: b.itae(), hub_angle_rms_diff_rad: rms, chatter_a, chatter_b, figure })
}
