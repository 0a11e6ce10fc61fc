//! `cargo xtask bench --json --quick` end to end: the built binary prints one JSON object with
//! every figure of model.md §8, each a positive finite number.
//! No timing is asserted here: performance targets are met in benchmarks, not in tests.

use std::process::{Command, Output};

use serde_json::Value;

fn bench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("bench")
        .args(args)
        .output()
        .unwrap()
}

/// The figures model.md §8 requires, plus the extra ones this task reports.
const FIGURES: &[&str] = &[
    "mc150_cmac_run_seconds",
    "mc150_cmac_inference_seconds",
    "mc150_acmac_run_seconds",
    "mc150_cmac_test_steps_at_most",
    "mc150_acmac_test_steps_at_most",
    "lms_ns_per_pattern_acrobot",
    "acmac_ns_per_pattern_acrobot",
    "target_ns_per_transition_acrobot",
    "reference_lms_ns_per_pattern_acrobot",
    "reference_target_ns_per_transition_acrobot",
    "lms_bound_ns_per_pattern_acrobot",
    "lms_ns_per_pattern_acrobot_swing",
    "acmac_ns_per_pattern_acrobot_swing",
    "target_ns_per_transition_acrobot_swing",
    "reference_lms_ns_per_pattern_acrobot_swing",
    "reference_target_ns_per_transition_acrobot_swing",
    "lms_bound_ns_per_pattern_acrobot_swing",
    "lms_ns_per_pattern_mountain_car",
    "acmac_ns_per_pattern_mountain_car",
    "target_ns_per_transition_mountain_car",
    "reference_lms_ns_per_pattern_mountain_car",
    "reference_target_ns_per_transition_mountain_car",
    "lms_bound_ns_per_pattern_mountain_car",
    "tile_encode_ns_acrobot",
    "tile_encode_ns_mountain_car",
    "acrobot_steps_per_second",
    "mountain_car_steps_per_second",
    "mountain_car_batched_steps_per_second",
    "extra_trees_iteration_seconds",
];

#[track_caller]
fn check_positive(object: &Value, field: &str) {
    let value = object
        .get(field)
        .unwrap_or_else(|| panic!("field `{field}` is missing from {object}"));
    let x = value
        .as_f64()
        .unwrap_or_else(|| panic!("field `{field}` is not a number: {value}"));
    assert!(
        x.is_finite() && x > 0.0,
        "field `{field}` is not a positive finite number: {x}"
    );
}

#[test]
fn json_has_every_figure_as_a_positive_finite_number() {
    let out = bench(&["--json", "--quick"]);
    assert!(
        out.status.success(),
        "bench failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    for field in FIGURES {
        check_positive(&json, field);
    }
    // Every top-level number is a figure: none is zero, negative or non-finite.
    for (name, value) in json.as_object().unwrap() {
        if value.is_number() {
            check_positive(&json, name);
        }
    }
    let machine = &json["machine"];
    check_positive(machine, "cores");
    let model = machine["cpu_model"]
        .as_str()
        .expect("cpu_model is a string");
    assert!(!model.is_empty());
    assert!(machine["avx2"].is_boolean());
    let method = &json["method"];
    assert_eq!(method["statistic"], "median");
    assert_eq!(method["quick"], true);
    for field in [
        "repetitions",
        "min_repetition_seconds",
        "acrobot_transitions",
        "mountain_car_transitions",
        "n_duplicates",
        "mc150_iterations",
        "mc150_test_episodes",
    ] {
        check_positive(method, field);
    }
    assert_eq!(method["mountain_car_transitions"], 18_600);
    // The touched weights: at least one per grid, at most the table (2,420 weights at
    // mountain-car size, 10 grids).
    let touched = method["touched_weights"]
        .as_array()
        .expect("touched_weights is an array");
    assert_eq!(touched.len(), 3);
    let mc = touched[2].as_u64().expect("a count");
    assert!((10..=2_420).contains(&mc), "{mc}");
}

/// `--quick` prints every figure and its target, but no verdict: a smoke run at reduced sizes
/// cannot support a pass or a fail (the full bench's verdicts are tested in `bench.rs`).
#[test]
fn quick_table_names_every_figure_and_target_without_verdicts() {
    let out = bench(&["--quick", "--repetitions", "1"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for field in FIGURES {
        assert!(text.contains(field), "the table lacks {field}:\n{text}");
    }
    for target in ["P2 <= 2 s", "P3 <= 30 ns", "P5 >= 3 M/s", "P5 >= 4 M/s"] {
        assert!(text.contains(target), "the table lacks {target}:\n{text}");
    }
    for line in text.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert!(
            !words.contains(&"pass") && !words.contains(&"FAIL") && !words.contains(&"verdict"),
            "--quick prints a verdict: {line}"
        );
    }
    assert!(text.contains("no verdicts"), "{text}");
}

#[test]
fn zero_repetitions_is_an_input_error() {
    let out = bench(&["--json", "--repetitions", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("--repetitions") && err.contains("at least 1"),
        "{err}"
    );
}
