//! The set of four-tuples F of the paper's Fig. 1, as fitted Q iteration holds it: the
//! transitions in collection order and what the approximator computed from each of them once
//! (its [`Approximator::Encoding`](crate::Approximator::Encoding)).

use fqi_plants::Status;
use fqi_transitions::TransitionSet;

use crate::error::FqiError;
use crate::result::RoundRecord;

/// F: the transitions (s, u, r, s′, status) in collection order, whether each is terminal, the
/// number of episodes, and the approximator's encoding `E` of every transition (`()` for an
/// approximator that reads the transitions themselves), which covers every transition whenever
/// the approximator is asked for targets, values or a fit.
#[derive(Debug, Clone)]
pub struct Transitions<E = ()> {
    set: TransitionSet,
    n_episodes: usize,
    terminal: Vec<bool>,
    encoding: E,
}

/// The status of a plant's step in the transition set's vocabulary.
fn stored_status(status: Status) -> fqi_transitions::Status {
    match status {
        Status::Continuing => fqi_transitions::Status::Continuing,
        Status::Goal => fqi_transitions::Status::Goal,
        Status::Failure => fqi_transitions::Status::Failure,
    }
}

impl<E> Transitions<E> {
    /// F holding the transitions of `set` (an open last episode is closed as truncated, so that
    /// new episodes start after it) and `encoding`, which is extended by the approximator's next
    /// `encode`.
    ///
    /// # Errors
    /// [`FqiError::Transitions`] if the open episode cannot be closed.
    pub(crate) fn from_parts(mut set: TransitionSet, encoding: E) -> Result<Self, FqiError> {
        if set.has_open_episode() {
            set.end_episode()?;
        }
        Ok(Transitions {
            n_episodes: set.episodes().len(),
            terminal: set.terminal_flags().collect(),
            set,
            encoding,
        })
    }

    /// The number of transitions |F|.
    pub fn len(&self) -> usize {
        self.terminal.len()
    }

    /// Whether F is empty.
    pub fn is_empty(&self) -> bool {
        self.terminal.is_empty()
    }

    /// The number of episodes, counting those that started in a goal state and so hold no
    /// transition (the set itself stores only episodes with transitions).
    pub fn n_episodes(&self) -> usize {
        self.n_episodes
    }

    /// The transitions, in collection order.
    pub fn transition_set(&self) -> &TransitionSet {
        &self.set
    }

    /// Unwraps the transitions.
    pub fn into_transition_set(self) -> TransitionSet {
        self.set
    }

    /// The state s of transition `l`.
    ///
    /// # Panics
    /// If `l >= len()`.
    pub fn state(&self, l: usize) -> &[f64] {
        self.set.state(l)
    }

    /// The action u of transition `l`.
    ///
    /// # Panics
    /// If `l >= len()`.
    pub fn action(&self, l: usize) -> usize {
        self.set.actions()[l] as usize
    }

    /// The next state s′ of transition `l`.
    ///
    /// # Panics
    /// If `l >= len()`.
    pub fn next_state(&self, l: usize) -> &[f64] {
        self.set.next_state(l)
    }

    /// The reward of every transition.
    pub fn rewards(&self) -> &[f64] {
        self.set.rewards()
    }

    /// Whether each transition is terminal (its target is its reward alone).
    pub fn terminal(&self) -> &[bool] {
        &self.terminal
    }

    /// The approximator's encoding of the transitions.
    pub fn encoding(&self) -> &E {
        &self.encoding
    }

    /// The transitions and the encoding, the encoding to extend.
    pub(crate) fn set_and_encoding(&mut self) -> (&TransitionSet, &mut E) {
        (&self.set, &mut self.encoding)
    }

    /// The transitions, to record the plant and the run in their metadata.
    pub(crate) fn set_mut(&mut self) -> &mut TransitionSet {
        &mut self.set
    }

    /// Counts a new episode (its transitions follow with [`push`](Self::push)).
    pub(crate) fn begin_episode(&mut self) {
        self.n_episodes += 1;
    }

    /// Ends the current episode by truncation (a step limit), if it holds transitions and has
    /// not ended in a terminal state.
    pub(crate) fn truncate_episode(&mut self) {
        if self.set.has_open_episode() {
            // Cannot fail: there is an open episode.
            let _ = self.set.end_episode();
        }
    }

    /// Appends one transition (the encoding follows at the next `encode`).
    ///
    /// # Errors
    /// [`FqiError::Transitions`] for a non-finite value or a dimension or action out of range
    /// (nothing is appended).
    pub(crate) fn push(
        &mut self,
        state: &[f64],
        action: usize,
        reward: f64,
        next_state: &[f64],
        status: Status,
    ) -> Result<(), FqiError> {
        // An action above u32::MAX is out of every set's range, and the set says so.
        let action = u32::try_from(action).unwrap_or(u32::MAX);
        self.set
            .push(state, action, reward, next_state, stored_status(status))?;
        self.terminal.push(status.is_terminal());
        Ok(())
    }

    /// The cumulative counts after a round (the paper's Table I); with `ends`, also the
    /// transitions that end in a goal or a failure and the truncated episodes.
    pub(crate) fn round_record(&self, ends: bool) -> RoundRecord {
        let summary = ends.then(|| self.set.summary());
        let count =
            |f: fn(&fqi_transitions::Summary) -> usize| summary.as_ref().map(|s| f(s) as u64);
        RoundRecord {
            episodes: self.n_episodes as u64,
            transitions: self.len() as u64,
            goal_transitions: count(|s| {
                s.transitions_by_status[usize::from(fqi_transitions::Status::Goal.code())]
            }),
            failure_transitions: count(|s| {
                s.transitions_by_status[usize::from(fqi_transitions::Status::Failure.code())]
            }),
            truncated_episodes: count(|s| s.episodes_truncated),
        }
    }
}

/// [`FqiError::TransitionsMismatch`] unless `set` has states of dimension `dim` and `n_actions`
/// actions.
pub(crate) fn check_fits(
    set: &fqi_transitions::TransitionSet,
    dim: usize,
    n_actions: usize,
) -> Result<(), FqiError> {
    if set.state_dim() != dim || set.n_actions() != n_actions {
        return Err(FqiError::TransitionsMismatch {
            reason: format!(
                "the set has state dimension {} and {} actions, the plant {dim} and {n_actions}",
                set.state_dim(),
                set.n_actions(),
            ),
        });
    }
    Ok(())
}
