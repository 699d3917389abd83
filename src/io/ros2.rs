//! The run's MCAP in the ROS 2 profile (`run --profile ros2`): every channel CDR-encoded with its
//! `ros2msg` schema, so that `ros2 bag play` publishes it and RViz shows it with the URDF.
//!
//! rosbag2 declines a file whose channels are not all ROS 2 messages, so this is a profile of its
//! own, not channels beside the Foxglove ones. Topics:
//!
//! | topic | type | rate |
//! |---|---|---|
//! | `/joint_states` | `sensor_msgs/msg/JointState`: the URDF's joints (hub and elastic), true angles and rates, the hub's drive torque as the hub's effort | every control sample |
//! | `/tf` | `tf2_msgs/msg/TFMessage`: `world` -> `base` -> the links -> `tip`, as the URDF's joints place them | `output.scene_hz` |
//! | `/link_markers` | `visualization_msgs/msg/MarkerArray`: each link's box | `output.scene_hz` |
//! | `/robot_description` | `std_msgs/msg/String`: the model as run, as URDF (transient local, as robot_state_publisher offers it) | once |
//! | `/controller/hub_angle`, `/controller/tip_accel` | `std_msgs/msg/Float64`: what the controller saw (rad, m/s^2) | every control sample |
//! | `/controller/reference`, `/controller/command` | `std_msgs/msg/Float64`: the reference (rad) and the command u | every control sample |
//!
//! The message definitions are those of ROS 2 Jazzy (`visualization_msgs/msg/Marker` gained its
//! texture and mesh-file fields in Jazzy; the others are the same in Humble).

use std::collections::BTreeMap;

use crate::closed_loop::sample::LoopSample;
use crate::plant::model::LinkModel;

/// A CDR (little-endian, XCDR1) message being written: the encapsulation header, then the fields
/// each aligned to its size from the start of the payload.
pub struct Cdr {
    buf: Vec<u8>,
}

impl Default for Cdr {
    fn default() -> Self {
        Self::new()
    }
}

impl Cdr {
    /// An empty message: the 4-byte encapsulation header (CDR, little-endian).
    pub fn new() -> Self {
        Self { buf: vec![0x00, 0x01, 0x00, 0x00] }
    }

    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `uint32` (also a sequence's length).
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float32`.
    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `bool` (a field of the wire format, not a mode of this function).
    #[allow(clippy::fn_params_excessive_bools)]
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// A `string`: its length with the terminating NUL, the bytes, the NUL.
    pub fn string(&mut self, s: &str) {
        self.len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// A sequence's length.
    pub fn len(&mut self, n: usize) {
        self.u32(u32::try_from(n).expect("a sequence shorter than 4 G elements"));
    }

    /// A `float64[]`.
    pub fn f64s(&mut self, v: &[f64]) {
        self.len(v.len());
        for x in v {
            self.f64(*x);
        }
    }

    /// A `std_msgs/Header` at `ns`.
    pub fn header(&mut self, ns: u64, frame: &str) {
        self.time(ns);
        self.string(frame);
    }

    /// A `builtin_interfaces/Time` (or `Duration`) of `ns` nanoseconds.
    pub fn time(&mut self, ns: u64) {
        self.i32(i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX));
        self.u32((ns % 1_000_000_000) as u32);
    }

    /// Three `float64` (a `Vector3` or a `Point`).
    pub fn vec3(&mut self, v: [f64; 3]) {
        for x in v {
            self.f64(x);
        }
    }

    /// The message's bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }
}

/// Reads a CDR message (little-endian, after its 4-byte encapsulation header): the fields of the
/// messages a rig's ROS 2 bag holds for flexlink (`sensor_msgs/msg/JointState`,
/// `std_msgs/msg/Float64`). `None` where the bytes end early or say otherwise.
pub struct CdrReader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> CdrReader<'a> {
    /// A message's bytes; `None` unless its encapsulation is little-endian CDR.
    pub fn new(buf: &'a [u8]) -> Option<Self> {
        (buf.len() >= 4 && buf[0] == 0 && buf[1] == 1).then_some(Self { buf, at: 4 })
    }

    fn take(&mut self, n: usize, align: usize) -> Option<&'a [u8]> {
        while !(self.at - 4).is_multiple_of(align) {
            self.at += 1;
        }
        let b = self.buf.get(self.at..self.at + n)?;
        self.at += n;
        Some(b)
    }

    /// A `uint32` (a sequence's length).
    pub fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4, 4)?.try_into().ok()?))
    }

    /// A `float64`.
    pub fn f64(&mut self) -> Option<f64> {
        Some(f64::from_le_bytes(self.take(8, 8)?.try_into().ok()?))
    }

    /// A `string` (without its NUL).
    pub fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        let b = self.take(n, 1)?;
        Some(String::from_utf8_lossy(b.strip_suffix(&[0]).unwrap_or(b)).into_owned())
    }

    /// A `float64[]`.
    pub fn f64s(&mut self) -> Option<Vec<f64>> {
        let n = self.u32()? as usize;
        if n > self.buf.len() {
            return None;
        }
        (0..n).map(|_| self.f64()).collect()
    }

    /// A `sensor_msgs/msg/JointState`: its joints' names and positions.
    pub fn joint_state(mut self) -> Option<(Vec<String>, Vec<f64>)> {
        let _sec = self.u32()?;
        let _nanosec = self.u32()?;
        let _frame = self.string()?;
        let n = self.u32()? as usize;
        if n > self.buf.len() {
            return None;
        }
        let names = (0..n).map(|_| self.string()).collect::<Option<Vec<_>>>()?;
        let positions = self.f64s()?;
        Some((names, positions))
    }
}

const SEP: &str = "================================================================================\n";

/// A schema's text: its own definition, then each dependency's after a separator line and
/// `MSG: pkg/Name`, as rosbag2 writes them.
fn definition(own: &str, deps: &[&str]) -> String {
    let mut s = own.to_string();
    for d in deps {
        let (name, text) = DEFS.iter().find(|(n, _)| n == d).expect("a known dependency");
        s.push_str(SEP);
        s.push_str(&format!("MSG: {name}\n{text}"));
    }
    s
}

/// The message definitions the profile uses (ROS 2 Jazzy).
const DEFS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"),
    ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
    ("std_msgs/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"),
    ("geometry_msgs/Pose", "Point position\nQuaternion orientation\n"),
    ("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation\n"),
    ("geometry_msgs/TransformStamped", "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"),
    ("sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n"),
    ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
    ("visualization_msgs/MeshFile", "string filename\nuint8[] data\n"),
    (
        "visualization_msgs/Marker",
        "int32 CUBE=1\nint32 ADD=0\n\
         std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
         geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
         builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
         std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n\
         UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\n\
         bool mesh_use_embedded_materials\n",
    ),
];

/// The schema text of `std_msgs/msg/Float64` (a strain gauge's topic, where a run has one).
pub fn float64_definition() -> String {
    definition("float64 data\n", &[])
}

/// The topics of the profile: (topic, type, schema text, channel metadata), in the order they are
/// registered.
pub fn topics() -> Vec<(&'static str, &'static str, String, BTreeMap<String, String>)> {
    let float64 = || definition("float64 data\n", &[]);
    let mut latched = BTreeMap::new();
    // robot_state_publisher offers /robot_description transient local (durability 1), so that a
    // late subscriber such as RViz's RobotModel still gets it; rosbag2 replays the profile from
    // this metadata.
    latched.insert(
        "offered_qos_profiles".to_string(),
        "- history: 1\n  depth: 1\n  reliability: 1\n  durability: 1\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n"
            .to_string(),
    );
    vec![
        ("/robot_description", "std_msgs/msg/String", definition("string data\n", &[]), latched),
        (
            "/joint_states",
            "sensor_msgs/msg/JointState",
            definition(
                "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
                &["std_msgs/Header", "builtin_interfaces/Time"],
            ),
            BTreeMap::new(),
        ),
        (
            "/tf",
            "tf2_msgs/msg/TFMessage",
            definition(
                "geometry_msgs/TransformStamped[] transforms\n",
                &[
                    "geometry_msgs/TransformStamped",
                    "std_msgs/Header",
                    "builtin_interfaces/Time",
                    "geometry_msgs/Transform",
                    "geometry_msgs/Vector3",
                    "geometry_msgs/Quaternion",
                ],
            ),
            BTreeMap::new(),
        ),
        (
            "/link_markers",
            "visualization_msgs/msg/MarkerArray",
            definition(
                "Marker[] markers\n",
                &[
                    "visualization_msgs/Marker",
                    "std_msgs/Header",
                    "builtin_interfaces/Time",
                    "geometry_msgs/Pose",
                    "geometry_msgs/Point",
                    "geometry_msgs/Quaternion",
                    "geometry_msgs/Vector3",
                    "std_msgs/ColorRGBA",
                    "builtin_interfaces/Duration",
                    "sensor_msgs/CompressedImage",
                    "visualization_msgs/UVCoordinate",
                    "visualization_msgs/MeshFile",
                ],
            ),
            BTreeMap::new(),
        ),
        ("/controller/hub_angle", "std_msgs/msg/Float64", float64(), BTreeMap::new()),
        ("/controller/tip_accel", "std_msgs/msg/Float64", float64(), BTreeMap::new()),
        ("/controller/reference", "std_msgs/msg/Float64", float64(), BTreeMap::new()),
        ("/controller/command", "std_msgs/msg/Float64", float64(), BTreeMap::new()),
    ]
}

/// A `std_msgs/msg/String`.
pub fn string_msg(s: &str) -> Cdr {
    let mut c = Cdr::new();
    c.string(s);
    c
}

/// A `std_msgs/msg/Float64`.
pub fn float64_msg(v: f64) -> Cdr {
    let mut c = Cdr::new();
    c.f64(v);
    c
}

/// The sample's `sensor_msgs/msg/JointState`: true joint angles and rates; effort the hub's drive
/// torque and zero at the unactuated joints.
pub fn joint_state(model: &LinkModel, s: &LoopSample, ns: u64) -> Cdr {
    let n = 1 + model.elastic.len();
    let mut c = Cdr::new();
    c.header(ns, "");
    c.len(n);
    c.string(&model.hub_joint.name);
    for j in &model.elastic {
        c.string(&j.name);
    }
    c.f64s(&s.truth.q);
    c.f64s(&s.truth.qd);
    c.len(n);
    c.f64(s.actuator.drive_torque_nm);
    for _ in 1..n {
        c.f64(0.0);
    }
    c
}

fn about_z(a: f64) -> [f64; 4] {
    [0.0, 0.0, (0.5 * a).sin(), (0.5 * a).cos()]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The frames at joint angles `q`: `world` -> `base` (the URDF's root, as `write_urdf` names it)
/// -> each link at its joint -> `tip`, as a `tf2_msgs/msg/TFMessage`.
pub fn transforms(model: &LinkModel, ns: u64, q: &[f64]) -> Cdr {
    let n = model.bodies.len();
    let mut c = Cdr::new();
    c.len(n + 2);
    let put = |c: &mut Cdr, parent: &str, child: &str, t: [f64; 3], r: [f64; 4]| {
        c.header(ns, parent);
        c.string(child);
        c.vec3(t);
        for x in r {
            c.f64(x);
        }
    };
    put(&mut c, "world", "base", [0.0; 3], about_z(0.0));
    let mut parent_origin = [0.0; 3];
    for (b, body) in model.bodies.iter().enumerate() {
        let origin = model.joint_position_m(b);
        let parent = if b == 0 { "base" } else { model.bodies[b - 1].name.as_str() };
        put(&mut c, parent, &body.name, sub(origin, parent_origin), about_z(q[b]));
        parent_origin = origin;
    }
    put(&mut c, &model.bodies[n - 1].name, "tip", sub(model.tip_m, parent_origin), about_z(0.0));
    c
}

/// Each link's boxes as `CUBE` markers in the link's frame (drawn at least 4 mm thick, as in the
/// Foxglove view), as a `visualization_msgs/msg/MarkerArray`.
pub fn markers(model: &LinkModel, ns: u64) -> Cdr {
    let boxes: Vec<(usize, &str, [f64; 3], [f64; 3])> = model
        .bodies
        .iter()
        .enumerate()
        .flat_map(|(b, body)| {
            let o = model.joint_position_m(b);
            body.visuals.iter().map(move |v| (b, body.name.as_str(), sub(v.center_m, o), v.size_m))
        })
        .collect();
    let mut c = Cdr::new();
    c.len(boxes.len());
    for (id, (_, frame, centre, size)) in boxes.iter().enumerate() {
        c.header(ns, frame);
        c.string("link");
        c.i32(i32::try_from(id).unwrap_or(i32::MAX));
        c.i32(1); // CUBE
        c.i32(0); // ADD
        c.vec3(*centre);
        for x in about_z(0.0) {
            c.f64(x);
        }
        c.vec3([size[0], size[1].max(0.004), size[2]]);
        for x in [0.3, 0.55, 0.85, 1.0] {
            c.f32(x);
        }
        c.time(0); // lifetime: forever
        c.bool(true); // frame_locked
        c.len(0); // points
        c.len(0); // colors
        c.string(""); // texture_resource
        c.header(0, ""); // texture: header, format, data
        c.string("");
        c.len(0);
        c.len(0); // uv_coordinates
        c.string(""); // text
        c.string(""); // mesh_resource
        c.string(""); // mesh_file: filename, data
        c.len(0);
        c.bool(false); // mesh_use_embedded_materials
    }
    c
}
