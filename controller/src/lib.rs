//! Controllers and estimators for a single-link flexible manipulator, as they run on the device.
//!
//! `#![no_std]`, no heap, no `unsafe`, and no knowledge of any simulator: a controller takes a
//! [`Measurement`] (timestamp, encoder angle, tip accelerometer) and a [`Reference`] and returns a
//! [`Command`] that carries every term of the law, so a run can log them.
//!
//! - [`smc::Intelligent`]: the paper's sliding-mode controller with a one-input Gaussian network learned
//!   online (Lima, Porto, de Oliveira, Bessa, 2021), `N` neurons a const generic (7 published).
//! - [`smc::AdaptiveSmc`]: the paper's adaptive sliding-mode baseline.
//! - [`pid::HubPid`]: a collocated hub PID.
//!
//! Everything is generic over the scalar ([`Real`]: `f32` for a Cortex-M4F, `f64` for reference
//! runs); math goes through `libm` so host and target agree.
//!
//! # Limitations
//! - Only the hub angle and the tangential tip acceleration are used; the elastic coordinate is an
//!   estimate whose low-frequency content is washed out (see [`estimators::ElasticEstimator`]).
//! - `Ms_hat` and `fs_hat` are constants, as published; nothing here identifies the plant.
//! - Timestamps are microseconds (`u64`); two samples with the same timestamp are refused.
#![no_std]
#![deny(unsafe_code)]
#![warn(missing_docs)]

// The schema feature (host only) names its types with an allocated string.
#[cfg(feature = "schemars")]
extern crate alloc;

pub mod cast;
pub mod device;
pub mod driver;
pub mod estimators;
pub mod frontend;
pub mod network;
pub mod pid;
pub mod real;
pub mod serial;
pub mod smc;
pub mod spec;
pub mod trajectory;

pub use frontend::Estimates;
pub use real::Real;
pub use spec::{AnyController, ControllerSpec};
pub use trajectory::{Reference, Trajectory};

/// One sample from the hardware: all a controller ever sees of the plant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement<F> {
    /// When the sample was taken (microseconds, monotonic).
    pub timestamp_us: u64,
    /// Hub angle from the encoder (rad).
    pub hub_angle_rad: F,
    /// Tip accelerometer, the axis tangent to the link (m/s^2).
    pub tip_accel_mps2: F,
    /// A strain gauge's link deflection angle (rad), on a rig that has one (`None` otherwise; the
    /// shipped laws do not read it).
    pub link_deflection_rad: Option<F>,
}

/// Why a sample was refused. The command then holds the previous output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Reject {
    /// The angle or the acceleration is NaN or infinite.
    NonFiniteMeasurement,
    /// The timestamp is not after the previous accepted one.
    NonMonotonicTime,
    /// The reference is NaN or infinite.
    NonFiniteReference,
}

/// What happened to this sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Status {
    /// Used; the command is fresh.
    #[default]
    Ok,
    /// Refused; the command repeats the last good one.
    Rejected(Reject),
    /// The law produced a non-finite output; the command is 0 and the learned state was reset.
    Fault,
}

/// The terms that make up a command (zero where a controller has no such term).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Terms<F> {
    /// Sliding variable `s`.
    pub s: F,
    /// Its reference part `s_r`.
    pub s_r: F,
    /// `s_r'`.
    pub s_r_dot: F,
    /// The equivalent part of the command, `-(fs_hat + s_r') / Ms_hat` (for the PID: its whole output).
    pub u_equivalent: F,
    /// The switching term `kappa sat(s / varphi)`.
    pub switching: F,
    /// The disturbance estimate (network output or adaptive `d_hat`).
    pub d_hat: F,
    /// Hub tracking error `e` (rad).
    pub e: F,
    /// `e'` (rad/s).
    pub e_dot: F,
    /// `e''` (rad/s^2).
    pub e_ddot: F,
    /// The state estimate used.
    pub estimates: Estimates<F>,
}

/// The controller's output for one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command<F> {
    /// The command to apply, after the optional limit.
    pub u: F,
    /// The command before the limit.
    pub u_unlimited: F,
    /// The limit was active.
    pub saturated: bool,
    /// Whether the sample was used.
    pub status: Status,
    /// The terms of the law.
    pub terms: Terms<F>,
}

impl<F: Real> Command<F> {
    fn rejected(&self, why: Reject) -> Command<F> {
        Command { status: Status::Rejected(why), ..*self }
    }
}

/// A clip of the command: `u_limit = 2.8` (both sides) or `u_limit = { upper = 2.8 }` (one side,
/// or two different ones).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(untagged))]
pub enum CommandLimit {
    /// `-limit <= u <= limit`.
    Symmetric(f64),
    /// `lower <= u <= upper`; a side left out is not clipped.
    Bounds(Bounds),
}

/// A number or a `{ lower, upper }` table, with an error that says which was expected.
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for CommandLimit {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = CommandLimit;
            fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
                f.write_str("a command limit: a number (a clip at +-limit) or a table { lower, upper }")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<CommandLimit, E> {
                Ok(CommandLimit::Symmetric(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<CommandLimit, E> {
                Ok(CommandLimit::Symmetric(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<CommandLimit, E> {
                Ok(CommandLimit::Symmetric(v as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<CommandLimit, A::Error> {
                let b = <Bounds as serde::Deserialize>::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(CommandLimit::Bounds(b))
            }
        }
        d.deserialize_any(V)
    }
}

/// The two sides of a [`CommandLimit::Bounds`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Bounds {
    /// Lowest command; `None` = no clip below. (default: `None`)
    pub lower: Option<f64>,
    /// Highest command; `None` = no clip above. (default: `None`)
    pub upper: Option<f64>,
}

impl CommandLimit {
    /// `(lower, upper)`, infinite where a side is open.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            CommandLimit::Symmetric(l) => (-l, l),
            CommandLimit::Bounds(b) => (b.lower.unwrap_or(f64::NEG_INFINITY), b.upper.unwrap_or(f64::INFINITY)),
        }
    }

    /// A symmetric limit must be finite and > 0; bounds must be finite where given, at least one
    /// given, and `lower < upper`.
    pub fn validate(&self, name: &'static str) -> Result<(), ParamError> {
        match *self {
            CommandLimit::Symmetric(l) if !(l.is_finite() && l > 0.0) => Err(ParamError::NotPositive(name)),
            CommandLimit::Symmetric(_) => Ok(()),
            CommandLimit::Bounds(b) => {
                if b.lower.into_iter().chain(b.upper).any(|v| !v.is_finite()) {
                    return Err(ParamError::NotFinite(name));
                }
                match (b.lower, b.upper) {
                    (None, None) => Err(ParamError::EmptyBounds(name)),
                    (Some(lo), Some(hi)) if lo >= hi => Err(ParamError::EmptyBounds(name)),
                    _ => Ok(()),
                }
            }
        }
    }
}

/// Applies the optional limit; a non-finite law output becomes a zero command with [`Status::Fault`].
pub(crate) fn finish<F: Real>(u: F, limit: Option<CommandLimit>, terms: Terms<F>) -> Command<F> {
    if !u.is_finite() {
        return Command { u: F::ZERO, u_unlimited: F::ZERO, saturated: false, status: Status::Fault, terms };
    }
    let (applied, saturated) = match limit {
        Some(l) => {
            let (lo, hi) = l.bounds();
            let c = u.clamp_to(F::c(lo), F::c(hi));
            (c, c != u)
        }
        None => (u, false),
    };
    Command { u: applied, u_unlimited: u, saturated, status: Status::Ok, terms }
}

/// A controller: one sample in, one command out.
pub trait Controller<F: Real> {
    /// Takes one measurement and the reference at its time.
    fn step(&mut self, m: &Measurement<F>, r: &Reference<F>) -> Command<F>;
    /// Returns to the initial state (estimators, learned weights, integrators).
    fn reset(&mut self);
    /// Learned parameters, for logging: network weights, adaptive `d_hat`, or nothing.
    fn weights(&self) -> &[F] {
        &[]
    }
}

/// A parameter out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParamError {
    /// NaN or infinite.
    NotFinite(&'static str),
    /// Must be > 0.
    NotPositive(&'static str),
    /// Must be >= 0.
    Negative(&'static str),
    /// Must not be 0.
    Zero(&'static str),
    /// Bounds that admit nothing: neither side given, or `lower >= upper`.
    EmptyBounds(&'static str),
    /// A phase outside `[0, period)`.
    PhaseOutsidePeriod(&'static str),
    /// A filter rate whose fixed step diverges at the loop's period (the step's gain `>= 2`).
    UnstableStep(&'static str),
    /// `neuron_count` differs from the controller's N.
    NeuronCount {
        /// `neuron_count` in the parameters.
        expected: usize,
        /// The controller's N.
        got: usize,
    },
    /// The published neuron layout has exactly 7 neurons.
    PublishedLayoutNeedsSeven {
        /// The controller's N.
        got: usize,
    },
    /// An open-loop experiment ([`ControllerSpec::OpenLoop`]) has no law to build: its host plays
    /// the command.
    NoLaw,
    /// A neuron count [`AnyController`] does not hold ([`spec::SUPPORTED_NEURON_COUNTS`]).
    UnsupportedNeuronCount {
        /// `neuron_count` in the parameters.
        got: usize,
    },
}

impl ParamError {
    /// The parameter concerned, when there is one.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            ParamError::NotFinite(n)
            | ParamError::NotPositive(n)
            | ParamError::Negative(n)
            | ParamError::Zero(n)
            | ParamError::EmptyBounds(n)
            | ParamError::PhaseOutsidePeriod(n)
            | ParamError::UnstableStep(n) => Some(n),
            ParamError::NeuronCount { .. }
            | ParamError::PublishedLayoutNeedsSeven { .. }
            | ParamError::UnsupportedNeuronCount { .. } => Some("neuron_count"),
            ParamError::NoLaw => Some("kind"),
        }
    }

    /// The same error with its parameter's name mapped by `rename` (a nested struct's error named
    /// from its parent, e.g. `period_secs` as `estimator.hub.period_secs`).
    pub fn renamed(self, rename: impl Fn(&'static str) -> &'static str) -> Self {
        match self {
            ParamError::NotFinite(n) => ParamError::NotFinite(rename(n)),
            ParamError::NotPositive(n) => ParamError::NotPositive(rename(n)),
            ParamError::Negative(n) => ParamError::Negative(rename(n)),
            ParamError::Zero(n) => ParamError::Zero(rename(n)),
            ParamError::EmptyBounds(n) => ParamError::EmptyBounds(rename(n)),
            ParamError::PhaseOutsidePeriod(n) => ParamError::PhaseOutsidePeriod(rename(n)),
            ParamError::UnstableStep(n) => ParamError::UnstableStep(rename(n)),
            e => e,
        }
    }

    /// The reason, without the parameter's name.
    pub fn reason(&self) -> &'static str {
        match self {
            ParamError::NotFinite(_) => "must be finite",
            ParamError::NotPositive(_) => "must be finite and > 0",
            ParamError::Negative(_) => "must be finite and >= 0",
            ParamError::Zero(_) => "must not be 0",
            ParamError::EmptyBounds(_) => "needs `lower < upper`, or one of them",
            ParamError::PhaseOutsidePeriod(_) => "must be >= 0 and below the period",
            ParamError::UnstableStep(_) => {
                "makes the filter's step diverge at the loop's period (its gain reaches 2; for the slipped RK4 above about 1.1 / period_secs)"
            }
            ParamError::NeuronCount { .. } => "must equal the controller's number of neurons",
            ParamError::PublishedLayoutNeedsSeven { .. } => "the published neuron layout has 7 neurons",
            ParamError::UnsupportedNeuronCount { .. } => "is not one of 1, 3, 5, 7, 9, 11, 15, 21",
            ParamError::NoLaw => "is open-loop: there is no law to run, its host plays the command",
        }
    }
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParamError::NotFinite(n) => write!(f, "`{n}` must be finite"),
            ParamError::NotPositive(n) => write!(f, "`{n}` must be finite and > 0"),
            ParamError::Negative(n) => write!(f, "`{n}` must be finite and >= 0"),
            ParamError::Zero(n) => write!(f, "`{n}` must not be 0"),
            ParamError::EmptyBounds(n) => write!(f, "`{n}` needs `lower < upper`, or one of them"),
            ParamError::PhaseOutsidePeriod(n) => write!(f, "`{n}` must be >= 0 and below the period"),
            ParamError::UnstableStep(n) => write!(f, "`{n}` {}", self.reason()),
            ParamError::NeuronCount { expected, got } => {
                write!(f, "`neuron_count` is {expected} but the controller has {got} neurons")
            }
            ParamError::PublishedLayoutNeedsSeven { got } => {
                write!(f, "the published neuron layout has 7 neurons, not {got}: use a uniform layout")
            }
            ParamError::NoLaw => write!(f, "`kind` {}", self.reason()),
            ParamError::UnsupportedNeuronCount { got } => {
                write!(f, "`neuron_count` {got} is not one of {:?}", spec::SUPPORTED_NEURON_COUNTS)
            }
        }
    }
}

impl core::error::Error for ParamError {}
