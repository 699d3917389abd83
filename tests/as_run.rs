//! The paper's experiment as it ran: the as-run law on the rig calibrated jointly on both
//! published logs (scenarios/paper-as-run-*.toml; their trace errors against the logs are pinned in
//! tests/rig_logs.rs).
//!
//! A log's ITAE is computed from the hub angle its controller used, which on the paper's rig passed
//! a 65 ms filter (data/paper-logs/README.md); `itae_measured` is that figure. Measured at seed 1 on the logs' clocks:
//! intelligent 3.26, adaptive 7.91 (hardware 3.44 and 8.20, ratio 0.42; here 0.41); from the true
//! hub angle 4.63 and 5.86. This test claims the ordering, the ratio within 0.3-0.6, each within
//! 30% of its log, and what the paper describes: the intelligent controller's error settles after
//! about 3 s, the adaptive one keeps error peaks of about 0.3 rad.

mod common;

use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::closed_loop::sample::{LoopSample, Recorder};
use flexlink::io::scenario_file::load;

/// The true tracking error over time, and the command's range.
struct Errors(Vec<(f64, f64)>, f64, f64);

impl Recorder for Errors {
    fn record(&mut self, s: &LoopSample) -> Result<(), flexlink::closed_loop::sample::RecordError> {
        self.0.push((s.t_secs, s.reference.pos_rad - s.truth.q[0]));
        self.1 = self.1.min(s.command.u);
        self.2 = self.2.max(s.command.u);
        Ok(())
    }
}

fn peak_after(e: &[(f64, f64)], t0: f64) -> f64 {
    e.iter().filter(|(t, _)| *t >= t0).fold(0.0, |m, (_, e)| m.max(e.abs()))
}

#[test]
fn as_run_scenarios_show_the_papers_ordering() {
    let root = common::root();
    let mut out = Vec::new();
    for k in ["intelligent", "adaptive"] {
        let l = load(&root.join(format!("scenarios/paper-as-run-{k}.toml"))).unwrap();
        let mut e = Errors(Vec::new(), 0.0, 0.0);
        let s = run(&l, &mut [&mut e], Hooks::default()).unwrap().summary;
        out.push((s, peak_after(&e.0, 5.0), (e.1, e.2)));
    }
    let ((si, pi, (ui_min, ui_max)), (sa, pa, _)) = (out[0], out[1]);
    assert!(si.itae < 0.85 * sa.itae, "intelligent {} vs adaptive {}", si.itae, sa.itae);
    let ratio = si.itae_measured / sa.itae_measured;
    assert!((0.3..=0.6).contains(&ratio), "ITAE ratio {ratio} (paper 3.44 / 8.20 = 0.42)");
    for (s, logged) in [(si, 3.44), (sa, 8.20)] {
        assert!((s.itae_measured / logged - 1.0).abs() < 0.3, "ITAE {} vs logged {logged}", s.itae_measured);
    }
    assert!(pi < 0.2, "intelligent error peaks after 5 s: {pi}");
    assert!(pa > 0.25, "adaptive error peaks after 5 s: {pa}");
    // Clipped at +2.8 as logged, and only there: the command goes below -2.8.
    assert!(ui_max <= 2.8 + 1e-6 && ui_min < -2.8, "intelligent command range {ui_min} .. {ui_max}");
}
