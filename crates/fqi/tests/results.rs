//! Run results as JSON: the fields of SPEC §7, non-finite numbers as null.

use fqi::{EvaluationRecord, ExperimentConfig, IterationRecord, RoundRecord, RunResult};

fn sample() -> RunResult {
    let e = ExperimentConfig::mc_50();
    let config = e.run_config(e.learners[0].clone());
    RunResult {
        experiment: "mc-50".into(),
        learner: "cmac".into(),
        run: 3,
        seed: 42,
        config_hash: fqi::config_hash(&config, 3),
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
        }],
        rounds: vec![RoundRecord {
            episodes: 50,
            transitions: 6200,
        }],
        diverged_at: Some(2),
        wall_seconds: 1.5,
    }
}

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
    let h = fqi::config_hash(&c, 0);
    assert_eq!(h.len(), 16);
    assert_eq!(h, fqi::config_hash(&c.clone(), 0));
    assert_ne!(h, fqi::config_hash(&c, 1));
    let mut d = c.clone();
    d.fqi.discount = 0.97;
    assert_ne!(h, fqi::config_hash(&d, 0));
}
