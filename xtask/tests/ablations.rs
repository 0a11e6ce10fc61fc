//! `cargo xtask reproduce --ablations`, run as a process: every reading's tree, the runs a
//! reading leaves unchanged reused byte for byte, resuming and sharding across trees, and the
//! report's section "Ablations".

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use serde_json::Value;

use crate::reproduce::{
    baseline, computed_runs, copy_tree, reproduce_quick, scratch, without_wall_seconds,
    xml_start_tags,
};

/// The experiments and their learners (model.md §6).
const EXPERIMENTS: [(&str, &[&str]); 5] = [
    ("mc-50", &["cmac", "acmac", "aecmac", "aecmac-exact"]),
    ("mc-150", &["cmac", "acmac", "aecmac", "aecmac-exact"]),
    ("acrobot", &["cmac", "acmac", "aecmac", "aecmac-exact"]),
    ("acrobot-large", &["cmac", "acmac"]),
    ("acrobot-reset", &["cmac-reset", "acmac"]),
];
const RUNS: u32 = 2;
const ALL: &[&str] = &[
    "mc-50",
    "mc-150",
    "acrobot",
    "acrobot-large",
    "acrobot-reset",
];
const EVERY_LEARNER: &[&str] = &["cmac", "cmac-reset", "acmac", "aecmac", "aecmac-exact"];

/// (reading, experiments, learners affected, (changed field, its value)).
type Tree = (
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
    (&'static str, &'static str),
);

/// The readings with a tree of their own (the table of model.md §6.2): name, experiments, learners
/// affected, and the field of the run configuration that changes with its new value.
const TREES: [Tree; 7] = [
    (
        "order-consecutive",
        ALL,
        &["cmac", "cmac-reset", "acmac", "aecmac"],
        ("fqi.order", "consecutive"),
    ),
    (
        "order-shuffled",
        ALL,
        &["cmac", "cmac-reset", "acmac", "aecmac"],
        ("fqi.order", "shuffled"),
    ),
    (
        "offsets-uniform",
        ALL,
        EVERY_LEARNER,
        ("tiles.offsets", "uniform"),
    ),
    (
        "offsets-random",
        ALL,
        EVERY_LEARNER,
        ("tiles.offsets", "random"),
    ),
    (
        "redraw-goal-starts",
        &["acrobot", "acrobot-large", "acrobot-reset"],
        EVERY_LEARNER,
        ("plant.redraw_goal_starts", "true"),
    ),
    (
        "mc-plain-rk4",
        &["mc-50", "mc-150"],
        EVERY_LEARNER,
        ("plant.integrator", "plain-rk4"),
    ),
    (
        "lms-normalized",
        ALL,
        &["cmac", "cmac-reset"],
        ("learner.lms_step", "normalized"),
    ),
];

const READINGS: [&str; 9] = [
    "default",
    "order-consecutive",
    "order-shuffled",
    "offsets-uniform",
    "offsets-random",
    "aecmac-exact-means",
    "redraw-goal-starts",
    "mc-plain-rk4",
    "lms-normalized",
];
const CLAIMS: [&str; 8] = ["C1", "C2", "C3", "C4", "C5", "C6", "X1", "T1"];

/// Every `run-<k>.json` and `theorem1.json` under `out` (all trees), by path relative to it.
fn tree_files(out: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(dir: &Path, root: &Path, files: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                walk(&path, root, files);
            } else if (name.starts_with("run-") && name.ends_with(".json"))
                || name == "theorem1.json"
            {
                let key = path.strip_prefix(root).unwrap().to_string_lossy();
                files.insert(key.into_owned(), fs::read(&path).unwrap());
            }
        }
    }
    let mut files = BTreeMap::new();
    walk(out, out, &mut files);
    files
}

/// A JSON value at a dotted path (`fqi.order`), printed as in TOML/JSON without quotes.
fn at(v: &Value, path: &str) -> String {
    let mut v = v;
    for key in path.split('.') {
        v = &v[key];
    }
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The default tree of the quick baseline, then `reproduce --ablations --quick` on it: every
/// reading's tree. Its standard error is kept for the tests.
fn ablated() -> &'static (PathBuf, String) {
    static ABLATED: OnceLock<(PathBuf, String)> = OnceLock::new();
    ABLATED.get_or_init(|| {
        let out = scratch("ablations");
        copy_tree(&baseline().join("results"), &out.join("results"));
        let output = reproduce_quick(&out, &["--ablations", "--jobs", "2"]);
        (out, String::from_utf8_lossy(&output.stderr).into_owned())
    })
}

#[test]
fn every_reading_has_its_tree_and_unchanged_runs_are_the_defaults() {
    let (out, stderr) = ablated();
    let files = tree_files(out);
    let default = tree_files(baseline());
    // The default tree was complete: nothing of it was recomputed or rewritten.
    for (name, bytes) in &default {
        assert_eq!(&files[name], bytes, "{name} was rewritten");
    }
    let mut expected_computed = 0;
    for (reading, experiments, affected, (field, value)) in TREES {
        for (experiment, learners) in EXPERIMENTS {
            let tree = format!("ablations/{reading}/results/{experiment}");
            if !experiments.contains(&experiment) {
                assert!(!out.join(&tree).exists(), "{tree} should not exist");
                continue;
            }
            for learner in learners.iter() {
                let changed = affected.contains(learner);
                // acrobot-reset's A-CMAC is acrobot's within each tree too.
                if changed && !(experiment == "acrobot-reset" && *learner == "acmac") {
                    expected_computed += RUNS;
                }
                for run in 0..RUNS {
                    let name = format!("{tree}/{learner}/run-{run}.json");
                    let base = format!("results/{experiment}/{learner}/run-{run}.json");
                    let bytes = files.get(&name).unwrap_or_else(|| panic!("{name} missing"));
                    let v: Value = serde_json::from_slice(bytes).unwrap();
                    let d: Value = serde_json::from_slice(&default[&base]).unwrap();
                    assert_eq!(v["experiment"], experiment, "{name}");
                    assert_eq!(v["config"]["seed"], d["config"]["seed"], "{name}");
                    if changed {
                        assert_eq!(at(&v["config"], field), value, "{name}");
                        assert_ne!(v["config_hash"], d["config_hash"], "{name}");
                    } else {
                        // Byte for byte, wall_seconds included: copied, not recomputed.
                        assert_eq!(bytes, &default[&base], "{name} differs from {base}");
                    }
                }
            }
        }
        // T1 in every tree with mc-50: the default's bytes when the A-CMAC is unaffected.
        let t1 = format!("ablations/{reading}/results/mc-50/theorem1.json");
        if experiments.contains(&"mc-50") {
            let bytes = files.get(&t1).unwrap_or_else(|| panic!("{t1} missing"));
            let same = bytes == &default["results/mc-50/theorem1.json"];
            assert_eq!(same, !affected.contains(&"acmac"), "{t1}");
        } else {
            assert!(!files.contains_key(&t1), "{t1}");
        }
    }
    // No file beyond those: 7 trees, nothing for aecmac-exact-means.
    let reading_files = files.keys().filter(|k| k.starts_with("ablations/")).count();
    let expected_files: usize = TREES
        .iter()
        .map(|(_, experiments, _, _)| {
            let t1 = usize::from(experiments.contains(&"mc-50"));
            t1 + EXPERIMENTS
                .iter()
                .filter(|(e, _)| experiments.contains(e))
                .map(|(_, l)| l.len() * RUNS as usize)
                .sum::<usize>()
        })
        .sum();
    assert_eq!(reading_files, expected_files);
    assert!(!out.join("ablations/aecmac-exact-means").exists());
    assert!(!out.join("ablations/default").exists());
    // Exactly the affected runs were computed (148 for the quick profile), none of the default.
    let computed: Vec<String> = stderr
        .lines()
        .filter_map(|line| {
            let rest = line.strip_prefix('[')?.split_once("] ")?.1;
            Some(rest.split_once(" done in ")?.0.to_owned())
        })
        .collect();
    assert_eq!(computed.len() as u32, expected_computed, "{stderr}");
    assert_eq!(expected_computed, 148);
    for name in &computed {
        let reading = name.split_once('/').map(|(r, _)| r).unwrap_or_default();
        assert!(TREES.iter().any(|t| t.0 == reading), "{name}");
    }
}

#[test]
fn a_second_ablation_run_recomputes_nothing_and_resumes_across_trees() {
    let (fixture, _) = ablated();
    let out = scratch("ablations-resume");
    copy_tree(fixture, &out);
    let before = tree_files(&out);
    // Nothing to do on a complete output.
    let output = reproduce_quick(&out, &["--ablations"]);
    assert!(computed_runs(&output).is_empty());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("Theorem 1"), "{stderr}");
    assert_eq!(tree_files(&out), before);
    // An affected run and an unaffected one missing from a reading's tree, and a T1 file.
    let tree = out.join("ablations/order-shuffled/results/mc-50");
    fs::remove_file(tree.join("cmac/run-1.json")).unwrap();
    fs::remove_file(tree.join("aecmac-exact/run-1.json")).unwrap();
    fs::remove_file(out.join("ablations/offsets-uniform/results/mc-50/theorem1.json")).unwrap();
    let t1_lms = out.join("ablations/lms-normalized/results/mc-50/theorem1.json");
    fs::remove_file(&t1_lms).unwrap();
    let output = reproduce_quick(&out, &["--ablations"]);
    assert_eq!(computed_runs(&output), ["order-shuffled/mc-50 cmac run 1"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("(1 copied from an experiment"), "{stderr}");
    // offsets-uniform's A-CMAC run 0 is its own: measured again. lms-normalized's is the
    // default's: its T1 file is copied, not measured.
    assert!(
        stderr.contains("computing offsets-uniform/mc-50 acmac run 0 again for the Theorem 1"),
        "{stderr}"
    );
    assert_eq!(
        stderr.matches("again for the Theorem 1").count(),
        1,
        "{stderr}"
    );
    let after = tree_files(&out);
    assert_eq!(
        after.keys().collect::<Vec<_>>(),
        before.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &before {
        if name.ends_with("order-shuffled/results/mc-50/cmac/run-1.json") {
            assert_eq!(
                without_wall_seconds(bytes),
                without_wall_seconds(&after[name])
            );
        } else {
            assert_eq!(bytes, &after[name], "{name}");
        }
    }
}

#[test]
fn two_shards_of_an_ablation_are_the_unsharded_one() {
    let (fixture, _) = ablated();
    let out = scratch("ablations-shards");
    // Two learners without T1 (the A-CMAC's), to keep it short.
    let args = [
        "--ablations",
        "mc-50",
        "--learners",
        "cmac,aecmac-exact",
        "--shard",
    ];
    let first = reproduce_quick(&out, &[&args[..], &["1/2"]].concat());
    let second = reproduce_quick(&out, &[&args[..], &["2/2"]].concat());
    let (a, b) = (computed_runs(&first), computed_runs(&second));
    // mc-50, 2 runs: 4 default runs, and in the trees order 2 × 2 (the exact-mean CMAC is the
    // default's), offsets 2 × 4, rk4 4, lms 2.
    assert_eq!(a.len() + b.len(), 4 + 4 + 8 + 4 + 2);
    assert!(a.iter().all(|r| !b.contains(r)));
    let files = tree_files(&out);
    let expected: BTreeMap<String, Vec<u8>> = tree_files(fixture)
        .into_iter()
        .filter(|(k, _)| {
            k.contains("results/mc-50/cmac/") || k.contains("results/mc-50/aecmac-exact/")
        })
        .collect();
    assert_eq!(
        files.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &files {
        if name.ends_with("theorem1.json") {
            assert_eq!(bytes, &expected[name], "{name}");
        } else {
            assert_eq!(
                without_wall_seconds(bytes),
                without_wall_seconds(&expected[name])
            );
        }
    }
}

#[test]
fn the_report_has_a_table_per_experiment_and_a_figure_of_the_readings() {
    let (out, _) = ablated();
    let report = fs::read_to_string(out.join("REPORT.md")).unwrap();
    // REPORT.md points to the ablation report, a file of its own.
    let pointer = &report[report.find("## Ablations").expect("no section Ablations")..];
    assert!(pointer.contains("](ABLATIONS.md)"), "{pointer}");
    let ablation_report = fs::read_to_string(out.join("ABLATIONS.md")).unwrap();
    let section = ablation_report.as_str();
    assert!(section.starts_with("# Ablation report: "), "{section}");
    let header = format!("| reading | {} |", CLAIMS.join(" | "));
    for (experiment, learners) in EXPERIMENTS {
        let start = section
            .find(&format!("\n## {experiment}\n"))
            .unwrap_or_else(|| panic!("no table for {experiment}"));
        let table: Vec<&str> = section[start + 1..]
            .lines()
            .skip(2)
            .take_while(|l| l.starts_with('|'))
            .collect();
        assert_eq!(table[0], header, "{experiment}");
        let rows: Vec<&str> = table[2..]
            .iter()
            .map(|l| l.split(" | ").next().unwrap().trim_start_matches("| "))
            .collect();
        let names: Vec<String> = READINGS.iter().map(|r| format!("`{r}`")).collect();
        assert_eq!(rows, names, "{experiment}");
        for row in &table[2..] {
            assert_eq!(row.matches(" | ").count(), CLAIMS.len(), "{row}");
        }
        // A reading that does not apply to the experiment is a row of dashes.
        let dashes = format!("| {} |", ["—"; 8].join(" | "));
        let rk4 = table
            .iter()
            .find(|l| l.starts_with("| `mc-plain-rk4`"))
            .unwrap();
        assert_eq!(
            rk4.ends_with(&dashes),
            experiment.starts_with("acrobot"),
            "{rk4}"
        );
        // The figure: well-formed SVG naming every reading that applies and every learner.
        let svg = fs::read_to_string(out.join(experiment).join("ablations.svg")).unwrap();
        let tags = xml_start_tags(&svg).unwrap_or_else(|e| panic!("{experiment}: {e}"));
        assert_eq!(tags[0].0, "svg");
        assert!(section.contains(&format!("]({experiment}/ablations.svg)")));
        for reading in READINGS {
            let applies = !(reading == "mc-plain-rk4" && experiment.starts_with("acrobot")
                || reading == "redraw-goal-starts" && experiment.starts_with("mc")
                || reading == "aecmac-exact-means"
                    && ["acrobot-large", "acrobot-reset"].contains(&experiment));
            // plotters writes a text element's content on a line of its own.
            let named = svg.lines().any(|l| l.trim() == reading);
            assert_eq!(named, applies, "{experiment} {reading}");
        }
        // One dot per learner and reading that applies.
        let circles = tags.iter().filter(|t| t.0 == "circle").count();
        let applying = READINGS.len()
            - match experiment {
                "mc-50" | "mc-150" => 1,
                "acrobot" => 1,
                _ => 2,
            };
        assert_eq!(circles, 2 * learners.len() * applying, "{experiment}");
    }
    // X1 cannot be judged when the AE-CMAC is the exact-mean CMAC.
    let row = section
        .lines()
        .filter(|l| l.starts_with("| `aecmac-exact-means`"))
        .nth(1) // after the row of the readings' table
        .unwrap();
    assert!(row.contains(" | n/a | "), "{row}");
    assert!(section.contains("\n## Robust claims and claims that hinge on a reading\n"));
    for claim in CLAIMS {
        assert!(section.contains(&format!("- **{claim}**: ")), "{claim}");
    }
    // report --publish copies the readings' figures with the others (from a copy of the
    // output, which the other tests read).
    let copy = scratch("ablations-publish");
    copy_tree(out, &copy.join("out"));
    let published = copy.join("docs");
    let output = report_and_publish(&copy.join("out"), &published);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let kinds = stdout
        .lines()
        .find_map(|l| l.strip_prefix("over the readings (ablations): "))
        .unwrap_or_else(|| panic!("no ablations line in {stdout}"));
    let kinds: Vec<&str> = kinds.split(", ").collect();
    assert_eq!(kinds.len(), CLAIMS.len(), "{stdout}");
    for (kind, claim) in kinds.iter().zip(CLAIMS) {
        let (id, kind) = kind.split_once(' ').unwrap();
        assert_eq!(id, claim);
        assert!(
            ["robust", "hinges", "fails", "passes", "not run"].contains(&kind),
            "{kind}"
        );
        // The kind agrees with the section's list.
        let item = section
            .lines()
            .find(|l| l.starts_with(&format!("- **{claim}**: ")))
            .unwrap();
        assert_eq!(item.contains("**robust**"), kind == "robust", "{item}");
        assert_eq!(
            item.contains("**hinges on a reading**"),
            kind == "hinges",
            "{item}"
        );
    }
    assert_eq!(
        published_reports(&published),
        (report, ablation_report.clone())
    );
    for (experiment, _) in EXPERIMENTS {
        for name in [
            format!("{experiment}/ablations.svg"),
            format!("{experiment}/summary.csv"),
        ] {
            assert_eq!(
                fs::read(published.join("figures").join(&name)).unwrap(),
                fs::read(out.join(&name)).unwrap(),
                "{name}"
            );
        }
    }
    // The default reproduction's report has no such section and no ablation report; published
    // over the copy, it replaces REPORT.md and leaves the ablation report as it is.
    let plain = fs::read_to_string(baseline().join("REPORT.md")).unwrap();
    assert!(!plain.contains("## Ablations"));
    assert!(!baseline().join("ABLATIONS.md").exists());
    let plain_copy = scratch("ablations-publish-plain");
    copy_tree(baseline(), &plain_copy);
    report_and_publish(&plain_copy, &published);
    assert_eq!(published_reports(&published), (plain, ablation_report));
}

/// `xtask report --out OUT --publish DEST`, which must succeed.
fn report_and_publish(out: &Path, dest: &Path) -> std::process::Output {
    let output = crate::xtask(&[
        "report",
        "--out",
        out.to_str().unwrap(),
        "--publish",
        dest.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{output:?}");
    output
}

/// The published REPORT.md and ABLATIONS.md under `dest/figures/`.
fn published_reports(dest: &Path) -> (String, String) {
    let read = |name: &str| fs::read_to_string(dest.join("figures").join(name)).unwrap();
    (read("REPORT.md"), read("ABLATIONS.md"))
}
