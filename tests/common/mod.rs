//! Shared by the integration tests: a scratch folder that goes when the test does, passed or
//! failed (a failing assertion unwinds through the guard), so no test leaves files in the
//! temporary folder.

use std::path::PathBuf;

/// Removes its folder when dropped.
pub struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh, empty folder `flexlink-<name>-<pid>` in the temporary folder (anything an earlier run
/// left under that name removed first), and the guard that removes it.
pub fn scratch(name: &str) -> (Scratch, PathBuf) {
    let dir = std::env::temp_dir().join(format!("flexlink-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    (Scratch(dir.clone()), dir)
}
