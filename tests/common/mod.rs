//! Helpers shared by the end-to-end tests: running the binary and finding bundled files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `pivot` binary built for these tests.
#[allow(dead_code)] // each test binary uses its own subset of these helpers
pub fn pivot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args(args)
        .output()
        .expect("run pivot")
}

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh directory for one test of this process.
#[allow(dead_code)] // each test binary uses its own subset of these helpers
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pivot-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
