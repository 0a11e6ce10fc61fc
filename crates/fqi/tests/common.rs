//! Shared configurations for the tests that run the loop.

use fqi::{ExperimentConfig, LearnerKind};

/// `mc-50` scaled down: `episodes` random episodes, `iterations` iterations, `n_eval` test
/// episodes every `eval_every` iterations, `runs` runs of `learners`.
pub(crate) fn small_mc(
    episodes: i64,
    iterations: i64,
    eval_every: i64,
    n_eval: i64,
    runs: i64,
    learners: &[LearnerKind],
) -> ExperimentConfig {
    let mut e = ExperimentConfig::mc_50();
    e.id = "mc-small".into();
    e.seed.key = "mc-small".into();
    e.runs = runs;
    e.fqi.episodes_per_round = episodes;
    e.fqi.iterations_per_round = iterations;
    e.fqi.eval_every = eval_every;
    e.fqi.n_eval_episodes = n_eval;
    e.learners = learners
        .iter()
        .map(|&k| fqi::LearnerConfig::paper(k))
        .collect();
    e
}

/// A result as JSON with the measurement `wall_seconds` set to 0.
pub(crate) fn json_without_time(r: &fqi::RunResult) -> String {
    let mut r = r.clone();
    r.wall_seconds = 0.0;
    serde_json::to_string(&r).unwrap()
}
