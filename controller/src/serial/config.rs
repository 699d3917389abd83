//! The configuration message: every parameter of the controller and the reference.

use super::{Reader, SerialError, Writer};
use crate::estimators::{EstimatorParams, FilterStep, HubDifferentiator, SensorLoopParams};
use crate::network::NeuronLayout;
use crate::pid::PidParams;
use crate::smc::{ErrorSign, SmcParams, Surface};
use crate::{Bounds, CommandLimit, ControllerSpec, Trajectory};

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
    pub fn write(&self, w: &mut Writer) -> Result<(), SerialError> {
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
            ControllerSpec::OpenLoop(p) => {
                w.u8(3)?;
                let crate::spec::OpenLoopParams { estimator } = p;
                write_estimator(estimator, w)?;
            }
        }
        write_trajectory(&self.reference, w)?;
        w.u64(self.start_us)
    }

    /// Decodes a payload (all of it).
    pub fn read(r: &mut Reader) -> Result<Self, SerialError> {
        let spec = match r.u8()? {
            0 => ControllerSpec::Intelligent(read_smc(r)?),
            1 => ControllerSpec::Adaptive(read_smc(r)?),
            2 => ControllerSpec::Pid(read_pid(r)?),
            3 => ControllerSpec::OpenLoop(crate::spec::OpenLoopParams { estimator: read_estimator(r)? }),
            _ => return Err(SerialError::BadTag("controller.kind")),
        };
        let reference = read_trajectory(r)?;
        let start_us = r.u64()?;
        r.finish()?;
        Ok(Self { spec, reference, start_us })
    }
}

// Every parameter struct is destructured whole, so a new field fails to compile here until the
// link carries it.
fn write_smc(p: &SmcParams, w: &mut Writer) -> Result<(), SerialError> {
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
    w.u32(u32::try_from(neuron_count).map_err(|_| SerialError::BadValue("neuron_count"))?)?;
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

fn read_smc(r: &mut Reader) -> Result<SmcParams, SerialError> {
    let mut v = [0.0; 9];
    for x in &mut v {
        *x = r.f64()?;
    }
    let [ms_hat, fs_hat, kappa, varphi, alpha_a, lambda_a, alpha_u, lambda_u, nu] = v;
    let error_sign = read_sign(r)?;
    let neurons = match r.u8()? {
        0 => NeuronLayout::Published,
        1 => NeuronLayout::Uniform { span_varphi: r.f64()?, width_varphi: r.f64()? },
        _ => return Err(SerialError::BadTag("neurons.kind")),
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
        _ => return Err(SerialError::BadTag("surface.kind")),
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

fn write_pid(p: &PidParams, w: &mut Writer) -> Result<(), SerialError> {
    let PidParams { kp, kd, ki, integral_limit, error_sign, u_limit, estimator } = *p;
    for v in [kp, kd, ki, integral_limit] {
        w.f64(v)?;
    }
    write_sign(error_sign, w)?;
    write_limit(u_limit, w)?;
    write_estimator(&estimator, w)
}

fn read_pid(r: &mut Reader) -> Result<PidParams, SerialError> {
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

fn write_sign(s: ErrorSign, w: &mut Writer) -> Result<(), SerialError> {
    w.u8(match s {
        ErrorSign::ActualMinusDesired => 0,
        ErrorSign::DesiredMinusActual => 1,
    })
}

fn read_sign(r: &mut Reader) -> Result<ErrorSign, SerialError> {
    match r.u8()? {
        0 => Ok(ErrorSign::ActualMinusDesired),
        1 => Ok(ErrorSign::DesiredMinusActual),
        _ => Err(SerialError::BadTag("error_sign")),
    }
}

fn write_limit(l: Option<CommandLimit>, w: &mut Writer) -> Result<(), SerialError> {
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

fn read_limit(r: &mut Reader) -> Result<Option<CommandLimit>, SerialError> {
    Ok(match r.u8()? {
        0 => None,
        1 => Some(CommandLimit::Symmetric(r.f64()?)),
        2 => Some(CommandLimit::Bounds(Bounds {
            lower: r.opt_f64("u_limit.lower")?,
            upper: r.opt_f64("u_limit.upper")?,
        })),
        _ => return Err(SerialError::BadTag("u_limit")),
    })
}

fn write_estimator(e: &EstimatorParams, w: &mut Writer) -> Result<(), SerialError> {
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

fn read_estimator(r: &mut Reader) -> Result<EstimatorParams, SerialError> {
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
                _ => return Err(SerialError::BadTag("estimator.hub.filter_step")),
            },
        }),
        _ => return Err(SerialError::BadTag("estimator.hub.kind")),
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

fn write_trajectory(t: &Trajectory, w: &mut Writer) -> Result<(), SerialError> {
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

fn read_trajectory(r: &mut Reader) -> Result<Trajectory, SerialError> {
    let tag = r.u8()?;
    let [a, b, c, d] = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
    Ok(match tag {
        0 => Trajectory::Cosine { amplitude_rad: a, omega_radps: b, offset_rad: c },
        1 => Trajectory::MinJerk { from_rad: a, to_rad: b, start_secs: c, duration_secs: d },
        2 => Trajectory::Chirp { amplitude_rad: a, f0_hz: b, f1_hz: c, duration_secs: d },
        _ => return Err(SerialError::BadTag("reference.kind")),
    })
}
