//! Integration tests of `fqi-tiles`, one module per topic.

use std::collections::BTreeSet;
use std::f64::consts::PI;

use fqi_tiles::{DimensionParams, Layout, LayoutParams, Offsets};

/// The active features of (state, action) as a set.
fn active(layout: &Layout, state: &[f64], action: usize) -> BTreeSet<u32> {
    let mut out = vec![0; layout.n_grids()];
    layout.encode(state, action, &mut out);
    out.into_iter().collect()
}

/// The number of features two inputs share.
fn shared(layout: &Layout, a: &[f64], b: &[f64]) -> usize {
    active(layout, a, 0)
        .intersection(&active(layout, b, 0))
        .count()
}

fn mountain_car() -> Layout {
    LayoutParams::mountain_car().check().unwrap()
}

fn acrobot() -> Layout {
    LayoutParams::acrobot().check().unwrap()
}

/// Every input activates exactly `n_grids` distinct features below `n_features`, and the
/// encoders agree with each other.
mod active_features {
    use super::*;
    use proptest::prelude::*;

    #[track_caller]
    fn check(layout: &Layout, state: &[f64], action: usize) {
        let g = layout.n_grids();
        let mut base = vec![u32::MAX; g];
        layout.encode_base(state, &mut base);
        let mut features = vec![u32::MAX; g];
        layout.encode(state, action, &mut features);

        let distinct: BTreeSet<u32> = features.iter().copied().collect();
        assert_eq!(distinct.len(), g, "state {state:?}: features {features:?}");
        for (&b, &f) in base.iter().zip(&features) {
            assert!(
                (f as usize) < layout.n_features(),
                "feature {f} of {state:?}"
            );
            assert_eq!(
                b as usize % layout.n_actions(),
                0,
                "base {b} is not a multiple"
            );
            assert_eq!(
                f,
                b + action as u32,
                "actions of one (grid, cell) are adjacent"
            );
        }
        let iterated: Vec<u32> = layout.features(state, action).collect();
        assert_eq!(
            iterated, features,
            "iterator and encode differ for {state:?}"
        );
        assert_eq!(layout.features(state, action).len(), g);
        assert_eq!(layout.encode_base_batch(state), base);
        assert_eq!(layout.encode_batch(state, &[action as u32]), features);
    }

    /// Coordinates from two box widths below to two above the box.
    fn wide(lo: f64, hi: f64) -> std::ops::Range<f64> {
        let w = hi - lo;
        (lo - 2.0 * w)..(hi + 2.0 * w)
    }

    proptest! {
        #[test]
        fn mountain_car_states(x in wide(-2.0, 2.0), v in wide(-5.0, 5.0), a in 0usize..2) {
            check(&mountain_car(), &[x, v], a);
        }

        #[test]
        fn acrobot_states(
            t1 in wide(-PI, PI),
            t2 in wide(-PI, PI),
            v1 in wide(-4.0 * PI, 4.0 * PI),
            v2 in wide(-9.0 * PI, 9.0 * PI),
            a in 0usize..3,
        ) {
            check(&acrobot(), &[t1, t2, v1, v2], a);
        }

        #[test]
        fn random_offsets(x in wide(-2.0, 2.0), v in wide(-5.0, 5.0), seed in any::<u64>()) {
            let layout = LayoutParams::mountain_car()
                .with_offsets(Offsets::Random { seed })
                .check()
                .unwrap();
            check(&layout, &[x, v], 1);
        }

        #[test]
        fn batches_are_rows_of_single_encodings(
            rows in proptest::collection::vec(
                (wide(-PI, PI), wide(-PI, PI), wide(-20.0, 20.0), wide(-40.0, 40.0), 0u32..3),
                0..20,
            ),
        ) {
            let layout = acrobot();
            let states: Vec<f64> =
                rows.iter().flat_map(|r| [r.0, r.1, r.2, r.3]).collect();
            let actions: Vec<u32> = rows.iter().map(|r| r.4).collect();
            let batch = layout.encode_batch(&states, &actions);
            let base_batch = layout.encode_base_batch(&states);
            prop_assert_eq!(batch.len(), rows.len() * 20);
            for (i, (state, &action)) in states.chunks(4).zip(&actions).enumerate() {
                let mut out = vec![0; 20];
                layout.encode(state, action as usize, &mut out);
                prop_assert_eq!(&batch[i * 20..(i + 1) * 20], &out[..]);
                layout.encode_base(state, &mut out);
                prop_assert_eq!(&base_batch[i * 20..(i + 1) * 20], &out[..]);
            }
        }
    }

    #[test]
    fn non_finite_coordinates_still_activate_n_grids_features() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300] {
            check(&mountain_car(), &[x, 0.3], 1);
            check(&acrobot(), &[x, x, x, x], 2);
        }
        // NaN is documented to behave as lo.
        let layout = acrobot();
        assert_eq!(
            active(&layout, &[f64::NAN; 4], 0),
            active(&layout, &[-PI, -PI, -4.0 * PI, -9.0 * PI], 0)
        );
    }
}

/// Cell indices against a direct floor computation written here, independently of the crate.
mod cells {
    use super::*;
    use proptest::prelude::*;

    /// The cell of x in grid k along one dimension, straight from model.md §3; `None` when x is
    /// within 1e-9 cell widths of a cell boundary (where rounding may legitimately differ).
    fn reference_cell(
        dim: &DimensionParams,
        delta: u64,
        n_grids: u64,
        k: u64,
        x: f64,
    ) -> Option<u32> {
        let n = f64::from(dim.resolution);
        let w = (dim.hi - dim.lo) / n;
        let o = ((k * delta) % n_grids) as f64 / n_grids as f64 * w;
        let x = if dim.wraps {
            x
        } else {
            x.clamp(dim.lo, dim.hi)
        };
        let u = (x - dim.lo + o) / w;
        // At lo, u = o/w exactly; at hi the crate puts x at n cell widths exactly.
        let exact = !dim.wraps && (x == dim.lo || x == dim.hi);
        let u = if !dim.wraps && x == dim.hi {
            n + o / w
        } else {
            u
        };
        if !exact && (u - u.round()).abs() < 1e-9 {
            return None;
        }
        let c = u.floor() as i64;
        Some(if dim.wraps {
            c.rem_euclid(i64::from(dim.resolution)) as u32
        } else {
            c as u32
        })
    }

    /// Compares the cells and the base features of `state` in every grid with the reference.
    #[track_caller]
    fn check(params: &LayoutParams, delta: &[u64], state: &[f64]) -> bool {
        let layout = params.check().unwrap();
        let g = params.n_grids as u64;
        let mut base = vec![0; layout.n_grids()];
        layout.encode_base(state, &mut base);
        let n_cells: Vec<u32> = params
            .dims
            .iter()
            .map(|d| {
                if d.wraps {
                    d.resolution
                } else {
                    d.resolution + 1
                }
            })
            .collect();
        let per_grid: u32 = n_cells.iter().product::<u32>() * params.n_actions as u32;
        let mut cells = vec![0; state.len()];
        for k in 0..g {
            let Some(expected) = params
                .dims
                .iter()
                .zip(delta)
                .zip(state)
                .map(|((dim, &dj), &x)| reference_cell(dim, dj, g, k, x))
                .collect::<Option<Vec<u32>>>()
            else {
                return false;
            };
            layout.cells(state, k as usize, &mut cells);
            assert_eq!(cells, expected, "grid {k}, state {state:?}");
            // Row-major, dimension 0 most significant, actions innermost.
            let flat = expected
                .iter()
                .zip(&n_cells)
                .fold(0, |acc, (&c, &n)| acc * n + c);
            let feature = (k as u32 * per_grid) + flat * params.n_actions as u32;
            assert_eq!(base[k as usize], feature, "grid {k}, state {state:?}");
        }
        true
    }

    #[test]
    fn hand_computed_mountain_car_cells() {
        // w = 0.4 along x, 1 along ẋ; δ = (1, 3); state (−0.5, 0.3): (x − lo)/w = 3.75,
        // (ẋ − lo)/w = 5.3. Grid 3: u = (0.3, 0.9) → cells (4, 6).
        let layout = mountain_car();
        let mut cells = [0; 2];
        for (k, expected) in [
            (0, [3, 5]),
            (1, [3, 5]),
            (2, [3, 5]),
            (3, [4, 6]),
            (7, [4, 5]),
        ] {
            layout.cells(&[-0.5, 0.3], k, &mut cells);
            assert_eq!(cells, expected, "grid {k}");
        }
        // Grid 3 base feature: (3 · 121 + 4 · 11 + 6) · 2 = 826.
        let mut base = [0; 10];
        layout.encode_base(&[-0.5, 0.3], &mut base);
        assert_eq!(base[3], 826);
    }

    #[test]
    fn below_lo_on_a_wrapping_dimension_is_the_last_cell() {
        // A quarter cell below lo: floor(−0.25) = −1 ≡ 9 (mod 10); truncation would give 0.
        let params = LayoutParams::new(4, vec![DimensionParams::wrapping(-PI, PI, 10)], 1);
        let layout = params.check().unwrap();
        let w = 2.0 * PI / 10.0;
        let mut cells = [0];
        layout.cells(&[-PI - 0.25 * w], 0, &mut cells);
        assert_eq!(cells, [9]);
        // The offset decides: 0.3 cells below lo is cell 9 in grid 1 (u = 0.25: floor(−0.05)),
        // cell 0 in grid 2 (u = 0.5: floor(0.2)).
        layout.cells(&[-PI - 0.3 * w], 1, &mut cells);
        assert_eq!(cells, [9]);
        layout.cells(&[-PI - 0.3 * w], 2, &mut cells);
        assert_eq!(cells, [0]);
        assert!(check(&params, &[1], &[-PI - 0.3 * w]));
        check(&params, &[1], &[-PI - 0.25 * w]);
    }

    #[test]
    fn negative_box_with_uniform_offsets() {
        // A box entirely below zero: x − lo is positive but x is negative.
        let params = LayoutParams::new(
            5,
            vec![
                DimensionParams::bounded(-10.0, -2.0, 4),
                DimensionParams::wrapping(-3.0, -1.0, 5),
            ],
            3,
        )
        .with_offsets(Offsets::Uniform);
        for state in [
            [-9.3, -2.9],
            [-2.1, -1.1],
            [-5.55, -3.7],
            [-11.0, -0.05],
            [-1.5, -4.33],
            [-2.0, -2.9],
            [-10.0, -1.3],
        ] {
            assert!(
                check(&params, &[1, 1], &state),
                "{state:?} is on a boundary"
            );
        }
    }

    proptest! {
        #[test]
        fn mountain_car_matches_floor(x in -6.0..6.0f64, v in -15.0..15.0f64) {
            check(&LayoutParams::mountain_car(), &[1, 3], &[x, v]);
        }

        #[test]
        fn acrobot_matches_floor(
            t1 in -10.0..10.0f64,
            t2 in -10.0..10.0f64,
            v1 in -40.0..40.0f64,
            v2 in -90.0..90.0f64,
        ) {
            check(&LayoutParams::acrobot(), &[1, 3, 7, 9], &[t1, t2, v1, v2]);
        }

        #[test]
        fn many_dimensions_match_floor(
            state in proptest::collection::vec(-3.0..3.0f64, 9),
            wraps in proptest::collection::vec(any::<bool>(), 9),
        ) {
            // Nine dimensions: more than the encoder keeps on its stack, so the general path.
            let dims = wraps.iter().map(|&w| DimensionParams::new(-2.0, 2.0, 3, w)).collect();
            let params = LayoutParams::new(6, dims, 2);
            let delta: Vec<u64> = [1, 5, 7, 11, 13, 17, 19, 23, 25].into();
            check(&params, &delta, &state);
            let layout = params.check().unwrap();
            let mut out = vec![0; 6];
            layout.encode(&state, 1, &mut out);
            prop_assert!(layout.features(&state, 1).eq(out.iter().copied()));
        }

        #[test]
        fn explicit_displacement_matches_floor(
            x in -6.0..6.0f64,
            v in -15.0..15.0f64,
            d0 in 0u32..50,
            d1 in 0u32..50,
        ) {
            let params = LayoutParams::mountain_car()
                .with_offsets(Offsets::Explicit(vec![d0, d1]));
            check(&params, &[u64::from(d0), u64::from(d1)], &[x, v]);
        }
    }
}

/// With uniform offsets the overlap of x and x + h falls linearly with h.
mod generalisation {
    use super::*;

    /// Checks the number of features shared by `x` and `x + h·e_axis` in a 2-D layout with
    /// `n_grids` uniformly offset grids of width 1.
    #[track_caller]
    fn check(n_grids: usize, axis: usize, x: [f64; 2], h: f64, expected: usize) {
        let layout = LayoutParams::new(
            n_grids,
            vec![
                DimensionParams::bounded(0.0, 20.0, 20),
                DimensionParams::wrapping(0.0, 20.0, 20),
            ],
            2,
        )
        .with_offsets(Offsets::Uniform)
        .check()
        .unwrap();
        let mut y = x;
        y[axis] += h;
        assert_eq!(
            shared(&layout, &x, &y),
            expected,
            "{n_grids} grids, axis {axis}, h {h}"
        );
    }

    #[test]
    fn overlap_falls_linearly_to_zero_at_one_cell_width() {
        for n_grids in [1, 4, 10] {
            let spacing = 1.0 / n_grids as f64;
            for axis in [0, 1] {
                // x halfway between two boundaries of the combined lattice (spacing w/n_grids),
                // so that x + m·spacing is too, and the interval (x, x + h] holds exactly m
                // boundaries, one of each of m distinct grids.
                let x = [7.0 + 0.5 * spacing, 5.0 + 0.5 * spacing];
                for m in 0..=n_grids {
                    check(n_grids, axis, x, m as f64 * spacing, n_grids - m);
                }
                // Between lattice points the count lies between its neighbours.
                check(n_grids, axis, x, 0.4 * spacing, n_grids);
                check(n_grids, axis, x, 0.6 * spacing, n_grids - 1);
                // Beyond a cell width nothing is shared.
                check(n_grids, axis, x, 1.5, 0);
                check(n_grids, axis, x, 3.0, 0);
            }
        }
    }

    #[test]
    fn average_overlap_is_linear() {
        // Averaged over many x, the overlap at h is n_grids · (1 − h/w) for h ≤ w.
        let n_grids = 10;
        let layout = LayoutParams::new(n_grids, vec![DimensionParams::bounded(0.0, 100.0, 100)], 1)
            .with_offsets(Offsets::Uniform)
            .check()
            .unwrap();
        let xs: Vec<f64> = (0..1000).map(|i| 10.0 + i as f64 * 0.0791).collect();
        for h in [0.0, 0.13, 0.25, 0.5, 0.77, 1.0] {
            let mean = xs
                .iter()
                .map(|&x| shared(&layout, &[x], &[x + h]))
                .sum::<usize>() as f64
                / xs.len() as f64;
            let expected = n_grids as f64 * (1.0 - h);
            assert!(
                (mean - expected).abs() < 0.05,
                "h {h}: mean {mean}, expected {expected}"
            );
        }
    }
}

/// Wrapping dimensions join hi to lo.
mod wrapping {
    use super::*;

    #[test]
    fn ends_of_an_angle_share_features() {
        let layout = acrobot();
        for eps in [1e-9, 1e-6, 1e-3] {
            for axis in [0, 1] {
                let mut a = [0.1, -0.2, 1.0, -2.0];
                let mut b = a;
                a[axis] = -PI + eps;
                b[axis] = PI - eps;
                // Only grid 0 (offset 0) has a boundary at ±π; the others are at least w/20 away.
                assert_eq!(shared(&layout, &a, &b), 19, "axis {axis}, eps {eps}");
            }
        }
    }

    #[test]
    fn a_full_turn_gives_the_same_features() {
        let layout = acrobot();
        for turns in [-3.0, -1.0, 1.0, 2.0] {
            let a = [0.4, -2.9, 1.0, -2.0];
            let b = [0.4 + turns * 2.0 * PI, -2.9 - turns * 2.0 * PI, 1.0, -2.0];
            assert_eq!(
                active(&layout, &a, 1),
                active(&layout, &b, 1),
                "{turns} turns"
            );
        }
    }

    #[test]
    fn without_wrapping_the_ends_share_nothing() {
        let params = LayoutParams::new(20, vec![DimensionParams::bounded(-PI, PI, 10)], 3);
        let layout = params.check().unwrap();
        assert_eq!(shared(&layout, &[-PI + 1e-6], &[PI - 1e-6]), 0);
    }
}

/// The layout is fixed at construction.
mod order_independence {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_states(seed: u64, n: usize) -> Vec<[f64; 4]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                [
                    rng.random_range(-4.0..4.0),
                    rng.random_range(-4.0..4.0),
                    rng.random_range(-15.0..15.0),
                    rng.random_range(-30.0..30.0),
                ]
            })
            .collect()
    }

    #[track_caller]
    fn check(params: LayoutParams) {
        let states = random_states(7, 200);
        let first = params.check().unwrap();
        let forward: Vec<BTreeSet<u32>> = states.iter().map(|s| active(&first, s, 2)).collect();
        // The same layout, states in reverse order with other states encoded in between.
        let noise = random_states(8, 200);
        let mut backward = vec![BTreeSet::new(); states.len()];
        for (i, s) in states.iter().enumerate().rev() {
            active(&first, &noise[i], 0);
            backward[i] = active(&first, s, 2);
        }
        assert_eq!(forward, backward);
        // A second layout from the same parameters, fed one batch.
        let second = params.check().unwrap();
        let flat: Vec<f64> = states.iter().flatten().copied().collect();
        let batch = second.encode_batch(&flat, &vec![2; states.len()]);
        for (row, set) in batch.chunks(second.n_grids()).zip(&forward) {
            assert_eq!(&row.iter().copied().collect::<BTreeSet<u32>>(), set);
        }
    }

    #[test]
    fn all_offset_kinds() {
        check(LayoutParams::acrobot());
        check(LayoutParams::acrobot().with_offsets(Offsets::Uniform));
        check(LayoutParams::acrobot().with_offsets(Offsets::Random { seed: 3 }));
        check(LayoutParams::acrobot().with_hash_table_size(5000));
    }

    #[test]
    fn random_offsets_follow_the_seed() {
        let offsets = |seed| {
            let layout = LayoutParams::acrobot()
                .with_offsets(Offsets::Random { seed })
                .check()
                .unwrap();
            (0..20)
                .flat_map(|k| (0..4).map(move |j| (k, j)))
                .map(|(k, j)| layout.offset(k, j))
                .collect::<Vec<f64>>()
        };
        let a = offsets(11);
        assert_eq!(a, offsets(11), "same seed, same bits");
        assert_ne!(a, offsets(12));
        let w = [0.2 * PI, 0.2 * PI, 0.8 * PI, 1.8 * PI];
        for (i, &o) in a.iter().enumerate() {
            assert!(
                o >= 0.0 && o < w[i % 4],
                "offset {o} of dimension {}",
                i % 4
            );
        }
    }
}

/// The paper's layouts and the displacement vector.
mod layouts {
    use super::*;
    use approx::assert_relative_eq;
    use fqi_tiles::default_displacement;

    #[test]
    fn paper_layouts_have_the_expected_size() {
        let mc = mountain_car();
        assert_eq!(
            (mc.n_features(), mc.n_grids(), mc.n_actions(), mc.dim()),
            (2_420, 10, 2, 2)
        );
        let ac = acrobot();
        assert_eq!(
            (ac.n_features(), ac.n_grids(), ac.n_actions(), ac.dim()),
            (726_000, 20, 3, 4)
        );
        assert!(!ac.is_hashed());
    }

    /// The presets repeat the plants' boxes (tiles knows nothing of plants): check they agree.
    #[track_caller]
    fn check_box<const D: usize>(
        params: &LayoutParams,
        plant: &impl fqi_plants::Plant<D>,
        n_grids: usize,
    ) {
        assert_eq!(params.n_grids, n_grids);
        assert_eq!(params.n_actions, plant.n_actions());
        let state_box = plant.state_box();
        assert_eq!(params.dims.len(), D);
        for (dim, b) in params.dims.iter().zip(&state_box) {
            assert_eq!(
                (dim.lo, dim.hi, dim.wraps, dim.resolution),
                (b.lo, b.hi, b.wraps, 10)
            );
        }
    }

    #[test]
    fn presets_follow_the_plants() {
        check_box(
            &LayoutParams::mountain_car(),
            &fqi_plants::MountainCar::paper(),
            10,
        );
        check_box(&LayoutParams::acrobot(), &fqi_plants::Acrobot::paper(), 20);
    }

    #[test]
    fn default_displacement_is_the_first_odd_coprimes() {
        assert_eq!(default_displacement(10, 2), [1, 3]);
        assert_eq!(default_displacement(20, 4), [1, 3, 7, 9]);
        assert_eq!(default_displacement(10, 5), [1, 3, 7, 9, 11]);
        assert_eq!(default_displacement(9, 4), [1, 5, 7, 11]);
        assert_eq!(default_displacement(1, 3), [1, 3, 5]);
    }

    #[test]
    fn default_offsets_are_the_displacement_fractions() {
        let layout = acrobot();
        let w = [0.2 * PI, 0.2 * PI, 0.8 * PI, 1.8 * PI];
        for k in 0..20 {
            for (j, delta) in [1, 3, 7, 9].into_iter().enumerate() {
                let expected = ((k * delta) % 20) as f64 / 20.0 * w[j];
                assert_relative_eq!(layout.offset(k, j), expected, max_relative = 1e-12);
            }
        }
    }

    /// The number of distinct offsets along one dimension with displacement δ.
    fn distinct_offsets(n_grids: usize, delta: u32) -> usize {
        let layout = LayoutParams::new(n_grids, vec![DimensionParams::bounded(0.0, 1.0, 10)], 1)
            .with_offsets(Offsets::Explicit(vec![delta]))
            .check()
            .unwrap();
        let offsets: BTreeSet<u64> = (0..n_grids)
            .map(|k| layout.offset(k, 0).to_bits())
            .collect();
        offsets.len()
    }

    #[test]
    fn a_displacement_sharing_a_factor_repeats_offsets() {
        // δ = 5 with 20 grids: k·5 mod 20 takes only the values 0, 5, 10, 15, so grids k and
        // k + 4 coincide along that dimension.
        assert_eq!(distinct_offsets(20, 5), 4);
        assert_eq!(distinct_offsets(20, 15), 4);
        assert_eq!(distinct_offsets(20, 2), 10);
        assert_eq!(distinct_offsets(10, 5), 2);
        // In general there are n_grids / gcd(δ, n_grids); the default entries are coprime, so
        // all n_grids offsets differ in every dimension.
        fn gcd(a: usize, b: usize) -> usize {
            if b == 0 { a } else { gcd(b, a % b) }
        }
        for n_grids in [10, 20] {
            for delta in 1..45 {
                assert_eq!(
                    distinct_offsets(n_grids, delta),
                    n_grids / gcd(delta as usize, n_grids)
                );
            }
            for delta in default_displacement(n_grids, 4) {
                assert_eq!(distinct_offsets(n_grids, delta), n_grids, "δ {delta}");
            }
        }
    }

    #[test]
    fn uniform_offsets_are_the_diagonal() {
        let layout = LayoutParams::acrobot()
            .with_offsets(Offsets::Uniform)
            .check()
            .unwrap();
        let w = [0.2 * PI, 0.2 * PI, 0.8 * PI, 1.8 * PI];
        for k in 0..20 {
            for (j, wj) in w.iter().enumerate() {
                assert_relative_eq!(
                    layout.offset(k, j),
                    k as f64 / 20.0 * wj,
                    max_relative = 1e-12
                );
            }
        }
    }
}

/// Optional hashing into a table of given size.
mod hashing {
    use super::*;
    use proptest::prelude::*;

    /// Ten dimensions: 10 · 11¹⁰ · 4 features, too many for u32 indices without hashing.
    fn big(hash_table_size: usize) -> LayoutParams {
        LayoutParams::new(10, vec![DimensionParams::bounded(-1.0, 1.0, 10); 10], 4)
            .with_hash_table_size(hash_table_size)
    }

    #[track_caller]
    fn check(layout: &Layout, table_size: usize, state: &[f64], action: usize) {
        let g = layout.n_grids();
        assert!(layout.is_hashed());
        assert!(layout.n_features() <= table_size);
        assert_eq!(layout.n_features() % (g * layout.n_actions()), 0);
        let mut base = vec![0; g];
        layout.encode_base(state, &mut base);
        let mut features = vec![0; g];
        layout.encode(state, action, &mut features);
        let distinct: BTreeSet<u32> = features.iter().copied().collect();
        assert_eq!(distinct.len(), g);
        let block = layout.n_features() / g;
        for (k, (&b, &f)) in base.iter().zip(&features).enumerate() {
            assert!((f as usize) < layout.n_features());
            assert_eq!(b as usize % layout.n_actions(), 0);
            assert_eq!(f, b + action as u32);
            assert_eq!(b as usize / block, k, "grid {k} stays in its own block");
        }
        assert!(layout.features(state, action).eq(features.iter().copied()));
    }

    proptest! {
        #[test]
        fn indices_stay_in_the_table(
            state in proptest::collection::vec(-3.0..3.0f64, 10),
            action in 0usize..4,
            table_size in 40usize..100_000,
        ) {
            let layout = big(table_size).check().unwrap();
            check(&layout, table_size, &state, action);
        }

        #[test]
        fn hashed_acrobot(
            t1 in -4.0..4.0f64, t2 in -4.0..4.0f64, v1 in -15.0..15.0f64, v2 in -30.0..30.0f64,
            action in 0usize..3,
        ) {
            let layout = LayoutParams::acrobot().with_hash_table_size(1 << 16).check().unwrap();
            check(&layout, 1 << 16, &[t1, t2, v1, v2], action);
        }
    }

    #[test]
    fn table_size_is_rounded_down_to_whole_blocks() {
        assert_eq!(big(1000).check().unwrap().n_features(), 1000);
        assert_eq!(big(1001).check().unwrap().n_features(), 1000);
        assert_eq!(big(40).check().unwrap().n_features(), 40);
        assert!(big(10).check().is_err());
    }

    #[test]
    fn nearby_states_share_and_distant_ones_mostly_do_not() {
        // Hashing keeps the generalisation of the grids: a state and a copy moved by much less
        // than a cell share most features, and collisions are rare in a roomy table.
        let layout = big(1 << 20).check().unwrap();
        let x = [
            0.11, -0.23, 0.35, -0.47, 0.59, -0.61, 0.73, -0.85, 0.97, 0.05,
        ];
        let mut y = x;
        y[0] += 0.001;
        assert!(shared(&layout, &x, &y) >= 9);
        let mut far = 0;
        for i in 0..100 {
            let z: Vec<f64> = x
                .iter()
                .map(|v| (v + 0.37 * (i + 1) as f64).sin())
                .collect();
            far += shared(&layout, &x, &z);
        }
        assert!(far <= 5, "{far} features shared with 100 distant states");
    }
}

/// Validation errors name the field, the allowed range and the value; serde re-validates.
mod validation {
    use super::*;

    #[track_caller]
    fn check_err(params: LayoutParams, message: &str) {
        let error = params.check().unwrap_err();
        assert_eq!(error.to_string(), message);
        // Deserialising the same parameters as a layout gives the same error (JSON cannot
        // hold non-finite numbers).
        if params
            .dims
            .iter()
            .any(|d| !d.lo.is_finite() || !d.hi.is_finite())
        {
            return;
        }
        let json = serde_json::to_string(&params).unwrap();
        let serde_error = serde_json::from_str::<Layout>(&json).unwrap_err();
        assert!(serde_error.to_string().contains(message), "{serde_error}");
    }

    fn dims() -> Vec<DimensionParams> {
        vec![
            DimensionParams::bounded(-2.0, 2.0, 10),
            DimensionParams::wrapping(-PI, PI, 10),
        ]
    }

    fn with_dim(dimension: usize, dim: DimensionParams) -> LayoutParams {
        let mut dims = dims();
        dims[dimension] = dim;
        LayoutParams::new(10, dims, 2)
    }

    #[test]
    fn each_field() {
        check_err(
            LayoutParams::new(0, dims(), 2),
            "n_grids should be at least 1, but is 0",
        );
        check_err(
            LayoutParams::new(10, dims(), 0),
            "n_actions should be at least 1, but is 0",
        );
        check_err(
            LayoutParams::new(10, vec![], 2),
            "dims should hold at least 1 dimension, but holds 0",
        );
        check_err(
            with_dim(1, DimensionParams::wrapping(-PI, PI, 0)),
            "resolution of dimension 1 should be in [1, 4294967294], but is 0",
        );
        check_err(
            with_dim(0, DimensionParams::bounded(-1.0, 1.0, u32::MAX)),
            "resolution of dimension 0 should be in [1, 4294967294], but is 4294967295",
        );
        check_err(
            with_dim(0, DimensionParams::bounded(2.0, 2.0, 10)),
            "lo of dimension 0 should be below hi (2), but is 2",
        );
        check_err(
            with_dim(1, DimensionParams::bounded(3.0, -3.0, 10)),
            "lo of dimension 1 should be below hi (-3), but is 3",
        );
        check_err(
            with_dim(1, DimensionParams::bounded(f64::NAN, 1.0, 10)),
            "lo of dimension 1 should be finite, but is NaN",
        );
        check_err(
            with_dim(0, DimensionParams::bounded(0.0, f64::INFINITY, 10)),
            "hi of dimension 0 should be finite, but is inf",
        );
        check_err(
            with_dim(0, DimensionParams::bounded(-1e308, 1e308, 10)),
            "cell width (hi - lo) / resolution of dimension 0 should be finite and positive with \
             a finite inverse, but is inf",
        );
        check_err(
            LayoutParams::new(10, dims(), 2).with_offsets(Offsets::Explicit(vec![1, 3, 7])),
            "displacement vector should have 2 entries (one per dimension), but has 3",
        );
        check_err(
            LayoutParams::new(10, dims(), 2).with_hash_table_size(19),
            "hash_table_size should be in [20, 4294967295] (at least n_grids × n_actions), but is 19",
        );
        check_err(
            LayoutParams::new(10, dims(), 2).with_hash_table_size(1 << 32),
            "hash_table_size should be in [20, 4294967295] (at least n_grids × n_actions), but is \
             4294967296",
        );
        check_err(
            LayoutParams::new(10, vec![DimensionParams::bounded(-1.0, 1.0, 10); 10], 4),
            "n_features should be at most 4294967295 (indices are u32; enable hashing for larger \
             layouts), but is 1037496984040",
        );
    }

    #[test]
    fn serde_round_trip() {
        for params in [
            LayoutParams::mountain_car(),
            LayoutParams::acrobot(),
            LayoutParams::acrobot().with_offsets(Offsets::Random { seed: 99 }),
            LayoutParams::acrobot()
                .with_offsets(Offsets::Uniform)
                .with_hash_table_size(12345),
            LayoutParams::mountain_car().with_offsets(Offsets::Explicit(vec![3, 7])),
        ] {
            let layout = params.check().unwrap();
            let json = serde_json::to_string(&layout).unwrap();
            let back: Layout = serde_json::from_str(&json).unwrap();
            assert_eq!(back, layout);
            assert_eq!(back.params(), &params);
            assert_eq!(back.n_features(), layout.n_features());
            let state = vec![0.7; layout.dim()];
            assert_eq!(active(&back, &state, 1), active(&layout, &state, 1));
        }
    }

    #[test]
    fn serialized_form_and_defaults() {
        let json = r#"{"n_grids":10,"dims":[{"lo":-2.0,"hi":2.0,"resolution":10,"wraps":false},
            {"lo":-5.0,"hi":5.0,"resolution":10,"wraps":false}],"n_actions":2}"#;
        let layout: Layout = serde_json::from_str(json).unwrap();
        assert_eq!(layout, mountain_car());
        let random = r#"{"n_grids":10,"dims":[{"lo":-2.0,"hi":2.0,"resolution":10,"wraps":false}],
            "n_actions":2,"offsets":{"random":{"seed":5}}}"#;
        let layout: Layout = serde_json::from_str(random).unwrap();
        assert_eq!(layout.params().offsets, Offsets::Random { seed: 5 });
    }

    #[test]
    fn invalid_serialized_layouts_are_rejected() {
        let zero_grids = r#"{"n_grids":0,"dims":[{"lo":-2.0,"hi":2.0,"resolution":10,"wraps":false}],"n_actions":2}"#;
        let error = serde_json::from_str::<Layout>(zero_grids).unwrap_err();
        assert!(
            error
                .to_string()
                .contains("n_grids should be at least 1, but is 0"),
            "{error}"
        );
        let unknown = r#"{"n_grids":3,"dims":[{"lo":-2.0,"hi":2.0,"resolution":10,"wraps":false}],"n_actions":2,"grids":4}"#;
        let error = serde_json::from_str::<Layout>(unknown).unwrap_err();
        assert!(
            error.to_string().contains("unknown field `grids`"),
            "{error}"
        );
        let unknown_dim = r#"{"n_grids":3,"dims":[{"lo":-2.0,"hi":2.0,"resolution":10,"wrap":false}],"n_actions":2}"#;
        assert!(serde_json::from_str::<Layout>(unknown_dim).is_err());
    }
}
