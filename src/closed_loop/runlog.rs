//! The columns of a run's record, whether a rig logged it or flexlink ran it: the times, hub angle
//! and command every log has, the paper's 10-column log's other columns, a strain gauge's link
//! deflection, and the ground truth when the run was flexlink's. Read from files by
//! [`crate::io::runlog`]; collected from a run as it goes by its [`Recorder`] implementation.

use super::metrics::Metrics;
use super::sample::{LoopSample, RecordError, Recorder};

/// The columns of a run, as a logged experiment or a run MCAP gives them, each in the unit its
/// name says. Every log has the times, the hub angle and the command; the other columns only where
/// the source has them (`None` otherwise): a rig's open-loop experiment logs no reference, the
/// paper's 10-column logs no link deflection.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunLog {
    /// Sample times (s), increasing.
    pub time_s: Vec<f64>,
    /// Measured hub angle, as the controller used it (rad).
    pub hub_angle_rad: Vec<f64>,
    /// Command (command units: volts for a motor).
    pub command_u: Vec<f64>,
    /// Desired hub angle (rad).
    pub reference_rad: Option<Vec<f64>>,
    /// Desired hub rate (rad/s).
    pub reference_radps: Option<Vec<f64>>,
    /// Desired hub acceleration (rad/s^2).
    pub reference_radps2: Option<Vec<f64>>,
    /// Estimated hub rate (rad/s).
    pub hub_rate_est_radps: Option<Vec<f64>>,
    /// Estimated hub acceleration (rad/s^2).
    pub hub_accel_est_radps2: Option<Vec<f64>>,
    /// Measured tip acceleration, in the unit the file has it in (the variant says which;
    /// [`RunLog::tip_accel_mps2`] gives it in m/s^2).
    pub tip_accel: Option<TipAccel>,
    /// Measured link deflection: the tip's angle seen from the hub (rad), a strain gauge's reading.
    pub link_deflection_rad: Option<Vec<f64>>,
    /// Ground truth, when the source is a run MCAP.
    pub truth: Option<TruthColumns>,
}

/// A log's tip-acceleration column (the 10-column format's ninth), in its unit.
#[derive(Clone, Debug, PartialEq)]
pub enum TipAccel {
    /// m/s^2, the accelerometer's reading: flexlink's own logs (their header says
    /// `tip_accel_mps2`) and run MCAPs.
    Mps2(Vec<f64>),
    /// The law's `a = a_tip / L` (rad/s^2), the tangential tip acceleration over the arm: the paper's
    /// logs, whose laws use the column as it stands (docs/rig-estimators.md), and any 10-column file
    /// without flexlink's header.
    PerArmRadps2(Vec<f64>),
}

impl Default for TipAccel {
    fn default() -> Self {
        TipAccel::Mps2(Vec::new())
    }
}

impl TipAccel {
    /// The values as the file has them.
    pub fn values(&self) -> &[f64] {
        match self {
            TipAccel::Mps2(v) | TipAccel::PerArmRadps2(v) => v,
        }
    }

    /// Appends a value in the column's unit.
    pub fn push(&mut self, v: f64) {
        match self {
            TipAccel::Mps2(x) | TipAccel::PerArmRadps2(x) => x.push(v),
        }
    }

    /// The column's unit, for a figure's axis.
    pub fn unit(&self) -> &'static str {
        match self {
            TipAccel::Mps2(_) => "m/s²",
            TipAccel::PerArmRadps2(_) => "rad/s²",
        }
    }
}

/// The ground truth of a run, per sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TruthColumns {
    /// True hub angle (rad).
    pub hub_angle_rad: Vec<f64>,
    /// True hub rate (rad/s).
    pub hub_rate_radps: Vec<f64>,
    /// True hub acceleration (rad/s^2).
    pub hub_accel_radps2: Vec<f64>,
    /// True tangential acceleration at the accelerometer (m/s^2).
    pub tip_accel_mps2: Vec<f64>,
}

impl RunLog {
    /// The tip acceleration of sample `i` in m/s^2, for an accelerometer `link_length_m` from the
    /// hub axis (the scenario's `controller.estimator.link_length_m`).
    /// (`None` where the log has no tip acceleration.)
    pub fn tip_accel_mps2(&self, i: usize, link_length_m: f64) -> Option<f64> {
        match self.tip_accel.as_ref()? {
            TipAccel::Mps2(v) => v.get(i).copied(),
            TipAccel::PerArmRadps2(v) => v.get(i).map(|a| a * link_length_m),
        }
    }

    /// Samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether it holds no sample.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// ITAE of `theta_d - theta` (measured angle, as a log has it), by the one metric definition;
    /// `None` for a log without a reference (an open-loop experiment).
    pub fn itae(&self) -> Option<f64> {
        let reference = self.reference_rad.as_ref()?;
        let mut m = Metrics::default();
        for (i, r) in reference.iter().enumerate().take(self.time_s.len()) {
            m.push(self.time_s[i], r - self.hub_angle_rad[i], self.command_u[i], 0.0, 0.0);
        }
        Some(m.summary(1.0).itae)
    }
}

/// A run's record as it runs: the columns of its 10-column log, sample by sample, the same as
/// reading back the log it writes (the ground truth comes only from a run MCAP).
impl Recorder for RunLog {
    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        let e = &s.command.terms.estimates;
        let push = |c: &mut Option<Vec<f64>>, v: f64| c.get_or_insert_with(Vec::new).push(v);
        self.time_s.push(s.t_secs);
        self.hub_angle_rad.push(e.theta_rad);
        self.command_u.push(s.command.u);
        push(&mut self.reference_rad, s.reference.pos_rad);
        push(&mut self.reference_radps, s.reference.vel_radps);
        push(&mut self.reference_radps2, s.reference.acc_radps2);
        push(&mut self.hub_rate_est_radps, e.theta_dot_radps);
        push(&mut self.hub_accel_est_radps2, e.theta_ddot_radps2);
        self.tip_accel.get_or_insert_with(TipAccel::default).push(e.tip_accel_mps2);
        if let Some(alpha) = s.sensors.link_deflection_rad {
            push(&mut self.link_deflection_rad, alpha);
        }
        Ok(())
    }

    fn reads_truth(&self) -> bool {
        false
    }
}

/// How a rig's own logs are laid out (the scenario's `[log]` table): for each of flexlink's columns,
/// the file's column that holds it and its unit. A CSV (or whitespace-separated) file with a header
/// whose columns carry flexlink's own names (`time_s`, `hub_angle_rad`, `command_u`,
/// `link_deflection_rad`, `tip_accel_mps2`, `reference_rad`) needs none; a key here names another
/// column, in another unit. The paper's 10-column logs and run MCAPs are read as they are.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LogLayout {
    /// The sample times. (default: the column `time_s`, in s)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_s: Option<LogColumn>,
    /// The hub angle. (default: the column `hub_angle_rad`, in rad)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hub_angle_rad: Option<LogColumn>,
    /// The command. (default: the column `command_u`, in command units)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command_u: Option<LogColumn>,
    /// The strain gauge's link deflection. (default: the column `link_deflection_rad`, in rad, if
    /// present)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_deflection_rad: Option<LogColumn>,
    /// The tip acceleration. (default: the column `tip_accel_mps2`, in m/s^2, if present)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tip_accel_mps2: Option<LogColumn>,
    /// The reference hub angle. (default: the column `reference_rad`, in rad, if present)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_rad: Option<LogColumn>,
    /// Where the rig logs a ROS 2 bag (an MCAP of CDR messages) instead: its topics. (default:
    /// none)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ros2: Option<Ros2Topics>,
}

/// The topics of a rig's ROS 2 bag: the hub angle from a `sensor_msgs/msg/JointState`, the
/// command (and a strain gauge's deflection) from `std_msgs/msg/Float64` topics. A sample is taken
/// at each joint state's log time, with the latest command and deflection logged at or before it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Ros2Topics {
    /// The `sensor_msgs/msg/JointState` topic. (default: `/joint_states`)
    pub joint_states: String,
    /// The hub's joint among its names. (default: `hub_joint`)
    pub joint: String,
    /// The command's `std_msgs/msg/Float64` topic. (default: `/command`)
    pub command: String,
    /// A strain gauge's `std_msgs/msg/Float64` topic (rad), if the rig has one. (default: none)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deflection: Option<String>,
}

impl Default for Ros2Topics {
    fn default() -> Self {
        Self {
            joint_states: "/joint_states".into(),
            joint: "hub_joint".into(),
            command: "/command".into(),
            deflection: None,
        }
    }
}

/// One of a log's columns: its name in the header, or the name with its unit or scale.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum LogColumn {
    /// The header's name; the value in flexlink's unit.
    Name(String),
    /// The header's name and how its values become flexlink's.
    Mapped(MappedColumn),
}

/// A column's name and its unit (or a scale and offset): flexlink's value is
/// `scale * (file's value) + offset`, the scale given by `unit` or by `scale`, not both.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MappedColumn {
    /// The header's name.
    pub column: String,
    /// The unit of the file's values: `s`, `ms`, `us` for times; `rad`, `mrad`, `deg`, `rev` for
    /// angles; `m/s^2`, `g` for accelerations; `u`, `V` for the command. (default: flexlink's)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// A factor instead of a unit: encoder counts to radians, volts to command units. (default: 1)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Added after the scale (in flexlink's unit): a sensor's zero. (default: 0)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

/// What a column measures, for the units it may be given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Seconds.
    Time,
    /// Radians.
    Angle,
    /// Metres per second squared.
    Acceleration,
    /// Command units.
    Command,
}

impl Quantity {
    /// The factor of `unit` to flexlink's unit of this quantity, or `None` for a unit of another
    /// quantity or none known.
    pub fn factor(self, unit: &str) -> Option<f64> {
        let u = unit.trim();
        match self {
            Quantity::Time => match u {
                "s" => Some(1.0),
                "ms" => Some(1e-3),
                "us" => Some(1e-6),
                _ => None,
            },
            Quantity::Angle => match u {
                "rad" => Some(1.0),
                "mrad" => Some(1e-3),
                "deg" => Some(std::f64::consts::PI / 180.0),
                "rev" => Some(std::f64::consts::TAU),
                _ => None,
            },
            Quantity::Acceleration => match u {
                "m/s^2" | "m/s2" | "mps2" => Some(1.0),
                "g" => Some(crate::closed_loop::sensors::G0),
                _ => None,
            },
            Quantity::Command => match u {
                "u" | "V" => Some(1.0),
                _ => None,
            },
        }
    }

    /// The units it may be given in, for an error.
    pub fn units(self) -> &'static str {
        match self {
            Quantity::Time => "s, ms, us",
            Quantity::Angle => "rad, mrad, deg, rev",
            Quantity::Acceleration => "m/s^2, g",
            Quantity::Command => "u, V",
        }
    }
}

/// flexlink's names of the columns a layout maps, with what each measures, in the order of
/// [`LogLayout`]'s fields; the first three every named-column log must have.
pub const LOG_COLUMNS: [(&str, Quantity); 6] = [
    ("time_s", Quantity::Time),
    ("hub_angle_rad", Quantity::Angle),
    ("command_u", Quantity::Command),
    ("link_deflection_rad", Quantity::Angle),
    ("tip_accel_mps2", Quantity::Acceleration),
    ("reference_rad", Quantity::Angle),
];

impl LogLayout {
    /// The mapping of each of [`LOG_COLUMNS`], in order.
    pub fn columns(&self) -> [Option<&LogColumn>; 6] {
        let LogLayout { time_s, hub_angle_rad, command_u, link_deflection_rad, tip_accel_mps2, reference_rad, ros2: _ } =
            self;
        [
            time_s.as_ref(),
            hub_angle_rad.as_ref(),
            command_u.as_ref(),
            link_deflection_rad.as_ref(),
            tip_accel_mps2.as_ref(),
            reference_rad.as_ref(),
        ]
    }

    /// Whether it maps anything.
    pub fn is_empty(&self) -> bool {
        self.columns().iter().all(Option::is_none) && self.ros2.is_none()
    }

    /// Checks every unit against its column's quantity and every scale; the error names the key
    /// below `log` and the reason.
    pub fn validate(&self) -> Result<(), crate::plant::range::OutOfRange> {
        use crate::plant::range::OutOfRange;
        for ((name, quantity), col) in LOG_COLUMNS.iter().zip(self.columns()) {
            let Some(LogColumn::Mapped(m)) = col else { continue };
            if m.column.trim().is_empty() {
                return Err(OutOfRange::new(format!("{name}.column"), "must name a column of the header"));
            }
            if let Some(u) = &m.unit {
                if quantity.factor(u).is_none() {
                    let reason = format!("{u:?} is not a unit of this column (known: {})", quantity.units());
                    return Err(OutOfRange::new(format!("{name}.unit"), reason));
                }
                if m.scale.is_some() {
                    return Err(OutOfRange::new(format!("{name}.scale"), "give a unit or a scale, not both"));
                }
            }
            if let Some(s) = m.scale {
                if !(s.is_finite() && s != 0.0) {
                    return Err(OutOfRange::new(format!("{name}.scale"), format!("{s} must be finite and not 0")));
                }
            }
            if let Some(o) = m.offset {
                if !o.is_finite() {
                    return Err(OutOfRange::new(format!("{name}.offset"), format!("{o} must be finite")));
                }
            }
        }
        Ok(())
    }
}

impl LogColumn {
    /// The header's name.
    pub fn name(&self) -> &str {
        match self {
            LogColumn::Name(n) => n,
            LogColumn::Mapped(m) => &m.column,
        }
    }

    /// `(scale, offset)` from the file's value to flexlink's, for a column of `quantity` (checked
    /// by [`LogLayout::validate`]).
    pub fn affine(&self, quantity: Quantity) -> (f64, f64) {
        match self {
            LogColumn::Name(_) => (1.0, 0.0),
            LogColumn::Mapped(m) => {
                let scale = m.unit.as_deref().and_then(|u| quantity.factor(u)).or(m.scale).unwrap_or(1.0);
                (scale, m.offset.unwrap_or(0.0))
            }
        }
    }
}
