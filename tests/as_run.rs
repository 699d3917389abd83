//! The paper's experiment as it ran: the as-run law on the rig the published logs' analysis
//! identified (scenarios/paper-as-run-*.toml, every value from those facts, nothing fitted here).
//!
//! Measured at seed 1: ITAE intelligent 4.00, adaptive 5.41 (paper, hardware: 3.44 and 8.20; the
//! facts' two-DOF fit: 3.59 and 8.45). The intelligent figure is within 16% of the log, the adaptive
//! one 34% below it, so this test does not claim the logged numbers. It pins what the paper
//! describes and what the run shows: the intelligent controller wins, its error settles after about
//! 3 s, the adaptive one keeps error peaks of about 0.3 rad.

use flexlink::run::{run, LoopSample, Recorder};
use flexlink::scenario::load;

struct Errors(Vec<(f64, f64)>);

impl Recorder for Errors {
    fn record(&mut self, s: &LoopSample) -> anyhow::Result<()> {
        self.0.push((s.t_secs, s.reference.pos_rad - s.truth.q[0]));
        Ok(())
    }
}

fn peak_after(e: &[(f64, f64)], t0: f64) -> f64 {
    e.iter().filter(|(t, _)| *t >= t0).fold(0.0, |m, (_, e)| m.max(e.abs()))
}

#[test]
fn as_run_scenarios_show_the_papers_ordering() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for k in ["intelligent", "adaptive"] {
        let l = load(&root.join(format!("scenarios/paper-as-run-{k}.toml"))).unwrap();
        let mut e = Errors(Vec::new());
        let s = run(&l, &mut [&mut e], &mut |_| {}).unwrap().summary;
        out.push((s, peak_after(&e.0, 5.0)));
    }
    let ((si, pi), (sa, pa)) = (out[0], out[1]);
    assert!(si.itae < 0.85 * sa.itae, "intelligent {} vs adaptive {}", si.itae, sa.itae);
    assert!(pi < 0.2, "intelligent error peaks after 5 s: {pi}");
    assert!(pa > 0.25, "adaptive error peaks after 5 s: {pa}");
    assert!(si.max_abs_u <= 2.8 + 1e-6, "the intelligent run's command is clipped at 2.8");
}
