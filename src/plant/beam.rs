//! From beam properties to a chain of rigid segments, and the Euler-Bernoulli continuum reference.

use super::geometry::{disk_mass_props, StripSegment};
use super::lumped::LumpedModel;
use super::model::{BeamProperties, Body, ElasticJoint, HubJoint, LinkModel, MassProps};

/// Where the springs go along the link (docs/physics.md#how-the-chain-converges-to-the-beam).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Hash,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
    schemars::JsonSchema,
)]
pub enum Layout {
    /// Springs `EI/d` at the midpoints of N equal primary segments: half a segment fixed to the hub,
    /// N-1 full bodies, a half-length tip body. Second order, from above ("layout C"). The default.
    #[default]
    #[serde(rename = "midpoint")]
    #[value(name = "midpoint")]
    Midpoint,
    /// N equal segments, springs `EI/d`, the first at the hub root. First order, too soft ("layout A").
    #[serde(rename = "naive")]
    #[value(name = "naive")]
    Naive,
    /// As [`Layout::Naive`] but the root spring is `2 EI/d`. Second order, from below ("layout B").
    #[serde(rename = "root-2ei")]
    #[value(name = "root-2ei")]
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
                let w1 = LumpedModel::from_model(&model).modes(crate::plant::model::HubCondition::Free).omega_radps[0];
                let beta = 2.0 * zeta / w1;
                model.elastic.iter_mut().for_each(|j| j.damping_nms_per_rad = beta * j.stiffness_nm_per_rad);
            }
        }
        Ok(model)
    }
}
