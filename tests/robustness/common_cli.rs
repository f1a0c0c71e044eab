//! What the robustness tests share: the binary under test and a scratch
//! directory per test.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// The `penumbra` binary Cargo built for these tests.
pub fn penumbra() -> Command {
    Command::new(env!("CARGO_BIN_EXE_penumbra"))
}

/// The project's `scenes/` folder.
pub fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// A fresh scratch directory, removed when dropped.
pub fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary directory")
}
