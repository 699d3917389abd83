//! The controller on a Linux board (Raspberry Pi, BeagleBone, ...): MMA8452Q on i2c-dev, the hub
//! encoder on a kernel counter device, the H-bridge on sysfs PWM plus a GPIO character-device pin.
//! Built in CI (`--features linux`), not run there.
//!
//! `cargo run -p flexlink-controller --features linux --example linux_rig -- /dev/i2c-1 /dev/gpiochip0 17`
//!
//! It arms the rig, runs the paper's reference for 10 s at 1 kHz with the intelligent controller,
//! then disarms. Any fault stops the motor and ends the run with the fault printed.

use std::fs;
use std::time::{Duration, Instant};

use embedded_hal::pwm::{ErrorType, SetDutyCycle};
use flexlink_controller::device::control_step;
use flexlink_controller::driver::encoder::{Encoder, EncoderConfig, QuadratureCounter};
use flexlink_controller::driver::mma8452q::{Address, Config, Mma8452q};
use flexlink_controller::driver::motor::{DriveConfig, HBridge};
use flexlink_controller::driver::rig::{Clock, Rig, SafetyConfig};
use flexlink_controller::smc::{Intelligent, SmcParams};
use flexlink_controller::Trajectory;
use linux_embedded_hal::gpio_cdev::{Chip, LineRequestFlags};
use linux_embedded_hal::{CdevPin, I2cdev};

/// A kernel counter device (`/sys/bus/counter/devices/counterN/countM/count`), 32 bits wide.
struct SysfsCounter(String);

impl QuadratureCounter for SysfsCounter {
    type Error = std::io::Error;
    const BITS: u32 = 32;
    fn raw_count(&mut self) -> Result<u32, Self::Error> {
        let s = fs::read_to_string(&self.0)?;
        s.trim().parse::<u64>().map(|v| v as u32).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
    }
}

/// A sysfs PWM channel (`/sys/class/pwm/pwmchipN/pwmM`), duty in steps of 1/1000 of the period.
struct SysfsPwm {
    dir: String,
    period_ns: u64,
}

#[derive(Debug)]
struct PwmError;

impl embedded_hal::pwm::Error for PwmError {
    fn kind(&self) -> embedded_hal::pwm::ErrorKind {
        embedded_hal::pwm::ErrorKind::Other
    }
}

impl ErrorType for SysfsPwm {
    type Error = PwmError;
}

impl SetDutyCycle for SysfsPwm {
    fn max_duty_cycle(&self) -> u16 {
        1000
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), PwmError> {
        let ns = self.period_ns * duty as u64 / 1000;
        fs::write(format!("{}/duty_cycle", self.dir), ns.to_string()).map_err(|_| PwmError)
    }
}

struct MonotonicClock(Instant);

impl Clock for MonotonicClock {
    fn now_us(&mut self) -> u64 {
        self.0.elapsed().as_micros() as u64
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let i2c_path = args.get(1).map_or("/dev/i2c-1", |s| s.as_str());
    let chip_path = args.get(2).map_or("/dev/gpiochip0", |s| s.as_str());
    let dir_line: u32 = args.get(3).map_or(Ok(17), |s| s.parse())?;

    let mut accel = Mma8452q::new(I2cdev::new(i2c_path)?, Address::Sa0High);
    accel.init(Config::default()).map_err(|e| format!("accelerometer: {e:?}"))?;
    let encoder =
        Encoder::new(SysfsCounter("/sys/bus/counter/devices/counter0/count0/count".into()), EncoderConfig::default())?;
    let line = Chip::new(chip_path)?.get_line(dir_line)?.request(LineRequestFlags::OUTPUT, 0, "flexlink-dir")?;
    let pwm = SysfsPwm { dir: "/sys/class/pwm/pwmchip0/pwm0".into(), period_ns: 50_000 };
    let motor = HBridge::new(pwm, CdevPin::new(line)?, DriveConfig { supply_v: 12.0, ..DriveConfig::default() })
        .map_err(|e| format!("motor: {e:?}"))?;
    let clock = MonotonicClock(Instant::now());
    let mut rig = Rig::new(accel, encoder, motor, clock, SafetyConfig::default()).map_err(|e| format!("rig: {e:?}"))?;
    let mut controller = Intelligent::<f32, 7>::intelligent(SmcParams::default()).map_err(|e| format!("{e}"))?;

    rig.arm();
    let start = Instant::now();
    let mut next = start;
    while start.elapsed() < Duration::from_secs(10) {
        if let Err(e) = control_step(&mut rig, &mut controller, &Trajectory::PAPER, 0) {
            let _ = rig.disarm();
            return Err(format!("stopped: {e:?} (state {:?})", rig.state()).into());
        }
        next += Duration::from_millis(1);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    rig.disarm().map_err(|e| format!("{e:?}"))?;
    Ok(())
}
