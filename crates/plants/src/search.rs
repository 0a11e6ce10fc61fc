//! Exhaustive search over action sequences: the fewest steps from a state to a goal (model.md
//! §1.7), the reference against which a learned policy's score is read.

use nalgebra::SVector;

use crate::episode::check_state;
use crate::error::PlantsError;
use crate::plant::{Plant, Status};

/// The best that any sequence of actions achieves from a state, within a step limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reach {
    /// Some sequence reaches a goal state; the shortest takes this many steps (0 when the
    /// state is itself a goal).
    Goal(usize),
    /// Every sequence ends in a failure within the limit; the longest fails at this step.
    Failure(usize),
    /// No sequence reaches a goal within the limit, and some neither fails nor reaches one.
    Open,
}

impl Reach {
    /// The discounted return of the best sequence when the only rewards are `goal` on entering
    /// a goal and `failure` on entering a failure state (0 otherwise): γ^(T−1) times the
    /// reward of the terminal step T, and 0 for a goal start or an open state.
    pub fn discounted_return(self, discount: f64, goal: f64, failure: f64) -> f64 {
        match self {
            Reach::Goal(0) | Reach::Open => 0.0,
            Reach::Goal(t) => goal * discount.powi(t as i32 - 1),
            Reach::Failure(t) => failure * discount.powi(t as i32 - 1),
        }
    }
}

/// The fewest steps from `start` to a goal state over every action sequence of at most
/// `max_steps` steps, by iterative deepening: every sequence of length d is stepped for
/// d = 1, 2, … until one reaches a goal. A sequence stops at its first terminal step. When none
/// reaches a goal, [`Reach::Failure`] if every sequence fails (with the latest failure), else
/// [`Reach::Open`].
///
/// The cost grows with the number of sequences that neither fail nor reach a goal, up to
/// `n_actions^max_steps`: a plant whose failures prune it (Ernst et al.'s car on the hill, whose
/// box is small) is searched to 20 steps and more.
///
/// # Errors
/// [`PlantsError::NonFiniteState`] for a start state with a NaN or infinite value.
pub fn fewest_steps<P: Plant<D>, const D: usize>(
    plant: &P,
    start: &SVector<f64, D>,
    max_steps: usize,
) -> Result<Reach, PlantsError> {
    check_state(start)?;
    if plant.is_goal(start) {
        return Ok(Reach::Goal(0));
    }
    let mut longest = 0;
    for limit in 1..=max_steps {
        let mut open = false;
        if explore(plant, start, limit, 1, &mut longest, &mut open) {
            return Ok(Reach::Goal(limit));
        }
        if !open {
            return Ok(Reach::Failure(longest));
        }
    }
    Ok(Reach::Open)
}

/// Steps every action from `state` (at step `step` of the sequence) and, below `limit`, every
/// continuation: whether a goal is reached at step `limit`. Records the latest failure, and in
/// `open` whether some sequence is still going at `limit`. Shorter goals were ruled out by the
/// earlier limits.
fn explore<P: Plant<D>, const D: usize>(
    plant: &P,
    state: &SVector<f64, D>,
    limit: usize,
    step: usize,
    longest: &mut usize,
    open: &mut bool,
) -> bool {
    for action in 0..plant.n_actions() {
        let next = plant.step(state, action);
        match next.status {
            Status::Goal => return true,
            Status::Failure => *longest = (*longest).max(step),
            Status::Continuing if step == limit => *open = true,
            Status::Continuing => {
                if explore(plant, &next.next_state, limit, step + 1, longest, open) {
                    return true;
                }
            }
        }
    }
    false
}
