//! The motor drive: an H-bridge (PWM duty + direction pin) or a DAC voltage output.

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

/// Something that puts a signed voltage on the motor.
pub trait MotorOutput {
    /// What can go wrong.
    type Error: core::fmt::Debug;
    /// Applies `volts` (already clamped and finite).
    fn set_volts(&mut self, volts: f32) -> Result<(), Self::Error>;
}

/// Drive configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveConfig {
    /// Supply voltage: full duty (V). (default: 12)
    pub supply_v: f32,
    /// Commands below this magnitude give zero output, so the bridge never hums (V).
    /// (default: 0.05)
    pub dead_band_v: f32,
    /// Swap the motor's polarity. (default: false)
    pub invert: bool,
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self { supply_v: 12.0, dead_band_v: 0.05, invert: false }
    }
}

/// Errors of the H-bridge: the PWM or the direction pin.
#[derive(Debug, PartialEq, Eq)]
pub enum HBridgeError<P, D> {
    /// The PWM failed.
    Pwm(P),
    /// The direction pin failed.
    Direction(D),
}

/// H-bridge: duty = |v| / supply, direction pin high for positive voltage (unless inverted).
#[derive(Debug)]
pub struct HBridge<P, D> {
    pwm: P,
    dir: D,
    max_duty: u16,
    config: DriveConfig,
}

impl<P: SetDutyCycle, D: OutputPin> HBridge<P, D> {
    /// Takes the PWM channel and the direction pin; sets the output to zero.
    pub fn new(mut pwm: P, dir: D, config: DriveConfig) -> Result<Self, HBridgeError<P::Error, D::Error>> {
        let max_duty = pwm.max_duty_cycle();
        pwm.set_duty_cycle(0).map_err(HBridgeError::Pwm)?;
        Ok(Self { pwm, dir, max_duty, config })
    }

    /// The duty and direction for a voltage: `(duty, forward)`.
    pub fn duty_for(&self, volts: f32) -> (u16, bool) {
        let v = if self.config.invert { -volts } else { volts };
        let mag = v.abs().min(self.config.supply_v);
        // False for NaN too: a non-finite command never drives the motor.
        let outside_dead_band = mag >= self.config.dead_band_v && mag > 0.0;
        if !outside_dead_band {
            return (0, true);
        }
        let duty = libm::roundf(mag / self.config.supply_v * self.max_duty as f32) as u16;
        (duty.min(self.max_duty), v > 0.0)
    }

    /// Gives the peripherals back.
    pub fn destroy(self) -> (P, D) {
        (self.pwm, self.dir)
    }
}

impl<P: SetDutyCycle, D: OutputPin> MotorOutput for HBridge<P, D> {
    type Error = HBridgeError<P::Error, D::Error>;
    fn set_volts(&mut self, volts: f32) -> Result<(), Self::Error> {
        let (duty, forward) = self.duty_for(volts);
        if duty == 0 {
            return self.pwm.set_duty_cycle(0).map_err(HBridgeError::Pwm);
        }
        // The direction pin before the duty, so no pulse goes out the wrong way.
        if forward {
            self.dir.set_high().map_err(HBridgeError::Direction)?;
        } else {
            self.dir.set_low().map_err(HBridgeError::Direction)?;
        }
        self.pwm.set_duty_cycle(duty).map_err(HBridgeError::Pwm)
    }
}

/// A DAC (or analog output) that can be set in volts.
pub trait VoltageDac {
    /// What can go wrong.
    type Error: core::fmt::Debug;
    /// Sets the output (V).
    fn set_output_v(&mut self, volts: f32) -> Result<(), Self::Error>;
}

/// A motor amplifier driven by a DAC voltage: dead band and polarity applied, range clamped.
#[derive(Debug)]
pub struct DacDrive<A> {
    dac: A,
    config: DriveConfig,
}

impl<A: VoltageDac> DacDrive<A> {
    /// Takes the DAC.
    pub fn new(dac: A, config: DriveConfig) -> Self {
        Self { dac, config }
    }
}

impl<A: VoltageDac> MotorOutput for DacDrive<A> {
    type Error = A::Error;
    fn set_volts(&mut self, volts: f32) -> Result<(), Self::Error> {
        let v = if self.config.invert { -volts } else { volts };
        let v = v.clamp(-self.config.supply_v, self.config.supply_v);
        self.dac.set_output_v(if v.abs() < self.config.dead_band_v { 0.0 } else { v })
    }
}
