//! `cargo xtask report` end to end: result files written here, the built binary run on them.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// A fresh output directory for one test.
fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report-tests")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(dir.join("results")).unwrap();
    dir
}

/// Runs `xtask report --out OUT`; a run that takes over a minute is killed and fails the test
/// (a hang must not stall the suite).
fn report(out: &Path) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["report", "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!(
                "`xtask report --out {}` ran for over a minute",
                out.display()
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// A run file with residuals for n = 1.., evaluations (success, steps, capped) at n = 0, 10, ...
fn run_file(
    experiment: &str,
    learner: &str,
    run: u64,
    residuals: &[Option<f64>],
    evaluations: &[(f64, Option<f64>, f64)],
) -> Value {
    // The preset's run configuration of the learner, each run with a master seed of its own.
    let preset = fqi::ExperimentConfig::preset(experiment).unwrap();
    let kind = preset
        .learners
        .iter()
        .find(|l| l.name() == learner)
        .unwrap_or_else(|| panic!("no learner {learner} in {experiment}"));
    let mut config = serde_json::to_value(preset.run_config(kind.clone())).unwrap();
    config["seed"]["master"] = json!(2007 + run);
    json!({
        "experiment": experiment,
        "learner": learner,
        "run": run,
        "seed": 2007,
        "config": config,
        "config_hash": "0123abcd",
        "iterations": residuals.iter().enumerate()
            .map(|(i, r)| json!({"n": i + 1, "bellman_residual": r})).collect::<Vec<_>>(),
        "evaluations": evaluations.iter().enumerate()
            .map(|(i, (s, m, c))| json!({"n": 10 * i, "success_rate": s,
                "mean_steps_success": m, "mean_steps_capped": c})).collect::<Vec<_>>(),
        "rounds": [{"episodes": 50, "transitions": 6000 + 100 * run}],
        "diverged_at": null,
        "wall_seconds": 1.25,
    })
}

fn write(out: &Path, relative: &str, value: &Value) {
    let path = out.join("results").join(relative);
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    fs::write(path, serde_json::to_string_pretty(value).unwrap()).unwrap();
}

/// mc-50 with three CMAC runs and two A-CMAC runs, numbers chosen for hand computation.
fn write_mc50(out: &Path) {
    let cmac = [
        (
            vec![Some(1.0), Some(4.0)],
            vec![(0.5, Some(20.0), 160.0), (1.0, Some(30.0), 30.0)],
        ),
        (
            vec![Some(2.0), None],
            vec![(0.0, None, 300.0), (0.5, Some(40.0), 170.0)],
        ),
        (
            vec![Some(6.0), Some(5.0)],
            vec![(0.25, Some(24.0), 231.0), (0.75, Some(50.0), 112.5)],
        ),
    ];
    for (k, (residuals, evals)) in cmac.iter().enumerate() {
        write(
            out,
            &format!("mc-50/cmac/run-{k}.json"),
            &run_file("mc-50", "cmac", k as u64, residuals, evals),
        );
    }
    for k in 0..2 {
        let r = 10.0 + k as f64;
        write(
            out,
            &format!("mc-50/acmac/run-{k}.json"),
            &run_file(
                "mc-50",
                "acmac",
                k,
                &[Some(r), Some(r / 10.0)],
                &[(0.9, Some(60.0), 84.0), (0.95, Some(50.0), 62.5)],
            ),
        );
    }
}

/// The summary.csv rows as maps from column to cell.
fn summary(out: &Path, experiment: &str) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = fs::read_to_string(out.join(experiment).join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .map(|h| h.to_string())
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

#[track_caller]
fn check_row(
    rows: &[std::collections::BTreeMap<String, String>],
    key: (&str, &str, u64),
    runs: usize,
    mean: f64,
    std: Option<f64>,
    median: f64,
) {
    let row = rows
        .iter()
        .find(|r| r["learner"] == key.0 && r["metric"] == key.1 && r["n"] == key.2.to_string())
        .unwrap_or_else(|| panic!("no row {key:?}"));
    // Every numeric cell parses as a float (as Python's `float()` and pandas read it): an
    // undefined statistic is `nan`, never an empty cell.
    for c in ["mean", "std", "ci95_low", "ci95_high", "median"] {
        assert!(
            row[c].parse::<f64>().is_ok(),
            "{key:?} {c} is not a number: {:?}",
            row[c]
        );
    }
    let cell = |c: &str| -> Option<f64> { row[c].parse().ok() };
    let close = |a: f64, b: f64| a == b || (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert_eq!(row["runs"], runs.to_string(), "{key:?}");
    assert!(
        close(cell("mean").unwrap(), mean),
        "{key:?} mean {:?} != {mean}",
        row["mean"]
    );
    assert!(close(cell("median").unwrap(), median), "{key:?} median");
    match std {
        Some(sd) => {
            assert!(
                close(cell("std").unwrap(), sd),
                "{key:?} std {:?} != {sd}",
                row["std"]
            );
            let t = [f64::NAN, 12.706205, 4.302653][runs - 1];
            let half = t * sd / (runs as f64).sqrt();
            assert!(
                close(cell("ci95_low").unwrap(), mean - half),
                "{key:?} ci low"
            );
            assert!(
                close(cell("ci95_high").unwrap(), mean + half),
                "{key:?} ci high"
            );
        }
        None => {
            assert_eq!(row["std"], "nan", "{key:?}");
            assert_eq!(
                (row["ci95_low"].as_str(), row["ci95_high"].as_str()),
                ("nan", "nan"),
                "{key:?}"
            );
        }
    }
}

#[test]
fn summary_csv_holds_hand_computed_statistics() {
    let out = out_dir("summary");
    write_mc50(&out);
    let output = report(&out);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let rows = summary(&out, "mc-50");
    // Residuals at n = 1: 1, 2, 6: mean 3, sd √7, median 2.
    check_row(
        &rows,
        ("cmac", "bellman_residual", 1),
        3,
        3.0,
        Some(7f64.sqrt()),
        2.0,
    );
    // At n = 2 one run's residual is null (non-finite): mean +∞, sd and interval undefined,
    // median of 4, ∞, 5 is 5.
    check_row(
        &rows,
        ("cmac", "bellman_residual", 2),
        3,
        f64::INFINITY,
        None,
        5.0,
    );
    // Success at n = 0: 0.5, 0, 0.25: mean 0.25, sd 0.25.
    check_row(
        &rows,
        ("cmac", "success_rate", 0),
        3,
        0.25,
        Some(0.25),
        0.25,
    );
    // Steps over successes at n = 0: 20, null, 24: the null run is left out.
    check_row(
        &rows,
        ("cmac", "mean_steps_success", 0),
        2,
        22.0,
        Some(8f64.sqrt()),
        22.0,
    );
    // Capped steps at n = 10: 30, 170, 112.5: mean 104.1666…, sd² = ((−74.1666)² + 65.8333² +
    // 8.3333²) / 2.
    let mean = (30.0 + 170.0 + 112.5) / 3.0;
    let sd = (([30.0f64, 170.0, 112.5]
        .iter()
        .map(|v| (v - mean).powi(2))
        .sum::<f64>())
        / 2.0)
        .sqrt();
    check_row(
        &rows,
        ("cmac", "mean_steps_capped", 10),
        3,
        mean,
        Some(sd),
        112.5,
    );
    // A-CMAC residuals at n = 1: 10, 11 (two runs, t = 12.706205).
    check_row(
        &rows,
        ("acmac", "bellman_residual", 1),
        2,
        10.5,
        Some(0.5f64.sqrt()),
        10.5,
    );
    // Every learner × metric × point is present: 2 residual + 3 × 2 evaluation rows per learner.
    assert_eq!(rows.len(), 2 * (2 + 3 * 2));
}

/// An XML element: name, attributes, text directly inside.
type Element = (String, Vec<(String, String)>, String);

/// A minimal XML well-formedness check: one root element, properly nested and closed tags,
/// quoted attributes, known entities, comments and a leading declaration. Returns the elements
/// as (name, attributes, text content directly inside).
fn parse_xml(text: &str) -> Result<Vec<Element>, String> {
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut stack: Vec<usize> = Vec::new();
    let mut elements: Vec<Element> = Vec::new();
    let mut roots = 0;
    let check_text = |t: &str| -> Result<String, String> {
        let mut rest = t;
        let mut out = String::new();
        while let Some(p) = rest.find('&') {
            out.push_str(&rest[..p]);
            let end = rest[p..].find(';').ok_or("unterminated entity")? + p;
            let entity = &rest[p + 1..end];
            match entity {
                "amp" => out.push('&'),
                "lt" => out.push('<'),
                "gt" => out.push('>'),
                "quot" => out.push('"'),
                "apos" => out.push('\''),
                e if e.starts_with('#') => out.push('?'),
                e => return Err(format!("unknown entity &{e};")),
            }
            rest = &rest[end + 1..];
        }
        if rest.contains('<') {
            return Err("stray <".into());
        }
        out.push_str(rest);
        Ok(out)
    };
    while i < bytes.len() {
        if bytes[i] != b'<' {
            let end = text[i..].find('<').map_or(bytes.len(), |p| p + i);
            let content = check_text(&text[i..end])?;
            match stack.last() {
                Some(&e) => elements[e].2.push_str(&content),
                None if content.trim().is_empty() => {}
                None => return Err("text outside the root".into()),
            }
            i = end;
            continue;
        }
        let rest = &text[i..];
        if rest.starts_with("<?") {
            if i != 0 || !elements.is_empty() {
                return Err("declaration not at the start".into());
            }
            i += rest.find("?>").ok_or("unterminated declaration")? + 2;
        } else if rest.starts_with("<!--") {
            i += rest.find("-->").ok_or("unterminated comment")? + 3;
        } else if let Some(close) = rest.strip_prefix("</") {
            let end = close.find('>').ok_or("unterminated end tag")?;
            let name = close[..end].trim();
            let open = stack
                .pop()
                .ok_or(format!("</{name}> without an open tag"))?;
            if elements[open].0 != name {
                return Err(format!("</{name}> closes <{}>", elements[open].0));
            }
            i += end + 3;
        } else {
            let end = rest.find('>').ok_or("unterminated tag")?;
            let mut inner = &rest[1..end];
            let self_closing = inner.ends_with('/');
            if self_closing {
                inner = &inner[..inner.len() - 1];
            }
            let name_end = inner.find(char::is_whitespace).unwrap_or(inner.len());
            let name = &inner[..name_end];
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_alphanumeric() || "-_:.".contains(c))
            {
                return Err(format!("bad element name {name:?}"));
            }
            let mut attrs = Vec::new();
            let mut a = inner[name_end..].trim_start();
            while !a.is_empty() {
                let eq = a
                    .find('=')
                    .ok_or(format!("attribute without value in <{name}>"))?;
                let key = a[..eq].trim();
                let after = &a[eq + 1..];
                let quote = after.chars().next().ok_or("missing quote")?;
                if quote != '"' && quote != '\'' {
                    return Err(format!("unquoted attribute {key} in <{name}>"));
                }
                let close = after[1..].find(quote).ok_or("unterminated attribute")? + 1;
                if attrs.iter().any(|(k, _): &(String, String)| k == key) {
                    return Err(format!("duplicate attribute {key}"));
                }
                attrs.push((key.to_owned(), check_text(&after[1..close])?));
                a = after[close + 1..].trim_start();
            }
            if stack.is_empty() {
                roots += 1;
            }
            elements.push((name.to_owned(), attrs, String::new()));
            if !self_closing {
                stack.push(elements.len() - 1);
            }
            i += end + 1;
        }
    }
    if let Some(&open) = stack.last() {
        return Err(format!("<{}> never closed", elements[open].0));
    }
    if roots != 1 {
        return Err(format!("{roots} root elements"));
    }
    Ok(elements)
}

#[test]
fn xml_checker_rejects_malformed_documents() {
    assert!(parse_xml("<svg a=\"1\"><g><text>x &amp; y</text></g></svg>").is_ok());
    for bad in [
        "<svg><g></svg>",
        "<svg></svg><svg></svg>",
        "<svg a=1></svg>",
        "<svg>a & b</svg>",
        "<svg><text>x</txt></svg>",
        "<svg a=\"1\" a=\"2\"/>",
        "<svg>",
    ] {
        assert!(parse_xml(bad).is_err(), "{bad}");
    }
}

#[test]
fn every_svg_is_well_formed_with_one_series_per_learner() {
    let out = out_dir("svg");
    write_mc50(&out);
    // A third learner whose residual is infinite from the start: nothing to draw on the log axis,
    // yet a legend entry.
    let inf = [None, None];
    write(
        &out,
        "mc-50/aecmac/run-0.json",
        &run_file(
            "mc-50",
            "aecmac",
            0,
            &inf,
            &[(0.1, Some(9.0), 280.0), (0.2, Some(9.0), 250.0)],
        ),
    );
    let output = report(&out);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let figures: Vec<PathBuf> = fs::read_dir(out.join("mc-50"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    assert_eq!(figures.len(), 5, "{figures:?}");
    for path in &figures {
        let text = fs::read_to_string(path).unwrap();
        let elements = parse_xml(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(elements[0].0, "svg");
        // A series is one colour: its line(s) and legend mark are polylines in that colour.
        let colours: BTreeSet<&str> = elements
            .iter()
            .filter(|e| e.0 == "polyline")
            .filter_map(|e| e.1.iter().find(|a| a.0 == "stroke").map(|a| a.1.as_str()))
            .filter(|c| *c != "#000000")
            .collect();
        assert_eq!(colours.len(), 3, "{}: {colours:?}", path.display());
        let texts: Vec<&str> = elements
            .iter()
            .filter(|e| e.0 == "text")
            .map(|e| e.2.trim())
            .collect();
        for name in ["CMAC", "A-CMAC", "AE-CMAC"] {
            let hits = texts
                .iter()
                .filter(|t| **t == name || t.starts_with(&format!("{name} (")))
                .count();
            assert_eq!(
                hits,
                1,
                "{}: legend entry {name} in {texts:?}",
                path.display()
            );
        }
        assert!(
            texts
                .iter()
                .any(|t| t.starts_with("mc-50: ") && t.contains("Fig")),
            "{}: title",
            path.display()
        );
    }
    let mean = fs::read_to_string(out.join("mc-50/residual-mean.svg")).unwrap();
    assert!(
        mean.contains("CMAC (∞ from N = 2)"),
        "the legend says where the mean diverged"
    );
    assert!(mean.contains("AE-CMAC (no finite values)"));
    let steps = fs::read_to_string(out.join("mc-50/steps.svg")).unwrap();
    assert!(steps.contains("paper Fig. 4"));
    assert!(
        fs::read_to_string(out.join("mc-50/residual-mean.svg"))
            .unwrap()
            .contains("paper Figs. 6–7")
    );
}

#[test]
fn extreme_values_are_drawn_without_failure() {
    let out = out_dir("extreme");
    let evals = [
        (0.0, None, 300.0),
        (1.0, Some(1e-300), 0.0),
        (1.0, Some(1e308), f64::MAX),
    ];
    write(
        &out,
        "acrobot/cmac/run-0.json",
        &run_file("acrobot", "cmac", 0, &[Some(5e-324), Some(1e308)], &evals),
    );
    write(
        &out,
        "acrobot/cmac/run-1.json",
        &run_file("acrobot", "cmac", 1, &[Some(0.0), Some(f64::MAX)], &evals),
    );
    let output = report(&out);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for file in [
        "residual-mean.svg",
        "residual-median.svg",
        "steps.svg",
        "success.svg",
    ] {
        let text = fs::read_to_string(out.join("acrobot").join(file)).unwrap();
        parse_xml(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
    }
}

#[test]
fn report_has_every_claim_with_not_run_for_absent_experiments() {
    let out = out_dir("claims");
    write_mc50(&out);
    let output = report(&out);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let md = fs::read_to_string(out.join("REPORT.md")).unwrap();
    let row = |id: &str| -> String {
        let rows: Vec<&str> = md
            .lines()
            .filter(|l| l.starts_with(&format!("| {id} |")))
            .collect();
        assert_eq!(rows.len(), 1, "claim {id}: {rows:?}");
        rows[0].to_owned()
    };
    // mc-50 is present but has no AE-CMAC or exact-mean runs; everything else is absent.
    for id in ["C1", "C2", "C3", "C4", "C5", "C6", "X1", "T1"] {
        let row = row(id);
        assert!(row.contains("| not run |"), "{row}");
    }
    assert!(row("C4").contains("no results for `acrobot`"));
    assert!(row("C1").contains("no `aecmac` runs in `mc-50`"));
    assert!(
        md.contains("![mc-50: steps to the goal, mean over runs (paper Fig. 4)](mc-50/steps.svg)")
    );
    assert!(
        md.contains("| `mc-50` | CMAC | 50 | 6,100 (6,000 – 6,200) | ≈6,200 |"),
        "{md}"
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("read 5 run files (mc-50)"), "{stdout}");
}

#[test]
fn judged_claims_pass_and_fail_from_files() {
    let out = out_dir("judged");
    write_mc50(&out);
    // The AE-CMAC converges, so C1 is decided: the CMAC's mean residual is infinite.
    for k in 0..2 {
        write(
            &out,
            &format!("mc-50/aecmac/run-{k}.json"),
            &run_file(
                "mc-50",
                "aecmac",
                k,
                &[Some(5.0), Some(1.0)],
                &[(0.9, Some(60.0), 84.0), (0.9, Some(70.0), 93.0)],
            ),
        );
    }
    let geometric: Vec<f64> = (0..40).map(|i| 50.0 * 0.7f64.powi(i)).collect();
    write(
        &out,
        "mc-50/theorem1.json",
        &json!({
            "experiment": "mc-50", "run": 0,
            "residuals_from_zero": geometric, "residuals_from_random": geometric,
            "max_difference_same_untouched": 1e-10, "max_difference_other_untouched": 6.5,
            "n_untouched_features": 40
        }),
    );
    let output = report(&out);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let md = fs::read_to_string(out.join("REPORT.md")).unwrap();
    let verdict = |id: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {id} |")))
            .unwrap()
            .split(" | ")
            .nth(2)
            .unwrap()
            .to_owned()
    };
    assert_eq!(verdict("C1"), "**pass**");
    // The A-CMAC ends at 50 steps, 95% success, 62.5 capped; the AE-CMAC at 90% and 93 capped.
    assert_eq!(verdict("C2"), "**pass**");
    assert_eq!(verdict("T1"), "**pass**");
    assert_eq!(verdict("C6"), "not run");
    // Same files, same bytes.
    let figure = fs::read(out.join("mc-50/success.svg")).unwrap();
    let csv = fs::read(out.join("mc-50/summary.csv")).unwrap();
    assert!(report(&out).status.success());
    assert_eq!(fs::read_to_string(out.join("REPORT.md")).unwrap(), md);
    assert_eq!(fs::read(out.join("mc-50/success.svg")).unwrap(), figure);
    assert_eq!(fs::read(out.join("mc-50/summary.csv")).unwrap(), csv);
}

#[track_caller]
fn check_malformed(name: &str, content: &str, expected: &str) {
    let out = out_dir(&format!("malformed-{name}"));
    write_mc50(&out);
    let path = out.join("results/mc-50/cmac/run-1.json");
    fs::write(&path, content).unwrap();
    let output = report(&out);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{name}: {stderr}");
    assert!(
        stderr.contains(&path.display().to_string()),
        "{name}: {stderr}"
    );
    assert!(stderr.contains(expected), "{name}: {stderr}");
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    assert!(
        !out.join("REPORT.md").exists(),
        "{name}: a report was written"
    );
}

#[test]
fn malformed_run_files_are_named_errors() {
    let valid = run_file("mc-50", "cmac", 1, &[Some(1.0)], &[(1.0, Some(1.0), 1.0)]);
    let without = |field: &str| {
        let mut v = valid.clone();
        v.as_object_mut().unwrap().remove(field);
        v.to_string()
    };
    let with = |field: &str, value: Value| {
        let mut v = valid.clone();
        v[field] = value;
        v.to_string()
    };
    check_malformed("truncated", &valid.to_string()[..100], "EOF");
    check_malformed("empty", "", "EOF");
    check_malformed(
        "no-iterations",
        &without("iterations"),
        "missing field `iterations`",
    );
    check_malformed(
        "no-diverged-at",
        &without("diverged_at"),
        "missing field `diverged_at`",
    );
    check_malformed(
        "no-config-hash",
        &without("config_hash"),
        "missing field `config_hash`",
    );
    check_malformed("string-run", &with("run", json!("one")), "invalid type");
    check_malformed(
        "config-not-object",
        &with("config", json!([1])),
        "invalid type",
    );
    check_malformed(
        "other-learner",
        &with("learner", json!("acmac")),
        "field `learner` should be \"cmac\"",
    );
    check_malformed(
        "other-run",
        &with("run", json!(7)),
        "field `run` should be 1",
    );
    let mut eval = valid.clone();
    eval["evaluations"][0]
        .as_object_mut()
        .unwrap()
        .remove("mean_steps_capped");
    check_malformed(
        "no-eval-field",
        &eval.to_string(),
        "missing field `mean_steps_capped`",
    );
}

#[test]
fn malformed_theorem1_file_is_a_named_error() {
    let out = out_dir("theorem1");
    write_mc50(&out);
    let path = out.join("results/mc-50/theorem1.json");
    let text = json!({"experiment": "mc-50", "run": 0, "residuals_from_zero": [1.0],
        "residuals_from_random": [1.0], "max_difference_same_untouched": 0.0,
        "max_difference_other_untouched": 1.0});
    fs::write(&path, text.to_string()).unwrap();
    let output = report(&out);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&path.display().to_string()), "{stderr}");
    assert!(
        stderr.contains("missing field `n_untouched_features`"),
        "{stderr}"
    );
}

#[test]
fn two_files_for_one_run_are_an_error() {
    let out = out_dir("duplicate");
    write_mc50(&out);
    let path = out.join("results/mc-50/cmac/run-01.json");
    fs::copy(out.join("results/mc-50/cmac/run-1.json"), &path).unwrap();
    let output = report(&out);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("a second file for run 1"), "{stderr}");
}

#[test]
fn missing_results_directory_is_a_clear_error() {
    let out = out_dir("missing");
    fs::remove_dir_all(out.join("results")).unwrap();
    let output = report(&out);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no results directory at"), "{stderr}");
    assert!(
        stderr.contains(&out.join("results").display().to_string()),
        "{stderr}"
    );
}

#[test]
fn other_files_are_ignored() {
    let out = out_dir("ignored");
    write_mc50(&out);
    // A half-written temporary file of an atomic write and a saved transition set.
    fs::write(out.join("results/mc-50/cmac/run-3.json.tmp"), "{\"trunc").unwrap();
    fs::write(out.join("results/mc-50/cmac/run-3.fqt"), [0u8, 1, 2]).unwrap();
    let output = report(&out);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let rows = summary(&out, "mc-50");
    assert!(
        rows.iter()
            .any(|r| r["learner"] == "cmac" && r["runs"] == "3")
    );
    assert!(rows.iter().all(|r| r["runs"] != "4"));
}

#[test]
fn publish_copies_the_report_every_figure_and_the_summaries() {
    let out = out_dir("publish");
    write_mc50(&out);
    let docs = out.join("docs");
    let status = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["report", "--out"])
        .arg(&out)
        .arg("--publish")
        .arg(&docs)
        .status()
        .unwrap();
    assert!(status.success());
    let figures = docs.join("figures");
    assert_eq!(
        fs::read(figures.join("REPORT.md")).unwrap(),
        fs::read(out.join("REPORT.md")).unwrap()
    );
    let mut svgs: Vec<String> = fs::read_dir(out.join("mc-50"))
        .unwrap()
        .map(|entry| entry.unwrap().file_name().into_string().unwrap())
        .filter(|name| name.ends_with(".svg"))
        .collect();
    svgs.sort();
    assert_eq!(svgs.len(), 5, "{svgs:?}");
    for svg in &svgs {
        assert_eq!(
            fs::read(figures.join("mc-50").join(svg)).unwrap(),
            fs::read(out.join("mc-50").join(svg)).unwrap(),
            "{svg}"
        );
    }
    // The summary the report links to is copied too.
    assert_eq!(
        fs::read(figures.join("mc-50/summary.csv")).unwrap(),
        fs::read(out.join("mc-50/summary.csv")).unwrap()
    );
    // The report links its figures and summaries relatively, so every link holds in the copy.
    let report = fs::read_to_string(figures.join("REPORT.md")).unwrap();
    assert!(report.contains("](mc-50/steps.svg)"));
    let mut rest = report.as_str();
    let mut links = 0;
    while let Some(at) = rest.find("](") {
        let tail = &rest[at + 2..];
        let end = tail.find(')').unwrap();
        let target = &tail[..end];
        if !target.starts_with('#') && !target.starts_with("http") {
            assert!(figures.join(target).exists(), "{target}");
            links += 1;
        }
        rest = &tail[end..];
    }
    assert!(links >= 6, "{links}");
}

/// The numbers of the y-axis tick labels of an SVG figure (the texts left of the plot that parse
/// as numbers).
fn y_tick_labels(svg: &str) -> Vec<f64> {
    parse_xml(svg)
        .unwrap()
        .iter()
        .filter(|e| e.0 == "text")
        .filter(|e| {
            e.1.iter()
                .any(|a| a.0 == "x" && a.1.parse::<f64>().is_ok_and(|x| x < 100.0))
        })
        .filter_map(|e| e.2.trim().parse::<f64>().ok())
        // The x axis's "0" sits left of the plot too; every label of a log axis is positive.
        .filter(|v| *v > 0.0)
        .collect()
}

/// A residual falling to 1e-28: the log axis labels decades down to the bottom of the axis (they
/// stopped at 1e-12), and the caption names the band as a 95 % interval.
#[test]
fn log_residual_figures_label_small_decades_and_name_the_band() {
    let out = out_dir("small-decades");
    for k in 0..2 {
        write(
            &out,
            &format!("mc-50/acmac/run-{k}.json"),
            &run_file(
                "mc-50",
                "acmac",
                k,
                &[Some(10.0 + k as f64), Some(1e-28 * (1.0 + k as f64))],
                &[(0.9, Some(60.0), 84.0)],
            ),
        );
    }
    let output = report(&out);
    assert!(output.status.success());
    for file in ["residual-mean.svg", "residual-median.svg"] {
        let svg = fs::read_to_string(out.join("mc-50").join(file)).unwrap();
        let labels = y_tick_labels(&svg);
        let smallest = labels.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(smallest <= 1e-25, "{file}: labels {labels:?}");
        assert!(labels.contains(&1.0), "{file}: labels {labels:?}");
        assert!(labels.len() >= 8, "{file}: labels {labels:?}");
    }
    let mean = fs::read_to_string(out.join("mc-50/residual-mean.svg")).unwrap();
    assert!(mean.contains("95 % interval of the geometric"), "caption");
    let steps = fs::read_to_string(out.join("mc-50/steps.svg")).unwrap();
    assert!(steps.contains("95 % interval of the mean"), "caption");
}

/// REPORT.md shows every figure inline (an image, not a link) under the number of the paper's
/// figure it reproduces, with the paper's description beside it.
#[test]
fn report_shows_each_figure_inline_under_its_paper_figure() {
    let out = out_dir("inline");
    write_mc50(&out);
    for (k, experiment) in ["acrobot-reset"].iter().enumerate() {
        write(
            &out,
            &format!("{experiment}/cmac-reset/run-{k}.json"),
            &run_file(
                experiment,
                "cmac-reset",
                0,
                &[Some(1.0)],
                &[(1.0, Some(44.0), 44.0)],
            ),
        );
    }
    let output = report(&out);
    assert!(output.status.success());
    let md = fs::read_to_string(out.join("REPORT.md")).unwrap();
    for (heading, image) in [
        ("#### Paper Fig. 4: ", "](mc-50/steps.svg)"),
        ("#### Paper Fig. 5: ", "](mc-50/success.svg)"),
        ("#### Paper Figs. 6–7: ", "](mc-50/residual-mean.svg)"),
        ("#### Paper Fig. 16: ", "](acrobot-reset/steps.svg)"),
    ] {
        let at = md
            .find(heading)
            .unwrap_or_else(|| panic!("no {heading}:\n{md}"));
        let rest = &md[at..];
        let description = rest.lines().nth(2).unwrap();
        assert!(
            description.starts_with("The paper's Fig"),
            "{heading}: {description}"
        );
        let image_at = rest.find(image).unwrap();
        assert!(
            rest[..image_at]
                .rfind("![")
                .is_some_and(|i| !rest[i..image_at].contains('\n')),
            "{heading}: the figure is not inline"
        );
        assert!(rest[image_at..].lines().nth(2).unwrap().contains("band: "));
    }
    // Figures without a paper figure are shown too, and say so.
    assert!(md.contains("](mc-50/steps-capped.svg)\n"));
    assert!(md.contains("(companion to paper Fig. 4)\n"));
    assert!(
        !md.contains("- [steps to the goal"),
        "links instead of images"
    );
}
