//! From beam properties to a chain of rigid segments, and the Euler-Bernoulli continuum reference.

use crate::geometry::{disk_mass_props, MassProps, StripSegment};
use crate::lumped::LumpedModel;
use crate::model::{BeamProperties, Body, ElasticJoint, HubJoint, LinkModel};

/// Where the springs go along the link (physics.md section 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layout {
    /// Springs `EI/d` at the midpoints of N equal primary segments: half a segment fixed to the hub,
    /// N-1 full bodies, a half-length tip body. Second order, from above ("layout C"). The default.
    Midpoint,
    /// N equal segments, springs `EI/d`, the first at the hub root. First order, too soft ("layout A").
    Naive,
    /// As [`Layout::Naive`] but the root spring is `2 EI/d`. Second order, from below ("layout B").
    RootDouble,
}

impl Layout {
    /// All layouts, in a fixed order.
    pub const ALL: [Layout; 3] = [Layout::Midpoint, Layout::Naive, Layout::RootDouble];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Midpoint => "midpoint",
            Layout::Naive => "naive",
            Layout::RootDouble => "root-2ei",
        }
    }

    /// Parses [`Layout::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s)
    }
}

/// Structural damping of the elastic joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// No physical damping.
    None,
    /// Stiffness-proportional damping `c_j = beta k_j` with `beta = 2 zeta / omega_1`, so that the
    /// first free-hub mode of the chain has this damping ratio (and mode n has `zeta omega_n/omega_1`).
    FirstModeRatio(f64),
    /// The same viscous damping on every elastic joint (N m s/rad).
    PerJoint(f64),
}

/// Mass of the hub body itself (kg). It sits on the axis, so it has no effect on the planar
/// dynamics; URDF needs a positive mass.
pub const HUB_MASS_KG: f64 = 0.1;

/// Everything `flexlink model beam` needs to write a chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamSpec {
    /// The physical strip and hub.
    pub props: BeamProperties,
    /// Number of elastic elements N (>= 1).
    pub elements: usize,
    /// Segment layout.
    pub layout: Layout,
    /// Structural damping.
    pub damping: Damping,
}

/// Why a beam cannot be built.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum BeamError {
    /// A property is out of range.
    #[error("beam property `{field}` = {value}: {reason}")]
    Property {
        /// The property.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Why it was refused.
        reason: &'static str,
    },
    /// N must be at least 1.
    #[error("number of elements must be at least 1 (got {0})")]
    Elements(usize),
}

impl BeamSpec {
    /// The default device at N elements, midpoint layout, no damping.
    pub fn default_device(elements: usize) -> Self {
        Self { props: BeamProperties::default_device(), elements, layout: Layout::Midpoint, damping: Damping::None }
    }

    /// Checks the properties.
    pub fn validate(&self) -> Result<(), BeamError> {
        if self.elements == 0 {
            return Err(BeamError::Elements(0));
        }
        for (field, value) in self.props.fields() {
            let optional = matches!(field, "tip_mass_kg" | "tip_inertia_kgm2");
            if !value.is_finite() {
                return Err(BeamError::Property { field, value, reason: "must be finite" });
            }
            if optional && value < 0.0 {
                return Err(BeamError::Property { field, value, reason: "must be >= 0" });
            }
            if !optional && value <= 0.0 {
                return Err(BeamError::Property { field, value, reason: "must be > 0" });
            }
        }
        match self.damping {
            Damping::FirstModeRatio(z) | Damping::PerJoint(z) if !(z.is_finite() && z >= 0.0) => {
                Err(BeamError::Property { field: "damping", value: z, reason: "must be finite and >= 0" })
            }
            _ => Ok(()),
        }
    }

    /// Builds the chain.
    pub fn build(&self) -> Result<LinkModel, BeamError> {
        self.validate()?;
        let p = &self.props;
        let n = self.elements;
        let d = p.length_m / n as f64;
        let ei = p.ei_nm2();
        let seg =
            |x0: f64, x1: f64| StripSegment { x0_m: x0, x1_m: x1, thickness_m: p.thickness_m, width_m: p.width_m };

        // Segment extents per body (body 0 = hub) and the joint positions.
        let (hub_seg, body_segs, joint_x): (Option<StripSegment>, Vec<StripSegment>, Vec<f64>) = match self.layout {
            Layout::Midpoint => {
                let joints: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * d).collect();
                let mut segs = Vec::with_capacity(n);
                for (i, &x0) in joints.iter().enumerate() {
                    let x1 = if i + 1 == n { p.length_m } else { x0 + d };
                    segs.push(seg(x0, x1));
                }
                (Some(seg(0.0, 0.5 * d)), segs, joints)
            }
            Layout::Naive | Layout::RootDouble => {
                let joints: Vec<f64> = (0..n).map(|i| i as f64 * d).collect();
                let segs =
                    (0..n).map(|i| seg(joints[i], if i + 1 == n { p.length_m } else { (i + 1) as f64 * d })).collect();
                (None, segs, joints)
            }
        };
        let stiffness = |i: usize| {
            if i == 0 && self.layout == Layout::RootDouble {
                2.0 * ei / d
            } else {
                ei / d
            }
        };

        let hub_disk = disk_mass_props(HUB_MASS_KG, p.hub_inertia_kgm2, [0.0; 3]);
        let (hub_mass, hub_visuals) = match hub_seg {
            Some(s) => (hub_disk.combine(&s.mass_props(p.density_kgpm3)), vec![s.visual()]),
            None => (hub_disk, vec![]),
        };
        let mut bodies = vec![Body { name: "hub".into(), mass: hub_mass, visuals: hub_visuals }];
        let mut elastic = Vec::with_capacity(n);
        for (i, s) in body_segs.iter().enumerate() {
            let mut mass: MassProps = s.mass_props(p.density_kgpm3);
            if i + 1 == n && (p.tip_mass_kg > 0.0 || p.tip_inertia_kgm2 > 0.0) {
                mass = mass.combine(&disk_mass_props(p.tip_mass_kg, p.tip_inertia_kgm2, [p.length_m, 0.0, 0.0]));
            }
            bodies.push(Body { name: format!("segment_{}", i + 1), mass, visuals: vec![s.visual()] });
            elastic.push(ElasticJoint {
                name: format!("joint_{}", i + 1),
                position_m: [joint_x[i], 0.0, 0.0],
                stiffness_nm_per_rad: stiffness(i),
                damping_nms_per_rad: 0.0,
                spring_reference_rad: 0.0,
            });
        }
        let mut model = LinkModel {
            name: format!("flexlink_beam_{}_n{}", self.layout.name().replace('-', "_"), n),
            hub_joint: HubJoint { name: "hub_joint".into(), damping_nms_per_rad: 0.0 },
            bodies,
            elastic,
            tip_m: [p.length_m, 0.0, 0.0],
            beam: Some(*p),
        };
        match self.damping {
            Damping::None => {}
            Damping::PerJoint(c) => model.elastic.iter_mut().for_each(|j| j.damping_nms_per_rad = c),
            Damping::FirstModeRatio(zeta) => {
                let w1 = LumpedModel::from_model(&model).modes(false).omega_radps[0];
                let beta = 2.0 * zeta / w1;
                model.elastic.iter_mut().for_each(|j| j.damping_nms_per_rad = beta * j.stiffness_nm_per_rad);
            }
        }
        Ok(model)
    }
}

/// Boundary condition at the hub for the continuum reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HubCondition {
    /// The hub turns freely with its inertia.
    Free,
    /// The hub is clamped.
    Clamped,
}

/// Euler-Bernoulli beam on a hub (physics.md section 3): the continuum the chain converges to.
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
        // 1 + cos l cosh l = 0: 1.875104, 4.694091, 7.854757, 10.995541 (physics.md section 3).
        let l = with_jr(1.0).lambdas(4, HubCondition::Clamped);
        for (got, want) in l.iter().zip([1.875104, 4.694091, 7.854757, 10.995541]) {
            assert!((got - want).abs() < 2e-6, "{got} vs {want}");
        }
    }

    #[test]
    fn free_hub_eigenvalues_match_the_table() {
        // physics.md section 3 table, J_r = 1 and J_r = 0.1.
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
        // physics.md: f = 6.419, 21.30, 57.53, 112.30 Hz (clamped 3.262, 20.44, 57.23, 112.15).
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
        // mu = 1, j_t = 0: lambda_1 = 1.24792 (physics.md section 3).
        let mut p = BeamProperties::default_device();
        p.tip_mass_kg = p.link_mass_kg();
        let l = EulerBernoulli { props: p }.lambdas(1, HubCondition::Clamped);
        assert!((l[0] - 1.24792).abs() < 1e-5, "{}", l[0]);
    }
}
