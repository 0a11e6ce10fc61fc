//! Stored hashes of fitted forests and their predictions: the trees (tests, thresholds, leaf
//! values, sample orders) and every prediction must stay the same bits when growing or the
//! lookup is rewritten. The hashes were computed with the straightforward scalar code that
//! preceded the vector kernels; a deliberate change of the algorithm must update them (the
//! failure message prints the new table).

use fqi_trees::{Forest, ForestParams, Method};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::ernst_car::{ByAction, ernst_car_transitions};

/// FNV-1a, 64 bits.
fn fnv(hash: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *hash ^= u64::from(b);
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

/// The hash of a forest (its `Debug` text, which prints every f64 so that it reads back to the
/// same bits) and of its predictions at `queries`, by the batched and the plain lookup, at its
/// training inputs and through its leaves.
fn forest_hash(forest: &Forest, queries: &[f64]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    fnv(&mut h, format!("{forest:?}").as_bytes());
    let y = forest.predict(queries).expect("predicts");
    for (row, v) in queries.chunks_exact(forest.dim()).zip(&y) {
        assert_eq!(
            forest.predict_one(row).expect("predicts").to_bits(),
            v.to_bits()
        );
        fnv(&mut h, &v.to_bits().to_le_bytes());
    }
    let leaves = forest.leaves(queries).expect("leaves");
    let mut again = vec![0.0; y.len()];
    forest
        .predict_at_leaves(&leaves, &mut again)
        .expect("predicts");
    assert_eq!(
        again.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        y.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    fnv(&mut h, format!("{leaves:?}").as_bytes());
    for v in forest.training_predictions() {
        fnv(&mut h, &v.to_bits().to_le_bytes());
    }
    h
}

/// `n` inputs of `dim` attributes: uniform in [0, 1), or (with `grid` > 0) rounded to a grid of
/// `grid` values, so that ties, constant attributes and repeated rows occur; attribute 1, if any,
/// is constant when `grid` is 1.
fn inputs(n: usize, dim: usize, grid: u32, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n * dim)
        .map(|i| {
            let u: f64 = rng.random();
            match grid {
                0 => u,
                1 if i % dim == 1 => 0.25,
                g => (u * f64::from(g)).floor() / f64::from(g),
            }
        })
        .collect()
}

/// Outputs with flat regions (so that nodes of constant outputs occur), a smooth part and noise.
fn targets(inputs: &[f64], dim: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    inputs
        .chunks_exact(dim)
        .map(|x| {
            let noise: f64 = rng.random();
            if x[0] < 0.2 {
                -1.0
            } else {
                (x[0] * 7.0).sin() * x.iter().sum::<f64>() + 0.1 * noise
            }
        })
        .collect()
}

/// (method, n, dim, grid, k, n_min, n_trees, seed, the stored hash).
type Case = (Method, usize, usize, u32, u32, u32, u32, u64, u64);

const CASES: &[Case] = &[
    (Method::ExtraTrees, 1, 2, 0, 2, 2, 3, 1, 0xc70ffe323b7bf02c),
    (Method::ExtraTrees, 5, 1, 0, 1, 2, 4, 2, 0xaa77b5b396813b99),
    (Method::ExtraTrees, 17, 2, 0, 2, 2, 5, 3, 0xaedb52e8a21713cb),
    (Method::ExtraTrees, 33, 2, 4, 1, 3, 5, 4, 0x2e79c35b2bbb90b3),
    (
        Method::ExtraTrees,
        200,
        3,
        0,
        3,
        2,
        5,
        5,
        0xfbda7d7cf1951f79,
    ),
    (
        Method::ExtraTrees,
        500,
        2,
        8,
        2,
        2,
        6,
        6,
        0x7d3ab47d1a7995b8,
    ),
    (
        Method::ExtraTrees,
        777,
        2,
        1,
        2,
        4,
        5,
        7,
        0x8046a2478d96f10f,
    ),
    (
        Method::ExtraTrees,
        1000,
        4,
        0,
        2,
        5,
        4,
        8,
        0x29e3b8053e24ba5a,
    ),
    (
        Method::ExtraTrees,
        3000,
        2,
        0,
        2,
        2,
        6,
        9,
        0x2b05d8b9385d26d7,
    ),
    (
        Method::ExtraTrees,
        3001,
        2,
        0,
        1,
        2,
        4,
        10,
        0x7b8c446bc347bc74,
    ),
    (
        Method::ExtraTrees,
        4099,
        2,
        64,
        2,
        20,
        4,
        11,
        0x519428092bd8ad7b,
    ),
    (
        Method::ExtraTrees,
        2500,
        5,
        16,
        5,
        2,
        3,
        12,
        0x8eaf53d99ec8c456,
    ),
    (
        Method::ExtraTrees,
        2500,
        3,
        0,
        2,
        3,
        3,
        13,
        0xdd760a295359c49b,
    ),
    (
        Method::ExtraTrees,
        20_000,
        2,
        0,
        2,
        2,
        3,
        14,
        0x50eece16bb93fd9e,
    ),
    (
        Method::ExtraTrees,
        20_000,
        1,
        0,
        1,
        2,
        2,
        15,
        0x646c3ed40834c3d3,
    ),
    (
        Method::TotallyRandomized,
        19,
        2,
        0,
        1,
        2,
        5,
        16,
        0x5621d74c45821c8c,
    ),
    (
        Method::TotallyRandomized,
        3000,
        2,
        0,
        1,
        2,
        5,
        17,
        0xf3481b87201396b3,
    ),
    (
        Method::TotallyRandomized,
        1500,
        3,
        8,
        1,
        3,
        4,
        18,
        0x8ff2af502d079a66,
    ),
    (
        Method::TreeBagging,
        800,
        2,
        0,
        2,
        2,
        3,
        19,
        0xfccd546e30407f55,
    ),
];

#[test]
fn forests_and_predictions_keep_their_bits() {
    let mut failures = Vec::new();
    let mut table = String::new();
    for &(method, n, dim, grid, k, n_min, n_trees, seed, stored) in CASES {
        let x = inputs(n, dim, grid, seed);
        let y = targets(&x, dim, seed + 1000);
        let params = ForestParams {
            method,
            n_trees,
            k,
            n_min,
        }
        .check()
        .expect("valid parameters");
        let forest = Forest::fit(&params, &x, dim, &y, seed).expect("fits");
        let queries = inputs(3 * n + 50, dim, grid, seed + 2000);
        let h = forest_hash(&forest, &queries);
        table.push_str(&format!(
            "    (Method::{method:?}, {n}, {dim}, {grid}, {k}, {n_min}, {n_trees}, {seed}, {h:#018x}),\n"
        ));
        if h != stored {
            failures.push((method, n, dim, k, n_min, seed));
        }
    }
    assert!(
        failures.is_empty(),
        "changed: {failures:?}; table:\n{table}"
    );
}

/// Ernst et al.'s car data (100 episodes), both actions' ensembles of the car's settings (M = 50
/// is cut to 10 here), on targets of the form fitted Q iteration gives.
#[test]
fn car_forests_keep_their_bits() {
    let t = ernst_car_transitions(100, 2005);
    let by = ByAction::new(&t);
    let params = ForestParams {
        n_trees: 10,
        ..ForestParams::extra_trees(2)
    }
    .check()
    .expect("valid parameters");
    let mut hashes = Vec::new();
    for a in 0..2 {
        let y: Vec<f64> = by.rows[a]
            .iter()
            .map(|&l| t.rewards[l] + 0.95 * t.next_states[2 * l + 1].abs().min(1.0))
            .collect();
        let forest = Forest::fit(&params, &by.inputs[a], 2, &y, 100 + a as u64).expect("fits");
        hashes.push(forest_hash(&forest, &t.next_states));
    }
    assert_eq!(
        hashes,
        [0x16125cba799c3452, 0x92a3668d4ab6aa9e],
        "{hashes:#018x?}"
    );
}
