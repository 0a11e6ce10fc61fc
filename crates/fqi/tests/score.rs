//! The discounted score of a greedy policy (`fqi::discounted_returns`, model.md §5.12).

use fqi::{ActionValues, discounted_returns};
use fqi_plants::{MountainCar, MountainCarParams, Plant, rollout};
use nalgebra::Vector2;

/// Q̂(s, u) = u: the greedy action is always the last.
struct PushRight;

impl ActionValues for PushRight {
    fn n_actions(&self) -> usize {
        2
    }
    fn value(&self, _: &[f64], action: usize) -> f64 {
        action as f64
    }
}

/// Q̂(s, u) prefers the action that pushes along the velocity (energy pumping).
struct Pump;

impl ActionValues for Pump {
    fn n_actions(&self) -> usize {
        2
    }
    fn value(&self, s: &[f64], action: usize) -> f64 {
        if (s[1] >= 0.0) == (action == 1) {
            1.0
        } else {
            0.0
        }
    }
}

fn ernst_grid() -> Vec<Vector2<f64>> {
    (0..17)
        .flat_map(|i| {
            (0..17).map(move |j| Vector2::new(-1.0 + 0.125 * i as f64, -3.0 + 0.375 * j as f64))
        })
        .collect()
}

/// Each episode on its own: the greedy action, a step, the reward weighted by γ^t.
fn one_at_a_time<Q: ActionValues>(
    car: &MountainCar,
    q: &Q,
    start: Vector2<f64>,
    max_steps: usize,
) -> f64 {
    let (mut s, mut ret, mut weight) = (start, 0.0, 1.0);
    if car.is_goal(&s) {
        return 0.0;
    }
    for _ in 0..max_steps {
        let step = car.step(&s, q.greedy_action(s.as_slice()));
        ret += weight * step.reward;
        if step.status.is_terminal() {
            break;
        }
        s = step.next_state;
        weight *= 0.95;
    }
    ret
}

#[test]
fn the_returns_are_those_of_each_episode_alone() {
    let car = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let grid = ernst_grid();
    let returns = discounted_returns(&car, &Pump, &grid, 0.95, 1000);
    let mut goals = 0;
    for (s, r) in grid.iter().zip(&returns) {
        assert_eq!(
            r.to_bits(),
            one_at_a_time(&car, &Pump, *s, 1000).to_bits(),
            "from {s:?}"
        );
        goals += usize::from(*r > 0.0);
    }
    // Energy pumping reaches the goal from part of the grid (84 states) and fails elsewhere:
    // both kinds of return are compared.
    assert!(goals > 50 && returns.iter().any(|&r| r < 0.0), "{goals}");
}

#[test]
fn a_return_is_the_discounted_reward_of_the_terminal_step() {
    // With Ernst et al.'s rewards only the last step pays: γ^(T−1) r_T, from an open-loop rollout.
    let car = MountainCar::new(MountainCarParams::ernst()).unwrap();
    let starts = [
        Vector2::new(0.5, 1.0),
        Vector2::new(-0.9, -2.5),
        Vector2::new(1.0, 0.0),
    ];
    let returns = discounted_returns(&car, &PushRight, &starts, 0.95, 1000);
    for (s, r) in starts.iter().zip(&returns) {
        let steps = rollout(&car, s, &[1; 1000]).unwrap();
        let last = steps.last().unwrap();
        assert!(last.status.is_terminal());
        let expected = 0.95f64.powi(steps.len() as i32 - 1) * last.reward;
        assert!(
            (r - expected).abs() < 1e-12,
            "from {s:?}: {r} against {expected}"
        );
    }
    // A goal start scores 0; an episode cut by the step limit scores the rewards so far (0 here).
    let paper = MountainCar::paper();
    assert_eq!(
        discounted_returns(&paper, &PushRight, &[Vector2::new(1.5, 0.0)], 0.95, 10),
        [0.0]
    );
    assert_eq!(
        discounted_returns(&car, &Pump, &[Vector2::new(-0.5, 0.0)], 0.95, 3),
        [0.0]
    );
}
