//! Totally randomized trees: a structure independent of the targets, and the frozen-structure
//! refit.

use fqi_trees::{Forest, ForestParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::analytic::uniform_inputs;

fn targets(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn totally_randomized_structure_does_not_depend_on_the_targets() {
    let inputs = uniform_inputs(1500, 2, 20);
    let p = ForestParams::totally_randomized().check().unwrap();
    let a = Forest::fit(&p, &inputs, 2, &targets(1500, 1), 5).unwrap();
    // Constant targets too: totally randomized trees do not stop at a constant output.
    let b = Forest::fit(&p, &inputs, 2, &vec![0.0; 1500], 5).unwrap();
    let c = Forest::fit(&p, &inputs, 2, &targets(1500, 2), 5).unwrap();
    assert!(a.same_structure(&b) && a.same_structure(&c));
    // A different seed grows different trees.
    let d = Forest::fit(&p, &inputs, 2, &targets(1500, 1), 6).unwrap();
    assert!(!a.same_structure(&d));
    // Extra-Trees' structure does depend on the targets.
    let e = ForestParams::extra_trees(2).check().unwrap();
    let e1 = Forest::fit(&e, &inputs, 2, &targets(1500, 1), 5).unwrap();
    let e2 = Forest::fit(&e, &inputs, 2, &targets(1500, 2), 5).unwrap();
    assert!(!e1.same_structure(&e2));
}

#[test]
fn the_frozen_refit_equals_a_fresh_fit_on_the_same_structure() {
    let inputs = uniform_inputs(2000, 3, 21);
    let p = ForestParams::totally_randomized().check().unwrap();
    let (y1, y2) = (targets(2000, 3), targets(2000, 4));
    let mut refitted = Forest::fit(&p, &inputs, 3, &y1, 9).unwrap();
    refitted.refit(&y2).unwrap();
    let fresh = Forest::fit(&p, &inputs, 3, &y2, 9).unwrap();
    assert_eq!(refitted, fresh);
    let queries = uniform_inputs(500, 3, 22);
    assert_eq!(
        bits(&refitted.predict(&queries).unwrap()),
        bits(&fresh.predict(&queries).unwrap())
    );
}

#[test]
fn a_refit_on_the_fit_targets_changes_nothing_and_keeps_extra_trees_structure() {
    let inputs = uniform_inputs(800, 2, 23);
    let y = targets(800, 5);
    let p = ForestParams::extra_trees(2).check().unwrap();
    let fitted = Forest::fit(&p, &inputs, 2, &y, 1).unwrap();
    let mut refitted = fitted.clone();
    refitted.refit(&y).unwrap();
    assert_eq!(fitted, refitted);
    refitted.refit(&targets(800, 6)).unwrap();
    assert!(fitted.same_structure(&refitted));
}

#[test]
fn a_frozen_forest_is_a_fixed_averager() {
    // With the structure frozen the prediction is linear in the targets, with non-negative
    // weights that sum to 1: Q(a y1 + b y2) = a Q(y1) + b Q(y2) up to rounding, Q(1) = 1.
    let inputs = uniform_inputs(600, 2, 24);
    let p = ForestParams::totally_randomized().check().unwrap();
    let mut f = Forest::fit(&p, &inputs, 2, &targets(600, 7), 2).unwrap();
    let queries = uniform_inputs(300, 2, 25);
    let (y1, y2) = (targets(600, 8), targets(600, 9));
    f.refit(&y1).unwrap();
    let q1 = f.predict(&queries).unwrap();
    f.refit(&y2).unwrap();
    let q2 = f.predict(&queries).unwrap();
    let mix: Vec<f64> = y1
        .iter()
        .zip(&y2)
        .map(|(a, b)| 0.25 * a + 0.75 * b)
        .collect();
    f.refit(&mix).unwrap();
    for ((m, a), b) in f.predict(&queries).unwrap().iter().zip(&q1).zip(&q2) {
        approx::assert_relative_eq!(*m, 0.25 * a + 0.75 * b, epsilon = 1e-12);
    }
    f.refit(&vec![1.0; 600]).unwrap();
    assert!(f.predict(&queries).unwrap().iter().all(|&v| v == 1.0));
}

#[test]
fn a_refit_with_bad_targets_is_an_error_and_changes_nothing() {
    let inputs = uniform_inputs(100, 2, 26);
    let p = ForestParams::totally_randomized().check().unwrap();
    let f = Forest::fit(&p, &inputs, 2, &targets(100, 1), 2).unwrap();
    let mut g = f.clone();
    assert!(g.refit(&targets(99, 1)).is_err());
    let mut bad = targets(100, 2);
    bad[17] = f64::NAN;
    let e = g.refit(&bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "targets should be finite, but the value at index 17 is NaN"
    );
    assert_eq!(f, g);
}

#[test]
fn predicting_at_stored_leaves_is_the_lookup_after_every_refit() {
    let inputs = uniform_inputs(3000, 2, 22);
    // More rows than one lookup chunk, so that the leaves are taken in parallel pieces.
    let queries = uniform_inputs(20_000, 2, 23);
    let p = ForestParams::totally_randomized().check().unwrap();
    let mut forest = Forest::fit(&p, &inputs, 2, &targets(3000, 3), 9).unwrap();
    let leaves = forest.leaves(&queries).unwrap();
    assert_eq!(leaves.len(), 20_000);
    let mut at_leaves = vec![0.0; 20_000];
    for seed in [3, 4, 5] {
        forest.refit(&targets(3000, seed)).unwrap();
        forest.predict_at_leaves(&leaves, &mut at_leaves).unwrap();
        assert_eq!(bits(&at_leaves), bits(&forest.predict(&queries).unwrap()));
    }
    // Leaves of the wrong shape or of another forest are refused, not read out of bounds.
    assert!(forest.predict_at_leaves(&leaves, &mut [0.0; 3]).is_err());
    let small = Forest::fit(&p, &inputs[..20], 2, &targets(10, 1), 9).unwrap();
    assert!(small.predict_at_leaves(&leaves, &mut at_leaves).is_err());
    assert!(forest.leaves(&[0.0; 3]).is_err());
}

#[test]
fn fitting_again_in_place_gives_the_forest_of_a_fresh_fit() {
    let extra = |k| ForestParams::extra_trees(k).check().unwrap();
    let fewer = ForestParams {
        n_trees: 7,
        ..ForestParams::extra_trees(2)
    }
    .check()
    .unwrap();
    let totally = ForestParams::totally_randomized().check().unwrap();
    let bagging = ForestParams::tree_bagging().check().unwrap();
    // Sizes that grow and shrink, other dimensions, methods and tree counts, after a forest
    // forgot its samples too: each fit in place equals the fresh fit, field for field.
    let steps = [
        (extra(2), 600, 2, 1, false),
        (extra(2), 900, 2, 2, true),
        (fewer, 300, 2, 3, false),
        (extra(3), 700, 3, 4, false),
        (totally, 1200, 2, 5, true),
        (bagging, 400, 2, 6, false),
        (extra(1), 500, 2, 7, false),
    ];
    let mut again: Option<Forest> = None;
    for (p, n, dim, seed, forget) in steps {
        let (inputs, y) = (uniform_inputs(n, dim, 30 + seed), targets(n, seed));
        let fresh = Forest::fit(&p, &inputs, dim, &y, seed).unwrap();
        let forest = match again.as_mut() {
            Some(forest) => {
                forest.fit_again(&p, &inputs, dim, &y, seed).unwrap();
                forest
            }
            None => again.insert(Forest::fit(&p, &inputs, dim, &y, seed).unwrap()),
        };
        assert_eq!(*forest, fresh, "n {n}, seed {seed}");
        let queries = uniform_inputs(200, dim, 40 + seed);
        assert_eq!(
            bits(&forest.predict(&queries).unwrap()),
            bits(&fresh.predict(&queries).unwrap())
        );
        if forget {
            forest.forget_samples();
        }
    }
}

#[test]
fn a_failed_fit_in_place_leaves_the_forest_as_it_was() {
    let p = ForestParams::extra_trees(2).check().unwrap();
    let inputs = uniform_inputs(300, 2, 50);
    let mut forest = Forest::fit(&p, &inputs, 2, &targets(300, 8), 3).unwrap();
    let before = forest.clone();
    let mut bad = targets(300, 9);
    bad[17] = f64::NAN;
    assert!(forest.fit_again(&p, &inputs, 2, &bad, 3).is_err());
    assert!(
        forest
            .fit_again(&p, &inputs[..10], 2, &targets(300, 9), 3)
            .is_err()
    );
    assert_eq!(forest, before);
}
