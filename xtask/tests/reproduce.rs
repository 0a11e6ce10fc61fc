//! `cargo xtask reproduce` and `cargo xtask run`, run as processes.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("xtask-reproduce")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .unwrap()
}

/// A bad command line fails with a message that contains `expected`, and without a panic.
#[track_caller]
fn check_rejected(args: &[&str], expected: &str) {
    let output = xtask(args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{args:?} succeeded");
    assert_ne!(
        output.status.code(),
        Some(101),
        "{args:?} panicked: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    assert!(stderr.contains(expected), "{args:?}: {stderr}");
}

mod flags {
    use super::*;

    #[test]
    fn bad_flags_are_rejected_with_a_message() {
        let out = scratch("bad-flags");
        let out = out.to_str().unwrap();
        check_rejected(
            &["reproduce", "--quick", "--out", out, "--shard", "3/2"],
            "should be in [1, 2], but is 3",
        );
        check_rejected(
            &["reproduce", "--quick", "--out", out, "--shard", "0/2"],
            "should be in [1, 2], but is 0",
        );
        check_rejected(&["reproduce", "--shard", "1/0"], "at least 1, but is 0");
        check_rejected(&["reproduce", "--shard", "half"], "K/N");
        check_rejected(&["reproduce", "--quick", "--runs", "0"], "--runs");
        check_rejected(&["reproduce", "--quick", "--jobs", "0"], "--jobs");
        check_rejected(&["reproduce", "--runs=-3"], "--runs");
        check_rejected(
            &["reproduce", "--quick", "mc-50", "mc-500"],
            "unknown experiment `mc-500`; expected one of: mc-50, mc-150, acrobot",
        );
        check_rejected(
            &["reproduce", "--quick", "--learners", "cmac,lms"],
            "unknown learner `lms` in --learners; expected one of: cmac, acmac",
        );
        check_rejected(
            &["run", "--config", "/nonexistent/experiment.toml"],
            "cannot read /nonexistent/experiment.toml",
        );
        check_rejected(&["run"], "--config");
        // Nothing was written for the rejected command lines.
        assert_eq!(fs::read_dir(out).unwrap().count(), 0);
    }

    #[test]
    fn help_names_every_flag() {
        let output = xtask(&["reproduce", "--help"]);
        assert!(output.status.success());
        let help = String::from_utf8_lossy(&output.stdout);
        for flag in [
            "--quick",
            "--runs",
            "--jobs",
            "--seed",
            "--out",
            "--shard",
            "--fresh",
            "--learners",
            "--save-transitions",
        ] {
            assert!(help.contains(flag), "{flag} missing from:\n{help}");
        }
        let output = xtask(&["run", "--help"]);
        assert!(output.status.success());
        assert!(String::from_utf8_lossy(&output.stdout).contains("--config"));
    }
}
