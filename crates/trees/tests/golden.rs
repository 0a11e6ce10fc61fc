//! Stored hashes of fitted forests and their predictions, two per forest:
//! - the behaviour: every prediction, by the batched and the plain lookup, through stored
//!   leaves and at the training inputs. It must stay the same bits when growing, the lookup or
//!   the layout is rewritten; only a deliberate change of the algorithm may update it.
//! - the structure: the forest's `Debug` text (tests, thresholds, leaf values, sample orders)
//!   and the stored leaves' text, which a change of the memory layout changes too.
//!
//! The behaviour hashes go back to the straightforward scalar code that preceded the vector
//! kernels. The failure message prints the new table.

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

/// The hashes (structure, behaviour) of a forest: of its `Debug` text (which prints every f64
/// so that it reads back to the same bits) and its leaves at `queries`; of its predictions at
/// `queries`, by the batched and the plain lookup and through those leaves, and at its training
/// inputs.
fn forest_hash(forest: &Forest, queries: &[f64]) -> (u64, u64) {
    let mut structure = 0xcbf2_9ce4_8422_2325;
    fnv(&mut structure, format!("{forest:?}").as_bytes());
    let mut h = 0xcbf2_9ce4_8422_2325;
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
    fnv(&mut structure, format!("{leaves:?}").as_bytes());
    let training = forest.training_predictions();
    for v in training {
        fnv(&mut h, &v.to_bits().to_le_bytes());
    }
    // A forest that forgot its samples predicts the same bits everywhere.
    let mut lean = forest.clone();
    lean.forget_samples();
    let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(lean.training_predictions()), bits(training));
    assert_eq!(bits(&lean.predict(queries).expect("predicts")), bits(&y));
    lean.predict_at_leaves(&leaves, &mut again)
        .expect("predicts");
    assert_eq!(bits(&again), bits(&y));
    (structure, h)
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

/// (method, n, dim, grid, k, n_min, n_trees, seed, the stored hashes: structure, behaviour).
type Case = (Method, usize, usize, u32, u32, u32, u32, u64, (u64, u64));

const CASES: &[Case] = &[
    (
        Method::ExtraTrees,
        1,
        2,
        0,
        2,
        2,
        3,
        1,
        (0x1d67fa95abb3b779, 0xb9580e82389b7799),
    ),
    (
        Method::ExtraTrees,
        5,
        1,
        0,
        1,
        2,
        4,
        2,
        (0x3a0e512b59a63c34, 0x975da5ef3d0cbad4),
    ),
    (
        Method::ExtraTrees,
        17,
        2,
        0,
        2,
        2,
        5,
        3,
        (0xfd0ba700b6a5a88b, 0x41300e790fff4ffd),
    ),
    (
        Method::ExtraTrees,
        33,
        2,
        4,
        1,
        3,
        5,
        4,
        (0xeb8b3ea8ba18e711, 0xbc60b2db84b785cd),
    ),
    (
        Method::ExtraTrees,
        200,
        3,
        0,
        3,
        2,
        5,
        5,
        (0x821a8ab64ec1ba6f, 0x32ae70d8f75dc2f3),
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
        (0x6689626dea4d1944, 0xaca79ba33e0c6bdc),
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
        (0xd8b2667083c273a8, 0xa9ba027b01f83e05),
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
        (0x99a172a3c7ac27d5, 0x0dde3e665962070b),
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
        (0x110b03bf66d9f61a, 0x339487a479966f1f),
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
        (0xf257ec73cd65edad, 0x03c3cc4efe44aea8),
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
        (0x049df23d26df05b5, 0xaee7e5e2af965374),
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
        (0x4620df1be6f31d12, 0x7c56a1b355bd5a3b),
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
        (0x1626fe753fa90bb3, 0x4ce3ef53c9708f9e),
    ),
    (
        Method::ExtraTrees,
        20000,
        2,
        0,
        2,
        2,
        3,
        14,
        (0x406680e5798ca782, 0x8ebb872f07300cf0),
    ),
    (
        Method::ExtraTrees,
        20000,
        1,
        0,
        1,
        2,
        2,
        15,
        (0x8f40639515268c49, 0xea0bc24e389baf7a),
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
        (0x5f895b36cdadeecd, 0x501a94c075ee4ad4),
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
        (0x10af289c902a2ecc, 0x5e526c23e0eae41d),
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
        (0xd1fdc10ac6822e25, 0x725fc4ce753b7714),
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
        (0x98bac6e9e00d50c6, 0x7e675b91b7796ee9),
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
            "    (Method::{method:?}, {n}, {dim}, {grid}, {k}, {n_min}, {n_trees}, {seed}, ({:#018x}, {:#018x})),\n",
            h.0, h.1
        ));
        if h != stored {
            failures.push((method, n, dim, k, n_min, seed, h.1 == stored.1));
        }
    }
    assert!(
        failures.is_empty(),
        "changed (method, n, dim, k, n_min, seed, same behaviour): {failures:?}; table:\n{table}"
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
        [
            (0xc16b49cab25005ff, 0x0753b274e2965bff),
            (0x71a619ccdc766b94, 0x2a64f04ce374d37a)
        ],
        "{hashes:#018x?}"
    );
}
