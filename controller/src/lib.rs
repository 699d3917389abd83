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

pub mod device;
pub mod driver;
pub mod estimators;
pub mod frontend;
pub mod network;
pub mod pid;
pub mod real;
pub mod smc;
pub mod trajectory;

pub use frontend::Estimates;
pub use real::Real;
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

/// Applies the optional limit; a non-finite law output becomes a zero command with [`Status::Fault`].
pub(crate) fn finish<F: Real>(u: F, limit: Option<f64>, terms: Terms<F>) -> Command<F> {
    if !u.is_finite() {
        return Command { u: F::ZERO, u_unlimited: F::ZERO, saturated: false, status: Status::Fault, terms };
    }
    let (applied, saturated) = match limit {
        Some(l) => {
            let l = F::c(l);
            let c = u.clamp_to(-l, l);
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
}

impl ParamError {
    /// The parameter concerned, when there is one.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            ParamError::NotFinite(n) | ParamError::NotPositive(n) | ParamError::Negative(n) | ParamError::Zero(n) => {
                Some(n)
            }
            ParamError::NeuronCount { .. } | ParamError::PublishedLayoutNeedsSeven { .. } => Some("neuron_count"),
        }
    }

    /// The reason, without the parameter's name.
    pub fn reason(&self) -> &'static str {
        match self {
            ParamError::NotFinite(_) => "must be finite",
            ParamError::NotPositive(_) => "must be finite and > 0",
            ParamError::Negative(_) => "must be finite and >= 0",
            ParamError::Zero(_) => "must not be 0",
            ParamError::NeuronCount { .. } => "must equal the controller's number of neurons",
            ParamError::PublishedLayoutNeedsSeven { .. } => "the published neuron layout has 7 neurons",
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
            ParamError::NeuronCount { expected, got } => {
                write!(f, "`neuron_count` is {expected} but the controller has {got} neurons")
            }
            ParamError::PublishedLayoutNeedsSeven { got } => {
                write!(f, "the published neuron layout has 7 neurons, not {got}: use a uniform layout")
            }
        }
    }
}

impl core::error::Error for ParamError {}
