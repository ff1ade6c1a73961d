//! Helpers shared by the end-to-end tests: running the binary and finding bundled files.

use std::path::Path;
use std::process::{Command, Output};

/// Runs the `pivot` binary built for these tests.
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
