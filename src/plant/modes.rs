//! Natural frequencies of a model three ways: measured from the rapier engine, from the lumped model,
//! and from the continuous beam. This is what `flexlink modes` prints.

use serde::Serialize;

use super::chain::{ChainError, ChainParams, RapierChain};
use super::continuum::{EulerBernoulli, HubCondition};
use super::lumped::LumpedModel;
use super::model::LinkModel;
use crate::spectral::peak_frequencies_hz;

/// How the engine's frequencies are measured: free vibration after a short torque pulse on the tip
/// segment, recorded at every step, then a spectral peak fit ([`crate::spectral`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasureParams {
    /// Engine settings for the measurement. A fine substep keeps numerical damping and the
    /// frequency error of the integrator small. (default: `dt 2e-4`, 2 iterations, `beta 0.5`)
    pub chain: ChainParams,
    /// Length of the record (s). (default: `2.0`)
    pub duration_secs: f64,
    /// Angular impulse of the pulse on the tip segment (N m s). (default: `1e-6`)
    pub impulse_nms: f64,
    /// Initial rate of the whole straight link about the hub (rad/s), to measure the spinning link.
    /// (default: `0`)
    pub hub_rate_radps: f64,
}

impl Default for MeasureParams {
    fn default() -> Self {
        Self {
            chain: ChainParams { dt_secs: 2e-4, ..ChainParams::default() },
            duration_secs: 2.0,
            impulse_nms: 1e-6,
            hub_rate_radps: 0.0,
        }
    }
}

/// Free vibration of the engine's chain after a tip pulse: the elastic channels every step.
pub fn free_vibration(model: &LinkModel, params: &MeasureParams) -> Result<Vec<Vec<f64>>, ChainError> {
    let mut chain = RapierChain::new(model, params.chain)?;
    if params.hub_rate_radps != 0.0 {
        let mut qd = vec![0.0; model.dofs()];
        qd[0] = params.hub_rate_radps;
        chain.set_velocities(&qd);
    }
    let dt = params.chain.dt_secs;
    let steps = (params.duration_secs / dt).round() as usize;
    let n = model.elements();
    // Channels: the tip deflection and every elastic angle (a mode has nodes in some, never in all).
    let mut channels = vec![Vec::with_capacity(steps); n + 1];
    let pulse_steps = 2;
    for s in 0..steps {
        let tip_torque = if s < pulse_steps { params.impulse_nms / (pulse_steps as f64 * dt) } else { 0.0 };
        chain.step_with(0.0, tip_torque);
        channels[0].push(chain.tip().deflection_m);
        for (c, phi) in channels[1..].iter_mut().zip(&chain.state().q[1..]) {
            c.push(*phi);
        }
    }
    Ok(channels)
}

/// The lowest `count` flexible frequencies of the engine's chain (Hz), measured.
pub fn rapier_frequencies_hz(model: &LinkModel, params: &MeasureParams, count: usize) -> Result<Vec<f64>, ChainError> {
    let channels = free_vibration(model, params)?;
    let dt = params.chain.dt_secs;
    let min_hz = 0.2;
    let max_hz = 0.4 / dt;
    Ok(peak_frequencies_hz(&channels, dt, min_hz, max_hz, count.min(model.elements())))
}

/// The three sets of frequencies `flexlink modes` reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModesReport {
    /// Number of elastic elements.
    pub elements: usize,
    /// The hub's condition.
    pub hub: HubCondition,
    /// Measured from the rapier engine (Hz).
    pub rapier_hz: Vec<f64>,
    /// Eigenvalues of the linearised lumped model (Hz).
    pub lumped_hz: Vec<f64>,
    /// The Euler-Bernoulli beam with the model's physical properties (Hz); empty when the model
    /// does not record them.
    pub beam_hz: Vec<f64>,
}

/// Computes the report for the first `count` modes. All three are *undamped* natural frequencies:
/// the engine is measured on a copy of the model with its physical damping removed (what remains is
/// the integrator's, about 1e-3 of critical at the measurement step), so heavily damped high modes
/// still show a spectral peak.
pub fn report(
    model: &LinkModel,
    hub: HubCondition,
    count: usize,
    params: &MeasureParams,
) -> Result<ModesReport, ChainError> {
    let mut p = *params;
    p.chain.hub = hub;
    let mut undamped = model.clone();
    undamped.hub_joint.damping_nms_per_rad = 0.0;
    undamped.elastic.iter_mut().for_each(|j| j.damping_nms_per_rad = 0.0);
    let rapier_hz = rapier_frequencies_hz(&undamped, &p, count)?;
    let lumped_hz: Vec<f64> = LumpedModel::from_model(model).modes(hub).hz().into_iter().take(count).collect();
    let beam_hz = model.beam.map(|props| EulerBernoulli { props }.frequencies_hz(count, hub)).unwrap_or_default();
    Ok(ModesReport { elements: model.elements(), hub, rapier_hz, lumped_hz, beam_hz })
}

/// Damping ratio of each of the first `count` modes as the engine integrates them, measured from the
/// decay of the modal energy (projection on the lumped mode shapes) over `duration_secs` of free
/// vibration after a tip pulse: `zeta_n = ln(E_n(t0) / E_n(t1)) / (2 omega_n (t1 - t0))`. With zero
/// physical damping this is the integrator's numerical damping.
pub fn engine_damping_ratios(
    model: &LinkModel,
    chain: ChainParams,
    duration_secs: f64,
    count: usize,
) -> Result<Vec<f64>, ChainError> {
    let lumped = LumpedModel::from_model(model);
    let modes = lumped.modes(chain.hub);
    let mut c = RapierChain::new(model, chain)?;
    let dt = chain.dt_secs;
    let steps = (duration_secs / dt).round() as usize;
    let t0_step = (0.1 / dt).round() as usize;
    let mut e0 = vec![];
    for s in 0..steps {
        c.step_with(0.0, if s < 2 { 1e-6 / (2.0 * dt) } else { 0.0 });
        if s + 1 == t0_step {
            e0 = modes.modal_energy_j(&lumped.mass, &c.state().q, &c.state().qd);
        }
    }
    let e1 = modes.modal_energy_j(&lumped.mass, &c.state().q, &c.state().qd);
    let span = (steps - t0_step) as f64 * dt;
    Ok((0..count.min(modes.omega_radps.len()))
        .map(|n| (e0[n] / e1[n]).ln() / (2.0 * modes.omega_radps[n] * span))
        .collect())
}
