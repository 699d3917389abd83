//! The one model of the link that every backend reads.
//!
//! A [`LinkModel`] is a planar serial chain in its rest (straight) configuration, expressed in the
//! *plane frame*: the common joint axis is `+z`, the hub joint sits at the origin, and the link points
//! along `+x`. Body 0 is the hub (it turns with the hub angle `theta`); body `i >= 1` hangs on elastic
//! joint `i`, whose relative angle is `phi_i`. The URDF loader produces it, the beam generator produces
//! it, and the rapier builder ([`super::chain`]), the lumped model ([`super::lumped`]) and the planar
//! kinematics ([`super::kinematics`]) consume it, so no two of them can disagree about a mass or a
//! spring.

/// The boundary condition at the hub: free to turn with its inertia, or held still.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HubCondition {
    /// The hub turns freely with its inertia.
    #[default]
    Free,
    /// The hub is clamped.
    Clamped,
}

/// Mass properties in plain arrays: mass, centre of mass and inertia tensor about the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProps {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass (m), in whatever frame the owner states (the plane frame at rest for bodies).
    pub com_m: [f64; 3],
    /// Inertia tensor about the centre of mass, axes of that frame (kg m^2).
    pub inertia_kgm2: [[f64; 3]; 3],
}

impl MassProps {
    /// No mass.
    pub const ZERO: Self = Self { mass_kg: 0.0, com_m: [0.0; 3], inertia_kgm2: [[0.0; 3]; 3] };
}

/// A box shown for (and colliding as) one rigid segment, in the plane frame at rest.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxVisual {
    /// Box centre in the plane frame at rest (m).
    pub center_m: [f64; 3],
    /// Full edge lengths along x, y, z (m).
    pub size_m: [f64; 3],
}

/// One rigid body of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// URDF link name.
    pub name: String,
    /// Mass properties; `com_m` in the plane frame at rest, inertia about the centre of mass.
    pub mass: MassProps,
    /// Boxes for display (and inert colliders); may be empty.
    pub visuals: Vec<BoxVisual>,
}

/// The revolute joint between the ground and the hub (the actuated coordinate `theta`).
#[derive(Clone, Debug, PartialEq)]
pub struct HubJoint {
    /// URDF joint name.
    pub name: String,
    /// Viscous damping of the hub bearing (N m s/rad). Drive friction belongs to the actuator model.
    pub damping_nms_per_rad: f64,
}

/// An elastic joint `i` (1-based in the physics, 0-based in `LinkModel::elastic`).
#[derive(Clone, Debug, PartialEq)]
pub struct ElasticJoint {
    /// URDF joint name.
    pub name: String,
    /// Joint position in the plane frame at rest (m).
    pub position_m: [f64; 3],
    /// Torsional spring on the relative angle (N m/rad).
    pub stiffness_nm_per_rad: f64,
    /// Viscous damping on the relative angle (N m s/rad).
    pub damping_nms_per_rad: f64,
    /// Spring rest angle (rad).
    pub spring_reference_rad: f64,
}

/// Physical properties of a uniform rectangular strip on a hub: the continuum the chain stands for.
/// (In scenario files every field defaults to the default device.)
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BeamProperties {
    /// Link length from the hub axis to the tip (m).
    pub length_m: f64,
    /// Strip width, out of the bending plane (m).
    pub width_m: f64,
    /// Strip thickness, in the bending plane (m).
    pub thickness_m: f64,
    /// Density (kg/m^3).
    pub density_kgpm3: f64,
    /// Young's modulus (Pa).
    pub youngs_modulus_pa: f64,
    /// Hub inertia about the joint axis, without the link (kg m^2).
    pub hub_inertia_kgm2: f64,
    /// Point mass at the tip (kg).
    pub tip_mass_kg: f64,
    /// Inertia of the tip payload about its own centre, about the joint axis (kg m^2).
    pub tip_inertia_kgm2: f64,
}

impl Default for BeamProperties {
    fn default() -> Self {
        Self::default_device()
    }
}

impl BeamProperties {
    /// The default device: a steel strip 0.5 m x 20 mm x 1 mm (E 200 GPa, 7850 kg/m^3) on a hub of
    /// 2e-3 kg m^2, no payload. Free-hub first mode 6.42 Hz (docs/physics.md#the-euler-bernoulli-beam-on-a-hub).
    pub fn default_device() -> Self {
        Self {
            length_m: 0.5,
            width_m: 0.020,
            thickness_m: 0.001,
            density_kgpm3: 7850.0,
            youngs_modulus_pa: 200e9,
            hub_inertia_kgm2: 2e-3,
            tip_mass_kg: 0.0,
            tip_inertia_kgm2: 0.0,
        }
    }

    /// Bending stiffness `E w t^3 / 12` (N m^2), bending in the plane of motion.
    pub fn ei_nm2(&self) -> f64 {
        self.youngs_modulus_pa * self.width_m * self.thickness_m.powi(3) / 12.0
    }

    /// Mass per unit length `rho w t` (kg/m).
    pub fn rho_a_kgpm(&self) -> f64 {
        self.density_kgpm3 * self.width_m * self.thickness_m
    }

    /// Link mass (kg).
    pub fn link_mass_kg(&self) -> f64 {
        self.rho_a_kgpm() * self.length_m
    }

    /// Link inertia about the hub axis, `rho A L^3 / 3` plus the payload (kg m^2).
    pub fn link_inertia_about_hub_kgm2(&self) -> f64 {
        self.rho_a_kgpm() * self.length_m.powi(3) / 3.0
            + self.tip_mass_kg * self.length_m.powi(2)
            + self.tip_inertia_kgm2
    }

    /// The values as (name, value) pairs, in a fixed order, for files and messages.
    pub fn fields(&self) -> [(&'static str, f64); 8] {
        [
            ("length_m", self.length_m),
            ("width_m", self.width_m),
            ("thickness_m", self.thickness_m),
            ("density_kgpm3", self.density_kgpm3),
            ("youngs_modulus_pa", self.youngs_modulus_pa),
            ("hub_inertia_kgm2", self.hub_inertia_kgm2),
            ("tip_mass_kg", self.tip_mass_kg),
            ("tip_inertia_kgm2", self.tip_inertia_kgm2),
        ]
    }
}

/// The planar flexible link: hub, elastic joints, bodies, tip point.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkModel {
    /// Robot name.
    pub name: String,
    /// The hub joint.
    pub hub_joint: HubJoint,
    /// `bodies[0]` is the hub; `bodies[i]` hangs on `elastic[i - 1]`.
    pub bodies: Vec<Body>,
    /// Elastic joints, from the hub outwards.
    pub elastic: Vec<ElasticJoint>,
    /// The tip point (where the accelerometer sits), on the last body, plane frame at rest (m).
    pub tip_m: [f64; 3],
    /// The continuum this chain was generated from, when known.
    pub beam: Option<BeamProperties>,
}

impl LinkModel {
    /// Number of elastic elements N.
    pub fn elements(&self) -> usize {
        self.elastic.len()
    }

    /// Number of generalised coordinates, `1 + N` (hub angle, then the elastic angles).
    pub fn dofs(&self) -> usize {
        1 + self.elastic.len()
    }

    /// Position of joint `j` in the plane frame at rest; joint 0 is the hub (the origin).
    pub fn joint_position_m(&self, j: usize) -> [f64; 3] {
        if j == 0 {
            [0.0; 3]
        } else {
            self.elastic[j - 1].position_m
        }
    }

    /// Joint stiffnesses, hub first (0 for the hub).
    pub fn stiffness_vector(&self) -> Vec<f64> {
        std::iter::once(0.0).chain(self.elastic.iter().map(|j| j.stiffness_nm_per_rad)).collect()
    }

    /// Joint dampings, hub first.
    pub fn damping_vector(&self) -> Vec<f64> {
        std::iter::once(self.hub_joint.damping_nms_per_rad)
            .chain(self.elastic.iter().map(|j| j.damping_nms_per_rad))
            .collect()
    }

    /// Total inertia about the hub axis at rest (kg m^2): `M_theta_theta` of the lumped model.
    pub fn inertia_about_hub_kgm2(&self) -> f64 {
        self.bodies
            .iter()
            .map(|b| {
                let [x, y, _] = b.mass.com_m;
                b.mass.mass_kg * (x * x + y * y) + b.mass.inertia_kgm2[2][2]
            })
            .sum()
    }
}
