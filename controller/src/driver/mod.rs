//! The controller on the real rig: peripherals behind embedded-hal 1.0 traits, and a safety layer.
//!
//! - [`mma8452q::Mma8452q`]: the tip accelerometer over I2C (register code, eldruin style).
//! - [`encoder::Encoder`]: the hub angle from a hardware quadrature counter, wrap-around handled.
//! - [`motor::HBridge`] (PWM duty + direction pin) and [`motor::DacDrive`] (a voltage output).
//! - [`rig::Rig`]: the three together as a [`crate::device::Device`], with a command clamp, a hub
//!   angle limit, a watchdog on late or missing samples, refusal of non-finite commands and explicit
//!   arm/disarm. It starts disarmed; any fault zeroes the motor and latches until cleared.

pub mod encoder;
pub mod mma8452q;
pub mod motor;
pub mod rig;
