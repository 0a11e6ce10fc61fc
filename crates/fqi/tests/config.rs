//! Configuration errors (model.md §9 R2): every field of the experiment configuration, out of range
//! or of the wrong type, and an unknown field at every table level, gives an error that names the
//! field and states what is allowed. The table of rows is checked to cover every key that the
//! printed presets hold, so a new field without a row fails `every_printed_key_has_a_row`.

use std::collections::BTreeSet;

use fqi::{ExperimentConfig, FqiError};

/// One edit of a preset's TOML text.
#[derive(Debug, Clone, Copy)]
enum Edit {
    /// Replace the value of the line `key = …` of a field given as a dotted path (`fqi.discount`,
    /// `plant.forces`, `learners.alpha` for the first `[[learners]]`, `runs` at the top).
    Set(&'static str, &'static str),
    /// Insert a line right after the header of a table (`""` for the top level, `seed`,
    /// `learners` for the first `[[learners]]`).
    Insert(&'static str, &'static str),
}

use Edit::{Insert, Set};

/// The table of a line: `""` before the first header, else the header's name; `[[learners]]`
/// tables count from 0.
fn section_of(header: &str) -> Option<&str> {
    let h = header.trim();
    h.strip_prefix("[[")
        .and_then(|h| h.strip_suffix("]]"))
        .or_else(|| h.strip_prefix('[').and_then(|h| h.strip_suffix(']')))
}

/// The preset's TOML with `edit` applied; panics if the field or table is not in the text.
fn apply(text: &str, edit: Edit) -> String {
    let (section, key) = match edit {
        Set(path, _) => path.rsplit_once('.').unwrap_or(("", path)),
        Insert(section, _) => (section, ""),
    };
    let mut current = "";
    let mut done = false;
    let mut out: Vec<String> = Vec::new();
    if let Insert("", line) = edit {
        out.push(line.to_owned());
        done = true;
    }
    for line in text.lines() {
        if let Some(s) = section_of(line) {
            // Only the first table of a name (the first learner) is edited.
            current = if out.iter().any(|l| l.trim() == line.trim()) {
                "\u{0}"
            } else {
                s
            };
            out.push(line.to_owned());
            if let Insert(section, new) = edit
                && !done
                && current == section
            {
                out.push(new.to_owned());
                done = true;
            }
            continue;
        }
        if let Set(_, value) = edit
            && !done
            && current == section
            && line.starts_with(&format!("{key} ="))
        {
            out.push(format!("{key} = {value}"));
            done = true;
            continue;
        }
        out.push(line.to_owned());
    }
    assert!(done, "{edit:?} found nothing to edit in\n{text}");
    out.join("\n") + "\n"
}

fn preset_text(preset: &str) -> String {
    ExperimentConfig::preset(preset).unwrap().to_toml().unwrap()
}

/// Parses and checks `text`, expecting an error whose message holds every one of `expected`.
#[track_caller]
fn check_text_rejected(text: &str, expected: &[&str]) -> String {
    let err = ExperimentConfig::from_toml(text)
        .and_then(|c| c.check().map(|_| ()))
        .expect_err("the edited configuration should be rejected");
    let message = err.to_string();
    for e in expected {
        assert!(
            message.contains(e),
            "`{message}` should contain `{e}`\n{text}"
        );
    }
    message
}

/// Starts from `preset`'s printed TOML, applies `edit`, parses and checks, and expects an error
/// whose message holds every one of `expected` (the field's name and the allowed range).
#[track_caller]
fn check_rejected(preset: &str, edit: Edit, expected: &[&str]) {
    let text = apply(&preset_text(preset), edit);
    check_text_rejected(&text, expected);
}

const MC: &str = "mc-50";
const AC: &str = "acrobot";
const AT_MOST: &str = "at most 4294967295";

/// Every field: (preset, edit, substrings of the error). Parse errors (wrong type, negative
/// unsigned, unknown variant) name the field by the key in the quoted line or by its dotted path,
/// and the allowed type or variants; range errors by their dotted path, the range and the value.
const ROWS: &[(&str, Edit, &[&str])] = &[
    // The top level.
    (MC, Set("id", "\"\""), &["id", "non-empty name", "\"\""]),
    (
        MC,
        Set("id", "\"../../etc\""),
        &["id", "not starting with `.`", "\"../../etc\""],
    ),
    (
        MC,
        Set("id", "\"a/b\""),
        &["id", "ASCII letters, digits", "\"a/b\""],
    ),
    (MC, Set("id", "3"), &["id = 3", "expected a string"]),
    (MC, Set("runs", "0"), &["runs", "at least 1", "is 0"]),
    (MC, Set("runs", "-3"), &["runs", "at least 1", "is -3"]),
    (
        MC,
        Set("runs", "4294967296"),
        &["runs", AT_MOST, "4294967296"],
    ),
    (MC, Set("runs", "2.5"), &["runs = 2.5", "expected i64"]),
    (
        MC,
        Insert("", "transitions = 3"),
        &["transitions = 3", "expected path string"],
    ),
    (
        MC,
        Insert("", "colour = \"red\""),
        &["unknown field `colour`", "`runs`"],
    ),
    // [seed]
    (
        MC,
        Set("seed.master", "-1"),
        &["master = -1", "expected u64"],
    ),
    (
        MC,
        Set("seed.master", "1.5"),
        &["master = 1.5", "expected u64"],
    ),
    (
        MC,
        Set("seed.master", "\"2007\""),
        &["master", "expected u64"],
    ),
    (MC, Set("seed.key", "\"\""), &["seed.key", "non-empty name"]),
    (MC, Set("seed.key", "7"), &["key = 7", "expected a string"]),
    (
        MC,
        Insert("seed", "salt = 1"),
        &["unknown field `salt`", "`master` or `key`"],
    ),
    // [fqi]
    (
        MC,
        Set("fqi.rounds", "0"),
        &["fqi.rounds", "at least 1", "is 0"],
    ),
    (
        MC,
        Set("fqi.rounds", "4294967296"),
        &["fqi.rounds", AT_MOST],
    ),
    (
        MC,
        Set("fqi.rounds", "1.0"),
        &["rounds = 1.0", "expected i64"],
    ),
    (
        MC,
        Set("fqi.episodes_per_round", "-5"),
        &["fqi.episodes_per_round", "at least 0", "-5"],
    ),
    (
        MC,
        Set("fqi.episodes_per_round", "0"),
        &[
            "fqi.episodes_per_round",
            "at least 1 without a transition file",
        ],
    ),
    (
        MC,
        Set("fqi.episodes_per_round", "4294967296"),
        &["fqi.episodes_per_round", AT_MOST],
    ),
    (
        MC,
        Set("fqi.iterations_per_round", "0"),
        &["fqi.iterations_per_round", "at least 1"],
    ),
    (
        MC,
        Set("fqi.iterations_per_round", "-1"),
        &["fqi.iterations_per_round", "at least 1", "-1"],
    ),
    (
        MC,
        Set("fqi.iterations_per_round", "4294967296"),
        &["fqi.iterations_per_round", AT_MOST],
    ),
    // 6 rounds × 2³¹ iterations overflow the u32 iteration counter.
    (
        AC,
        Set("fqi.iterations_per_round", "2147483648"),
        &["fqi.iterations_per_round", "iterations in all"],
    ),
    (
        MC,
        Set("fqi.iterations_per_round", "\"500\""),
        &["iterations_per_round", "expected i64"],
    ),
    (
        MC,
        Set("fqi.epsilon", "-0.1"),
        &["fqi.epsilon", "in [0, 1]", "-0.1"],
    ),
    (
        MC,
        Set("fqi.epsilon", "1.5"),
        &["fqi.epsilon", "in [0, 1]", "1.5"],
    ),
    (
        MC,
        Set("fqi.epsilon", "nan"),
        &["fqi.epsilon", "in [0, 1]", "NaN"],
    ),
    (
        MC,
        Set("fqi.epsilon", "inf"),
        &["fqi.epsilon", "in [0, 1]", "inf"],
    ),
    (
        MC,
        Set("fqi.epsilon", "\"all\""),
        &["epsilon", "expected f64"],
    ),
    (
        MC,
        Set("fqi.discount", "1.0"),
        &["fqi.discount", "in [0, 1)", "is 1"],
    ),
    (
        MC,
        Set("fqi.discount", "-0.1"),
        &["fqi.discount", "in [0, 1)", "-0.1"],
    ),
    (
        MC,
        Set("fqi.discount", "nan"),
        &["fqi.discount", "in [0, 1)", "NaN"],
    ),
    (
        MC,
        Set("fqi.discount", "-inf"),
        &["fqi.discount", "in [0, 1)", "-inf"],
    ),
    (
        MC,
        Set("fqi.discount", "true"),
        &["discount = true", "expected f64"],
    ),
    (
        MC,
        Set("fqi.n_duplicates", "0"),
        &["fqi.n_duplicates", "at least 1"],
    ),
    (
        MC,
        Set("fqi.n_duplicates", "-10"),
        &["fqi.n_duplicates", "at least 1", "-10"],
    ),
    (
        MC,
        Set("fqi.n_duplicates", "4294967296"),
        &["fqi.n_duplicates", AT_MOST],
    ),
    (
        MC,
        Set("fqi.order", "\"random\""),
        &[
            "order",
            "unknown variant `random`",
            "`sweeps`, `consecutive`, `shuffled`",
        ],
    ),
    (
        MC,
        Set("fqi.order", "1"),
        &["order = 1", "wanted string or table"],
    ),
    (
        MC,
        Set("fqi.eval_every", "0"),
        &["fqi.eval_every", "at least 1"],
    ),
    (
        MC,
        Set("fqi.eval_every", "4294967296"),
        &["fqi.eval_every", AT_MOST],
    ),
    (
        MC,
        Set("fqi.n_eval_episodes", "-1"),
        &["fqi.n_eval_episodes", "at least 0", "-1"],
    ),
    (
        MC,
        Set("fqi.n_eval_episodes", "4294967296"),
        &["fqi.n_eval_episodes", AT_MOST],
    ),
    (
        MC,
        Set("fqi.n_eval_episodes", "4294967295"),
        &["fqi.n_eval_episodes", "at most 1000000", "4294967295"],
    ),
    (
        MC,
        Set("fqi.max_steps_learn", "0"),
        &["fqi.max_steps_learn", "at least 1"],
    ),
    (
        MC,
        Set("fqi.max_steps_learn", "4294967296"),
        &["fqi.max_steps_learn", AT_MOST],
    ),
    (
        MC,
        Set("fqi.max_steps_test", "-300"),
        &["fqi.max_steps_test", "at least 1", "-300"],
    ),
    (
        MC,
        Set("fqi.max_steps_test", "4294967296"),
        &["fqi.max_steps_test", AT_MOST],
    ),
    (
        MC,
        Insert("fqi", "gamma = 0.9"),
        &["unknown field `gamma`", "`discount`"],
    ),
    // [plant], the mountain car.
    (
        MC,
        Set("plant.name", "\"car\""),
        &[
            "unknown variant `car`",
            "`mountain-car`, `acrobot`, `custom`",
        ],
    ),
    (
        MC,
        Set("plant.name", "3"),
        &["plant.name", "`mountain-car`, `acrobot`, `custom`"],
    ),
    (
        MC,
        Set("plant.mass", "0.0"),
        &["plant.mass", "positive", "is 0"],
    ),
    (
        MC,
        Set("plant.mass", "-1.0"),
        &["plant.mass", "positive", "-1"],
    ),
    (
        MC,
        Set("plant.mass", "nan"),
        &["plant.mass", "finite", "NaN"],
    ),
    (
        MC,
        Set("plant.mass", "inf"),
        &["plant.mass", "finite", "inf"],
    ),
    (
        MC,
        Set("plant.mass", "\"heavy\""),
        &["plant.mass", "expected f64"],
    ),
    (
        MC,
        Set("plant.gravity", "nan"),
        &["plant.gravity", "finite"],
    ),
    (
        MC,
        Set("plant.gravity", "-inf"),
        &["plant.gravity", "finite", "-inf"],
    ),
    (
        MC,
        Set("plant.forces", "[nan, 4.0]"),
        &["plant.forces[0]", "finite", "NaN"],
    ),
    (
        MC,
        Set("plant.forces", "[-4.0, inf]"),
        &["plant.forces[1]", "finite", "inf"],
    ),
    (
        MC,
        Set("plant.forces", "[-4.0, 0.0, 4.0]"),
        &["plant.forces", "invalid length 3", "fewer elements"],
    ),
    (
        MC,
        Set("plant.forces", "4.0"),
        &["plant.forces", "expected an array of length 2"],
    ),
    (MC, Set("plant.dt", "0.0"), &["plant.dt", "positive"]),
    (
        MC,
        Set("plant.dt", "-0.1"),
        &["plant.dt", "positive", "-0.1"],
    ),
    (MC, Set("plant.dt", "nan"), &["plant.dt", "finite"]),
    (
        MC,
        Set("plant.n_substeps", "0"),
        &["plant.n_substeps", "at least 1", "is 0"],
    ),
    (
        MC,
        Set("plant.n_substeps", "-1"),
        &["plant.n_substeps", "-1", "expected usize"],
    ),
    (
        MC,
        Set("plant.n_substeps", "2.5"),
        &["plant.n_substeps", "expected usize"],
    ),
    (
        MC,
        Set("plant.x_limit", "0.0"),
        &["plant.x_limit", "positive"],
    ),
    (
        MC,
        Set("plant.x_limit", "inf"),
        &["plant.x_limit", "finite"],
    ),
    (
        MC,
        Set("plant.velocity_limit", "-5.0"),
        &["plant.velocity_limit", "positive", "-5"],
    ),
    (
        MC,
        Set("plant.velocity_limit", "nan"),
        &["plant.velocity_limit", "finite"],
    ),
    (
        MC,
        Set("plant.goal_x", "2.5"),
        &["plant.goal_x", "in (-2, 2]", "2.5"],
    ),
    (
        MC,
        Set("plant.goal_x", "-2.0"),
        &["plant.goal_x", "in (-2, 2]", "-2"],
    ),
    (MC, Set("plant.goal_x", "nan"), &["plant.goal_x", "finite"]),
    (
        MC,
        Set("plant.start_x", "[-3.0, 0.5]"),
        &["plant.start_x[0]", "in [-2, 2]", "-3"],
    ),
    (
        MC,
        Set("plant.start_x", "[0.5, -0.5]"),
        &["plant.start_x[1]", "in [0.5, 2]", "-0.5"],
    ),
    (
        MC,
        Set("plant.start_x", "[-0.5, inf]"),
        &["plant.start_x[1]", "finite"],
    ),
    (
        MC,
        Insert("plant", "friction = 0.1"),
        &["plant", "unknown field `friction`", "`mass`"],
    ),
    // [plant], the acrobot.
    (
        AC,
        Set("plant.name", "\"pendulum\""),
        &["unknown variant `pendulum`", "`acrobot`"],
    ),
    (AC, Set("plant.m1", "0.0"), &["plant.m1", "positive"]),
    (AC, Set("plant.m1", "nan"), &["plant.m1", "finite"]),
    (AC, Set("plant.m2", "-1.0"), &["plant.m2", "positive", "-1"]),
    (AC, Set("plant.l1", "0.0"), &["plant.l1", "positive"]),
    (AC, Set("plant.l2", "inf"), &["plant.l2", "finite"]),
    (AC, Set("plant.lc1", "0.0"), &["plant.lc1", "positive"]),
    (AC, Set("plant.lc2", "-0.5"), &["plant.lc2", "positive"]),
    (AC, Set("plant.i1", "0.0"), &["plant.i1", "positive"]),
    (AC, Set("plant.i2", "nan"), &["plant.i2", "finite"]),
    (
        AC,
        Set("plant.i2", "\"one\""),
        &["plant.i2", "expected f64"],
    ),
    (
        AC,
        Set("plant.gravity", "inf"),
        &["plant.gravity", "finite"],
    ),
    (
        AC,
        Set("plant.torques", "[nan, 0.0, 1.0]"),
        &["plant.torques[0]", "finite"],
    ),
    (
        AC,
        Set("plant.torques", "[-1.0, -inf, 1.0]"),
        &["plant.torques[1]", "finite"],
    ),
    (
        AC,
        Set("plant.torques", "[-1.0, 0.0, inf]"),
        &["plant.torques[2]", "finite"],
    ),
    (
        AC,
        Set("plant.torques", "[-1.0, 1.0]"),
        &["plant.torques", "invalid length 2", "length 3"],
    ),
    (AC, Set("plant.dt", "0.0"), &["plant.dt", "positive"]),
    (
        AC,
        Set("plant.n_substeps", "0"),
        &["plant.n_substeps", "at least 1"],
    ),
    (
        AC,
        Set("plant.n_substeps", "-2"),
        &["plant.n_substeps", "expected usize"],
    ),
    (
        AC,
        Set("plant.max_theta1dot", "0.0"),
        &["plant.max_theta1dot", "positive"],
    ),
    (
        AC,
        Set("plant.max_theta1dot", "nan"),
        &["plant.max_theta1dot", "finite"],
    ),
    (
        AC,
        Set("plant.max_theta2dot", "-1.0"),
        &["plant.max_theta2dot", "positive"],
    ),
    (
        AC,
        Set("plant.max_theta2dot", "inf"),
        &["plant.max_theta2dot", "finite"],
    ),
    (
        AC,
        Set("plant.velocity_limit", "\"bounce\""),
        &[
            "plant.velocity_limit",
            "unknown variant `bounce`",
            "`terminate` or `clip`",
        ],
    ),
    (
        AC,
        Set("plant.redraw_goal_starts", "1"),
        &["plant.redraw_goal_starts", "expected a boolean"],
    ),
    (
        AC,
        Insert("plant", "l3 = 1.0"),
        &["plant", "unknown field `l3`", "`m1`"],
    ),
    // [tiles]
    (
        MC,
        Set("tiles.n_grids", "0"),
        &["tiles.n_grids", "at least 1", "is 0"],
    ),
    (
        MC,
        Set("tiles.n_grids", "-10"),
        &["tiles.n_grids", "at least 1", "-10"],
    ),
    (
        MC,
        Set("tiles.n_grids", "4294967296"),
        &["tiles.n_grids", AT_MOST],
    ),
    // In range as a count, but the layout's features overflow the u32 feature index.
    (
        MC,
        Set("tiles.n_grids", "100000000"),
        &["tiles", "n_features", AT_MOST],
    ),
    (
        MC,
        Set("tiles.n_grids", "10.0"),
        &["n_grids = 10.0", "expected i64"],
    ),
    (
        MC,
        Set("tiles.resolution", "0"),
        &["tiles.resolution", "at least 1"],
    ),
    (
        MC,
        Set("tiles.resolution", "-1"),
        &["tiles.resolution", "at least 1", "-1"],
    ),
    (
        MC,
        Set("tiles.resolution", "4294967296"),
        &["tiles.resolution", AT_MOST],
    ),
    (
        MC,
        Set("tiles.resolution", "4294967295"),
        &["tiles", "resolution of dimension 0", "[1, 4294967294]"],
    ),
    (
        AC,
        Set("tiles.resolution", "100000"),
        &["tiles", "n_features", AT_MOST],
    ),
    (
        MC,
        Set("tiles.offsets", "\"diagonal\""),
        &[
            "offsets",
            "unknown variant `diagonal`",
            "`displacement`, `uniform`, `random`",
        ],
    ),
    (
        MC,
        Insert("tiles", "hashing = 1024"),
        &["unknown field `hashing`", "`n_grids`"],
    ),
    // [[learners]] (the first).
    (
        MC,
        Set("learners.kind", "\"tree\""),
        &["kind", "unknown variant `tree`", "`cmac`"],
    ),
    (
        MC,
        Set("learners.alpha", "0.0"),
        &["learners[0].alpha", "in (0, 1]", "is 0"],
    ),
    (
        MC,
        Set("learners.alpha", "-0.5"),
        &["learners[0].alpha", "in (0, 1]", "-0.5"],
    ),
    (
        MC,
        Set("learners.alpha", "1.5"),
        &["learners[0].alpha", "in (0, 1]", "1.5"],
    ),
    (
        MC,
        Set("learners.alpha", "nan"),
        &["learners[0].alpha", "in (0, 1]", "NaN"],
    ),
    (
        MC,
        Set("learners.alpha", "inf"),
        &["learners[0].alpha", "in (0, 1]", "inf"],
    ),
    (
        MC,
        Set("learners.lms_step", "\"global\""),
        &[
            "lms_step",
            "unknown variant `global`",
            "`per-weight` or `normalized`",
        ],
    ),
    (
        MC,
        Set("learners.weight_reset", "\"yes\""),
        &["weight_reset", "expected a boolean"],
    ),
    (
        MC,
        Insert("learners", "beta = 0.5"),
        &["unknown field `beta`", "`alpha`"],
    ),
];

#[test]
fn every_row_is_rejected_with_its_field_and_range() {
    for &(preset, edit, expected) in ROWS {
        check_rejected(preset, edit, expected);
    }
}

/// The dotted paths of the keys of `table` (`learners.alpha` for the keys of an array of
/// tables).
fn keys(prefix: &str, table: &toml::Table, out: &mut BTreeSet<String>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => keys(&path, t, out),
            toml::Value::Array(a) if a.iter().all(toml::Value::is_table) && !a.is_empty() => {
                for t in a {
                    keys(&path, t.as_table().unwrap(), out);
                }
            }
            _ => {
                out.insert(path);
            }
        }
    }
}

/// The field that a row edits (the key of an inserted line for inserts).
fn row_field(edit: Edit) -> String {
    match edit {
        Set(path, _) => path.to_owned(),
        Insert(section, line) => {
            let key = line.split(" =").next().unwrap();
            if section.is_empty() {
                key.to_owned()
            } else {
                format!("{section}.{key}")
            }
        }
    }
}

#[test]
fn every_printed_key_has_a_row() {
    for preset in [MC, AC] {
        let mut printed = ExperimentConfig::preset(preset).unwrap();
        // The optional field, printed only when set.
        printed.transitions = Some("f.fqt".into());
        let table: toml::Table = toml::from_str(&printed.to_toml().unwrap()).unwrap();
        let mut fields = BTreeSet::new();
        keys("", &table, &mut fields);
        assert!(fields.len() > 25, "{fields:?}");
        for field in &fields {
            // Plant fields need a row on a preset of the same plant; the others on any preset.
            let covered = ROWS.iter().any(|&(p, edit, _)| {
                row_field(edit) == *field && (p == preset || !field.starts_with("plant."))
            });
            assert!(covered, "{preset}: the field `{field}` has no row in ROWS");
        }
    }
}

#[test]
fn every_table_has_an_unknown_field_row() {
    for (preset, section) in [
        (MC, ""),
        (MC, "seed"),
        (MC, "fqi"),
        (MC, "plant"),
        (AC, "plant"),
        (MC, "tiles"),
        (MC, "learners"),
    ] {
        let found = ROWS.iter().any(|&(p, edit, expected)| {
            matches!(edit, Insert(s, _) if s == section)
                && p == preset
                && expected.iter().any(|e| e.starts_with("unknown field"))
        });
        assert!(
            found,
            "{preset}: no unknown-field row for table `{section}`"
        );
    }
}

#[test]
fn the_edits_change_only_their_line() {
    // The helper's own check: an edit to the first learner leaves the other three alone, and a
    // value written back unchanged gives the preset again.
    let text = preset_text(MC);
    let edited = apply(&text, Set("learners.alpha", "0.5"));
    let e = ExperimentConfig::from_toml(&edited).unwrap();
    let alphas: Vec<f64> = e.learners.iter().map(|l| l.alpha).collect();
    assert_eq!(alphas, [0.5, 0.01, 0.01, 0.01]);
    let same = apply(&text, Set("plant.gravity", "9.81"));
    assert_eq!(
        ExperimentConfig::from_toml(&same).unwrap(),
        ExperimentConfig::mc_50()
    );
    // `gravity` of the acrobot's plant, not some other `gravity`.
    let ac = apply(&preset_text(AC), Set("plant.gravity", "1.5"));
    match ExperimentConfig::from_toml(&ac).unwrap().plant {
        fqi::PlantConfig::Acrobot(p) => assert_eq!(p.gravity, 1.5),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_plant_name_is_named() {
    let text = preset_text(MC).replace("name = \"mountain-car\"\n", "");
    check_text_rejected(&text, &["missing field `name`"]);
}

#[test]
fn learners() {
    let text = preset_text(MC);
    let cut = text.find("[[learners]]").unwrap();
    check_text_rejected(
        &format!("learners = []\n{}", &text[..cut]),
        &["learners", "at least one"],
    );
    // Two learners with the same name would write to the same result files.
    let mut e = ExperimentConfig::mc_50();
    e.learners.push(e.learners[1].clone());
    let err = e.check().unwrap_err();
    assert!(matches!(err, FqiError::OutOfRange { ref field, .. } if field == "learners[4]"));
    // The second learner's alpha is named with its index.
    let mut e = ExperimentConfig::mc_50();
    e.learners[1].alpha = 2.0;
    let err = e.check().unwrap_err().to_string();
    assert!(err.contains("learners[1].alpha"), "{err}");
}

#[test]
fn valid_presets_pass() {
    for name in fqi::PRESET_NAMES {
        let text = preset_text(name);
        let e = ExperimentConfig::from_toml(&text).unwrap().check().unwrap();
        assert_eq!(e.id(), name);
        assert_eq!(e.run_configs().len(), e.config().learners.len());
    }
    let err = ExperimentConfig::preset("mc-51").unwrap_err().to_string();
    assert!(
        err.contains("mc-51") && err.contains("acrobot-large"),
        "{err}"
    );
}

#[test]
fn the_plant_table_reads_back_through_json() {
    // The plant is deserialized by hand; a run configuration read back from a result's JSON
    // gives the same plant.
    for name in [MC, AC] {
        let e = ExperimentConfig::preset(name).unwrap();
        let rc = e.run_config(e.learners[0].clone());
        let json = serde_json::to_string(&rc).unwrap();
        let back: fqi::RunConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back, rc);
    }
}
