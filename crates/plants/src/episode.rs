//! A Gymnasium-style episode runner and open-loop rollouts (model.md §1.5).

use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::PlantsError;
use crate::plant::{Plant, Status, Step};

/// What [`Episode::step`] returns, in Gymnasium's shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStep<const D: usize> {
    /// The state reached.
    pub state: SVector<f64, D>,
    /// The reward of the transition (model.md §1.5).
    pub reward: f64,
    /// The status of the state reached.
    pub status: Status,
    /// Whether the state reached is terminal (a goal or a failure).
    pub terminated: bool,
    /// Whether the step limit was hit by a step that did not terminate. A truncated transition
    /// bootstraps: truncation is not termination.
    pub truncated: bool,
}

/// One episode at a time on a plant, with a step limit: `reset(seed)`, then `step(action)`
/// until `terminated` or `truncated`.
///
/// The plant stays a pure generative model; the runner holds the current state and owns
/// truncation (`max_steps`), which is not part of the plant (model.md §1.1).
///
/// A start state can already be a goal state (about a third of the acrobot's, model.md §1.4): such an
/// episode is over at once, with no transition; [`Episode::is_over`] says so after
/// [`Episode::reset`].
#[derive(Debug, Clone)]
pub struct Episode<P, const D: usize> {
    plant: P,
    max_steps: usize,
    state: Option<SVector<f64, D>>,
    steps: usize,
    over: bool,
}

impl<P: Plant<D>, const D: usize> Episode<P, D> {
    /// A runner on `plant` that truncates after `max_steps` steps (model.md §1.5: mountain car 300;
    /// acrobot 500 when learning, 1000 when testing).
    ///
    /// # Errors
    /// [`PlantsError::Zero`] if `max_steps` is 0.
    pub fn new(plant: P, max_steps: usize) -> Result<Self, PlantsError> {
        crate::error::nonzero("max_steps", max_steps)?;
        Ok(Self {
            plant,
            max_steps,
            state: None,
            steps: 0,
            over: false,
        })
    }

    /// Starts an episode from a start state drawn with a ChaCha8 stream seeded by `seed`, and
    /// returns it. The same seed gives the same start state, bit for bit.
    pub fn reset(&mut self, seed: u64) -> SVector<f64, D> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start = self.plant.sample_start(&mut rng);
        self.start(start);
        start
    }

    /// Starts an episode from a given state.
    ///
    /// # Errors
    /// [`PlantsError::NonFiniteState`] if a component of `state` is NaN or infinite.
    pub fn reset_to(&mut self, state: SVector<f64, D>) -> Result<(), PlantsError> {
        check_state(&state)?;
        self.start(state);
        Ok(())
    }

    fn start(&mut self, state: SVector<f64, D>) {
        self.over = self.plant.is_goal(&state);
        self.state = Some(state);
        self.steps = 0;
    }

    /// One step with the action of index `action`.
    ///
    /// # Errors
    /// [`PlantsError::NotReset`] before the first reset, [`PlantsError::EpisodeOver`] once the
    /// episode has terminated or been truncated (or started in a goal state),
    /// [`PlantsError::ActionOutOfRange`] for an action index that is not below the number of
    /// actions.
    pub fn step(&mut self, action: usize) -> Result<EpisodeStep<D>, PlantsError> {
        let state = self.state.ok_or(PlantsError::NotReset)?;
        if self.over {
            return Err(PlantsError::EpisodeOver);
        }
        check_action(&self.plant, action)?;
        let step = self.plant.step(&state, action);
        self.steps += 1;
        let terminated = step.status.is_terminal();
        let truncated = !terminated && self.steps >= self.max_steps;
        self.over = terminated || truncated;
        self.state = Some(step.next_state);
        Ok(EpisodeStep {
            state: step.next_state,
            reward: step.reward,
            status: step.status,
            terminated,
            truncated,
        })
    }

    /// The current state, if the episode has been reset.
    pub fn state(&self) -> Option<&SVector<f64, D>> {
        self.state.as_ref()
    }

    /// The number of steps taken since the last reset.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Whether the episode has terminated, been truncated, or started in a goal state.
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// The step limit.
    pub fn max_steps(&self) -> usize {
        self.max_steps
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }
}

pub(crate) fn check_state<const D: usize>(state: &SVector<f64, D>) -> Result<(), PlantsError> {
    match state.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(PlantsError::NonFiniteState {
            index,
            value: state[index],
        }),
        None => Ok(()),
    }
}

fn check_action<P: Plant<D>, const D: usize>(plant: &P, action: usize) -> Result<(), PlantsError> {
    if action < plant.n_actions() {
        Ok(())
    } else {
        Err(PlantsError::ActionOutOfRange {
            action,
            n_actions: plant.n_actions(),
        })
    }
}

/// Steps `plant` open-loop from `start` through `actions`, stopping after the step that ends in
/// a goal or a failure (model.md §7 `rollout`). The start may be any state, a goal state included:
/// the plant is a generative model.
///
/// # Errors
/// [`PlantsError::NonFiniteState`] for a start with a NaN or infinite component,
/// [`PlantsError::ActionOutOfRange`] for an action index that is not below the number of actions
/// (all actions are checked before any step is taken).
///
/// # Example
/// ```
/// use fqi_plants::{MountainCar, Status, rollout};
/// use nalgebra::Vector2;
///
/// // model.md §1.3: from x = −0.3 at rest, 5 × (−4) then 12 × (+4) reaches the goal at step 17.
/// let actions = [[0; 5].as_slice(), &[1; 12]].concat();
/// let steps = rollout(&MountainCar::paper(), &Vector2::new(-0.3, 0.0), &actions)?;
/// assert_eq!(steps.len(), 17);
/// assert_eq!(steps[16].status, Status::Goal);
/// # Ok::<(), fqi_plants::PlantsError>(())
/// ```
pub fn rollout<P: Plant<D>, const D: usize>(
    plant: &P,
    start: &SVector<f64, D>,
    actions: &[usize],
) -> Result<Vec<Step<D>>, PlantsError> {
    check_state(start)?;
    for &action in actions {
        check_action(plant, action)?;
    }
    let mut steps = Vec::with_capacity(actions.len());
    let mut state = *start;
    for &action in actions {
        let step = plant.step(&state, action);
        steps.push(step);
        if step.status.is_terminal() {
            break;
        }
        state = step.next_state;
    }
    Ok(steps)
}
