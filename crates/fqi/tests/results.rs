//! Run results as JSON: the fields of model.md §7, non-finite numbers as null.

use fqi::{EvaluationRecord, ExperimentConfig, IterationRecord, RoundRecord, RunResult};

fn sample() -> RunResult {
    let e = ExperimentConfig::mc_50();
    let config = e.run_config(e.learners[0].clone());
    RunResult {
        experiment: "mc-50".into(),
        learner: "cmac".into(),
        run: 3,
        seed: 18_446_744_073_709_551_557,
        transitions_crc32: None,
        config_hash: fqi::config_hash(&config, None, 3),
        config,
        iterations: vec![
            IterationRecord {
                n: 1,
                bellman_residual: 0.25,
            },
            IterationRecord {
                n: 2,
                bellman_residual: f64::INFINITY,
            },
        ],
        evaluations: vec![EvaluationRecord {
            n: 2,
            success_rate: 0.0,
            mean_steps_success: f64::NAN,
            mean_steps_capped: 300.0,
            goal_starts: Some(0),
            mean_steps_success_non_goal: f64::NAN,
            mean_steps_capped_non_goal: 300.0,
            mean_discounted_return: None,
        }],
        rounds: vec![RoundRecord {
            episodes: 50,
            transitions: 6200,
            goal_transitions: None,
            failure_transitions: None,
            truncated_episodes: None,
        }],
        diverged_at: Some(2),
        wall_seconds: 1.5,
    }
}

/// (preset, learner, run, quick profile, `config_hash` in the files written before the
/// transition checksum existed).
const KNOWN_HASHES: &[(&str, &str, u32, bool, &str)] = &[
    ("mc-50", "cmac", 0, false, "24b95ea4b2310291"),
    ("mc-50", "aecmac-exact", 3, false, "a9ac3dfe71308156"),
    ("acrobot", "acmac", 1, true, "1e085f8125a2c306"),
    ("acrobot-reset", "cmac-reset", 0, true, "6da69b0aadb2f3d1"),
];

#[test]
fn fields_and_nulls() {
    let json: serde_json::Value = serde_json::to_value(sample()).unwrap();
    for key in [
        "experiment",
        "learner",
        "run",
        "seed",
        "config",
        "config_hash",
        "iterations",
        "evaluations",
        "rounds",
        "diverged_at",
        "wall_seconds",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert!(json["iterations"][1]["bellman_residual"].is_null());
    assert_eq!(json["iterations"][0]["bellman_residual"], 0.25);
    assert!(json["evaluations"][0]["mean_steps_success"].is_null());
    assert_eq!(json["rounds"][0]["transitions"], 6200);
    assert_eq!(json["diverged_at"], 2);
    assert_eq!(json["config"]["fqi"]["discount"], 0.98);
}

#[test]
fn json_round_trip() {
    let text = serde_json::to_string(&sample()).unwrap();
    let back: RunResult = serde_json::from_str(&text).unwrap();
    assert!(back.iterations[1].bellman_residual.is_nan());
    assert!(back.evaluations[0].mean_steps_success.is_nan());
    assert_eq!(serde_json::to_string(&back).unwrap(), text);
}

#[test]
fn hash_is_stable_and_sensitive() {
    let e = ExperimentConfig::mc_50();
    let c = e.run_config(e.learners[1].clone());
    let h = fqi::config_hash(&c, None, 0);
    assert_eq!(h.len(), 16);
    assert_eq!(h, fqi::config_hash(&c.clone(), None, 0));
    assert_ne!(h, fqi::config_hash(&c, None, 1));
    let mut d = c.clone();
    d.fqi.discount = 0.97;
    assert_ne!(h, fqi::config_hash(&d, None, 0));
}

/// A seed above 2⁶³ (most JSON readers hold numbers as f64 or i64) is written as a decimal string
/// and read back exact; files that hold it as a bare number, as earlier files do, still read.
#[test]
fn seeds_are_exact_strings_and_old_numbers_still_read() {
    let r = sample();
    let text = serde_json::to_string(&r).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["seed"], "18446744073709551557");
    let back: RunResult = serde_json::from_str(&text).unwrap();
    assert_eq!(back.seed, 18_446_744_073_709_551_557);
    // The earlier form: a bare number, exact in serde_json's u64.
    let old = text.replace(
        "\"seed\":\"18446744073709551557\"",
        "\"seed\":18446744073709551557",
    );
    assert_ne!(old, text);
    let back: RunResult = serde_json::from_str(&old).unwrap();
    assert_eq!(back.seed, 18_446_744_073_709_551_557);
    // Neither a fraction nor a negative number is a seed.
    for bad in ["\"seed\":\"1.5\"", "\"seed\":-1", "\"seed\":\"\""] {
        let text = text.replace("\"seed\":\"18446744073709551557\"", bad);
        assert!(serde_json::from_str::<RunResult>(&text).is_err(), "{bad}");
    }
}

/// Files written before the goal-start fields existed still read, with the fields unknown.
#[test]
fn evaluations_without_goal_start_fields_still_read() {
    let old = r#"{"n":10,"success_rate":0.5,"mean_steps_success":40.0,"mean_steps_capped":170.0}"#;
    let e: EvaluationRecord = serde_json::from_str(old).unwrap();
    assert_eq!(e.goal_starts, None);
    assert!(e.mean_steps_success_non_goal.is_nan());
    assert!(e.mean_steps_capped_non_goal.is_nan());
    assert_eq!(e.mean_steps_capped, 170.0);
}

/// The hashes of the presets' run configurations are the ones every result tree written so far
/// is keyed by (values from result files of `cargo xtask reproduce --quick` and `mc-50`): a
/// configuration without a transition file must keep them.
#[test]
fn preset_hashes_are_unchanged() {
    for (preset, learner, run, quick, expected) in KNOWN_HASHES {
        let mut e = ExperimentConfig::preset(preset).unwrap();
        if *quick {
            // `reproduce --quick`'s profile (xtask's `quick`).
            e.runs = e.runs.min(2);
            e.fqi.rounds = e.fqi.rounds.min(2);
            e.fqi.episodes_per_round = (e.fqi.episodes_per_round / 10).clamp(2, 20);
            e.fqi.iterations_per_round = e.fqi.iterations_per_round.min(20);
            e.fqi.eval_every = e.fqi.eval_every.min(10);
            e.fqi.n_eval_episodes = e.fqi.n_eval_episodes.min(50);
        }
        let l = e.learners.iter().find(|l| l.name() == *learner).unwrap();
        let valid = e.run_config(l.clone()).check().unwrap();
        assert_eq!(
            valid.config_hash(*run),
            *expected,
            "{preset} {learner} {run}"
        );
        assert_eq!(fqi::config_hash(valid.config(), None, *run), *expected);
    }
}

/// The content checksum of an offline configuration enters the hash; without one it is absent.
#[test]
fn the_transition_checksum_enters_the_hash() {
    let e = ExperimentConfig::mc_50();
    let c = e.run_config(e.learners[1].clone());
    let plain = fqi::config_hash(&c, None, 0);
    let a = fqi::config_hash(&c, Some(0x1234_5678), 0);
    let b = fqi::config_hash(&c, Some(0x1234_5679), 0);
    assert_ne!(plain, a);
    assert_ne!(a, b);
    assert_ne!(a, fqi::config_hash(&c, Some(0x1234_5678), 1));
}
