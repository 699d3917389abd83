//! Files in and out of runs: the MCAP and CSV recorders, the reader of logged runs, the figures, and
//! the one temp-file-and-rename mechanism every output goes through.
//!
//! Recorders see a run only through [`crate::closed_loop::sample::Recorder`]; nothing here steps a
//! plant or runs a controller.

pub mod csv;
pub mod mcap;
pub mod plot;
pub mod runlog;
pub mod staged;
