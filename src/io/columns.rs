//! A run as columns, for a caller that wants arrays (the Python package): every field of every
//! message a run publishes ([`super::topics`]), named `topic.field` (`control.u`, `state.hub_angle_rad`),
//! with the sample times as `time_s`. Rows of numbers (the elastic angles, the network's weights)
//! are a column of rows; text (the command's status) is a column of category codes with the
//! categories beside it.

use super::error::{IoError, Result};

use super::topics::{ActuatorMsg, Cell, ControlMsg, ReferenceMsg, SensorsMsg, StateMsg};
use crate::closed_loop::sample::{LoopSample, RecordError, Recorder};

/// One column's values.
#[derive(Clone, Debug, PartialEq)]
pub enum ColumnData {
    /// One number per sample.
    Numbers(Vec<f64>),
    /// A row of `width` numbers per sample, row after row.
    Rows {
        /// Entries per row.
        width: usize,
        /// The rows, concatenated.
        values: Vec<f64>,
    },
    /// One category per sample: its index into `categories`.
    Categories {
        /// The index of each sample's category.
        codes: Vec<u32>,
        /// The categories, in the order they first appeared.
        categories: Vec<String>,
    },
}

/// A run's every published field, sample by sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    /// `(name, values)`, in the order the messages give them.
    pub columns: Vec<(String, ColumnData)>,
    /// Samples recorded.
    pub samples: usize,
    /// Whether to keep anything (off: a recorder that costs nothing, for a caller that wants only
    /// the metrics). (default: `true`)
    pub keep: bool,
}

impl Default for Columns {
    fn default() -> Self {
        Self { columns: Vec::new(), samples: 0, keep: true }
    }
}

impl Columns {
    /// The column `name`.
    pub fn get(&self, name: &str) -> Option<&ColumnData> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }

    fn push(&mut self, slot: &mut usize, name: impl FnOnce() -> String, cell: Cell) -> Result<()> {
        let i = *slot;
        *slot += 1;
        if self.samples == 0 {
            let data = match cell {
                Cell::Number(_) => ColumnData::Numbers(Vec::new()),
                Cell::Numbers(v) => ColumnData::Rows { width: v.len(), values: Vec::new() },
                Cell::Text(_) => ColumnData::Categories { codes: Vec::new(), categories: Vec::new() },
            };
            self.columns.push((name(), data));
        }
        let Some((name, data)) = self.columns.get_mut(i) else {
            return Err(IoError::content("the run's columns", None, "a sample with more fields than the first"));
        };
        match (data, cell) {
            (ColumnData::Numbers(v), Cell::Number(x)) => v.push(x),
            (ColumnData::Rows { width, values }, Cell::Numbers(x)) if x.len() == *width => values.extend_from_slice(x),
            (ColumnData::Categories { codes, categories }, Cell::Text(t)) => {
                let code = match categories.iter().position(|c| c == t) {
                    Some(k) => k,
                    None => {
                        categories.push(t.to_string());
                        categories.len() - 1
                    }
                };
                codes.push(code as u32);
            }
            _ => {
                let reason = format!("column {name}: a sample of another shape than the first");
                return Err(IoError::content("the run's columns", None, reason));
            }
        }
        Ok(())
    }
}

impl Recorder for Columns {
    fn reads_truth(&self) -> bool {
        self.keep
    }

    fn record(&mut self, s: &LoopSample) -> Result<(), RecordError> {
        self.take(s).map_err(|e| RecordError::new("columns", e))
    }
}

impl Columns {
    /// Adds a sample's every field.
    fn take(&mut self, s: &LoopSample) -> Result<()> {
        if !self.keep {
            return Ok(());
        }
        let mut slot = 0;
        self.push(&mut slot, || "time_s".into(), Cell::Number(s.t_secs))?;
        let mut result = Ok(());
        let mut take = |topic: &'static str, name: &'static str, cell: Cell| {
            if result.is_ok() {
                result = self.push(&mut slot, || format!("{topic}.{name}"), cell);
            }
        };
        ReferenceMsg::of(&s.reference).cells(|n, c| take("reference", n, c));
        StateMsg::of(&s.truth).cells(|n, c| take("state", n, c));
        SensorsMsg::of(&s.sensors).cells(|n, c| take("sensors", n, c));
        if let Some(a) = s.sensors.link_deflection_rad {
            take("sensors", "link_deflection_rad", Cell::Number(a));
        }
        ControlMsg::of(&s.command, &s.weights).cells(|n, c| take("control", n, c));
        ActuatorMsg::of(&s.actuator).cells(|n, c| take("actuator", n, c));
        result?;
        self.samples += 1;
        Ok(())
    }
}
