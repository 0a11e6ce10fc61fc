//! One fitted Q iteration run on the mountain car, split into its parts: the inference loop
//! (exploration and 50 iterations, no evaluation) and one evaluation of 1000 test episodes.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use fqi::{ExperimentConfig, LearnerKind, ValidRunConfig};

fn config(kind: LearnerKind, iterations: i64, n_eval: i64) -> ValidRunConfig {
    let mut e = ExperimentConfig::mc_50();
    e.fqi.iterations_per_round = iterations;
    e.fqi.eval_every = iterations;
    e.fqi.n_eval_episodes = n_eval;
    e.learners.retain(|l| l.kind == kind);
    e.check().unwrap().run_configs()[0].clone()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("mc50");
    group.sample_size(10);
    for kind in [LearnerKind::Cmac, LearnerKind::ACmac] {
        let inference = config(kind, 50, 0);
        group.bench_function(format!("{}_explore_and_50_iterations", kind.name()), |b| {
            b.iter(|| fqi::fitted_q_iteration(&inference, 0, "mc-50").unwrap())
        });
    }
    // One iteration then one evaluation of 1000 episodes; subtract the line above / 50 for the
    // evaluation alone.
    let evaluation = config(LearnerKind::ACmac, 1, 1000);
    group.bench_function("acmac_explore_1_iteration_1000_test_episodes", |b| {
        b.iter(|| fqi::fitted_q_iteration(&evaluation, 0, "mc-50").unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
