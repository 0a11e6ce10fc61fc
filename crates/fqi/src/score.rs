//! The discounted score of a greedy policy from fixed states (model.md §5.12): Ernst et al.'s J.

use fqi_plants::{BoxDimension, Plant, Status, Step};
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
    scored_episodes(plant, q, starts, discount, max_steps)
        .into_iter()
        .map(|e| e.discounted_return)
        .collect()
}

/// One scored test episode: its discounted return, its steps and how it ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ScoredEpisode {
    pub(crate) discounted_return: f64,
    /// Steps taken (0 for a goal start).
    pub(crate) steps: usize,
    /// `Goal` (a goal start too), `Failure`, or `Continuing` when cut at the step limit.
    pub(crate) status: Status,
}

/// The episodes of [`discounted_returns`], with their steps and ends.
pub(crate) fn scored_episodes<const D: usize, P: Plant<D>, Q: ActionValues>(
    plant: &P,
    q: &Q,
    starts: &[SVector<f64, D>],
    discount: f64,
    max_steps: usize,
) -> Vec<ScoredEpisode> {
    let mut episodes: Vec<ScoredEpisode> = starts
        .iter()
        .map(|s| ScoredEpisode {
            discounted_return: 0.0,
            steps: 0,
            status: if plant.is_goal(s) {
                Status::Goal
            } else {
                Status::Continuing
            },
        })
        .collect();
    // The episodes still going, their states and the discount of their next reward.
    let mut live: Vec<usize> = (0..starts.len())
        .filter(|&i| episodes[i].status == Status::Continuing)
        .collect();
    let mut states: Vec<SVector<f64, D>> = live.iter().map(|&i| starts[i]).collect();
    let mut weight = 1.0;
    let (mut actions, mut next) = (Vec::new(), Vec::new());
    for t in 1..=max_steps {
        if live.is_empty() {
            break;
        }
        actions.resize(live.len(), 0);
        q.greedy_actions(&states, &mut actions);
        next.resize(live.len(), blank_step());
        plant.step_batch(&states, &actions, &mut next);
        let mut kept = 0;
        for k in 0..live.len() {
            let episode = &mut episodes[live[k]];
            episode.discounted_return += weight * next[k].reward;
            episode.steps = t;
            episode.status = next[k].status;
            if !next[k].status.is_terminal() {
                live[kept] = live[k];
                states[kept] = next[k].next_state;
                kept += 1;
            }
        }
        live.truncate(kept);
        states.truncate(kept);
        weight *= discount;
    }
    episodes
}

/// A step to fill a buffer of steps with, each overwritten by the plant before it is read.
pub(crate) fn blank_step<const D: usize>() -> Step<D> {
    Step {
        next_state: SVector::zeros(),
        reward: 0.0,
        status: Status::Continuing,
    }
}

/// The grid of `points` points per dimension over `state_box`, ends included (point i of a
/// dimension at lo + i (hi − lo)/(points − 1)), the first dimension varying slowest: Ernst et
/// al.'s test states for the score J (model.md §5.12).
pub fn grid_states<const D: usize>(
    state_box: &[BoxDimension; D],
    points: u32,
) -> Vec<SVector<f64, D>> {
    let points = points.max(2) as usize;
    let total = (0..D).fold(1usize, |n, _| n.saturating_mul(points));
    (0..total)
        .map(|mut index| {
            let mut s = SVector::<f64, D>::zeros();
            for d in (0..D).rev() {
                let (i, b) = (index % points, &state_box[d]);
                index /= points;
                s[d] = b.lo + (b.hi - b.lo) / (points - 1) as f64 * i as f64;
            }
            s
        })
        .collect()
}
