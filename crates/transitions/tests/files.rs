//! Saving and loading files: atomic writes, I/O errors with their paths.

use std::fs;
use std::path::{Path, PathBuf};

use fqi_transitions::{Error, TransitionSet};

use crate::{assert_identical, error_of, small_set};

/// A fresh, empty directory under cargo's scratch space for integration tests.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fqi-transitions")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn save_then_load_and_overwrite() {
    let dir = scratch("overwrite");
    let path = dir.join("set.fqt");
    let set = small_set();
    set.save(&path).unwrap();
    assert_identical(&TransitionSet::load(&path).unwrap(), &set);
    let mut bigger = set.clone();
    bigger
        .push(
            &[1.0, 2.0],
            0,
            -1.0,
            &[1.0, 2.0],
            fqi_transitions::Status::Continuing,
        )
        .unwrap();
    bigger.save(&path).unwrap();
    assert_identical(&TransitionSet::load(&path).unwrap(), &bigger);
    set.save_csv(dir.join("set.csv")).unwrap();
    assert_identical(&TransitionSet::load_csv(dir.join("set.csv")).unwrap(), &set);
    assert_eq!(
        entries(&dir),
        ["set.csv", "set.csv.meta", "set.fqt"],
        "no temporary file is left"
    );
}

#[test]
fn a_path_through_a_regular_file_fails_cleanly() {
    let dir = scratch("through-file");
    let blocker = dir.join("blocker");
    fs::write(&blocker, b"keep me").unwrap();
    let path = blocker.join("set.fqt");
    let e = error_of(small_set().save(&path));
    match &e {
        Error::Io { path: p, .. } => assert!(p.starts_with(&blocker), "{e}"),
        other => panic!("expected an i/o error, got {other}"),
    }
    assert!(e.to_string().contains("blocker"), "{e}");
    assert_eq!(fs::read(&blocker).unwrap(), b"keep me");
    assert_eq!(entries(&dir), ["blocker"]);
}

#[test]
fn a_failed_rename_keeps_the_target_and_removes_the_temporary_file() {
    let dir = scratch("failed-rename");
    // A non-empty directory cannot be replaced by a file: the temporary file is written and
    // synced, then the rename fails.
    let target = dir.join("set.fqt");
    fs::create_dir(&target).unwrap();
    fs::write(target.join("inside"), b"old contents").unwrap();
    let e = error_of(small_set().save(&target));
    assert!(
        matches!(&e, Error::Io { path, .. } if *path == target),
        "{e}"
    );
    assert_eq!(fs::read(target.join("inside")).unwrap(), b"old contents");
    assert_eq!(entries(&dir), ["set.fqt"], "the temporary file is removed");
}

#[test]
fn a_failed_save_leaves_an_existing_file_intact() {
    let dir = scratch("existing");
    let path = dir.join("set.fqt");
    small_set().save(&path).unwrap();
    let before = fs::read(&path).unwrap();
    // Saving to a sibling path through the existing file fails and must not touch it.
    let e = error_of(small_set().save(path.join("nested.fqt")));
    assert!(matches!(e, Error::Io { .. }), "{e}");
    assert_eq!(fs::read(&path).unwrap(), before);
    assert_eq!(entries(&dir), ["set.fqt"]);
}

#[test]
fn missing_files_name_their_path() {
    let dir = scratch("missing");
    let e = error_of(TransitionSet::load(dir.join("nope.fqt")));
    assert!(
        matches!(&e, Error::Io { path, .. } if path.ends_with("nope.fqt")),
        "{e}"
    );
    assert!(e.to_string().starts_with("i/o error on "), "{e}");
    let e = error_of(TransitionSet::load_csv(dir.join("nope.csv")));
    assert!(e.to_string().contains("nope.csv"), "{e}");
}
