//! Shared by the integration tests: a scratch folder that goes when the test does, passed or
//! failed (a failing assertion unwinds through the guard), so no test leaves files in the
//! temporary folder.

use std::path::PathBuf;

/// Removes its folder when dropped.
pub struct Scratch(PathBuf);

impl Scratch {
    /// Takes charge of `dir` (already created by the test).
    pub fn adopt(dir: impl Into<PathBuf>) -> Self {
        Self(dir.into())
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
