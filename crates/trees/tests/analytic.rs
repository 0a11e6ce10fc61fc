//! Analytic cases: constant and step targets, a noiseless linear target, the averager property.

use fqi_trees::{Forest, ForestParams, Method};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` points uniform in [0, 1]^dim.
pub(crate) fn uniform_inputs(n: usize, dim: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n * dim).map(|_| rng.random::<f64>()).collect()
}

/// Fits `params` and returns the predictions at `queries`.
#[track_caller]
fn fit_predict(
    params: ForestParams,
    inputs: &[f64],
    dim: usize,
    targets: &[f64],
    queries: &[f64],
) -> Vec<f64> {
    let params = params.check().expect("valid parameters");
    let forest = Forest::fit(&params, inputs, dim, targets, 11).expect("fits");
    forest.predict(queries).expect("shapes agree")
}

fn both_methods() -> [ForestParams; 2] {
    [
        ForestParams::extra_trees(2),
        ForestParams::totally_randomized(),
    ]
}

#[test]
fn a_constant_target_is_predicted_exactly() {
    let inputs = uniform_inputs(500, 2, 1);
    let queries = uniform_inputs(200, 2, 2);
    for params in both_methods() {
        // 0.25 and its sums are exact in binary: the prediction is exactly the constant.
        for y in fit_predict(params, &inputs, 2, &vec![0.25; 500], &queries) {
            assert_eq!(y, 0.25, "{}", params.method);
        }
        // 0.3 is not: a mean of copies of it is 0.3 up to the rounding of the sums.
        for y in fit_predict(params, &inputs, 2, &vec![0.3; 500], &queries) {
            approx::assert_relative_eq!(y, 0.3, max_relative = 1e-14);
        }
    }
    let targets = vec![0.3; 500];
    // Extra-Trees stop at a constant output: each tree is a single leaf.
    let p = ForestParams::extra_trees(2).check().unwrap();
    let f = Forest::fit(&p, &inputs, 2, &targets, 3).unwrap();
    assert!(f.n_nodes().iter().all(|&n| n == 1));
}

#[test]
fn a_step_function_is_recovered_away_from_the_step() {
    // y = 1 if x₀ > 0.5 else 0; x₁ is noise. Extra-Trees with K = 2 find the step; every leaf
    // that holds samples of one side only predicts that side exactly.
    let inputs = uniform_inputs(2000, 2, 3);
    let targets: Vec<f64> = inputs
        .chunks(2)
        .map(|x| if x[0] > 0.5 { 1.0 } else { 0.0 })
        .collect();
    let queries: Vec<f64> = [0.1, 0.3, 0.45, 0.55, 0.7, 0.9]
        .iter()
        .flat_map(|&a| [a, 0.5])
        .collect();
    let y = fit_predict(ForestParams::extra_trees(2), &inputs, 2, &targets, &queries);
    for (q, y) in queries.chunks(2).zip(&y) {
        let expected = if q[0] > 0.5 { 1.0 } else { 0.0 };
        assert!((y - expected).abs() < 0.02, "at {q:?}: {y}");
    }
    // Far from the step every tree's leaf is pure.
    assert_eq!(y[0], 0.0);
    assert_eq!(y[5], 1.0);
}

/// The mean squared error of `params` on y = 2x₀ − x₁ + 0.5 at held-out points.
fn linear_error(params: ForestParams, n: usize) -> f64 {
    let inputs = uniform_inputs(n, 2, 4);
    let f = |x: &[f64]| 2.0 * x[0] - x[1] + 0.5;
    let targets: Vec<f64> = inputs.chunks(2).map(f).collect();
    let queries = uniform_inputs(1000, 2, 5);
    let y = fit_predict(params, &inputs, 2, &targets, &queries);
    queries
        .chunks(2)
        .zip(&y)
        .map(|(q, y)| (y - f(q)).powi(2))
        .sum::<f64>()
        / y.len() as f64
}

#[test]
fn the_error_on_a_noiseless_linear_target_falls_with_more_trees_and_data() {
    for method in [Method::ExtraTrees, Method::TotallyRandomized] {
        let with = |n_trees, n| {
            let mut p = ForestParams::extra_trees(2);
            p.method = method;
            p.n_trees = n_trees;
            linear_error(p, n)
        };
        let (e1, e10, e100) = (with(1, 1000), with(10, 1000), with(100, 1000));
        assert!(
            e10 < 0.6 * e1 && e100 < e10,
            "{method}: trees {e1} {e10} {e100}"
        );
        let (small, large) = (with(50, 200), with(50, 5000));
        assert!(large < 0.3 * small, "{method}: data {small} {large}");
    }
    // Extra-Trees, which choose among K = 2 cuts by the outputs, beat totally randomized trees.
    let mut t = ForestParams::totally_randomized();
    t.n_trees = 50;
    assert!(linear_error(ForestParams::extra_trees(2), 2000) < linear_error(t, 2000));
}

#[test]
fn fast_and_plain_lookups_agree_bit_for_bit() {
    let inputs = uniform_inputs(3000, 3, 6);
    let targets: Vec<f64> = inputs
        .chunks(3)
        .map(|x| (5.0 * x[0]).sin() + x[1] * x[2])
        .collect();
    let mut queries = uniform_inputs(1037, 3, 7);
    queries.extend_from_slice(&inputs[..300]);
    for method in [
        Method::ExtraTrees,
        Method::TotallyRandomized,
        Method::TreeBagging,
    ] {
        let mut p = ForestParams::extra_trees(3);
        p.method = method;
        p.n_trees = 20;
        let p = p.check().unwrap();
        let forest = Forest::fit(&p, &inputs, 3, &targets, 8).unwrap();
        let fast = forest.predict(&queries).unwrap();
        for (q, y) in queries.chunks(3).zip(&fast) {
            assert_eq!(forest.predict_one(q).unwrap().to_bits(), y.to_bits());
        }
        // At the training inputs, the leaves that hold the samples give the same bits.
        let training = forest.training_predictions();
        let at_inputs = forest.predict(&inputs).unwrap();
        assert_eq!(
            training.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            at_inputs.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}

#[test]
fn fully_grown_trees_interpolate_distinct_training_points() {
    // n_min = 2 grows every tree until each leaf holds one sample or identical inputs, so
    // Extra-Trees predict every distinct training input's target exactly.
    let inputs = uniform_inputs(400, 2, 9);
    let targets: Vec<f64> = (0..400).map(|i| i as f64).collect();
    let y = fit_predict(ForestParams::extra_trees(2), &inputs, 2, &targets, &inputs);
    assert_eq!(y, targets);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The averager property: every prediction lies within [min, max] of the targets, for any
    /// query (far outside the data included), up to the rounding of the means: a mean of 7
    /// copies of the smallest target can round one ulp below it (seed 137, n = 23 found it).
    #[test]
    fn predictions_lie_between_the_smallest_and_largest_target(
        seed in 0u64..1000,
        n in 1usize..200,
        method in 0usize..3,
        n_min in 2u32..6,
        duplicates in any::<bool>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut inputs: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-3.0..3.0)).collect();
        if duplicates {
            // Repeated inputs with different targets (as the car's common start state gives).
            for i in (0..n).step_by(3) {
                inputs[2 * i] = 0.5;
                inputs[2 * i + 1] = -0.5;
            }
        }
        let targets: Vec<f64> = (0..n).map(|_| rng.random_range(-10.0..10.0)).collect();
        let mut p = [
            ForestParams::extra_trees(2),
            ForestParams::totally_randomized(),
            ForestParams::tree_bagging(),
        ][method];
        p.n_trees = 7;
        p.n_min = n_min;
        let forest = Forest::fit(&p.check().unwrap(), &inputs, 2, &targets, seed).unwrap();
        let queries: Vec<f64> = (0..400).map(|_| rng.random_range(-6.0..6.0)).collect();
        let lo = targets.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = targets.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let slack = 4.0 * f64::EPSILON * lo.abs().max(hi.abs());
        for y in forest.predict(&queries).unwrap() {
            prop_assert!(y >= lo - slack && y <= hi + slack, "{} outside [{}, {}]", y, lo, hi);
        }
        // Every tree's leaves partition the training samples.
        prop_assert!(forest.n_leaves().iter().all(|&l| l >= 1 && l <= n));
    }
}
