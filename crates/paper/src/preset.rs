//! An experiment of model.md §6 as commented TOML, in exactly the format that `cargo xtask run
//! --config` reads, so that a user starts from a preset and edits it (model.md §7): what `cargo
//! xtask preset NAME` prints.
//!
//! The TOML is commented: a block at the top says how to use the file, each table opens with a
//! line on what it holds, and every key has a comment above it with its meaning and its allowed
//! values or range (the ranges that `ExperimentConfig::check` and the plants' checks enforce).
//! Keys that are optional and absent from the preset (the offline `transitions` file, the
//! mountain car's `integrator`) are shown as commented-out lines with their own comments.
//! Comments change nothing: the commented text parses back to the same configuration.

use fqi::ExperimentConfig;

use crate::PaperError;

/// The commented TOML text of the preset `name` (one of [`fqi::PRESET_NAMES`]): the format that
/// [`ExperimentConfig::from_toml`] reads, with the comments described in the module docs.
///
/// # Errors
/// [`PaperError::Input`] for an unknown preset name.
pub fn preset_toml(name: &str) -> Result<String, PaperError> {
    let preset = ExperimentConfig::preset(name).map_err(PaperError::input)?;
    let text = preset
        .to_toml()
        .map_err(|e| PaperError::failed(e.to_string()))?;
    Ok(commented(name, &text))
}

/// The comments, by table: a line `[table]` opens a table (`[]` the top level, `[plant.<name>]` a
/// plant's parameters), a line `key` one of its keys, and the lines indented by two spaces below
/// either are its comment.
const COMMENTS: &str = r#"
[]
id
  The experiment's name, used in result paths (OUT/results/<id>/...): ASCII letters, digits,
  `-`, `_` and `.`, not starting with `.`.
runs
  Runs per learner, each with its own exploration seed: an integer in [1, 4294967295].
transitions
  Offline mode: a transition file (.fqt or .csv; a relative path is read from this file's
  folder) whose transitions form F before the first round (the plant, state dimension and
  number of actions must match [plant]; checked before any run starts). With
  `episodes_per_round = 0` FQI iterates on that fixed set; evaluation still runs on the plant.
[seed]
  The seeds (model.md §5): every random stream derives from them.
master
  The master seed: an integer in [0, 18446744073709551615] (the paper's experiments: 2007).
key
  The seed key (a non-empty string): the experiment's id, or another experiment's id to share
  its exploration, test starts and runs.
[fqi]
  The algorithm (the paper's Fig. 1): rounds of exploration, each followed by iterations of
  fitted Q iteration, and the evaluation of the greedy policy on test episodes.
rounds
  Rounds of the main loop (explore, then infer): an integer in [1, 4294967295].
episodes_per_round
  New exploration episodes per round: an integer in [1, 4294967295], or 0 with a
  `transitions` file (pure batch mode).
iterations_per_round
  Iterations N of the inference loop per round: an integer >= 1, with rounds ×
  iterations_per_round at most 4294967295.
epsilon
  Exploration rate ε of the ε-greedy episodes, in [0, 1] (1: pure random exploration).
discount
  Discount γ, in [0, 1) (the paper: 0.98).
n_duplicates
  Copies of each transition in the training set TF: an integer in [1, 4294967295]
  (the paper: 10).
order
  Presentation order of TF: "sweeps" (n_duplicates passes over the transitions in
  collection order, the paper's), "consecutive" (each transition n_duplicates times in a
  row) or "shuffled" (one seeded shuffle of TF per iteration).
eval_every
  Evaluate the greedy policy every this many iterations, and after the last: an integer in
  [1, 4294967295].
n_eval_episodes
  Test episodes per evaluation, from start states drawn once per experiment: an integer in
  [0, 1000000] (0: no evaluation; the paper: 1000).
max_steps_learn
  Step limit of an exploration episode (then truncated): an integer in [1, 4294967295].
max_steps_test
  Step limit of a test episode (then counted as a failure): an integer in [1, 4294967295].
[fqi.score]
  Ernst et al.'s score J (model.md §5.12): the test starts are a grid over the plant's state
  box instead of draws, and every evaluation also records J, the mean discounted return of
  the greedy policy from them. Absent: the test starts are draws.
grid
  Points of the grid per state dimension, the ends of the box included: an integer >= 2
  (Ernst et al.: 17). n_eval_episodes must be the grid's size, grid ^ (state dimension).
[plant]
  The plant and its parameters; `name` selects the plant, and the other keys are that
  plant's parameters (every number must be finite).
name
  The plant: "mountain-car" (state x, ẋ; 2 actions) or "acrobot" (state θ₁, θ₂, θ̇₁, θ̇₂;
  3 actions).
[plant.mountain-car]
mass
  The car's mass m, > 0 (the paper: 1).
gravity
  The gravitational acceleration g, >= 0 (the paper: 9.81).
forces
  The force of each action, [action 0, action 1] (the paper: [-4, 4]).
dt
  The control step in seconds, > 0 (the paper: 0.1).
n_substeps
  Equal RK4 sub-steps per control step: an integer in [1, 10000] (default 20).
x_limit
  Position bound, > 0: |x| above it is a failure (the paper: 2).
velocity_limit
  Velocity bound, > 0: |ẋ| above it is a failure (the paper: 5).
goal_x
  The goal: x at or above it, in (-x_limit, x_limit] (the paper: 1).
start_x
  Start positions are drawn uniformly from [lo, hi] with ẋ = 0; -x_limit <= lo <= hi <=
  x_limit (the paper: [-0.5, 0.5]).
integrator
  How RK4 treats the jump of the dynamics at x = 0: "split-at-zero" (the default: each
  sub-step is split where it crosses x = 0) or "plain-rk4" (no split, for the ablation).
right_edge
  What a position beyond x_limit on the right is: "failure" (the default, the paper's) or
  "goal" (Ernst et al.'s: x > x_limit is the goal; goal_x must then equal x_limit).
[plant.rewards]
  The reward of a transition by its status (model.md §1.7); absent: the paper's (-1 per
  step, 0 at the goal, -1000 at a failure).
continuing
  The reward of a step that does not end the episode (Ernst et al.: 0).
goal
  The reward of the step that reaches the goal (Ernst et al.: 1).
failure
  The reward of the step that fails (Ernst et al.: -1).
[plant.acrobot]
m1
  The mass of link 1, > 0 (the paper: 1).
m2
  The mass of link 2, > 0 (the paper: 1).
l1
  The length of link 1, > 0 (the paper: 1).
l2
  The length of link 2, > 0 (the paper: 1); it enters only the goal test.
lc1
  From the pivot to link 1's centre of mass, > 0 (the paper: 0.5).
lc2
  From the joint to link 2's centre of mass, > 0 (the paper: 0.5).
i1
  The moment of inertia of link 1, > 0 (the paper: 1).
i2
  The moment of inertia of link 2, > 0 (the paper: 1).
gravity
  The gravitational acceleration g, >= 0 (the paper: 9.8).
torques
  The torque of each action at the second joint, [action 0, 1, 2] (the paper: [-1, 0, 1]).
dt
  The control step in seconds, > 0 (the paper: 0.2).
n_substeps
  Equal RK4 sub-steps per control step: an integer in [1, 10000] (default 1, as Gymnasium).
max_theta1dot
  The bound on |θ̇₁|, > 0 (the paper: 4π).
max_theta2dot
  The bound on |θ̇₂|, > 0 (the paper: 9π).
velocity_limit
  At a velocity bound: "terminate" (a failure, the paper's) or "clip" (clip the velocity
  and go on, Gymnasium's).
redraw_goal_starts
  true: draw start states that are already goal states again; false (the paper's): about a
  third of the starts are goal states, and a test episode from one is a success in 0 steps.
[tiles]
  The tile-coding layout (model.md §3) over the plant's state box, one cell per action.
n_grids
  Overlapping grids m: every input activates exactly this many features; an integer >= 1
  (the paper: 10 for the mountain car, 20 for the acrobot).
resolution
  Cells per state dimension n: an integer >= 1 (the paper: 10). The layout must have at most
  4294967295 features (n_grids × (n + 1) per bounded dimension × n per angle × actions).
offsets
  How the grids are shifted against each other: "displacement" (the first odd integers
  coprime with n_grids, the default), "uniform" (along the diagonal, Albus's CMAC) or
  "random" (seeded from [seed]).
[learners]
  The learners to compare, one [[learners]] table each (at least one; their names, the kind
  with `-reset` for weight reset, must differ). Every learner gets `runs` runs.
kind
  "cmac" (the LMS CMAC, the paper's rule (2)), "acmac" (the averager A-CMAC, rule (4)),
  "aecmac" (the A-CMAC rule with α = 1/|TF|), "aecmac-exact" (every weight the exact
  mean of its targets, an extension), or a tree ensemble per action (model.md §5.11):
  "extra-trees", "totally-randomized-trees" or "tree-bagging", with a [learners.trees]
  table.
alpha
  Learning rate α, in (0, 1] (the paper: 0.01); checked for every kind, but "aecmac" uses
  1/|TF|, and "aecmac-exact" and the trees no rate.
lms_step
  The LMS step ("cmac" only): "per-weight" (each active weight moves by α·e, the paper's
  rule (2)) or "normalized" (by α·e/n_grids, the usual tile-coding convention).
weight_reset
  true: start every iteration from zero weights (the paper's last experiment, learner name
  `<kind>-reset`); false: from the previous iteration's weights. False for the trees.
[learners.trees]
  The settings of a tree learner (required for one, absent for the CMACs).
n_trees
  Trees per ensemble M: an integer >= 1 (Ernst et al.: 50).
k
  Attributes tried at each split K (Extra-Trees only): an integer in [1, state dimension]
  (Ernst et al.: all of them, 2 on the car).
n_min
  The smallest node that is split: an integer >= 2 (Ernst et al.: 2, fully grown trees).
frozen
  true: keep each ensemble's structure while the set stays the same, and refit only its
  leaves (Ernst et al.'s averager for totally randomized trees; a name of another kind gets
  `-frozen`); false: grow anew at every iteration (totally randomized trees: `-regrown`).
"#;

/// Optional keys that a preset leaves out, shown as commented-out lines: (table, key, example
/// line). Each is printed with its comment from [`COMMENTS`] where its table's keys end.
const OPTIONAL: &[(&str, &str, &str)] = &[
    ("", "transitions", "transitions = \"my-transitions.fqt\""),
    (
        "plant.mountain-car",
        "integrator",
        "integrator = \"split-at-zero\"",
    ),
];

fn comment_lines(out: &mut String, text: &str) {
    for line in text.lines() {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
}

/// The comment of `key` in `table` (`""`: the table's own), from [`COMMENTS`].
fn key_comment(table: &str, key: &str) -> Option<String> {
    let (mut in_table, mut heading) = (false, "");
    let mut comment: Option<String> = None;
    for line in COMMENTS.lines() {
        if let Some(text) = line.strip_prefix("  ") {
            if in_table && heading == key {
                let comment = comment.get_or_insert_with(String::new);
                comment.push_str(text);
                comment.push('\n');
            }
        } else if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            (in_table, heading) = (name == table, "");
        } else {
            heading = line;
        }
    }
    comment
}

/// The key of a `key = value` line, if it is one.
fn key_of(line: &str) -> Option<&str> {
    let (key, _) = line.split_once(" = ")?;
    let key = key.trim();
    (!key.is_empty() && key.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')).then_some(key)
}

/// The table name of a header line (`[fqi]`, `[[learners]]`), if it is one.
fn header_of(line: &str) -> Option<&str> {
    let inner = line.strip_prefix('[')?.strip_suffix(']')?;
    Some(inner.trim_start_matches('[').trim_end_matches(']'))
}

/// `text` (the preset's TOML) with its comments. Lines are copied unchanged, so the result parses
/// to what `text` parses to.
fn commented(name: &str, text: &str) -> String {
    let mut out = String::new();
    comment_lines(
        &mut out,
        &format!(
            "The experiment `{name}` {} (model.md §6), as `cargo xtask run --config FILE` reads\n\
             it: edit it, then run it. Unknown keys are rejected, and every value is checked against\n\
             the range given in its comment. Optional keys are shown commented out.",
            if name.starts_with("ernst-car") {
                "of Ernst et al.'s car on the hill"
            } else {
                "of the paper"
            }
        ),
    );
    out.push('\n');
    // The table whose keys are being copied, with `plant.<name>` once the plant is known.
    let mut table = String::new();
    let mut seen_tables = std::collections::BTreeSet::new();
    let mut present: Vec<(String, String)> = Vec::new();
    let optional_block = |out: &mut String, table: &str, present: &[(String, String)]| {
        for (t, key, example) in OPTIONAL {
            if *t == table && !present.iter().any(|(pt, pk)| pt == t && pk == key) {
                out.push('\n');
                // A key without a comment gets none (an empty text has no lines).
                comment_lines(out, &key_comment(t, key).unwrap_or_default());
                comment_lines(out, example);
            }
        }
    };
    for line in text.lines() {
        if let Some(header) = header_of(line) {
            optional_block(&mut out, &table, &present);
            if !out.ends_with("\n\n") {
                out.push('\n');
            }
            if seen_tables.insert(header.to_owned()) {
                comment_lines(&mut out, &key_comment(header, "").unwrap_or_default());
            }
            table = header.to_owned();
        } else if line.trim().is_empty() {
            continue;
        } else if let Some(key) = key_of(line) {
            let first_learner = !table.starts_with("learners")
                || !present.iter().any(|(t, k)| *t == table && k == key);
            if first_learner {
                comment_lines(&mut out, &key_comment(&table, key).unwrap_or_default());
            }
            present.push((table.clone(), key.to_owned()));
            if table == "plant" && key == "name" {
                let plant = line
                    .split_once(" = ")
                    .map_or("", |(_, v)| v.trim().trim_matches('"'));
                table = format!("plant.{plant}");
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    optional_block(&mut out, &table, &present);
    out
}

#[cfg(test)]
mod tests {
    use fqi::PRESET_NAMES;

    use super::*;

    /// The paper's presets and Ernst et al.'s.
    fn all_presets() -> impl Iterator<Item = &'static str> {
        PRESET_NAMES
            .into_iter()
            .chain(crate::experiments::ERNST_CAR)
    }

    #[test]
    fn every_preset_prints_what_run_reads() {
        for name in all_presets() {
            let text = preset_toml(name).unwrap();
            let back = ExperimentConfig::from_toml(&text).unwrap();
            assert_eq!(back, ExperimentConfig::preset(name).unwrap(), "{name}");
            assert!(back.check().is_ok(), "{name}");
        }
        assert!(matches!(preset_toml("mc-51"), Err(PaperError::Input(_))));
    }

    /// Every key line is preceded by a comment line (for the learners: the first table's), and
    /// every table header by a comment or a key's line.
    #[test]
    fn every_key_has_a_comment() {
        for name in all_presets() {
            let text = preset_toml(name).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            let mut learner_tables = 0;
            for (i, line) in lines.iter().enumerate() {
                if *line == "[[learners]]" {
                    learner_tables += 1;
                }
                if key_of(line).is_none() || line.starts_with('#') {
                    continue;
                }
                if learner_tables > 1 {
                    continue;
                }
                assert!(
                    i > 0 && lines[i - 1].starts_with("# "),
                    "{name}: no comment above `{line}`:\n{text}"
                );
            }
            for header in ["[seed]", "[fqi]", "[plant]", "[tiles]", "[[learners]]"] {
                let i = lines.iter().position(|l| *l == header).unwrap();
                assert!(lines[i - 1].starts_with("# "), "{name}: {header}");
            }
        }
    }

    /// The serde names of the values of an enum field, read through the configuration itself.
    fn names<T: serde::Serialize>(values: &[T]) -> Vec<String> {
        values
            .iter()
            .map(|v| {
                serde_json::to_value(v)
                    .unwrap()
                    .as_str()
                    .unwrap()
                    .to_owned()
            })
            .collect()
    }

    #[track_caller]
    fn check_lists(table: &str, key: &str, values: &[String]) {
        let comment = key_comment(table, key).unwrap();
        for v in values {
            assert!(
                comment.contains(&format!("\"{v}\"")),
                "the comment of {table}.{key} lacks \"{v}\": {comment}"
            );
        }
    }

    /// The comments of the enum fields list every value that serde accepts (taken from the types,
    /// so that a new variant without a comment fails here).
    #[test]
    fn enum_comments_list_every_value() {
        use fqi::{LearnerKind, LmsStep, Offsets, Order};
        check_lists(
            "fqi",
            "order",
            &names(&[Order::Sweeps, Order::Consecutive, Order::Shuffled]),
        );
        check_lists(
            "tiles",
            "offsets",
            &names(&[Offsets::Displacement, Offsets::Uniform, Offsets::Random]),
        );
        check_lists(
            "learners",
            "kind",
            &names(&[
                LearnerKind::Cmac,
                LearnerKind::ACmac,
                LearnerKind::AeCmac,
                LearnerKind::AeCmacExact,
            ]),
        );
        check_lists(
            "learners",
            "lms_step",
            &names(&[LmsStep::PerWeight, LmsStep::Normalized]),
        );
        check_lists(
            "plant.acrobot",
            "velocity_limit",
            &names(&[
                fqi_plants::VelocityLimit::Terminate,
                fqi_plants::VelocityLimit::Clip,
            ]),
        );
        check_lists(
            "plant.mountain-car",
            "integrator",
            &names(&[
                fqi_plants::Integrator::SplitAtZero,
                fqi_plants::Integrator::PlainRk4,
            ]),
        );
        check_lists(
            "plant",
            "name",
            &["mountain-car".to_owned(), "acrobot".to_owned()],
        );
    }

    /// The commented-out optional keys parse when a user removes the `# `: `transitions` is
    /// read as the offline file and `integrator` as the mountain car's.
    #[test]
    fn optional_keys_parse_when_uncommented() {
        let text = preset_toml("mc-50").unwrap();
        for (_, _, example) in OPTIONAL {
            assert!(text.contains(&format!("# {example}\n")), "{example}");
        }
        let uncommented: String = text
            .lines()
            .map(|l| {
                let bare = l.strip_prefix("# ").unwrap_or(l);
                if OPTIONAL.iter().any(|(_, _, e)| *e == bare) {
                    bare
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let back = ExperimentConfig::from_toml(&uncommented).unwrap();
        assert_eq!(
            back.transitions.as_deref(),
            Some(std::path::Path::new("my-transitions.fqt"))
        );
        assert_eq!(back.plant, ExperimentConfig::mc_50().plant);
        assert!(!preset_toml("acrobot").unwrap().contains("# integrator ="));
    }
}
