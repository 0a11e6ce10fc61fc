//! The printed table: each figure with its model.md §8 target and verdict.

use super::Figures;

/// How a figure compares with its target.
#[derive(Debug, Clone, Copy)]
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

/// The figures of the mc-150 runs (P2): name, unit (`s`, `steps`, `ns`, `/s`), target and the
/// label of the target column.
const RUNS: [(&str, &str, Target, &str); 6] = [
    (
        "mc150_cmac_run_seconds",
        "s",
        Target::AtMost(2.0),
        "P2 <= 2 s",
    ),
    (
        "mc150_cmac_inference_seconds",
        "s",
        Target::None,
        "(no evaluation)",
    ),
    ("mc150_acmac_run_seconds", "s", Target::None, "(A-CMAC)"),
    (
        "mc150_cmac_test_steps_at_most",
        "steps",
        Target::None,
        "(model.md §8: about 5 M)",
    ),
    (
        "mc150_acmac_test_steps_at_most",
        "steps",
        Target::None,
        "(model.md §8: about 5 M)",
    ),
    (
        "mc150_cmac_test_steps_stepped",
        "steps",
        Target::None,
        "(the rest replayed)",
    ),
];

/// The learner figures of each problem ([`PROBLEMS`]), as `<stem>_<problem>`, in the order of
/// [`super::LearnerFigures`].
pub(super) const LEARNER_STEMS: [&str; 6] = [
    "lms_ns_per_pattern",
    "acmac_ns_per_pattern",
    "target_ns_per_transition",
    "reference_lms_ns_per_pattern",
    "reference_target_ns_per_transition",
    "lms_bound_ns_per_pattern",
];

/// The learner problems: the acrobot's random and swinging episodes, and the mountain car.
const PROBLEMS: [&str; 3] = ["acrobot", "acrobot_swing", "mountain_car"];

/// The encoder and plant figures, as [`RUNS`].
const STEPS: [(&str, &str, Target, &str); 5] = [
    (
        "tile_encode_ns_acrobot",
        "ns",
        Target::AtMost(40.0),
        "<= 40 ns",
    ),
    ("tile_encode_ns_mountain_car", "ns", Target::None, "-"),
    (
        "acrobot_steps_per_second",
        "/s",
        Target::AtLeast(3e6),
        "P5 >= 3 M/s",
    ),
    (
        "mountain_car_steps_per_second",
        "/s",
        Target::AtLeast(1e6),
        "P5 >= 1 M/s",
    ),
    (
        "mountain_car_batched_steps_per_second",
        "/s",
        Target::AtLeast(4e6),
        "P5 >= 4 M/s",
    ),
];

/// The tree figure: one Extra-Trees fitted Q iteration on Ernst et al.'s car, on one core.
const TREES: [(&str, &str, Target, &str); 1] = [(
    "extra_trees_iteration_seconds",
    "s",
    Target::AtMost(0.5),
    "P6 <= 0.5 s, 1 core",
)];

/// Every figure in JSON and table order, as [`RUNS`]: P3 applies to the fast LMS fit and target
/// pass at acrobot size; the plain rules' passes are the reference beside them.
pub(super) fn figures() -> Vec<(String, &'static str, Target, &'static str)> {
    let learners = PROBLEMS.iter().flat_map(|problem| {
        LEARNER_STEMS.iter().enumerate().map(move |(i, stem)| {
            let (target, label) = match i {
                0 | 2 if *problem != "mountain_car" => (P3, "P3 <= 30 ns"),
                3 | 4 => (Target::None, "(plain loop)"),
                5 => (Target::None, "(no dependency)"),
                _ => (Target::None, "-"),
            };
            (format!("{stem}_{problem}"), "ns", target, label)
        })
    });
    let row =
        |&(name, unit, target, label): &(&str, _, _, _)| (name.to_owned(), unit, target, label);
    RUNS.iter()
        .map(row)
        .chain(learners)
        .chain(STEPS.iter().chain(&TREES).map(row))
        .collect()
}

/// P3's target of the learner passes at acrobot size.
const P3: Target = Target::AtMost(30.0);

/// The table of the figures, each with its model.md §8 target and, in the full bench, its verdict.
/// `--quick` prints no verdicts: its reduced sizes and 5 ms repetitions measure the plumbing, and
/// under load its figures swing widely from run to run, so a pass or a fail would say nothing.
pub(super) fn table(f: &Figures) -> String {
    use std::fmt::Write as _;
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
        if m.quick { "" } else { " verdict" }
    );
    for (name, unit, target, label) in figures() {
        let value = f.get(&name);
        let (value, verdict) = (format_value(value, unit), verdict(m.quick, value, target));
        let line = format!("{name:<50} {value:>14}  {label:<20} {verdict}");
        let _ = writeln!(s, "{}", line.trim_end());
    }
    let ratio = |reference: &str, fast: &str, problem: &str| {
        f.get(&format!("{reference}_{problem}")) / f.get(&format!("{fast}_{problem}"))
    };
    // The plain rules' LMS fit and target pass against the fast ones (LEARNER_STEMS 3 and 0, 4
    // and 2).
    // And the fast LMS fit against its bound without the dependency (0 and 5).
    let [lms, targets, bound] = [(3, 0), (4, 2), (0, 5)]
        .map(|(plain, fast)| PROBLEMS.map(|p| ratio(LEARNER_STEMS[plain], LEARNER_STEMS[fast], p)));
    let _ = writeln!(
        s,
        "\nratios in this run: plain/fast LMS {:.2}x (acrobot), {:.2}x (swing), {:.2}x (mountain car); \
         plain/fast targets {:.2}x, {:.2}x, {:.2}x; fast LMS/its bound {:.2}x, {:.2}x, {:.2}x; \
         mountain car batched/one-at-a-time {:.2}x",
        lms[0],
        lms[1],
        lms[2],
        targets[0],
        targets[1],
        targets[2],
        bound[0],
        bound[1],
        bound[2],
        f.get("mountain_car_batched_steps_per_second") / f.get("mountain_car_steps_per_second"),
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
