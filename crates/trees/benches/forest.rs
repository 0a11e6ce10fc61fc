//! Criterion benches of one Extra-Trees fitted Q iteration on Ernst et al.'s car-on-the-hill
//! data (1,000 random episodes, about 58,000 transitions; M = 50, n_min = 2, K = 2, one ensemble
//! per action), on a rayon pool of one thread: fitting both ensembles, predicting both at every
//! next state, and the whole iteration.
//!
//! The targets are those of iteration 10 of fitted Q iteration from Q̂₀ = 0 (computed once before
//! measuring): with the early targets (the rewards, nearly all 0) the trees stop at constant
//! outputs and are small; by iteration 10 the targets vary over most of the state space and the
//! trees are grown to single samples, the cost of every later iteration.
//!
//! The clock is the benchmark thread's own CPU time (`/proc/thread-self/schedstat`; wall time
//! where that file is missing), since the reference machine is shared.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

#[path = "support/ernst_car.rs"]
mod ernst_car;

use criterion::{Criterion, criterion_group, criterion_main};
use ernst_car::{ByAction, NextValues, ernst_car_transitions, fqi_iteration, targets_after};
use fqi_testing::ThreadCpuTime;
use fqi_trees::{Forest, ForestParams};

fn fqi_iteration_bench(c: &mut Criterion<ThreadCpuTime>) {
    // A pool of one thread whose worker is this thread, so that the trees are grown here and the
    // thread clock sees all the work.
    let _pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build()
        .expect("a one-thread pool");
    {
        let t = ernst_car_transitions(1000, 2005);
        let by = ByAction::new(&t);
        let params = ForestParams::extra_trees(2).check().expect("valid");
        let targets = targets_after(&params, &t, &by, 10, 1).expect("fits");
        let mut g = c.benchmark_group(format!("extra_trees_fqi_{}_transitions", t.len()));
        g.sample_size(10);
        g.bench_function("iteration", |b| {
            b.iter(|| {
                fqi_iteration(&params, &t, &by, &targets, 99, NextValues::Predict).expect("fits")
            })
        });
        g.bench_function("iteration_linked", |b| {
            b.iter(|| {
                fqi_iteration(&params, &t, &by, &targets, 99, NextValues::Linked).expect("fits")
            })
        });
        let y: Vec<f64> = by.rows[0].iter().map(|&l| targets[l]).collect();
        g.bench_function("fit_one_action", |b| {
            b.iter(|| Forest::fit(&params, &by.inputs[0], 2, &y, 5).expect("fits"))
        });
        let forest = Forest::fit(&params, &by.inputs[0], 2, &y, 5).expect("fits");
        g.bench_function("predict_one_action_all_next_states", |b| {
            b.iter(|| forest.predict(&t.next_states).expect("shapes agree"))
        });
        let totally = ForestParams::totally_randomized().check().expect("valid");
        let mut frozen = Forest::fit(&totally, &by.inputs[0], 2, &y, 5).expect("fits");
        g.bench_function("refit_one_action_totally_randomized", |b| {
            b.iter(|| frozen.refit(&y).expect("shapes agree"))
        });
        g.finish();
    }
}

fn config() -> Criterion<ThreadCpuTime> {
    Criterion::default().with_measurement(ThreadCpuTime::new())
}

criterion_group! {
    name = benches;
    config = config();
    targets = fqi_iteration_bench
}
criterion_main!(benches);
