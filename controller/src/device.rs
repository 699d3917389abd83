//! The device abstraction shared by the real rig and the simulator, and the one control-loop
//! function both call.
//!
//! A [`Device`] gives one timestamped [`Measurement`] per call and takes one command. The real rig
//! implements it over embedded-hal peripherals; the simulator implements it over its sensor models.
//! [`control_step`] is the whole loop body: read, estimate and control, apply.

use crate::{Command, Controller, Measurement, Real, Trajectory};

/// One sample in, one command out, in the embedded-hal error style.
pub trait Device<F> {
    /// What can go wrong talking to the hardware.
    type Error: core::fmt::Debug;
    /// Reads one measurement (timestamp, encoder angle, tip acceleration).
    fn read(&mut self) -> Result<Measurement<F>, Self::Error>;
    /// Applies one command (the drive's input, e.g. volts).
    fn apply(&mut self, u: F) -> Result<(), Self::Error>;
}

/// One pass of the control loop: `read -> estimate -> control -> apply`. The reference is evaluated
/// at the measurement's own time, `(timestamp_us - start_us) * 1e-6` seconds into the run.
pub fn control_step<F: Real, D: Device<F> + ?Sized, C: Controller<F> + ?Sized>(
    device: &mut D,
    controller: &mut C,
    reference: &Trajectory,
    start_us: u64,
) -> Result<Command<F>, D::Error> {
    let m = device.read()?;
    let t = m.timestamp_us.saturating_sub(start_us) as f64 * 1e-6;
    let r = reference.sample::<F>(t);
    let cmd = controller.step(&m, &r);
    device.apply(cmd.u)?;
    Ok(cmd)
}
