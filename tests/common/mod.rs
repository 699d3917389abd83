//! Shared by the integration tests: the repository's root, and scratch folders (`tempfile`) that go
//! when the test does, passed or failed (a failing assertion unwinds through the guard), so no test
//! leaves files in the temporary folder.
#![allow(dead_code)] // each test binary uses some of these

use std::path::PathBuf;

/// The repository's root (the `flexlink` crate's folder).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh, empty folder named after `name` in the temporary folder, and the guard that removes it.
pub fn scratch(name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::Builder::new().prefix(&format!("flexlink-{name}-")).tempdir().expect("a scratch folder");
    let path = dir.path().to_path_buf();
    (dir, path)
}
