//! Your own controller against the flexible link, through the flexlink library.
//!
//! A controller is anything that implements the controller crate's `Controller` trait: one
//! `Measurement` (timestamp, encoder angle, tip accelerometer) and the reference in, one `Command`
//! out. Here a hub PD with a tip-acceleration term, written in this file, is
//!
//! 1. run closed loop by the library (`run_with`), its run written as MCAP, as `flexlink run` does
//!    for the controllers it ships;
//! 2. stepped by hand (`Sim`: the same loop, stopped at each control sample), the way an RL agent,
//!    a design loop or your own estimator would drive it.
//!
//! Both see only what the hardware gives (quantised angle, noisy sampled accelerometer) and end
//! with the same trajectory.
//!
//!     cargo run --release --example own_controller [SCENARIO] [OUT_DIR]

use std::path::{Path, PathBuf};

use anyhow::{ensure, Context, Result};
use flexlink::closed_loop::metrics::Summary;
use flexlink::closed_loop::run::{run_with, Hooks};
use flexlink::closed_loop::sim::Sim;
use flexlink::io::mcap::{McapRecorder, RunInfo};
use flexlink::io::scenario_file::load;
use flexlink::io::staged::Existing;
use flexlink_controller::{Command, Controller, Estimates, Measurement, Reference, Status, Terms};

/// `u = -(kp e + kd e') - ka a_tip`, `e = theta - theta_d`, the hub rate from a first-order dirty
/// derivative of the encoder angle (bandwidth `w`).
struct TipDampedPd {
    kp: f64,
    kd: f64,
    ka: f64,
    w: f64,
    last: Option<(u64, f64)>,
    rate: f64,
}

impl TipDampedPd {
    fn new() -> Self {
        Self { kp: 6.0, kd: 0.4, ka: 0.02, w: 150.0, last: None, rate: 0.0 }
    }
}

impl Controller<f64> for TipDampedPd {
    fn step(&mut self, m: &Measurement<f64>, r: &Reference<f64>) -> Command<f64> {
        if let Some((t0, th0)) = self.last {
            let dt = m.timestamp_us.saturating_sub(t0) as f64 * 1e-6;
            if dt > 0.0 {
                let raw = (m.hub_angle_rad - th0) / dt;
                self.rate += (1.0 - (-self.w * dt).exp()) * (raw - self.rate);
            }
        }
        self.last = Some((m.timestamp_us, m.hub_angle_rad));
        let e = m.hub_angle_rad - r.pos_rad;
        let ed = self.rate - r.vel_radps;
        let u = -(self.kp * e + self.kd * ed) - self.ka * m.tip_accel_mps2;
        // Report what the law used: the loop's metrics and recorders read it.
        let estimates = Estimates {
            theta_rad: m.hub_angle_rad,
            theta_dot_radps: self.rate,
            tip_accel_mps2: m.tip_accel_mps2,
            ..Estimates::default()
        };
        Command {
            u,
            u_unlimited: u,
            saturated: false,
            status: Status::Ok,
            terms: Terms { e, e_dot: ed, estimates, ..Terms::default() },
        }
    }

    fn reset(&mut self) {
        *self = Self::new();
    }
}

/// Runs `scenario` with the controller above both ways; writes `own-controller.mcap` into `out`.
pub fn run(scenario: &Path, out: &Path) -> Result<(Summary, Summary)> {
    let loaded = load(scenario)?;

    // 1. The library runs the loop, with the MCAP recorder.
    let name = scenario.display().to_string();
    let info = RunInfo::of(&loaded, &name);
    let path = out.join("own-controller.mcap");
    let mut mcap =
        McapRecorder::create(&path, Existing::Replace, &loaded.model, &info, loaded.scenario.output.scene_hz)?;
    let mut controller = TipDampedPd::new();
    let by_library = run_with(&loaded, &mut controller, &mut [&mut mcap], Hooks::default())?.summary;
    mcap.finish()?;
    println!("run_with: ITAE {:.4}, max |u| {:.3}; wrote {}", by_library.itae, by_library.max_abs_u, path.display());

    // 2. The same loop, stepped by hand: each control sample's observation in, a command out.
    let mut sim = Sim::new(&loaded)?;
    let mut controller = TipDampedPd::new();
    while let Some(obs) = sim.observation().copied() {
        let cmd = controller.step(&obs.measurement(), &obs.reference);
        sim.step(cmd.u).with_context(|| format!("at t = {} s", obs.t_secs))?;
    }
    let by_hand = sim.summary();
    println!("Sim::step: ITAE {:.4}, max |u| {:.3}", by_hand.itae, by_hand.max_abs_u);
    ensure!(by_hand.itae == by_library.itae, "the two loops should agree");
    Ok((by_library, by_hand))
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let scenario = PathBuf::from(args.next().unwrap_or_else(|| "scenarios/hub-pd.toml".into()));
    let out = PathBuf::from(args.next().unwrap_or_else(|| ".".into()));
    run(&scenario, &out).map(|_| ())
}
