//! The plant trait: a pure generative model of a control task.

use nalgebra::SVector;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// How a step ended: the episode goes on, or it ended in a goal or a failure state.
///
/// Goal and failure states are absorbing (model.md §1.5): the target of a transition that ends in one
/// is its reward alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The next state is neither a goal nor a failure state.
    Continuing,
    /// The next state is a goal state (terminal).
    Goal,
    /// The next state violates the plant's constraints (terminal).
    Failure,
}

impl Status {
    /// Whether the episode ends here (goal or failure). Truncation by a step limit is not
    /// termination and is not a status: it belongs to the episode runner.
    pub fn is_terminal(self) -> bool {
        !matches!(self, Status::Continuing)
    }

    /// The paper's reward of a transition that ends in this status (model.md §1.5): 0 for a
    /// goal, −1000 for a failure, −1 otherwise ([`Rewards::PAPER`]).
    pub fn reward(self) -> f64 {
        Rewards::PAPER.of(self)
    }

    /// The lower-case name used in CSV files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Continuing => "continuing",
            Status::Goal => "goal",
            Status::Failure => "failure",
        }
    }
}

/// The reward of a transition by the status of its next state (model.md §1.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rewards {
    /// The reward of a transition whose next state is neither a goal nor a failure.
    pub continuing: f64,
    /// The reward of a transition into a goal state.
    pub goal: f64,
    /// The reward of a transition into a failure state.
    pub failure: f64,
}

impl Rewards {
    /// The paper's: −1 a step, 0 for the goal, −1000 for a failure.
    pub const PAPER: Rewards = Rewards {
        continuing: -1.0,
        goal: 0.0,
        failure: -1000.0,
    };

    /// Ernst et al.'s car on the hill (model.md §1.7): 0 a step, +1 for the goal, −1 for a failure.
    pub const ERNST: Rewards = Rewards {
        continuing: 0.0,
        goal: 1.0,
        failure: -1.0,
    };

    /// The reward of a transition that ends in `status`.
    pub fn of(&self, status: Status) -> f64 {
        match status {
            Status::Continuing => self.continuing,
            Status::Goal => self.goal,
            Status::Failure => self.failure,
        }
    }

    /// Whether these are the paper's rewards.
    pub fn is_paper(&self) -> bool {
        *self == Rewards::PAPER
    }
}

impl Default for Rewards {
    fn default() -> Self {
        Rewards::PAPER
    }
}

/// The result of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<const D: usize> {
    /// The state reached at the end of the control step.
    pub next_state: SVector<f64, D>,
    /// The reward of the transition, decided by the next state (model.md §1.5).
    pub reward: f64,
    /// Whether the next state is a goal, a failure, or neither.
    pub status: Status,
}

/// One dimension of the state box that tile coding lays its grids over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxDimension {
    /// The lower bound.
    pub lo: f64,
    /// The upper bound.
    pub hi: f64,
    /// Whether the dimension is an angle that wraps around from `hi` to `lo`.
    pub wraps: bool,
}

impl BoxDimension {
    /// The interval [−`limit`, `limit`], not wrapping.
    pub(crate) fn symmetric(limit: f64) -> Self {
        BoxDimension {
            lo: -limit,
            hi: limit,
            wraps: false,
        }
    }
}

/// A simulated control task with a continuous `D`-dimensional state and a finite action set.
///
/// A plant is a generative model: [`Plant::step`] is a pure function of its arguments, so a plant
/// holds no episode state, is `Send + Sync`, and can be stepped from many threads at once. Time
/// limits are not part of the plant; they belong to the episode runner.
pub trait Plant<const D: usize>: Send + Sync {
    /// The plant's name, in kebab case (`mountain-car`, `acrobot`).
    fn name(&self) -> &'static str;

    /// The names of the state variables, as used in CSV headers (`x`, `xdot`, …).
    fn state_names(&self) -> [&'static str; D];

    /// The physical values of the actions (forces or torques), indexed by action.
    fn action_values(&self) -> &[f64];

    /// The number of actions.
    fn n_actions(&self) -> usize {
        self.action_values().len()
    }

    /// One control step from `state` with the action of index `action`.
    ///
    /// # Panics
    /// If `action >= self.n_actions()`: callers validate user input before stepping.
    fn step(&self, state: &SVector<f64, D>, action: usize) -> Step<D>;

    /// Steps many states at once: `next[i]` is `self.step(&states[i], actions[i])`, bit for bit
    /// (e.g. the test episodes of an evaluation, stepped together). The default steps them one
    /// at a time; a plant overrides it with a faster path that keeps those bits
    /// ([`MountainCar`](crate::MountainCar) integrates blocks of lanes).
    ///
    /// # Panics
    /// If the three slices differ in length, or as [`step`](Self::step) for an action out of
    /// range.
    fn step_batch(&self, states: &[SVector<f64, D>], actions: &[usize], next: &mut [Step<D>]) {
        assert_eq!(
            states.len(),
            actions.len(),
            "states and actions differ in length"
        );
        assert_eq!(states.len(), next.len(), "states and next differ in length");
        for ((s, &a), out) in states.iter().zip(actions).zip(next.iter_mut()) {
            *out = self.step(s, a);
        }
    }

    /// Draws a start state from the plant's start distribution.
    fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> SVector<f64, D>;

    /// Whether `state` is a goal state.
    fn is_goal(&self, state: &SVector<f64, D>) -> bool;

    /// The box that tile coding lays its grids over, per dimension.
    fn state_box(&self) -> [BoxDimension; D];
}
