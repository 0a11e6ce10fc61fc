//! The experiments of model.md §6 as data, and their TOML round trip.

use fqi::{ExperimentConfig, LearnerKind, PRESET_NAMES};

/// Prints `name` as TOML and parses it back.
#[track_caller]
fn check_round_trip(name: &str) {
    let preset = ExperimentConfig::preset(name).unwrap();
    let text = preset.to_toml().unwrap();
    let back = ExperimentConfig::from_toml(&text).unwrap();
    assert_eq!(
        back, preset,
        "{name} does not survive a TOML round trip:\n{text}"
    );
    // Printing again gives the same text: the format is canonical.
    assert_eq!(back.to_toml().unwrap(), text);
}

#[test]
fn round_trip() {
    for name in PRESET_NAMES {
        check_round_trip(name);
    }
}

#[test]
fn field_names_from_the_vocabulary() {
    let text = ExperimentConfig::mc_50().to_toml().unwrap();
    for key in [
        "discount = 0.98",
        "epsilon = 1.0",
        "n_grids = 10",
        "resolution = 10",
        "n_duplicates = 10",
        "iterations_per_round = 500",
        "episodes_per_round = 50",
        "name = \"mountain-car\"",
        "order = \"sweeps\"",
        "kind = \"aecmac-exact\"",
    ] {
        assert!(text.contains(key), "`{key}` missing from\n{text}");
    }
}

fn kinds(e: &ExperimentConfig) -> Vec<String> {
    e.learners.iter().map(|l| l.name()).collect()
}

#[test]
fn paper_values() {
    let all = ["cmac", "acmac", "aecmac", "aecmac-exact"];
    let mc50 = ExperimentConfig::mc_50();
    assert_eq!((mc50.fqi.rounds, mc50.fqi.episodes_per_round), (1, 50));
    assert_eq!((mc50.fqi.iterations_per_round, mc50.runs), (500, 20));
    assert_eq!((mc50.fqi.epsilon, mc50.fqi.discount), (1.0, 0.98));
    assert_eq!(
        (mc50.fqi.max_steps_learn, mc50.fqi.max_steps_test),
        (300, 300)
    );
    assert_eq!((mc50.tiles.n_grids, mc50.tiles.resolution), (10, 10));
    assert_eq!(kinds(&mc50), all);
    assert_eq!(ExperimentConfig::mc_150().fqi.episodes_per_round, 150);

    let a = ExperimentConfig::acrobot();
    assert_eq!(
        (
            a.fqi.rounds,
            a.fqi.episodes_per_round,
            a.fqi.iterations_per_round
        ),
        (6, 100, 100)
    );
    assert_eq!((a.fqi.epsilon, a.runs, a.tiles.n_grids), (0.1, 10, 20));
    assert_eq!((a.fqi.max_steps_learn, a.fqi.max_steps_test), (500, 1000));
    assert_eq!(kinds(&a), all);

    let large = ExperimentConfig::acrobot_large();
    assert_eq!((large.fqi.rounds, large.fqi.episodes_per_round), (3, 500));
    assert_eq!(
        (large.fqi.iterations_per_round, large.fqi.eval_every),
        (500, 25)
    );
    assert_eq!(kinds(&large), ["cmac", "acmac"]);

    let reset = ExperimentConfig::acrobot_reset();
    assert_eq!(kinds(&reset), ["cmac-reset", "acmac"]);
    assert_eq!(reset.seed.key, "acrobot");
}

#[test]
fn acrobot_reset_shares_acrobots_acmac_runs() {
    let acrobot = ExperimentConfig::acrobot();
    let reset = ExperimentConfig::acrobot_reset();
    let acmac = |e: &ExperimentConfig| {
        let l = e
            .learners
            .iter()
            .find(|l| l.kind == LearnerKind::ACmac)
            .unwrap();
        e.run_config(l.clone())
    };
    assert_eq!(acmac(&acrobot), acmac(&reset));
    for run in 0..10 {
        assert_eq!(
            fqi::config_hash(&acmac(&acrobot), None, run),
            fqi::config_hash(&acmac(&reset), None, run)
        );
    }
    // The CMAC with weight reset is another run configuration.
    let cmac_reset = reset.run_config(reset.learners[0].clone());
    let cmac = acrobot.run_config(acrobot.learners[0].clone());
    assert_ne!(
        fqi::config_hash(&cmac, None, 0),
        fqi::config_hash(&cmac_reset, None, 0)
    );
}
