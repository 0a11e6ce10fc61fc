//! The same seed gives the same forest and predictions whatever the number of threads.

use fqi_trees::{Forest, ForestParams, Method};

use crate::analytic::uniform_inputs;

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a pool")
        .install(f)
}

#[test]
fn forests_and_predictions_are_identical_on_one_two_and_four_threads() {
    let inputs = uniform_inputs(4000, 2, 30);
    let targets: Vec<f64> = inputs
        .chunks(2)
        .map(|x| (x[0] * 7.0).cos() * x[1])
        .collect();
    let queries = uniform_inputs(20_000, 2, 31);
    for method in [
        Method::ExtraTrees,
        Method::TotallyRandomized,
        Method::TreeBagging,
    ] {
        let mut p = ForestParams::extra_trees(2);
        p.method = method;
        p.n_trees = 16;
        let p = p.check().unwrap();
        let run = || {
            let f = Forest::fit(&p, &inputs, 2, &targets, 77).unwrap();
            let y = f.predict(&queries).unwrap();
            (f, y.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        };
        let (f1, y1) = in_pool(1, run);
        let (f2, y2) = in_pool(2, run);
        let (f4, y4) = in_pool(4, run);
        assert_eq!(f1, f2);
        assert_eq!(f1, f4);
        assert_eq!(y1, y2);
        assert_eq!(y1, y4);
    }
}

#[test]
fn the_seed_decides_the_forest() {
    let inputs = uniform_inputs(1000, 2, 32);
    let targets: Vec<f64> = inputs.chunks(2).map(|x| x[0] - x[1]).collect();
    let mut p = ForestParams::extra_trees(2);
    p.n_trees = 3;
    let p = p.check().unwrap();
    let a = Forest::fit(&p, &inputs, 2, &targets, 5).unwrap();
    assert_eq!(a, Forest::fit(&p, &inputs, 2, &targets, 5).unwrap());
    assert!(!a.same_structure(&Forest::fit(&p, &inputs, 2, &targets, 6).unwrap()));
}
