//! Same seed, same bits; any thread count, same bits; another seed, other results; with ε = 1
//! every learner of a run sees the same transition set (common random numbers).

use fqi::{ExperimentConfig, LearnerKind};

use crate::common::{json_without_time, small_mc};

const LEARNERS: [LearnerKind; 3] = [LearnerKind::Cmac, LearnerKind::ACmac, LearnerKind::AeCmac];

fn experiment() -> ExperimentConfig {
    small_mc(12, 30, 10, 40, 3, &LEARNERS)
}

fn run_with_threads(e: &ExperimentConfig, threads: usize) -> Vec<String> {
    let e = e.clone().check().unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let results = pool.install(|| fqi::run_experiment(&e)).unwrap();
    results.iter().map(json_without_time).collect()
}

#[test]
fn thread_count_and_repetition() {
    let e = experiment();
    let one = run_with_threads(&e, 1);
    let two = run_with_threads(&e, 2);
    assert_eq!(one.len(), LEARNERS.len() * 3);
    assert_eq!(one, two, "1 and 2 threads differ");
    assert_eq!(one, run_with_threads(&e, 2), "a repetition differs");
    // Results come learner by learner, runs in order.
    let results: Vec<fqi::RunResult> = one
        .iter()
        .map(|j| serde_json::from_str(j).unwrap())
        .collect();
    let order: Vec<(String, u32)> = results.iter().map(|r| (r.learner.clone(), r.run)).collect();
    let expected: Vec<(String, u32)> = LEARNERS
        .iter()
        .flat_map(|k| (0..3).map(move |r| (k.name().to_owned(), r)))
        .collect();
    assert_eq!(order, expected);
}

#[test]
fn other_seeds_other_results() {
    let e = experiment();
    let base = run_with_threads(&e, 2);
    let mut other = e.clone();
    other.seed.master = 2008;
    let moved = run_with_threads(&other, 2);
    for (a, b) in base.iter().zip(&moved) {
        assert_ne!(a, b);
    }
    // Two runs of one experiment are different runs.
    let results: Vec<fqi::RunResult> = base
        .iter()
        .map(|j| serde_json::from_str(j).unwrap())
        .collect();
    assert_ne!(results[0].iterations, results[1].iterations);
    assert_ne!(results[0].seed, results[1].seed);
}

fn transitions(e: &ExperimentConfig, learner: usize, run: u32) -> fqi::EncodedTransitions {
    let e = e.clone().check().unwrap();
    fqi::fitted_q_iteration(&e.run_configs()[learner], run, e.id())
        .unwrap()
        .transitions
}

#[track_caller]
fn check_same(a: &fqi::EncodedTransitions, b: &fqi::EncodedTransitions, same: bool) {
    let (a, b) = (a.transition_set(), b.transition_set());
    // Metadata name the learner; the transitions themselves are compared.
    let equal = a.states() == b.states()
        && a.actions() == b.actions()
        && a.rewards() == b.rewards()
        && a.next_states() == b.next_states()
        && a.statuses() == b.statuses()
        && a.episodes() == b.episodes();
    assert_eq!(equal, same);
}

#[test]
fn common_random_numbers() {
    // ε = 1, two rounds: the second round explores after the learners have diverged from each
    // other, and still every learner draws the same episodes.
    let mut e = experiment();
    e.fqi.rounds = 2;
    e.fqi.n_eval_episodes = 0;
    for run in 0..2 {
        let first = transitions(&e, 0, run);
        assert!(first.len() > 1000);
        for learner in 1..LEARNERS.len() {
            check_same(&first, &transitions(&e, learner, run), true);
        }
    }
    // With ε < 1 the second round follows each learner's greedy policy: the sets differ, so the
    // comparison above can fail.
    e.fqi.epsilon = 0.0;
    check_same(&transitions(&e, 0, 0), &transitions(&e, 1, 0), false);
}
