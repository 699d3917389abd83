//! The one set of closed-loop metric definitions, used by `run`, sweeps and tests.
//!
//! Every metric is computed from the loop's samples (one per control step) by the trapezoid rule
//! over the sample times. The tracking error is `e = theta_d - theta` with the *true* hub angle
//! (ground truth, not the encoder); `itae_measured` uses instead the hub angle the controller used
//! (the encoder after the controller's input filter), which is what a logged experiment's ITAE is
//! computed from.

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
        Summary {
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
pub const COLUMNS: [Metric; 10] = [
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
];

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
}
