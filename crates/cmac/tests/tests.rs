//! Integration tests of fqi-cmac, one module per topic.

fqi_testing::record_allocations!();

use fqi_cmac::{
    CmacError, Dims, FeatureMatrix, FitReport, Learner, LearnerKind, LearnerParams, LmsStep, Order,
};

/// A learner of `kind` with `alpha`, `n_duplicates` and `order`, over `n_features` features read by
/// `m` grids (one action).
fn learner(
    kind: LearnerKind,
    alpha: f64,
    d: u32,
    order: Order,
    n_features: usize,
    m: usize,
) -> Learner {
    seeded_learner(kind, alpha, d, (order, 0), n_features, m)
}

/// [`learner`] with the seed of its shuffle stream.
fn seeded_learner(
    kind: LearnerKind,
    alpha: f64,
    d: u32,
    (order, shuffle_seed): (Order, u64),
    n_features: usize,
    m: usize,
) -> Learner {
    let params = LearnerParams {
        alpha,
        n_duplicates: d,
        order,
        shuffle_seed,
        ..LearnerParams::paper(kind)
    }
    .check()
    .expect("valid parameters");
    Learner::new(
        &params,
        Dims {
            n_features,
            n_grids: m,
            n_actions: 1,
        },
    )
    .expect("valid sizes")
}

fn matrix(rows: &[&[u32]]) -> FeatureMatrix {
    let m = rows[0].len();
    FeatureMatrix::from_vec(rows.concat(), m).expect("rectangular")
}

fn fit(l: &mut Learner, rows: &[&[u32]], targets: &[f64]) -> FitReport {
    l.fit(&matrix(rows), targets).expect("valid fit")
}

fn bits(w: &[f64]) -> Vec<u64> {
    w.iter().map(|x| x.to_bits()).collect()
}

mod rules {
    use super::*;
    use approx::assert_relative_eq;

    /// Fits a fresh learner on `rows`/`targets` and compares every weight with `expected`.
    #[track_caller]
    fn check(
        kind: LearnerKind,
        alpha: f64,
        d: u32,
        n_features: usize,
        rows: &[&[u32]],
        targets: &[f64],
        expected: &[f64],
    ) {
        let mut l = learner(kind, alpha, d, Order::Sweeps, n_features, rows[0].len());
        let report = fit(&mut l, rows, targets);
        assert!(report.finite);
        assert_eq!(l.q_function().weights(), expected, "{kind}");
    }

    #[test]
    fn lms_rule_2() {
        // Row [0, 1], y = 1: Q̂ = 0, e = 1, both weights += 0.5. Row [1, 2], y = 0: Q̂ = 0.5,
        // e = -0.5, both weights -= 0.25.
        check(
            LearnerKind::Cmac,
            0.5,
            1,
            4,
            &[&[0, 1], &[1, 2]],
            &[1.0, 0.0],
            &[0.5, 0.25, -0.25, 0.0],
        );
        // Two sweeps: third pattern [0, 1] y = 1: Q̂ = 0.75, e = 0.25, += 0.125; fourth [1, 2]
        // y = 0: Q̂ = 0.375 - 0.25 = 0.125, e = -0.125, -= 0.0625.
        check(
            LearnerKind::Cmac,
            0.5,
            2,
            4,
            &[&[0, 1], &[1, 2]],
            &[1.0, 0.0],
            &[0.625, 0.3125, -0.3125, 0.0],
        );
    }

    #[test]
    fn lms_normalized_step() {
        let params = LearnerParams {
            alpha: 0.5,
            n_duplicates: 1,
            lms_step: LmsStep::Normalized,
            ..LearnerParams::cmac()
        }
        .check()
        .unwrap();
        let mut l = Learner::new(
            &params,
            Dims {
                n_features: 4,
                n_grids: 2,
                n_actions: 1,
            },
        )
        .unwrap();
        // Step α/m = 0.25: row [0, 1] e = 1 → 0.25 each; row [1, 2] Q̂ = 0.25, e = -0.25 → -0.0625.
        fit(&mut l, &[&[0, 1], &[1, 2]], &[1.0, 0.0]);
        assert_eq!(l.q_function().weights(), &[0.25, 0.1875, -0.0625, 0.0]);
    }

    #[test]
    fn lms_reads_sum_and_averagers_read_mean() {
        let mut c = learner(LearnerKind::Cmac, 0.5, 1, Order::Sweeps, 4, 2);
        fit(&mut c, &[&[0, 1]], &[3.0]);
        assert_eq!(c.q_function().value(&[0, 1]), 3.0);
        let mut a = learner(LearnerKind::ACmac, 0.5, 1, Order::Sweeps, 4, 2);
        fit(&mut a, &[&[0, 1]], &[3.0]);
        assert_eq!(a.q_function().weights(), &[3.0, 3.0, 0.0, 0.0]);
        assert_eq!(a.q_function().value(&[0, 1]), 3.0);
        assert_eq!(a.q_function().value(&[1, 2]), 1.5);
    }

    #[test]
    fn acmac_paper_example() {
        // §III-C: three updates of one weight with y¹, y², y³ give
        // (1 − α)² y¹ + (1 − α) α y² + α y³ (the first update sets w = y¹).
        let (y1, y2, y3) = (-3.7, 12.25, 0.8);
        for alpha in [0.01, 0.3, 0.8, 1.0] {
            let mut l = learner(LearnerKind::ACmac, alpha, 1, Order::Sweeps, 1, 1);
            fit(&mut l, &[&[0], &[0], &[0]], &[y1, y2, y3]);
            let expected =
                (1.0 - alpha) * (1.0 - alpha) * y1 + (1.0 - alpha) * alpha * y2 + alpha * y3;
            assert_relative_eq!(l.q_function().weights()[0], expected, max_relative = 1e-14);
        }
        // In exact binary arithmetic: α = 1/2, y = 4, 8, 16: 4 → 6 → 11.
        check(
            LearnerKind::ACmac,
            0.5,
            1,
            1,
            &[&[0], &[0], &[0]],
            &[4.0, 8.0, 16.0],
            &[11.0],
        );
    }

    #[test]
    fn acmac_first_update_overwrites_each_weight() {
        // Row [0, 1] y = 4 sets both; row [1, 2] y = 8: w1 = 0.5·4 + 0.5·8 = 6, w2 = 8 (first).
        check(
            LearnerKind::ACmac,
            0.5,
            1,
            4,
            &[&[0, 1], &[1, 2]],
            &[4.0, 8.0],
            &[4.0, 6.0, 8.0, 0.0],
        );
    }

    #[test]
    fn aecmac_uses_one_over_tf() {
        // |TF| = 2 × 2 = 4, α = 1/4; sweeps 4, 8, 4, 8: 4 → 5 → 4.75 → 5.5625.
        check(
            LearnerKind::AeCmac,
            0.01,
            2,
            1,
            &[&[0], &[0]],
            &[4.0, 8.0],
            &[5.5625],
        );
        let mut l = learner(LearnerKind::AeCmac, 0.01, 10, Order::Sweeps, 1, 1);
        assert_eq!(
            fit(&mut l, &[&[0], &[0], &[0]], &[1.0; 3]).alpha,
            Some(1.0 / 30.0)
        );
        assert_eq!(
            fit(&mut l, &[&[0u32][..]; 5], &[1.0; 5]).alpha,
            Some(1.0 / 50.0)
        );
    }

    #[test]
    fn exact_mean_per_feature() {
        let mut l = learner(LearnerKind::AeCmacExact, 0.01, 10, Order::Sweeps, 4, 2);
        l.q_function_mut().weights_mut()[3] = 7.0;
        let report = fit(&mut l, &[&[0, 1], &[1, 2], &[1, 2]], &[1.0, 3.0, 8.0]);
        // w0 = 1, w1 = (1 + 3 + 8) / 3 = 4, w2 = (3 + 8) / 2 = 5.5, w3 untouched.
        assert_eq!(l.q_function().weights(), &[1.0, 4.0, 5.5, 7.0]);
        assert_eq!(report.alpha, None);
        assert_eq!(report.n_patterns, 30);
    }

    #[test]
    fn divergence_is_reported() {
        // α = 1 per weight with 4 grids: each pattern moves Q̂ by 4 e, overshooting ×3 each time.
        let mut l = learner(LearnerKind::Cmac, 1.0, 1000, Order::Sweeps, 4, 4);
        let report = fit(&mut l, &[&[0, 1, 2, 3]], &[1.0]);
        assert!(!report.finite);
        assert!(!l.q_function().is_finite());
        let mut a = learner(LearnerKind::ACmac, 0.5, 3, Order::Sweeps, 2, 1);
        assert!(!fit(&mut a, &[&[0], &[1]], &[f64::NAN, 1.0]).finite);
        let mut ok = learner(LearnerKind::ACmac, 0.5, 3, Order::Sweeps, 2, 1);
        assert!(fit(&mut ok, &[&[0], &[1]], &[-1e300, 1e300]).finite);
    }
}

mod averager {
    use super::*;
    use proptest::prelude::*;

    fn order_strategy() -> impl Strategy<Value = (Order, u64)> {
        prop_oneof![
            Just((Order::Sweeps, 0)),
            Just((Order::Consecutive, 0)),
            any::<u64>().prop_map(|seed| (Order::Shuffled, seed)),
        ]
    }

    prop_compose! {
        /// A training set: n rows of m distinct features each below n_features, and targets.
        fn training_set()(n_features in 4usize..40, m in 1usize..5, n in 1usize..25)
            (rows in proptest::collection::vec(
                proptest::sample::subsequence((0..n_features as u32).collect::<Vec<_>>(), m), n),
             targets in proptest::collection::vec(-1000.0f64..1000.0, n),
             other in proptest::collection::vec(-1000.0f64..1000.0, n),
             n_features in Just(n_features), m in Just(m))
            -> (usize, usize, Vec<Vec<u32>>, Vec<f64>, Vec<f64>) {
            (n_features, m, rows, targets, other)
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn fitted(
        kind: LearnerKind,
        alpha: f64,
        d: u32,
        order: (Order, u64),
        n_features: usize,
        m: usize,
        rows: &[Vec<u32>],
        targets: &[f64],
    ) -> Learner {
        let mut l = seeded_learner(kind, alpha, d, order, n_features, m);
        let inputs = FeatureMatrix::from_vec(rows.concat(), m).unwrap();
        l.fit(&inputs, targets).unwrap();
        l
    }

    /// Every input whose features were all trained: the training rows, and a few recombinations
    /// of trained features (the rows' k-th features swapped between rows).
    fn trained_inputs(rows: &[Vec<u32>]) -> Vec<Vec<u32>> {
        let mut inputs = rows.to_vec();
        for (a, b) in rows.iter().zip(rows.iter().rev()) {
            let mut mixed = a.clone();
            mixed[0] = b[0];
            inputs.push(mixed);
        }
        inputs
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn values_lie_between_smallest_and_largest_target(
            (n_features, m, rows, targets, _other) in training_set(),
            alpha in 0.001f64..=1.0, d in 1u32..4, order in order_strategy(),
            kind in prop_oneof![Just(LearnerKind::ACmac), Just(LearnerKind::AeCmac), Just(LearnerKind::AeCmacExact)],
        ) {
            let l = fitted(kind, alpha, d, order, n_features, m, &rows, &targets);
            let lo = targets.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = targets.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let tol = 1e-12 * lo.abs().max(hi.abs());
            for x in trained_inputs(&rows) {
                let v = l.q_function().value(&x);
                prop_assert!(v >= lo - tol && v <= hi + tol, "{kind}: {v} outside [{lo}, {hi}]");
            }
        }

        #[test]
        fn fit_is_a_non_expansion(
            (n_features, m, rows, targets, other) in training_set(),
            alpha in 0.001f64..=1.0, d in 1u32..4, order in order_strategy(),
            kind in prop_oneof![Just(LearnerKind::ACmac), Just(LearnerKind::AeCmac), Just(LearnerKind::AeCmacExact)],
        ) {
            let f = fitted(kind, alpha, d, order, n_features, m, &rows, &targets);
            let g = fitted(kind, alpha, d, order, n_features, m, &rows, &other);
            let d_in = targets.iter().zip(&other).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            let d_out = trained_inputs(&rows)
                .iter()
                .map(|x| (f.q_function().value(x) - g.q_function().value(x)).abs())
                .fold(0.0, f64::max);
            prop_assert!(d_out <= d_in + 1e-9, "{kind}: {d_out} > {d_in}");
        }
    }
}

mod exaggerator {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// A 1-D CMAC of two grids, each of three cells (features a0..a2 = 0..2, b0..b2 = 3..5); the
    /// inputs along the line activate x1 = (a0, b0), x2 = (a0, b1), x3 = (a1, b1), x4 = (a1, b2),
    /// x5 = (a2, b2). Train on x1, x2, x4, x5 with f = (0, 1, 1, 0) and with g = 0.
    const ROWS: [&[u32]; 4] = [&[0, 3], &[0, 4], &[1, 5], &[2, 5]];
    const X3: [u32; 2] = [1, 4];

    #[test]
    fn lms_cmac_exaggerates() {
        let f = [0.0, 1.0, 1.0, 0.0];
        let mut lf = learner(LearnerKind::Cmac, 0.1, 2000, Order::Sweeps, 6, 2);
        let mut lg = learner(LearnerKind::Cmac, 0.1, 2000, Order::Sweeps, 6, 2);
        fit(&mut lf, &ROWS, &f);
        fit(&mut lg, &ROWS, &[0.0; 4]);
        // LMS from zero weights converges to the minimum-norm exact fit: a0 = 1/3, b0 = −1/3,
        // b1 = 2/3 and a1 = 2/3, a2 = −1/3, b2 = 1/3, so f̂(x3) = a1 + b1 = 4/3.
        let fx3 = lf.q_function().value(&X3);
        assert_abs_diff_eq!(fx3, 4.0 / 3.0, epsilon = 1e-9);
        let d = 1.0; // ‖f − g‖∞
        let d_hat = (fx3 - lg.q_function().value(&X3)).abs();
        assert!(d_hat > d, "‖f̂ − ĝ‖∞ = {d_hat} should exceed ‖f − g‖∞ = {d}");
    }

    #[test]
    fn acmac_does_not_exaggerate_on_the_same_case() {
        let mut lf = learner(LearnerKind::ACmac, 0.1, 2000, Order::Sweeps, 6, 2);
        fit(&mut lf, &ROWS, &[0.0, 1.0, 1.0, 0.0]);
        for x in ROWS.iter().copied().chain([&X3[..]]) {
            let v = lf.q_function().value(x);
            assert!((0.0..=1.0).contains(&v), "{v}");
        }
    }
}

mod exact {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(100))]

        #[test]
        fn exact_mean_is_per_feature_mean_and_order_free(
            n_features in 2usize..30, m in 1usize..4, seed in any::<u64>(), d in 1u32..5,
            raw in proptest::collection::vec((any::<u32>(), -100.0f64..100.0), 1..40),
        ) {
            let rows: Vec<Vec<u32>> = raw.iter().enumerate()
                .map(|(l, (r, _))| (0..m).map(|k| (r.wrapping_add((k * 7 + l) as u32)) % n_features as u32).collect())
                .collect();
            let targets: Vec<f64> = raw.iter().map(|(_, y)| *y).collect();
            let inputs = FeatureMatrix::from_vec(rows.concat(), m).unwrap();
            let mut weights = Vec::new();
            for order in [Order::Sweeps, Order::Consecutive, Order::Shuffled] {
                let mut l = seeded_learner(LearnerKind::AeCmacExact, 0.5, d, (order, seed), n_features, m);
                l.q_function_mut().weights_mut().fill(-7.0);
                l.fit(&inputs, &targets).unwrap();
                weights.push(l.q_function().weights().to_vec());
            }
            // Independent per-feature means: every pattern of TF (duplicates included).
            for (i, &got) in weights[0].iter().enumerate() {
                let ys: Vec<f64> = (0..d).flat_map(|_| rows.iter().zip(&targets)
                    .flat_map(|(r, &y)| r.iter().filter(move |&&f| f as usize == i).map(move |_| y)))
                    .collect();
                let expected = if ys.is_empty() { -7.0 } else { ys.iter().sum::<f64>() / ys.len() as f64 };
                prop_assert!((got - expected).abs() <= 1e-9, "feature {i}: {got} vs {expected}");
            }
            prop_assert_eq!(bits(&weights[0]), bits(&weights[1]));
            prop_assert_eq!(bits(&weights[0]), bits(&weights[2]));
        }

        #[test]
        fn aecmac_is_acmac_with_alpha_one_over_tf(
            n_features in 2usize..30, d in 1u32..5, seed in any::<u64>(),
            sets in proptest::collection::vec(proptest::collection::vec((0u32..1000, -10.0f64..10.0), 1..30), 1..4),
        ) {
            // Successive fits on growing sets (warm start), as in fitted Q iteration.
            let order = (Order::Shuffled, seed);
            let mut ae = seeded_learner(LearnerKind::AeCmac, 0.01, d, order, n_features, 1);
            let mut all: Vec<(u32, f64)> = Vec::new();
            let mut fits = Vec::new();
            for (k, set) in sets.iter().enumerate() {
                all.extend(set.iter().map(|&(i, y)| (i % n_features as u32, y)));
                fits.push(all.clone());
                let inputs = FeatureMatrix::from_vec(all.iter().map(|p| p.0).collect(), 1).unwrap();
                let targets: Vec<f64> = all.iter().map(|p| p.1).collect();
                ae.fit(&inputs, &targets).unwrap();
                if k == 0 {
                    // The first fit: the crate's own A-CMAC with α = 1/|TF| gives the same bits.
                    let alpha = 1.0 / (all.len() as f64 * f64::from(d));
                    let mut a = seeded_learner(LearnerKind::ACmac, alpha, d, order, n_features, 1);
                    a.fit(&inputs, &targets).unwrap();
                    prop_assert_eq!(bits(ae.q_function().weights()), bits(a.q_function().weights()));
                }
            }
            // Every fit: an independent A-CMAC whose α is 1/|TF| of that fit.
            let w = replay_acmac(&fits, d, seed, n_features);
            prop_assert_eq!(bits(ae.q_function().weights()), bits(&w));
        }
    }

    /// An independent A-CMAC (rule (4)) with α = 1/|TF| per fit, replaying the documented shuffle
    /// (Fisher–Yates over TF in sweep order, u64 draws from ChaCha8 seeded once).
    fn replay_acmac(fits: &[Vec<(u32, f64)>], d: u32, seed: u64, n_features: usize) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut w = vec![0.0; n_features];
        let mut updated = vec![false; n_features];
        for tf in fits {
            let alpha = 1.0 / (tf.len() as f64 * f64::from(d));
            let mut order: Vec<usize> = (0..d).flat_map(|_| 0..tf.len()).collect();
            for i in (1..order.len()).rev() {
                let j = rng.random_range(0..=i as u64) as usize;
                order.swap(i, j);
            }
            for l in order {
                let (i, y) = tf[l];
                let i = i as usize;
                if updated[i] {
                    w[i] = (1.0 - alpha) * w[i] + alpha * y;
                } else {
                    w[i] = y;
                    updated[i] = true;
                }
            }
        }
        w
    }
}

mod orders {
    use super::*;

    /// One weight, two transitions with targets 0 and 8, two duplicates, α = 1/2: the final
    /// A-CMAC weight reveals the sequence.
    #[track_caller]
    fn check(order: Order, expected: f64) {
        let mut l = learner(LearnerKind::ACmac, 0.5, 2, order, 1, 1);
        fit(&mut l, &[&[0], &[0]], &[0.0, 8.0]);
        assert_eq!(l.q_function().weights()[0], expected, "{order:?}");
    }

    #[test]
    fn sweeps_and_consecutive() {
        // Sweeps 0, 8, 0, 8: 0 → 4 → 2 → 5.
        check(Order::Sweeps, 5.0);
        // Consecutive 0, 0, 8, 8: 0 → 0 → 4 → 6.
        check(Order::Consecutive, 6.0);
    }

    #[test]
    fn shuffled_follows_the_documented_fisher_yates() {
        use rand::{Rng, SeedableRng};
        // Four distinct targets with α = 1/2 make the final weight encode the whole sequence.
        let targets = [1.0, 16.0, 256.0, 4096.0];
        let rows: [&[u32]; 4] = [&[0], &[0], &[0], &[0]];
        for seed in [0, 1, 2007, u64::MAX] {
            let mut l = seeded_learner(LearnerKind::ACmac, 0.5, 3, (Order::Shuffled, seed), 1, 1);
            for _fit in 0..3 {
                fit(&mut l, &rows, &targets);
            }
            // The documented sequence: TF in sweep order, shuffled by Fisher–Yates with u64 draws,
            // one shuffle per fit from one stream; warm start; the first update sets w = y.
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut w: Option<f64> = None;
            for _fit in 0..3 {
                let mut order: Vec<usize> = (0..3).flat_map(|_| 0..4).collect();
                for i in (1..order.len()).rev() {
                    order.swap(i, rng.random_range(0..=i as u64) as usize);
                }
                for k in order {
                    let y = targets[k];
                    w = Some(w.map_or(y, |w| 0.5 * w + 0.5 * y));
                }
            }
            assert_eq!(l.q_function().weights()[0], w.unwrap(), "seed {seed}");
        }
    }

    #[test]
    fn shuffled_is_reproducible_and_differs_between_fits() {
        let targets = [1.0, 16.0, 256.0, 4096.0];
        let rows: [&[u32]; 4] = [&[0], &[0], &[0], &[0]];
        let run = |seed| {
            let params = LearnerParams {
                alpha: 0.5,
                n_duplicates: 3,
                order: Order::Shuffled,
                shuffle_seed: seed,
                weight_reset: true,
                ..LearnerParams::acmac()
            }
            .check()
            .unwrap();
            let mut l = Learner::new(
                &params,
                Dims {
                    n_features: 1,
                    n_grids: 1,
                    n_actions: 1,
                },
            )
            .unwrap();
            (0..4)
                .map(|_| {
                    fit(&mut l, &rows, &targets);
                    l.q_function().weights()[0]
                })
                .collect::<Vec<_>>()
        };
        let a = run(5);
        assert_eq!(a, run(5));
        // With weight reset every fit starts fresh, so different values mean different shuffles.
        assert!(a.windows(2).any(|p| p[0] != p[1]), "{a:?}");
        assert_ne!(a, run(6));
    }
}

mod reset {
    use super::*;

    const KINDS: [LearnerKind; 4] = [
        LearnerKind::Cmac,
        LearnerKind::ACmac,
        LearnerKind::AeCmac,
        LearnerKind::AeCmacExact,
    ];

    fn with_reset(kind: LearnerKind, weight_reset: bool) -> Learner {
        let params = LearnerParams {
            alpha: 0.3,
            n_duplicates: 3,
            weight_reset,
            ..LearnerParams::paper(kind)
        }
        .check()
        .unwrap();
        Learner::new(
            &params,
            Dims {
                n_features: 6,
                n_grids: 2,
                n_actions: 1,
            },
        )
        .unwrap()
    }

    #[test]
    fn weight_reset_is_a_fresh_learner_at_every_fit() {
        let sets: [(&[&[u32]], &[f64]); 3] = [
            (&[&[0, 3], &[1, 4]], &[1.0, -2.0]),
            (&[&[1, 4], &[2, 5]], &[5.0, 3.0]),
            (&[&[0, 5], &[1, 3], &[2, 4]], &[-1.0, 0.5, 9.0]),
        ];
        for kind in KINDS {
            let mut reset = with_reset(kind, true);
            let mut warm = with_reset(kind, false);
            let mut differs = false;
            for (rows, targets) in sets {
                fit(&mut reset, rows, targets);
                fit(&mut warm, rows, targets);
                let mut fresh = with_reset(kind, false);
                fit(&mut fresh, rows, targets);
                assert_eq!(
                    bits(reset.q_function().weights()),
                    bits(fresh.q_function().weights()),
                    "{kind}"
                );
                differs |= bits(warm.q_function().weights()) != bits(fresh.q_function().weights());
            }
            assert!(
                differs,
                "{kind}: warm start should differ from a fresh learner"
            );
        }
    }

    #[test]
    fn flags_persist_with_warm_start_and_clear_on_reset() {
        let mut warm = with_reset(LearnerKind::ACmac, false);
        fit(&mut warm, &[&[0, 3]], &[4.0]);
        assert!(warm.is_updated(0) && warm.is_updated(3) && !warm.is_updated(1));
        // Second fit: weight 0 is not new, so it averages three times: 4 → 0.7·4 + 0.3·8 → …
        fit(&mut warm, &[&[0, 4]], &[8.0]);
        assert!(
            (warm.q_function().weights()[0] - (0.7 * (0.7 * (0.7 * 4.0 + 2.4) + 2.4) + 2.4)).abs()
                < 1e-12
        );
        assert_eq!(warm.q_function().weights()[3], 4.0);
        let mut reset = with_reset(LearnerKind::ACmac, true);
        fit(&mut reset, &[&[0, 3]], &[4.0]);
        fit(&mut reset, &[&[0, 4]], &[8.0]);
        assert_eq!(
            reset.q_function().weights(),
            &[8.0, 0.0, 0.0, 0.0, 8.0, 0.0]
        );
        assert!(!reset.is_updated(3));
    }
}

mod fast {
    use super::*;
    use fqi_cmac::rules;
    use proptest::prelude::*;

    fn kind_strategy() -> impl Strategy<Value = LearnerKind> {
        prop_oneof![
            Just(LearnerKind::Cmac),
            Just(LearnerKind::ACmac),
            Just(LearnerKind::AeCmac),
            Just(LearnerKind::AeCmacExact)
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(150))]

        #[test]
        fn fast_passes_are_bit_identical_to_plain_loops(
            kind in kind_strategy(),
            n_actions in 1usize..6, n_cells in 1usize..40,
            m in prop_oneof![1usize..8, Just(10), Just(20)], n in 0usize..60,
            d in 1u32..4, alpha in 0.001f64..=1.0, normalized in any::<bool>(),
            order_pick in 0u8..3, seed in any::<u64>(), raw in proptest::collection::vec(any::<u32>(), 0..2000),
            rewards in proptest::collection::vec(-5.0f64..5.0, 60), terminal in proptest::collection::vec(any::<bool>(), 60),
        ) {
            let n_features = n_cells * n_actions;
            let order = match order_pick { 0 => Order::Sweeps, 1 => Order::Consecutive, _ => Order::Shuffled };
            let params = LearnerParams {
                alpha, n_duplicates: d, order, shuffle_seed: seed,
                lms_step: if normalized { LmsStep::Normalized } else { LmsStep::PerWeight },
                ..LearnerParams::paper(kind)
            }.check().unwrap();
            let pick = |j: usize| raw.get(j).copied().unwrap_or(j as u32);
            let features: Vec<u32> = (0..n * m).map(|j| pick(j) % n_features as u32).collect();
            let bases: Vec<u32> = (0..n * m).map(|j| (pick(j + 7) % n_cells as u32) * n_actions as u32).collect();
            let inputs = FeatureMatrix::from_vec(features, m).unwrap();
            let next = FeatureMatrix::from_vec(bases, m).unwrap();
            let mut fast = Learner::new(&params, Dims { n_features, n_grids: m, n_actions }).unwrap();
            let mut plain = fast.clone();
            let mut targets: Vec<f64> = rewards[..n].to_vec();
            for _iteration in 0..3 {
                let rf = fast.fit(&inputs, &targets).unwrap();
                let rp = rules::fit(&mut plain, &inputs, &targets).unwrap();
                prop_assert_eq!(rf, rp);
                let (qf, qp) = (fast.q_function(), plain.q_function());
                prop_assert_eq!(bits(qf.weights()), bits(qp.weights()));

                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                qf.values(&inputs, &mut a).unwrap();
                rules::values(qp, &inputs, &mut b).unwrap();
                prop_assert_eq!(bits(&a), bits(&b));
                for (l, v) in a.iter().enumerate() {
                    prop_assert_eq!(v.to_bits(), qf.value(inputs.row(l)).to_bits());
                }
                qf.max_values(&next, &mut a).unwrap();
                rules::max_values(qp, &next, &mut b).unwrap();
                prop_assert_eq!(bits(&a), bits(&b));
                let mut per_action = vec![0.0; n_actions];
                for (l, v) in a.iter().enumerate() {
                    qf.action_values(next.row(l), &mut per_action);
                    // The max propagates NaN; the greedy action never prefers it.
                    let max = per_action.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    if per_action.iter().any(|x| x.is_nan()) {
                        prop_assert!(v.is_nan());
                    } else {
                        prop_assert_eq!(v.to_bits(), max.to_bits());
                        prop_assert_eq!(per_action[qf.greedy_action(next.row(l))], max);
                    }
                }
                let mut greedy = vec![0u32; n];
                qf.greedy_actions(&next, &mut greedy).unwrap();
                for (l, &g) in greedy.iter().enumerate() {
                    prop_assert_eq!(g as usize, qf.greedy_action(next.row(l)));
                }
                qf.targets(&next, &rewards[..n], &terminal[..n], 0.98, &mut a).unwrap();
                rules::targets(qp, &next, &rewards[..n], &terminal[..n], 0.98, &mut b).unwrap();
                prop_assert_eq!(bits(&a), bits(&b));
                targets = a;
            }
        }
    }

    #[test]
    fn greedy_tie_rules() {
        let params = LearnerParams::acmac().check().unwrap();
        let mut l = Learner::new(
            &params,
            Dims {
                n_features: 6,
                n_grids: 1,
                n_actions: 3,
            },
        )
        .unwrap();
        l.q_function_mut()
            .weights_mut()
            .copy_from_slice(&[1.0, 2.0, 2.0, f64::NAN, 0.0, f64::NAN]);
        let q = l.q_function();
        assert_eq!(q.greedy_action(&[0]), 1);
        assert_eq!(q.greedy_action(&[3]), 1);
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let picks: Vec<usize> = (0..200)
            .map(|_| q.greedy_action_random_ties(&[0], &mut rng))
            .collect();
        assert!(picks.iter().all(|&a| a == 1 || a == 2));
        let ones = picks.iter().filter(|&&a| a == 1).count();
        assert!(
            (60..140).contains(&ones),
            "{ones} of 200 should be about half"
        );
        // No tie: no randomness involved.
        assert_eq!(q.greedy_action_random_ties(&[3], &mut rng), 1);
        // The max over actions propagates NaN.
        let next = FeatureMatrix::from_vec(vec![0, 3], 1).unwrap();
        let mut out = [0.0; 2];
        q.max_values(&next, &mut out).unwrap();
        assert_eq!(out[0], 2.0);
        assert!(out[1].is_nan());
    }
}

/// The averagers' weight-by-weight pass over the transposed index (Sweeps and Consecutive order)
/// against the rules' pattern-by-pattern loops, bit for bit.
mod transposed {
    use super::*;
    use fqi_cmac::rules;
    use fqi_tiles::LayoutParams;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Fits `iterations` times with the fast pass and
    /// the plain loops, from the same start (initial weights `init`, flags fresh), each iteration's
    /// targets drawn from `targets` (which sees the iteration number); asserts the same bits
    /// after every fit. `grow` rows are appended to the matrix before the last fit (a new round).
    #[allow(clippy::too_many_arguments)]
    #[track_caller]
    fn check(
        kind: LearnerKind,
        order: Order,
        d: u32,
        alpha: f64,
        weight_reset: bool,
        n_features: usize,
        rows: Vec<u32>,
        m: usize,
        grow: &[u32],
        init: &[f64],
        iterations: usize,
        mut targets: impl FnMut(usize, usize) -> Vec<f64>,
    ) {
        let params = LearnerParams {
            alpha,
            n_duplicates: d,
            order,
            weight_reset,
            ..LearnerParams::paper(kind)
        }
        .check()
        .expect("valid parameters");
        let mut plain = Learner::new(
            &params,
            Dims {
                n_features,
                n_grids: m,
                n_actions: 1,
            },
        )
        .expect("valid sizes");
        plain.q_function_mut().weights_mut().copy_from_slice(init);
        let mut fast = plain.clone();
        let mut inputs = FeatureMatrix::from_vec(rows, m).expect("rectangular");
        let mut updated_somewhere = false;
        for it in 0..iterations {
            if it + 1 == iterations && !grow.is_empty() {
                inputs.extend_from_slice(grow).expect("whole rows");
            }
            let y = targets(it, inputs.n_rows());
            let rp = rules::fit(&mut plain, &inputs, &y).expect("valid fit");
            let rf = fast.fit(&inputs, &y).expect("valid fit");
            let expected = bits(plain.q_function().weights());
            for (name, l, r) in [("fast", &fast, rf)] {
                assert_eq!(r, rp, "{name}: report of fit {it}");
                assert_eq!(
                    bits(l.q_function().weights()),
                    expected,
                    "{name}: weights after fit {it}"
                );
                for i in 0..n_features {
                    assert_eq!(l.is_updated(i), plain.is_updated(i), "{name}: flag {i}");
                }
            }
            updated_somewhere |= (0..n_features).any(|i| plain.is_updated(i));
        }
        assert!(
            inputs.is_empty() || updated_somewhere,
            "the case updates no weight"
        );
    }

    /// Rows of a mountain-car-like trajectory (a slowly drifting state, episodes restarting at
    /// random) encoded by the paper's mountain-car layout, optionally hashed.
    fn episodes(n: usize, seed: u64, hash: Option<usize>) -> (Vec<u32>, usize, usize) {
        let mut params = LayoutParams::mountain_car();
        if let Some(h) = hash {
            params = params.with_hash_table_size(h);
        }
        let layout = params.check().expect("valid layout");
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (m, mut out) = (layout.n_grids(), vec![0u32; layout.n_grids()]);
        let mut rows = Vec::with_capacity(n * m);
        let mut s = [0.0f64; 2];
        for l in 0..n {
            if l % 97 == 0 {
                s = [rng.random_range(-2.0..2.0), rng.random_range(-5.0..5.0)];
            }
            s[0] = (s[0] + rng.random_range(-0.03..0.03)).clamp(-2.0, 2.0);
            s[1] = (s[1] + rng.random_range(-0.1..0.1)).clamp(-5.0, 5.0);
            layout.encode(&s, rng.random_range(0..2), &mut out);
            rows.extend_from_slice(&out);
        }
        (rows, m, layout.n_features())
    }

    fn random_targets(seed: u64) -> impl FnMut(usize, usize) -> Vec<f64> {
        move |it, n| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ it as u64);
            (0..n)
                .map(|_| match rng.random_range(0..16) {
                    0 => -0.0,
                    1 => 0.0,
                    2 => 1e300,
                    3 => 5e-324,
                    _ => rng.random_range(-100.0..1.0),
                })
                .collect()
        }
    }

    const KINDS: [LearnerKind; 2] = [LearnerKind::ACmac, LearnerKind::AeCmac];
    const ORDERS: [Order; 2] = [Order::Sweeps, Order::Consecutive];

    #[test]
    fn episode_data_paper_sizes() {
        // 1,003 rows: not a multiple of any lane width; the layout's 2,420 features are far more
        // than the rows reach, so many are activated by no row.
        let (rows, m, n_features) = episodes(1003, 1, None);
        let init: Vec<f64> = (0..n_features).map(|i| (i % 7) as f64 - 3.0).collect();
        for kind in KINDS {
            for order in ORDERS {
                for d in [1, 10] {
                    for reset in [false, true] {
                        check(
                            kind,
                            order,
                            d,
                            0.3,
                            reset,
                            n_features,
                            rows.clone(),
                            m,
                            &rows[..37 * m],
                            &init,
                            3,
                            random_targets(d as u64),
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn hashed_layouts() {
        // Small tables fold many cells of a grid into one slot (the layout gives each grid its
        // own block of slots): the features' row lists are long and unrelated rows share them.
        for h in [20, 61, 500] {
            let (rows, m, n_features) = episodes(411, h as u64, Some(h));
            assert!(
                n_features <= h && n_features >= 20,
                "table {h}: {n_features} features"
            );
            for kind in KINDS {
                for order in ORDERS {
                    for d in [1, 10] {
                        check(
                            kind,
                            order,
                            d,
                            0.1,
                            false,
                            n_features,
                            rows.clone(),
                            m,
                            &[],
                            &vec![0.0; n_features],
                            2,
                            random_targets(h as u64),
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn long_row_lists() {
        // One grid and 5 features: lists of ~1,000 rows, longer than a gathered chunk, and of
        // different lengths within the block.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let rows: Vec<u32> = (0..5003)
            .map(|_| (rng.random_range(0..15u32) % 5).min(rng.random_range(0..5)))
            .collect();
        for kind in KINDS {
            for order in ORDERS {
                for d in [1, 3, 10] {
                    check(
                        kind,
                        order,
                        d,
                        0.05,
                        false,
                        7,
                        rows.clone(),
                        1,
                        &[4, 4, 6],
                        &[0.0, -0.0, 1.0, f64::INFINITY, 2.0, 3.0, f64::NAN],
                        3,
                        random_targets(d as u64 + 100),
                    );
                }
            }
        }
    }

    #[test]
    fn empty_training_set() {
        for order in ORDERS {
            check(
                LearnerKind::ACmac,
                order,
                10,
                0.5,
                false,
                4,
                Vec::new(),
                2,
                &[],
                &[1.0, 2.0, 3.0, 4.0],
                2,
                random_targets(0),
            );
        }
    }

    #[test]
    fn hand_computed_sweeps_and_consecutive() {
        // Feature 0 in rows 0 and 1 (targets 4 and 8), α = 0.5, d = 2. Sweeps: 4 (first), then
        // 0.5·4 + 4 = 6, 0.5·6 + 2 = 5, 0.5·5 + 4 = 6.5. Consecutive: 4, 0.5·4 + 2 = 4,
        // 0.5·4 + 4 = 6, 0.5·6 + 4 = 7.
        let inputs = matrix(&[&[0], &[0]]);
        for (order, expected) in [(Order::Sweeps, 6.5), (Order::Consecutive, 7.0)] {
            let mut l = learner(LearnerKind::ACmac, 0.5, 2, order, 2, 1);
            l.fit(&inputs, &[4.0, 8.0]).expect("valid fit");
            assert_eq!(l.q_function().weights(), &[expected, 0.0]);
            assert!(l.is_updated(0) && !l.is_updated(1));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn random_data_is_bit_identical(
            kind in prop_oneof![Just(LearnerKind::ACmac), Just(LearnerKind::AeCmac)],
            sweeps in any::<bool>(), d in prop_oneof![Just(1u32), Just(10u32), 2u32..5],
            alpha in 0.001f64..=1.0, reset in any::<bool>(),
            n_features in 1usize..90, m in 1usize..6, n in 0usize..120, grow in 0usize..20,
            seed in any::<u64>(),
        ) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut draw = |k: usize| -> Vec<u32> {
                (0..k * m).map(|_| rng.random_range(0..n_features as u32)).collect()
            };
            let rows = draw(n);
            let extra = draw(grow);
            let init: Vec<f64> = (0..n_features).map(|i| i as f64 * 0.25 - 1.0).collect();
            let order = if sweeps { Order::Sweeps } else { Order::Consecutive };
            check(
                kind, order, d, alpha, reset, n_features, rows, m, &extra, &init, 3,
                random_targets(seed),
            );
        }
    }
}

mod validation {
    use super::*;

    #[track_caller]
    fn check_err(alpha: f64, n_duplicates: u32, field: &str, message: &str) {
        let params = LearnerParams {
            alpha,
            n_duplicates,
            ..LearnerParams::cmac()
        };
        match params.check() {
            Err(e @ CmacError::InvalidParameter { field: f, .. }) => {
                assert_eq!(f, field);
                assert_eq!(e.to_string(), message);
            }
            other => panic!("expected an invalid {field}, got {other:?}"),
        }
    }

    #[test]
    fn params_out_of_range() {
        check_err(0.0, 10, "alpha", "alpha should be in (0, 1], but is 0");
        check_err(1.5, 10, "alpha", "alpha should be in (0, 1], but is 1.5");
        check_err(
            -0.01,
            10,
            "alpha",
            "alpha should be in (0, 1], but is -0.01",
        );
        check_err(
            f64::NAN,
            10,
            "alpha",
            "alpha should be in (0, 1], but is NaN",
        );
        check_err(
            f64::INFINITY,
            10,
            "alpha",
            "alpha should be in (0, 1], but is inf",
        );
        check_err(
            0.01,
            0,
            "n_duplicates",
            "n_duplicates should be at least 1, but is 0",
        );
        assert!(
            LearnerParams {
                alpha: 1.0,
                n_duplicates: 1,
                ..LearnerParams::acmac()
            }
            .check()
            .is_ok()
        );
    }

    #[test]
    fn serde_names_and_unknown_fields() {
        for (kind, name) in [
            (LearnerKind::Cmac, "cmac"),
            (LearnerKind::ACmac, "acmac"),
            (LearnerKind::AeCmac, "aecmac"),
            (LearnerKind::AeCmacExact, "aecmac-exact"),
        ] {
            assert_eq!(serde_json::to_string(&kind).unwrap(), format!("\"{name}\""));
            assert_eq!(kind.name(), name);
        }
        let p: LearnerParams =
            serde_json::from_str(r#"{"kind": "aecmac-exact", "alpha": 0.01, "n_duplicates": 10}"#)
                .unwrap();
        assert_eq!(p, LearnerParams::aecmac_exact());
        let p: LearnerParams = serde_json::from_str(
            r#"{"kind": "cmac", "alpha": 0.5, "n_duplicates": 2, "order": "shuffled", "shuffle_seed": 7, "lms_step": "normalized", "weight_reset": true}"#,
        )
        .unwrap();
        assert_eq!((p.order, p.shuffle_seed), (Order::Shuffled, 7));
        assert_eq!(
            serde_json::from_str::<LearnerParams>(&serde_json::to_string(&p).unwrap()).unwrap(),
            p
        );
        assert!(
            serde_json::from_str::<LearnerParams>(
                r#"{"kind": "cmac", "alpha": 0.5, "n_duplicates": 2, "gamma": 1}"#
            )
            .is_err()
        );
        assert!(
            serde_json::from_str::<LearnerParams>(
                r#"{"kind": "lms", "alpha": 0.5, "n_duplicates": 2}"#
            )
            .is_err()
        );
    }

    #[test]
    fn shapes_and_indices() {
        assert!(matches!(
            FeatureMatrix::from_vec(vec![1, 2, 3], 2),
            Err(CmacError::ShapeMismatch { .. })
        ));
        assert!(matches!(
            FeatureMatrix::from_vec(vec![], 0),
            Err(CmacError::InvalidParameter {
                field: "n_grids",
                ..
            })
        ));
        let mut l = learner(LearnerKind::Cmac, 0.5, 1, Order::Sweeps, 4, 2);
        let ok = FeatureMatrix::from_vec(vec![0, 1, 2, 3], 2).unwrap();
        assert!(matches!(
            l.fit(&ok, &[1.0]),
            Err(CmacError::ShapeMismatch {
                what: "number of targets",
                expected: 2,
                actual: 1
            })
        ));
        let far = FeatureMatrix::from_vec(vec![0, 4], 2).unwrap();
        let e = l.fit(&far, &[1.0]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "feature indices should be below n_features = 4, but one is 4"
        );
        let three = FeatureMatrix::from_vec(vec![0, 1, 2], 3).unwrap();
        assert!(matches!(
            l.fit(&three, &[1.0]),
            Err(CmacError::ShapeMismatch { .. })
        ));
        assert_eq!(
            l.q_function().weights(),
            &[0.0; 4],
            "a failed fit changes nothing"
        );
        // Bases need room for every action.
        let params = LearnerParams::acmac().check().unwrap();
        let q = Learner::new(
            &params,
            Dims {
                n_features: 6,
                n_grids: 1,
                n_actions: 3,
            },
        )
        .unwrap()
        .into_q_function();
        let mut out = [0.0];
        assert!(
            q.max_values(&FeatureMatrix::from_vec(vec![3], 1).unwrap(), &mut out)
                .is_ok()
        );
        assert!(matches!(
            q.max_values(&FeatureMatrix::from_vec(vec![4], 1).unwrap(), &mut out),
            Err(CmacError::FeatureOutOfRange {
                index: 6,
                n_features: 6
            })
        ));
        let next = FeatureMatrix::from_vec(vec![0], 1).unwrap();
        assert!(matches!(
            q.targets(&next, &[0.0], &[false], 1.5, &mut out),
            Err(CmacError::InvalidParameter {
                field: "discount",
                ..
            })
        ));
        assert!(matches!(
            q.targets(&next, &[0.0, 1.0], &[false], 0.5, &mut out),
            Err(CmacError::ShapeMismatch { .. })
        ));
        assert!(matches!(
            Learner::new(
                &params,
                Dims {
                    n_features: 7,
                    n_grids: 1,
                    n_actions: 3
                }
            ),
            Err(CmacError::InvalidParameter {
                field: "n_features",
                ..
            })
        ));
        assert!(matches!(
            Learner::new(
                &params,
                Dims {
                    n_features: 6,
                    n_grids: 0,
                    n_actions: 3
                }
            ),
            Err(CmacError::InvalidParameter {
                field: "n_grids",
                ..
            })
        ));
        // Weights are sized by name: a count that is not `dims.n_features` is refused.
        let dims = Dims {
            n_features: 6,
            n_grids: 2,
            n_actions: 3,
        };
        assert!(matches!(
            fqi_cmac::QFunction::from_weights(vec![0.5; 5], dims, fqi_cmac::Readout::Sum),
            Err(CmacError::ShapeMismatch {
                expected: 6,
                actual: 5,
                ..
            })
        ));
        let q =
            fqi_cmac::QFunction::from_weights(vec![0.5; 6], dims, fqi_cmac::Readout::Mean).unwrap();
        assert_eq!((q.n_features(), q.n_grids(), q.n_actions()), (6, 2, 3));
        // Extending a matrix keeps its bound up to date.
        let mut grow = FeatureMatrix::from_vec(vec![0, 1], 2).unwrap();
        grow.extend_from_slice(&[3, 9]).unwrap();
        assert_eq!(grow.max_index(), Some(9));
        assert!(grow.extend_from_slice(&[1]).is_err());
        assert_eq!(grow.n_rows(), 2);
    }
}

mod files {
    use super::*;
    use fqi_cmac::{decode_q_function, encode_q_function, load_q_function, save_q_function};
    use fqi_tiles::{DimensionParams, Layout, LayoutParams};

    /// A learned Q-function on `layout`: one A-CMAC fit on a few encoded states.
    fn learned(layout: &Layout) -> fqi_cmac::QFunction {
        let params = LearnerParams::acmac().check().unwrap();
        let mut l = Learner::for_layout(&params, layout).unwrap();
        let d = layout.dim();
        let states: Vec<f64> = (0..40 * d)
            .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let actions: Vec<u32> = (0..40).map(|i| (i % layout.n_actions()) as u32).collect();
        let inputs =
            FeatureMatrix::from_vec(layout.encode_batch(&states, &actions), layout.n_grids())
                .unwrap();
        let targets: Vec<f64> = (0..40).map(|i| -(i as f64) * 0.75).collect();
        l.fit(&inputs, &targets).unwrap();
        l.into_q_function()
    }

    fn small_layout() -> Layout {
        LayoutParams::new(2, vec![DimensionParams::bounded(-1.0, 1.0, 2)], 2)
            .check()
            .unwrap()
    }

    fn temp_path(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("fqi-cmac-tests-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn round_trip_through_a_file() {
        let layout = Layout::try_from(LayoutParams::mountain_car()).unwrap();
        let q = learned(&layout);
        assert!(q.weights().iter().any(|&w| w != 0.0));
        let path = temp_path("mc.fqq");
        save_q_function(&path, &layout, &q).unwrap();
        let (layout2, q2) = load_q_function(&path).unwrap();
        assert_eq!(layout2, layout);
        assert_eq!(bits(q2.weights()), bits(q.weights()));
        assert_eq!(
            (q2.n_grids(), q2.n_actions(), q2.readout()),
            (q.n_grids(), q.n_actions(), q.readout())
        );
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"FQICMACQ");
        assert_eq!(bytes, encode_q_function(&layout, &q).unwrap());
        std::fs::remove_file(&path).unwrap();
        assert!(matches!(load_q_function(&path), Err(CmacError::Io { .. })));
    }

    #[test]
    fn saving_checks_that_layout_and_q_function_agree() {
        let q = learned(&small_layout());
        let other = Layout::try_from(LayoutParams::mountain_car()).unwrap();
        assert!(matches!(
            encode_q_function(&other, &q),
            Err(CmacError::ShapeMismatch { .. })
        ));
        let missing = std::env::temp_dir()
            .join("fqi-cmac-no-such-dir")
            .join("q.fqq");
        assert!(matches!(
            save_q_function(&missing, &small_layout(), &q),
            Err(CmacError::Io { .. })
        ));
    }

    /// Every truncation and every single-bit flip of a small file is a typed error.
    #[test]
    fn damaged_files_are_typed_errors() {
        let layout = small_layout();
        let bytes = encode_q_function(&layout, &learned(&layout)).unwrap();
        assert!(decode_q_function(&bytes).is_ok());
        for len in 0..bytes.len() {
            match decode_q_function(&bytes[..len]) {
                Err(CmacError::BadMagic { .. }) => assert!(len < 8, "length {len}"),
                Err(CmacError::Truncated { actual, .. }) => assert_eq!(actual, len as u64),
                other => panic!("truncation to {len} bytes: {other:?}"),
            }
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(matches!(
            decode_q_function(&longer),
            Err(CmacError::Truncated { .. })
        ));
        for bit in 0..bytes.len() * 8 {
            let mut damaged = bytes.clone();
            damaged[bit / 8] ^= 1 << (bit % 8);
            let byte = bit / 8;
            match decode_q_function(&damaged) {
                Err(CmacError::BadMagic { .. }) => assert!(byte < 8),
                Err(CmacError::UnsupportedVersion { .. }) => assert!((8..12).contains(&byte)),
                Err(CmacError::Truncated { .. }) => assert!((12..20).contains(&byte)),
                Err(CmacError::InvalidFile(_)) => assert!((20..28).contains(&byte)),
                Err(CmacError::ChecksumMismatch { .. }) => assert!(byte >= 20),
                other => panic!("bit {bit} flipped: {other:?}"),
            }
        }
    }

    /// Payloads with a valid checksum but wrong contents: still typed errors, no panic, no
    /// allocation beyond the file.
    #[test]
    fn crafted_payloads_are_typed_errors() {
        let layout = small_layout();
        let bytes = encode_q_function(&layout, &learned(&layout)).unwrap();
        let reseal = |mut b: Vec<u8>| {
            let payload_len = (b.len() - 32) as u64;
            b[12..20].copy_from_slice(&payload_len.to_le_bytes());
            let mut h = crc32fast::Hasher::new();
            h.update(&b[8..28]);
            h.update(&b[32..]);
            let crc = h.finalize();
            b[28..32].copy_from_slice(&crc.to_le_bytes());
            b
        };
        // A valid checksum over a truncated or altered payload.
        for cut in [1, 8, 20] {
            let b = reseal(bytes[..bytes.len() - cut].to_vec());
            assert!(
                matches!(decode_q_function(&b), Err(CmacError::InvalidFile(_))),
                "cut {cut}"
            );
        }
        // The payload claims 2^60 weights: no allocation of that size, an error.
        let mut huge = bytes.clone();
        let len_at = find_weights_len(&huge, 12);
        huge[len_at..len_at + 8].copy_from_slice(&(1u64 << 60).to_le_bytes());
        assert!(matches!(
            decode_q_function(&reseal(huge)),
            Err(CmacError::InvalidFile(_))
        ));
        // A newer version.
        let mut newer = bytes.clone();
        newer[8..12].copy_from_slice(&2u32.to_le_bytes());
        assert!(matches!(
            decode_q_function(&newer),
            Err(CmacError::UnsupportedVersion { found: 2, .. })
        ));
    }

    /// The offset of the weights' length prefix: the u64 `n` followed by n f64 that end 24 bytes
    /// before the end (n_grids, n_actions, readout follow the weights).
    fn find_weights_len(bytes: &[u8], n: u64) -> usize {
        (32..bytes.len() - 8)
            .find(|&i| {
                bytes[i..i + 8] == n.to_le_bytes()
                    && i + 8 + 8 * n as usize + 8 + 8 + 4 == bytes.len()
            })
            .expect("weights length prefix")
    }
}

/// Inputs found by the `qfunction_from_bytes` fuzz target (`fuzz/`, see `docs/reliability.md`).
mod fuzz_regressions {
    use fqi_cmac::{CmacError, Dims, QFunction, Readout, decode_q_function, encode_q_function};
    use fqi_testing::largest_allocation;
    use fqi_tiles::{DimensionParams, LayoutParams};

    /// The fuzzer's first crash (323 bytes, found after 1,741 executions), as the target tried it:
    /// with its payload length and checksum rewritten ([`reseal`]). Its layout has `n_grids` =
    /// 262,146 (bytes 32..40) for 24 weights. The loader built the layout first, allocating 2 MiB
    /// of per-grid tables for a 323-byte file, and only then found that it disagrees with the
    /// Q-function; with `n_grids` near 2³² such a file made it allocate tens of gigabytes.
    const CRASH_670F67C8: [u8; 323] = [
        0x46, 0x51, 0x49, 0x43, 0x4d, 0x41, 0x43, 0x51, 0x01, 0x00, 0x00, 0x00, 0x33, 0x01, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x18, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x0f, 0xb7,
        0xa1, 0x43, 0x02, 0x00, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x00, 0x00, 0x40, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
        0x14, 0xc0, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x14, 0x40, 0x01, 0x00, 0x00, 0x00, 0x00,
        0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x0e, 0x00, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0xbf, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0,
        0xbf, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
        0xd0, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00,
        0x00, 0xe8, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x08, 0xf4, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf8, 0x3f, 0x00, 0x00, 0x00,
        0x00, 0x00, 0x00, 0xfc, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x02, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x40, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x06, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x08, 0x40,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x0a, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x25, 0x0c,
        0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x0e, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
        0x10, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x11, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x12, 0x00, 0x80, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0xe9, 0x4e, 0x02, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    ];

    /// Rewrites the payload length and the CRC-32, as a writer would.
    fn reseal(mut b: Vec<u8>) -> Vec<u8> {
        let payload_len = (b.len() - 32) as u64;
        b[12..20].copy_from_slice(&payload_len.to_le_bytes());
        let mut h = crc32fast::Hasher::new();
        h.update(&b[8..28]);
        h.update(&b[32..]);
        let crc = h.finalize();
        b[28..32].copy_from_slice(&crc.to_le_bytes());
        b
    }

    /// A valid file of 2 grids over one wrapping dimension of one cell, one action: 2 weights,
    /// so that any `n_grids` up to 2³² − 1 passes the layout's own validation.
    fn one_feature_per_grid() -> Vec<u8> {
        let layout = LayoutParams::new(2, vec![DimensionParams::wrapping(-1.0, 1.0, 1)], 1)
            .check()
            .unwrap();
        let q = QFunction::new(
            Dims {
                n_features: layout.n_features(),
                n_grids: 2,
                n_actions: 1,
            },
            Readout::Mean,
        )
        .unwrap();
        encode_q_function(&layout, &q).unwrap()
    }

    /// The same file with the layout's `n_grids` (the first field of the payload) forged.
    fn with_n_grids(n_grids: u64) -> Vec<u8> {
        let mut b = one_feature_per_grid();
        b[32..40].copy_from_slice(&n_grids.to_le_bytes());
        reseal(b)
    }

    /// Decodes `bytes`, expecting an invalid-file error with `message` and no single allocation
    /// above 64 KiB (every file here is a few hundred bytes).
    #[track_caller]
    fn check(bytes: &[u8], message: &str) {
        let (result, largest) = largest_allocation(|| decode_q_function(bytes));
        match result {
            Err(CmacError::InvalidFile(m)) => assert_eq!(m, message),
            other => panic!("expected an invalid-file error, got {other:?}"),
        }
        assert!(
            largest <= 1 << 16,
            "decoding {} bytes allocated {largest} bytes at once",
            bytes.len()
        );
    }

    #[test]
    fn forged_grid_counts_are_rejected_before_the_layout_is_built() {
        assert!(decode_q_function(&one_feature_per_grid()).is_ok());
        // The recorder sees allocations (so the bound in `check` can fail).
        let (v, largest) = largest_allocation(|| vec![0u8; 100_000]);
        assert!(largest >= v.len());
        // Its payload then fails on the weights: the layout must not have been built before.
        check(
            &reseal(CRASH_670F67C8.to_vec()),
            "cannot decode the payload: OtherString(\"n_features should be in [1, 2^32] and a \
             multiple of n_actions, but is 0\")",
        );
        // 2²⁴ grids: before the fix, 64 MiB tables and a 2²⁴-step loop, then a mismatch error.
        check(
            &with_n_grids(1 << 24),
            "the layout has n_grids = 16777216, but the file holds only 2 weights (at least one \
             per grid)",
        );
        // A grid count equal to the weights is not caught early, and the layout check names it.
        check(
            &with_n_grids(1),
            "the layout is invalid: n_features of the layout should be 2, but is 1",
        );
    }
}

/// The fused target-and-value pass against the separate plain passes of `reference`, bit for bit,
/// on episode data with linked rows, episode starts, rows that look linked but are not, and
/// terminal rows.
mod fused {
    use super::*;
    use fqi_cmac::{Dims, QFunction, Readout, RowLinks, rules};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Episode data over `n_cells` cells per grid: the rows, their next-state bases, rewards,
    /// terminal flags and the link each row should have (computed by construction, not from the
    /// indices).
    struct Episodes {
        features: FeatureMatrix,
        next_bases: FeatureMatrix,
        rewards: Vec<f64>,
        terminal: Vec<bool>,
        expected: Vec<Option<usize>>,
    }

    fn episodes(n_actions: usize, m: usize, n_cells: u32, seed: u64) -> Episodes {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let na = n_actions as u32;
        // Grid k's cells are k·n_cells.., so the base of cell c is (k·n_cells + c)·n_actions.
        let state = |rng: &mut ChaCha8Rng| -> Vec<u32> {
            (0..m as u32)
                .map(|k| (k * n_cells + rng.random_range(0..n_cells)) * na)
                .collect()
        };
        let (mut f, mut b) = (Vec::new(), Vec::new());
        let (mut rewards, mut terminal, mut expected) = (Vec::new(), Vec::new(), Vec::new());
        let mut last_next: Option<Vec<u32>> = None;
        for episode in 0..12 {
            // Episode 5 starts where episode 4 ended (linked across the boundary, after a
            // terminal row: the indices say so, whatever the episodes are).
            let mut s = match (episode, &last_next) {
                (5, Some(prev)) => prev.clone(),
                (_, prev) => loop {
                    // Another cell in grid 0 than where the last episode ended: no link by
                    // chance (bases are multiples of n_actions).
                    let s = state(&mut rng);
                    if prev.as_ref().is_none_or(|p| p[0] != s[0]) {
                        break s;
                    }
                },
            };
            let len = rng.random_range(1..15);
            for t in 0..len {
                let a = rng.random_range(0..na);
                let mut row: Vec<u32> = s.iter().map(|&x| x + a).collect();
                let first = t == 0 && !(episode == 5 && last_next.is_some());
                let mut link = if first { None } else { Some(a as usize) };
                if t == 3 && m > 1 {
                    // A jump in one grid inside an episode: not linked.
                    row[m - 1] = (row[m - 1] + na) % (m as u32 * n_cells * na);
                    link = None;
                } else if t == 5 && m > 1 && n_actions > 1 {
                    // Another action in one grid: not linked.
                    row[0] = s[0] + (a + 1) % na;
                    link = None;
                }
                let next = state(&mut rng);
                let ends = t + 1 == len;
                f.extend_from_slice(&row);
                b.extend_from_slice(&next);
                rewards.push(rng.random_range(-2.0..1.0));
                terminal.push(ends && (episode % 2 == 0 || episode == 4));
                expected.push(link);
                last_next = Some(next.clone());
                s = next;
            }
        }
        Episodes {
            features: FeatureMatrix::from_vec(f, m).unwrap(),
            next_bases: FeatureMatrix::from_vec(b, m).unwrap(),
            rewards,
            terminal,
            expected,
        }
    }

    #[track_caller]
    fn check(n_actions: usize, m: usize, readout: Readout, seed: u64) {
        let n_cells = 6;
        let e = episodes(n_actions, m, n_cells, seed);
        let n = e.rewards.len();
        let links = RowLinks::new(&e.features, &e.next_bases, n_actions).unwrap();
        assert_eq!(links.len(), n);
        for l in 0..n {
            assert_eq!(links.action(l), e.expected[l], "link of row {l}");
        }
        let n_linked = e.expected.iter().filter(|x| x.is_some()).count();
        assert_eq!(links.n_linked(), n_linked);
        assert!(n_linked > n / 2 && n_linked < n, "{n_linked} of {n} linked");
        assert!(
            e.terminal[..n - 1]
                .iter()
                .zip(&e.expected[1..])
                .any(|(&t, x)| t && x.is_some())
        );

        let n_features = m * n_cells as usize * n_actions;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        // Weights of mixed magnitudes, so that a different order of additions would show.
        let weights: Vec<f64> = (0..n_features)
            .map(|i| rng.random_range(-1.0..1.0) * 10f64.powi((i % 7) as i32 - 3))
            .collect();
        let q = QFunction::from_weights(
            weights,
            Dims {
                n_features,
                n_grids: m,
                n_actions,
            },
            readout,
        )
        .unwrap();
        let (_, v) = fused_equals_separate(&q, &e, &links, 0.95);
        // And against the single-input reads, row by row.
        for (l, x) in v.iter().enumerate() {
            assert_eq!(x.to_bits(), q.value(e.features.row(l)).to_bits(), "row {l}");
        }
    }

    /// The fused pass on `e` (outputs pre-filled with NaN, so that a slot it leaves unwritten
    /// shows), asserted bit for bit equal to the plain target and values passes; returns its
    /// targets and values.
    #[track_caller]
    fn fused_equals_separate(
        q: &QFunction,
        e: &Episodes,
        links: &RowLinks,
        discount: f64,
    ) -> (Vec<f64>, Vec<f64>) {
        let n = e.rewards.len();
        let (mut y, mut v) = (vec![f64::NAN; n], vec![f64::NAN; n]);
        q.targets_and_values(
            &e.features,
            &e.next_bases,
            links,
            &e.rewards,
            &e.terminal,
            discount,
            &mut y,
            &mut v,
        )
        .unwrap();
        let (mut y_ref, mut v_ref) = (vec![0.0; n], vec![0.0; n]);
        rules::targets(
            q,
            &e.next_bases,
            &e.rewards,
            &e.terminal,
            discount,
            &mut y_ref,
        )
        .unwrap();
        rules::values(q, &e.features, &mut v_ref).unwrap();
        assert_eq!(bits(&y), bits(&y_ref), "targets");
        assert_eq!(bits(&v), bits(&v_ref), "values");
        (y, v)
    }

    #[test]
    fn fused_pass_is_bit_identical_to_the_separate_passes() {
        for seed in 0..4 {
            for n_actions in [1, 2, 3, 4, 5] {
                for m in [1, 3, 10, 20] {
                    for readout in [Readout::Sum, Readout::Mean] {
                        check(n_actions, m, readout, seed);
                    }
                }
            }
        }
    }

    #[test]
    fn non_finite_weights_reach_targets_and_values_as_in_the_separate_passes() {
        let (n_actions, m) = (3, 10);
        let e = episodes(n_actions, m, 6, 9);
        let links = RowLinks::new(&e.features, &e.next_bases, n_actions).unwrap();
        let n_features = m * 6 * n_actions;
        let mut weights = vec![0.25; n_features];
        // One NaN and one infinite weight, each read by some rows.
        weights[e.features.row(2)[4] as usize] = f64::NAN;
        weights[e.next_bases.row(7)[1] as usize + 1] = f64::INFINITY;
        let q = QFunction::from_weights(
            weights,
            Dims {
                n_features,
                n_grids: m,
                n_actions,
            },
            Readout::Mean,
        )
        .unwrap();
        let (y, v) = fused_equals_separate(&q, &e, &links, 1.0);
        assert!(v[2].is_nan() && y.iter().any(|x| x.is_infinite() || x.is_nan()));
    }

    #[test]
    fn links_of_hand_made_rows() {
        // Two grids, two actions. Row 1 = row 0's next bases + 1; row 2 adds 1 in one grid and 0
        // in the other; row 3 = row 2's next bases + 0; row 4 lies below row 3's next bases.
        let features = matrix(&[&[0, 8], &[3, 11], &[4, 13], &[6, 14], &[5, 14]]);
        let next = matrix(&[&[2, 10], &[4, 12], &[6, 14], &[6, 14], &[0, 8]]);
        let links = RowLinks::new(&features, &next, 2).unwrap();
        let got: Vec<_> = (0..5).map(|l| links.action(l)).collect();
        assert_eq!(got, [None, Some(1), None, Some(0), None]);
        assert_eq!(links.action(5), None);
        // With one action, the link with action 1 is not one.
        let links = RowLinks::new(&features, &next, 1).unwrap();
        assert_eq!(links.n_linked(), 1);
        let empty = FeatureMatrix::new(2).unwrap();
        let links = RowLinks::new(&empty, &empty, 2).unwrap();
        assert!(links.is_empty() && links.action(0).is_none());
    }

    #[test]
    fn mismatched_shapes_are_errors() {
        let features = matrix(&[&[0, 8], &[3, 11]]);
        let next = matrix(&[&[2, 10], &[4, 12]]);
        let short = matrix(&[&[2, 10]]);
        let wide = matrix(&[&[2, 10, 4], &[4, 12, 4]]);
        let shape = |e: CmacError| match e {
            CmacError::ShapeMismatch {
                what,
                expected,
                actual,
            } => (what, expected, actual),
            e => panic!("not a shape mismatch: {e}"),
        };
        assert_eq!(
            shape(RowLinks::new(&features, &short, 2).unwrap_err()),
            ("number of rows of the base matrix", 2, 1)
        );
        assert_eq!(
            shape(RowLinks::new(&features, &wide, 2).unwrap_err()),
            ("n_grids of the base matrix", 2, 3)
        );
        assert!(matches!(
            RowLinks::new(&features, &next, 0),
            Err(CmacError::InvalidParameter {
                field: "n_actions",
                ..
            })
        ));
        let q = QFunction::new(
            Dims {
                n_features: 16,
                n_grids: 2,
                n_actions: 2,
            },
            Readout::Sum,
        )
        .unwrap();
        let links = RowLinks::new(&features, &next, 2).unwrap();
        let other = RowLinks::new(&features, &next, 4).unwrap();
        let (r, t) = ([0.0; 2], [false; 2]);
        let (mut y, mut v, mut v1) = ([0.0; 2], [0.0; 2], [0.0; 1]);
        let err = |res: Result<(), CmacError>| shape(res.unwrap_err());
        assert_eq!(
            err(q.targets_and_values(&features, &next, &other, &r, &t, 0.9, &mut y, &mut v)),
            ("n_actions of the links", 2, 4)
        );
        assert_eq!(
            err(q.targets_and_values(&features, &next, &links, &r, &t, 0.9, &mut y, &mut v1)),
            ("length of values", 2, 1)
        );
        let one = RowLinks::new(&short, &short, 2).unwrap();
        assert_eq!(
            err(q.targets_and_values(&features, &next, &one, &r, &t, 0.9, &mut y, &mut v)),
            ("number of rows of the links", 2, 1)
        );
        assert_eq!(
            err(q.targets_and_values(&short, &next, &links, &r, &t, 0.9, &mut y, &mut v)),
            ("number of feature rows", 2, 1)
        );
        assert!(matches!(
            q.targets_and_values(&features, &next, &links, &r, &t, 1.5, &mut y, &mut v),
            Err(CmacError::InvalidParameter {
                field: "discount",
                ..
            })
        ));
    }
}
