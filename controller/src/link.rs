//! The serial link over which a host drives the controller on its target (processor-in-the-loop,
//! or a bench computer feeding a board): the host configures the controller, then sends one
//! measurement per control sample; the target runs [`control_step`](crate::device::control_step)
//! and answers with the whole command, the reference it used, its learned weights and what the
//! step cost it.
//!
//! # Frames
//! `SYNC, kind, len (u16 LE), payload (len bytes), CRC-16/CCITT-FALSE (LE) of kind, len and payload`.
//! Numbers are little-endian; reals travel at the precision they are computed in (`f64` for
//! parameters, `f32` for samples and commands: the target's arithmetic). Every message has one
//! exact length (the configuration one exact length per kind of controller), and a frame whose
//! checksum, kind, length or contents are wrong is refused, never guessed at.
//!
//! | kind | direction | payload |
//! |---|---|---|
//! | [`CONFIGURE`] | host -> target | [`Configure`]: the controller's parameters, the reference, the start time |
//! | [`SAMPLE`] | host -> target | a [`Measurement<f32>`] |
//! | [`REPORT`] | host -> target | empty: asks for the [`Facts`] |
//! | [`READY`] | target -> host | [`Ready`]: configured, and its timer's calibration |
//! | [`REPLY`] | target -> host | [`Reply`] |
//! | [`FACTS`] | target -> host | [`Facts`]: stack high-water mark and image sizes |
//! | [`REFUSED`] | target -> host | a reason, UTF-8 |

use crate::estimators::{EstimatorParams, FilterStep, HubDifferentiator, SensorLoopParams};
use crate::network::NeuronLayout;
use crate::pid::PidParams;
use crate::smc::{ErrorSign, SmcParams, Surface};
use crate::{Bounds, Command, CommandLimit, ControllerSpec, Estimates, Measurement, Reference, Reject, Status};
use crate::{Terms, Trajectory};

/// First byte of every frame.
pub const SYNC: u8 = 0xA5;
/// Host -> target: configure (payload [`Configure`]).
pub const CONFIGURE: u8 = 0x01;
/// Host -> target: one control sample (payload a [`Measurement<f32>`]).
pub const SAMPLE: u8 = 0x02;
/// Host -> target: ask for the [`Facts`] (empty payload).
pub const REPORT: u8 = 0x03;
/// Target -> host: configured (payload [`Ready`]).
pub const READY: u8 = 0x81;
/// Target -> host: one command (payload [`Reply`]).
pub const REPLY: u8 = 0x82;
/// Target -> host: the facts (payload [`Facts`]).
pub const FACTS: u8 = 0x83;
/// Target -> host: a frame refused (payload the reason, UTF-8).
pub const REFUSED: u8 = 0x8F;

/// Largest payload of any frame.
pub const MAX_PAYLOAD: usize = 512;
/// Bytes around a payload: sync, kind, length, checksum.
pub const OVERHEAD: usize = 6;
/// The most learned weights a [`Reply`] carries (the largest network).
pub const MAX_WEIGHTS: usize = 21;

/// What is wrong with a frame or a payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkError {
    /// The payload ended before the message did.
    Truncated,
    /// Bytes left after the message.
    TrailingBytes,
    /// The length field exceeds [`MAX_PAYLOAD`].
    TooLong,
    /// The checksum does not match.
    Checksum,
    /// A kind this side does not expect here.
    UnexpectedKind(u8),
    /// A tag (enum variant, option, status) that names nothing.
    BadTag(&'static str),
    /// A value out of its range (a non-finite command, too many weights).
    BadValue(&'static str),
    /// The buffer to write into is too small.
    NoRoom,
}

impl core::fmt::Display for LinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LinkError::Truncated => f.write_str("the message is shorter than its kind"),
            LinkError::TrailingBytes => f.write_str("the message is longer than its kind"),
            LinkError::TooLong => write!(f, "the length field exceeds {MAX_PAYLOAD} bytes"),
            LinkError::Checksum => f.write_str("the checksum does not match"),
            LinkError::UnexpectedKind(k) => write!(f, "unexpected frame kind 0x{k:02x}"),
            LinkError::BadTag(what) => write!(f, "`{what}` has an unknown tag"),
            LinkError::BadValue(what) => write!(f, "`{what}` is out of range"),
            LinkError::NoRoom => f.write_str("the output buffer is too small"),
        }
    }
}

impl core::error::Error for LinkError {}

/// CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF), continued from `crc`.
pub fn crc16(mut crc: u16, bytes: &[u8]) -> u16 {
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 { (crc << 1) ^ 0x1021 } else { crc << 1 };
        }
    }
    crc
}

/// Writes a frame of `kind` around `payload` into `out`; returns its length.
pub fn frame(kind: u8, payload: &[u8], out: &mut [u8]) -> Result<usize, LinkError> {
    let n = payload.len();
    if n > MAX_PAYLOAD {
        return Err(LinkError::TooLong);
    }
    if out.len() < n + OVERHEAD {
        return Err(LinkError::NoRoom);
    }
    let len = (n as u16).to_le_bytes();
    out[0] = SYNC;
    out[1] = kind;
    out[2..4].copy_from_slice(&len);
    out[4..4 + n].copy_from_slice(payload);
    let crc = crc16(crc16(0xFFFF, &[kind, len[0], len[1]]), payload);
    out[4 + n..6 + n].copy_from_slice(&crc.to_le_bytes());
    Ok(n + OVERHEAD)
}

/// Reassembles frames from a byte stream, one byte at a time. Bytes before a [`SYNC`] are skipped.
#[derive(Clone, Debug)]
pub struct FrameReader {
    buf: [u8; MAX_PAYLOAD + OVERHEAD],
    n: usize,
}

impl Default for FrameReader {
    fn default() -> Self {
        Self { buf: [0; MAX_PAYLOAD + OVERHEAD], n: 0 }
    }
}

impl FrameReader {
    /// Takes one byte; `Ok(Some(kind))` when it completes a frame, whose payload is then
    /// [`FrameReader::payload`] until the next byte. A bad length or checksum is an error, and the
    /// reader starts over.
    pub fn push(&mut self, byte: u8) -> Result<Option<u8>, LinkError> {
        if self.n == 0 && byte != SYNC {
            return Ok(None);
        }
        if self.n >= self.buf.len() || self.is_complete() {
            self.n = 0;
            return self.push(byte);
        }
        self.buf[self.n] = byte;
        self.n += 1;
        if self.n == 4 && self.len() > MAX_PAYLOAD {
            self.n = 0;
            return Err(LinkError::TooLong);
        }
        if self.n >= 4 && self.n == self.len() + OVERHEAD {
            let body = &self.buf[1..4 + self.len()];
            let got = u16::from_le_bytes([self.buf[self.n - 2], self.buf[self.n - 1]]);
            if crc16(0xFFFF, body) != got {
                self.n = 0;
                return Err(LinkError::Checksum);
            }
            return Ok(Some(self.buf[1]));
        }
        Ok(None)
    }

    fn len(&self) -> usize {
        usize::from(u16::from_le_bytes([self.buf[2], self.buf[3]]))
    }

    fn is_complete(&self) -> bool {
        self.n >= 4 && self.n == self.len() + OVERHEAD
    }

    /// The payload of the frame just completed (empty otherwise).
    pub fn payload(&self) -> &[u8] {
        if self.is_complete() {
            &self.buf[4..4 + self.len()]
        } else {
            &[]
        }
    }
}

/// Little-endian writer into a fixed buffer.
pub struct Writer<'a> {
    buf: &'a mut [u8],
    n: usize,
}

impl<'a> Writer<'a> {
    /// Writes into `buf` from its start.
    pub fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, n: 0 }
    }
    /// Bytes written.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Nothing written yet.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// What was written.
    pub fn written(&self) -> &[u8] {
        &self.buf[..self.n]
    }
    fn put(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        let end = self.n + bytes.len();
        self.buf.get_mut(self.n..end).ok_or(LinkError::NoRoom)?.copy_from_slice(bytes);
        self.n = end;
        Ok(())
    }
    /// One byte.
    pub fn u8(&mut self, v: u8) -> Result<(), LinkError> {
        self.put(&[v])
    }
    /// A `u32`.
    pub fn u32(&mut self, v: u32) -> Result<(), LinkError> {
        self.put(&v.to_le_bytes())
    }
    /// A `u64`.
    pub fn u64(&mut self, v: u64) -> Result<(), LinkError> {
        self.put(&v.to_le_bytes())
    }
    /// An `f32`, bit for bit.
    pub fn f32(&mut self, v: f32) -> Result<(), LinkError> {
        self.put(&v.to_le_bytes())
    }
    /// An `f64`, bit for bit.
    pub fn f64(&mut self, v: f64) -> Result<(), LinkError> {
        self.put(&v.to_le_bytes())
    }
    /// An optional `f64`: a tag byte (0 none, 1 some) and the value when there is one.
    pub fn opt_f64(&mut self, v: Option<f64>) -> Result<(), LinkError> {
        match v {
            None => self.u8(0),
            Some(x) => {
                self.u8(1)?;
                self.f64(x)
            }
        }
    }
}

/// Little-endian reader of a payload.
pub struct Reader<'a> {
    buf: &'a [u8],
}

impl<'a> Reader<'a> {
    /// Reads `buf` from its start.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf }
    }
    /// Fails unless everything was read.
    pub fn finish(&self) -> Result<(), LinkError> {
        if self.buf.is_empty() {
            Ok(())
        } else {
            Err(LinkError::TrailingBytes)
        }
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N], LinkError> {
        let (head, rest) = self.buf.split_at_checked(N).ok_or(LinkError::Truncated)?;
        self.buf = rest;
        let mut out = [0; N];
        out.copy_from_slice(head);
        Ok(out)
    }
    /// The rest, as bytes.
    pub fn rest(&mut self) -> &'a [u8] {
        core::mem::take(&mut self.buf)
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8, LinkError> {
        Ok(self.take::<1>()?[0])
    }
    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, LinkError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, LinkError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    /// An `f32`.
    pub fn f32(&mut self) -> Result<f32, LinkError> {
        Ok(f32::from_le_bytes(self.take()?))
    }
    /// An `f64`.
    pub fn f64(&mut self) -> Result<f64, LinkError> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    /// An optional `f64` (see [`Writer::opt_f64`]).
    pub fn opt_f64(&mut self, what: &'static str) -> Result<Option<f64>, LinkError> {
        match self.u8()? {
            0 => Ok(None),
            1 => Ok(Some(self.f64()?)),
            _ => Err(LinkError::BadTag(what)),
        }
    }
}

/// The configuration: which controller, with what parameters, tracking which reference from when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Configure {
    /// The controller.
    pub spec: ControllerSpec,
    /// The reference the target evaluates at each measurement's time, as on the rig.
    pub reference: Trajectory,
    /// The timestamp at which the reference starts (µs).
    pub start_us: u64,
}

impl Configure {
    /// Encodes the payload.
    pub fn write(&self, w: &mut Writer) -> Result<(), LinkError> {
        match &self.spec {
            ControllerSpec::Intelligent(p) => {
                w.u8(0)?;
                write_smc(p, w)?;
            }
            ControllerSpec::Adaptive(p) => {
                w.u8(1)?;
                write_smc(p, w)?;
            }
            ControllerSpec::Pid(p) => {
                w.u8(2)?;
                write_pid(p, w)?;
            }
        }
        write_trajectory(&self.reference, w)?;
        w.u64(self.start_us)
    }

    /// Decodes a payload (all of it).
    pub fn read(r: &mut Reader) -> Result<Self, LinkError> {
        let spec = match r.u8()? {
            0 => ControllerSpec::Intelligent(read_smc(r)?),
            1 => ControllerSpec::Adaptive(read_smc(r)?),
            2 => ControllerSpec::Pid(read_pid(r)?),
            _ => return Err(LinkError::BadTag("controller.kind")),
        };
        let reference = read_trajectory(r)?;
        let start_us = r.u64()?;
        r.finish()?;
        Ok(Self { spec, reference, start_us })
    }
}

// Every parameter struct is destructured whole, so a new field fails to compile here until the
// link carries it.
fn write_smc(p: &SmcParams, w: &mut Writer) -> Result<(), LinkError> {
    let SmcParams {
        ms_hat,
        fs_hat,
        kappa,
        varphi,
        alpha_a,
        lambda_a,
        alpha_u,
        lambda_u,
        nu,
        error_sign,
        neurons,
        neuron_count,
        d_hat_limit,
        u_limit,
        surface,
        estimator,
    } = *p;
    for v in [ms_hat, fs_hat, kappa, varphi, alpha_a, lambda_a, alpha_u, lambda_u, nu] {
        w.f64(v)?;
    }
    write_sign(error_sign, w)?;
    match neurons {
        NeuronLayout::Published => w.u8(0)?,
        NeuronLayout::Uniform { span_varphi, width_varphi } => {
            w.u8(1)?;
            w.f64(span_varphi)?;
            w.f64(width_varphi)?;
        }
    }
    w.u32(u32::try_from(neuron_count).map_err(|_| LinkError::BadValue("neuron_count"))?)?;
    w.opt_f64(d_hat_limit)?;
    write_limit(u_limit, w)?;
    match surface {
        Surface::Paper => w.u8(0)?,
        Surface::Linear {
            e_coef,
            e_dot_coef,
            e_ddot_coef,
            accel_coef,
            sr_e_dot_coef,
            sr_e_ddot_coef,
            sr_accel_coef,
        } => {
            w.u8(1)?;
            for v in [e_coef, e_dot_coef, e_ddot_coef, accel_coef, sr_e_dot_coef, sr_e_ddot_coef, sr_accel_coef] {
                w.f64(v)?;
            }
        }
    }
    write_estimator(&estimator, w)
}

fn read_smc(r: &mut Reader) -> Result<SmcParams, LinkError> {
    let mut v = [0.0; 9];
    for x in &mut v {
        *x = r.f64()?;
    }
    let [ms_hat, fs_hat, kappa, varphi, alpha_a, lambda_a, alpha_u, lambda_u, nu] = v;
    let error_sign = read_sign(r)?;
    let neurons = match r.u8()? {
        0 => NeuronLayout::Published,
        1 => NeuronLayout::Uniform { span_varphi: r.f64()?, width_varphi: r.f64()? },
        _ => return Err(LinkError::BadTag("neurons.kind")),
    };
    let neuron_count = r.u32()? as usize;
    let d_hat_limit = r.opt_f64("d_hat_limit")?;
    let u_limit = read_limit(r)?;
    let surface = match r.u8()? {
        0 => Surface::Paper,
        1 => Surface::Linear {
            e_coef: r.f64()?,
            e_dot_coef: r.f64()?,
            e_ddot_coef: r.f64()?,
            accel_coef: r.f64()?,
            sr_e_dot_coef: r.f64()?,
            sr_e_ddot_coef: r.f64()?,
            sr_accel_coef: r.f64()?,
        },
        _ => return Err(LinkError::BadTag("surface.kind")),
    };
    let estimator = read_estimator(r)?;
    Ok(SmcParams {
        ms_hat,
        fs_hat,
        kappa,
        varphi,
        alpha_a,
        lambda_a,
        alpha_u,
        lambda_u,
        nu,
        error_sign,
        neurons,
        neuron_count,
        d_hat_limit,
        u_limit,
        surface,
        estimator,
    })
}

fn write_pid(p: &PidParams, w: &mut Writer) -> Result<(), LinkError> {
    let PidParams { kp, kd, ki, integral_limit, error_sign, u_limit, estimator } = *p;
    for v in [kp, kd, ki, integral_limit] {
        w.f64(v)?;
    }
    write_sign(error_sign, w)?;
    write_limit(u_limit, w)?;
    write_estimator(&estimator, w)
}

fn read_pid(r: &mut Reader) -> Result<PidParams, LinkError> {
    Ok(PidParams {
        kp: r.f64()?,
        kd: r.f64()?,
        ki: r.f64()?,
        integral_limit: r.f64()?,
        error_sign: read_sign(r)?,
        u_limit: read_limit(r)?,
        estimator: read_estimator(r)?,
    })
}

fn write_sign(s: ErrorSign, w: &mut Writer) -> Result<(), LinkError> {
    w.u8(match s {
        ErrorSign::ActualMinusDesired => 0,
        ErrorSign::DesiredMinusActual => 1,
    })
}

fn read_sign(r: &mut Reader) -> Result<ErrorSign, LinkError> {
    match r.u8()? {
        0 => Ok(ErrorSign::ActualMinusDesired),
        1 => Ok(ErrorSign::DesiredMinusActual),
        _ => Err(LinkError::BadTag("error_sign")),
    }
}

fn write_limit(l: Option<CommandLimit>, w: &mut Writer) -> Result<(), LinkError> {
    match l {
        None => w.u8(0),
        Some(CommandLimit::Symmetric(x)) => {
            w.u8(1)?;
            w.f64(x)
        }
        Some(CommandLimit::Bounds(Bounds { lower, upper })) => {
            w.u8(2)?;
            w.opt_f64(lower)?;
            w.opt_f64(upper)
        }
    }
}

fn read_limit(r: &mut Reader) -> Result<Option<CommandLimit>, LinkError> {
    Ok(match r.u8()? {
        0 => None,
        1 => Some(CommandLimit::Symmetric(r.f64()?)),
        2 => Some(CommandLimit::Bounds(Bounds {
            lower: r.opt_f64("u_limit.lower")?,
            upper: r.opt_f64("u_limit.upper")?,
        })),
        _ => return Err(LinkError::BadTag("u_limit")),
    })
}

fn write_estimator(e: &EstimatorParams, w: &mut Writer) -> Result<(), LinkError> {
    let EstimatorParams {
        hub,
        link_length_m,
        accel_dc_block_secs,
        elastic_leak_secs,
        hub_filter_secs,
        accel_filter_secs,
    } = *e;
    match hub {
        HubDifferentiator::Levant2 { lipschitz_radps3 } => {
            w.u8(0)?;
            w.f64(lipschitz_radps3)?;
        }
        HubDifferentiator::Levant1Cascade { vel_lipschitz_radps2, acc_lipschitz_radps3 } => {
            w.u8(1)?;
            w.f64(vel_lipschitz_radps2)?;
            w.f64(acc_lipschitz_radps3)?;
        }
        HubDifferentiator::Filtered { vel_bandwidth_radps, acc_bandwidth_radps } => {
            w.u8(2)?;
            w.f64(vel_bandwidth_radps)?;
            w.f64(acc_bandwidth_radps)?;
        }
        HubDifferentiator::SensorLoop(p) => {
            w.u8(3)?;
            let SensorLoopParams {
                period_secs,
                phase_secs,
                angle_filter_per_s,
                observer_gain_per_s,
                observer_slope_per_rad,
                acc_filter_per_s,
                tip_filter_per_s,
                filter_step,
            } = p;
            for v in [
                period_secs,
                phase_secs,
                angle_filter_per_s,
                observer_gain_per_s,
                observer_slope_per_rad,
                acc_filter_per_s,
                tip_filter_per_s,
            ] {
                w.f64(v)?;
            }
            w.u8(match filter_step {
                FilterStep::Exact => 0,
                FilterStep::SlippedRk4 => 1,
            })?;
        }
    }
    for v in [link_length_m, accel_dc_block_secs, elastic_leak_secs, hub_filter_secs, accel_filter_secs] {
        w.f64(v)?;
    }
    Ok(())
}

fn read_estimator(r: &mut Reader) -> Result<EstimatorParams, LinkError> {
    let hub = match r.u8()? {
        0 => HubDifferentiator::Levant2 { lipschitz_radps3: r.f64()? },
        1 => HubDifferentiator::Levant1Cascade { vel_lipschitz_radps2: r.f64()?, acc_lipschitz_radps3: r.f64()? },
        2 => HubDifferentiator::Filtered { vel_bandwidth_radps: r.f64()?, acc_bandwidth_radps: r.f64()? },
        3 => HubDifferentiator::SensorLoop(SensorLoopParams {
            period_secs: r.f64()?,
            phase_secs: r.f64()?,
            angle_filter_per_s: r.f64()?,
            observer_gain_per_s: r.f64()?,
            observer_slope_per_rad: r.f64()?,
            acc_filter_per_s: r.f64()?,
            tip_filter_per_s: r.f64()?,
            filter_step: match r.u8()? {
                0 => FilterStep::Exact,
                1 => FilterStep::SlippedRk4,
                _ => return Err(LinkError::BadTag("estimator.hub.filter_step")),
            },
        }),
        _ => return Err(LinkError::BadTag("estimator.hub.kind")),
    };
    Ok(EstimatorParams {
        hub,
        link_length_m: r.f64()?,
        accel_dc_block_secs: r.f64()?,
        elastic_leak_secs: r.f64()?,
        hub_filter_secs: r.f64()?,
        accel_filter_secs: r.f64()?,
    })
}

fn write_trajectory(t: &Trajectory, w: &mut Writer) -> Result<(), LinkError> {
    let (tag, v) = match *t {
        Trajectory::Cosine { amplitude_rad, omega_radps, offset_rad } => {
            (0, [amplitude_rad, omega_radps, offset_rad, 0.0])
        }
        Trajectory::MinJerk { from_rad, to_rad, start_secs, duration_secs } => {
            (1, [from_rad, to_rad, start_secs, duration_secs])
        }
        Trajectory::Chirp { amplitude_rad, f0_hz, f1_hz, duration_secs } => {
            (2, [amplitude_rad, f0_hz, f1_hz, duration_secs])
        }
    };
    w.u8(tag)?;
    v.iter().try_for_each(|&x| w.f64(x))
}

fn read_trajectory(r: &mut Reader) -> Result<Trajectory, LinkError> {
    let tag = r.u8()?;
    let [a, b, c, d] = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
    Ok(match tag {
        0 => Trajectory::Cosine { amplitude_rad: a, omega_radps: b, offset_rad: c },
        1 => Trajectory::MinJerk { from_rad: a, to_rad: b, start_secs: c, duration_secs: d },
        2 => Trajectory::Chirp { amplitude_rad: a, f0_hz: b, f1_hz: c, duration_secs: d },
        _ => return Err(LinkError::BadTag("reference.kind")),
    })
}

/// Encodes a sample's payload.
pub fn write_sample(m: &Measurement<f32>, w: &mut Writer) -> Result<(), LinkError> {
    let Measurement { timestamp_us, hub_angle_rad, tip_accel_mps2 } = *m;
    w.u64(timestamp_us)?;
    w.f32(hub_angle_rad)?;
    w.f32(tip_accel_mps2)
}

/// Decodes a sample's payload (all of it).
pub fn read_sample(r: &mut Reader) -> Result<Measurement<f32>, LinkError> {
    let m = Measurement { timestamp_us: r.u64()?, hub_angle_rad: r.f32()?, tip_accel_mps2: r.f32()? };
    r.finish()?;
    Ok(m)
}

/// The target is configured; how its timer relates to instructions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ready {
    /// SysTick ticks (processor clock) counted over 1000 single-cycle instructions (`nop`s).
    pub ticks_per_1000_nops: u32,
    /// DWT cycle counter increments over the same 1000 instructions (0 where it does not count).
    pub cycles_per_1000_nops: u32,
}

impl Ready {
    /// Encodes the payload.
    pub fn write(&self, w: &mut Writer) -> Result<(), LinkError> {
        w.u32(self.ticks_per_1000_nops)?;
        w.u32(self.cycles_per_1000_nops)
    }
    /// Decodes a payload (all of it).
    pub fn read(r: &mut Reader) -> Result<Self, LinkError> {
        let v = Self { ticks_per_1000_nops: r.u32()?, cycles_per_1000_nops: r.u32()? };
        r.finish()?;
        Ok(v)
    }
}

/// What the target measured of one step: the SysTick ticks and DWT cycles from when
/// [`control_step`](crate::device::control_step) has read the sample to when it applies the
/// command, and the ticks of evaluating the reference alone.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepCost {
    /// SysTick ticks (processor clock).
    pub ticks: u32,
    /// DWT `CYCCNT` increments.
    pub cycles: u32,
    /// SysTick ticks of [`Trajectory::sample`] at the sample's time (part of `ticks`).
    pub reference_ticks: u32,
}

/// The target's answer to one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reply {
    /// The command, with every term of the law.
    pub command: Command<f32>,
    /// The reference the target evaluated at the sample's time.
    pub reference: Reference<f32>,
    /// The learned weights after the step (the first `weight_count`).
    pub weights: [f32; MAX_WEIGHTS],
    /// How many of `weights` are used.
    pub weight_count: usize,
    /// What the step cost.
    pub cost: StepCost,
}

impl Reply {
    /// The learned weights.
    pub fn weights(&self) -> &[f32] {
        &self.weights[..self.weight_count]
    }

    /// Encodes the payload.
    pub fn write(&self, w: &mut Writer) -> Result<(), LinkError> {
        let Command { u, u_unlimited, saturated, status, terms } = self.command;
        let Terms { s, s_r, s_r_dot, u_equivalent, switching, d_hat, e, e_dot, e_ddot, estimates } = terms;
        let Estimates {
            dt_secs,
            theta_rad,
            theta_dot_radps,
            theta_ddot_radps2,
            tip_accel_mps2,
            phi_rad,
            phi_dot_radps,
            phi_ddot_radps2,
        } = estimates;
        let Reference { pos_rad, vel_radps, acc_radps2, jerk_radps3 } = self.reference;
        for v in [
            u,
            u_unlimited,
            s,
            s_r,
            s_r_dot,
            u_equivalent,
            switching,
            d_hat,
            e,
            e_dot,
            e_ddot,
            dt_secs,
            theta_rad,
            theta_dot_radps,
            theta_ddot_radps2,
            tip_accel_mps2,
            phi_rad,
            phi_dot_radps,
            phi_ddot_radps2,
            pos_rad,
            vel_radps,
            acc_radps2,
            jerk_radps3,
        ] {
            w.f32(v)?;
        }
        w.u8(u8::from(saturated))?;
        w.u8(match status {
            Status::Ok => 0,
            Status::Rejected(Reject::NonFiniteMeasurement) => 1,
            Status::Rejected(Reject::NonMonotonicTime) => 2,
            Status::Rejected(Reject::NonFiniteReference) => 3,
            Status::Fault => 4,
        })?;
        if self.weight_count > MAX_WEIGHTS {
            return Err(LinkError::BadValue("weights"));
        }
        w.u8(self.weight_count as u8)?;
        for &x in self.weights() {
            w.f32(x)?;
        }
        let StepCost { ticks, cycles, reference_ticks } = self.cost;
        w.u32(ticks)?;
        w.u32(cycles)?;
        w.u32(reference_ticks)
    }

    /// Decodes a payload (all of it), refusing a non-finite command: the controller never sends
    /// one (a law that produces one reports a fault and commands 0).
    pub fn read(r: &mut Reader) -> Result<Self, LinkError> {
        let mut v = [0.0f32; 23];
        for x in &mut v {
            *x = r.f32()?;
        }
        let [u, u_unlimited, s, s_r, s_r_dot, u_equivalent, switching, d_hat, e, e_dot, e_ddot, dt_secs, theta_rad, theta_dot_radps, theta_ddot_radps2, tip_accel_mps2, phi_rad, phi_dot_radps, phi_ddot_radps2, pos_rad, vel_radps, acc_radps2, jerk_radps3] =
            v;
        if !u.is_finite() {
            return Err(LinkError::BadValue("u"));
        }
        let saturated = match r.u8()? {
            0 => false,
            1 => true,
            _ => return Err(LinkError::BadTag("saturated")),
        };
        let status = match r.u8()? {
            0 => Status::Ok,
            1 => Status::Rejected(Reject::NonFiniteMeasurement),
            2 => Status::Rejected(Reject::NonMonotonicTime),
            3 => Status::Rejected(Reject::NonFiniteReference),
            4 => Status::Fault,
            _ => return Err(LinkError::BadTag("status")),
        };
        let weight_count = usize::from(r.u8()?);
        if weight_count > MAX_WEIGHTS {
            return Err(LinkError::BadValue("weights"));
        }
        let mut weights = [0.0; MAX_WEIGHTS];
        for x in &mut weights[..weight_count] {
            *x = r.f32()?;
        }
        let cost = StepCost { ticks: r.u32()?, cycles: r.u32()?, reference_ticks: r.u32()? };
        r.finish()?;
        let estimates = Estimates {
            dt_secs,
            theta_rad,
            theta_dot_radps,
            theta_ddot_radps2,
            tip_accel_mps2,
            phi_rad,
            phi_dot_radps,
            phi_ddot_radps2,
        };
        Ok(Self {
            command: Command {
                u,
                u_unlimited,
                saturated,
                status,
                terms: Terms { s, s_r, s_r_dot, u_equivalent, switching, d_hat, e, e_dot, e_ddot, estimates },
            },
            reference: Reference { pos_rad, vel_radps, acc_radps2, jerk_radps3 },
            weights,
            weight_count,
            cost,
        })
    }
}

/// What the target knows about itself: its stack's high-water mark and its image's sections.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Facts {
    /// Deepest stack use since reset (bytes), from the painted stack.
    pub stack_used_bytes: u32,
    /// The stack's size (bytes).
    pub stack_size_bytes: u32,
    /// Of the deepest use, the firmware's main loop's own frame (bytes): the rest is the step's.
    pub main_frame_bytes: u32,
    /// `.text` (bytes).
    pub text_bytes: u32,
    /// `.rodata` (bytes).
    pub rodata_bytes: u32,
    /// `.data` (bytes).
    pub data_bytes: u32,
    /// `.bss` (bytes).
    pub bss_bytes: u32,
    /// The largest step's SysTick ticks.
    pub max_step_ticks: u32,
}

impl Facts {
    /// Encodes the payload.
    pub fn write(&self, w: &mut Writer) -> Result<(), LinkError> {
        let Facts {
            stack_used_bytes,
            stack_size_bytes,
            main_frame_bytes,
            text_bytes,
            rodata_bytes,
            data_bytes,
            bss_bytes,
            max_step_ticks,
        } = *self;
        [
            stack_used_bytes,
            stack_size_bytes,
            main_frame_bytes,
            text_bytes,
            rodata_bytes,
            data_bytes,
            bss_bytes,
            max_step_ticks,
        ]
        .iter()
        .try_for_each(|&v| w.u32(v))
    }
    /// Decodes a payload (all of it).
    pub fn read(r: &mut Reader) -> Result<Self, LinkError> {
        let v = Self {
            stack_used_bytes: r.u32()?,
            stack_size_bytes: r.u32()?,
            main_frame_bytes: r.u32()?,
            text_bytes: r.u32()?,
            rodata_bytes: r.u32()?,
            data_bytes: r.u32()?,
            bss_bytes: r.u32()?,
            max_step_ticks: r.u32()?,
        };
        r.finish()?;
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::smc::SmcParams;

    fn roundtrip(c: &Configure) -> Configure {
        let mut buf = [0u8; MAX_PAYLOAD];
        let mut w = Writer::new(&mut buf);
        c.write(&mut w).unwrap();
        let n = w.len();
        Configure::read(&mut Reader::new(&buf[..n])).unwrap()
    }

    #[test]
    fn configurations_survive_the_link() {
        let mut p = SmcParams {
            d_hat_limit: Some(3.0),
            u_limit: Some(CommandLimit::Bounds(Bounds { lower: None, upper: Some(2.5) })),
            ..SmcParams::default()
        };
        p.estimator.hub = HubDifferentiator::SensorLoop(SensorLoopParams { phase_secs: 0.0015, ..Default::default() });
        p.surface = Surface::Linear {
            e_coef: 1.0,
            e_dot_coef: 2.0,
            e_ddot_coef: 3.0,
            accel_coef: 4.0,
            sr_e_dot_coef: 5.0,
            sr_e_ddot_coef: 6.0,
            sr_accel_coef: 7.0,
        };
        p.neurons = NeuronLayout::Uniform { span_varphi: 1.5, width_varphi: 0.4 };
        for spec in [
            ControllerSpec::Intelligent(p),
            ControllerSpec::Adaptive(SmcParams::default()),
            ControllerSpec::Pid(PidParams::default()),
        ] {
            for reference in [
                Trajectory::PAPER,
                Trajectory::MinJerk { from_rad: 0.0, to_rad: 1.0, start_secs: 0.5, duration_secs: 1.0 },
                Trajectory::Chirp { amplitude_rad: 0.1, f0_hz: 0.5, f1_hz: 5.0, duration_secs: 4.0 },
            ] {
                let c = Configure { spec, reference, start_us: 7 };
                assert_eq!(roundtrip(&c), c);
            }
        }
    }

    #[test]
    fn frames_reassemble_and_bad_ones_are_refused() {
        let mut out = [0u8; 64];
        let n = frame(SAMPLE, &[1, 2, 3, 4], &mut out).unwrap();
        let mut rd = FrameReader::default();
        // Noise before the frame is skipped.
        for b in [0u8, 7, 9] {
            assert_eq!(rd.push(b), Ok(None));
        }
        let mut got = None;
        for &b in &out[..n] {
            if let Some(k) = rd.push(b).unwrap() {
                got = Some(k);
            }
        }
        assert_eq!(got, Some(SAMPLE));
        assert_eq!(rd.payload(), &[1, 2, 3, 4]);
        // One flipped bit anywhere after the sync byte fails the checksum.
        for i in 1..n {
            let mut bad = out;
            bad[i] ^= 0x10;
            let mut rd = FrameReader::default();
            let res: Vec<_> = bad[..n].iter().map(|&b| rd.push(b)).collect();
            let ok = res.iter().any(|r| matches!(r, Ok(Some(_))));
            assert!(!ok, "bit flip at byte {i} accepted");
        }
    }

    extern crate std;
    use std::vec::Vec;

    #[test]
    fn a_reply_survives_and_a_non_finite_command_is_refused() {
        let mut reply = Reply {
            command: Command::default(),
            reference: Reference::default(),
            weights: [0.0; MAX_WEIGHTS],
            weight_count: 7,
            cost: StepCost { ticks: 11, cycles: 0, reference_ticks: 5 },
        };
        reply.command.u = 1.5;
        reply.command.status = Status::Rejected(Reject::NonMonotonicTime);
        reply.weights[6] = -2.0;
        let mut buf = [0u8; MAX_PAYLOAD];
        let mut w = Writer::new(&mut buf);
        reply.write(&mut w).unwrap();
        let n = w.len();
        assert_eq!(Reply::read(&mut Reader::new(&buf[..n])).unwrap(), reply);
        assert_eq!(Reply::read(&mut Reader::new(&buf[..n - 1])), Err(LinkError::Truncated));
        buf[..4].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(Reply::read(&mut Reader::new(&buf[..n])), Err(LinkError::BadValue("u")));
    }
}
