//! One closed-loop run: plant -> sensor models -> the controller crate's `Device` -> controller ->
//! actuator -> plant, on the loop's own clock.
//!
//! Owns the one scenario schema ([`scenario`], with its sections in [`sensors`], [`actuator`],
//! [`controllers`]) and the overrides applied to it ([`overrides`]), the run loop ([`run`]), what a
//! sample carries out of it ([`sample`]), the one set of metric definitions ([`metrics`]) and the one
//! reader of a run's record, logged on a rig or by flexlink ([`runlog`]). It writes no files and
//! never looks inside a controller.

pub mod actuator;
pub mod controllers;
pub mod metrics;
pub mod overrides;
pub mod run;
pub mod runlog;
pub mod sample;
pub mod scenario;
pub mod sensors;
