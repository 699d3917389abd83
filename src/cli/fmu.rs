//! `flexlink fmu`: the scenario's plant (with its actuator and sensor models) as an FMI 2.0
//! co-simulation unit, for Simulink's FMU block, OpenModelica, FMPy and every FMI tool.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;

use super::output::outln;
use super::Session;
use flexlink::closed_loop::overrides::Override;
use flexlink::fmu::package::write_fmu;
use flexlink::io::staged::Existing;

/// The shared library's file name (this package's cdylib).
const LIBRARY: &str = "libflexlink.so";

/// Arguments of `flexlink fmu`.
#[derive(Debug, Args)]
pub struct FmuArgs {
    /// The scenario (TOML): its model, actuator, sensors and physics step.
    pub scenario: PathBuf,
    /// The FMU to write (FILE.fmu).
    #[arg(long, value_name = "FILE.fmu")]
    pub out: PathBuf,
    /// Override a scenario key (repeatable), as `run --set`, before it is bundled.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Override::parse)]
    pub sets: Vec<Override>,
    /// The shared library with the FMI functions (default: libflexlink.so beside this program, or
    /// where cargo built it).
    #[arg(long, value_name = "FILE.so")]
    pub library: Option<PathBuf>,
    /// Overwrite the output.
    #[arg(long)]
    pub force: bool,
}

/// Where the shared library is: given, beside the executable, or in the folder cargo built this
/// program's profile into.
fn library(given: Option<&Path>) -> Result<PathBuf> {
    if let Some(p) = given {
        return Ok(p.to_path_buf());
    }
    // Beside the executable, then in cargo's profile folder; in each, where `cargo build` puts it,
    // then in `deps/`, where a build that only made the tests (`cargo test`) left it.
    let mut dirs = Vec::new();
    if let Some(dir) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) {
        dirs.push(dir);
    }
    if let Some(dir) = option_env!("FLEXLINK_PROFILE_DIR") {
        dirs.push(PathBuf::from(dir));
    }
    let places: Vec<PathBuf> = dirs.iter().flat_map(|d| [d.join(LIBRARY), d.join("deps").join(LIBRARY)]).collect();
    if let Some(p) = places.iter().find(|p| p.is_file()) {
        return Ok(p.clone());
    }
    let looked: Vec<String> = places.iter().map(|p| p.display().to_string()).collect();
    bail!(
        "the FMU's shared library {LIBRARY} is not where it was looked for ({}): build it with `cargo build --release` \
         (or `cargo install --path . --target-dir target`) and pass --library target/release/{LIBRARY}",
        looked.join(", ")
    )
}

pub(super) fn fmu(a: &FmuArgs, s: &Session) -> Result<()> {
    if a.out.extension().and_then(|e| e.to_str()) != Some("fmu") {
        bail!("{}: an FMU's file name ends in .fmu", a.out.display());
    }
    let lib = library(a.library.as_deref())?;
    let w = write_fmu(&a.scenario, &a.sets, &lib, &a.out, Existing::replace_if(a.force))?;
    let (i, o, p) = w.counts;
    outln!(
        "{}: FMI 2.0 co-simulation, {i} inputs, {o} outputs, {p} parameters, step {} s, GUID {}",
        a.scenario.display(),
        w.step_secs,
        w.guid
    )?;
    let how = if w.stripped { "stripped" } else { "as built: no `strip` on the PATH" };
    s.note(format!("wrote {} ({} bytes; library {}, {how})", a.out.display(), w.bytes, lib.display()));
    Ok(())
}
