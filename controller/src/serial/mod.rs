//! The serial protocol over which a host drives the controller on its target (processor-in-the-loop,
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
//! | [`Kind`] | direction | payload |
//! |---|---|---|
//! | [`Kind::Configure`] | host -> target | [`Configure`]: the controller's parameters, the reference, the start time |
//! | [`Kind::Sample`] | host -> target | a [`Measurement<f32>`] |
//! | [`Kind::Report`] | host -> target | empty: asks for the [`Facts`] |
//! | [`Kind::Ready`] | target -> host | [`Ready`]: configured, and its timer's calibration |
//! | [`Kind::Reply`] | target -> host | [`Reply`] |
//! | [`Kind::Facts`] | target -> host | [`Facts`]: stack high-water mark and image sizes |
//! | [`Kind::Refused`] | target -> host | a reason, UTF-8 |

mod config;
mod messages;
mod wire;

pub use config::Configure;
pub use messages::{read_sample, write_sample, Facts, Ready, Reply, StepCost};
pub use wire::{Reader, Writer};

#[cfg(doc)]
use crate::Measurement;

/// First byte of every frame.
pub const SYNC: u8 = 0xA5;
/// A frame's kind, its second byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Host -> target: configure (payload [`Configure`]).
    Configure = 0x01,
    /// Host -> target: one control sample (payload a [`Measurement<f32>`]).
    Sample = 0x02,
    /// Host -> target: ask for the [`Facts`] (empty payload).
    Report = 0x03,
    /// Target -> host: configured (payload [`Ready`]).
    Ready = 0x81,
    /// Target -> host: one command (payload [`Reply`]).
    Reply = 0x82,
    /// Target -> host: the facts (payload [`Facts`]).
    Facts = 0x83,
    /// Target -> host: a frame refused (payload the reason, UTF-8).
    Refused = 0x8F,
}

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 7] =
        [Kind::Configure, Kind::Sample, Kind::Report, Kind::Ready, Kind::Reply, Kind::Facts, Kind::Refused];

    /// Its byte on the wire.
    pub const fn byte(self) -> u8 {
        self as u8
    }

    /// The kind of a byte, if it is one.
    pub fn of_byte(b: u8) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.byte() == b)
    }
}

/// Largest payload of any frame.
pub const MAX_PAYLOAD: usize = 512;
/// Bytes around a payload: sync, kind, length, checksum.
pub const OVERHEAD: usize = 6;
/// The most learned weights a [`Reply`] carries (the largest network).
pub const MAX_WEIGHTS: usize = 21;

/// What is wrong with a frame or a payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SerialError {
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

impl core::fmt::Display for SerialError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SerialError::Truncated => f.write_str("the message is shorter than its kind"),
            SerialError::TrailingBytes => f.write_str("the message is longer than its kind"),
            SerialError::TooLong => write!(f, "the length field exceeds {MAX_PAYLOAD} bytes"),
            SerialError::Checksum => f.write_str("the checksum does not match"),
            SerialError::UnexpectedKind(k) => write!(f, "unexpected frame kind 0x{k:02x}"),
            SerialError::BadTag(what) => write!(f, "`{what}` has an unknown tag"),
            SerialError::BadValue(what) => write!(f, "`{what}` is out of range"),
            SerialError::NoRoom => f.write_str("the output buffer is too small"),
        }
    }
}

impl core::error::Error for SerialError {}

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
pub fn frame(kind: Kind, payload: &[u8], out: &mut [u8]) -> Result<usize, SerialError> {
    let kind = kind.byte();
    let n = payload.len();
    if n > MAX_PAYLOAD {
        return Err(SerialError::TooLong);
    }
    if out.len() < n + OVERHEAD {
        return Err(SerialError::NoRoom);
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
    /// [`FrameReader::payload`] until the next byte. A bad length or checksum, or a whole frame of
    /// no known kind, is an error, and the reader starts over.
    pub fn push(&mut self, byte: u8) -> Result<Option<Kind>, SerialError> {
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
            return Err(SerialError::TooLong);
        }
        if self.n >= 4 && self.n == self.len() + OVERHEAD {
            let body = &self.buf[1..4 + self.len()];
            let got = u16::from_le_bytes([self.buf[self.n - 2], self.buf[self.n - 1]]);
            if crc16(0xFFFF, body) != got {
                self.n = 0;
                return Err(SerialError::Checksum);
            }
            return Kind::of_byte(self.buf[1]).map(Some).ok_or(SerialError::UnexpectedKind(self.buf[1]));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimators::{HubDifferentiator, SensorLoopParams};
    use crate::network::NeuronLayout;
    use crate::pid::PidParams;
    use crate::smc::{SmcParams, Surface};
    use crate::{Bounds, Command, CommandLimit, ControllerSpec, Reference, Reject, Status, Trajectory};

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
        let n = frame(Kind::Sample, &[1, 2, 3, 4], &mut out).unwrap();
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
        assert_eq!(got, Some(Kind::Sample));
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
        assert_eq!(Reply::read(&mut Reader::new(&buf[..n - 1])), Err(SerialError::Truncated));
        buf[..4].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(Reply::read(&mut Reader::new(&buf[..n])), Err(SerialError::BadValue("u")));
    }
}
