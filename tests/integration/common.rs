//! Helpers shared by the integration test modules.

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the `foldmat` binary in the repository root and returns what it printed.
pub fn foldmat(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_foldmat"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// A fresh folder for one test's files, unique to this test process and `tag`.
pub fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foldmat-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
