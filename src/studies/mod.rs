//! Many runs: sweeps over a grid of overrides and their tables, Monte Carlo over parameter
//! uncertainty, calibration against logged experiments, and the comparison of two runs.
//!
//! Every run here is a scenario with overrides, run by [`crate::closed_loop::run`]; studies never
//! step a plant themselves. Their one error is [`error::StudyError`].

pub mod calibrate;
pub mod compare;
pub mod error;
pub mod monte_carlo;
pub mod sweep;
pub mod table;
