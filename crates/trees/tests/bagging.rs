//! Tree bagging: the bootstrap, CART's best cut, and the analytic cases.

use fqi_trees::{Forest, ForestParams, Method};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::analytic::uniform_inputs;

fn bagging(n_trees: u32) -> fqi_trees::ValidForestParams {
    ForestParams {
        n_trees,
        ..ForestParams::tree_bagging()
    }
    .check()
    .expect("valid")
}

#[test]
fn a_constant_target_is_predicted_exactly_by_single_leaves() {
    let inputs = uniform_inputs(500, 2, 40);
    let queries = uniform_inputs(200, 2, 41);
    let f = Forest::fit(&bagging(20), &inputs, 2, &vec![0.25; 500], 3).unwrap();
    assert!(f.n_nodes().iter().all(|&n| n == 1));
    assert!(f.predict(&queries).unwrap().iter().all(|&y| y == 0.25));
}

#[test]
fn the_bootstrap_holds_about_1_minus_1_over_e_of_the_samples() {
    // Distinct inputs and targets, fully grown: every leaf holds one distinct drawn sample, so
    // a tree's leaves count the distinct samples of its replicate, whose expected share is
    // 1 − (1 − 1/n)^n ≈ 0.6322 (standard deviation about 0.011 per tree for n = 2,000, so
    // about 0.0015 for the mean of 50 trees).
    let n = 2000;
    let inputs = uniform_inputs(n, 2, 42);
    let targets: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let f = Forest::fit(&bagging(50), &inputs, 2, &targets, 9).unwrap();
    let shares: Vec<f64> = f.n_leaves().iter().map(|&l| l as f64 / n as f64).collect();
    let mean = shares.iter().sum::<f64>() / shares.len() as f64;
    let expected = 1.0 - (1.0 - 1.0 / n as f64).powi(n as i32);
    assert!((mean - expected).abs() < 0.01, "{mean} against {expected}");
    assert!(
        shares.iter().all(|&s| (s - expected).abs() < 0.06),
        "{shares:?}"
    );
    // A drawn sample is predicted exactly by its tree, so the forest's prediction at a training
    // input is its target wherever every tree drew it; the other trees' leaves hold another
    // sample: the prediction is never exact for all samples at once.
    let at_inputs = f.predict(&inputs).unwrap();
    assert!(at_inputs.iter().zip(&targets).any(|(p, y)| p != y));
}

#[test]
fn cart_splits_a_step_exactly_at_the_step() {
    // y = 1 if x₀ > 0.5 else 0, x₁ noise: the best cut of every tree's root is between the two
    // drawn samples around 0.5, and each side is then constant (a leaf), so every tree has 3
    // nodes and predicts 0 or 1 exactly away from the gap.
    let inputs = uniform_inputs(2000, 2, 43);
    let targets: Vec<f64> = inputs
        .chunks(2)
        .map(|x| if x[0] > 0.5 { 1.0 } else { 0.0 })
        .collect();
    let f = Forest::fit(&bagging(30), &inputs, 2, &targets, 4).unwrap();
    assert!(f.n_nodes().iter().all(|&n| n == 3), "{:?}", f.n_nodes());
    let queries: Vec<f64> = [0.1, 0.3, 0.49, 0.51, 0.7, 0.9]
        .iter()
        .flat_map(|&a| [a, 0.5])
        .collect();
    assert_eq!(
        f.predict(&queries).unwrap(),
        vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
    );
}

#[test]
fn the_cut_lies_halfway_between_the_neighbouring_drawn_values() {
    // One input, samples x = 0..9, y = 0 for x ≤ 4 and 10 above. A single bagged tree splits
    // its root between the largest drawn x of y = 0, a ∈ {0..4}, and the smallest drawn x of
    // y = 10, b ∈ {5..9}, at c = (a + b)/2, and then both sides are constant: it predicts 0 up
    // to c and 10 beyond. Probes every 0.5 find c exactly (a multiple of 0.5).
    let inputs: Vec<f64> = (0..10).map(f64::from).collect();
    let targets: Vec<f64> = (0..10).map(|i| if i <= 4 { 0.0 } else { 10.0 }).collect();
    let probes: Vec<f64> = (0..=18).map(|i| f64::from(i) * 0.5).collect();
    let mut cuts = Vec::new();
    for seed in 0..20 {
        let f = Forest::fit(&bagging(1), &inputs, 1, &targets, seed).unwrap();
        let y = f.predict(&probes).unwrap();
        let zeros = y.iter().take_while(|&&v| v == 0.0).count();
        assert!(y[zeros..].iter().all(|&v| v == 10.0), "seed {seed}: {y:?}");
        let cut = probes[zeros - 1];
        assert!((2.5..=6.5).contains(&cut), "seed {seed}: {cut}");
        cuts.push(cut);
    }
    // Both 4 and 5 are drawn with probability (1 − 0.9¹⁰)² ≈ 0.42: then the cut is 4.5.
    assert!(cuts.contains(&4.5), "{cuts:?}");
    assert!(cuts.iter().any(|&c| c != 4.5), "{cuts:?}");
}

#[test]
fn the_error_on_a_noiseless_linear_target_falls_with_more_trees_and_data() {
    let f = |x: &[f64]| 2.0 * x[0] - x[1] + 0.5;
    let queries = uniform_inputs(1000, 2, 45);
    let error = |n_trees, n| {
        let inputs = uniform_inputs(n, 2, 44);
        let targets: Vec<f64> = inputs.chunks(2).map(f).collect();
        let forest = Forest::fit(&bagging(n_trees), &inputs, 2, &targets, 6).unwrap();
        let y = forest.predict(&queries).unwrap();
        queries
            .chunks(2)
            .zip(&y)
            .map(|(q, y)| (y - f(q)).powi(2))
            .sum::<f64>()
            / y.len() as f64
    };
    let (e1, e10, e50) = (error(1, 1000), error(10, 1000), error(50, 1000));
    assert!(e10 < 0.8 * e1 && e50 < e10, "trees {e1} {e10} {e50}");
    let (small, large) = (error(50, 200), error(50, 5000));
    assert!(large < 0.3 * small, "data {small} {large}");
}

#[test]
fn a_refit_keeps_the_structure_and_weights_the_draws() {
    let inputs = uniform_inputs(700, 2, 46);
    let mut rng = ChaCha8Rng::seed_from_u64(47);
    let y1: Vec<f64> = (0..700).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y2: Vec<f64> = (0..700).map(|_| rng.random_range(-1.0..1.0)).collect();
    let p = bagging(12);
    let fitted = Forest::fit(&p, &inputs, 2, &y1, 8).unwrap();
    let mut refitted = fitted.clone();
    refitted.refit(&y1).unwrap();
    assert_eq!(fitted, refitted);
    // A frozen bagged forest is an averager of the new targets: the constant 1 gives 1, and
    // the training predictions match the lookup bit for bit after a refit too.
    refitted.refit(&y2).unwrap();
    assert!(fitted.same_structure(&refitted));
    let at_inputs = refitted.predict(&inputs).unwrap();
    let training = refitted.training_predictions();
    assert_eq!(
        at_inputs.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        training.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    refitted.refit(&vec![1.0; 700]).unwrap();
    assert!(refitted.predict(&inputs).unwrap().iter().all(|&v| v == 1.0));
    assert_eq!(p.method(), Method::TreeBagging);
    assert_eq!(p.k(), 0);
}
