//! `flexlink completions SHELL` and `flexlink man`: the shell's completion script (clap_complete)
//! and the man page (clap_mangen, roff), generated from the command line's definition, on standard
//! output.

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

pub(super) fn man() -> Result<()> {
    let mut page = Vec::new();
    clap_mangen::Man::new(super::Cli::command()).render(&mut page)?;
    text(&String::from_utf8_lossy(&page))?;
    Ok(())
}
