//! What a run publishes, for every sink that shows it (the MCAP file, the live view): flexlink's own
//! topics as JSON with their JSON schemas, and the 3D view of the link in Foxglove's own messages
//! (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`, protobuf, from the Foxglove SDK).

use anyhow::Result;
use serde::Serialize;
use serde_json::json;

use crate::closed_loop::sample::LoopSample;
use crate::plant::model::LinkModel;
use foxglove::messages::{
    Color, CubePrimitive, Duration, FrameTransform, FrameTransforms, Pose, Quaternion, SceneEntity, SceneUpdate,
    Timestamp, Vector3,
};

/// Every topic of a run.
pub const TOPICS: [&str; 7] = ["/reference", "/state", "/sensors", "/control", "/actuator", "/tf", "/scene"];

fn object_schema(title: &str, props: &[(&str, &str)]) -> Vec<u8> {
    let mut p = serde_json::Map::new();
    for (k, t) in props {
        let v = match *t {
            "array" => json!({"type": "array", "items": {"type": "number"}}),
            other => json!({ "type": other }),
        };
        p.insert((*k).to_string(), v);
    }
    serde_json::to_vec(&json!({"title": title, "type": "object", "properties": p})).unwrap_or_default()
}

#[derive(Serialize)]
struct ReferenceMsg {
    theta_d_rad: f64,
    theta_d_dot_radps: f64,
    theta_d_ddot_radps2: f64,
    theta_d_dddot_radps3: f64,
}

#[derive(Serialize)]
struct StateMsg<'a> {
    hub_angle_rad: f64,
    hub_velocity_radps: f64,
    hub_acceleration_radps2: f64,
    elastic_angles_rad: &'a [f64],
    elastic_velocities_radps: &'a [f64],
    tip_deflection_m: f64,
    tip_accel_tangential_mps2: f64,
    tip_accel_radial_mps2: f64,
}

#[derive(Serialize)]
struct ControlMsg<'a> {
    u: f64,
    u_unlimited: f64,
    saturated: bool,
    status: &'static str,
    s: f64,
    s_r: f64,
    s_r_dot: f64,
    u_equivalent: f64,
    switching: f64,
    network_output: f64,
    e_rad: f64,
    e_dot_radps: f64,
    e_ddot_radps2: f64,
    est_theta_rad: f64,
    est_theta_dot_radps: f64,
    est_theta_ddot_radps2: f64,
    est_tip_accel_mps2: f64,
    est_phi_rad: f64,
    est_phi_dot_radps: f64,
    est_phi_ddot_radps2: f64,
    dt_secs: f64,
    weights: &'a [f64],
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
        (
            "/reference",
            "flexlink.Reference",
            object_schema(
                "flexlink.Reference",
                &[
                    ("theta_d_rad", "number"),
                    ("theta_d_dot_radps", "number"),
                    ("theta_d_ddot_radps2", "number"),
                    ("theta_d_dddot_radps3", "number"),
                ],
            ),
        ),
        (
            "/state",
            "flexlink.State",
            object_schema(
                "flexlink.State",
                &[
                    ("hub_angle_rad", "number"),
                    ("hub_velocity_radps", "number"),
                    ("hub_acceleration_radps2", "number"),
                    ("elastic_angles_rad", "array"),
                    ("elastic_velocities_radps", "array"),
                    ("tip_deflection_m", "number"),
                    ("tip_accel_tangential_mps2", "number"),
                    ("tip_accel_radial_mps2", "number"),
                ],
            ),
        ),
        (
            "/sensors",
            "flexlink.Sensors",
            object_schema(
                "flexlink.Sensors",
                &[
                    ("timestamp_us", "integer"),
                    ("encoder_count", "integer"),
                    ("hub_angle_rad", "number"),
                    ("accel_counts", "integer"),
                    ("tip_accel_mps2", "number"),
                ],
            ),
        ),
        (
            "/control",
            "flexlink.Control",
            object_schema(
                "flexlink.Control",
                &[
                    ("u", "number"),
                    ("u_unlimited", "number"),
                    ("saturated", "boolean"),
                    ("status", "string"),
                    ("s", "number"),
                    ("s_r", "number"),
                    ("s_r_dot", "number"),
                    ("u_equivalent", "number"),
                    ("switching", "number"),
                    ("network_output", "number"),
                    ("e_rad", "number"),
                    ("e_dot_radps", "number"),
                    ("e_ddot_radps2", "number"),
                    ("est_theta_rad", "number"),
                    ("est_theta_dot_radps", "number"),
                    ("est_theta_ddot_radps2", "number"),
                    ("est_tip_accel_mps2", "number"),
                    ("est_phi_rad", "number"),
                    ("est_phi_dot_radps", "number"),
                    ("est_phi_ddot_radps2", "number"),
                    ("dt_secs", "number"),
                    ("weights", "array"),
                ],
            ),
        ),
        (
            "/actuator",
            "flexlink.Actuator",
            object_schema(
                "flexlink.Actuator",
                &[
                    ("voltage_v", "number"),
                    ("drive_torque_nm", "number"),
                    ("friction_torque_nm", "number"),
                    ("hub_torque_nm", "number"),
                    ("stuck", "boolean"),
                ],
            ),
        ),
    ]
}

/// The JSON messages of one control sample, in the order of `json_topics`: `put(topic, bytes)` is
/// called once per topic with the message serialised into `buf`.
pub fn json_messages(
    s: &LoopSample,
    buf: &mut Vec<u8>,
    mut put: impl FnMut(&'static str, &[u8]) -> Result<()>,
) -> Result<()> {
    let r = &s.reference;
    emit(
        buf,
        &mut put,
        "/reference",
        &ReferenceMsg {
            theta_d_rad: r.pos_rad,
            theta_d_dot_radps: r.vel_radps,
            theta_d_ddot_radps2: r.acc_radps2,
            theta_d_dddot_radps3: r.jerk_radps3,
        },
    )?;
    let t = &s.truth;
    emit(
        buf,
        &mut put,
        "/state",
        &StateMsg {
            hub_angle_rad: t.q[0],
            hub_velocity_radps: t.qd[0],
            hub_acceleration_radps2: t.qdd[0],
            elastic_angles_rad: &t.q[1..],
            elastic_velocities_radps: &t.qd[1..],
            tip_deflection_m: t.tip.deflection_m,
            tip_accel_tangential_mps2: t.tip.tangential_mps2,
            tip_accel_radial_mps2: t.tip.radial_mps2,
        },
    )?;
    emit(buf, &mut put, "/sensors", &s.sensors)?;
    let c = &s.command;
    let e = &c.terms.estimates;
    emit(
        buf,
        &mut put,
        "/control",
        &ControlMsg {
            u: c.u,
            u_unlimited: c.u_unlimited,
            saturated: c.saturated,
            status: match c.status {
                flexlink_controller::Status::Ok => "ok",
                flexlink_controller::Status::Rejected(_) => "rejected",
                flexlink_controller::Status::Fault => "fault",
            },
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
            weights: &s.weights,
        },
    )?;
    emit(buf, &mut put, "/actuator", &s.actuator)
}

fn emit<T: Serialize>(
    buf: &mut Vec<u8>,
    put: &mut impl FnMut(&'static str, &[u8]) -> Result<()>,
    topic: &'static str,
    msg: &T,
) -> Result<()> {
    buf.clear();
    serde_json::to_writer(&mut *buf, msg)?;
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
