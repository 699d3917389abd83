//! The amplifier between the command and the drive: its zero offset, polarity, saturation, dead band
//! and the output's quantisation (a DAC or PWM of so many bits).

use super::ActuatorParams;

/// The amplifier's output for command `u` (command units, volts for a motor).
pub fn amplifier_output(p: &ActuatorParams, u: f64) -> f64 {
    let u = u + p.offset_u;
    let u = if p.invert { -u } else { u };
    let s = p.saturation_u;
    let clipped = u.clamp(-s, s);
    let v = clipped.signum() * (clipped.abs() - p.dead_band_u).max(0.0);
    if p.dac_bits == 0 {
        return v;
    }
    let lsb = 2.0 * s / ((1u64 << p.dac_bits) as f64 - 1.0);
    (v / lsb).round() * lsb
}
