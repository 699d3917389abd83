//! The plant behind the run loop: the rapier chain or the lumped model, stepped with a hub torque
//! over steps of varying length.

use std::collections::HashMap;

use nalgebra::DVector;

use crate::chain::{ChainError, ChainParams, RapierChain};
use crate::lumped::{Discrete, LumpedModel};
use crate::model::LinkModel;

/// The linear lumped model, discretised exactly for each step length it meets (cached).
pub struct LumpedPlant {
    model: LumpedModel,
    cache: HashMap<u64, Discrete>,
    x: DVector<f64>,
    next: DVector<f64>,
    qdd: Vec<f64>,
}

impl LumpedPlant {
    /// At rest at `q = 0`.
    pub fn new(model: LumpedModel) -> Self {
        let n = model.dofs();
        Self { model, cache: HashMap::new(), x: DVector::zeros(2 * n), next: DVector::zeros(2 * n), qdd: vec![0.0; n] }
    }

    fn step(&mut self, tau: f64, dt: f64) {
        let n = self.model.dofs();
        if self.cache.len() > 4096 {
            self.cache.clear();
        }
        let d = self.cache.entry(dt.to_bits()).or_insert_with(|| self.model.discretize(dt));
        self.next.gemv(1.0, &d.phi, &self.x, 0.0);
        self.next.axpy(tau, &d.gamma, 1.0);
        for i in 0..n {
            self.qdd[i] = (self.next[n + i] - self.x[n + i]) / dt;
        }
        std::mem::swap(&mut self.x, &mut self.next);
    }
}

/// A simulation backend.
pub enum Plant {
    /// The rapier multibody chain.
    Rapier(Box<RapierChain>),
    /// The exact linear model.
    Lumped(LumpedPlant),
}

impl Plant {
    /// The rapier chain of `model`.
    pub fn rapier(model: &LinkModel, params: ChainParams) -> Result<Self, ChainError> {
        Ok(Plant::Rapier(Box::new(RapierChain::new(model, params)?)))
    }

    /// The lumped model of `model`.
    pub fn lumped(model: &LinkModel) -> Self {
        Plant::Lumped(LumpedPlant::new(LumpedModel::from_model(model)))
    }

    /// Advances `dt_secs` with the hub torque held.
    pub fn step(&mut self, hub_torque_nm: f64, dt_secs: f64) {
        match self {
            Plant::Rapier(c) => {
                c.set_dt(dt_secs);
                c.step(hub_torque_nm);
            }
            Plant::Lumped(l) => l.step(hub_torque_nm, dt_secs),
        }
    }

    /// `(q, q', q'')`; `q''` is the mean over the last step.
    pub fn state(&self) -> (&[f64], &[f64], &[f64]) {
        match self {
            Plant::Rapier(c) => {
                let s = c.state();
                (&s.q, &s.qd, &s.qdd)
            }
            Plant::Lumped(l) => {
                let n = l.model.dofs();
                (&l.x.as_slice()[..n], &l.x.as_slice()[n..], &l.qdd)
            }
        }
    }
}
