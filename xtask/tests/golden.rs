//! Every result stays what it is: the result files of `reproduce --quick` and of
//! `reproduce mc-50 --runs 4` are compared, file by file, with hashes stored in
//! `tests/data/golden.txt`.
//!
//! A file is hashed with the value of `wall_seconds` blanked (a measurement, not a result), so the
//! hash covers every other byte: every float of every record, the configuration and its hash.
//! After a deliberate change of the run-file format, `FQI_UPDATE_GOLDEN=1` rewrites the stored
//! hashes; the commit that does so must say why no number changed.

use crate::reproduce::scratch;
use crate::xtask;
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

/// The stored hashes, one line per file: `<profile> <path under results/> <hash>`.
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/golden.txt");

/// 64-bit FNV-1a: enough to tell two files apart, with no dependency.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The file's bytes with the value on every `"wall_seconds":` line replaced by `0`.
fn without_wall_seconds(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        match line.find("\"wall_seconds\":") {
            Some(at) => {
                let key_end = at + "\"wall_seconds\":".len();
                let comma = if line.trim_end().ends_with(',') {
                    ","
                } else {
                    ""
                };
                let newline = if line.ends_with('\n') { "\n" } else { "" };
                out.push_str(&line[..key_end]);
                out.push_str(" 0");
                out.push_str(comma);
                out.push_str(newline);
            }
            None => out.push_str(line),
        }
    }
    out
}

/// Every file under `dir`, by its path relative to `root` (with `/` separators).
fn collect(root: &Path, dir: &Path, into: &mut BTreeMap<String, u64>, profile: &str) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            collect(root, &path, into, profile);
        } else {
            let rel = path.strip_prefix(root).unwrap();
            let rel: Vec<_> = rel
                .iter()
                .map(|c| c.to_string_lossy().into_owned())
                .collect();
            let text = fs::read_to_string(&path).unwrap();
            let hash = fnv1a(without_wall_seconds(&text).as_bytes());
            into.insert(format!("{profile} {}", rel.join("/")), hash);
        }
    }
}

/// Runs `reproduce` with `args` into a fresh directory and hashes its result files.
fn hashes(profile: &str, args: &[&str], into: &mut BTreeMap<String, u64>) {
    let out = scratch(&format!("golden-{profile}"));
    let out_str = out.to_str().unwrap();
    let mut full = vec!["reproduce"];
    full.extend_from_slice(args);
    full.extend_from_slice(&["--jobs", "2", "--out", out_str]);
    let output = xtask(&full);
    assert!(
        output.status.success(),
        "{full:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    collect(&out.join("results"), &out.join("results"), into, profile);
}

#[test]
fn golden_result_files_are_unchanged() {
    let mut actual = BTreeMap::new();
    hashes("quick", &["--quick"], &mut actual);
    hashes("mc-50-runs-4", &["mc-50", "--runs", "4"], &mut actual);
    assert!(actual.len() > 20, "too few result files: {}", actual.len());

    let rendered: String = actual
        .iter()
        .map(|(file, hash)| format!("{file} {hash:016x}\n"))
        .collect();
    if std::env::var_os("FQI_UPDATE_GOLDEN").is_some() {
        fs::write(GOLDEN, &rendered).unwrap();
        return;
    }
    let stored = fs::read_to_string(GOLDEN).expect("tests/data/golden.txt exists");
    let expected: BTreeMap<&str, &str> =
        stored.lines().filter_map(|l| l.rsplit_once(' ')).collect();
    let actual_rendered: BTreeMap<String, String> = actual
        .iter()
        .map(|(f, h)| (f.clone(), format!("{h:016x}")))
        .collect();
    let mut differences = Vec::new();
    for (file, hash) in &expected {
        match actual_rendered.get(*file) {
            None => differences.push(format!("missing: {file}")),
            Some(h) if h != hash => differences.push(format!("changed: {file}")),
            Some(_) => {}
        }
    }
    for file in actual_rendered.keys() {
        if !expected.contains_key(file.as_str()) {
            differences.push(format!("new: {file}"));
        }
    }
    assert!(
        differences.is_empty(),
        "{} result files differ from tests/data/golden.txt:\n{}",
        differences.len(),
        differences.join("\n")
    );
}

#[test]
fn wall_seconds_is_blanked_and_nothing_else() {
    let text = "{\n  \"run\": 1,\n  \"wall_seconds\": 1.25,\n  \"x\": 2\n}\n";
    assert_eq!(
        without_wall_seconds(text),
        "{\n  \"run\": 1,\n  \"wall_seconds\": 0,\n  \"x\": 2\n}\n"
    );
    assert_eq!(
        without_wall_seconds("  \"wall_seconds\": 3e-2\n"),
        "  \"wall_seconds\": 0\n"
    );
    assert_ne!(fnv1a(b"a"), fnv1a(b"b"));
}
