//! What a run publishes, for every sink that shows it (the MCAP file, the live view) and for the
//! reader that reads it back: flexlink's own topics as JSON with their JSON schemas, each message
//! defined once, and the 3D view of the link in Foxglove's own messages
//! (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`, protobuf, from the Foxglove SDK).

use std::borrow::Cow;

use super::error::{IoError, Result};
use serde::Serialize;
use serde_json::json;

use flexlink_controller::{Command, Reference};

use crate::closed_loop::actuator::ActuatorOutput;
use crate::closed_loop::sample::{LoopSample, SensorSample, Truth};
use crate::plant::model::LinkModel;
use foxglove::messages::{
    Color, CubePrimitive, Duration, FrameTransform, FrameTransforms, Pose, Quaternion, SceneEntity, SceneUpdate,
    Timestamp, Vector3,
};

/// Every topic of a run.
pub const TOPICS: [&str; 7] = ["/reference", "/state", "/sensors", "/control", "/actuator", "/tf", "/scene"];

/// A message field's value as a column of a run's table: a number, a row of numbers, or text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell<'a> {
    /// A number (integers and booleans as numbers).
    Number(f64),
    /// A row of numbers (one column per entry).
    Numbers(&'a [f64]),
    /// Text.
    Text(&'a str),
}

/// A message field's JSON type (for the schema), how it is read back, and its cell in a table.
pub trait Field: Sized {
    /// Its JSON Schema type.
    const JSON_TYPE: &'static str;
    /// The value of a JSON field (`None` when missing or of another type).
    fn from_json(v: &serde_json::Value) -> Option<Self>;
    /// The value as a table's cell.
    fn cell(&self) -> Cell<'_>;
}

impl Field for f64 {
    const JSON_TYPE: &'static str = "number";
    /// JSON has no NaN: serde_json writes a non-finite number as `null`, read back as NaN.
    fn from_json(v: &serde_json::Value) -> Option<Self> {
        v.as_f64().or_else(|| v.is_null().then_some(f64::NAN))
    }
    fn cell(&self) -> Cell<'_> {
        Cell::Number(*self)
    }
}

impl Field for bool {
    const JSON_TYPE: &'static str = "boolean";
    fn from_json(v: &serde_json::Value) -> Option<Self> {
        v.as_bool()
    }
    fn cell(&self) -> Cell<'_> {
        Cell::Number(f64::from(u8::from(*self)))
    }
}

impl Field for u64 {
    const JSON_TYPE: &'static str = "integer";
    fn from_json(v: &serde_json::Value) -> Option<Self> {
        v.as_u64()
    }
    fn cell(&self) -> Cell<'_> {
        Cell::Number(*self as f64)
    }
}

impl Field for i64 {
    const JSON_TYPE: &'static str = "integer";
    fn from_json(v: &serde_json::Value) -> Option<Self> {
        v.as_i64()
    }
    fn cell(&self) -> Cell<'_> {
        Cell::Number(*self as f64)
    }
}

impl Field for i16 {
    const JSON_TYPE: &'static str = "integer";
    fn from_json(v: &serde_json::Value) -> Option<Self> {
        v.as_i64().and_then(|x| i16::try_from(x).ok())
    }
    fn cell(&self) -> Cell<'_> {
        Cell::Number(f64::from(*self))
    }
}

impl Field for Cow<'_, str> {
    const JSON_TYPE: &'static str = "string";
    fn from_json(v: &serde_json::Value) -> Option<Self> {
        v.as_str().map(|s| Cow::Owned(s.to_string()))
    }
    fn cell(&self) -> Cell<'_> {
        Cell::Text(self)
    }
}

impl Field for Cow<'_, [f64]> {
    const JSON_TYPE: &'static str = "array";
    fn from_json(v: &serde_json::Value) -> Option<Self> {
        v.as_array()?.iter().map(f64::from_json).collect::<Option<Vec<f64>>>().map(Cow::Owned)
    }
    fn cell(&self) -> Cell<'_> {
        Cell::Numbers(self)
    }
}

/// A message of flexlink's own topics, defined once: the struct written as JSON, its JSON schema
/// and its reader all come from the one list of fields.
macro_rules! message {
    ($(#[$m:meta])* $name:ident $(<$lt:lifetime>)? = $title:literal { $($(#[$fm:meta])* $field:ident: $ty:ty),* $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Debug, PartialEq, Serialize)]
        pub struct $name $(<$lt>)? {
            $($(#[$fm])* pub $field: $ty,)*
        }

        impl $(<$lt>)? $name $(<$lt>)? {
            /// The schema's name.
            pub const TITLE: &'static str = $title;

            /// Its JSON schema: an object with every field and its type.
            pub fn schema() -> Vec<u8> {
                let mut p = serde_json::Map::new();
                $(p.insert(stringify!($field).to_string(), property(<$ty as Field>::JSON_TYPE));)*
                serde_json::to_vec(&json!({"title": $title, "type": "object", "properties": p})).unwrap_or_default()
            }

            /// Each field's name and cell, in order.
            pub fn cells(&self, mut each: impl FnMut(&'static str, Cell<'_>)) {
                $(each(stringify!($field), <$ty as Field>::cell(&self.$field));)*
            }

            /// Reads a message back; the error names the first field missing or of another type.
            pub fn from_json(v: &serde_json::Value) -> Result<Self> {
                Ok(Self {
                    $($field: <$ty as Field>::from_json(&v[stringify!($field)]).ok_or(IoError::Message {
                        topic: $title,
                        field: stringify!($field),
                        expected: <$ty as Field>::JSON_TYPE,
                    })?,)*
                })
            }
        }
    };
}

fn property(json_type: &str) -> serde_json::Value {
    match json_type {
        "array" => json!({"type": "array", "items": {"type": "number"}}),
        other => json!({ "type": other }),
    }
}

message! {
    /// `/reference`: the reference and its derivatives.
    ReferenceMsg = "flexlink.Reference" {
        /// Desired hub angle (rad).
        theta_d_rad: f64,
        /// Its rate (rad/s).
        theta_d_dot_radps: f64,
        /// Its acceleration (rad/s^2).
        theta_d_ddot_radps2: f64,
        /// Its jerk (rad/s^3).
        theta_d_dddot_radps3: f64,
    }
}

message! {
    /// `/state`: the ground truth.
    StateMsg<'a> = "flexlink.State" {
        /// Hub angle (rad).
        hub_angle_rad: f64,
        /// Hub rate (rad/s).
        hub_velocity_radps: f64,
        /// Hub acceleration (rad/s^2).
        hub_acceleration_radps2: f64,
        /// Elastic joint angles (rad).
        elastic_angles_rad: Cow<'a, [f64]>,
        /// Elastic joint rates (rad/s).
        elastic_velocities_radps: Cow<'a, [f64]>,
        /// Tip deflection (m).
        tip_deflection_m: f64,
        /// Tangential acceleration at the accelerometer (m/s^2).
        tip_accel_tangential_mps2: f64,
        /// Radial acceleration at the accelerometer (m/s^2).
        tip_accel_radial_mps2: f64,
    }
}

message! {
    /// `/sensors`: what the controller saw.
    SensorsMsg = "flexlink.Sensors" {
        /// Measurement timestamp (us).
        timestamp_us: u64,
        /// Encoder count.
        encoder_count: i64,
        /// Hub angle the controller got (rad).
        hub_angle_rad: f64,
        /// Accelerometer counts of the held sample.
        accel_counts: i16,
        /// Tip acceleration the controller got (m/s^2).
        tip_accel_mps2: f64,
    }
}

message! {
    /// `/gauge`: the strain gauge's reading, where the run has one.
    GaugeMsg = "flexlink.Gauge" {
        /// The link's deflection angle the controller got (rad).
        link_deflection_rad: f64,
    }
}

message! {
    /// `/control`: the command and every term of the law.
    ControlMsg<'a> = "flexlink.Control" {
        /// Command applied.
        u: f64,
        /// Before the controller's limit.
        u_unlimited: f64,
        /// The limit was active.
        saturated: bool,
        /// `ok`, `rejected` or `fault`.
        status: Cow<'a, str>,
        /// Sliding variable.
        s: f64,
        /// Its reference part.
        s_r: f64,
        /// Its rate.
        s_r_dot: f64,
        /// Equivalent control.
        u_equivalent: f64,
        /// Switching term.
        switching: f64,
        /// Disturbance estimate.
        network_output: f64,
        /// Tracking error (rad).
        e_rad: f64,
        /// Its rate (rad/s).
        e_dot_radps: f64,
        /// Its acceleration (rad/s^2).
        e_ddot_radps2: f64,
        /// Hub angle the controller used (rad).
        est_theta_rad: f64,
        /// Hub rate estimate (rad/s).
        est_theta_dot_radps: f64,
        /// Hub acceleration estimate (rad/s^2).
        est_theta_ddot_radps2: f64,
        /// Tip acceleration the controller used (m/s^2).
        est_tip_accel_mps2: f64,
        /// Elastic angle estimate (rad).
        est_phi_rad: f64,
        /// Its rate (rad/s).
        est_phi_dot_radps: f64,
        /// Its acceleration (rad/s^2).
        est_phi_ddot_radps2: f64,
        /// Sample time used (s).
        dt_secs: f64,
        /// Learned parameters.
        weights: Cow<'a, [f64]>,
    }
}

message! {
    /// `/actuator`: the amplifier, the drive and friction over the last physics step.
    ActuatorMsg = "flexlink.Actuator" {
        /// Driver output (command units).
        voltage_v: f64,
        /// Drive torque (N m).
        drive_torque_nm: f64,
        /// Friction torque (N m).
        friction_torque_nm: f64,
        /// Net hub torque (N m).
        hub_torque_nm: f64,
        /// Held by stiction.
        stuck: bool,
    }
}

/// The 3D view of the link at joint angles `q`, time `ns`: a frame per body (`world` -> hub ->
/// segments, each turned by its joint) and a box per segment in its body's frame, as Foxglove's
/// `FrameTransforms` and `SceneUpdate`.
pub fn scene_messages(model: &LinkModel, ns: u64, q: &[f64]) -> (FrameTransforms, SceneUpdate) {
    let timestamp = Some(Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32));
    let about_z = |a: f64| Quaternion { x: 0.0, y: 0.0, z: (0.5 * a).sin(), w: (0.5 * a).cos() };
    let transforms = (0..model.bodies.len())
        .map(|b| {
            let (parent, offset) = if b == 0 {
                ("world".to_string(), [0.0, 0.0])
            } else {
                let a = model.joint_position_m(b);
                let p = model.joint_position_m(b - 1);
                (model.bodies[b - 1].name.clone(), [a[0] - p[0], a[1] - p[1]])
            };
            FrameTransform {
                timestamp,
                parent_frame_id: parent,
                child_frame_id: model.bodies[b].name.clone(),
                translation: Some(Vector3 { x: offset[0], y: offset[1], z: 0.0 }),
                rotation: Some(about_z(q[b])),
            }
        })
        .collect();
    let entities = model
        .bodies
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let o = model.joint_position_m(b);
            SceneEntity {
                timestamp,
                frame_id: body.name.clone(),
                id: body.name.clone(),
                lifetime: Some(Duration::new(0, 0)),
                frame_locked: true,
                cubes: body
                    .visuals
                    .iter()
                    .map(|v| CubePrimitive {
                        pose: Some(Pose {
                            position: Some(Vector3 {
                                x: v.center_m[0] - o[0],
                                y: v.center_m[1] - o[1],
                                z: v.center_m[2] - o[2],
                            }),
                            orientation: Some(about_z(0.0)),
                        }),
                        // Thin strips are drawn at least 4 mm thick so they stay visible.
                        size: Some(Vector3 { x: v.size_m[0], y: v.size_m[1].max(0.004), z: v.size_m[2] }),
                        color: Some(Color { r: 0.3, g: 0.55, b: 0.85, a: 1.0 }),
                    })
                    .collect(),
                ..SceneEntity::default()
            }
        })
        .collect();
    (FrameTransforms { transforms }, SceneUpdate { deletions: Vec::new(), entities })
}

/// flexlink's own topics: (topic, schema name, JSON schema), in the order `json_messages` gives them.
pub fn json_topics() -> [(&'static str, &'static str, Vec<u8>); 5] {
    [
        ("/reference", ReferenceMsg::TITLE, ReferenceMsg::schema()),
        ("/state", StateMsg::TITLE, StateMsg::schema()),
        ("/sensors", SensorsMsg::TITLE, SensorsMsg::schema()),
        ("/control", ControlMsg::TITLE, ControlMsg::schema()),
        ("/actuator", ActuatorMsg::TITLE, ActuatorMsg::schema()),
    ]
}

impl ReferenceMsg {
    /// The message of a reference sample.
    pub fn of(r: &Reference<f64>) -> Self {
        Self {
            theta_d_rad: r.pos_rad,
            theta_d_dot_radps: r.vel_radps,
            theta_d_ddot_radps2: r.acc_radps2,
            theta_d_dddot_radps3: r.jerk_radps3,
        }
    }
}

impl<'a> StateMsg<'a> {
    /// The message of a sample's ground truth.
    pub fn of(t: &'a Truth) -> Self {
        Self {
            hub_angle_rad: t.q[0],
            hub_velocity_radps: t.qd[0],
            hub_acceleration_radps2: t.qdd[0],
            elastic_angles_rad: Cow::Borrowed(&t.q[1..]),
            elastic_velocities_radps: Cow::Borrowed(&t.qd[1..]),
            tip_deflection_m: t.tip.deflection_m,
            tip_accel_tangential_mps2: t.tip.tangential_mps2,
            tip_accel_radial_mps2: t.tip.radial_mps2,
        }
    }
}

impl SensorsMsg {
    /// The message of what the controller saw.
    pub fn of(s: &SensorSample) -> Self {
        Self {
            timestamp_us: s.timestamp_us,
            encoder_count: s.encoder_count,
            hub_angle_rad: s.hub_angle_rad,
            accel_counts: s.accel_counts,
            tip_accel_mps2: s.tip_accel_mps2,
        }
    }
}

impl<'a> ControlMsg<'a> {
    /// The message of a command and the controller's learned parameters.
    pub fn of(c: &Command<f64>, weights: &'a [f64]) -> Self {
        let e = &c.terms.estimates;
        Self {
            u: c.u,
            u_unlimited: c.u_unlimited,
            saturated: c.saturated,
            status: Cow::Borrowed(match c.status {
                flexlink_controller::Status::Ok => "ok",
                flexlink_controller::Status::Rejected(_) => "rejected",
                flexlink_controller::Status::Fault => "fault",
            }),
            s: c.terms.s,
            s_r: c.terms.s_r,
            s_r_dot: c.terms.s_r_dot,
            u_equivalent: c.terms.u_equivalent,
            switching: c.terms.switching,
            network_output: c.terms.d_hat,
            e_rad: c.terms.e,
            e_dot_radps: c.terms.e_dot,
            e_ddot_radps2: c.terms.e_ddot,
            est_theta_rad: e.theta_rad,
            est_theta_dot_radps: e.theta_dot_radps,
            est_theta_ddot_radps2: e.theta_ddot_radps2,
            est_tip_accel_mps2: e.tip_accel_mps2,
            est_phi_rad: e.phi_rad,
            est_phi_dot_radps: e.phi_dot_radps,
            est_phi_ddot_radps2: e.phi_ddot_radps2,
            dt_secs: e.dt_secs,
            weights: Cow::Borrowed(weights),
        }
    }
}

impl ActuatorMsg {
    /// The message of what the actuator did.
    pub fn of(a: &ActuatorOutput) -> Self {
        Self {
            voltage_v: a.voltage_v,
            drive_torque_nm: a.drive_torque_nm,
            friction_torque_nm: a.friction_torque_nm,
            hub_torque_nm: a.hub_torque_nm,
            stuck: a.stuck,
        }
    }
}

/// The JSON messages of one control sample, in the order of `json_topics`: `put(topic, bytes)` is
/// called once per topic with the message serialised into `buf`.
pub fn json_messages(
    s: &LoopSample,
    buf: &mut Vec<u8>,
    mut put: impl FnMut(&'static str, &[u8]) -> Result<()>,
) -> Result<()> {
    emit(buf, &mut put, "/reference", &ReferenceMsg::of(&s.reference))?;
    emit(buf, &mut put, "/state", &StateMsg::of(&s.truth))?;
    emit(buf, &mut put, "/sensors", &SensorsMsg::of(&s.sensors))?;
    emit(buf, &mut put, "/control", &ControlMsg::of(&s.command, &s.weights))?;
    emit(buf, &mut put, "/actuator", &ActuatorMsg::of(&s.actuator))
}

fn emit<T: Serialize>(
    buf: &mut Vec<u8>,
    put: &mut impl FnMut(&'static str, &[u8]) -> Result<()>,
    topic: &'static str,
    msg: &T,
) -> Result<()> {
    buf.clear();
    serde_json::to_writer(&mut *buf, msg)
        .map_err(|e| IoError::Encode { what: "a message as JSON", reason: e.to_string() })?;
    put(topic, buf)
}

/// The 3D frames of a run fall on a fixed grid of `hz` from t = 0, so their rate does not drift with
/// the control period: `due(ns)` is true for the first sample at or after each grid point.
pub struct SceneGrid {
    period_ns: u64,
    next_ns: u64,
}

impl SceneGrid {
    /// A grid of `hz` frames per second.
    pub fn new(hz: f64) -> Self {
        Self { period_ns: (1e9 / hz).round() as u64, next_ns: 0 }
    }

    /// Whether a frame is due at `ns` (and if so, the grid moves past it).
    pub fn due(&mut self, ns: u64) -> bool {
        if ns < self.next_ns {
            return false;
        }
        while self.next_ns <= ns {
            self.next_ns += self.period_ns;
        }
        true
    }
}

/// A sample's time in nanoseconds, as every sink stamps it.
pub fn sample_ns(s: &LoopSample) -> u64 {
    (s.t_secs * 1e9).round() as u64
}
