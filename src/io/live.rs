//! The live view: a run served over the Foxglove WebSocket protocol by the Foxglove SDK's own server,
//! with the topics of the MCAP (`topics`), paced to real time or a chosen factor.
//!
//! The view is a recorder: it sees each control sample after the loop made it, publishes it, and
//! holds the loop back only as long as the sample is early for the wall clock. Messages carry the
//! simulation time as their log time, and the server broadcasts that time, so Foxglove's clock
//! follows the run.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

use super::error::{IoError, Result};
use super::topics::{json_messages, json_topics, sample_ns, scene_messages, SceneGrid};
use crate::closed_loop::interrupt::Interrupt;
use crate::closed_loop::sample::{LoopSample, RecordError, Recorder};
use crate::plant::model::LinkModel;

/// How a live view is served.
#[derive(Clone, Debug)]
pub struct LiveOptions {
    /// Host to bind (loopback unless the user names another).
    pub host: String,
    /// Port (0: any free port).
    pub port: u16,
    /// Simulated seconds per wall second (1: real time).
    pub speed: f64,
    /// Wall seconds to wait, before the run starts, for a client to subscribe (0: start at once).
    pub wait_secs: f64,
    /// 3D frames per simulated second.
    pub scene_hz: f64,
    /// Stops the wait for a client.
    pub interrupt: Interrupt,
}

impl LiveOptions {
    /// Options from `ADDR` as the user wrote it: `HOST:PORT`, `:PORT`, `PORT` or empty (the
    /// default, 127.0.0.1:8765, the port Foxglove's "Open connection" offers).
    pub fn parse_addr(addr: &str) -> Result<(String, u16)> {
        let addr = addr.trim();
        if addr.is_empty() {
            return Ok(("127.0.0.1".into(), 8765));
        }
        let (host, port) = match addr.rsplit_once(':') {
            Some((h, p)) => (if h.is_empty() { "127.0.0.1" } else { h }, p),
            None => ("127.0.0.1", addr),
        };
        let port: u16 = port.parse().map_err(|_| IoError::Value {
            what: "live view address",
            value: addr.to_string(),
            reason: "the port must be a number 0-65535",
        })?;
        Ok((host.trim_matches(['[', ']']).to_string(), port))
    }
}

/// Counts the subscriptions clients have made.
#[derive(Default)]
struct Subscriptions(AtomicUsize);

impl ServerListener for Subscriptions {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.fetch_add(1, Ordering::SeqCst);
    }
}

/// A run served live.
pub struct LiveView {
    /// Holds the channels' context: dropping it would unadvertise them.
    _ctx: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    tf: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    json: BTreeMap<&'static str, Arc<RawChannel>>,
    model: LinkModel,
    grid: SceneGrid,
    buf: Vec<u8>,
    speed: f64,
    started: Option<Instant>,
    port: u16,
}

impl LiveView {
    /// Starts the server with every channel advertised and, if asked, waits for a subscription.
    pub fn start(model: &LinkModel, o: &LiveOptions) -> Result<Self> {
        if !(o.speed.is_finite() && o.speed > 0.0) {
            let reason = "must be a positive number (1 is real time)";
            return Err(IoError::Value { what: "live view speed", value: o.speed.to_string(), reason });
        }
        if !(o.wait_secs.is_finite() && o.wait_secs >= 0.0) {
            let reason = "must be zero or more seconds";
            return Err(IoError::Value { what: "live view wait", value: o.wait_secs.to_string(), reason });
        }
        // A context of its own: nothing else in the process publishes into this server.
        let ctx = Context::new();
        let tf = ctx.channel_builder("/tf").build::<FrameTransforms>();
        let scene = ctx.channel_builder("/scene").build::<SceneUpdate>();
        let mut json = BTreeMap::new();
        for (topic, name, schema) in json_topics() {
            let ch = ctx
                .channel_builder(topic)
                .message_encoding("json")
                .schema(Schema::new(name, "jsonschema", schema))
                .build_raw()
                .map_err(|e| IoError::Live { reason: format!("advertising {topic}: {e}") })?;
            json.insert(topic, ch);
        }
        let subs = Arc::new(Subscriptions::default());
        let server = WebSocketServer::new()
            .name("flexlink")
            .bind(o.host.clone(), o.port)
            .capabilities([Capability::Time])
            .listener(subs.clone())
            .context(&ctx)
            .start_blocking()
            .map_err(|e| IoError::Live { reason: format!("starting on {}:{}: {e}", o.host, o.port) })?;
        let port = server.port();
        let _ = writeln!(
            std::io::stderr(),
            "live view on ws://{}:{port} (Foxglove: Open connection, Foxglove WebSocket)",
            o.host
        );
        if o.wait_secs > 0.0 {
            let until = Instant::now() + Duration::from_secs_f64(o.wait_secs);
            while subs.0.load(Ordering::SeqCst) == 0 && Instant::now() < until && !o.interrupt.is_requested() {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        Ok(Self {
            _ctx: ctx,
            server: Some(server),
            tf,
            scene,
            json,
            model: model.clone(),
            grid: SceneGrid::new(o.scene_hz),
            buf: Vec::with_capacity(4096),
            speed: o.speed,
            started: None,
            port,
        })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Stops the server (clients see it close) and waits until it has.
    pub fn finish(mut self) {
        self.shut_down();
    }

    fn shut_down(&mut self) {
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }

    /// Holds the caller until `t_secs` of simulation is due on the wall clock.
    fn pace(&mut self, t_secs: f64) {
        let started = *self.started.get_or_insert_with(Instant::now);
        let due = Duration::from_secs_f64(t_secs / self.speed);
        let early = due.saturating_sub(started.elapsed());
        // Sleeping costs a system call: samples less than 2 ms early go out at once.
        if early > Duration::from_millis(2) {
            std::thread::sleep(early);
        }
    }
}

impl Recorder for LiveView {
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        self.pace(s.t_secs);
        let ns = sample_ns(s);
        let meta = PartialMetadata { log_time: Some(ns) };
        let json = &self.json;
        json_messages(s, &mut self.buf, |topic, data| {
            json[topic].log_with_meta(data, meta);
            Ok(())
        })
        .map_err(|e| RecordError::new("live view", e))?;
        if self.grid.due(ns) {
            let (tf, scene) = scene_messages(&self.model, ns, &s.truth.q);
            self.tf.log_with_meta(&tf, meta);
            self.scene.log_with_meta(&scene, meta);
            if let Some(server) = &self.server {
                server.broadcast_time(ns);
            }
        }
        Ok(())
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.shut_down();
    }
}
