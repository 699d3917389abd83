//! Why a study (a sweep, a Monte Carlo, a calibration, a comparison) was refused or stopped: the one
//! error of this folder. Options are named by their keys and values, never by a command-line flag;
//! the errors of the files, scenarios and runs a study reads come through whole.

use crate::closed_loop::overrides::OverrideError;
use crate::closed_loop::scenario::ScenarioError;
use crate::closed_loop::sim::RunError;
use crate::io::error::IoError;

/// Why a study failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A scenario (the base, a point's, a target's) was refused.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A file could not be read or written.
    #[error(transparent)]
    File(#[from] IoError),
    /// An override could not be applied.
    #[error(transparent)]
    Override(#[from] OverrideError),
    /// A run stopped.
    #[error(transparent)]
    Run(#[from] RunError),
    /// An option written in a form that does not parse (`key=lo..hi`).
    #[error("{given:?}: expected {expected}")]
    Syntax {
        /// What was written.
        given: String,
        /// The form it takes.
        expected: &'static str,
    },
    /// An option whose value is out of its range.
    #[error("{option} {value}: {reason}")]
    Value {
        /// The option (`fit parameter`, `jitter`, `window_secs`).
        option: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// A study given nothing to do.
    #[error("nothing to {what}: {reason}")]
    Nothing {
        /// The study.
        what: &'static str,
        /// What it needs.
        reason: &'static str,
    },
    /// A stop was asked for while the study ran.
    #[error("the {study} was interrupted {when}")]
    Interrupted {
        /// The study.
        study: &'static str,
        /// Where it was.
        when: String,
    },
    /// One point of a sweep (a Monte Carlo copy) was refused.
    #[error("point {index} ({point}): {source}")]
    Point {
        /// Its index in the grid.
        index: usize,
        /// Its overrides, as `key=value ...`.
        point: String,
        /// Why.
        source: Box<StudyError>,
    },
    /// A table (a sweep's, a shard's) that cannot be read or merged.
    #[error("{table}{}: {reason}", line.map_or(String::new(), |l| format!(":{l}")))]
    Table {
        /// The table's name.
        table: String,
        /// The line (from 1), where the reason is on one.
        line: Option<usize>,
        /// Why.
        reason: String,
    },
    /// Shard tables that are not one complete sweep (the reason names them).
    #[error("{reason}")]
    Shards {
        /// Why.
        reason: String,
    },
    /// A scenario a study cannot use as it is, with the reason.
    #[error("{file}: {reason}")]
    Refused {
        /// The scenario file.
        file: String,
        /// Why.
        reason: String,
    },
    /// The search itself failed (the optimiser's own error, or a thread pool not started).
    #[error("the search: {reason}")]
    Search {
        /// Why.
        reason: String,
    },
}

impl StudyError {
    /// A table refused at `line` (from 1) for `reason`.
    pub fn table(table: impl Into<String>, line: Option<usize>, reason: impl Into<String>) -> Self {
        StudyError::Table { table: table.into(), line, reason: reason.into() }
    }

    /// Shard tables refused for `reason`.
    pub fn shards(reason: String) -> Self {
        StudyError::Shards { reason }
    }

    /// An option written as `given` that does not parse as `expected`.
    pub fn syntax(given: &str, expected: &'static str) -> Self {
        StudyError::Syntax { given: given.to_string(), expected }
    }
}

/// The result of this folder's functions.
pub type Result<T, E = StudyError> = std::result::Result<T, E>;
