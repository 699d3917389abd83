//! The `flexlink` command line (parsing only; `main` calls [`run`]).

use anyhow::Result;
use clap::{Parser, Subcommand};

use flexlink::closed_loop::interrupt::Interrupt;

mod bode;
mod calibrate;
mod compare;
mod completions;
mod fmu;
mod linearize;
mod model;
mod modes;
pub mod output;
mod plot;
pub mod progress;
mod pulse;
mod run;
mod schema;
mod sweep;

pub use bode::BodeArgs;
pub use calibrate::CalibrateArgs;
pub use compare::CompareArgs;
pub use completions::CompletionsArgs;
pub use fmu::FmuArgs;
pub use linearize::LinearizeArgs;
pub use model::ModelCommand;
pub use modes::ModesArgs;
pub use plot::PlotArgs;
pub use pulse::PulseArgs;
pub use run::RunArgs;
pub use schema::SchemaArgs;
pub use sweep::{MergeArgs, SweepArgs};

/// flexlink: simulate single-link flexible manipulators.
#[derive(Debug, Parser)]
#[command(name = "flexlink", version, about)]
pub struct Cli {
    /// Say nothing on standard error but errors: no progress, no notes.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// What every command gets besides its arguments.
#[derive(Clone, Debug)]
pub struct Session {
    /// Stops the runs it starts (the process's signals set it).
    pub interrupt: Interrupt,
    /// Progress and notes on standard error, or not.
    pub verbosity: progress::Verbosity,
}

impl Session {
    /// Prints a note on standard error (`wrote ...`), unless quiet.
    pub fn note(&self, text: impl std::fmt::Display) {
        if self.verbosity == progress::Verbosity::Normal {
            output::note(format_args!("{text}"));
        }
    }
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
    /// Plot a run (MCAP or 10-column log) or a sweep table (CSV) as SVG, PNG (300 dpi) or PDF.
    Plot(PlotArgs),
    /// Compare two runs (MCAP or 10-column logs): ITAE of each, RMS difference of the hub angle.
    Compare(CompareArgs),
    /// Fit scenario parameters to logged experiments: the plant alone in windows, the closed loop, or the law alone.
    Calibrate(CalibrateArgs),
    /// The plant as a linear model (A, B, C, D; continuous and ZOH at the control period) as .npz or .json.
    Linearize(LinearizeArgs),
    /// The loop broken at the command (linear plant times the scenario's controller): its -180-degree crossovers and Bode plot.
    Bode(BodeArgs),
    /// The scenario's plant, actuator and sensors as an FMI 2.0 co-simulation FMU (Simulink, OpenModelica, FMPy).
    Fmu(FmuArgs),
    /// Open-loop response to a hub torque pulse, as CSV on stdout (time, q, q').
    #[command(allow_negative_numbers = true)]
    Pulse(PulseArgs),
    /// The JSON Schema of scenario files, for editors (taplo, Even Better TOML) and validators.
    Schema(SchemaArgs),
    /// A shell's completion script (bash, zsh, fish, elvish, powershell), on standard output.
    Completions(CompletionsArgs),
    /// The man page (roff), on standard output: `flexlink man > flexlink.1`.
    Man,
}

/// Runs a parsed command line; `interrupt` stops the runs it starts (the process's signals set it).
pub fn run(cli: &Cli, interrupt: &Interrupt) -> Result<()> {
    let s = Session {
        interrupt: interrupt.clone(),
        verbosity: if cli.quiet { progress::Verbosity::Quiet } else { progress::Verbosity::Normal },
    };
    match &cli.command {
        Command::Model(ModelCommand::Beam(a)) => model::model_beam(a, &s),
        Command::Run(a) => run::run_scenario(a, &s),
        Command::Sweep(a) => sweep::sweep(a, &s),
        Command::Plot(a) => plot::plot(a, &s),
        Command::Calibrate(a) => calibrate::calibrate_cmd(a, &s),
        Command::Compare(a) => compare::compare_runs(a, &s),
        Command::SweepMerge(a) => sweep::sweep_merge(a, &s),
        Command::Linearize(a) => linearize::linearize_cmd(a, &s),
        Command::Bode(a) => bode::bode(a, &s),
        Command::Fmu(a) => fmu::fmu(a, &s),
        Command::Modes(a) => modes::modes(a),
        Command::Pulse(a) => pulse::pulse(a),
        Command::Schema(a) => schema::schema(a, &s),
        Command::Completions(a) => completions::completions(a),
        Command::Man => completions::man(),
    }
}
