//! The link as a rapier multibody (reduced coordinates) with the multibody's own joint springs.
//!
//! A fixed ground body is the multibody root; the hub hangs on it by a revolute joint about `+z`,
//! each segment on the previous by a revolute joint whose spring and damper come from the
//! [`LinkModel`]. Rapier's default damping of 0.1 N m s/rad on every dof is overwritten. Segments
//! carry their boxes as inert colliders (no collision groups), so the engine holds the same shapes the
//! URDF shows; their mass properties come from the model, not from collider density.
//!
//! # Spring discretisation and numerical damping
//! Rapier integrates a joint spring implicitly over each solver substep `h = dt / iterations`
//! (backward Euler in the spring force), which damps mode `n` by about `zeta_num = omega_n h / 2`.
//! [`ChainParams::spring_theta`] (`beta`) adds a compensating negative damping
//! `c = -(1 - beta) k h` to every elastic joint, which turns the scheme into a theta-method with
//! `zeta_num ~ beta omega h / 2`; it is unconditionally stable for `beta >= 0.5`. The default
//! (`dt = 1e-3`, 2 iterations, `beta = 0.5`) was chosen by measurement; the numerical damping it
//! leaves is pinned by a test (`tests/link.rs`) and quoted in docs/validation.md.

use rapier3d_f64::prelude::*;

use super::geometry::box_cuboid;
use super::kinematics::{PlanarChain, TipKinematics};
use super::model::{HubCondition, LinkModel};
use super::range::{positive, OutOfRange};

/// Integration settings of the rapier chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainParams {
    /// Physics step (s). (default: `1e-3`)
    pub dt_secs: f64,
    /// Rapier solver iterations per step; each is a substep of `dt / iterations`. (default: `2`)
    pub solver_iterations: usize,
    /// Spring theta-method parameter `beta` in `[0.5, 1]`; 1 is rapier's own backward Euler.
    /// (default: `0.5`)
    pub spring_theta: f64,
    /// The hub free on its revolute joint, or held still (a fixed root). (default: free)
    pub hub: HubCondition,
}

impl Default for ChainParams {
    fn default() -> Self {
        Self { dt_secs: 1e-3, solver_iterations: 2, spring_theta: 0.5, hub: HubCondition::Free }
    }
}

impl ChainParams {
    /// Checks the settings: a positive step, 1 to 64 iterations, `spring_theta` in `[0.5, 1]`.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        positive("dt_secs", self.dt_secs)?;
        if !(1..=64).contains(&self.solver_iterations) {
            return Err(OutOfRange::new("solver_iterations", format!("{} must lie in 1..=64", self.solver_iterations)));
        }
        if !(0.5..=1.0).contains(&self.spring_theta) {
            return Err(OutOfRange::new(
                "spring_theta",
                format!("{} must lie in [0.5, 1] (stability)", self.spring_theta),
            ));
        }
        Ok(())
    }
}

/// Why the chain could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum ChainError {
    /// A setting is out of range.
    #[error("chain setting {0}")]
    Param(#[from] OutOfRange),
    /// Rapier refused a joint.
    #[error("rapier refused joint {0}")]
    Joint(usize),
}

/// Generalised state of the chain.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainState {
    /// Simulation time (s).
    pub time_secs: f64,
    /// `[theta, phi_1 .. phi_N]` (rad).
    pub q: Vec<f64>,
    /// Their rates (rad/s).
    pub qd: Vec<f64>,
    /// Their accelerations over the last step, `(qd[k] - qd[k-1]) / dt` (rad/s^2).
    pub qdd: Vec<f64>,
}

/// The rapier multibody chain.
pub struct RapierChain {
    world: PhysicsWorld,
    params: ChainParams,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<MultibodyJointHandle>,
    planar: PlanarChain,
    state: ChainState,
    /// Per joint handle: (stiffness, physical damping).
    joint_kc: Vec<(f64, f64)>,
}

impl RapierChain {
    /// Builds the chain at rest in its straight configuration.
    pub fn new(model: &LinkModel, params: ChainParams) -> Result<Self, ChainError> {
        params.validate()?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = params.dt_secs;
        world.integration_parameters.num_solver_iterations = params.solver_iterations;

        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let mut bodies = Vec::with_capacity(model.bodies.len());
        for (b, body) in model.bodies.iter().enumerate() {
            let origin = model.joint_position_m(b);
            let rb = if b == 0 && params.hub == HubCondition::Clamped {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            let rb = rb
                .translation(Vector::new(origin[0], origin[1], origin[2]))
                .additional_mass_properties(body.mass.to_parry(origin))
                .can_sleep(false);
            let h = world.insert_body(rb);
            for v in &body.visuals {
                let c = [v.center_m[0] - origin[0], v.center_m[1] - origin[1], v.center_m[2] - origin[2]];
                let collider = ColliderBuilder::new(SharedShape::new(box_cuboid(v)))
                    .translation(Vector::new(c[0], c[1], c[2]))
                    .density(0.0)
                    .collision_groups(InteractionGroups::none())
                    .solver_groups(InteractionGroups::none());
                world.colliders.insert_with_parent(collider, h, &mut world.bodies);
            }
            bodies.push(h);
        }

        let mut joints = Vec::with_capacity(model.bodies.len());
        let first = usize::from(params.hub == HubCondition::Clamped);
        for b in first..model.bodies.len() {
            let (parent, anchor) = if b == 0 {
                (ground, [0.0; 3])
            } else {
                let a = model.joint_position_m(b);
                let p = model.joint_position_m(b - 1);
                (bodies[b - 1], [a[0] - p[0], a[1] - p[1], a[2] - p[2]])
            };
            let joint = RevoluteJointBuilder::new(Vector::Z)
                .local_anchor1(Vector::new(anchor[0], anchor[1], anchor[2]))
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false);
            let handle = world.multibody_joints.insert(parent, bodies[b], joint, true).ok_or(ChainError::Joint(b))?;
            joints.push(handle);
        }
        let mut joint_kc = Vec::with_capacity(joints.len());
        for (i, &handle) in joints.iter().enumerate() {
            let b = i + first;
            let (mb, link_id) = world.multibody_joints.get_mut(handle).ok_or(ChainError::Joint(b))?;
            let (k, r, c) = if b == 0 {
                (0.0, 0.0, model.hub_joint.damping_nms_per_rad)
            } else {
                let j = &model.elastic[b - 1];
                (j.stiffness_nm_per_rad, j.spring_reference_rad, j.damping_nms_per_rad)
            };
            let link = mb.link_mut(link_id).ok_or(ChainError::Joint(b))?;
            link.joint.set_spring(3, k, r);
            joint_kc.push((k, c));
        }
        let n = model.dofs();
        let state = ChainState { time_secs: 0.0, q: vec![0.0; n], qd: vec![0.0; n], qdd: vec![0.0; n] };
        let mut chain = Self { world, params, bodies, joints, planar: PlanarChain::new(model), state, joint_kc };
        chain.apply_damping();
        chain.read_state();
        Ok(chain)
    }

    /// Writes every dof's damping: the physical damping plus the spring compensation
    /// `-(1 - beta) k h` for the current substep `h` (rapier's default 0.1 N m s/rad is replaced).
    fn apply_damping(&mut self) {
        let h = self.params.dt_secs / self.params.solver_iterations as f64;
        let beta = self.params.spring_theta;
        for (&handle, &(k, c)) in self.joints.iter().zip(&self.joint_kc) {
            if let Some((mb, link_id)) = self.world.multibody_joints.get_mut(handle) {
                if let Some(dof) = mb.link(link_id).map(|l| l.assembly_id()) {
                    mb.damping_mut()[dof] = c - (1.0 - beta) * k * h;
                }
            }
        }
    }

    /// Changes the physics step (the spring compensation follows). Cheap when `dt_secs` is unchanged.
    pub fn set_dt(&mut self, dt_secs: f64) {
        if dt_secs != self.params.dt_secs {
            self.params.dt_secs = dt_secs;
            self.world.integration_parameters.dt = dt_secs;
            self.apply_damping();
        }
    }

    /// The integration settings.
    pub fn params(&self) -> &ChainParams {
        &self.params
    }

    /// Planar geometry of the model (for kinematics and energy).
    pub fn planar(&self) -> &PlanarChain {
        &self.planar
    }

    fn first_dof(&self) -> usize {
        usize::from(self.params.hub == HubCondition::Clamped)
    }

    fn read_coords(&self, q: &mut [f64], qd: &mut [f64]) {
        let first = self.first_dof();
        if first == 1 {
            q[0] = 0.0;
            qd[0] = 0.0;
        }
        for (i, &handle) in self.joints.iter().enumerate() {
            if let Some((mb, link_id)) = self.world.multibody_joints.get(handle) {
                if let Some(link) = mb.link(link_id) {
                    q[i + first] = link.joint.coords()[3];
                    qd[i + first] = mb.joint_velocity(link)[0];
                }
            }
        }
    }

    fn read_state(&mut self) {
        let mut q = std::mem::take(&mut self.state.q);
        let mut qd = std::mem::take(&mut self.state.qd);
        self.read_coords(&mut q, &mut qd);
        self.state.q = q;
        self.state.qd = qd;
    }

    /// Advances one physics step with the hub torque (N m) held over it; `tip_torque_nm` acts on the
    /// last segment (for excitation in mode measurements; 0 in normal runs).
    pub fn step_with(&mut self, hub_torque_nm: f64, tip_torque_nm: f64) {
        let hub = self.bodies[0];
        let tip = self.bodies[self.bodies.len() - 1];
        for h in [hub, tip] {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.reset_torques(false);
            }
        }
        for (h, t) in [(hub, hub_torque_nm), (tip, tip_torque_nm)] {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.add_torque(Vector::new(0.0, 0.0, t), false);
            }
        }
        // qdd holds the old velocities until the difference is taken (no allocation per step).
        self.state.qdd.copy_from_slice(&self.state.qd);
        self.world.step();
        self.read_state();
        let inv_dt = 1.0 / self.params.dt_secs;
        for (a, new) in self.state.qdd.iter_mut().zip(&self.state.qd) {
            *a = (new - *a) * inv_dt;
        }
        self.state.time_secs += self.params.dt_secs;
    }

    /// Advances one physics step with the hub torque held (N m).
    pub fn step(&mut self, hub_torque_nm: f64) {
        self.step_with(hub_torque_nm, 0.0);
    }

    /// The current state.
    pub fn state(&self) -> &ChainState {
        &self.state
    }

    /// Sets the generalised velocities (rad/s), e.g. to start spinning; `qd[0]` is ignored when the
    /// hub is clamped.
    pub fn set_velocities(&mut self, qd: &[f64]) {
        let first = self.first_dof();
        for (i, &handle) in self.joints.iter().enumerate() {
            if let Some((mb, link_id)) = self.world.multibody_joints.get_mut(handle) {
                let dof = mb.link(link_id).map(|l| l.assembly_id());
                if let Some(dof) = dof {
                    mb.generalized_velocity_mut()[dof] = qd[i + first];
                }
            }
        }
        self.read_state();
    }

    /// Tip kinematics from the current state.
    pub fn tip(&self) -> TipKinematics {
        self.planar.tip(&self.state.q, &self.state.qd, &self.state.qdd)
    }

    /// Kinetic plus spring energy (J).
    pub fn energy_j(&self) -> f64 {
        self.planar.kinetic_energy_j(&self.state.q, &self.state.qd) + self.planar.spring_energy_j(&self.state.q)
    }

    /// Poses of every body's frame as rapier holds them: `(x, y, angle about z)`.
    pub fn body_poses(&self) -> Vec<[f64; 3]> {
        self.bodies
            .iter()
            .filter_map(|&h| self.world.bodies.get(h))
            .map(|rb| {
                let p = rb.position();
                let t = p.translation;
                let (axis, angle) = p.rotation.to_axis_angle();
                [t.x, t.y, angle * axis.z.signum()]
            })
            .collect()
    }

    /// Mass and inertia about z of every body as the engine holds them, `(mass, com in body frame, Izz
    /// about com)`.
    pub fn body_mass_properties(&self) -> Vec<(f64, [f64; 3], f64)> {
        self.bodies
            .iter()
            .filter_map(|&h| self.world.bodies.get(h))
            .map(|rb| {
                let mp = rb.mass_properties().local_mprops;
                let c = mp.local_com;
                let i = mp.reconstruct_inertia_matrix();
                (mp.mass(), [c.x, c.y, c.z], i.z_axis.z)
            })
            .collect()
    }

    /// The collider shapes attached to body `b`, as half extents.
    pub fn collider_half_extents(&self, b: usize) -> Vec<[f64; 3]> {
        let Some(rb) = self.world.bodies.get(self.bodies[b]) else {
            return vec![];
        };
        rb.colliders()
            .iter()
            .filter_map(|&c| self.world.colliders.get(c))
            .filter_map(|c| c.shape().as_cuboid().map(|cu| [cu.half_extents.x, cu.half_extents.y, cu.half_extents.z]))
            .collect()
    }
}
