//! Ernst et al.'s protocol through the loop (model.md §5.11, §5.12, §6.4): tree learners chosen
//! by configuration, the score J on the grid, and the counts of the terminal transitions.

use fqi::{
    ExperimentConfig, FqiError, LearnerConfig, LearnerKind, TreeEnsembles, discounted_returns,
    grid_states,
};
use fqi_plants::{MountainCar, MountainCarParams, Plant};

use crate::common::json_without_time;

/// `ernst-car-100` scaled down: `episodes` episodes, `iterations` iterations with a score every
/// `eval_every`, one run of `learners` (trees of `n_trees` trees).
fn small_ernst(
    episodes: i64,
    iterations: i64,
    eval_every: i64,
    n_trees: i64,
    learners: &[LearnerKind],
) -> ExperimentConfig {
    let mut e = ExperimentConfig::ernst_car(100);
    e.runs = 1;
    e.fqi.episodes_per_round = episodes;
    e.fqi.iterations_per_round = iterations;
    e.fqi.eval_every = eval_every;
    e.learners = learners
        .iter()
        .map(|&k| {
            let mut l = match k.tree_method() {
                Some(_) => LearnerConfig::ernst_trees(k, 2),
                None => LearnerConfig::paper(k),
            };
            if let Some(t) = &mut l.trees {
                t.n_trees = n_trees;
            }
            l
        })
        .collect();
    e
}

fn car() -> MountainCar {
    MountainCar::new(MountainCarParams::ernst()).unwrap()
}

#[test]
fn the_grid_is_ernst_et_al_s_17_by_17_states() {
    let grid = grid_states(&car().state_box(), 17);
    assert_eq!(grid.len(), 289);
    for (k, s) in grid.iter().enumerate() {
        let (i, j) = ((k / 17) as f64, (k % 17) as f64);
        assert_eq!(s[0].to_bits(), (-1.0 + 0.125 * i).to_bits(), "point {k}");
        assert_eq!(s[1].to_bits(), (-3.0 + 0.375 * j).to_bits(), "point {k}");
    }
}

#[test]
fn every_learner_of_the_preset_runs_and_the_trees_score_from_the_grid() {
    let e = ExperimentConfig::ernst_car(300);
    let names: Vec<String> = e.learners.iter().map(LearnerConfig::name).collect();
    let expected = [
        "extra-trees",
        "totally-randomized-trees",
        "cmac",
        "acmac",
        "aecmac",
        "aecmac-exact",
    ];
    assert_eq!(names, expected);
    let text = e.to_toml().unwrap();
    assert_eq!(ExperimentConfig::from_toml(&text).unwrap(), e);
    assert_eq!(ExperimentConfig::preset("ernst-car-300").unwrap(), e);
    assert!(ExperimentConfig::preset("ernst-car-200").is_err());
    let e = e.check().unwrap();
    assert_eq!(e.run_configs()[0].counts().n_eval_episodes, 289);
}

/// The score recorded by the loop is the mean over the grid of the returns of the final
/// approximator's greedy policy, each taken one episode at a time by `discounted_returns`'s own
/// check (tests/score.rs); the terminal counts are those of the collected set's rewards.
#[test]
fn the_recorded_score_and_counts_are_those_of_the_policy_and_the_set() {
    let kinds = [LearnerKind::ExtraTrees, LearnerKind::TotallyRandomizedTrees];
    let e = small_ernst(40, 4, 2, 4, &kinds).check().unwrap();
    let plant = car();
    let grid = grid_states(&plant.state_box(), 17);
    let mut sets = Vec::new();
    for config in e.run_configs() {
        let trees = TreeEnsembles::for_run(config, &plant, 0).unwrap();
        let outcome = fqi::fitted_q_iteration_on(&plant, trees, config, 0, e.id()).unwrap();
        let data = fqi::run_configured(config, 0, e.id(), &|| false).unwrap();
        assert_eq!(
            json_without_time(&outcome.result),
            json_without_time(&data.result)
        );
        let last = data.result.evaluations.last().unwrap();
        assert_eq!(last.n, 4);
        let returns = discounted_returns(&plant, &outcome.approximator, &grid, 0.95, 1000);
        let mean = returns.iter().sum::<f64>() / returns.len() as f64;
        assert_eq!(
            last.mean_discounted_return.map(f64::to_bits),
            Some(mean.to_bits())
        );
        let successes = returns.iter().filter(|&&r| r > 0.0).count();
        assert_eq!(last.success_rate, successes as f64 / 289.0);
        assert_eq!(data.result.evaluations.len(), 2);

        let set = &data.transitions;
        let count = |reward: f64| set.rewards().iter().filter(|&&r| r == reward).count() as u64;
        let round = data.result.rounds[0];
        assert_eq!(round.episodes, 40);
        assert_eq!(round.transitions, set.len() as u64);
        assert_eq!(round.goal_transitions, Some(count(1.0)));
        assert_eq!(round.failure_transitions, Some(count(-1.0)));
        // Every episode ends (none at the exploration step limit), each in a goal or a failure,
        // and starts at (−0.5, 0).
        assert_eq!(round.truncated_episodes, Some(0));
        assert_eq!(count(1.0) + count(-1.0), 40);
        for episode in set.episodes() {
            assert_eq!(set.state(episode.start), [-0.5, 0.0]);
        }
        sets.push(data.transitions);
    }
    // Every learner of a run fits the same set (ε = 1 never reads Q̂); only the metadata that
    // names the learner differs.
    let parts = |s: &fqi_transitions::TransitionSet| {
        let states = (s.states().to_vec(), s.next_states().to_vec());
        (
            states,
            s.actions().to_vec(),
            s.rewards().to_vec(),
            s.episodes().to_vec(),
        )
    };
    assert_eq!(parts(&sets[0]), parts(&sets[1]));
    assert_ne!(sets[0].metadata(), sets[1].metadata());
}

/// Without a score nothing new is recorded: the paper's result files keep their bytes.
#[test]
fn a_run_without_a_score_records_no_score_fields() {
    let e = crate::common::small_mc(5, 3, 3, 10, 1, &[LearnerKind::ACmac]);
    let e = e.check().unwrap();
    let run = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let json = serde_json::to_string(&run.result).unwrap();
    for field in [
        "mean_discounted_return",
        "goal_transitions",
        "failure_transitions",
        "truncated_episodes",
        "score",
        "trees",
    ] {
        assert!(!json.contains(field), "{field} in {json}");
    }
}

#[test]
fn tree_runs_are_the_same_bits_on_any_number_of_threads() {
    let kinds = [LearnerKind::ExtraTrees, LearnerKind::TreeBagging];
    let e = small_ernst(20, 3, 3, 3, &kinds).check().unwrap();
    let on = |threads: usize| -> Vec<String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| fqi::run_experiment(&e).unwrap())
            .iter()
            .map(json_without_time)
            .collect()
    };
    assert_eq!(on(1), on(3));
}

/// A CMAC learner's run through `run_configured` is `fitted_q_iteration`'s.
#[test]
fn run_configured_gives_a_cmac_run_its_bits() {
    let e = small_ernst(20, 3, 3, 2, &[LearnerKind::Cmac])
        .check()
        .unwrap();
    let config = &e.run_configs()[0];
    let a = fqi::fitted_q_iteration(config, 0, e.id()).unwrap();
    let b = fqi::run_configured(config, 0, e.id(), &|| false).unwrap();
    assert_eq!(json_without_time(&a.result), json_without_time(&b.result));
    assert_eq!(a.transitions.transition_set(), &b.transitions);
}

fn error_of(e: ExperimentConfig) -> String {
    match e.check() {
        Err(FqiError::OutOfRange {
            field, expected, ..
        }) => format!("{field}: {expected}"),
        other => panic!("expected a range error, got {other:?}"),
    }
}

#[test]
fn bad_tree_and_score_settings_name_their_field() {
    let base = || small_ernst(10, 2, 2, 2, &[LearnerKind::ExtraTrees]);
    let mut e = base();
    e.learners[0].trees = None;
    assert!(error_of(e).starts_with("learners[0].trees: a table [trees]"));
    let mut e = base();
    e.learners
        .push(LearnerConfig::ernst_trees(LearnerKind::ExtraTrees, 2));
    e.learners[1].kind = LearnerKind::ACmac;
    assert!(error_of(e).starts_with("learners[1].trees: absent for a CMAC learner"));
    let mut e = base();
    e.learners[0].weight_reset = true;
    assert!(error_of(e).starts_with("learners[0].weight_reset: false for a tree learner"));
    let mut e = base();
    e.learners[0].trees.as_mut().unwrap().n_min = 1;
    assert_eq!(error_of(e), "learners[0].trees.n_min: at least 2");
    let mut e = base();
    e.learners[0].trees.as_mut().unwrap().n_trees = 0;
    assert_eq!(error_of(e), "learners[0].trees.n_trees: at least 1");
    let mut e = base();
    e.learners[0].trees.as_mut().unwrap().k = 3;
    assert_eq!(
        error_of(e),
        "learner.trees.k: at most the state dimension, 2"
    );
    let mut e = base();
    e.fqi.n_eval_episodes = 100;
    assert!(error_of(e).starts_with("fqi.n_eval_episodes: 289, the points of the grid"));
    let mut e = base();
    e.fqi.score.as_mut().unwrap().grid = 1;
    assert_eq!(error_of(e), "fqi.score.grid: at least 2");
    // A tree learner asked of the CMAC-only entry point.
    let e = base().check().unwrap();
    let err = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap_err();
    assert!(err.to_string().contains("learner.kind"), "{err}");
}

#[test]
fn a_frozen_or_regrown_tree_learner_is_named_for_it() {
    let mut l = LearnerConfig::ernst_trees(LearnerKind::TotallyRandomizedTrees, 2);
    assert_eq!(l.name(), "totally-randomized-trees");
    l.trees.as_mut().unwrap().frozen = false;
    assert_eq!(l.name(), "totally-randomized-trees-regrown");
    let mut l = LearnerConfig::ernst_trees(LearnerKind::ExtraTrees, 2);
    assert_eq!(l.name(), "extra-trees");
    l.trees.as_mut().unwrap().frozen = true;
    assert_eq!(l.name(), "extra-trees-frozen");
}
