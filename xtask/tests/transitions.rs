//! `cargo xtask transitions inspect|convert`, run as a process.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use fqi_transitions::{Status, TransitionSet};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("xtask-transitions")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn xtask(args: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("transitions")
        .args(args)
        .output()
        .unwrap()
}

fn sample() -> TransitionSet {
    let mut set = TransitionSet::new(2, 3).unwrap();
    set.set_plant("mountain-car", BTreeMap::from([("dt".to_owned(), 0.05)]))
        .unwrap();
    set.metadata_mut().insert("seed".to_owned(), "7".to_owned());
    set.push(&[-0.5, 0.0], 2, -1.0, &[-0.49, 0.01], Status::Continuing)
        .unwrap();
    set.push(&[-0.49, 0.01], 2, 0.0, &[0.5, 0.02], Status::Goal)
        .unwrap();
    set.push(&[0.1, 0.0], 0, -1000.0, &[-1.3, 0.1], Status::Failure)
        .unwrap();
    set.push(&[0.3, 0.1], 1, -1.0, &[0.31, 0.1], Status::Continuing)
        .unwrap();
    set.end_episode().unwrap();
    set
}

/// Runs a command that should fail on input and checks status 2 and the message on stderr.
#[track_caller]
fn check_input_error(args: &[&Path], message: &str) {
    let out = xtask(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(
        stderr.contains(message),
        "stderr `{stderr}` should contain `{message}`"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.stdout.is_empty());
}

#[test]
fn inspect_prints_plant_dimensions_counts_and_rewards() {
    let dir = scratch("inspect");
    let path = dir.join("set.fqt");
    sample().save(&path).unwrap();
    for path in [path.clone(), {
        let csv = dir.join("set.csv");
        sample().save_csv(&csv).unwrap();
        csv
    }] {
        let out = xtask(&[Path::new("inspect"), &path]);
        assert_eq!(out.status.code(), Some(0));
        let text = String::from_utf8(out.stdout).unwrap();
        for line in [
            "plant: mountain-car",
            "  dt = 0.05",
            "state dimension: 2",
            "actions: 3",
            "transitions: 4 (continuing 2, goal 1, failure 1)",
            "episodes: 3 (goal 1, failure 1, truncated 1, open 0)",
            "reward range: [-1000, 0]",
            "  seed = 7",
        ] {
            assert!(
                text.lines().any(|l| l == line),
                "`{line}` missing from:\n{text}"
            );
        }
    }
}

#[test]
fn damaged_files_exit_with_status_2_and_the_loader_message() {
    let dir = scratch("damaged");
    let good = sample().to_bytes().unwrap();
    let mut flipped = good.clone();
    flipped[40] ^= 0x10;
    let truncated = &good[..good.len() - 1];
    let mut future = good.clone();
    future[8] = 9;
    for (name, bytes) in [
        ("flipped", &flipped[..]),
        ("truncated", truncated),
        ("future", &future),
    ] {
        let path = dir.join(format!("{name}.fqt"));
        fs::write(&path, bytes).unwrap();
        let message = TransitionSet::from_bytes(bytes).unwrap_err().to_string();
        check_input_error(&[Path::new("inspect"), &path], &message);
        let out = dir.join(format!("{name}.csv"));
        check_input_error(&[Path::new("convert"), &path, &out], &message);
        assert!(!out.exists(), "nothing is written from a damaged file");
    }
    check_input_error(
        &[Path::new("inspect"), &dir.join("future.fqt")],
        "unsupported format version 9: this build reads version 1",
    );
}

#[test]
fn bad_csv_and_bad_names_exit_with_status_2() {
    let dir = scratch("bad-csv");
    let csv = dir.join("nan.csv");
    fs::write(
        &csv,
        "episode,step,s0,action,reward,ns0,status\n0,0,0.5,0,-1,NaN,continuing\n",
    )
    .unwrap();
    check_input_error(
        &[Path::new("convert"), &csv, &dir.join("out.fqt")],
        "csv error at line 2, column ns0: every value should be finite",
    );
    check_input_error(
        &[Path::new("inspect"), &dir.join("set.txt")],
        "the extension should be .fqt (binary) or .csv (text)",
    );
    check_input_error(
        &[Path::new("inspect"), &dir.join("missing.fqt")],
        "missing.fqt",
    );
}

#[test]
fn convert_round_trip_is_byte_identical() {
    let dir = scratch("round-trip");
    let (fqt, csv, back) = (dir.join("a.fqt"), dir.join("a.csv"), dir.join("b.fqt"));
    sample().save(&fqt).unwrap();
    for (from, to) in [(&fqt, &csv), (&csv, &back)] {
        let out = xtask(&[Path::new("convert"), from, to]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_eq!(fs::read(&back).unwrap(), fs::read(&fqt).unwrap());
    assert_eq!(TransitionSet::load_csv(&csv).unwrap(), sample());
}
