//! The controller on a Linux board (Raspberry Pi, BeagleBone, ...): MMA8452Q on i2c-dev, the hub
//! encoder on a kernel counter device, the H-bridge on sysfs PWM plus a GPIO character-device pin.
//! Built in CI (`--features linux`), not run there.
//!
//! `cargo run -p flexlink-controller --features linux --example linux_rig -- /dev/i2c-1 /dev/gpiochip0 17`
//!
//! It arms the rig, runs the paper's reference for 10 s at 1 kHz with the intelligent controller,
//! then disarms. Any fault stops the motor and ends the run with the fault printed.
//!
//! With `--features live` it also serves the rig over the Foxglove WebSocket protocol (the Foxglove
//! SDK's server, on `FLEXLINK_LIVE_ADDR` or 127.0.0.1:8765): topic `/rig`, JSON, one message per
//! control step with the hub angle and tip acceleration the controller saw, the reference, the
//! sliding surface and the command, as `flexlink run --live` serves a simulated run's `/control`.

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

    #[cfg(feature = "live")]
    let live = live::Live::start()?;

    rig.arm();
    let start = Instant::now();
    let mut next = start;
    while start.elapsed() < Duration::from_secs(10) {
        match control_step(&mut rig, &mut controller, &Trajectory::PAPER, 0) {
            #[cfg(feature = "live")]
            Ok(cmd) => live.publish(start.elapsed(), &Trajectory::PAPER, &cmd),
            #[cfg(not(feature = "live"))]
            Ok(_) => {}
            Err(e) => {
                let _ = rig.disarm();
                return Err(format!("stopped: {e:?} (state {:?})", rig.state()).into());
            }
        }
        next += Duration::from_millis(1);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    rig.disarm().map_err(|e| format!("{e:?}"))?;
    Ok(())
}

#[cfg(feature = "live")]
mod live {
    use std::time::Duration;

    use flexlink_controller::{Command, Trajectory};
    use foxglove::{PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

    const SCHEMA: &str = r#"{"title":"flexlink.Rig","type":"object","properties":{
        "t_secs":{"type":"number"},"theta_d_rad":{"type":"number"},"theta_rad":{"type":"number"},
        "tip_accel_mps2":{"type":"number"},"s":{"type":"number"},"u":{"type":"number"},
        "saturated":{"type":"boolean"}}}"#;

    /// The rig's live view: the server and its one channel.
    pub struct Live {
        _server: WebSocketServerHandle,
        channel: std::sync::Arc<RawChannel>,
    }

    impl Live {
        pub fn start() -> Result<Self, Box<dyn std::error::Error>> {
            let addr = std::env::var("FLEXLINK_LIVE_ADDR").unwrap_or_else(|_| "127.0.0.1:8765".into());
            let (host, port) = addr.rsplit_once(':').ok_or("FLEXLINK_LIVE_ADDR: expected HOST:PORT")?;
            let channel = foxglove::ChannelBuilder::new("/rig")
                .message_encoding("json")
                .schema(Schema::new("flexlink.Rig", "jsonschema", SCHEMA.as_bytes().to_vec()))
                .build_raw()?;
            let server = WebSocketServer::new().name("flexlink rig").bind(host, port.parse()?).start_blocking()?;
            eprintln!("live view on ws://{host}:{}", server.port());
            Ok(Self { _server: server, channel })
        }

        /// One control step; the log time is the time since the run started.
        pub fn publish(&self, t: Duration, reference: &Trajectory, c: &Command<f32>) {
            let t_secs = t.as_secs_f64();
            let e = &c.terms.estimates;
            let msg = format!(
                r#"{{"t_secs":{t_secs},"theta_d_rad":{},"theta_rad":{},"tip_accel_mps2":{},"s":{},"u":{},"saturated":{}}}"#,
                reference.sample::<f64>(t_secs).pos_rad,
                e.theta_rad,
                e.tip_accel_mps2,
                c.terms.s,
                c.u,
                c.saturated
            );
            self.channel.log_with_meta(msg.as_bytes(), PartialMetadata { log_time: Some(t.as_nanos() as u64) });
        }
    }
}
