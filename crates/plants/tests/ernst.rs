//! Ernst et al.'s car on the hill (`MountainCarParams::ernst`, model.md §1.7): the paper's dynamics
//! with Ernst et al.'s box, goal edge, start and rewards.

use fqi_plants::{
    MountainCar, MountainCarParams, Plant, PlantsError, Reach, Rewards, RightEdge, Status, Step,
    fewest_steps, rollout,
};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Ernst et al.'s rule, written from their definition: r = −1 and the end if p < −1 or |s| > 3,
/// r = +1 and the end if p > 1 and |s| ≤ 3, else 0.
fn ernst_rule(p: f64, s: f64) -> (Status, f64) {
    if p < -1.0 || s.abs() > 3.0 || p.is_nan() || s.is_nan() {
        (Status::Failure, -1.0)
    } else if p > 1.0 {
        (Status::Goal, 1.0)
    } else {
        (Status::Continuing, 0.0)
    }
}

/// States over and beyond Ernst et al.'s box, so that every outcome occurs.
fn states(n: usize) -> (Vec<Vector2<f64>>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(2005);
    let states = (0..n)
        .map(|_| Vector2::new(rng.random_range(-1.1..1.1), rng.random_range(-3.3..3.3)))
        .collect();
    let actions = (0..n).map(|_| rng.random_range(0..2)).collect();
    (states, actions)
}

#[test]
fn the_outcome_of_every_step_is_ernst_et_al_s_rule_of_its_next_state() {
    let ernst = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let paper = MountainCar::paper();
    let (states, actions) = states(20_000);
    let mut seen = [0usize; 3];
    for (s, &a) in states.iter().zip(&actions) {
        let step = ernst.step(s, a);
        // The same dynamics as the paper's car, bit for bit.
        assert_eq!(step.next_state, paper.step(s, a).next_state, "from {s:?}");
        let (status, reward) = ernst_rule(step.next_state[0], step.next_state[1]);
        assert_eq!((step.status, step.reward), (status, reward), "from {s:?}");
        seen[status as usize] += 1;
    }
    // Each outcome is tested many times over.
    assert!(seen.iter().all(|&n| n > 1_000), "{seen:?}");
}

#[test]
fn the_batched_step_keeps_the_status_and_reward() {
    let ernst = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let (states, actions) = states(3_000);
    let one_at_a_time: Vec<Step<2>> = states
        .iter()
        .zip(&actions)
        .map(|(s, &a)| ernst.step(s, a))
        .collect();
    let mut batched = one_at_a_time.clone();
    batched.iter_mut().for_each(|b| b.reward = f64::NAN);
    ernst.step_batch(&states, &actions, &mut batched);
    for (b, o) in batched.iter().zip(&one_at_a_time) {
        assert_eq!(b.next_state, o.next_state);
        assert_eq!(b.status, o.status);
        assert_eq!(b.reward.to_bits(), o.reward.to_bits());
    }
}

#[test]
fn the_right_edge_decides_what_lies_beyond_the_position_bound() {
    // From near the right edge with speed, the car ends beyond x = 1 at |ẋ| < 3.
    let from = Vector2::new(0.95, 2.0);
    let goal_edge = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let step = goal_edge.step(&from, 1);
    assert!(step.next_state[0] > 1.0 && step.next_state[1].abs() <= 3.0);
    assert_eq!((step.status, step.reward), (Status::Goal, 1.0));
    let failure_edge = MountainCar::new(MountainCarParams {
        right_edge: RightEdge::Failure,
        ..MountainCarParams::ernst()
    })
    .unwrap();
    let step = failure_edge.step(&from, 1);
    assert_eq!((step.status, step.reward), (Status::Failure, -1.0));
}

#[test]
fn the_box_s_edges_are_inside_it() {
    // The 17 × 17 grid of Ernst et al.'s score has states on every edge of the box: none of them
    // is terminal (p = 1 is not beyond the goal edge, p = −1 and |s| = 3 are not failures).
    let car = MountainCar::new(MountainCarParams::ernst()).unwrap();
    for (p, s) in [(1.0, 0.0), (1.0, -3.0), (-1.0, 3.0), (0.0, -3.0)] {
        assert!(!car.is_goal(&Vector2::new(p, s)), "({p}, {s})");
    }
    assert!(car.is_goal(&Vector2::new(1.0 + 1e-12, 0.0)));
}

#[test]
fn the_goal_edge_needs_the_goal_at_the_edge() {
    let params = MountainCarParams {
        goal_x: 0.5,
        ..MountainCarParams::ernst()
    };
    let error = MountainCar::new(params).unwrap_err();
    assert_eq!(
        error.to_string(),
        "goal_x should be in [1, 1] (x_limit, with right_edge = \"goal\"), but is 0.5"
    );
}

#[test]
fn episodes_start_at_the_bottom_at_rest() {
    let car = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..10 {
        assert_eq!(car.sample_start(&mut rng), Vector2::new(-0.5, 0.0));
    }
    let [x, xdot] = car.state_box();
    assert_eq!((x.lo, x.hi, xdot.lo, xdot.hi), (-1.0, 1.0, -3.0, 3.0));
}

#[test]
fn the_paper_s_parameters_serialize_without_the_new_fields() {
    let json = serde_json::to_value(MountainCarParams::paper()).unwrap();
    assert!(
        json.get("right_edge").is_none() && json.get("rewards").is_none(),
        "{json}"
    );
    let ernst = MountainCarParams::ernst();
    let json = serde_json::to_string(&ernst).unwrap();
    assert!(json.contains(r#""right_edge":"goal""#), "{json}");
    assert!(
        json.contains(r#""rewards":{"continuing":0.0,"goal":1.0,"failure":-1.0}"#),
        "{json}"
    );
    assert_eq!(
        serde_json::from_str::<MountainCarParams>(&json).unwrap(),
        ernst
    );
    assert_eq!(Rewards::PAPER.of(Status::Failure), Status::Failure.reward());
}

#[test]
fn a_reward_that_is_not_finite_is_refused_by_name() {
    let params = MountainCarParams {
        rewards: Rewards {
            goal: f64::INFINITY,
            ..Rewards::ERNST
        },
        ..MountainCarParams::ernst()
    };
    let error = params.check().unwrap_err();
    assert!(
        matches!(
            error,
            PlantsError::NonFinite {
                field: "rewards.goal",
                ..
            }
        ),
        "{error:?}"
    );
}

/// The best of every action sequence of `len` steps, enumerated as bit patterns and stepped
/// with `rollout`: the earliest goal, else the latest failure if every sequence fails.
fn brute_force(car: &MountainCar, start: Vector2<f64>, len: usize) -> Reach {
    let (mut goal, mut failure, mut open) = (None::<usize>, 0, false);
    for bits in 0..1u32 << len {
        let actions: Vec<usize> = (0..len).map(|k| (bits >> k & 1) as usize).collect();
        let steps = rollout(car, &start, &actions).unwrap();
        let last = steps.last().unwrap();
        match last.status {
            Status::Goal => goal = Some(goal.map_or(steps.len(), |g| g.min(steps.len()))),
            Status::Failure => failure = failure.max(steps.len()),
            Status::Continuing => open = true,
        }
    }
    match goal {
        Some(t) => Reach::Goal(t),
        None if open => Reach::Open,
        None => Reach::Failure(failure),
    }
}

#[test]
fn the_search_finds_what_enumerating_every_sequence_finds() {
    let car = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let mut kinds = [0; 3];
    // Grid states of Ernst et al.'s score whose answer lies within 12 steps.
    for (p, s) in [
        (0.875, 1.5),
        (0.5, 0.75),
        (0.25, 1.875),
        (-0.25, 2.25),
        (-1.0, -3.0),
        (0.75, -3.0),
        (-0.875, -1.5),
        (0.0, 0.0),
    ] {
        let start = Vector2::new(p, s);
        let found = fewest_steps(&car, &start, 12).unwrap();
        assert_eq!(found, brute_force(&car, start, 12), "from ({p}, {s})");
        kinds[match found {
            Reach::Goal(_) => 0,
            Reach::Failure(_) => 1,
            Reach::Open => 2,
        }] += 1;
    }
    assert!(kinds.iter().all(|&k| k > 0), "{kinds:?}");
}

#[test]
fn the_search_finds_the_paper_s_17_step_optimum() {
    // model.md §1.3: from (−0.3, 0) the paper's car needs 17 steps, and no 16-step sequence
    // reaches the goal.
    let car = MountainCar::paper();
    let start = Vector2::new(-0.3, 0.0);
    assert_eq!(fewest_steps(&car, &start, 16).unwrap(), Reach::Open);
    assert_eq!(fewest_steps(&car, &start, 20).unwrap(), Reach::Goal(17));
    assert_eq!(
        fewest_steps(&car, &Vector2::new(1.5, 0.0), 5).unwrap(),
        Reach::Goal(0)
    );
    assert!(fewest_steps(&car, &Vector2::new(f64::NAN, 0.0), 5).is_err());
}

#[test]
fn a_reach_s_return_is_discounted_from_the_terminal_step() {
    assert_eq!(Reach::Goal(1).discounted_return(0.95, 1.0, -1.0), 1.0);
    assert!((Reach::Goal(3).discounted_return(0.95, 1.0, -1.0) - 0.9025).abs() < 1e-15);
    assert_eq!(Reach::Failure(1).discounted_return(0.95, 1.0, -1.0), -1.0);
    assert_eq!(Reach::Goal(0).discounted_return(0.95, 1.0, -1.0), 0.0);
    assert_eq!(Reach::Open.discounted_return(0.95, 1.0, -1.0), 0.0);
}
