//! The command-line tests of `cargo xtask`, one module per task; each runs the built binary.

mod ablations;
mod bench;
mod golden;
mod packaging;
mod report;
mod reproduce;
mod rollout;
mod transitions;

use std::process::{Command, Output};

/// Runs the built `xtask` binary with `args` and collects its output.
fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("xtask runs")
}
