//! Helpers for the end-to-end tests: locating and running the `tread` binary built by the same
//! `cargo test` invocation (`cargo test --workspace` builds it).

use std::path::PathBuf;
use std::process::{Command, Output};

/// Path of the `tread` binary next to this test executable's `deps/` folder.
pub fn tread_bin() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe.parent().and_then(|d| d.parent()).expect("target/<profile>");
    let bin = dir.join("tread");
    assert!(
        bin.is_file(),
        "{} not found: build it with `cargo build -p tread-cli` (cargo test --workspace does)",
        bin.display()
    );
    bin
}

/// Runs `tread` with `args`; returns the output.
pub fn tread(args: &[&str]) -> Output {
    Command::new(tread_bin()).args(args).env("RUST_LOG", "warn").output().expect("tread runs")
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}
