//! The `flexlink` command line (parsing only; `main` calls [`run`]).

use anyhow::Result;
use clap::{Parser, Subcommand};

use crate::closed_loop::interrupt::Interrupt;

mod calibrate;
mod compare;
mod model;
mod modes;
mod plot;
mod pulse;
mod run;
mod sweep;

pub use calibrate::CalibrateArgs;
pub use compare::CompareArgs;
pub use model::{BeamArgs, ModelCommand};
pub use modes::ModesArgs;
pub use plot::PlotArgs;
pub use pulse::PulseArgs;
pub use run::RunArgs;
pub use sweep::{MergeArgs, SweepArgs};

/// flexlink: simulate single-link flexible manipulators.
#[derive(Debug, Parser)]
#[command(name = "flexlink", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario in closed loop: writes an MCAP, prints the metrics.
    Run(RunArgs),
    /// Write models.
    #[command(subcommand)]
    Model(ModelCommand),
    /// Print the first four flexible modes (Hz) of a URDF: rapier engine, lumped model, beam.
    Modes(ModesArgs),
    /// Run a scenario over a grid of element counts and parameter values, in parallel.
    Sweep(SweepArgs),
    /// Join the CSV tables of sharded sweeps into one.
    SweepMerge(MergeArgs),
    /// Plot a run (MCAP or 10-column log) or a sweep table (CSV) as SVG.
    Plot(PlotArgs),
    /// Compare two runs (MCAP or 10-column logs): ITAE of each, RMS difference of the hub angle.
    Compare(CompareArgs),
    /// Fit scenario parameters to logged experiments: the plant alone in windows, the closed loop, or the law alone.
    Calibrate(CalibrateArgs),
    /// Open-loop response to a hub torque pulse, as CSV on stdout (time, q, q').
    #[command(allow_negative_numbers = true)]
    Pulse(PulseArgs),
}

/// Runs a parsed command line; `interrupt` stops the runs it starts (the process's signals set it).
pub fn run(cli: &Cli, interrupt: &Interrupt) -> Result<()> {
    match &cli.command {
        Command::Model(ModelCommand::Beam(a)) => model::model_beam(a),
        Command::Run(a) => run::run_scenario(a, interrupt),
        Command::Sweep(a) => sweep::sweep(a, interrupt),
        Command::Plot(a) => plot::plot(a),
        Command::Calibrate(a) => calibrate::calibrate_cmd(a, interrupt),
        Command::Compare(a) => compare::compare_runs(a),
        Command::SweepMerge(a) => sweep::sweep_merge(a),
        Command::Modes(a) => modes::modes(a),
        Command::Pulse(a) => pulse::pulse(a),
    }
}
