//! Helpers of the binary's test suites (`cli.rs`, `faults.rs`).
#![allow(clippy::expect_used, dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `dcil ARGS` to the end.
pub fn dcil(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dcil"))
        .args(args)
        .output()
        .expect("dcil runs")
}

/// A path of this test process under the temporary directory, with nothing there.
pub fn fresh_path(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dcil-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}
