//! The printed table: each figure with its model.md §8 target and verdict.

use super::Figures;

/// How a figure compares with its target.
#[derive(Clone, Copy)]
pub(super) enum Target {
    /// At most this much.
    AtMost(f64),
    /// At least this much.
    AtLeast(f64),
    /// No target (a figure for a ratio or for information).
    None,
}

/// The verdict on a figure against its target: none with `--quick` or without a target.
pub(super) fn verdict(quick: bool, value: f64, target: Target) -> &'static str {
    match target {
        _ if quick => "",
        Target::AtMost(t) if value <= t => "pass",
        Target::AtLeast(t) if value >= t => "pass",
        Target::None => "",
        _ => "FAIL",
    }
}

/// The table of the figures, each with its model.md §8 target and, in the full bench, its verdict.
/// `--quick` prints no verdicts: its reduced sizes and 5 ms repetitions measure the plumbing, and
/// under load its figures swing widely from run to run, so a pass or a fail would say nothing.
pub(super) fn table(f: &Figures) -> String {
    use std::fmt::Write as _;
    let p3 = Target::AtMost(30.0);
    let quick = f.method.quick;
    let mut rows: Vec<(&str, String, &str, &str)> = Vec::new();
    let mut row = |name, value: f64, unit, target, label| {
        let verdict = verdict(quick, value, target);
        rows.push((name, format_value(value, unit), label, verdict));
    };
    row(
        "mc150_cmac_run_seconds",
        f.mc150_cmac_run_seconds,
        "s",
        Target::AtMost(2.0),
        "P2 <= 2 s",
    );
    row(
        "mc150_cmac_inference_seconds",
        f.mc150_cmac_inference_seconds,
        "s",
        Target::None,
        "(no evaluation)",
    );
    row(
        "mc150_acmac_run_seconds",
        f.mc150_acmac_run_seconds,
        "s",
        Target::None,
        "(A-CMAC)",
    );
    row(
        "mc150_cmac_test_steps_at_most",
        f.mc150_cmac_test_steps_at_most,
        "steps",
        Target::None,
        "(model.md §8: about 5 M)",
    );
    row(
        "mc150_acmac_test_steps_at_most",
        f.mc150_acmac_test_steps_at_most,
        "steps",
        Target::None,
        "(model.md §8: about 5 M)",
    );
    row(
        "mc150_cmac_test_steps_stepped",
        f.mc150_cmac_test_steps_stepped,
        "steps",
        Target::None,
        "(the rest replayed)",
    );
    row(
        "lms_ns_per_pattern_acrobot",
        f.lms_ns_per_pattern_acrobot,
        "ns",
        p3,
        "P3 <= 30 ns",
    );
    row(
        "acmac_ns_per_pattern_acrobot",
        f.acmac_ns_per_pattern_acrobot,
        "ns",
        Target::None,
        "-",
    );
    row(
        "target_ns_per_transition_acrobot",
        f.target_ns_per_transition_acrobot,
        "ns",
        p3,
        "P3 <= 30 ns",
    );
    row(
        "reference_lms_ns_per_pattern_acrobot",
        f.reference_lms_ns_per_pattern_acrobot,
        "ns",
        Target::None,
        "(plain loop)",
    );
    row(
        "reference_target_ns_per_transition_acrobot",
        f.reference_target_ns_per_transition_acrobot,
        "ns",
        Target::None,
        "(plain loop)",
    );
    row(
        "lms_ns_per_pattern_acrobot_swing",
        f.lms_ns_per_pattern_acrobot_swing,
        "ns",
        p3,
        "P3 <= 30 ns",
    );
    row(
        "acmac_ns_per_pattern_acrobot_swing",
        f.acmac_ns_per_pattern_acrobot_swing,
        "ns",
        Target::None,
        "-",
    );
    row(
        "target_ns_per_transition_acrobot_swing",
        f.target_ns_per_transition_acrobot_swing,
        "ns",
        p3,
        "P3 <= 30 ns",
    );
    row(
        "reference_lms_ns_per_pattern_acrobot_swing",
        f.reference_lms_ns_per_pattern_acrobot_swing,
        "ns",
        Target::None,
        "(plain loop)",
    );
    row(
        "reference_target_ns_per_transition_acrobot_swing",
        f.reference_target_ns_per_transition_acrobot_swing,
        "ns",
        Target::None,
        "(plain loop)",
    );
    for (name, v, label) in [
        (
            "lms_ns_per_pattern_mountain_car",
            f.lms_ns_per_pattern_mountain_car,
            "-",
        ),
        (
            "acmac_ns_per_pattern_mountain_car",
            f.acmac_ns_per_pattern_mountain_car,
            "-",
        ),
        (
            "target_ns_per_transition_mountain_car",
            f.target_ns_per_transition_mountain_car,
            "-",
        ),
        (
            "reference_lms_ns_per_pattern_mountain_car",
            f.reference_lms_ns_per_pattern_mountain_car,
            "(plain loop)",
        ),
        (
            "reference_target_ns_per_transition_mountain_car",
            f.reference_target_ns_per_transition_mountain_car,
            "(plain loop)",
        ),
    ] {
        row(name, v, "ns", Target::None, label);
    }
    row(
        "tile_encode_ns_acrobot",
        f.tile_encode_ns_acrobot,
        "ns",
        Target::AtMost(40.0),
        "<= 40 ns",
    );
    row(
        "tile_encode_ns_mountain_car",
        f.tile_encode_ns_mountain_car,
        "ns",
        Target::None,
        "-",
    );
    row(
        "acrobot_steps_per_second",
        f.acrobot_steps_per_second,
        "/s",
        Target::AtLeast(3e6),
        "P5 >= 3 M/s",
    );
    row(
        "mountain_car_steps_per_second",
        f.mountain_car_steps_per_second,
        "/s",
        Target::AtLeast(1e6),
        "P5 >= 1 M/s",
    );
    row(
        "mountain_car_batched_steps_per_second",
        f.mountain_car_batched_steps_per_second,
        "/s",
        Target::AtLeast(4e6),
        "P5 >= 4 M/s",
    );

    let mut s = String::new();
    let m = &f.method;
    let _ = writeln!(
        s,
        "machine: {} cores, {}{}",
        f.machine.cores,
        f.machine.cpu_model,
        if f.machine.avx2 { " (avx2)" } else { "" }
    );
    let _ = writeln!(
        s,
        "method: {}, median of {} repetitions of at least {} s{}",
        m.clock,
        m.repetitions,
        m.min_repetition_seconds,
        if m.quick {
            " (--quick: a smoke test, not a measurement; no verdicts, run `cargo xtask bench` \
             for them)"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "sizes: acrobot {} transitions x 20 grids, mountain car {} x 10 grids, {} duplicates; \
         mc-150 runs of {} iterations, {} test episodes per evaluation\n",
        m.acrobot_transitions,
        m.mountain_car_transitions,
        m.n_duplicates,
        m.mc150_iterations,
        m.mc150_test_episodes
    );
    let _ = writeln!(
        s,
        "{:<50} {:>14}  {:<20}{}",
        "figure",
        "measured",
        "target (model.md §8)",
        if quick { "" } else { " verdict" }
    );
    for (name, value, label, verdict) in &rows {
        let line = format!("{name:<50} {value:>14}  {label:<20} {verdict}");
        let _ = writeln!(s, "{}", line.trim_end());
    }
    let ratio = |a: f64, b: f64| a / b;
    let _ = writeln!(
        s,
        "\nratios in this run: plain/fast LMS {:.2}x (acrobot), {:.2}x (swing), {:.2}x (mountain car); \
         plain/fast targets {:.2}x, {:.2}x, {:.2}x; mountain car batched/one-at-a-time {:.2}x",
        ratio(
            f.reference_lms_ns_per_pattern_acrobot,
            f.lms_ns_per_pattern_acrobot
        ),
        ratio(
            f.reference_lms_ns_per_pattern_acrobot_swing,
            f.lms_ns_per_pattern_acrobot_swing
        ),
        ratio(
            f.reference_lms_ns_per_pattern_mountain_car,
            f.lms_ns_per_pattern_mountain_car
        ),
        ratio(
            f.reference_target_ns_per_transition_acrobot,
            f.target_ns_per_transition_acrobot
        ),
        ratio(
            f.reference_target_ns_per_transition_acrobot_swing,
            f.target_ns_per_transition_acrobot_swing
        ),
        ratio(
            f.reference_target_ns_per_transition_mountain_car,
            f.target_ns_per_transition_mountain_car
        ),
        ratio(
            f.mountain_car_batched_steps_per_second,
            f.mountain_car_steps_per_second
        ),
    );
    s
}

/// A value with its unit: ns with two decimals, seconds with three, rates in millions.
pub(super) fn format_value(v: f64, unit: &str) -> String {
    match unit {
        "/s" => format!("{:.2} M/s", v / 1e6),
        "steps" => format!("{:.2} M", v / 1e6),
        "s" => format!("{v:.3} s"),
        _ => format!("{v:.2} ns"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts_only_in_the_full_bench() {
        for (value, target, full) in [
            (28.0, Target::AtMost(30.0), "pass"),
            (31.0, Target::AtMost(30.0), "FAIL"),
            (5e6, Target::AtLeast(4e6), "pass"),
            (3e6, Target::AtLeast(4e6), "FAIL"),
            (1.0, Target::None, ""),
        ] {
            assert_eq!(verdict(false, value, target), full, "{value}");
            assert_eq!(verdict(true, value, target), "", "{value}");
        }
    }
}
