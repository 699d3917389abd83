//! The one temp-file-and-rename mechanism: every output flexlink writes goes to a hidden file beside
//! its target and is renamed into place when complete, so a failed run never leaves a truncated file
//! under the requested name, and an existing file is replaced only when asked.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::error::{IoError, Result};

/// What to do with a file already at an output's path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to write (the user's file is kept).
    Refuse,
    /// Replace it when the new file is complete.
    Replace,
}

impl Existing {
    /// `Replace` when the user asked to replace outputs (`--force`, `force=True`): where a flag becomes
    /// this type.
    #[allow(clippy::fn_params_excessive_bools, reason = "the boundary from a command-line flag")]
    pub fn replace_if(force: bool) -> Self {
        if force {
            Existing::Replace
        } else {
            Existing::Refuse
        }
    }
}

/// A file being written under a temporary name, renamed into place by [`Staged::commit`] and
/// removed if dropped uncommitted.
pub struct Staged {
    tmp: PathBuf,
    target: PathBuf,
    done: bool,
}

impl Staged {
    /// Prepares to write `target`; an existing file is refused or replaced as `existing` says.
    pub fn new(target: &Path, existing: Existing) -> Result<Self> {
        if target.exists() && existing == Existing::Refuse {
            return Err(IoError::Exists { path: target.to_path_buf() });
        }
        let dir = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(IoError::NoFolder { path: target.to_path_buf(), folder: dir.to_path_buf() });
        }
        let name = target
            .file_name()
            .ok_or(IoError::Name { path: target.to_path_buf(), expected: "an output needs a file name" })?
            .to_string_lossy();
        clean_stale(dir, &name);
        let tmp = dir.join(format!(".{name}.partial-{}-{}", host(), std::process::id()));
        Ok(Self { tmp, target: target.to_path_buf(), done: false })
    }

    /// The temporary path to write.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Moves the finished file into place.
    pub fn commit(mut self) -> Result<()> {
        std::fs::rename(&self.tmp, &self.target).map_err(IoError::write(&self.target))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// This machine's name, as partial files carry it: on a file system shared by many machines (a
/// cluster's), a process number means something only on the machine that wrote it.
/// (Read once per process.)
pub fn host() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let name = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
        let name: String = name
            .trim()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' })
            .collect();
        if name.is_empty() {
            "localhost".into()
        } else {
            name
        }
    })
}

/// Removes the partial files of `name` in `dir` left by runs that died without cleaning up (a
/// `kill -9`, a power cut): `.<name>.partial-<host>-<pid>` written on this machine whose process
/// no longer exists. One of a process still alive, whatever it is, or of another machine is left
/// alone. Where processes cannot be looked up (no `/proc`), the stale files are only named in a
/// warning.
fn clean_stale(dir: &Path, name: &str) {
    let prefix = format!(".{name}.partial-{}-", host());
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let can_look = Path::new("/proc/self").exists();
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = file.strip_prefix(&prefix).and_then(|p| p.parse::<u32>().ok()) else { continue };
        if pid == std::process::id() {
            continue;
        }
        if !can_look {
            let _ =
                writeln!(std::io::stderr(), "warning: {} may be left over from an interrupted run", e.path().display());
        } else if !Path::new(&format!("/proc/{pid}")).exists() && std::fs::remove_file(e.path()).is_ok() {
            let _ = writeln!(
                std::io::stderr(),
                "removed {}, left by an interrupted run (process {pid})",
                e.path().display()
            );
        }
    }
}

/// Writes `bytes` to `path` through a [`Staged`] file; refuses to replace an existing file unless
/// `force`.
pub fn write_atomically(path: &Path, bytes: &[u8], existing: Existing) -> Result<()> {
    let staged = Staged::new(path, existing)?;
    std::fs::write(staged.path(), bytes).map_err(IoError::write(path))?;
    staged.commit()
}
