//! The run's MCAP, for Foxglove and Python: the topics of `topics`, a metadata record, and the
//! scenario, its URDF and the model as run (the URDF's hub with the drive's reflected rotor) as
//! attachments. In the ROS 2 profile ([`Profile::Ros2`]) the topics are those of [`super::ros2`]
//! instead, with the same metadata and attachments.
//!
//! It writes to a temporary file beside the target and renames it when complete, so a failed or
//! interrupted run never leaves a truncated file under the requested name.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::error::{IoError, Result};
use super::ros2;
use super::staged::{Existing, Staged};
use super::topics::{json_messages, json_topics, sample_ns, scene_messages, GaugeMsg, SceneGrid};
use crate::closed_loop::sample::{LoopSample, RecordError, Recorder};
use crate::closed_loop::scenario::Loaded;
use crate::plant::model::LinkModel;
use crate::plant::urdf::write_urdf;
use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::Encode;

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
    pub fn create(path: &Path, existing: Existing, model: &LinkModel, info: &RunInfo, scene_hz: f64) -> Result<Self> {
        let mut writer = McapWriter::create(path, existing, model, info, scene_hz)?;
        // At most four batches (about 0.4 s of a 1.2 kHz loop) in flight.
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<LoopSample>>(4);
        let worker = std::thread::Builder::new().name("mcap-writer".into()).spawn(move || {
            for batch in rx {
                for s in &batch {
                    writer.record(s)?;
                }
            }
            Ok(writer)
        });
        let worker = worker.map_err(IoError::write(path))?;
        Ok(Self { tx: Some(tx), worker: Some(worker), batch: Vec::with_capacity(MCAP_BATCH) })
    }

    /// Hands the pending batch to the worker; false if it has stopped.
    fn send_batch(&mut self) -> bool {
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(MCAP_BATCH));
        self.tx.as_ref().is_some_and(|tx| tx.send(batch).is_ok())
    }

    /// The worker's error, once it has stopped.
    fn stopped(&mut self) -> IoError {
        match self.join() {
            Err(e) => e,
            Ok(_) => IoError::Writer { writer: "MCAP", reason: "stopped" },
        }
    }

    /// Waits for the worker and hands back its writer, or its error.
    fn join(&mut self) -> Result<McapWriter> {
        self.tx = None;
        match self.worker.take() {
            Some(w) => w.join().map_err(|_| IoError::Writer { writer: "MCAP", reason: "thread panicked" })?,
            None => Err(IoError::Writer { writer: "MCAP", reason: "has already stopped" }),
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
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        self.batch.push(s.clone());
        if self.batch.len() >= MCAP_BATCH && !self.send_batch() {
            return Err(RecordError::new("MCAP", self.stopped()));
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
    path: PathBuf,
    channels: BTreeMap<&'static str, u16>,
    seq: u32,
    grid: SceneGrid,
    model: LinkModel,
    buf: Vec<u8>,
    profile: Profile,
}

/// The messages a run's MCAP holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Profile {
    /// flexlink's topics in JSON and the 3D view in Foxglove's own messages (protobuf).
    #[default]
    Foxglove,
    /// ROS 2 messages in CDR, for `ros2 bag play` and RViz ([`super::ros2`]).
    Ros2,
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
    /// Inertia the run added to the URDF's hub (kg m^2): the drive's reflected rotor.
    pub hub_inertia_added_kgm2: f64,
    /// The messages it holds.
    pub profile: Profile,
    /// The run has a strain gauge: its readings get a topic of their own (`/gauge`; in the ROS 2
    /// profile `/controller/link_deflection`).
    pub gauge: bool,
}

impl<'a> RunInfo<'a> {
    /// The description of a loaded scenario's run; `scenario_file` names it.
    pub fn of(loaded: &'a Loaded, scenario_file: &'a str) -> Self {
        Self {
            scenario_file,
            scenario_text: &loaded.text,
            urdf_text: &loaded.urdf_text,
            seed: loaded.scenario.seed,
            hub_inertia_added_kgm2: loaded.hub_inertia_added_kgm2(),
            profile: Profile::Foxglove,
            gauge: loaded.scenario.sensors.deflection.is_some(),
        }
    }
}

/// The schemas and channels of `profile`, by topic.
fn register_channels(
    writer: &mut mcap::Writer<BufWriter<File>>,
    profile: Profile,
) -> Result<BTreeMap<&'static str, u16>> {
    let mut channels = BTreeMap::new();
    match profile {
        Profile::Foxglove => {
            for (topic, name, schema) in json_topics() {
                let sid = writer.add_schema(name, "jsonschema", &schema)?;
                let cid = writer.add_channel(sid, topic, "json", &BTreeMap::new())?;
                channels.insert(topic, cid);
            }
            // The 3D topics in Foxglove's own messages, with the schemas its SDK gives them.
            for (topic, schema, encoding) in [
                ("/tf", FrameTransforms::get_schema(), FrameTransforms::get_message_encoding()),
                ("/scene", SceneUpdate::get_schema(), SceneUpdate::get_message_encoding()),
            ] {
                let schema = schema.ok_or(IoError::Encode {
                    what: "the MCAP's schemas",
                    reason: "the Foxglove SDK gave a message no schema".into(),
                })?;
                let sid = writer.add_schema(&schema.name, &schema.encoding, &schema.data)?;
                let cid = writer.add_channel(sid, topic, &encoding, &BTreeMap::new())?;
                channels.insert(topic, cid);
            }
        }
        Profile::Ros2 => {
            for (topic, name, schema, metadata) in ros2::topics() {
                let sid = writer.add_schema(name, "ros2msg", schema.as_bytes())?;
                let cid = writer.add_channel(sid, topic, "cdr", &metadata)?;
                channels.insert(topic, cid);
            }
        }
    }
    Ok(channels)
}

impl McapWriter {
    /// Opens `path` (through a temporary file) and writes the header, schemas, channels, metadata
    /// and attachments.
    fn create(path: &Path, existing: Existing, model: &LinkModel, info: &RunInfo, scene_hz: f64) -> Result<Self> {
        let staged = Staged::new(path, existing)?;
        let file = File::create(staged.path()).map_err(IoError::write(path))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(Some(1 << 20))
            .profile(match info.profile {
                Profile::Foxglove => "",
                Profile::Ros2 => "ros2",
            })
            .library(format!("flexlink {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))?;
        let mut channels = register_channels(&mut writer, info.profile)?;
        if info.gauge {
            let (topic, name, schema, encoding, schema_encoding) = match info.profile {
                Profile::Foxglove => ("/gauge", GaugeMsg::TITLE, GaugeMsg::schema(), "json", "jsonschema"),
                Profile::Ros2 => (
                    "/controller/link_deflection",
                    "std_msgs/msg/Float64",
                    ros2::float64_definition().into_bytes(),
                    "cdr",
                    "ros2msg",
                ),
            };
            let sid = writer.add_schema(name, schema_encoding, &schema)?;
            let cid = writer.add_channel(sid, topic, encoding, &BTreeMap::new())?;
            channels.insert(topic, cid);
        }
        let mut meta = BTreeMap::new();
        meta.insert("flexlink_version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        meta.insert("scenario_file".to_string(), info.scenario_file.to_string());
        meta.insert("seed".to_string(), info.seed.to_string());
        meta.insert("scenario".to_string(), info.scenario_text.to_string());
        meta.insert("model".to_string(), model.name.clone());
        meta.insert("elements".to_string(), model.elements().to_string());
        // The model the run stepped differs from the URDF by the drive's reflected rotor: said here,
        // and attached as run.
        meta.insert("hub_inertia_added_kgm2".to_string(), format!("{:?}", info.hub_inertia_added_kgm2));
        writer.write_metadata(&mcap::records::Metadata { name: "scenario".into(), metadata: meta })?;
        let as_run = write_urdf(
            model,
            &format!(
                "the model as run: {}, its hub inertia plus {:?} kg m^2 (the drive's reflected rotor)",
                info.scenario_file, info.hub_inertia_added_kgm2
            ),
        );
        for (name, media, text) in [
            ("scenario.toml", "application/toml", info.scenario_text),
            ("model.urdf", "application/xml", info.urdf_text),
            ("model-as-run.urdf", "application/xml", as_run.as_str()),
        ] {
            writer.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.into(),
                media_type: media.into(),
                data: std::borrow::Cow::Borrowed(text.as_bytes()),
            })?;
        }
        let mut this = Self {
            writer,
            staged: Some(staged),
            path: path.to_path_buf(),
            channels,
            seq: 0,
            grid: SceneGrid::new(scene_hz),
            model: model.clone(),
            buf: Vec::with_capacity(4096),
            profile: info.profile,
        };
        if info.profile == Profile::Ros2 {
            // The model as run is the description whose frames /tf gives (its root `base`, its
            // `tip`), whatever the URDF read named them.
            this.put("/robot_description", 0, ros2::string_msg(&as_run).bytes())?;
        }
        Ok(this)
    }

    fn put(&mut self, topic: &'static str, ns: u64, data: &[u8]) -> Result<()> {
        self.seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.seq,
            log_time: ns,
            publish_time: ns,
        };
        self.writer.write_to_known_channel(&header, data)?;
        Ok(())
    }

    fn scene(&mut self, ns: u64, q: &[f64]) -> Result<()> {
        let (tf, scene) = scene_messages(&self.model, ns, q);
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let encode =
            |e: &dyn std::fmt::Display| IoError::Encode { what: "the 3D view's messages", reason: e.to_string() };
        tf.encode(&mut buf).map_err(|e| encode(&e))?;
        self.put("/tf", ns, &buf)?;
        buf.clear();
        scene.encode(&mut buf).map_err(|e| encode(&e))?;
        self.put("/scene", ns, &buf)?;
        self.buf = buf;
        Ok(())
    }

    /// Writes the summary section and moves the file into place.
    fn finish(self) -> Result<()> {
        let McapWriter { mut writer, staged, path, .. } = self;
        writer.finish()?;
        let mut inner = writer.into_inner();
        inner.flush().map_err(IoError::write(&path))?;
        drop(inner);
        if let Some(s) = staged {
            s.commit()?;
        }
        Ok(())
    }
}

impl McapWriter {
    fn record(&mut self, s: &LoopSample) -> Result<()> {
        if self.profile == Profile::Ros2 {
            return self.record_ros2(s);
        }
        let ns = sample_ns(s);
        let mut buf = std::mem::take(&mut self.buf);
        json_messages(s, &mut buf, |topic, data| self.put(topic, ns, data))?;
        if let Some(a) = s.sensors.link_deflection_rad.filter(|_| self.channels.contains_key("/gauge")) {
            buf.clear();
            serde_json::to_writer(&mut buf, &GaugeMsg { link_deflection_rad: a })
                .map_err(|e| IoError::Encode { what: "a message as JSON", reason: e.to_string() })?;
            self.put("/gauge", ns, &buf)?;
        }
        self.buf = buf;
        if self.grid.due(ns) {
            self.scene(ns, &s.truth.q)?;
        }
        Ok(())
    }
}

impl McapWriter {
    fn record_ros2(&mut self, s: &LoopSample) -> Result<()> {
        let ns = sample_ns(s);
        self.put("/joint_states", ns, ros2::joint_state(&self.model, s, ns).bytes())?;
        for (topic, v) in [
            ("/controller/hub_angle", s.sensors.hub_angle_rad),
            ("/controller/tip_accel", s.sensors.tip_accel_mps2),
            ("/controller/reference", s.reference.pos_rad),
            ("/controller/command", s.command.u),
        ] {
            self.put(topic, ns, ros2::float64_msg(v).bytes())?;
        }
        if let Some(a) =
            s.sensors.link_deflection_rad.filter(|_| self.channels.contains_key("/controller/link_deflection"))
        {
            self.put("/controller/link_deflection", ns, ros2::float64_msg(a).bytes())?;
        }
        if self.grid.due(ns) {
            self.put("/tf", ns, ros2::transforms(&self.model, ns, &s.truth.q).bytes())?;
            self.put("/link_markers", ns, ros2::markers(&self.model, ns).bytes())?;
        }
        Ok(())
    }
}
