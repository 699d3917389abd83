//! The per-sample messages and the target's reports.

use super::{Reader, SerialError, Writer, MAX_WEIGHTS};
use crate::{Command, Estimates, Measurement, Reference, Reject, Status, Terms};

/// Encodes a sample's payload: the timestamp, the angle, the acceleration, and a flag byte with
/// the gauge's deflection after it where there is one.
pub fn write_sample(m: &Measurement<f32>, w: &mut Writer) -> Result<(), SerialError> {
    let Measurement { timestamp_us, hub_angle_rad, tip_accel_mps2, link_deflection_rad } = *m;
    w.u64(timestamp_us)?;
    w.f32(hub_angle_rad)?;
    w.f32(tip_accel_mps2)?;
    match link_deflection_rad {
        None => w.u8(0),
        Some(a) => {
            w.u8(1)?;
            w.f32(a)
        }
    }
}

/// Decodes a sample's payload (all of it).
pub fn read_sample(r: &mut Reader) -> Result<Measurement<f32>, SerialError> {
    let (timestamp_us, hub_angle_rad, tip_accel_mps2) = (r.u64()?, r.f32()?, r.f32()?);
    let link_deflection_rad = match r.u8()? {
        0 => None,
        1 => Some(r.f32()?),
        _ => return Err(SerialError::BadTag("link_deflection_rad")),
    };
    r.finish()?;
    Ok(Measurement { timestamp_us, hub_angle_rad, tip_accel_mps2, link_deflection_rad })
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
    pub fn write(&self, w: &mut Writer) -> Result<(), SerialError> {
        w.u32(self.ticks_per_1000_nops)?;
        w.u32(self.cycles_per_1000_nops)
    }
    /// Decodes a payload (all of it).
    pub fn read(r: &mut Reader) -> Result<Self, SerialError> {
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
    /// SysTick ticks of [`Trajectory::sample`](crate::Trajectory::sample) at the sample's time (part of `ticks`).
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
    pub fn write(&self, w: &mut Writer) -> Result<(), SerialError> {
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
            return Err(SerialError::BadValue("weights"));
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
    pub fn read(r: &mut Reader) -> Result<Self, SerialError> {
        let mut v = [0.0f32; 23];
        for x in &mut v {
            *x = r.f32()?;
        }
        let [u, u_unlimited, s, s_r, s_r_dot, u_equivalent, switching, d_hat, e, e_dot, e_ddot, dt_secs, theta_rad, theta_dot_radps, theta_ddot_radps2, tip_accel_mps2, phi_rad, phi_dot_radps, phi_ddot_radps2, pos_rad, vel_radps, acc_radps2, jerk_radps3] =
            v;
        if !u.is_finite() {
            return Err(SerialError::BadValue("u"));
        }
        let saturated = match r.u8()? {
            0 => false,
            1 => true,
            _ => return Err(SerialError::BadTag("saturated")),
        };
        let status = match r.u8()? {
            0 => Status::Ok,
            1 => Status::Rejected(Reject::NonFiniteMeasurement),
            2 => Status::Rejected(Reject::NonMonotonicTime),
            3 => Status::Rejected(Reject::NonFiniteReference),
            4 => Status::Fault,
            _ => return Err(SerialError::BadTag("status")),
        };
        let weight_count = usize::from(r.u8()?);
        if weight_count > MAX_WEIGHTS {
            return Err(SerialError::BadValue("weights"));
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
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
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
    pub fn write(&self, w: &mut Writer) -> Result<(), SerialError> {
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
    pub fn read(r: &mut Reader) -> Result<Self, SerialError> {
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
