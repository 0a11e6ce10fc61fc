//! The command-line tests of `cargo xtask`, one module per task; each runs the built binary.

mod bench;
mod report;
mod reproduce;
mod rollout;
mod transitions;
