//! The rig as a [`Device`]: encoder, accelerometer and motor behind a safety layer.

use embedded_hal::i2c::I2c;

use super::encoder::{Encoder, QuadratureCounter};
use super::mma8452q::{self, Mma8452q};
use super::motor::MotorOutput;
use crate::device::Device;
use crate::Measurement;

/// A monotonic microsecond clock.
pub trait Clock {
    /// Microseconds since some fixed origin.
    fn now_us(&mut self) -> u64;
}

/// Safety limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyConfig {
    /// Commands are clamped to `+-u_max` (V). (default: 3)
    pub u_max: f32,
    /// A hub angle beyond `+-angle_limit_rad` disarms (rad). (default: 1.6)
    pub angle_limit_rad: f32,
    /// Nominal control period (us). (default: 1000)
    pub period_us: u64,
    /// A command applied more than `watchdog_periods` periods after its sample, or no sample for
    /// that long, trips the watchdog. (default: 5)
    pub watchdog_periods: u32,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self { u_max: 3.0, angle_limit_rad: 1.6, period_us: 1000, watchdog_periods: 5 }
    }
}

/// Why the rig stopped the motor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// The hub went past the angle limit (rad).
    AngleLimit(f32),
    /// A command came too late after its sample (us).
    LateSample(u64),
    /// No sample for too long (us since the last one).
    MissingSamples(u64),
    /// The command was NaN or infinite.
    NonFiniteCommand,
    /// A peripheral failed.
    Peripheral,
}

/// Arming state. The rig starts [`State::Disarmed`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum State {
    /// Motor held at zero; commands are ignored.
    Disarmed,
    /// Commands reach the motor.
    Armed,
    /// Motor held at zero until [`Rig::clear_fault`].
    Faulted(Fault),
}

/// Errors of the rig's [`Device`] implementation.
#[derive(Debug)]
pub enum RigError<EA, EE, EM> {
    /// Accelerometer.
    Accel(mma8452q::Error<EA>),
    /// Encoder counter.
    Encoder(EE),
    /// Motor output.
    Motor(EM),
    /// A safety fault stopped the motor (also readable from [`Rig::state`]).
    Fault(Fault),
}

/// The rig: hub encoder, tip accelerometer, motor, clock, and the safety state machine.
pub struct Rig<I2C, C, M, K> {
    accel: Mma8452q<I2C>,
    encoder: Encoder<C>,
    motor: M,
    clock: K,
    safety: SafetyConfig,
    state: State,
    last_sample_us: Option<u64>,
    last_applied_v: f32,
}

type Err<I2C, C, M> =
    RigError<<I2C as embedded_hal::i2c::ErrorType>::Error, <C as QuadratureCounter>::Error, <M as MotorOutput>::Error>;

impl<I2C: I2c, C: QuadratureCounter, M: MotorOutput, K: Clock> Rig<I2C, C, M, K> {
    /// Assembles a rig (the accelerometer already initialised); the motor is set to zero and the rig
    /// starts disarmed.
    pub fn new(
        accel: Mma8452q<I2C>,
        encoder: Encoder<C>,
        mut motor: M,
        clock: K,
        safety: SafetyConfig,
    ) -> Result<Self, Err<I2C, C, M>> {
        motor.set_volts(0.0).map_err(RigError::Motor)?;
        Ok(Self {
            accel,
            encoder,
            motor,
            clock,
            safety,
            state: State::Disarmed,
            last_sample_us: None,
            last_applied_v: 0.0,
        })
    }

    /// The state, with the latched fault if any.
    pub fn state(&self) -> State {
        self.state
    }

    /// The last voltage sent to the motor.
    pub fn last_applied_v(&self) -> f32 {
        self.last_applied_v
    }

    /// Arms from [`State::Disarmed`]; a faulted rig must be cleared first. Returns the new state.
    pub fn arm(&mut self) -> State {
        if self.state == State::Disarmed {
            self.state = State::Armed;
            // The watchdog starts counting from the next sample.
            self.last_sample_us = None;
        }
        self.state
    }

    /// Disarms: the motor goes to zero.
    pub fn disarm(&mut self) -> Result<(), Err<I2C, C, M>> {
        if self.state == State::Armed {
            self.state = State::Disarmed;
        }
        self.zero()
    }

    /// Clears a latched fault back to [`State::Disarmed`].
    pub fn clear_fault(&mut self) {
        if let State::Faulted(_) = self.state {
            self.state = State::Disarmed;
        }
    }

    fn zero(&mut self) -> Result<(), Err<I2C, C, M>> {
        self.last_applied_v = 0.0;
        self.motor.set_volts(0.0).map_err(RigError::Motor)
    }

    fn trip(&mut self, f: Fault) -> Err<I2C, C, M> {
        self.state = State::Faulted(f);
        match self.zero() {
            Ok(()) => RigError::Fault(f),
            Err(e) => e,
        }
    }

    /// Call when the loop runs without a sample (e.g. from a timer): trips the watchdog when none has
    /// come for `watchdog_periods` periods.
    pub fn poll(&mut self) -> Result<(), Err<I2C, C, M>> {
        if self.state != State::Armed {
            return Ok(());
        }
        if let Some(last) = self.last_sample_us {
            let age = self.clock.now_us().saturating_sub(last);
            if age > self.safety.period_us * self.safety.watchdog_periods as u64 {
                return Err(self.trip(Fault::MissingSamples(age)));
            }
        }
        Ok(())
    }

    /// Gives the peripherals back.
    pub fn destroy(self) -> (Mma8452q<I2C>, Encoder<C>, M, K) {
        (self.accel, self.encoder, self.motor, self.clock)
    }
}

impl<I2C: I2c, C: QuadratureCounter, M: MotorOutput, K: Clock> Device<f32> for Rig<I2C, C, M, K> {
    type Error = Err<I2C, C, M>;

    fn read(&mut self) -> Result<Measurement<f32>, Self::Error> {
        let t = self.clock.now_us();
        let angle = match self.encoder.angle_rad() {
            Ok(a) => a,
            Err(e) => {
                if self.state == State::Armed {
                    let _ = self.trip(Fault::Peripheral);
                }
                return Err(RigError::Encoder(e));
            }
        };
        let accel = match self.accel.read_tangential_mps2() {
            Ok(a) => a,
            Err(e) => {
                if self.state == State::Armed {
                    let _ = self.trip(Fault::Peripheral);
                }
                return Err(RigError::Accel(e));
            }
        };
        if self.state == State::Armed && angle.abs() > self.safety.angle_limit_rad {
            return Err(self.trip(Fault::AngleLimit(angle)));
        }
        self.last_sample_us = Some(t);
        Ok(Measurement { timestamp_us: t, hub_angle_rad: angle, tip_accel_mps2: accel, link_deflection_rad: None })
    }

    fn apply(&mut self, u: f32) -> Result<(), Self::Error> {
        match self.state {
            State::Faulted(f) => {
                self.zero()?;
                return Err(RigError::Fault(f));
            }
            State::Disarmed => return self.zero(),
            State::Armed => {}
        }
        if !u.is_finite() {
            return Err(self.trip(Fault::NonFiniteCommand));
        }
        let now = self.clock.now_us();
        let limit = self.safety.period_us * self.safety.watchdog_periods as u64;
        match self.last_sample_us {
            Some(t) if now.saturating_sub(t) > limit => return Err(self.trip(Fault::LateSample(now - t))),
            None => return Err(self.trip(Fault::MissingSamples(0))),
            _ => {}
        }
        let v = u.clamp(-self.safety.u_max, self.safety.u_max);
        self.motor.set_volts(v).map_err(|e| {
            self.state = State::Faulted(Fault::Peripheral);
            RigError::Motor(e)
        })?;
        self.last_applied_v = v;
        Ok(())
    }
}
