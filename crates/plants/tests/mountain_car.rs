//! Mountain car: the check values of model.md §1.3, the need for the split at x = 0, and the batched
//! step.

use fqi_plants::{Integrator, MountainCar, MountainCarParams, Plant, Status, Step, rk4, rollout};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{read_vectors, trajectories};

#[track_caller]
fn check(start: [f64; 2], actions: &[usize], expected_len: usize, expected_last: Status) {
    let car = MountainCar::paper();
    let steps = rollout(&car, &Vector2::from(start), actions).unwrap();
    assert_eq!(steps.len(), expected_len);
    for (k, step) in steps[..expected_len - 1].iter().enumerate() {
        assert_eq!(step.status, Status::Continuing, "step {}", k + 1);
        assert_eq!(step.reward, -1.0);
    }
    assert_eq!(steps[expected_len - 1].status, expected_last);
}

#[test]
fn sequence_from_minus_0_3_reaches_the_goal_at_step_17() {
    let actions = [[0; 5].as_slice(), &[1; 12]].concat();
    check([-0.3, 0.0], &actions, 17, Status::Goal);
    // Sixteen steps of it are not enough.
    check([-0.3, 0.0], &actions[..16], 16, Status::Continuing);
}

/// Depth-first search over all action sequences of `depth` steps, sharing prefixes: the number of
/// sequences that reach the goal within `depth` steps. Failure states end a branch.
fn goal_sequences(
    car: &MountainCar,
    state: Vector2<f64>,
    depth: usize,
    visited: &mut usize,
) -> usize {
    if depth == 0 {
        return 0;
    }
    (0..car.n_actions())
        .map(|a| {
            *visited += 1;
            let step = car.step(&state, a);
            match step.status {
                Status::Goal => 1,
                Status::Failure => 0,
                Status::Continuing => goal_sequences(car, step.next_state, depth - 1, visited),
            }
        })
        .sum()
}

#[test]
fn no_sequence_reaches_the_goal_from_minus_0_3_in_16_steps() {
    let car = MountainCar::paper();
    let mut visited = 0;
    assert_eq!(
        goal_sequences(&car, Vector2::new(-0.3, 0.0), 16, &mut visited),
        0
    );
    // Every one of the 2 + 4 + … + 2^16 prefixes was stepped (no branch ended early).
    assert_eq!(visited, (1 << 17) - 2);
    // The search is not vacuous: 17 steps do reach the goal.
    let mut visited = 0;
    assert!(goal_sequences(&car, Vector2::new(-0.3, 0.0), 17, &mut visited) >= 1);
}

/// The worst error over the vector rows of the car with `n_substeps` and the split at x = 0, or
/// plain RK4 on the field with the jump (`split` false). Plain RK4 is checked, step for step, to
/// be the textbook scheme on `derivative` (the tests' own `rk4`), bit for bit.
fn worst_error(n_substeps: usize, split: bool) -> f64 {
    let params = MountainCarParams {
        n_substeps,
        integrator: if split {
            Integrator::SplitAtZero
        } else {
            Integrator::PlainRk4
        },
        ..MountainCarParams::paper()
    };
    let car = MountainCar::new(params).unwrap();
    let rows = read_vectors("mountain_car.csv", 2);
    let mut worst = 0.0f64;
    for traj in trajectories(&rows) {
        let mut states = Vec::new();
        let mut actions = Vec::new();
        let mut reached = Vec::new();
        for pair in traj.windows(2) {
            let s = Vector2::new(pair[0].state[0], pair[0].state[1]);
            let action = pair[1].action.unwrap();
            let end = car.step(&s, action).next_state;
            if !split {
                let force = params.forces[action];
                let textbook = rk4(|y| car.derivative(y, force), &s, params.dt, n_substeps);
                assert_eq!(end, textbook, "plain RK4 from {s:?}");
            }
            states.push(s);
            actions.push(action);
            reached.push(end);
            let d = (end[0] - pair[1].state[0])
                .abs()
                .max((end[1] - pair[1].state[1]).abs());
            worst = worst.max(d);
        }
        // The batched step takes the same path, whichever integrator.
        let mut next = vec![car.step(&states[0], actions[0]); states.len()];
        car.step_batch(&states, &actions, &mut next);
        for (n, r) in next.iter().zip(&reached) {
            assert_eq!(n.next_state, *r);
        }
    }
    worst
}

#[test]
fn the_split_at_zero_is_what_meets_1e_6() {
    // model.md §1.3: plain RK4 with 10 sub-steps errs by up to 3e-2; with the split, 5.7e-6 (10)
    // and 3.8e-7 (20).
    let plain = worst_error(10, false);
    assert!(plain > 1e-3, "plain RK4, 10 sub-steps: {plain:e}");
    let plain20 = worst_error(20, false);
    assert!(plain20 > 1e-4, "plain RK4, 20 sub-steps: {plain20:e}");
    let split10 = worst_error(10, true);
    assert!(
        (1e-6..1e-5).contains(&split10),
        "split, 10 sub-steps: {split10:e}"
    );
    let split20 = worst_error(20, true);
    assert!(split20 < 1e-6, "split, 20 sub-steps: {split20:e}");
}

/// States that exercise both branches, the crossing, x = 0 itself and the failure bounds.
fn batch_states(n: usize) -> Vec<Vector2<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut states: Vec<Vector2<f64>> = vec![
        Vector2::new(0.0, 0.0),
        Vector2::new(-0.0, 0.0),
        Vector2::new(0.0, 1.0),
        Vector2::new(0.0, -1.0),
        Vector2::new(-1e-3, 1.0),
        Vector2::new(1e-3, -1.0),
        Vector2::new(-0.01, 0.05),
        Vector2::new(1.99, 4.99),
    ];
    while states.len() < n {
        let x = rng.random_range(-2.0..2.0);
        let v = rng.random_range(-5.0..5.0);
        // A third of the draws start close to the kink, where sub-steps cross it.
        if rng.random::<f64>() < 0.3 {
            states.push(Vector2::new(x * 0.01, v * 0.2));
        } else {
            states.push(Vector2::new(x, v));
        }
    }
    states
}

#[test]
fn batched_step_is_bit_identical_to_one_at_a_time() {
    let car = MountainCar::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    // 1003 lanes: 125 full lane groups and a remainder of three.
    let mut states = batch_states(1003);
    let mut crossings = 0;
    for _ in 0..30 {
        let actions: Vec<usize> = states.iter().map(|_| rng.random_range(0..2)).collect();
        let mut batched = vec![
            Step {
                next_state: Vector2::zeros(),
                reward: 0.0,
                status: Status::Continuing,
            };
            states.len()
        ];
        car.step_batch(&states, &actions, &mut batched);
        for ((s, &a), b) in states.iter().zip(&actions).zip(&batched) {
            let one = car.step(s, a);
            assert_eq!(
                one.next_state[0].to_bits(),
                b.next_state[0].to_bits(),
                "x from {s:?}"
            );
            assert_eq!(
                one.next_state[1].to_bits(),
                b.next_state[1].to_bits(),
                "xdot from {s:?}"
            );
            assert_eq!(one.status, b.status);
            assert_eq!(one.reward.to_bits(), b.reward.to_bits());
            if (s[0] < 0.0) != (one.next_state[0] < 0.0) {
                crossings += 1;
            }
        }
        // Keep stepping the episodes that go on; restart the others from fresh states.
        let fresh = batch_states(states.len());
        for (k, (s, b)) in states.iter_mut().zip(&batched).enumerate() {
            *s = if b.status == Status::Continuing {
                b.next_state
            } else {
                fresh[k]
            };
        }
    }
    assert!(crossings > 100, "only {crossings} steps crossed x = 0");
}

/// Every lane path on a batch of `n` states drawn from x ∈ `xs` (ẋ ∈ [−2, 2]) against
/// one-at-a-time stepping, bit for bit.
#[track_caller]
fn check_lanes(n: usize, xs: std::ops::Range<f64>) {
    let car = MountainCar::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    let states: Vec<Vector2<f64>> = (0..n)
        .map(|_| Vector2::new(rng.random_range(xs.clone()), rng.random_range(-2.0..2.0)))
        .collect();
    let actions: Vec<usize> = (0..n).map(|_| rng.random_range(0..2)).collect();
    let expected: Vec<Step<2>> = states
        .iter()
        .zip(&actions)
        .map(|(s, &a)| car.step(s, a))
        .collect();
    {
        let mut next = expected
            .iter()
            .map(|_| car.step(&Vector2::zeros(), 0))
            .collect::<Vec<_>>();
        car.step_batch(&states, &actions, &mut next);
        for (k, (e, b)) in expected.iter().zip(&next).enumerate() {
            assert_eq!(
                (
                    e.next_state[0].to_bits(),
                    e.next_state[1].to_bits(),
                    e.status
                ),
                (
                    b.next_state[0].to_bits(),
                    b.next_state[1].to_bits(),
                    b.status
                ),
                "{n} states in {xs:?}, lane {k} from {:?}",
                states[k]
            );
        }
    }
}

#[test]
fn the_batched_step_on_every_batch_shape_is_bit_identical() {
    // Batches that are empty, shorter than a block, a block and one more, a chunk (512) and
    // one more; states all left of the kink (blocks of one branch, the left's field alone),
    // all right of it (the right's), and on both sides (blocks of both, and crossings).
    for n in [0, 1, 5, 31, 32, 33, 100, 512, 513, 1100] {
        check_lanes(n, -1.2..-0.3);
        check_lanes(n, 0.3..0.9);
        check_lanes(n, -1.2..0.9);
    }
}
