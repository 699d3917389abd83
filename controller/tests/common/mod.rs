//! Shared helpers for the controller tests (included with `mod common;`).
#![allow(dead_code)]

/// SplitMix64: a seeded generator with no dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The ideal plant of the Lyapunov argument: a rigid hub `J theta'' = tau` behind the paper's
/// first-order actuator `tau' = -gamma (tau - b u)`, so `theta''' = (gamma / J)(b u - tau)` and, for
/// the surface with `alpha_u = 0`, `Ms = alpha_a gamma b / J`. Integrated exactly enough by RK4 at a
/// fine step.
pub struct IdealPlant {
    pub j: f64,
    pub gamma: f64,
    pub b: f64,
    pub x: [f64; 3], // theta, theta', tau
}

impl IdealPlant {
    /// A plant whose true Ms equals `ms` for `alpha_a`.
    pub fn with_ms(ms: f64, alpha_a: f64) -> Self {
        let (j, gamma) = (0.01, 100.0);
        Self { j, gamma, b: ms * j / (alpha_a * gamma), x: [0.0; 3] }
    }
    fn f(&self, x: [f64; 3], u: f64) -> [f64; 3] {
        [x[1], x[2] / self.j, -self.gamma * (x[2] - self.b * u)]
    }
    pub fn step(&mut self, u: f64, dt: f64) {
        let n = 10;
        let h = dt / n as f64;
        for _ in 0..n {
            let k1 = self.f(self.x, u);
            let add = |x: [f64; 3], k: [f64; 3], s: f64| [x[0] + s * k[0], x[1] + s * k[1], x[2] + s * k[2]];
            let k2 = self.f(add(self.x, k1, h / 2.0), u);
            let k3 = self.f(add(self.x, k2, h / 2.0), u);
            let k4 = self.f(add(self.x, k3, h), u);
            for i in 0..3 {
                self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    pub fn accel(&self) -> f64 {
        self.x[2] / self.j
    }
}
