//! One closed-loop run: plant -> sensor models -> the controller crate's `Device` -> controller ->
//! actuator -> plant, on the loop's own clock.
//!
//! Owns the one scenario schema ([`scenario`], with its sections in [`sensors`], [`actuator`],
//! [`controllers`]) and the overrides applied to it ([`overrides`]), the loop's clock ([`clock`]),
//! the loop itself, steppable from outside ([`sim`]), a whole run driven by a controller ([`run`]),
//! stop requests ([`interrupt`]), the plant as a linear model to design on ([`linear`]), what a
//! sample carries out of it ([`sample`]), the one set of metric definitions ([`metrics`]), the
//! columns of a run's record ([`runlog`]), and a controller on its emulated target ([`pil`]). It
//! writes no files and never looks inside a controller; [`pil`] alone reaches outside the process:
//! it starts the emulator (QEMU) on the firmware image it is given and talks to it over a pipe.

pub mod actuator;
pub mod clock;
pub mod controllers;
pub mod interrupt;
pub mod linear;
pub mod loop_response;
pub mod metrics;
pub mod overrides;
pub mod pil;
pub mod run;
pub mod runlog;
pub mod sample;
pub mod scenario;
pub mod sensors;
pub mod sim;
