//! Configuration errors: each names its field and the allowed range.

use fqi::{ExperimentConfig, FqiError};

/// Edits the `mc-50` preset's TOML with `edit` and expects an error whose message contains every
/// one of `expected`.
#[track_caller]
fn check_error(edit: impl FnOnce(String) -> String, expected: &[&str]) {
    let text = edit(ExperimentConfig::mc_50().to_toml().unwrap());
    let err = ExperimentConfig::from_toml(&text)
        .and_then(|c| c.check().map(|_| ()))
        .expect_err("the edited configuration should be rejected");
    let message = err.to_string();
    for e in expected {
        assert!(message.contains(e), "`{message}` should contain `{e}`");
    }
}

fn replace(key: &str, value: &str) -> impl FnOnce(String) -> String {
    let key = key.to_owned();
    let value = value.to_owned();
    move |text| {
        let mut found = false;
        let out: Vec<String> = text
            .lines()
            .map(|line| {
                if !found && line.starts_with(&format!("{key} =")) {
                    found = true;
                    format!("{key} = {value}")
                } else {
                    line.to_owned()
                }
            })
            .collect();
        assert!(found, "no line `{key} = …` in\n{text}");
        out.join("\n")
    }
}

#[test]
fn unknown_field() {
    check_error(
        |t| t.replacen("discount = ", "dicsount = 0.5\ndiscount = ", 1),
        &["dicsount"],
    );
    check_error(|t| format!("colour = \"red\"\n{t}"), &["colour"]);
    check_error(
        |t| t.replacen("n_grids = ", "n_grid = 3\nn_grids = ", 1),
        &["n_grid"],
    );
}

#[test]
fn discount_one() {
    check_error(replace("discount", "1.0"), &["fqi.discount", "[0, 1)", "1"]);
    check_error(replace("discount", "-0.1"), &["fqi.discount", "[0, 1)"]);
    check_error(replace("discount", "nan"), &["fqi.discount"]);
}

#[test]
fn alpha_zero() {
    check_error(
        replace("alpha", "0.0"),
        &["learners[0].alpha", "(0, 1]", "0"],
    );
    check_error(replace("alpha", "1.5"), &["learners[0].alpha", "(0, 1]"]);
}

#[test]
fn zero_grids() {
    check_error(
        replace("n_grids", "0"),
        &["tiles.n_grids", "at least 1", "0"],
    );
    check_error(
        replace("resolution", "0"),
        &["tiles.resolution", "at least 1"],
    );
}

#[test]
fn epsilon_above_one() {
    check_error(replace("epsilon", "1.5"), &["fqi.epsilon", "[0, 1]", "1.5"]);
}

#[test]
fn negative_episodes() {
    check_error(
        replace("episodes_per_round", "-5"),
        &["fqi.episodes_per_round", "at least 0", "-5"],
    );
    // Without a transition file, F would stay empty.
    check_error(
        replace("episodes_per_round", "0"),
        &[
            "fqi.episodes_per_round",
            "at least 1 without a transition file",
        ],
    );
}

#[test]
fn other_counts() {
    for (key, field) in [
        ("rounds", "fqi.rounds"),
        ("iterations_per_round", "fqi.iterations_per_round"),
        ("n_duplicates", "fqi.n_duplicates"),
        ("eval_every", "fqi.eval_every"),
        ("max_steps_learn", "fqi.max_steps_learn"),
        ("max_steps_test", "fqi.max_steps_test"),
        ("runs", "runs"),
        ("n_substeps", "plant.n_substeps"),
    ] {
        check_error(replace(key, "0"), &[field, "at least 1"]);
    }
    check_error(
        replace("n_eval_episodes", "-1"),
        &["fqi.n_eval_episodes", "at least 0"],
    );
}

#[test]
fn learners() {
    check_error(
        |t| {
            let cut = t.find("[[learners]]").unwrap();
            format!("learners = []\n{}", &t[..cut])
        },
        &["learners", "at least one"],
    );
    // Two learners with the same name would write to the same result files.
    let mut e = ExperimentConfig::mc_50();
    e.learners.push(e.learners[1].clone());
    let err = e.check().unwrap_err();
    assert!(matches!(err, FqiError::OutOfRange { ref field, .. } if field == "learners[4]"));
    check_error(
        replace("kind", "\"tree\""),
        &["unknown variant `tree`", "cmac"],
    );
}

#[test]
fn valid_presets_pass() {
    for name in fqi::PRESET_NAMES {
        let e = ExperimentConfig::preset(name).unwrap().check().unwrap();
        assert_eq!(e.id(), name);
        assert_eq!(e.run_configs().len(), e.config().learners.len());
    }
    let err = ExperimentConfig::preset("mc-51").unwrap_err().to_string();
    assert!(
        err.contains("mc-51") && err.contains("acrobot-large"),
        "{err}"
    );
}
