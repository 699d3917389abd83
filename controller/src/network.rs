//! The disturbance estimate `d_hat` of the sliding-mode law: the paper's one-input Gaussian network
//! (eq. 8, learned online by eq. 12) and the adaptive baseline.

use crate::real::Real;

/// Something that turns the sliding variable into a disturbance estimate, learning as it goes.
pub trait DisturbanceEstimate<F: Real> {
    /// Learns from `s` over the sample time `dt` and returns the `d_hat` the law uses at this sample.
    fn update(&mut self, s: F, dt: F) -> F;
    /// Forgets what was learned.
    fn reset(&mut self);
    /// The learned parameters (the weights, or `d_hat` itself).
    fn weights(&self) -> &[F];
}

/// Adaptive baseline: `d_hat[k+1] = d_hat[k] + nu s[k] dt[k]`, `d_hat[0] = 0`. The law at sample k
/// uses `d_hat[k]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Adaptive<F> {
    /// Adaptation rate `nu`.
    pub nu: F,
    d_hat: [F; 1],
}

impl<F: Real> Adaptive<F> {
    /// With rate `nu`.
    pub fn new(nu: F) -> Self {
        Self { nu, d_hat: [F::ZERO] }
    }
}

impl<F: Real> DisturbanceEstimate<F> for Adaptive<F> {
    fn update(&mut self, s: F, dt: F) -> F {
        let used = self.d_hat[0];
        self.d_hat[0] += self.nu * s * dt;
        used
    }
    fn reset(&mut self) {
        self.d_hat = [F::ZERO];
    }
    fn weights(&self) -> &[F] {
        &self.d_hat
    }
}

/// Where the N Gaussian neurons sit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum NeuronLayout {
    /// The published 7 neurons (N must be 7): centres
    /// `[-1.2, -1/1.5, -1/3, 0, 1/3, 1/1.5, 1.2] varphi`, widths `[1/2, 1/2, 1/4, 1/4, 1/4, 1/2, 1/2] varphi`.
    Published,
    /// N centres evenly spread over `[-span, span] varphi`, all of width `width varphi`.
    Uniform {
        /// Half-span of the centres, in units of varphi.
        span_varphi: f64,
        /// Width of every neuron, in units of varphi.
        width_varphi: f64,
    },
}

/// The one-input network `d_hat = w^T psi(s)`, `psi_i(s) = exp(-((s - mu_i)/sigma_i)^2 / 2)`, learned
/// by `w' = nu s psi(s)` (eq. 12), Euler-integrated with the measured sample time, weights updated
/// before `d_hat` is formed (the paper's loop order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianNetwork<F, const N: usize> {
    /// Learning rate `nu`.
    pub nu: F,
    /// Centres `mu_i`.
    pub centers: [F; N],
    /// Widths `sigma_i` (> 0).
    pub widths: [F; N],
    /// Weights `w_i` (start at 0).
    pub weights: [F; N],
    /// The last activations `psi(s)`.
    pub activations: [F; N],
    /// `1 / (sqrt(2) sigma_i)`, so `psi_i = exp(-((s - mu_i) k_i)^2)` needs no division.
    inv_widths: [F; N],
}

impl<F: Real, const N: usize> GaussianNetwork<F, N> {
    /// A network with the given neurons and zero weights.
    pub fn new(nu: F, centers: [F; N], widths: [F; N]) -> Self {
        let mut inv_widths = [F::ZERO; N];
        for (k, w) in inv_widths.iter_mut().zip(&widths) {
            *k = F::ONE / (F::c(core::f64::consts::SQRT_2) * *w);
        }
        Self { nu, centers, widths, weights: [F::ZERO; N], activations: [F::ZERO; N], inv_widths }
    }

    /// Centres and widths of a layout for boundary-layer width `varphi`; `None` when the layout does
    /// not fit N (the published one needs N = 7).
    pub fn layout(layout: NeuronLayout, varphi: F) -> Option<([F; N], [F; N])> {
        match layout {
            NeuronLayout::Published => {
                if N != 7 {
                    return None;
                }
                let mu = [-1.2, -1.0 / 1.5, -1.0 / 3.0, 0.0, 1.0 / 3.0, 1.0 / 1.5, 1.2];
                let sg = [0.5, 0.5, 0.25, 0.25, 0.25, 0.5, 0.5];
                let mut c = [F::ZERO; N];
                let mut w = [F::ZERO; N];
                for i in 0..N {
                    c[i] = F::c(mu[i]) * varphi;
                    w[i] = F::c(sg[i]) * varphi;
                }
                Some((c, w))
            }
            NeuronLayout::Uniform { span_varphi, width_varphi } => {
                let mut c = [F::ZERO; N];
                let w = [F::c(width_varphi) * varphi; N];
                for (i, ci) in c.iter_mut().enumerate() {
                    let x = if N == 1 { 0.0 } else { -span_varphi + 2.0 * span_varphi * i as f64 / (N - 1) as f64 };
                    *ci = F::c(x) * varphi;
                }
                Some((c, w))
            }
        }
    }

    /// `psi(s)`; activations that would be subnormal (below about 1e-38 in `f32`) are 0.
    pub fn activate(&self, s: F) -> [F; N] {
        let mut psi = [F::ZERO; N];
        for ((p, c), k) in psi.iter_mut().zip(&self.centers).zip(&self.inv_widths) {
            let z = (s - *c) * *k;
            *p = (z * z).exp_neg();
        }
        psi
    }
}

impl<F: Real, const N: usize> DisturbanceEstimate<F> for GaussianNetwork<F, N> {
    fn update(&mut self, s: F, dt: F) -> F {
        self.activations = self.activate(s);
        let mut d = F::ZERO;
        for i in 0..N {
            self.weights[i] += self.nu * s * self.activations[i] * dt;
            d += self.weights[i] * self.activations[i];
        }
        d
    }
    fn reset(&mut self) {
        self.weights = [F::ZERO; N];
        self.activations = [F::ZERO; N];
    }
    fn weights(&self) -> &[F] {
        &self.weights
    }
}
