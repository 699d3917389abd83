//! `flexlink schema`: the JSON Schema of scenario files, derived (schemars) from the types that
//! read them, so that it cannot drift from what `run` accepts. Editors that read JSON Schema for
//! TOML (taplo, Even Better TOML) complete and check keys with it; the shipped scenarios point at
//! the copy in `scenarios/scenario.schema.json` on their first line (`#:schema`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::output::text;
use super::Session;
use flexlink::io::staged::{write_atomically, Existing};

/// Arguments of `flexlink schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// Write it to this file (default: standard output).
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

pub(super) fn schema(a: &SchemaArgs, s: &Session) -> Result<()> {
    let json = flexlink::closed_loop::scenario::json_schema();
    match &a.out {
        Some(out) => {
            write_atomically(out, json.as_bytes(), Existing::replace_if(a.force))?;
            s.note(format!("wrote {}", out.display()));
        }
        None => text(&json)?,
    }
    Ok(())
}
