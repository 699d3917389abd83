//! `flexlink completions SHELL`: the shell's completion script, generated from the command line's
//! definition (clap_complete), on standard output.

use anyhow::Result;
use clap::{Args, CommandFactory};
use clap_complete::Shell;

use super::output::text;

/// Arguments of `flexlink completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    pub shell: Shell,
}

pub(super) fn completions(a: &CompletionsArgs) -> Result<()> {
    let mut script = Vec::new();
    clap_complete::generate(a.shell, &mut super::Cli::command(), "flexlink", &mut script);
    text(&String::from_utf8_lossy(&script))?;
    Ok(())
}
