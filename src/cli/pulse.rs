//! `flexlink pulse`: the open-loop response to a hub torque pulse, as CSV on stdout.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;

use flexlink::plant::chain::{ChainParams, RapierChain};
use flexlink::plant::lumped::LumpedModel;
use flexlink::plant::modal::ModalStepper;
use flexlink::plant::urdf::load_urdf;

/// Arguments of `flexlink pulse`.
#[derive(Debug, Args)]
pub struct PulseArgs {
    /// The URDF model.
    pub model: PathBuf,
    /// Hub torque during the pulse (N m).
    #[arg(long, default_value_t = 0.01)]
    pub torque_nm: f64,
    /// Pulse length (s).
    #[arg(long, default_value_t = 0.05)]
    pub pulse_secs: f64,
    /// Record length (s).
    #[arg(long, default_value_t = 2.0)]
    pub duration_secs: f64,
    /// Backend: rapier (the nonlinear multibody chain) or lumped (the exact linear model).
    #[arg(long, default_value = "rapier")]
    pub backend: String,
    /// Physics step (s).
    #[arg(long, default_value_t = 1e-3)]
    pub dt_secs: f64,
}

pub(super) fn pulse(a: &PulseArgs) -> Result<()> {
    use std::io::Write as _;
    let model = load_urdf(&a.model)?;
    for (name, v) in [
        ("--torque-nm", a.torque_nm),
        ("--pulse-secs", a.pulse_secs),
        ("--duration-secs", a.duration_secs),
        ("--dt-secs", a.dt_secs),
    ] {
        if !v.is_finite() || (name != "--torque-nm" && v < 0.0) {
            bail!("{name} {v}: must be finite{}", if name == "--torque-nm" { "" } else { " and >= 0" });
        }
    }
    let n = model.dofs();
    let steps = (a.duration_secs / a.dt_secs).round() as usize;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let header: Vec<String> = std::iter::once("time_s".to_string())
        .chain((0..n).map(|i| if i == 0 { "theta_rad".into() } else { format!("phi{i}_rad") }))
        .chain((0..n).map(|i| if i == 0 { "theta_radps".into() } else { format!("phi{i}_radps") }))
        .collect();
    writeln!(out, "{}", header.join(","))?;
    let mut write_row = |t: f64, q: &[f64], qd: &[f64]| -> std::io::Result<()> {
        let cells: Vec<String> =
            std::iter::once(t).chain(q.iter().copied()).chain(qd.iter().copied()).map(|v| format!("{v:e}")).collect();
        writeln!(out, "{}", cells.join(","))
    };
    let torque = |k: usize| {
        if (k as f64) * a.dt_secs < a.pulse_secs {
            a.torque_nm
        } else {
            0.0
        }
    };
    match a.backend.as_str() {
        "rapier" => {
            let params = ChainParams { dt_secs: a.dt_secs, ..Default::default() };
            let mut c = RapierChain::new(&model, params)?;
            for k in 0..steps {
                c.step(torque(k));
                write_row(c.state().time_secs, &c.state().q, &c.state().qd)?;
            }
        }
        "lumped" => {
            let mut s = ModalStepper::new(LumpedModel::from_model(&model), a.dt_secs)?;
            for k in 0..steps {
                s.step(torque(k));
                let t = s.time_secs();
                let (q, qd, _) = s.state();
                write_row(t, q, qd)?;
            }
        }
        other => bail!("--backend {other:?}: expected rapier or lumped"),
    }
    out.flush()?;
    Ok(())
}
