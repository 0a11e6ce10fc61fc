//! ε-greedy exploration with the current Q̂ (model.md §5.2): the first step of each round of the
//! paper's Fig. 1, which makes F grow.

use fqi_plants::Plant;
use nalgebra::SVector;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::approximator::ActionValues;
use crate::error::FqiError;
use crate::transitions::Transitions;

/// Collects one ε-greedy episode into `data`: with probability ε a uniform action, else the
/// greedy action of `q` with ties broken uniformly at random. The coin is drawn at every step, so
/// the stream is used the same way for every ε. A start in a goal state counts as an episode with
/// no transition; an episode cut by `max_steps` ends truncated.
///
/// # Errors
/// [`FqiError::Transitions`] if the plant steps to a state the set does not take (non-finite).
pub(crate) fn explore_episode<const D: usize, P: Plant<D>, Q: ActionValues, E>(
    plant: &P,
    q: &Q,
    epsilon: f64,
    max_steps: usize,
    rng: &mut ChaCha8Rng,
    data: &mut Transitions<E>,
) -> Result<(), FqiError> {
    let n_actions = plant.n_actions();
    let mut state: SVector<f64, D> = plant.sample_start(rng);
    data.begin_episode();
    if plant.is_goal(&state) {
        return Ok(());
    }
    for _ in 0..max_steps {
        let action = if rng.random::<f64>() < epsilon {
            rng.random_range(0..n_actions)
        } else {
            q.greedy_action_random_ties(state.as_slice(), rng)
        };
        let step = plant.step(&state, action);
        data.push(
            state.as_slice(),
            action,
            step.reward,
            step.next_state.as_slice(),
            step.status,
        )?;
        if step.status.is_terminal() {
            return Ok(());
        }
        state = step.next_state;
    }
    data.truncate_episode();
    Ok(())
}
