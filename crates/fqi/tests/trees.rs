//! Tree ensembles as approximators (`fqi::TreeEnsembles`, model.md §5.11), on Ernst et al.'s car
//! on the hill.

use fqi::{ActionValues, Approximator, ByAction, Transitions, TreeEnsembles};
use fqi_plants::{MountainCar, MountainCarParams, Plant};
use fqi_transitions::{Status, TransitionSet};
use fqi_trees::ForestParams;
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DISCOUNT: f64 = 0.95;

/// `n` random-action episodes of Ernst et al.'s protocol from (−0.5, 0), at most 200 steps each.
fn ernst_set(n: usize, seed: u64) -> TransitionSet {
    let car = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut set = TransitionSet::new(2, 2).unwrap();
    for _ in 0..n {
        let mut s = Vector2::new(-0.5, 0.0);
        for _ in 0..200 {
            let a = rng.random_range(0..2);
            let step = car.step(&s, a);
            let status = match step.status {
                fqi_plants::Status::Continuing => Status::Continuing,
                fqi_plants::Status::Goal => Status::Goal,
                fqi_plants::Status::Failure => Status::Failure,
            };
            let next = step.next_state;
            set.push(s.as_slice(), a as u32, step.reward, next.as_slice(), status)
                .unwrap();
            if step.status.is_terminal() {
                break;
            }
            s = next;
        }
    }
    set
}

fn ensembles(params: ForestParams, frozen: bool) -> TreeEnsembles {
    TreeEnsembles::new(params.check().unwrap(), 2, 2, 2005, frozen).unwrap()
}

fn small(mut params: ForestParams) -> ForestParams {
    params.n_trees = 10;
    params
}

/// Every state and next state of F with every action: the points where Q̂ is compared.
fn points(data: &Transitions<ByAction>) -> Vec<(Vec<f64>, usize)> {
    (0..data.len())
        .flat_map(|l| [data.state(l).to_vec(), data.next_state(l).to_vec()])
        .flat_map(|s| (0..2).map(move |u| (s.clone(), u)))
        .collect()
}

#[test]
fn the_batched_targets_and_values_are_the_provided_methods_numbers() {
    // Extra-Trees regrown, and totally randomized trees frozen (their second fit refits and
    // reads the next states at the leaves stored by the first).
    for (params, frozen) in [
        (ForestParams::extra_trees(2), false),
        (ForestParams::totally_randomized(), true),
    ] {
        check_reads(ensembles(small(params), frozen));
    }
}

fn check_reads(mut q: TreeEnsembles) {
    let data = Transitions::encoded(ernst_set(30, 1), &q).unwrap();
    let rewards = data.rewards().to_vec();
    assert!(q.fit(&data, &rewards).unwrap());
    let (mut y, mut v) = (vec![0.0; data.len()], vec![0.0; data.len()]);
    q.targets(&data, DISCOUNT, &mut y).unwrap();
    q.fit(&data, &y).unwrap();
    q.targets(&data, DISCOUNT, &mut y).unwrap();
    q.values(&data, &mut v).unwrap();
    let mut moved = 0;
    for l in 0..data.len() {
        let expected = if data.terminal()[l] {
            rewards[l]
        } else {
            rewards[l] + DISCOUNT * q.max_value(data.next_state(l))
        };
        assert_eq!(y[l].to_bits(), expected.to_bits(), "target {l}");
        let value = q.value(data.state(l), data.action(l));
        assert_eq!(v[l].to_bits(), value.to_bits(), "value {l}");
        moved += usize::from(y[l] != rewards[l]);
    }
    // The set reaches the goal, so bootstrapped targets are not all zero.
    assert!(moved > 0);
}

#[test]
fn frozen_totally_randomized_trees_iterate_a_contraction() {
    // Q̂_N(x) is a fixed average of the targets y_l = r_l + γ max_u Q̂_{N−1}(s′_l, u), so
    // max |Q̂_N − Q̂_{N−1}| over every state and next state of F shrinks by γ at least.
    let mut q = ensembles(small(ForestParams::totally_randomized()), true);
    let data = Transitions::encoded(ernst_set(40, 2), &q).unwrap();
    let points = points(&data);
    let read =
        |q: &TreeEnsembles| -> Vec<f64> { points.iter().map(|(s, u)| q.value(s, *u)).collect() };
    let mut before = read(&q);
    let mut distances = Vec::new();
    let mut first_structure = None;
    let mut y = vec![0.0; data.len()];
    for _ in 0..8 {
        q.targets(&data, DISCOUNT, &mut y).unwrap();
        q.fit(&data, &y).unwrap();
        let after = read(&q);
        let d = before
            .iter()
            .zip(&after)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        distances.push(d);
        before = after;
        let forests = [q.forest(0).unwrap().clone(), q.forest(1).unwrap().clone()];
        let first = first_structure.get_or_insert_with(|| forests.clone());
        assert!(first[0].same_structure(&forests[0]) && first[1].same_structure(&forests[1]));
    }
    assert!(distances[1] > 0.0, "{distances:?}");
    for w in distances.windows(2) {
        assert!(w[1] <= DISCOUNT * w[0] * (1.0 + 1e-12), "{distances:?}");
    }
}

#[test]
fn extra_trees_regrow_at_every_fit_and_frozen_trees_regrow_on_a_new_set() {
    let mut et = ensembles(small(ForestParams::extra_trees(2)), false);
    let data = Transitions::encoded(ernst_set(30, 3), &et).unwrap();
    let rewards = data.rewards().to_vec();
    et.fit(&data, &rewards).unwrap();
    let first = et.forest(1).unwrap().clone();
    let mut y = vec![0.0; data.len()];
    et.targets(&data, DISCOUNT, &mut y).unwrap();
    et.fit(&data, &y).unwrap();
    assert!(!first.same_structure(et.forest(1).unwrap()));

    let mut trt = ensembles(small(ForestParams::totally_randomized()), true);
    let small_set = Transitions::encoded(ernst_set(10, 4), &trt).unwrap();
    trt.fit(&small_set, small_set.rewards()).unwrap();
    let n = trt.forest(0).unwrap().n_samples();
    let large_set = Transitions::encoded(ernst_set(20, 4), &trt).unwrap();
    trt.fit(&large_set, large_set.rewards()).unwrap();
    assert!(trt.forest(0).unwrap().n_samples() > n);
}

#[test]
fn reset_returns_to_zero_and_refits_as_a_new_approximator() {
    let params = small(ForestParams::extra_trees(2));
    let mut q = ensembles(params, false);
    let data = Transitions::encoded(ernst_set(20, 5), &q).unwrap();
    let rewards = data.rewards().to_vec();
    q.fit(&data, &rewards).unwrap();
    q.fit(&data, &rewards).unwrap();
    q.reset();
    assert!(points(&data).iter().all(|(s, u)| q.value(s, *u) == 0.0));
    q.fit(&data, &rewards).unwrap();
    let mut fresh = ensembles(params, false);
    fresh.fit(&data, &rewards).unwrap();
    for (s, u) in points(&data) {
        assert_eq!(q.value(&s, u).to_bits(), fresh.value(&s, u).to_bits());
    }
}

#[test]
fn an_action_without_transitions_has_value_zero_and_a_wrong_dimension_is_refused() {
    let mut set = TransitionSet::new(2, 2).unwrap();
    set.push(&[0.0, 0.0], 1, 0.0, &[0.1, 0.0], Status::Continuing)
        .unwrap();
    set.push(&[0.1, 0.0], 1, 1.0, &[1.2, 0.0], Status::Goal)
        .unwrap();
    let mut q = ensembles(small(ForestParams::extra_trees(2)), false);
    let data = Transitions::encoded(set, &q).unwrap();
    q.fit(&data, &[0.5, 1.0]).unwrap();
    assert_eq!(q.value(&[0.0, 0.0], 0), 0.0);
    assert!(q.forest(0).is_none() && q.forest(1).is_some());
    let wrong = TransitionSet::new(3, 2).unwrap();
    assert!(Transitions::encoded(wrong, &q).is_err());
}

#[test]
fn the_batched_greedy_actions_are_the_one_at_a_time_rule() {
    let mut q = ensembles(small(ForestParams::extra_trees(2)), false);
    let data = Transitions::encoded(ernst_set(30, 6), &q).unwrap();
    let mut y = data.rewards().to_vec();
    for _ in 0..3 {
        q.fit(&data, &y).unwrap();
        q.targets(&data, DISCOUNT, &mut y).unwrap();
    }
    let states: Vec<Vector2<f64>> = (0..41)
        .flat_map(|i| {
            (0..41).map(move |j| Vector2::new(-1.0 + 0.05 * i as f64, -3.0 + 0.15 * j as f64))
        })
        .collect();
    let mut batched = vec![9; states.len()];
    q.greedy_actions(&states, &mut batched);
    let mut chosen = [0; 2];
    for (s, &a) in states.iter().zip(&batched) {
        assert_eq!(a, q.greedy_action(s.as_slice()), "at {s:?}");
        chosen[a] += 1;
    }
    assert!(chosen.iter().all(|&c| c > 0), "{chosen:?}");
}
