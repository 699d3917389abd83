//! The costs a calibration minimises, and the simulations behind them: the plant alone driven by
//! the logged command in windows, the whole closed loop on the logged clock, and the law alone fed
//! the log's own inputs.

use anyhow::Result;
use flexlink_controller::estimators::{EstimatorParams, HubDifferentiator, LowPass, SensorLoopParams, StepFilter};
use flexlink_controller::{Command, Controller, Estimates, Measurement, Reference, Status, Terms};

use super::target::{in_span, windows, Span, Target};
use crate::closed_loop::controllers::build_controller;
use crate::closed_loop::overrides::Override;
use crate::closed_loop::run::{run, run_with, Hooks};
use crate::closed_loop::sample::{LoopSample, Recorder};
use crate::closed_loop::scenario::Start;
use crate::plant::lumped::LumpedModel;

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

/// The angle the controller used and its command, at every sample.
pub(super) struct Traces {
    pub(super) angle: Vec<f64>,
    pub(super) u: Vec<f64>,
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
pub fn simulate(t: &Target, overrides: &[Override]) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut loaded = t.loaded(overrides)?;
    loaded.scenario.duration_secs = f64::INFINITY;
    loaded.replay(&t.log.t);
    let mut rec = Traces { angle: Vec::with_capacity(t.log.t.len()), u: Vec::with_capacity(t.log.t.len()) };
    run(&loaded, &mut [&mut rec], Hooks::default())?;
    Ok((rec.angle, rec.u))
}

/// The law alone on a log: the scenario's controller (with the overrides, in f64) fed the log's own
/// angle and tip acceleration (in m/s^2, [`crate::closed_loop::runlog::RunLog::tip_accel_mps2`]) at
/// its sample times. Those are the inputs after the rig's filters, so the scenario's input filters
/// (`hub_filter_secs`, `accel_filter_secs`) are taken out. Returns the law's command at each
/// logged sample. Refused for a scenario whose estimator is the rig's sensor loop: its log holds
/// only the latest completed step at each row, and a replay cannot run the steps no row shows
/// (9% of them in the paper's logs; on flexlink's own log of the two-inertia rig a replay with the
/// loop's input filters taken out is 0.19 of the command's spread off).
pub fn law_commands(t: &Target, overrides: &[Override]) -> Result<Vec<f64>> {
    let loaded = t.loaded(overrides)?;
    let mut spec = loaded.scenario.controller;
    let estimator = spec.estimator_mut();
    if matches!(estimator.hub, HubDifferentiator::SensorLoop(_)) {
        anyhow::bail!(
            "{}: the law cost replays the law on the logged angle, and this scenario's estimator is the rig's sensor loop \
             (`controller.estimator.hub`), whose steps a log shows only where a row read them; fit the law with an \
             estimator that runs on every sample, or fit the plant with --cost windows or closed-loop",
            t.scenario.display()
        );
    }
    estimator.hub_filter_secs = 0.0;
    estimator.accel_filter_secs = 0.0;
    let link = estimator.link_length_m;
    let mut c = build_controller::<f64>(&spec).map_err(|e| anyhow::anyhow!("{}: {e}", t.scenario.display()))?;
    let t0 = t.t0();
    Ok((0..t.log.t.len())
        .map(|i| {
            let time = t.log.t[i] - t0;
            let m = Measurement {
                timestamp_us: (time * 1e6).round() as u64,
                hub_angle_rad: t.log.theta[i],
                tip_accel_mps2: t.log.tip_accel_mps2(i, link),
            };
            c.step(&m, &loaded.scenario.reference.sample::<f64>(time)).u
        })
        .collect())
}

/// The rig's angle filter as the scenario's estimator has it: the continuous first-order filter of
/// `hub_filter_secs`, or the sensor loop's stepped filter on its own clock.
#[derive(Clone, Copy, Debug)]
pub(super) enum RigFilter {
    Continuous(f64),
    Stepped(SensorLoopParams),
}

impl RigFilter {
    pub(super) fn of(est: &EstimatorParams) -> Self {
        match est.hub {
            HubDifferentiator::SensorLoop(p) => RigFilter::Stepped(p),
            _ => RigFilter::Continuous(est.hub_filter_secs),
        }
    }

    /// The time constant of the continuous filter it amounts to (s).
    fn tau_secs(self) -> f64 {
        match self {
            RigFilter::Continuous(tau) => tau,
            RigFilter::Stepped(p) => {
                StepFilter::<f64>::equivalent_tau_secs(p.angle_filter_per_s, p.period_secs, p.filter_step)
            }
        }
    }

    /// When the angle a row logs at `t` was formed, on a log whose first sample is at `t0` (s):
    /// then, or at the stepped filter's latest step at or before it.
    pub(super) fn formed_at(self, t0: f64, t: f64) -> f64 {
        match self {
            RigFilter::Stepped(p) if t - t0 >= p.phase_secs => {
                t0 + p.phase_secs + ((t - t0 - p.phase_secs) / p.period_secs).floor() * p.period_secs
            }
            _ => t,
        }
    }

    /// The filter at `y` for a run whose clock starts `from_secs` after the log's first sample.
    fn settled(self, y: f64, from_secs: f64) -> AngleFilter {
        match self {
            RigFilter::Continuous(tau) => AngleFilter::Continuous(LowPass::settled(tau, y)),
            RigFilter::Stepped(p) => {
                let period_us = (p.period_secs * 1e6).round().max(1.0) as u64;
                let shift = ((from_secs * 1e6).round() as u64) % period_us;
                let phase_us = (p.phase_secs * 1e6).round() as u64;
                AngleFilter::Stepped {
                    filter: StepFilter::settled(p.angle_filter_per_s, p.period_secs, p.filter_step, y),
                    period_us,
                    next_us: (phase_us + period_us - shift) % period_us,
                }
            }
        }
    }
}

/// A [`RigFilter`] with its state.
enum AngleFilter {
    Continuous(LowPass<f64>),
    Stepped { filter: StepFilter<f64>, period_us: u64, next_us: u64 },
}

impl AngleFilter {
    fn update(&mut self, x: f64, now_us: u64, dt: f64) -> f64 {
        match self {
            AngleFilter::Continuous(f) => f.update(x, dt),
            AngleFilter::Stepped { filter, period_us, next_us } => {
                while *next_us <= now_us {
                    filter.update(x);
                    *next_us += *period_us;
                }
                filter.y
            }
        }
    }
}

/// The rig's own filter on the simulated encoder, and the logged command in place of the law: the
/// plant alone, seen the way the log saw it.
struct LoggedCommand {
    u: Vec<f64>,
    k: usize,
    hub: AngleFilter,
    accel: LowPass<f64>,
    last_us: Option<u64>,
}

impl Controller<f64> for LoggedCommand {
    fn step(&mut self, m: &Measurement<f64>, _r: &Reference<f64>) -> Command<f64> {
        let dt = self.last_us.map_or(0.0, |l| m.timestamp_us.saturating_sub(l) as f64 * 1e-6);
        self.last_us = Some(m.timestamp_us);
        let theta = self.hub.update(m.hub_angle_rad, m.timestamp_us, dt);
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

/// Link modes above this are left out of the link's state at a window's start (Hz).
const ELASTIC_MAX_HZ: f64 = 60.0;

/// A hub rate estimated from the log below this is taken as rest (rad/s).
const STILL_RADPS: f64 = 0.02;

/// The plant driven by the logged command, window by window.
struct WindowRuns {
    /// The rig's filter on the angle (s), as the scenario gives it.
    tau: f64,
    /// Per window its first sample and the simulated filtered hub angles.
    runs: Vec<(usize, Vec<f64>)>,
}

/// The filtered hub angle of the plant driven by the logged command, window by window.
fn window_runs(t: &Target, overrides: &[Override], span: Span, secs: f64) -> Result<WindowRuns> {
    let base = t.loaded(overrides)?;
    // The rig's hub and accelerometer filters and its link, from the scenario's estimator.
    let est = *base.scenario.controller.estimator();
    let filter = RigFilter::of(&est);
    let (tau, tau_a, link) = (filter.tau_secs(), est.accel_filter_secs, est.link_length_m);
    // The link's state at each window's start, from its response to the logged hub motion since the
    // log began (at rest): a smoother of sorts that needs no friction or drive parameter.
    let theta_ddot: Vec<f64> = t.angle_derivatives().iter().map(|(d2, d3)| d2 + tau * d3).collect();
    let elastic = LumpedModel::from_model(&base.model).elastic_response(&t.log.t, &theta_ddot, ELASTIC_MAX_HZ);
    let mut out = Vec::new();
    for (i0, i1) in windows(t, span, secs) {
        let mut l = base.clone();
        l.scenario.duration_secs = f64::INFINITY;
        l.replay(&t.log.t[i0..i1]);
        let (d1, d2) = t.angle_slope_curvature(i0);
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
            hub: filter.settled(t.log.theta[i0], t.log.t[i0] - t.log.t[0]),
            accel: LowPass::settled(tau_a, t.log.tip_accel_mps2(i0, link)),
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
pub(super) fn simulate_windows(
    t: &Target,
    overrides: &[Override],
    span: Span,
    secs: f64,
) -> Result<(Vec<f64>, Vec<f64>)> {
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
pub fn window_residuals(t: &Target, overrides: &[Override], secs: f64) -> Result<String> {
    let mut out = String::from("time_s,window,theta_log_rad,theta_sim_rad,u\n");
    for (w, (i0, sim)) in window_runs(t, overrides, Span::ALL, secs)?.runs.into_iter().enumerate() {
        for (j, s) in sim.iter().enumerate() {
            let i = i0 + j;
            out += &format!("{},{w},{},{s},{}\n", t.log.t[i], t.log.theta[i], t.log.u[i]);
        }
    }
    Ok(out)
}

pub(super) fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return f64::INFINITY;
    }
    (a.iter().zip(b).take(n).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n as f64).sqrt()
}

pub(super) fn spread(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt().max(1e-12)
}

/// The closed-loop trace error of one target over `span`: hub-angle RMS difference over the
/// logged angle's spread plus control RMS difference over the logged control's spread. The angle
/// alone is piecewise constant in the parameters (the encoder quantises it); the control adds the
/// many small changes a simplex needs to move.
pub(super) fn closed_loop_error(t: &Target, angle: &[f64], u: &[f64], span: Span) -> f64 {
    let idx: Vec<usize> = in_span(t, span).into_iter().filter(|&i| i < angle.len()).collect();
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let (a, la, s, ls) = (pick(angle), pick(&t.log.theta), pick(u), pick(&t.log.u));
    rms_diff(&a, &la) / spread(&la) + rms_diff(&s, &ls) / spread(&ls)
}

/// The cost of one target with the overrides over `span`.
pub(super) fn target_cost(t: &Target, o: &[Override], cost: CostKind, span: Span) -> Result<f64> {
    Ok(match cost {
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
