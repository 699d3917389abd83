//! Files out of runs: the MCAP and CSV recorders, the figures, and the one temp-file-and-rename
//! mechanism every output goes through (logs are read back by [`crate::closed_loop::runlog`]).
//!
//! Recorders see a run only through [`crate::closed_loop::sample::Recorder`]; nothing here steps a
//! plant or runs a controller.

pub mod csv;
pub mod live;
pub mod mcap;
pub mod plot;
pub mod staged;
pub mod topics;
