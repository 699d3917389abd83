//! `flexlink linearize`: the plant as a linear model to design on (continuous and discretised at
//! the control period), written as `.npz` or `.json`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::output::outln;
use super::Session;
use flexlink::closed_loop::linear::linearize;
use flexlink::closed_loop::overrides::Override;
use flexlink::io::scenario_file::load_with;
use flexlink::io::staged::Existing;

/// Arguments of `flexlink linearize`.
#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// The scenario (TOML): its model, actuator, sensor position and control period.
    pub scenario: PathBuf,
    /// The model's file: FILE.npz (numpy.load) or FILE.json.
    #[arg(long, value_name = "FILE.npz|FILE.json")]
    pub out: PathBuf,
    /// Override a scenario key (repeatable), as `run --set`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Override::parse)]
    pub sets: Vec<Override>,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

pub(super) fn linearize_cmd(a: &LinearizeArgs, s: &Session) -> Result<()> {
    let loaded = load_with(&a.scenario, &a.sets)?;
    let m = linearize(&loaded).with_context(|| format!("linearising {}", a.scenario.display()))?;
    flexlink::io::linear::write(&m, &a.out, Existing::replace_if(a.force))?;
    outln!(
        "{}: {} states, inputs {}, outputs {}, discretised at {} s",
        a.scenario.display(),
        m.states.len(),
        m.inputs.join(", "),
        m.outputs.join(", "),
        m.dt_secs
    )?;
    s.note(format!("wrote {}", a.out.display()));
    Ok(())
}
