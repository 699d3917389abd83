//! The plant behind the run loop: the rapier chain or the lumped model, stepped with a hub torque
//! over steps of varying length.

use super::chain::{ChainError, ChainParams, RapierChain};
use super::lumped::{LumpedModel, LumpedSim};
use super::model::LinkModel;

/// A simulation backend.
pub enum Plant {
    /// The rapier multibody chain.
    Rapier(Box<RapierChain>),
    /// The exact linear model.
    Lumped(Box<LumpedSim>),
}

impl Plant {
    /// The rapier chain of `model`.
    pub fn rapier(model: &LinkModel, params: ChainParams) -> Result<Self, ChainError> {
        Ok(Plant::Rapier(Box::new(RapierChain::new(model, params)?)))
    }

    /// The lumped model of `model`, its usual step `dt_secs`.
    pub fn lumped(model: &LinkModel, dt_secs: f64) -> Self {
        Plant::Lumped(Box::new(LumpedSim::new(LumpedModel::from_model(model), dt_secs)))
    }

    /// Advances `dt_secs` with the hub torque held.
    pub fn step(&mut self, hub_torque_nm: f64, dt_secs: f64) {
        match self {
            Plant::Rapier(c) => {
                c.set_dt(dt_secs);
                c.step(hub_torque_nm);
            }
            Plant::Lumped(l) => l.step_dt(hub_torque_nm, dt_secs),
        }
    }

    /// `(q, q', q'')`; `q''` is the mean over the last step.
    pub fn state(&self) -> (&[f64], &[f64], &[f64]) {
        match self {
            Plant::Rapier(c) => {
                let s = c.state();
                (&s.q, &s.qd, &s.qdd)
            }
            Plant::Lumped(l) => (l.q(), l.qd(), l.qdd_mean()),
        }
    }
}
