//! The driver against exact bus traffic (embedded-hal-mock), every safety path, and the control
//! loop on a mock rig.

use std::cell::RefCell;
use std::rc::Rc;

use embedded_hal::i2c::ErrorKind;
use embedded_hal_mock::eh1::digital::{Mock as PinMock, State as PinState, Transaction as PinTx};
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as I2cTx};
use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as PwmTx};
use flexlink_controller::device::{control_step, Device};
use flexlink_controller::driver::encoder::{Encoder, EncoderConfig, QuadratureCounter};
use flexlink_controller::driver::mma8452q::{reg, Address, Config, Error, Mma8452q, Range, TangentAxis, G0};
use flexlink_controller::driver::motor::{DriveConfig, HBridge, MotorOutput};
use flexlink_controller::driver::rig::{Clock, Fault, Rig, RigError, SafetyConfig, State};
use flexlink_controller::smc::{Intelligent, SmcParams};
use flexlink_controller::{Controller, Measurement, Trajectory};

const ADDR: u8 = 0x1D;

fn init_traffic(range_bits: u8) -> Vec<I2cTx> {
    vec![
        I2cTx::write_read(ADDR, vec![reg::WHO_AM_I], vec![0x2A]),
        I2cTx::write(ADDR, vec![reg::CTRL_REG1, 0x00]),
        I2cTx::write(ADDR, vec![reg::XYZ_DATA_CFG, range_bits]),
        I2cTx::write(ADDR, vec![reg::CTRL_REG2, 0x02]),
        I2cTx::write(ADDR, vec![reg::CTRL_REG1, 0x01]),
    ]
}

/// 12-bit left-justified sample bytes for counts (x, y, z).
fn sample_bytes(c: [i16; 3]) -> Vec<u8> {
    c.iter().flat_map(|v| ((v << 4) as u16).to_be_bytes()).collect()
}

#[test]
fn probe_configure_and_read_with_exact_traffic() {
    let mut tx = init_traffic(0b01);
    tx.push(I2cTx::write_read(ADDR, vec![reg::OUT_X_MSB], sample_bytes([512, -1, -2048])));
    tx.push(I2cTx::write_read(ADDR, vec![reg::OUT_X_MSB], sample_bytes([-256, 7, 2047])));
    let mut acc = Mma8452q::new(I2cMock::new(&tx), Address::Sa0High);
    acc.init(Config { range: Range::G4, tangent: TangentAxis::NegY }).unwrap();
    assert_eq!(acc.read_counts().unwrap(), [512, -1, -2048]);
    // -Y axis at 4 g (512 counts/g): 7 counts -> -7/512 g.
    let a = acc.read_tangential_mps2().unwrap();
    assert!((a + 7.0 / 512.0 * G0).abs() < 1e-6, "{a}");
    acc.destroy().done();
}

#[test]
fn wrong_device_and_bus_error_are_their_own_errors() {
    let mut wrong =
        Mma8452q::new(I2cMock::new(&[I2cTx::write_read(ADDR, vec![reg::WHO_AM_I], vec![0x1A])]), Address::Sa0High);
    assert_eq!(wrong.init(Config::default()), Err(Error::WrongDevice(0x1A)));
    wrong.destroy().done();
    let tx = [
        I2cTx::write_read(0x1C, vec![reg::WHO_AM_I], vec![0x2A]),
        I2cTx::write(0x1C, vec![reg::CTRL_REG1, 0x00]).with_error(ErrorKind::Other),
    ];
    let mut bus = Mma8452q::new(I2cMock::new(&tx), Address::Sa0Low);
    assert_eq!(bus.init(Config::default()), Err(Error::Comm(ErrorKind::Other)));
    bus.destroy().done();
}

/// A 16-bit counter replaying a list of raw values.
struct Replay {
    values: Vec<u32>,
    i: usize,
}

impl QuadratureCounter for Replay {
    type Error = ();
    const BITS: u32 = 16;
    fn raw_count(&mut self) -> Result<u32, ()> {
        let v = self.values[self.i.min(self.values.len() - 1)];
        self.i += 1;
        Ok(v)
    }
}

#[test]
fn counter_wrap_around_direction_and_scaling() {
    // Start at 65530, forward through the wrap to 10 (+16), back through it to 65000 (-546).
    let mut e = Encoder::new(Replay { values: vec![65530, 10, 65000], i: 0 }, EncoderConfig::default()).unwrap();
    assert_eq!(e.counts().unwrap(), 16);
    assert_eq!(e.counts().unwrap(), 16 - 546);
    // Scaling: 1024 counts of a 4096-count encoder behind a 2:1 gear = 1/8 hub turn; inverted.
    let cfg = EncoderConfig { counts_per_rev: 4096, gear_ratio: 2.0, invert: true };
    let mut e = Encoder::new(Replay { values: vec![0, 1024], i: 0 }, cfg).unwrap();
    let a = e.angle_rad().unwrap();
    assert!((a + std::f32::consts::TAU / 8.0).abs() < 1e-6, "{a}");
}

#[test]
fn pwm_duty_direction_and_dead_band_for_a_sweep() {
    // 12 V supply, 1000 max duty, 0.05 V dead band: (volts, pin, duty).
    let sweep: [(f32, Option<PinState>, u16); 6] = [
        (6.0, Some(PinState::High), 500),
        (-3.0, Some(PinState::Low), 250),
        (0.04, None, 0),
        (-0.04, None, 0),
        (20.0, Some(PinState::High), 1000),
        (-12.0, Some(PinState::Low), 1000),
    ];
    let mut pwm_tx = vec![PwmTx::max_duty_cycle(1000), PwmTx::set_duty_cycle(0)];
    let mut pin_tx = vec![];
    for (_, pin, duty) in sweep {
        if let Some(p) = pin {
            pin_tx.push(PinTx::set(p));
        }
        pwm_tx.push(PwmTx::set_duty_cycle(duty));
    }
    let mut m = HBridge::new(PwmMock::new(&pwm_tx), PinMock::new(&pin_tx), DriveConfig::default()).unwrap();
    for (v, _, _) in sweep {
        m.set_volts(v).unwrap();
    }
    let (mut pwm, mut pin) = m.destroy();
    pwm.done();
    pin.done();
    // Inverted polarity swaps the pin.
    let inv = HBridge::new(
        PwmMock::new(&[PwmTx::max_duty_cycle(1000), PwmTx::set_duty_cycle(0)]),
        PinMock::new(&[]),
        DriveConfig { invert: true, ..DriveConfig::default() },
    )
    .unwrap();
    assert_eq!(inv.duty_for(6.0), (500, false));
    let (mut pwm, mut pin) = inv.destroy();
    pwm.done();
    pin.done();
}

/// A clock the test moves by hand.
#[derive(Clone, Default)]
struct TestClock(Rc<RefCell<u64>>);

impl Clock for TestClock {
    fn now_us(&mut self) -> u64 {
        *self.0.borrow()
    }
}

impl TestClock {
    fn set(&self, t: u64) {
        *self.0.borrow_mut() = t;
    }
}

/// A motor that records what it was given.
#[derive(Clone, Default)]
struct Recorder(Rc<RefCell<Vec<f32>>>);

impl MotorOutput for Recorder {
    type Error = ();
    fn set_volts(&mut self, v: f32) -> Result<(), ()> {
        self.0.borrow_mut().push(v);
        Ok(())
    }
}

fn rig_with(samples: usize, angles: Vec<u32>) -> (Rig<I2cMock, Replay, Recorder, TestClock>, TestClock, Recorder) {
    let mut tx = init_traffic(0b00);
    for k in 0..samples {
        tx.push(I2cTx::write_read(ADDR, vec![reg::OUT_X_MSB], sample_bytes([(k as i16 * 37) % 300 - 150, 0, 1024])));
    }
    let mut acc = Mma8452q::new(I2cMock::new(&tx), Address::Sa0High);
    acc.init(Config::default()).unwrap();
    let enc = Encoder::new(Replay { values: angles, i: 0 }, EncoderConfig::default()).unwrap();
    let clock = TestClock::default();
    let motor = Recorder::default();
    let rig = Rig::new(acc, enc, motor.clone(), clock.clone(), SafetyConfig::default()).unwrap();
    (rig, clock, motor)
}

fn finish(rig: Rig<I2cMock, Replay, Recorder, TestClock>) {
    let (acc, _, _, _) = rig.destroy();
    acc.destroy().done();
}

#[test]
fn starts_disarmed_and_clamps_when_armed() {
    let (mut rig, clock, motor) = rig_with(3, vec![0, 0, 0, 0]);
    assert_eq!(rig.state(), State::Disarmed);
    rig.read().unwrap();
    rig.apply(2.0).unwrap();
    assert_eq!(rig.last_applied_v(), 0.0, "disarmed: nothing reaches the motor");
    assert_eq!(rig.arm(), State::Armed);
    clock.set(1000);
    rig.read().unwrap();
    rig.apply(7.0).unwrap();
    assert_eq!(rig.last_applied_v(), 3.0, "clamped to u_max");
    clock.set(2000);
    rig.read().unwrap();
    rig.apply(-1.5).unwrap();
    rig.disarm().unwrap();
    assert_eq!(rig.state(), State::Disarmed);
    assert_eq!(*motor.0.borrow(), vec![0.0, 0.0, 3.0, -1.5, 0.0]);
    finish(rig);
}

#[test]
fn every_safety_path_zeroes_the_motor_and_reports_the_fault() {
    // Angle limit: 1.6 rad default; 1100 counts of 4096 = 1.687 rad.
    let (mut rig, _clock, motor) = rig_with(1, vec![0, 1100]);
    rig.arm();
    match rig.read() {
        Err(RigError::Fault(Fault::AngleLimit(a))) => assert!(a > 1.6),
        other => panic!("{other:?}"),
    }
    assert!(matches!(rig.state(), State::Faulted(Fault::AngleLimit(_))));
    assert!(matches!(rig.apply(1.0), Err(RigError::Fault(Fault::AngleLimit(_)))), "latched");
    assert_eq!(*motor.0.borrow().last().unwrap(), 0.0);
    assert_eq!(
        rig.arm(),
        State::Faulted(Fault::AngleLimit(1100.0 * std::f32::consts::TAU / 4096.0)),
        "cannot arm while faulted"
    );
    rig.clear_fault();
    assert_eq!(rig.arm(), State::Armed);
    finish(rig);

    // Late sample: a command applied 6 ms after its sample (limit 5 periods of 1 ms).
    let (mut rig, clock, motor) = rig_with(1, vec![0, 0]);
    rig.arm();
    rig.read().unwrap();
    clock.set(6000);
    assert!(matches!(rig.apply(1.0), Err(RigError::Fault(Fault::LateSample(6000)))));
    assert_eq!(*motor.0.borrow().last().unwrap(), 0.0);
    finish(rig);

    // Missing samples: no sample for 10 ms, seen by poll().
    let (mut rig, clock, motor) = rig_with(1, vec![0, 0]);
    rig.arm();
    rig.read().unwrap();
    rig.apply(1.0).unwrap();
    clock.set(4000);
    rig.poll().unwrap();
    clock.set(10_000);
    assert!(matches!(rig.poll(), Err(RigError::Fault(Fault::MissingSamples(10_000)))));
    assert_eq!(*motor.0.borrow().last().unwrap(), 0.0);
    finish(rig);

    // Non-finite command.
    for bad in [f32::NAN, f32::INFINITY] {
        let (mut rig, _clock, motor) = rig_with(1, vec![0, 0]);
        rig.arm();
        rig.read().unwrap();
        assert!(matches!(rig.apply(bad), Err(RigError::Fault(Fault::NonFiniteCommand))));
        assert!(motor.0.borrow().iter().all(|v| v.is_finite()));
        assert_eq!(*motor.0.borrow().last().unwrap(), 0.0);
        finish(rig);
    }

    // Armed with no sample yet: applying is refused.
    let (mut rig, _clock, _motor) = rig_with(0, vec![0]);
    rig.arm();
    assert!(matches!(rig.apply(1.0), Err(RigError::Fault(Fault::MissingSamples(0)))));
    finish(rig);
}

/// The same `control_step` drives the mock rig; 50 samples through it give exactly the
/// commands that the same measurements fed straight to a controller give, and the motor gets them
/// (clamped to 3 V).
#[test]
fn control_step_on_the_mock_rig_equals_the_controller_fed_directly() {
    let n = 50;
    let angles: Vec<u32> = (0..=n).map(|k| ((k as i64 * 7 - 100).rem_euclid(65536)) as u32).collect();
    let (mut rig, clock, motor) = rig_with(n, angles);
    rig.arm();
    let mut looped = Intelligent::<f32, 7>::intelligent(SmcParams::default()).unwrap();
    let mut direct = Intelligent::<f32, 7>::intelligent(SmcParams::default()).unwrap();
    let mut seen = Vec::new();
    for k in 0..n {
        clock.set(1000 * k as u64);
        let cmd = control_step(&mut rig, &mut looped, &Trajectory::PAPER, 0).unwrap();
        seen.push(cmd);
    }
    // Rebuild the measurements the rig produced: the same encoder counts and accelerometer bytes.
    for (k, cmd) in seen.iter().enumerate() {
        // `Encoder::new` read the first raw value; sample k reads the (k+1)-th: 7 (k + 1) counts.
        let counts = 7 * (k as i64 + 1);
        let m = Measurement {
            timestamp_us: 1000 * k as u64,
            hub_angle_rad: (counts as f64 / (4096.0 / std::f64::consts::TAU)) as f32,
            tip_accel_mps2: ((k as i16 * 37) % 300 - 150) as f32 / 1024.0 * G0,
            link_deflection_rad: None,
        };
        let r = Trajectory::PAPER.sample::<f32>(m.timestamp_us as f64 * 1e-6);
        assert_eq!(direct.step(&m, &r), *cmd, "sample {k}");
    }
    let applied = motor.0.borrow();
    for (cmd, v) in seen.iter().zip(applied.iter().skip(1)) {
        assert_eq!(*v, cmd.u.clamp(-3.0, 3.0));
    }
    finish(rig);
}
