//! `cargo xtask reproduce` and `cargo xtask run`, run as processes.

use crate::xtask;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use serde_json::Value;

pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("xtask-reproduce")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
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
            "--ablations",
            "--all",
            "ernst-car",
        ] {
            assert!(help.contains(flag), "{flag} missing from:\n{help}");
        }
        let output = xtask(&["run", "--help"]);
        assert!(output.status.success());
        assert!(String::from_utf8_lossy(&output.stdout).contains("--config"));
    }
}

/// `reproduce ernst-car` end to end on the quick profile: the three experiments run (an A-CMAC,
/// and totally randomized trees on the smallest, to keep the test short), each run scores J on
/// the grid, and the report judges E1–E4 beside the paper's claims (which it does not run) and
/// draws the score figures.
#[test]
fn ernst_car_runs_scores_and_reports_its_claims() {
    let out = scratch("ernst-car");
    let trees = &[
        "ernst-car-100",
        "--runs",
        "1",
        "--learners",
        "totally-randomized-trees",
    ];
    reproduce_quick(&out, trees);
    let output = reproduce_quick(&out, &["ernst-car", "--runs", "1", "--learners", "acmac"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("3 runs computed"), "{stderr}");
    // The report reads both calls' runs: E1 (Extra-Trees) is not run, E3 (totally randomized
    // trees at every size) neither, E4 is reported.
    let stdout = String::from_utf8_lossy(&output.stdout);
    for verdict in ["E1 not run", "E2 not run", "E3 not run", "E4 reported"] {
        assert!(stdout.contains(verdict), "{verdict}: {stdout}");
    }
    let runs = [
        ("ernst-car-100", "totally-randomized-trees"),
        ("ernst-car-100", "acmac"),
        ("ernst-car-300", "acmac"),
        ("ernst-car-1000", "acmac"),
    ];
    for (id, learner) in runs {
        let path = out.join(format!("results/{id}/{learner}/run-0.json"));
        let run: Value = serde_json::from_slice(&fs::read(&path).unwrap()).unwrap();
        let last = run["evaluations"]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .clone();
        let score = last["mean_discounted_return"].as_f64().unwrap();
        assert!((-1.0..=1.0).contains(&score), "{path:?}: {score}");
        assert!(run["rounds"][0]["goal_transitions"].is_u64(), "{path:?}");
        assert!(out.join(id).join("score.svg").is_file(), "{id}");
    }
    assert!(out.join("ernst-car/score-by-episodes.svg").is_file());
    let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
    for text in [
        "## Ernst et al.'s car on the hill",
        "### Ernst et al.'s Table 3 beside ours",
        "| Totally Randomized Trees | ",
        "| E4 | **reported** |",
        "| C1 | mc-50 | not run |",
    ] {
        assert!(report.contains(text), "{text} missing from the report");
    }
    // `--all` names the paper's five and the three of ernst-car.
    check_rejected(&["reproduce", "--all", "--runs", "0"], "--runs");
}

/// The experiments of model.md §6, their learners, and the quick profile's 2 runs.
const EXPECTED: [(&str, &[&str]); 5] = [
    ("mc-50", &["cmac", "acmac", "aecmac", "aecmac-exact"]),
    ("mc-150", &["cmac", "acmac", "aecmac", "aecmac-exact"]),
    ("acrobot", &["cmac", "acmac", "aecmac", "aecmac-exact"]),
    ("acrobot-large", &["cmac", "acmac"]),
    ("acrobot-reset", &["cmac-reset", "acmac"]),
];
const QUICK_RUNS: u32 = 2;

/// `reproduce --quick --out OUT` plus `extra`; panics with its output if it fails.
pub(crate) fn reproduce_quick(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["reproduce", "--quick", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let output = xtask(&args);
    assert!(
        output.status.success(),
        "{args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// The result of one uninterrupted `reproduce --quick --jobs 2`, computed once for all tests.
pub(crate) fn baseline() -> &'static Path {
    static BASELINE: OnceLock<PathBuf> = OnceLock::new();
    BASELINE.get_or_init(|| {
        let out = scratch("baseline");
        reproduce_quick(&out, &["--jobs", "2"]);
        out
    })
}

/// Every `run-<k>.json` under `OUT/results`, by path relative to it, as bytes.
fn result_files(out: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(dir: &Path, root: &Path, files: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, root, files);
            } else {
                let name = path.file_name().unwrap().to_string_lossy();
                if name.starts_with("run-") && name.ends_with(".json") {
                    let key = path
                        .strip_prefix(root)
                        .unwrap()
                        .to_string_lossy()
                        .into_owned();
                    files.insert(key, fs::read(&path).unwrap());
                }
            }
        }
    }
    let mut files = BTreeMap::new();
    let root = out.join("results");
    walk(&root, &root, &mut files);
    files
}

/// A result file's text with the value of `wall_seconds` blanked (model.md §9 "identical").
pub(crate) fn without_wall_seconds(bytes: &[u8]) -> String {
    let text = std::str::from_utf8(bytes).unwrap();
    let mut seen = 0;
    let lines: Vec<&str> = text
        .lines()
        .map(|line| {
            if line.trim_start().starts_with("\"wall_seconds\":") {
                seen += 1;
                "  \"wall_seconds\": _"
            } else {
                line
            }
        })
        .collect();
    assert_eq!(seen, 1, "one wall_seconds line expected in:\n{text}");
    lines.join("\n")
}

/// `OUT/results/mc-50/theorem1.json`, if present.
fn theorem1_file(out: &Path) -> Option<Vec<u8>> {
    fs::read(out.join("results/mc-50/theorem1.json")).ok()
}

/// The two output directories hold the same result files, identical but for `wall_seconds`, and
/// the same `theorem1.json` (which has no wall time), byte for byte.
#[track_caller]
fn assert_identical(a: &Path, b: &Path) {
    assert!(
        theorem1_file(a) == theorem1_file(b),
        "the theorem1.json of {} and {} differ",
        a.display(),
        b.display()
    );
    let (fa, fb) = (result_files(a), result_files(b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "{} and {} hold different files",
        a.display(),
        b.display()
    );
    for (name, bytes) in &fa {
        assert_eq!(
            without_wall_seconds(bytes),
            without_wall_seconds(&fb[name]),
            "{name} differs"
        );
    }
}

/// Copies a directory tree.
pub(crate) fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// The progress lines of finished runs (`[i/n] NAME done in S s`), as NAMEs.
pub(crate) fn computed_runs(output: &Output) -> Vec<String> {
    String::from_utf8_lossy(&output.stderr)
        .lines()
        .filter_map(|line| {
            let rest = line.strip_prefix('[')?.split_once("] ")?.1;
            Some(rest.split_once(" done in ")?.0.to_owned())
        })
        .collect()
}

/// A start tag: its name and attributes.
pub(crate) type StartTag = (String, Vec<(String, String)>);

/// The tags of an XML document, checked for well-formedness: one root element, every tag closed
/// in order, attribute values quoted, no `<` or stray `&` in text. Returns the start tags (name
/// and attributes) in document order.
pub(crate) fn xml_start_tags(text: &str) -> Result<Vec<StartTag>, String> {
    let (mut stack, mut tags, mut roots) = (Vec::<String>::new(), Vec::new(), 0);
    let mut rest = text.trim();
    while !rest.is_empty() {
        let Some(open) = rest.find('<') else {
            return Err("text after the root element".into());
        };
        let between = &rest[..open];
        if !between.trim().is_empty() && stack.is_empty() {
            return Err(format!("text outside the root element: {between:?}"));
        }
        for (i, _) in between.match_indices('&') {
            let entity = between[i..].split(';').next().unwrap_or("");
            if !["&amp", "&lt", "&gt", "&quot", "&apos"].contains(&entity)
                && !entity.starts_with("&#")
            {
                return Err(format!("unknown entity {entity:?}"));
            }
        }
        let close = rest[open..].find('>').ok_or("unterminated tag")? + open;
        let tag = &rest[open + 1..close];
        rest = &rest[close + 1..];
        if tag.starts_with('?') || tag.starts_with("!--") {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            match stack.pop() {
                Some(open) if open == name.trim() => continue,
                other => return Err(format!("</{name}> closes {other:?}")),
            }
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let (name, mut attrs_text) = tag.split_once(char::is_whitespace).unwrap_or((tag, ""));
        let mut attrs = Vec::new();
        while let Some(eq) = attrs_text.find('=') {
            let key = attrs_text[..eq].trim().to_owned();
            let value = attrs_text[eq + 1..].trim_start();
            let value = value
                .strip_prefix('"')
                .ok_or(format!("unquoted attribute {key}"))?;
            let end = value
                .find('"')
                .ok_or(format!("unterminated attribute {key}"))?;
            attrs.push((key, value[..end].to_owned()));
            attrs_text = &value[end + 1..];
        }
        if !attrs_text.trim().is_empty() {
            return Err(format!("malformed attributes in <{tag}>"));
        }
        if stack.is_empty() {
            roots += 1;
        }
        if !self_closing {
            stack.push(name.to_owned());
        }
        tags.push((name.to_owned(), attrs));
    }
    match (roots, stack.is_empty()) {
        (1, true) => Ok(tags),
        (1, false) => Err(format!("unclosed {stack:?}")),
        (n, _) => Err(format!("{n} root elements")),
    }
}

mod end_to_end {
    use super::*;

    /// Every figure of `experiment` is well-formed SVG with one series (one stroke colour of
    /// lines, besides black axes) per learner.
    #[track_caller]
    fn check_figures(out: &Path, experiment: &str, n_learners: usize) {
        let mut figures: Vec<PathBuf> = fs::read_dir(out.join(experiment))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "svg"))
            .collect();
        figures.sort();
        assert_eq!(figures.len(), 5, "{experiment}: {figures:?}");
        for path in figures {
            let text = fs::read_to_string(&path).unwrap();
            let tags = xml_start_tags(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(tags[0].0, "svg", "{}", path.display());
            let colours: std::collections::BTreeSet<&str> = tags
                .iter()
                .filter(|t| t.0 == "polyline")
                .filter_map(|t| t.1.iter().find(|a| a.0 == "stroke").map(|a| a.1.as_str()))
                .filter(|c| *c != "#000000")
                .collect();
            assert_eq!(colours.len(), n_learners, "{}: {colours:?}", path.display());
        }
    }

    #[test]
    fn the_xml_check_rejects_malformed_documents() {
        assert!(xml_start_tags("<svg a=\"1\"><g><text>x &amp; y</text></g><p/></svg>").is_ok());
        for bad in [
            "<svg><g></svg>",
            "<svg></svg><svg></svg>",
            "<svg a=1></svg>",
            "<svg>a &b; c</svg>",
            "<svg><text>x</txt></svg>",
            "<svg>",
            "text<svg/>",
        ] {
            assert!(xml_start_tags(bad).is_err(), "{bad}");
        }
    }

    fn field<'a>(v: &'a Value, name: &str, path: &str) -> &'a Value {
        v.get(name)
            .unwrap_or_else(|| panic!("{path}: no field `{name}`"))
    }

    #[track_caller]
    fn check_result(path: &str, v: &Value, experiment: &str, learner: &str, run: u32) {
        assert_eq!(field(v, "experiment", path), experiment, "{path}");
        assert_eq!(field(v, "learner", path), learner, "{path}");
        assert_eq!(field(v, "run", path), run, "{path}");
        // The 64-bit seed as a decimal string, exact in every JSON reader.
        let seed = field(v, "seed", path).as_str().unwrap_or_default();
        assert!(seed.parse::<u64>().is_ok(), "{path}: seed {seed:?}");
        let hash = field(v, "config_hash", path).as_str().unwrap();
        assert!(
            hash.len() == 16 && hash.bytes().all(|b| b.is_ascii_hexdigit()),
            "{path}"
        );
        let config = field(v, "config", path);
        let fqi = field(config, "fqi", path);
        let rounds = fqi["rounds"].as_u64().unwrap();
        let per_round = fqi["iterations_per_round"].as_u64().unwrap();
        let episodes = fqi["episodes_per_round"].as_u64().unwrap();
        let eval_every = fqi["eval_every"].as_u64().unwrap();
        // Iterations 1..=N with N = rounds × iterations per round; a null residual is allowed
        // (non-finite), anything else is a number.
        let n_total = rounds * per_round;
        let iterations = field(v, "iterations", path).as_array().unwrap();
        let ns: Vec<u64> = iterations
            .iter()
            .map(|i| i["n"].as_u64().unwrap())
            .collect();
        assert_eq!(ns, (1..=n_total).collect::<Vec<_>>(), "{path}");
        for i in iterations {
            let r = &i["bellman_residual"];
            assert!(r.is_null() || r.as_f64().unwrap() >= 0.0, "{path}: {r}");
        }
        // Evaluations every eval_every iterations and after the last.
        let evaluations = field(v, "evaluations", path).as_array().unwrap();
        let mut expected: Vec<u64> = (1..=n_total).filter(|n| n % eval_every == 0).collect();
        if expected.last() != Some(&n_total) {
            expected.push(n_total);
        }
        let ns: Vec<u64> = evaluations
            .iter()
            .map(|e| e["n"].as_u64().unwrap())
            .collect();
        assert_eq!(ns, expected, "{path}");
        for e in evaluations {
            let rate = e["success_rate"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&rate), "{path}: {e}");
            assert!(e.get("mean_steps_success").is_some(), "{path}: {e}");
            assert!(e.get("mean_steps_capped").is_some(), "{path}: {e}");
        }
        // Cumulative episodes per round.
        let rs = field(v, "rounds", path).as_array().unwrap();
        let eps: Vec<u64> = rs.iter().map(|r| r["episodes"].as_u64().unwrap()).collect();
        assert_eq!(
            eps,
            (1..=rounds).map(|r| r * episodes).collect::<Vec<_>>(),
            "{path}"
        );
        let ts: Vec<u64> = rs
            .iter()
            .map(|r| r["transitions"].as_u64().unwrap())
            .collect();
        assert!(ts.windows(2).all(|w| w[0] <= w[1]), "{path}: {ts:?}");
        let diverged = field(v, "diverged_at", path);
        assert!(diverged.is_null() || diverged.is_u64(), "{path}");
        assert!(
            field(v, "wall_seconds", path).as_f64().unwrap() >= 0.0,
            "{path}"
        );
    }

    #[test]
    fn quick_reproduction_writes_every_result() {
        let out = baseline();
        let files = result_files(out);
        let mut expected = Vec::new();
        for (experiment, learners) in EXPECTED {
            for learner in learners {
                for run in 0..QUICK_RUNS {
                    let name = format!("{experiment}/{learner}/run-{run}.json");
                    let bytes = files.get(&name).unwrap_or_else(|| panic!("{name} missing"));
                    let v: Value = serde_json::from_slice(bytes).unwrap();
                    check_result(&name, &v, experiment, learner, run);
                    expected.push(name);
                }
            }
        }
        expected.sort();
        assert_eq!(files.keys().cloned().collect::<Vec<_>>(), expected);
        // The report was written at the end, over every experiment and claim.
        let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
        for claim in ["C1", "C2", "C3", "C4", "C5", "C6", "X1", "T1"] {
            assert!(report.contains(claim), "REPORT.md has no row for {claim}");
        }
        for (experiment, learners) in EXPECTED {
            assert!(
                out.join(experiment).join("summary.csv").is_file(),
                "{experiment}"
            );
            check_figures(out, experiment, learners.len());
        }
        // T1 was measured on the transitions of mc-50's A-CMAC run 0, with fqi's test numbers.
        let t1: Value = serde_json::from_slice(&theorem1_file(out).unwrap()).unwrap();
        let run0: Value = serde_json::from_slice(&files["mc-50/acmac/run-0.json"]).unwrap();
        assert_eq!(t1["experiment"], "mc-50");
        assert_eq!(t1["run"], 0);
        assert_eq!(t1["config_hash"], run0["config_hash"]);
        assert_eq!(t1["seed"], run0["config"]["seed"]["master"]);
        assert_eq!(
            (t1["n_iterations"].as_u64(), t1["amplitude"].as_f64()),
            (Some(2500), Some(1000.0))
        );
        for series in ["distance", "residuals_from_zero", "residuals_from_random"] {
            assert_eq!(t1[series].as_array().unwrap().len(), 2500, "{series}");
        }
        let n = |k: &str| t1[k].as_u64().unwrap();
        assert_eq!(n("n_touched") + n("n_untouched_features"), n("n_features"));
        assert!(n("n_touched") > 0);
        let t1_row = report.lines().find(|l| l.starts_with("| T1 ")).unwrap();
        assert!(!t1_row.contains("not run"), "{t1_row}");
        // acrobot-reset's A-CMAC runs are acrobot's: one computation, written twice.
        for run in 0..QUICK_RUNS {
            let a = &files[&format!("acrobot/acmac/run-{run}.json")];
            let b = &files[&format!("acrobot-reset/acmac/run-{run}.json")];
            let a = String::from_utf8_lossy(a).replacen(
                "\"experiment\": \"acrobot\",",
                "\"experiment\": \"acrobot-reset\",",
                1,
            );
            assert_eq!(a, String::from_utf8_lossy(b));
        }
    }

    #[test]
    fn a_rerun_recomputes_only_missing_or_damaged_runs() {
        let out = scratch("resume");
        copy_tree(&baseline().join("results"), &out.join("results"));
        let before = result_files(&out);
        fs::remove_file(out.join("results/mc-150/acmac/run-1.json")).unwrap();
        let damaged = out.join("results/acrobot/cmac/run-0.json");
        let bytes = fs::read(&damaged).unwrap();
        fs::write(&damaged, &bytes[..bytes.len() / 2]).unwrap();
        fs::remove_file(out.join("results/acrobot-reset/acmac/run-0.json")).unwrap();
        fs::remove_file(out.join("results/mc-50/theorem1.json")).unwrap();
        let output = reproduce_quick(&out, &["--jobs", "2"]);
        let mut computed = computed_runs(&output);
        computed.sort();
        assert_eq!(computed, ["acrobot cmac run 0", "mc-150 acmac run 1"]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains("(1 copied from an experiment that shares them)"),
            "{stderr}"
        );
        // The missing T1 measurement is made again, from mc-50 acmac run 0 computed once more.
        assert!(
            stderr.contains("computing mc-50 acmac run 0 again for the Theorem 1 check"),
            "{stderr}"
        );
        let after = result_files(&out);
        assert_identical(baseline(), &out);
        // Runs not recomputed are untouched to the byte, wall_seconds included.
        for (name, bytes) in &before {
            if !name.starts_with("mc-150/acmac/run-1") && !name.starts_with("acrobot/cmac/run-0") {
                assert_eq!(bytes, &after[name], "{name} was rewritten");
            }
        }
        // Nothing to do the second time.
        let output = reproduce_quick(&out, &[]);
        assert!(computed_runs(&output).is_empty());
        assert!(!String::from_utf8_lossy(&output.stderr).contains("Theorem 1"));
        // --fresh recomputes everything.
        let output = reproduce_quick(&out, &["--fresh", "mc-50", "--learners", "cmac"]);
        let mut computed = computed_runs(&output);
        computed.sort();
        assert_eq!(computed, ["mc-50 cmac run 0", "mc-50 cmac run 1"]);
        assert_identical(baseline(), &out);
    }

    #[test]
    fn two_shards_together_are_the_unsharded_run() {
        let out = scratch("shards");
        let first = reproduce_quick(&out, &["--shard", "1/2"]);
        let n_first = result_files(&out).len();
        let second = reproduce_quick(&out, &["--shard", "2/2"]);
        let (a, b) = (computed_runs(&first), computed_runs(&second));
        // 30 distinct runs (2 shared by acrobot and acrobot-reset), split 15 + 15.
        assert_eq!((a.len(), b.len()), (15, 15));
        assert!(a.iter().all(|r| !b.contains(r)));
        assert!(n_first < result_files(baseline()).len());
        assert_identical(baseline(), &out);
    }

    #[test]
    fn one_thread_and_two_threads_give_identical_results() {
        let out = scratch("jobs-1");
        reproduce_quick(&out, &["--jobs", "1"]);
        assert_identical(baseline(), &out);
    }

    #[test]
    fn killed_reproductions_resume_to_identical_results() {
        let out = scratch("killed");
        let args = [
            "reproduce",
            "--quick",
            "--jobs",
            "2",
            "--out",
            out.to_str().unwrap(),
        ];
        for kill_after in [1, 3, 10] {
            let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
                .args(args)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap();
            let deadline = Instant::now() + Duration::from_secs(120);
            while result_files(&out).len() < kill_after {
                assert!(
                    child.try_wait().unwrap().is_none(),
                    "the reproduction ended before {kill_after} result files appeared"
                );
                assert!(
                    Instant::now() < deadline,
                    "no {kill_after} result files in 120 s"
                );
                std::thread::sleep(Duration::from_millis(2));
            }
            child.kill().unwrap();
            // It was killed by SIGKILL, not ended on its own: the kill interrupted it.
            let status = child.wait().unwrap();
            assert_eq!(
                std::os::unix::process::ExitStatusExt::signal(&status),
                Some(9),
                "{status}"
            );
            // Every result file present is whole.
            for (name, bytes) in result_files(&out) {
                serde_json::from_slice::<Value>(&bytes)
                    .unwrap_or_else(|e| panic!("{name} is not whole after a kill: {e}"));
            }
        }
        let output = xtask(&args);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        assert_identical(baseline(), &out);
    }
}

mod transitions {
    use super::*;

    #[test]
    fn saved_transitions_are_the_runs_and_complete_a_run() {
        let out = scratch("save-transitions");
        let args = ["mc-50", "--learners", "acmac", "--save-transitions"];
        reproduce_quick(&out, &args);
        let dir = out.join("results/mc-50/acmac");
        for run in 0..QUICK_RUNS {
            let result: Value =
                serde_json::from_slice(&fs::read(dir.join(format!("run-{run}.json"))).unwrap())
                    .unwrap();
            let set =
                fqi_transitions::TransitionSet::load(dir.join(format!("run-{run}.fqt"))).unwrap();
            let rounds = result["rounds"].as_array().unwrap();
            let last = rounds.last().unwrap();
            assert_eq!(set.len() as u64, last["transitions"].as_u64().unwrap());
            assert_eq!(set.plant(), "mountain-car");
            let meta = set.metadata();
            assert_eq!(meta["config_hash"], result["config_hash"].as_str().unwrap());
            assert_eq!(meta["run"], run.to_string());
        }
        // Without its transition file a run is not complete: only that run is computed again,
        // and it writes the same transitions.
        let fqt = dir.join("run-1.fqt");
        let bytes = fs::read(&fqt).unwrap();
        fs::remove_file(&fqt).unwrap();
        let output = reproduce_quick(&out, &args);
        assert_eq!(computed_runs(&output), ["mc-50 acmac run 1"]);
        assert_eq!(fs::read(&fqt).unwrap(), bytes);
        // Without the flag the transition files are not needed.
        fs::remove_file(&fqt).unwrap();
        let output = reproduce_quick(&out, &args[..3]);
        assert!(computed_runs(&output).is_empty());
    }
}

mod unwritable {
    use super::*;

    #[test]
    fn an_output_path_through_a_regular_file_fails_cleanly() {
        let dir = scratch("through-file");
        let file = dir.join("plain-file");
        fs::write(&file, b"untouched").unwrap();
        let out = file.join("out");
        let output = xtask(&["reproduce", "--quick", "--out", out.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains("cannot create the output directory"),
            "{stderr}"
        );
        assert!(stderr.contains("plain-file"), "{stderr}");
        assert_eq!(fs::read(&file).unwrap(), b"untouched");
    }

    #[test]
    fn an_unwritable_experiment_directory_keeps_earlier_results() {
        let out = scratch("blocked");
        copy_tree(&baseline().join("results"), &out.join("results"));
        // Work to do, and a directory that cannot be made: a regular file in its place.
        fs::remove_file(out.join("results/mc-50/cmac/run-1.json")).unwrap();
        fs::remove_dir_all(out.join("results/acrobot-large")).unwrap();
        fs::write(out.join("results/acrobot-large"), b"in the way").unwrap();
        let before = result_files(&out);
        let output = xtask(&["reproduce", "--quick", "--out", out.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains("acrobot-large"), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(result_files(&out), before);
        assert_eq!(
            fs::read(out.join("results/acrobot-large")).unwrap(),
            b"in the way"
        );
    }
}

mod user_config {
    use super::*;

    /// The quick `mc-50` preset as TOML, with one CMAC run, under the id `mine`.
    fn config_text() -> String {
        let mut e = fqi::ExperimentConfig::mc_50();
        e.id = "mine".to_owned();
        e.runs = 1;
        e.fqi.episodes_per_round = 5;
        e.fqi.iterations_per_round = 20;
        e.fqi.n_eval_episodes = 20;
        e.learners.truncate(1);
        e.to_toml().unwrap()
    }

    /// Writes `text` as a configuration in a fresh scratch directory named `name`, runs `xtask
    /// run --config` on it, asserts success, and returns the output directory.
    #[track_caller]
    fn run_config(name: &str, text: &str) -> PathBuf {
        let dir = scratch(name);
        let config = dir.join("config.toml");
        fs::write(&config, text).unwrap();
        let out = dir.join("out");
        let output = xtask(&[
            "run",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        out
    }

    #[test]
    fn run_computes_a_users_experiment() {
        let out = run_config("run-config", &config_text());
        let files = result_files(&out);
        assert_eq!(files.keys().collect::<Vec<_>>(), ["mine/cmac/run-0.json"]);
        let v: Value = serde_json::from_slice(&files["mine/cmac/run-0.json"]).unwrap();
        assert_eq!(v["experiment"], "mine");
        assert_eq!(v["config"]["fqi"]["episodes_per_round"], 5);
    }

    /// R5: a configuration that makes the LMS CMAC overflow (α = 1, per-weight steps) runs to
    /// the end, records the divergence in its result and in the report, and exits 0.
    #[test]
    fn a_diverging_run_is_recorded_and_exits_zero() {
        let text = config_text().replacen("alpha = 0.01", "alpha = 1.0", 1);
        assert_ne!(
            text,
            config_text(),
            "the edit must change the learner's alpha"
        );
        let out = run_config("run-diverging", &text);
        let files = result_files(&out);
        let v: Value = serde_json::from_slice(&files["mine/cmac/run-0.json"]).unwrap();
        let diverged_at = v["diverged_at"].as_u64().expect("diverged_at is set");
        // Fitting stops at the divergence: the iterations end there, with a null residual.
        let iterations = v["iterations"].as_array().unwrap();
        let last_iteration = iterations.last().unwrap();
        assert_eq!(last_iteration["n"].as_u64(), Some(diverged_at));
        assert!(last_iteration["bellman_residual"].is_null());
        assert!(diverged_at < 20, "the CMAC must diverge within the run");
        // The evaluation points after it are all reported, as diverged.
        let last = v["evaluations"].as_array().unwrap().last().unwrap().clone();
        assert_eq!(last["n"], 20);
        assert_eq!(last["success_rate"], 0.0);
        let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
        let row = report
            .lines()
            .find(|line| line.starts_with("| `mine` | CMAC |"))
            .unwrap_or_else(|| panic!("no row for the run in\n{report}"));
        assert!(row.trim_end().ends_with("| 1 |"), "{row}");
    }

    #[test]
    fn bad_configurations_name_the_field() {
        let dir = scratch("bad-config");
        let cases = [
            ("colour = \"red\"\n", "unknown field `colour`"),
            ("", "missing field"),
        ];
        let good = config_text();
        let mut texts: Vec<(String, &str)> = cases
            .iter()
            .map(|(extra, expected)| {
                if extra.is_empty() {
                    (good.replace("runs = 1\n", ""), *expected)
                } else {
                    (format!("{extra}{good}"), *expected)
                }
            })
            .collect();
        texts.push((
            good.replace("discount = 0.98", "discount = 1.5"),
            "fqi.discount",
        ));
        texts.push((good.replace("n_grids = 10", "n_grids = 0"), "tiles.n_grids"));
        texts.push((
            good.replace("runs = 1", "runs = -2"),
            "runs should be at least 1",
        ));
        for (i, (text, expected)) in texts.iter().enumerate() {
            assert_ne!(text, &good, "case {i} did not change the configuration");
            let path = dir.join(format!("case-{i}.toml"));
            fs::write(&path, text).unwrap();
            let out = dir.join(format!("out-{i}"));
            check_rejected(
                &[
                    "run",
                    "--config",
                    path.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                ],
                expected,
            );
            let status = xtask(&["run", "--config", path.to_str().unwrap()]).status;
            assert_eq!(status.code(), Some(2), "case {i}");
            assert!(!out.exists(), "case {i} wrote {}", out.display());
        }
        check_rejected(
            &[
                "run",
                "--config",
                dir.join("case-0.toml").to_str().unwrap(),
                "--learners",
                "acmac",
            ],
            "unknown field `colour`",
        );
    }
}

/// A quick run never mixes with, or replaces, the results of another configuration.
mod profiles {
    use super::*;

    fn run_in(out: &Path, args: &[&str]) -> Output {
        let mut full: Vec<&str> = args.to_vec();
        full.extend_from_slice(&["--out", out.to_str().unwrap()]);
        xtask(&full)
    }

    #[track_caller]
    fn assert_ok(output: &Output) {
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }

    /// The issue a user met: `reproduce mc-50`, then `reproduce --quick mc-50` into the same
    /// directory replaced runs 0–1 and judged the claims on the mix. Now the quick run is refused
    /// (exit 2, nothing changed) unless `--fresh`; and if a mix exists all the same (a fresh
    /// quick run over fewer runs), the report refuses to merge it.
    #[test]
    fn a_quick_run_never_replaces_or_mixes_with_paper_scale_results() {
        let out = scratch("profiles-mix");
        let paper = ["reproduce", "mc-50", "--learners", "acmac", "--runs", "2"];
        assert_ok(&run_in(&out, &paper));
        let run0 = out.join("results/mc-50/acmac/run-0.json");
        let before = fs::read(&run0).unwrap();
        let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
        assert!(!report.contains("quick profile"), "{report}");

        let quick = ["reproduce", "--quick", "mc-50", "--learners", "acmac"];
        let refused = run_in(&out, &quick);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("2 complete results") && stderr.contains("another configuration"),
            "{stderr}"
        );
        assert!(stderr.contains("--fresh"), "{stderr}");
        assert_eq!(
            fs::read(&run0).unwrap(),
            before,
            "the paper-scale run was changed"
        );

        // A fresh quick run of one run leaves run 1 at paper scale: the report will not merge.
        let mut fresh: Vec<&str> = quick.to_vec();
        fresh.extend_from_slice(&["--fresh", "--runs", "1"]);
        let mixed = run_in(&out, &fresh);
        let stderr = String::from_utf8_lossy(&mixed.stderr);
        assert_eq!(mixed.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("run-1.json has another configuration than")
                && stderr.contains("never merges")
                && stderr.contains("fqi.episodes_per_round: 5 there, 50 here"),
            "{stderr}"
        );
        let report_again = xtask(&["report", "--out", out.to_str().unwrap()]);
        assert_eq!(report_again.status.code(), Some(2));
    }

    /// The quick profile says so in the report's first lines and in the terminal summary.
    #[test]
    fn the_quick_profile_is_stated_in_the_report_and_the_summary() {
        let out = scratch("profiles-quick");
        let output = reproduce_quick(&out, &["mc-50", "--learners", "acmac"]);
        let notice = "quick profile: a smoke run, the verdicts are not meaningful at this scale";
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            stdout.lines().next().unwrap_or("").contains(notice),
            "{stdout}"
        );
        let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
        let head: Vec<&str> = report.lines().take(3).collect();
        assert!(head.iter().any(|l| l.contains(notice)), "{head:?}");
        // `report` alone says it too.
        let again = xtask(&["report", "--out", out.to_str().unwrap()]);
        assert!(String::from_utf8_lossy(&again.stdout).contains(notice));
    }

    /// `report` without `--out` reads the workspace's `target/reproduce`, as `reproduce` writes
    /// it, from any current directory (it used to resolve against the current directory).
    #[test]
    fn report_defaults_to_the_workspace_output_from_any_directory() {
        let dir = scratch("report-cwd");
        let output = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .arg("report")
            .current_dir(&dir)
            .output()
            .unwrap();
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        let expected = workspace.join("target").join("reproduce");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        assert!(
            text.contains(&expected.display().to_string()),
            "{expected:?} not in: {text}"
        );
        assert!(!dir.join("target").exists());
    }

    /// A user's own experiment gets a report of its own: settings, curves, figures, no claims.
    #[test]
    fn a_users_experiment_gets_its_own_report() {
        let dir = scratch("own-report");
        let mut e = fqi::ExperimentConfig::mc_50();
        e.id = "mine".to_owned();
        e.runs = 2;
        e.fqi.episodes_per_round = 4;
        e.fqi.iterations_per_round = 10;
        e.fqi.eval_every = 5;
        e.fqi.n_eval_episodes = 10;
        e.learners.truncate(2);
        let config = dir.join("mine.toml");
        fs::write(&config, e.to_toml().unwrap()).unwrap();
        let out = dir.join("out");
        let output = xtask(&[
            "run",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(output.status.success());
        let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
        assert!(
            report.starts_with("# Experiment report: `mine`\n"),
            "{report}"
        );
        for absent in ["## Claims", "Reproduction report", "| C1 |", "Table I"] {
            assert!(!report.contains(absent), "`{absent}` in\n{report}");
        }
        for present in [
            "## Settings",
            "## Figures",
            "### Last evaluation",
            "| `mine` | CMAC | 2 |",
            "| `mine` | A-CMAC | 2 |",
            "mine/steps.svg",
        ] {
            assert!(report.contains(present), "`{present}` not in\n{report}");
        }
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(stdout.contains("not a paper preset"), "{stdout}");
    }

    /// The goal starts and the steps over the other starts, in the run files and the report.
    #[test]
    fn goal_starts_are_recorded_and_reported() {
        let out = baseline();
        let path = out.join("results/acrobot/acmac/run-0.json");
        let v: Value = serde_json::from_slice(&fs::read(&path).unwrap()).unwrap();
        let n_eval = v["config"]["fqi"]["n_eval_episodes"].as_u64().unwrap();
        for ev in v["evaluations"].as_array().unwrap() {
            let goal = ev["goal_starts"].as_u64().unwrap();
            // About a third of the acrobot's starts are goal states (model.md §1.4).
            assert!(goal > 0 && goal < n_eval, "{ev}");
            let rate = ev["success_rate"].as_f64().unwrap();
            let successes = (rate * n_eval as f64).round() as u64;
            let all = ev["mean_steps_success"].as_f64().unwrap();
            match ev["mean_steps_success_non_goal"].as_f64() {
                // Goal starts add successes in 0 steps: the mean over all successes is lower.
                Some(other) => {
                    let expected = all * successes as f64 / (successes - goal) as f64;
                    assert!((other - expected).abs() < 1e-9 * expected.max(1.0), "{ev}");
                }
                None => assert_eq!(successes, goal, "{ev}"),
            }
            let capped = ev["mean_steps_capped"].as_f64().unwrap();
            let other = ev["mean_steps_capped_non_goal"].as_f64().unwrap();
            let expected = capped * n_eval as f64 / (n_eval - goal) as f64;
            assert!((other - expected).abs() < 1e-9 * expected, "{ev}");
        }
        let mc = out.join("results/mc-50/cmac/run-0.json");
        let v: Value = serde_json::from_slice(&fs::read(&mc).unwrap()).unwrap();
        assert_eq!(v["evaluations"][0]["goal_starts"], 0);
        let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
        assert!(report.contains("## Test starts"), "{report}");
        assert!(report.contains("one draw per experiment"), "{report}");
        assert!(
            report
                .lines()
                .any(|l| l.starts_with("| `acrobot` | A-CMAC | 50 |")),
            "{report}"
        );
    }
}

/// `run --help` documents the offline key.
#[test]
fn run_help_documents_offline_mode() {
    let output = xtask(&["run", "--help"]);
    assert!(output.status.success());
    let help = String::from_utf8_lossy(&output.stdout);
    for part in [
        "transitions = \"FILE\"",
        ".csv",
        "configuration file's folder",
    ] {
        assert!(help.contains(part), "`{part}` not in\n{help}");
    }
}

/// Offline mode from the command line: the file's contents key the results, a CSV is accepted,
/// a relative path is the configuration's neighbour, and a bad file stops before any run.
mod offline {
    use super::*;

    /// Saves the transitions of a small mountain-car run with `episodes` random episodes.
    fn save_set(path: &Path, episodes: i64) -> fqi_transitions::TransitionSet {
        let mut e = fqi::ExperimentConfig::mc_50();
        e.runs = 1;
        e.fqi.episodes_per_round = episodes;
        e.fqi.iterations_per_round = 1;
        e.fqi.n_eval_episodes = 0;
        e.learners.truncate(1);
        let e = e.check().unwrap();
        let run = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
        let set = run.transitions.into_transition_set();
        if path.extension().is_some_and(|x| x == "csv") {
            set.save_csv(path).unwrap();
        } else {
            set.save(path).unwrap();
        }
        set
    }

    /// An offline configuration reading `file` (relative), one A-CMAC run.
    fn config_text(file: &str, plant: &str) -> String {
        let mut e = match plant {
            "acrobot" => fqi::ExperimentConfig::acrobot(),
            _ => fqi::ExperimentConfig::mc_50(),
        };
        e.id = "offline".to_owned();
        e.runs = 1;
        e.transitions = Some(file.into());
        e.fqi.rounds = 1;
        e.fqi.episodes_per_round = 0;
        e.fqi.iterations_per_round = 5;
        e.fqi.eval_every = 5;
        e.fqi.n_eval_episodes = 10;
        e.learners.retain(|l| l.name() == "acmac");
        e.to_toml().unwrap()
    }

    /// Runs `xtask run` from the scratch root (not the configuration's folder).
    fn run(config: &Path, out: &Path, extra: &[&str]) -> Output {
        let mut args = vec![
            "run",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(&args)
            .current_dir(Path::new(env!("CARGO_TARGET_TMPDIR")))
            .output()
            .unwrap()
    }

    fn result(out: &Path) -> Value {
        let path = out.join("results/offline/acmac/run-0.json");
        serde_json::from_slice(&fs::read(path).unwrap()).unwrap()
    }

    /// The issue a user met: replace `mine.fqt` with another set and run again, and the old
    /// results were reported complete. Now the hash covers the contents, the stale result is not
    /// taken for this one (and not silently replaced), and `--fresh` computes it on the new set.
    #[test]
    fn results_follow_the_transition_files_contents() {
        let dir = scratch("offline-contents");
        let first = save_set(&dir.join("mine.fqt"), 3);
        let config = dir.join("mine.toml");
        fs::write(&config, config_text("mine.fqt", "mountain-car")).unwrap();
        let out = dir.join("out");
        let output = run(&config, &out, &[]);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let v = result(&out);
        let bytes = fs::read(dir.join("mine.fqt")).unwrap();
        let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap());
        assert_eq!(v["transitions_crc32"], format!("{crc:08x}"));
        assert_eq!(v["rounds"][0]["transitions"], first.len() as u64);
        assert_eq!(v["config"]["transitions"], "mine.fqt");

        let second = save_set(&dir.join("mine.fqt"), 6);
        assert_ne!(first.len(), second.len());
        let again = run(&config, &out, &[]);
        let stderr = String::from_utf8_lossy(&again.stderr);
        assert_eq!(again.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("another configuration"), "{stderr}");
        let fresh = run(&config, &out, &["--fresh"]);
        assert!(
            fresh.status.success(),
            "{}",
            String::from_utf8_lossy(&fresh.stderr)
        );
        let w = result(&out);
        assert_eq!(w["rounds"][0]["transitions"], second.len() as u64);
        assert_ne!(w["config_hash"], v["config_hash"]);
        assert_ne!(w["transitions_crc32"], v["transitions_crc32"]);
        // Unchanged contents: the run is complete.
        let rerun = run(&config, &out, &[]);
        assert!(rerun.status.success());
        assert!(computed_runs(&rerun).is_empty());
    }

    /// A `.csv` file (what `transitions convert` writes) is accepted, with the checksum of its
    /// contents: the same as the `.fqt` file of the same set.
    #[test]
    fn a_csv_transition_file_is_accepted() {
        let dir = scratch("offline-csv");
        let set = save_set(&dir.join("mine.csv"), 3);
        let config = dir.join("mine.toml");
        fs::write(&config, config_text("mine.csv", "mountain-car")).unwrap();
        let out = dir.join("out");
        let output = run(&config, &out, &[]);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let v = result(&out);
        let bytes = set.to_bytes().unwrap();
        let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap());
        assert_eq!(v["transitions_crc32"], format!("{crc:08x}"));
        assert_eq!(v["rounds"][0]["transitions"], set.len() as u64);
    }

    /// A missing file, a damaged file or a file of another plant stops the command before the
    /// first run, with exit status 2 and the file's name, and writes nothing.
    #[test]
    fn a_bad_transition_file_is_refused_before_any_run() {
        let dir = scratch("offline-bad");
        save_set(&dir.join("mc.fqt"), 2);
        fs::write(dir.join("garbage.fqt"), b"not a transition file").unwrap();
        for (i, (file, plant, expected)) in [
            ("missing.fqt", "mountain-car", "missing.fqt"),
            ("garbage.fqt", "mountain-car", "bad magic"),
            (
                "mc.fqt",
                "acrobot",
                "the plant `mountain-car`, not `acrobot`",
            ),
        ]
        .into_iter()
        .enumerate()
        {
            let config = dir.join(format!("case-{i}.toml"));
            fs::write(&config, config_text(file, plant)).unwrap();
            let out = dir.join(format!("out-{i}"));
            let output = run(&config, &out, &[]);
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(output.status.code(), Some(2), "{file}: {stderr}");
            assert!(stderr.contains(expected), "{file}: {stderr}");
            assert!(stderr.contains(file), "{file}: {stderr}");
            assert!(!stderr.contains("run again to resume"), "{stderr}");
            assert!(!out.exists(), "{file}: wrote {}", out.display());
        }
    }
}
