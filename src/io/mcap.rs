//! Recorders: MCAP for Foxglove and Python, and the paper's 10-column log.
//!
//! Both write to a temporary file beside the target and rename it when complete, so a failed or
//! interrupted run never leaves a truncated file under the requested name.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::Serialize;
use serde_json::json;

use super::staged::Staged;
use crate::closed_loop::sample::{LoopSample, Recorder};
use crate::plant::model::LinkModel;

/// Topics of a run MCAP, with their JSON schemas.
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

fn foxglove_schema(name: &str) -> Vec<u8> {
    // The well-known schemas are recognised by name; this JSON schema states their top-level shape.
    let body = match name {
        "foxglove.FrameTransforms" => {
            json!({"title": name, "type": "object", "properties": {"transforms": {"type": "array", "items": {"type": "object", "properties": {
            "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
            "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
            "translation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
            "rotation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}}}}}})
        }
        _ => {
            json!({"title": name, "type": "object", "properties": {"deletions": {"type": "array"}, "entities": {"type": "array", "items": {"type": "object", "properties": {
            "timestamp": {"type": "object"}, "frame_id": {"type": "string"}, "id": {"type": "string"}, "lifetime": {"type": "object"},
            "frame_locked": {"type": "boolean"}, "cubes": {"type": "array"}}}}}})
        }
    };
    serde_json::to_vec(&body).unwrap_or_default()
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

#[derive(Serialize, Clone, Copy)]
struct Time {
    sec: u64,
    nsec: u32,
}

#[derive(Serialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Serialize)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl Quat {
    fn about_z(a: f64) -> Self {
        Quat { x: 0.0, y: 0.0, z: (0.5 * a).sin(), w: (0.5 * a).cos() }
    }
}

#[derive(Serialize)]
struct Transform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Xyz,
    rotation: Quat,
}

#[derive(Serialize)]
struct FrameTransforms<'a> {
    transforms: Vec<Transform<'a>>,
}

#[derive(Serialize)]
struct Pose {
    position: Xyz,
    orientation: Quat,
}

#[derive(Serialize)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

#[derive(Serialize)]
struct Cube {
    pose: Pose,
    size: Xyz,
    color: Color,
}

#[derive(Serialize)]
struct Entity<'a> {
    timestamp: Time,
    frame_id: &'a str,
    id: &'a str,
    lifetime: Time,
    frame_locked: bool,
    cubes: Vec<Cube>,
}

#[derive(Serialize)]
struct SceneUpdate<'a> {
    deletions: [u8; 0],
    entities: Vec<Entity<'a>>,
}

/// Writes a run as MCAP on a thread of its own: `record` hands the sample over (a clone, a channel
/// send) and the worker serialises, compresses and writes it, in order, so the bytes are those a
/// writer on the loop's thread would give and the run does not wait for zstd. A worker's error comes
/// back from the next `record` or from `finish`; a recorder dropped unfinished leaves no file.
pub struct McapRecorder {
    tx: Option<std::sync::mpsc::SyncSender<Vec<LoopSample>>>,
    worker: Option<std::thread::JoinHandle<Result<McapWriter>>>,
    batch: Vec<LoopSample>,
}

/// Samples handed to the worker at a time: one wake-up per batch, not per sample.
const MCAP_BATCH: usize = 128;

impl McapRecorder {
    /// Opens `path` (through a temporary file), writes the header, schemas, channels, metadata and
    /// attachments, and starts the writer thread.
    pub fn create(path: &Path, force: bool, model: &LinkModel, info: &RunInfo, scene_hz: f64) -> Result<Self> {
        let mut writer = McapWriter::create(path, force, model, info, scene_hz)?;
        // At most four batches (about 0.4 s of a 1.2 kHz loop) in flight.
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<LoopSample>>(4);
        let worker = std::thread::Builder::new().name("mcap-writer".into()).spawn(move || {
            for batch in rx {
                for s in &batch {
                    writer.record(s)?;
                }
            }
            Ok(writer)
        })?;
        Ok(Self { tx: Some(tx), worker: Some(worker), batch: Vec::with_capacity(MCAP_BATCH) })
    }

    /// Hands the pending batch to the worker; false if it has stopped.
    fn send_batch(&mut self) -> bool {
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(MCAP_BATCH));
        self.tx.as_ref().is_some_and(|tx| tx.send(batch).is_ok())
    }

    /// The worker's error, once it has stopped.
    fn stopped(&mut self) -> anyhow::Error {
        match self.join() {
            Err(e) => e,
            Ok(_) => anyhow::anyhow!("the MCAP writer stopped"),
        }
    }

    /// Waits for the worker and hands back its writer, or its error.
    fn join(&mut self) -> Result<McapWriter> {
        self.tx = None;
        match self.worker.take() {
            Some(w) => w.join().map_err(|_| anyhow::anyhow!("the MCAP writer thread panicked"))?,
            None => bail!("the MCAP writer has already stopped"),
        }
    }

    /// Writes the last samples and the summary section and moves the file into place.
    pub fn finish(mut self) -> Result<()> {
        if !self.batch.is_empty() && !self.send_batch() {
            return Err(self.stopped());
        }
        self.join()?.finish()
    }
}

impl Recorder for McapRecorder {
    fn record(&mut self, s: &LoopSample) -> Result<()> {
        self.batch.push(s.clone());
        if self.batch.len() >= MCAP_BATCH && !self.send_batch() {
            return Err(self.stopped());
        }
        Ok(())
    }
}

impl Drop for McapRecorder {
    /// Unfinished: the worker drains and exits, and its staged file is removed before this returns.
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// The MCAP writer itself, on the worker's thread.
struct McapWriter {
    writer: mcap::Writer<BufWriter<File>>,
    staged: Option<Staged>,
    channels: BTreeMap<&'static str, u16>,
    seq: u32,
    scene_period_ns: u64,
    next_scene_ns: u64,
    model: LinkModel,
    buf: Vec<u8>,
}

/// What describes a run, for the metadata record and the attachments.
pub struct RunInfo<'a> {
    /// Scenario file name.
    pub scenario_file: &'a str,
    /// Scenario text.
    pub scenario_text: &'a str,
    /// URDF text.
    pub urdf_text: &'a str,
    /// Seed.
    pub seed: u64,
}

impl McapWriter {
    /// Opens `path` (through a temporary file) and writes the header, schemas, channels, metadata
    /// and attachments.
    fn create(path: &Path, force: bool, model: &LinkModel, info: &RunInfo, scene_hz: f64) -> Result<Self> {
        let staged = Staged::new(path, force)?;
        let file = File::create(staged.path()).with_context(|| format!("creating {}", staged.path().display()))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(Some(1 << 20))
            .profile("")
            .library(format!("flexlink {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))?;
        let mut channels = BTreeMap::new();
        let specs: [(&'static str, &str, Vec<u8>); 7] = [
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
            ("/tf", "foxglove.FrameTransforms", foxglove_schema("foxglove.FrameTransforms")),
            ("/scene", "foxglove.SceneUpdate", foxglove_schema("foxglove.SceneUpdate")),
        ];
        for (topic, name, schema) in specs {
            let sid = writer.add_schema(name, "jsonschema", &schema)?;
            let cid = writer.add_channel(sid, topic, "json", &BTreeMap::new())?;
            channels.insert(topic, cid);
        }
        let mut meta = BTreeMap::new();
        meta.insert("flexlink_version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        meta.insert("scenario_file".to_string(), info.scenario_file.to_string());
        meta.insert("seed".to_string(), info.seed.to_string());
        meta.insert("scenario".to_string(), info.scenario_text.to_string());
        meta.insert("model".to_string(), model.name.clone());
        meta.insert("elements".to_string(), model.elements().to_string());
        writer.write_metadata(&mcap::records::Metadata { name: "scenario".into(), metadata: meta })?;
        for (name, media, text) in [
            ("scenario.toml", "application/toml", info.scenario_text),
            ("model.urdf", "application/xml", info.urdf_text),
        ] {
            writer.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.into(),
                media_type: media.into(),
                data: std::borrow::Cow::Borrowed(text.as_bytes()),
            })?;
        }
        Ok(Self {
            writer,
            staged: Some(staged),
            channels,
            seq: 0,
            scene_period_ns: (1e9 / scene_hz).round() as u64,
            next_scene_ns: 0,
            model: model.clone(),
            buf: Vec::with_capacity(4096),
        })
    }

    fn put<T: Serialize>(&mut self, topic: &'static str, ns: u64, msg: &T) -> Result<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg)?;
        self.put_buf(topic, ns)
    }

    fn put_buf(&mut self, topic: &'static str, ns: u64) -> Result<()> {
        self.seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.seq,
            log_time: ns,
            publish_time: ns,
        };
        self.writer.write_to_known_channel(&header, &self.buf)?;
        Ok(())
    }

    fn scene(&mut self, ns: u64, q: &[f64]) -> Result<()> {
        let timestamp = Time { sec: ns / 1_000_000_000, nsec: (ns % 1_000_000_000) as u32 };
        let transforms: Vec<Transform> = (0..self.model.bodies.len())
            .map(|b| {
                let (parent, offset) = if b == 0 {
                    ("world", [0.0, 0.0])
                } else {
                    let a = self.model.joint_position_m(b);
                    let p = self.model.joint_position_m(b - 1);
                    (self.model.bodies[b - 1].name.as_str(), [a[0] - p[0], a[1] - p[1]])
                };
                Transform {
                    timestamp,
                    parent_frame_id: parent,
                    child_frame_id: &self.model.bodies[b].name,
                    translation: Xyz { x: offset[0], y: offset[1], z: 0.0 },
                    rotation: Quat::about_z(q[b]),
                }
            })
            .collect();
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &FrameTransforms { transforms })?;
        self.put_buf("/tf", ns)?;
        let entities: Vec<Entity> = self
            .model
            .bodies
            .iter()
            .enumerate()
            .map(|(b, body)| {
                let o = self.model.joint_position_m(b);
                Entity {
                    timestamp,
                    frame_id: &body.name,
                    id: &body.name,
                    lifetime: Time { sec: 0, nsec: 0 },
                    frame_locked: true,
                    cubes: body
                        .visuals
                        .iter()
                        .map(|v| Cube {
                            pose: Pose {
                                position: Xyz {
                                    x: v.center_m[0] - o[0],
                                    y: v.center_m[1] - o[1],
                                    z: v.center_m[2] - o[2],
                                },
                                orientation: Quat::about_z(0.0),
                            },
                            // Thin strips are drawn at least 4 mm thick so they stay visible.
                            size: Xyz { x: v.size_m[0], y: v.size_m[1].max(0.004), z: v.size_m[2] },
                            color: Color { r: 0.3, g: 0.55, b: 0.85, a: 1.0 },
                        })
                        .collect(),
                }
            })
            .collect();
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &SceneUpdate { deletions: [], entities })?;
        self.put_buf("/scene", ns)
    }

    /// Writes the summary section and moves the file into place.
    fn finish(self) -> Result<()> {
        let McapWriter { mut writer, staged, .. } = self;
        writer.finish()?;
        let mut inner = writer.into_inner();
        inner.flush()?;
        drop(inner);
        if let Some(s) = staged {
            s.commit()?;
        }
        Ok(())
    }
}

impl McapWriter {
    fn record(&mut self, s: &LoopSample) -> Result<()> {
        let ns = (s.t_secs * 1e9).round() as u64;
        let r = &s.reference;
        self.put(
            "/reference",
            ns,
            &ReferenceMsg {
                theta_d_rad: r.pos_rad,
                theta_d_dot_radps: r.vel_radps,
                theta_d_ddot_radps2: r.acc_radps2,
                theta_d_dddot_radps3: r.jerk_radps3,
            },
        )?;
        let t = &s.truth;
        self.put(
            "/state",
            ns,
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
        self.put("/sensors", ns, &s.sensors)?;
        let c = &s.command;
        let e = &c.terms.estimates;
        self.put(
            "/control",
            ns,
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
        self.put("/actuator", ns, &s.actuator)?;
        if ns >= self.next_scene_ns {
            self.scene(ns, &s.truth.q)?;
            // A fixed grid, so the rate does not drift with the control period.
            while self.next_scene_ns <= ns {
                self.next_scene_ns += self.scene_period_ns;
            }
        }
        Ok(())
    }
}
