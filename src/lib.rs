//! flexlink: a simulator for single-link flexible manipulators.
//!
//! The link is one [`model::LinkModel`], produced by the URDF loader ([`urdf`]) or the beam generator
//! ([`beam`]), and read by every backend: the rapier multibody chain ([`chain`]), the linearised lumped
//! model and its exact discretisation ([`lumped`]), and the exact planar kinematics
//! ([`kinematics`]). [`beam::EulerBernoulli`] is the continuum reference, [`modes`] measures natural
//! frequencies from the engine itself.
//!
//! # Limitations
//! - Planar motion only: every joint turns about one common axis, gravity is off (a horizontal link).
//! - The lumped model is linearised about the straight link (no centrifugal stiffening); the rapier
//!   chain is fully nonlinear.
//! - The rapier chain has numerical damping from its implicit spring integration; see [`chain`].
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod actuator;
pub mod beam;
pub mod calibrate;
pub mod chain;
pub mod cli;
pub mod geometry;
pub mod kinematics;
pub mod lumped;
pub mod metrics;
pub mod model;
pub mod modes;
pub mod plant;
pub mod plot;
pub mod record;
pub mod run;
pub mod scenario;
pub mod sensors;
pub mod spectral;
pub mod sweep;
pub mod urdf;

pub use rapier3d_f64;

/// The README's examples, run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
