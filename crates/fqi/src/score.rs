//! The discounted score of a greedy policy from fixed states (model.md §5.12): Ernst et al.'s J.

use fqi_plants::{Plant, Step};
use nalgebra::SVector;

use crate::approximator::ActionValues;

/// The discounted return Σ_t γ^t r_t of the greedy policy of `q` (the evaluation's rule,
/// [`ActionValues::greedy_action`]) from each of `starts`, each episode followed until it ends
/// (a goal or a failure) or for at most `max_steps` steps; 0 for a start that is a goal state.
///
/// The episodes advance together, one [`Plant::step_batch`] and one
/// [`ActionValues::greedy_actions`] per step, and each return is summed in step order, so the
/// returns are those of following each episode alone, bit for bit. Ernst et al.'s score J of a
/// policy is the mean of these returns over a grid of states.
pub fn discounted_returns<const D: usize, P: Plant<D>, Q: ActionValues>(
    plant: &P,
    q: &Q,
    starts: &[SVector<f64, D>],
    discount: f64,
    max_steps: usize,
) -> Vec<f64> {
    let mut returns = vec![0.0; starts.len()];
    // The episodes still going, their states and the discount of their next reward.
    let mut live: Vec<usize> = (0..starts.len())
        .filter(|&i| !plant.is_goal(&starts[i]))
        .collect();
    let mut states: Vec<SVector<f64, D>> = live.iter().map(|&i| starts[i]).collect();
    let mut weight = 1.0;
    let (mut actions, mut next) = (Vec::new(), Vec::new());
    for _ in 0..max_steps {
        if live.is_empty() {
            break;
        }
        actions.resize(live.len(), 0);
        q.greedy_actions(&states, &mut actions);
        let blank = Step {
            next_state: SVector::zeros(),
            reward: 0.0,
            status: fqi_plants::Status::Continuing,
        };
        next.resize(live.len(), blank);
        plant.step_batch(&states, &actions, &mut next);
        let mut kept = 0;
        for k in 0..live.len() {
            let i = live[k];
            returns[i] += weight * next[k].reward;
            if !next[k].status.is_terminal() {
                live[kept] = i;
                states[kept] = next[k].next_state;
                kept += 1;
            }
        }
        live.truncate(kept);
        states.truncate(kept);
        weight *= discount;
    }
    returns
}
