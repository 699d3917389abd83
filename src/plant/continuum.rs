//! The Euler-Bernoulli beam on a hub (docs/physics.md#the-euler-bernoulli-beam-on-a-hub): the continuum every chain converges to,
//! and the reference its modes are checked against.

use super::model::BeamProperties;
pub use super::model::HubCondition;

/// Euler-Bernoulli beam on a hub (docs/physics.md#the-euler-bernoulli-beam-on-a-hub): the continuum the chain converges to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerBernoulli {
    /// The beam.
    pub props: BeamProperties,
}

impl EulerBernoulli {
    /// The frequency function `f(lambda)`, divided by `cosh(lambda)` (and by `J_r` when clamped) so
    /// it stays of order one; its roots are the eigenvalues `lambda_n = beta_n L`.
    pub fn characteristic(&self, lambda: f64, hub: HubCondition) -> f64 {
        let p = &self.props;
        let rho_a = p.rho_a_kgpm();
        let mu = p.tip_mass_kg / (rho_a * p.length_m);
        let jt = p.tip_inertia_kgm2 / (rho_a * p.length_m.powi(3));
        let l = lambda;
        let (s, c) = l.sin_cos();
        // sinh/cosh divided by cosh: S~ = tanh, C~ = 1; and plain terms get 1/cosh.
        let ich = 1.0 / l.cosh();
        let sh = l.tanh();
        let one_p_cc = ich + c; // (1 + c C) / C
        let one_m_cc = ich - c; // (1 - c C) / C
        let sc_m_cs = s - c * sh; // (s C - c S) / C
        let sc_p_cs = s + c * sh; // (s C + c S) / C
        let ss = s * sh; // s S / C
        match hub {
            HubCondition::Free => {
                let jr = p.hub_inertia_kgm2 / (rho_a * p.length_m.powi(3));
                jr * l.powi(3) * one_p_cc + sc_m_cs + 2.0 * mu * l * ss - jr * mu * l.powi(4) * sc_m_cs
                    + 2.0 * jt * l.powi(3) * c
                    - jr * jt * l.powi(6) * sc_p_cs
                    - jt * mu * l.powi(4) * sc_m_cs
                    + jr * jt * mu * l.powi(7) * one_m_cc
            }
            HubCondition::Clamped => {
                // The free-hub equation divided by J_r, J_r -> infinity.
                l.powi(3) * one_p_cc - mu * l.powi(4) * sc_m_cs - jt * l.powi(6) * sc_p_cs
                    + jt * mu * l.powi(7) * one_m_cc
            }
        }
    }

    /// The first `count` eigenvalues `lambda_n` (roots of [`Self::characteristic`], zero excluded),
    /// found by a scan and bisection to machine precision.
    pub fn lambdas(&self, count: usize, hub: HubCondition) -> Vec<f64> {
        let f = |l: f64| self.characteristic(l, hub);
        let mut out = Vec::with_capacity(count);
        let step = 1e-3;
        let mut a = 1e-3;
        let mut fa = f(a);
        while out.len() < count && a < 1e3 {
            let b = a + step;
            let fb = f(b);
            if fa == 0.0 || fa.signum() != fb.signum() {
                let (mut lo, mut hi, mut flo) = (a, b, fa);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    let fm = f(mid);
                    if fm.signum() == flo.signum() && fm != 0.0 {
                        lo = mid;
                        flo = fm;
                    } else {
                        hi = mid;
                    }
                    if hi - lo <= 4.0 * f64::EPSILON * hi {
                        break;
                    }
                }
                out.push(0.5 * (lo + hi));
            }
            a = b;
            fa = fb;
        }
        out
    }

    /// The first `count` flexible natural frequencies (Hz).
    pub fn frequencies_hz(&self, count: usize, hub: HubCondition) -> Vec<f64> {
        let p = &self.props;
        let scale = (p.ei_nm2() / (p.rho_a_kgpm() * p.length_m.powi(4))).sqrt();
        self.lambdas(count, hub).into_iter().map(|l| l * l * scale / (2.0 * std::f64::consts::PI)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_jr(jr: f64) -> EulerBernoulli {
        let mut p = BeamProperties::default_device();
        p.hub_inertia_kgm2 = jr * p.rho_a_kgpm() * p.length_m.powi(3);
        EulerBernoulli { props: p }
    }

    #[test]
    fn clamped_free_eigenvalues_are_the_textbook_ones() {
        // 1 + cos l cosh l = 0: 1.875104, 4.694091, 7.854757, 10.995541 (docs/physics.md#the-euler-bernoulli-beam-on-a-hub).
        let l = with_jr(1.0).lambdas(4, HubCondition::Clamped);
        for (got, want) in l.iter().zip([1.875104, 4.694091, 7.854757, 10.995541]) {
            assert!((got - want).abs() < 2e-6, "{got} vs {want}");
        }
    }

    #[test]
    fn free_hub_eigenvalues_match_the_table() {
        // the table of docs/physics.md#the-euler-bernoulli-beam-on-a-hub, J_r = 1 and J_r = 0.1.
        for (jr, want) in
            [(1.0, [2.010003, 4.703794, 7.856824, 10.996293]), (0.1, [2.638925, 4.793771, 7.875653, 11.003104])]
        {
            let l = with_jr(jr).lambdas(4, HubCondition::Free);
            for (got, w) in l.iter().zip(want) {
                assert!((got - w).abs() < 2e-6, "J_r {jr}: {got} vs {w}");
            }
        }
    }

    #[test]
    fn default_device_frequencies_match_the_worked_example() {
        // docs/physics.md#the-euler-bernoulli-beam-on-a-hub: f = 6.419, 21.30, 57.53, 112.30 Hz (clamped 3.262, 20.44, 57.23, 112.15).
        let eb = EulerBernoulli { props: BeamProperties::default_device() };
        let f = eb.frequencies_hz(4, HubCondition::Free);
        for (got, want) in f.iter().zip([6.419, 21.30, 57.53, 112.30]) {
            assert!((got / want - 1.0).abs() < 1e-3, "{got} vs {want}");
        }
        let f = eb.frequencies_hz(4, HubCondition::Clamped);
        for (got, want) in f.iter().zip([3.262, 20.44, 57.23, 112.15]) {
            assert!((got / want - 1.0).abs() < 1e-3, "{got} vs {want}");
        }
    }

    #[test]
    fn clamped_beam_with_unit_tip_mass_ratio_gives_the_textbook_value() {
        // mu = 1, j_t = 0: lambda_1 = 1.24792 (docs/physics.md#the-euler-bernoulli-beam-on-a-hub).
        let mut p = BeamProperties::default_device();
        p.tip_mass_kg = p.link_mass_kg();
        let l = EulerBernoulli { props: p }.lambdas(1, HubCondition::Clamped);
        assert!((l[0] - 1.24792).abs() < 1e-5, "{}", l[0]);
    }
}
