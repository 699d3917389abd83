//! flexlink: a simulator for single-link flexible manipulators.
//!
//! The crate is laid out as the loop it simulates, each folder importing only from those before it:
//!
//! | folder | owns |
//! |---|---|
//! | [`plant`] | the one link model ([`plant::model::LinkModel`]), URDF and beam files, the rapier chain and the lumped backend, kinematics, modes, the Euler-Bernoulli reference |
//! | [`closed_loop`] | the scenario schema and its overrides, sensor and actuator models, the run loop and its clock, the metric definitions |
//! | [`io`] | MCAP and CSV recorders, the reader of logged runs, figures, the temp-file-and-rename writes |
//! | [`studies`] | sweeps and their tables, Monte Carlo, calibration, comparison of runs |
//! | [`fmu`] | the plant as an FMI 2.0 co-simulation unit: its variables, an instance's life, the archive, the C interface |
//!
//! [`spectral`] (spectral peak fits and power spectra) serves the plant's mode measurement and the
//! figures alike. The controller itself lives in the `flexlink-controller` crate, which knows nothing
//! of any of this.
//!
//! # Limitations
//! - Planar motion only: every joint turns about one common axis, gravity is off (a horizontal link).
//! - The lumped model is linearised about the straight link (no centrifugal stiffening); the rapier
//!   chain is fully nonlinear.
//! - The rapier chain has numerical damping from its implicit spring integration; see [`plant::chain`].
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod closed_loop;
pub mod fmu;
pub mod io;
pub mod plant;
pub mod spectral;
pub mod studies;

/// The README's examples, run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
