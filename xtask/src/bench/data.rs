//! The inputs of the learner and encoder figures: real episodes of the plants, encoded with the
//! paper's layouts; the recipe of `crates/cmac/benches/learners.rs`, kept here so that `fqi-cmac`
//! stays plant-free.

use fqi_cmac::FeatureMatrix;
use fqi_plants::Plant;
use fqi_tiles::{Layout, LayoutParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One learning problem: a transition set of real episodes, encoded.
pub(crate) struct Problem {
    /// The layout the inputs were encoded with.
    pub(crate) layout: Layout,
    /// The states of the transitions, row-major (`layout.dim()` values per transition).
    pub(crate) states: Vec<f64>,
    /// The training inputs: the features of (state, action), one row per transition.
    pub(crate) inputs: FeatureMatrix,
    /// The base features (action 0) of the next states.
    pub(crate) next_bases: FeatureMatrix,
    /// The rewards.
    pub(crate) rewards: Vec<f64>,
    /// Whether each transition ended its episode in a goal or a failure.
    pub(crate) terminal: Vec<bool>,
}

impl Problem {
    /// The number of transitions.
    pub(crate) fn len(&self) -> usize {
        self.rewards.len()
    }
}

/// A policy from a state: an action index.
pub(crate) type Policy = fn(&[f64], &mut ChaCha8Rng) -> usize;

/// Uniformly random actions: the paper's first exploration round (ε = 1).
pub(crate) fn random_policy(n_actions: usize) -> Policy {
    match n_actions {
        2 => |_, rng| rng.random_range(0..2),
        _ => |_, rng| rng.random_range(0..3),
    }
}

/// An ε-greedy (ε = 0.1) energy-pumping acrobot policy (torque along θ̇₁), standing in for the
/// later rounds, whose episodes cover far more of the state box than random ones.
pub(crate) fn swing_policy(s: &[f64], rng: &mut ChaCha8Rng) -> usize {
    if rng.random::<f64>() < 0.1 {
        rng.random_range(0..3)
    } else if s[2] > 0.0 {
        2
    } else {
        0
    }
}

/// `n_transitions` transitions of episodes of `plant` under `policy` (at most `max_steps` steps
/// each; goal starts are skipped, they hold no transition), encoded with `params`.
pub(crate) fn problem<P: Plant<D>, const D: usize>(
    plant: &P,
    params: &LayoutParams,
    policy: Policy,
    n_transitions: usize,
    max_steps: usize,
) -> Problem {
    let layout = params
        .check()
        .expect("the paper's layouts are valid parameters");
    let n_grids = layout.n_grids();
    let mut rng = ChaCha8Rng::seed_from_u64(2007);
    let mut states = Vec::with_capacity(n_transitions * D);
    let mut inputs = Vec::with_capacity(n_transitions * n_grids);
    let mut next = Vec::with_capacity(n_transitions * n_grids);
    let (mut rewards, mut terminal) = (Vec::new(), Vec::new());
    let mut b = vec![0u32; n_grids];
    while rewards.len() < n_transitions {
        let mut state = plant.sample_start(&mut rng);
        if plant.is_goal(&state) {
            continue;
        }
        for _ in 0..max_steps {
            let action = policy(state.as_slice(), &mut rng);
            let step = plant.step(&state, action);
            states.extend_from_slice(state.as_slice());
            layout.encode_base(state.as_slice(), &mut b);
            inputs.extend(b.iter().map(|&x| x + action as u32));
            layout.encode_base(step.next_state.as_slice(), &mut b);
            next.extend_from_slice(&b);
            rewards.push(step.reward);
            terminal.push(step.status.is_terminal());
            state = step.next_state;
            if step.status.is_terminal() || rewards.len() == n_transitions {
                break;
            }
        }
    }
    Problem {
        inputs: FeatureMatrix::from_vec(inputs, n_grids).expect("rows of n_grids indices"),
        next_bases: FeatureMatrix::from_vec(next, n_grids).expect("rows of n_grids indices"),
        layout,
        states,
        rewards,
        terminal,
    }
}
