//! The link as a rapier multibody (reduced coordinates) with the multibody's own joint springs.
//!
//! A fixed ground body is the multibody root; the hub hangs on it by a revolute joint about `+z`,
//! each segment on the previous by a revolute joint whose spring and damper come from the
//! [`LinkModel`]. Rapier's default damping of 0.1 N m s/rad on every dof is overwritten. Segments
//! carry their boxes as inert colliders (no collision groups), so the engine holds the same shapes the
//! URDF shows; their mass properties come from the model, not from collider density.
//!
//! # Spring discretisation and numerical damping
//! Two schemes ([`SpringScheme`]):
//! - **explicit** (the default where it is stable): each elastic joint's spring torque
//!   `tau_i = -k_i (q_i - r_i)` is taken from the state at the step's start and applied as a joint
//!   torque (`tau_i` on body `i`, its reaction on body `i - 1`); the physical joint damping stays
//!   implicit in the joint (rapier's multibody damping); one solver iteration, so one mass matrix per
//!   step. MuJoCo's `implicitfast`. A mode of frequency `omega` and damping ratio `zeta` is stable
//!   while `omega^2 h^2 < 4 + 4 zeta omega h`, that is `h < (2 / omega) (zeta + sqrt(1 + zeta^2))`;
//!   its numerical damping is `-zeta^2 omega h` to first order (none undamped), under 1e-5 on mode 1
//!   at the shipped steps.
//!   [`explicit_step_limit`] checks every mode of the chain's lumped model, with a margin of 10%
//!   for the coupling that modal damping ratios leave out.
//! - **implicit** (rapier's own springs): integrated implicitly over each solver substep `h = dt /
//!   iterations` (backward Euler in the spring force), which damps mode `n` by about `zeta_num =
//!   omega_n h / 2`. [`ChainParams::spring_theta`] (`beta`) adds a compensating negative damping
//!   `c = -(1 - beta) k h` to every elastic joint, which turns the scheme into a theta-method with
//!   `zeta_num ~ beta omega h / 2`; it is unconditionally stable for `beta >= 0.5`. The numerical
//!   damping it leaves is pinned by a test (`tests/link.rs`) and quoted in docs/validation.md.
//!
//! `auto` takes the explicit scheme where the step allows it and the implicit one elsewhere
//! ([`resolve_scheme`] says why); a step made longer later ([`RapierChain::set_dt`]) is checked
//! again.

use rapier3d_f64::prelude::*;

use super::geometry::box_cuboid;
use super::kinematics::{PlanarChain, TipKinematics};
use super::lumped::LumpedModel;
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
    /// How the joint springs are integrated. (default: `auto`)
    pub spring_scheme: SpringScheme,
}

impl Default for ChainParams {
    fn default() -> Self {
        Self {
            dt_secs: 1e-3,
            solver_iterations: 2,
            spring_theta: 0.5,
            hub: HubCondition::Free,
            spring_scheme: SpringScheme::Auto,
        }
    }
}

/// How the rapier chain integrates its joint springs (the module's notes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SpringScheme {
    /// Explicit where every mode is stable at the step, implicit elsewhere.
    #[default]
    Auto,
    /// Spring torques from the step's start, implicit joint damping, one solver iteration; refused
    /// where a mode would be unstable at the step.
    Explicit,
    /// Rapier's implicit joint springs over `solver_iterations` substeps with the `spring_theta`
    /// compensation.
    Implicit,
}

/// The longest step at which the explicit springs are stable, and the mode that sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepLimit {
    /// The longest stable step, with the 10% margin (s).
    pub h_max_secs: f64,
    /// The mode that sets it (1 the lowest flexible mode).
    pub mode: usize,
    /// Its frequency (Hz) and damping ratio.
    pub freq_hz: f64,
    /// Its damping ratio.
    pub zeta: f64,
}

/// The explicit springs' longest stable step for `model` with the hub as `hub`: over every mode of
/// its lumped model, `0.9 (2 / omega) (zeta + sqrt(1 + zeta^2))`.
pub fn explicit_step_limit(model: &LinkModel, hub: HubCondition) -> StepLimit {
    let modes = LumpedModel::from_model(model).modes(hub);
    let mut limit = StepLimit { h_max_secs: f64::INFINITY, mode: 0, freq_hz: 0.0, zeta: 0.0 };
    for (i, (&w, &z)) in modes.omega_radps.iter().zip(&modes.damping_ratio).enumerate() {
        if w > 0.0 {
            let h = 0.9 * (2.0 / w) * (z + (1.0 + z * z).sqrt());
            if h < limit.h_max_secs {
                limit = StepLimit { h_max_secs: h, mode: i + 1, freq_hz: w / std::f64::consts::TAU, zeta: z };
            }
        }
    }
    limit
}

/// The scheme a chain of `model` runs with `params` (explicit or implicit), and a note where `auto`
/// had to fall back to the implicit springs; the explicit scheme asked for where a mode would be
/// unstable is refused.
pub fn resolve_scheme(model: &LinkModel, params: &ChainParams) -> Result<(SpringScheme, Option<String>), ChainError> {
    scheme_at(&explicit_step_limit(model, params.hub), params)
}

/// [`resolve_scheme`] against a limit computed already.
fn scheme_at(limit: &StepLimit, params: &ChainParams) -> Result<(SpringScheme, Option<String>), ChainError> {
    if params.spring_scheme == SpringScheme::Implicit {
        return Ok((SpringScheme::Implicit, None));
    }
    if params.dt_secs <= limit.h_max_secs {
        return Ok((SpringScheme::Explicit, None));
    }
    let why = format!(
        "the explicit springs are unstable at the step {:.4e} s: mode {} ({:.1} Hz, damping ratio {:.2e}) needs a step under {:.4e} s",
        params.dt_secs, limit.mode, limit.freq_hz, limit.zeta, limit.h_max_secs
    );
    match params.spring_scheme {
        SpringScheme::Explicit => Err(ChainError::Unstable(why)),
        _ => Ok((SpringScheme::Implicit, Some(format!("{why}; the rapier chain integrates its springs implicitly (physics.spring_scheme = \"implicit\", numerical damping about beta omega h / 2 per mode)")))),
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
    /// The explicit springs were asked for at a step where they are unstable.
    #[error("physics.spring_scheme = \"explicit\": {0}; shorten physics.dt_max_secs, add damping, or take \"auto\" or \"implicit\"")]
    Unstable(String),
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
    /// Per joint handle: (stiffness, rest angle, physical damping).
    joint_krc: Vec<(f64, f64, f64)>,
    /// The scheme in use (explicit or implicit), and why `auto` fell back, if it did.
    scheme: SpringScheme,
    note: Option<String>,
    /// The explicit springs' stability limit (computed once: a longer step is checked against it).
    limit: StepLimit,
}

impl RapierChain {
    /// Builds the chain at rest in its straight configuration.
    pub fn new(model: &LinkModel, params: ChainParams) -> Result<Self, ChainError> {
        params.validate()?;
        let limit = explicit_step_limit(model, params.hub);
        let (scheme, note) = scheme_at(&limit, &params)?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = params.dt_secs;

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
        let mut joint_krc = Vec::with_capacity(joints.len());
        for i in 0..joints.len() {
            let b = i + first;
            joint_krc.push(if b == 0 {
                (0.0, 0.0, model.hub_joint.damping_nms_per_rad)
            } else {
                let j = &model.elastic[b - 1];
                (j.stiffness_nm_per_rad, j.spring_reference_rad, j.damping_nms_per_rad)
            });
        }
        let n = model.dofs();
        let state = ChainState { time_secs: 0.0, q: vec![0.0; n], qd: vec![0.0; n], qdd: vec![0.0; n] };
        let planar = PlanarChain::new(model);
        let mut chain = Self { world, params, bodies, joints, planar, state, joint_krc, scheme, note, limit };
        chain.apply_scheme()?;
        chain.read_state();
        Ok(chain)
    }

    /// Sets the joints, the damping and the iterations for the scheme in use: the explicit scheme's
    /// springs off in rapier (the step applies them), the physical damping alone and one iteration;
    /// the implicit scheme's springs in rapier, the damping with the spring compensation `-(1 - beta)
    /// k h` for the current substep `h` and the scenario's iterations. Rapier's default 0.1 N m s/rad
    /// is replaced either way.
    fn apply_scheme(&mut self) -> Result<(), ChainError> {
        let explicit = self.scheme == SpringScheme::Explicit;
        let iterations = if explicit { 1 } else { self.params.solver_iterations };
        self.world.integration_parameters.num_solver_iterations = iterations;
        let h = self.params.dt_secs / iterations as f64;
        let beta = self.params.spring_theta;
        let first = self.first_dof();
        for (i, (&handle, &(k, r, c))) in self.joints.iter().zip(&self.joint_krc).enumerate() {
            let (mb, link_id) = self.world.multibody_joints.get_mut(handle).ok_or(ChainError::Joint(i + first))?;
            let link = mb.link_mut(link_id).ok_or(ChainError::Joint(i + first))?;
            link.joint.set_spring(3, if explicit { 0.0 } else { k }, r);
            let dof = link.assembly_id();
            mb.damping_mut()[dof] = if explicit { c } else { c - (1.0 - beta) * k * h };
        }
        Ok(())
    }

    /// The scheme the springs run with (explicit or implicit).
    pub fn spring_scheme(&self) -> SpringScheme {
        self.scheme
    }

    /// Why `auto` runs the implicit springs, where it does.
    pub fn scheme_note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// Changes the physics step (the spring compensation follows). Cheap when `dt_secs` is unchanged.
    /// A step longer than the explicit springs allow turns them implicit (with the note
    /// [`RapierChain::scheme_note`] gives), whatever `spring_scheme` asked.
    pub fn set_dt(&mut self, dt_secs: f64) {
        if dt_secs != self.params.dt_secs {
            let longer = dt_secs > self.params.dt_secs;
            self.params.dt_secs = dt_secs;
            self.world.integration_parameters.dt = dt_secs;
            if longer && self.scheme == SpringScheme::Explicit {
                let p = ChainParams { spring_scheme: SpringScheme::Auto, ..self.params };
                if let Ok((scheme, note)) = scheme_at(&self.limit, &p) {
                    self.scheme = scheme;
                    self.note = self.note.take().or(note);
                }
            }
            // The joints exist (they were set when the chain was built): nothing can be refused.
            let _ = self.apply_scheme();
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
        let explicit = self.scheme == SpringScheme::Explicit;
        let ends = [hub, tip];
        for &h in if explicit { &self.bodies[..] } else { &ends[..] } {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.reset_torques(false);
            }
        }
        for (h, t) in [(hub, hub_torque_nm), (tip, tip_torque_nm)] {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.add_torque(Vector::new(0.0, 0.0, t), false);
            }
        }
        if explicit {
            // Each elastic joint's spring from the state at the step's start: on its child body,
            // and its reaction on the parent (the joint's generalised force alone).
            let first = self.first_dof();
            for (i, &(k, r, _)) in self.joint_krc.iter().enumerate() {
                let b = i + first;
                if b == 0 || k == 0.0 {
                    continue;
                }
                let tau = -k * (self.state.q[b] - r);
                for (body, t) in [(self.bodies[b], tau), (self.bodies[b - 1], -tau)] {
                    if let Some(rb) = self.world.bodies.get_mut(body) {
                        rb.add_torque(Vector::new(0.0, 0.0, t), false);
                    }
                }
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

    /// The energy the integrator keeps (J): under the explicit springs (symplectic Euler in the
    /// springs) the kinetic plus spring energy less `(h / 2) sum k_i q_i' (q_i - r_i)`, which an
    /// undamped chain conserves exactly in the linear range and converges to [`RapierChain::energy_j`]
    /// as `h -> 0`; under the implicit springs the energy itself.
    pub fn discrete_energy_j(&self) -> f64 {
        let e = self.energy_j();
        if self.scheme != SpringScheme::Explicit {
            return e;
        }
        let first = self.first_dof();
        let cross: f64 = self
            .joint_krc
            .iter()
            .enumerate()
            .filter(|(i, _)| i + first > 0)
            .map(|(i, &(k, r, _))| k * self.state.qd[i + first] * (self.state.q[i + first] - r))
            .sum();
        e - 0.5 * self.params.dt_secs * cross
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
