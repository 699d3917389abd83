//! The one place the sample types change arithmetic: a [`Measurement`], [`Reference`],
//! [`Estimates`], [`Terms`] or [`Command`] in `f32` as `f64` (exactly) or back (rounded), for a host
//! that logs or compares what an `f32` controller did. Each struct is taken apart whole, so a field
//! added to one does not compile until its cast carries it.

use crate::{Command, Estimates, Measurement, Real, Reference, Terms};

/// One arithmetic's value in another's: exact from `f32` to `f64`, rounded to nearest the other way.
fn to<F: Real, G: Real>(x: F) -> G {
    G::c(x.to_f64())
}

impl<F: Real> Measurement<F> {
    /// The sample in arithmetic `G`.
    pub fn cast<G: Real>(&self) -> Measurement<G> {
        let Measurement { timestamp_us, hub_angle_rad, tip_accel_mps2, link_deflection_rad } = *self;
        Measurement {
            timestamp_us,
            hub_angle_rad: to(hub_angle_rad),
            tip_accel_mps2: to(tip_accel_mps2),
            link_deflection_rad: link_deflection_rad.map(to),
        }
    }
}

impl<F: Real> Reference<F> {
    /// The reference in arithmetic `G`.
    pub fn cast<G: Real>(&self) -> Reference<G> {
        let Reference { pos_rad, vel_radps, acc_radps2, jerk_radps3 } = *self;
        Reference {
            pos_rad: to(pos_rad),
            vel_radps: to(vel_radps),
            acc_radps2: to(acc_radps2),
            jerk_radps3: to(jerk_radps3),
        }
    }
}

impl<F: Real> Estimates<F> {
    /// The estimates in arithmetic `G`.
    pub fn cast<G: Real>(&self) -> Estimates<G> {
        let Estimates {
            dt_secs,
            theta_rad,
            theta_dot_radps,
            theta_ddot_radps2,
            tip_accel_mps2,
            phi_rad,
            phi_dot_radps,
            phi_ddot_radps2,
        } = *self;
        Estimates {
            dt_secs: to(dt_secs),
            theta_rad: to(theta_rad),
            theta_dot_radps: to(theta_dot_radps),
            theta_ddot_radps2: to(theta_ddot_radps2),
            tip_accel_mps2: to(tip_accel_mps2),
            phi_rad: to(phi_rad),
            phi_dot_radps: to(phi_dot_radps),
            phi_ddot_radps2: to(phi_ddot_radps2),
        }
    }
}

impl<F: Real> Terms<F> {
    /// The terms in arithmetic `G`.
    pub fn cast<G: Real>(&self) -> Terms<G> {
        let Terms { s, s_r, s_r_dot, u_equivalent, switching, d_hat, e, e_dot, e_ddot, estimates } = *self;
        Terms {
            s: to(s),
            s_r: to(s_r),
            s_r_dot: to(s_r_dot),
            u_equivalent: to(u_equivalent),
            switching: to(switching),
            d_hat: to(d_hat),
            e: to(e),
            e_dot: to(e_dot),
            e_ddot: to(e_ddot),
            estimates: estimates.cast(),
        }
    }
}

impl<F: Real> Command<F> {
    /// The command in arithmetic `G`.
    pub fn cast<G: Real>(&self) -> Command<G> {
        let Command { u, u_unlimited, saturated, status, terms } = *self;
        Command { u: to(u), u_unlimited: to(u_unlimited), saturated, status, terms: terms.cast() }
    }

    /// The command of a controller that reports no terms of a law: `u` applied as it is (no limit,
    /// status ok), with the estimates it worked from.
    pub fn bare(u: F, estimates: Estimates<F>) -> Command<F> {
        Command {
            u,
            u_unlimited: u,
            saturated: false,
            status: crate::Status::Ok,
            terms: Terms { estimates, ..Terms::default() },
        }
    }
}
