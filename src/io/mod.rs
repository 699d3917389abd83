//! Files into and out of runs: scenario files resolved against the files they name
//! ([`scenario_file`]), the one reader of logged runs ([`runlog`]), the MCAP and CSV recorders, the
//! live view, a run as columns for array users ([`columns`]), the figures, the linear model's files ([`linear`]), and the one temp-file-and-rename every output goes through ([`staged`]), and the one error of them
//! all ([`error::IoError`]).
//!
//! Recorders see a run only through [`crate::closed_loop::sample::Recorder`]; nothing here steps a
//! plant or runs a controller.

pub mod columns;
pub mod csv;
pub mod error;
pub mod linear;
pub mod live;
pub mod mcap;
pub mod outputs;
pub mod plot;
pub mod ros2;
pub mod runlog;
pub mod scenario_file;
pub mod staged;
pub mod topics;
