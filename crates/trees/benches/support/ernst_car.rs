//! Ernst, Geurts & Wehenkel's (2005, §5.3) car-on-the-hill data and one Extra-Trees fitted Q
//! iteration on it, for the benchmarks of `fqi-trees` (its criterion bench, its examples, and
//! `cargo xtask bench`, which include this file by path so that the protocol is written once).
//!
//! The protocol: episodes from (p, s) = (−0.5, 0), each action (u = −4 or +4) drawn uniformly
//! at random, each running until it ends: r = −1 and the end if p < −1 or |s| > 3, r = +1 and
//! the end if p > 1 and |s| ≤ 3, else r = 0: the plant `MountainCarParams::ernst()`, the
//! paper's dynamics (m = 1, g = 9.81, u = ±4, dt = 0.1 s) with these bounds and rewards. Ernst
//! et al. report 58,090 transitions for 1,000 episodes, 18 of them with r = +1.

#![allow(dead_code, unreachable_pub)]

use fqi_plants::{MountainCar, MountainCarParams, Plant};
use fqi_trees::{Forest, TreesError, ValidForestParams};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Ernst et al.'s discount for the car on the hill.
pub const DISCOUNT: f64 = 0.95;

/// Transitions (p, s, u, r, p′, s′, end) in episode order.
#[derive(Debug, Clone, Default)]
pub struct CarTransitions {
    /// (p, s) of every transition, row-major.
    pub states: Vec<f64>,
    /// The action index (0: u = −4, 1: u = +4).
    pub actions: Vec<usize>,
    /// The reward: −1, 0 or +1.
    pub rewards: Vec<f64>,
    /// (p′, s′), row-major.
    pub next_states: Vec<f64>,
    /// Whether the transition ends its episode (its target is its reward).
    pub terminal: Vec<bool>,
    /// The number of episodes.
    pub n_episodes: usize,
}

impl CarTransitions {
    /// The number of transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// The number of transitions with r = +1.
    pub fn n_goal(&self) -> usize {
        self.rewards.iter().filter(|&&r| r > 0.0).count()
    }
}

/// `n_episodes` episodes of Ernst et al.'s protocol, actions drawn from ChaCha8 seeded with
/// `seed` (`seed_from_u64`), one `random_range(0..2)` per step.
pub fn ernst_car_transitions(n_episodes: usize, seed: u64) -> CarTransitions {
    let car = MountainCar::new(MountainCarParams::ernst()).expect("Ernst et al.'s car is valid");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = CarTransitions {
        n_episodes,
        ..CarTransitions::default()
    };
    for _ in 0..n_episodes {
        let mut state = Vector2::new(-0.5, 0.0);
        loop {
            let action = rng.random_range(0..2);
            let step = car.step(&state, action);
            let (reward, end) = (step.reward, step.status.is_terminal());
            t.states.extend_from_slice(state.as_slice());
            t.actions.push(action);
            t.rewards.push(reward);
            t.next_states.extend_from_slice(step.next_state.as_slice());
            t.terminal.push(end);
            if end {
                break;
            }
            state = step.next_state;
        }
    }
    t
}

/// The transitions split by action: the training inputs of each action's ensemble and the
/// transitions they come from.
#[derive(Debug, Clone)]
pub struct ByAction {
    /// Per action, the states (p, s) of its transitions, row-major.
    pub inputs: [Vec<f64>; 2],
    /// Per action, the indices of its transitions.
    pub rows: [Vec<usize>; 2],
    /// For every transition, its row in its action's ensemble.
    pub position: Vec<usize>,
}

impl ByAction {
    /// Splits `t` by action.
    pub fn new(t: &CarTransitions) -> Self {
        let mut by = Self {
            inputs: [Vec::new(), Vec::new()],
            rows: [Vec::new(), Vec::new()],
            position: Vec::with_capacity(t.len()),
        };
        for (l, &a) in t.actions.iter().enumerate() {
            by.position.push(by.rows[a].len());
            by.inputs[a].extend_from_slice(&t.states[2 * l..2 * l + 2]);
            by.rows[a].push(l);
        }
        by
    }
}

/// How [`fqi_iteration`] gets Q̂(s′, u).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NextValues {
    /// Every next state is looked up in both ensembles.
    Predict,
    /// A next state that is the state of the episode's next transition, taken with action u, is a
    /// training input of u's ensemble, and its value there comes from the leaves that hold it
    /// ([`Forest::training_predictions`], the same bits); every other next state is looked up.
    Linked,
}

/// One fitted Q iteration: fits Q̂(·, u) for both actions on the current `targets` (one per
/// transition), then gives the next targets y = r, or r + γ max_u Q̂(s′, u) for a transition that
/// does not end its episode. Action u's ensemble is fitted with seed `seed + u`.
///
/// # Errors
/// Those of [`Forest::fit`].
pub fn fqi_iteration(
    params: &ValidForestParams,
    t: &CarTransitions,
    by: &ByAction,
    targets: &[f64],
    seed: u64,
    next_values: NextValues,
) -> Result<Vec<f64>, TreesError> {
    let mut q = [vec![0.0; t.len()], vec![0.0; t.len()]];
    for (a, q) in q.iter_mut().enumerate() {
        let y: Vec<f64> = by.rows[a].iter().map(|&l| targets[l]).collect();
        let forest = Forest::fit(params, &by.inputs[a], 2, &y, seed.wrapping_add(a as u64))?;
        match next_values {
            NextValues::Predict => forest.predict_into(&t.next_states, q)?,
            NextValues::Linked => {
                let training = forest.training_predictions();
                let linked = |l: usize| !t.terminal[l] && t.actions[l + 1] == a;
                let lookup: Vec<usize> = (0..t.len()).filter(|&l| !linked(l)).collect();
                let states: Vec<f64> = lookup
                    .iter()
                    .flat_map(|&l| [t.next_states[2 * l], t.next_states[2 * l + 1]])
                    .collect();
                let looked_up = forest.predict(&states)?;
                for (&l, v) in lookup.iter().zip(looked_up) {
                    q[l] = v;
                }
                for l in (0..t.len()).filter(|&l| linked(l)) {
                    q[l] = training[by.position[l + 1]];
                }
            }
        }
    }
    Ok((0..t.len())
        .map(|l| {
            if t.terminal[l] {
                t.rewards[l]
            } else {
                t.rewards[l] + DISCOUNT * q[0][l].max(q[1][l])
            }
        })
        .collect())
}

/// The targets of iteration `n` (n = 0: the rewards, Q̂₀ = 0), by `n` iterations from Q̂₀ with
/// seeds `seed + 2 i`.
///
/// # Errors
/// Those of [`Forest::fit`].
pub fn targets_after(
    params: &ValidForestParams,
    t: &CarTransitions,
    by: &ByAction,
    n: usize,
    seed: u64,
) -> Result<Vec<f64>, TreesError> {
    let mut y = t.rewards.clone();
    for i in 0..n {
        y = fqi_iteration(
            params,
            t,
            by,
            &y,
            seed.wrapping_add(2 * i as u64),
            NextValues::Linked,
        )?;
    }
    Ok(y)
}
