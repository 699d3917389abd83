//! Why a file could not be read or written: the one error of this folder. Each variant names the
//! file (and the line, where there is one) and says its reason once; none names a command-line
//! flag, so the command line and Python each add their own hint ([`IoError::Exists`] is
//! `--force` on one, `force=True` on the other).

use std::path::PathBuf;

/// Why reading or writing a file failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// The file could not be read.
    #[error("reading {}: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// The file (or its staged copy) could not be written or moved into place.
    #[error("writing {}: {reason}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// An output's file exists and replacing it was not asked for
    /// ([`super::staged::Existing::Refuse`]); it is kept as it was.
    #[error("{} exists and is kept (replacing it was not asked for)", path.display())]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// An output's folder does not exist.
    #[error("{}: the folder {} does not exist", path.display(), folder.display())]
    NoFolder {
        /// The file.
        path: PathBuf,
        /// Its folder.
        folder: PathBuf,
    },
    /// An output named so that no writer takes it (its extension, or no file name at all).
    #[error("{}: {expected}", path.display())]
    Name {
        /// The file.
        path: PathBuf,
        /// What names are written.
        expected: &'static str,
    },
    /// Content refused: where (`file:line`) and why.
    #[error("{file}{}: {reason}", line.map_or(String::new(), |l| format!(":{l}")))]
    Content {
        /// The file (or the source's name).
        file: String,
        /// The line (from 1), where the reason is on one.
        line: Option<usize>,
        /// Why.
        reason: String,
    },
    /// A message of a run's MCAP that is not what its topic's writer writes.
    #[error("{topic}: field `{field}` missing or not {expected}")]
    Message {
        /// The message's title (`Reference`, `State`, `Control`).
        topic: &'static str,
        /// The field.
        field: &'static str,
        /// Its JSON type.
        expected: &'static str,
    },
    /// The MCAP library refused a record (reading or writing).
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// Something produced here could not be encoded (a figure's PNG or PDF, an archive, JSON).
    #[error("encoding {what}: {reason}")]
    Encode {
        /// What was being encoded.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// A value the writer or the live view was given that it cannot use.
    #[error("{what} {value}: {reason}")]
    Value {
        /// The option (`live view speed`, `live view address`).
        what: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// The live view's server could not start or advertise its channels.
    #[error("the live view: {reason}")]
    Live {
        /// Why.
        reason: String,
    },
    /// A writer thread that stopped or failed.
    #[error("the {writer} writer {reason}")]
    Writer {
        /// Which (`MCAP`).
        writer: &'static str,
        /// What happened to it.
        reason: &'static str,
    },
}

impl IoError {
    /// The error of writing `path`, for `map_err`.
    pub fn write(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> IoError {
        let path = path.into();
        move |reason| IoError::Write { path, reason }
    }

    /// The error of reading `path`, for `map_err`.
    pub fn read(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> IoError {
        let path = path.into();
        move |reason| IoError::Read { path, reason }
    }

    /// Content of `file` refused at `line` (from 1) for `reason`.
    pub fn content(file: impl Into<String>, line: Option<usize>, reason: impl Into<String>) -> IoError {
        IoError::Content { file: file.into(), line, reason: reason.into() }
    }
}

/// The result of this folder's functions.
pub type Result<T, E = IoError> = std::result::Result<T, E>;
