//! The column-wise transition set and the episode builder.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::status::{Episode, EpisodeEnd, Status};

/// The largest state dimension a set accepts (a bound that keeps record sizes far from overflow).
pub const MAX_STATE_DIM: usize = 1 << 16;

/// The largest number of actions a set accepts (action indices are stored as `u32`).
pub const MAX_N_ACTIONS: usize = u32::MAX as usize;

/// The descriptive part of a transition set, as stored in a file's header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The plant's name (`mountain-car`, `acrobot`), empty if unknown.
    pub plant: String,
    /// The plant's parameters by name (all finite).
    pub plant_params: BTreeMap<String, f64>,
    /// The state dimension d.
    pub state_dim: usize,
    /// The number of discrete actions.
    pub n_actions: usize,
    /// The number of transitions.
    pub n_transitions: usize,
    /// The number of episodes.
    pub n_episodes: usize,
    /// Free-form metadata (seed, collection settings, …).
    pub metadata: BTreeMap<String, String>,
}

/// Counts and ranges of a set, as `cargo xtask transitions inspect` prints them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Transitions whose status is continuing, goal, failure (in [`Status::ALL`] order).
    pub transitions_by_status: [usize; 3],
    /// Episodes that ended in a goal state.
    pub episodes_goal: usize,
    /// Episodes that ended in a failure state.
    pub episodes_failure: usize,
    /// Episodes cut short by a time limit.
    pub episodes_truncated: usize,
    /// Episodes still open (0 or 1).
    pub episodes_open: usize,
    /// The smallest and largest reward, `None` for an empty set.
    pub reward_range: Option<(f64, f64)>,
}

/// [`Error::InvalidDimension`] unless `1 <= state_dim <= MAX_STATE_DIM` and
/// `1 <= n_actions <= MAX_N_ACTIONS`.
pub(crate) fn check_dims(state_dim: u64, n_actions: u64) -> Result<()> {
    let limits = [
        ("state_dim", state_dim, MAX_STATE_DIM as u64),
        ("n_actions", n_actions, MAX_N_ACTIONS as u64),
    ];
    for (field, value, max) in limits {
        if !(1..=max).contains(&value) {
            return Err(Error::InvalidDimension {
                field,
                min: 1,
                max,
                value,
            });
        }
    }
    Ok(())
}

fn check_finite_row(values: &[f64], row: u64, prefix: &str) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(j) => Err(Error::NonFinite {
            row,
            column: format!("{prefix}{j}"),
            value: values[j],
        }),
    }
}

/// [`Error::DimensionMismatch`] of `what` unless `found` is `expected`.
fn check_dim(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if found != expected {
        return Err(Error::DimensionMismatch {
            what,
            expected,
            found,
        });
    }
    Ok(())
}

/// Validates one transition against the dimensions, before anything is stored.
fn check_transition(
    state_dim: usize,
    n_actions: usize,
    row: u64,
    state: &[f64],
    action: u32,
    reward: f64,
    next_state: &[f64],
) -> Result<()> {
    check_dim("state", state_dim, state.len())?;
    check_dim("next_state", state_dim, next_state.len())?;
    if action as usize >= n_actions {
        return Err(Error::ActionOutOfRange {
            row,
            action: u64::from(action),
            n_actions,
        });
    }
    check_finite_row(state, row, "s")?;
    if !reward.is_finite() {
        return Err(Error::NonFinite {
            row,
            column: "reward".to_owned(),
            value: reward,
        });
    }
    check_finite_row(next_state, row, "ns")
}

/// The columns of a set, as the loaders hand them over for validation.
#[derive(Default)]
pub(crate) struct Columns {
    pub(crate) plant: String,
    pub(crate) plant_params: BTreeMap<String, f64>,
    pub(crate) metadata: BTreeMap<String, String>,
    pub(crate) state_dim: usize,
    pub(crate) n_actions: usize,
    pub(crate) states: Vec<f64>,
    pub(crate) actions: Vec<u32>,
    pub(crate) rewards: Vec<f64>,
    pub(crate) next_states: Vec<f64>,
    pub(crate) status_codes: Vec<u8>,
    /// (length, end code) per episode, in order.
    pub(crate) episodes: Vec<(u64, u8)>,
}

/// A transition set F: transitions (s, u, r, s′, status) stored column-wise, in collection order,
/// with episode boundaries.
///
/// States are rows of `state_dim()` values in flat `Vec<f64>`s, so the learners read them as
/// `&[f64]` without copying. Appending never reorders; every append is validated first and is
/// all-or-nothing.
///
/// Episodes partition the transitions into contiguous ranges. Invariants (checked on every
/// append and on every load): each episode has at least one transition; a terminal status (goal,
/// failure) occurs only as the last transition of an episode, and exactly then the episode is
/// [`EpisodeEnd::Terminated`]; only the last episode can be [`EpisodeEnd::Open`].
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionSet {
    plant: String,
    plant_params: BTreeMap<String, f64>,
    metadata: BTreeMap<String, String>,
    state_dim: usize,
    n_actions: usize,
    states: Vec<f64>,
    actions: Vec<u32>,
    rewards: Vec<f64>,
    next_states: Vec<f64>,
    statuses: Vec<Status>,
    episodes: Vec<Episode>,
}

impl TransitionSet {
    /// An empty set for states of dimension `state_dim` and `n_actions` discrete actions.
    ///
    /// # Errors
    /// [`Error::InvalidDimension`] unless `1 <= state_dim <= MAX_STATE_DIM` and
    /// `1 <= n_actions <= MAX_N_ACTIONS`.
    pub fn new(state_dim: usize, n_actions: usize) -> Result<Self> {
        Self::from_columns(Columns {
            state_dim,
            n_actions,
            ..Columns::default()
        })
    }

    /// Names the plant the transitions come from and its parameters.
    ///
    /// # Errors
    /// [`Error::NonFiniteParameter`] if a parameter is NaN or infinite (nothing is changed).
    pub fn set_plant(&mut self, name: &str, params: BTreeMap<String, f64>) -> Result<()> {
        check_params(&params)?;
        self.plant = name.to_owned();
        self.plant_params = params;
        Ok(())
    }

    /// The free-form metadata, for editing.
    pub fn metadata_mut(&mut self) -> &mut BTreeMap<String, String> {
        &mut self.metadata
    }

    /// The free-form metadata.
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        &self.metadata
    }

    /// The plant's name, empty if unknown.
    pub fn plant(&self) -> &str {
        &self.plant
    }

    /// The plant's parameters.
    pub fn plant_params(&self) -> &BTreeMap<String, f64> {
        &self.plant_params
    }

    /// The state dimension d.
    pub fn state_dim(&self) -> usize {
        self.state_dim
    }

    /// The number of discrete actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The number of transitions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the set holds no transition.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// All states, row after row: `len() * state_dim()` values.
    pub fn states(&self) -> &[f64] {
        &self.states
    }

    /// The state of transition `i`.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn state(&self, i: usize) -> &[f64] {
        &self.states[i * self.state_dim..(i + 1) * self.state_dim]
    }

    /// The action indices, one per transition.
    pub fn actions(&self) -> &[u32] {
        &self.actions
    }

    /// The rewards, one per transition.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// All next states, row after row: `len() * state_dim()` values.
    pub fn next_states(&self) -> &[f64] {
        &self.next_states
    }

    /// The next state of transition `i`.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn next_state(&self, i: usize) -> &[f64] {
        &self.next_states[i * self.state_dim..(i + 1) * self.state_dim]
    }

    /// The statuses, one per transition.
    pub fn statuses(&self) -> &[Status] {
        &self.statuses
    }

    /// Whether transition `i` is terminal (its target is its reward alone).
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn is_terminal(&self, i: usize) -> bool {
        self.statuses[i].is_terminal()
    }

    /// The terminal flags, one per transition, without allocating.
    pub fn terminal_flags(&self) -> impl ExactSizeIterator<Item = bool> + '_ {
        self.statuses.iter().map(|s| s.is_terminal())
    }

    /// The episodes, in order; their ranges partition `0..len()`.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// The header: descriptive fields and counts.
    pub fn header(&self) -> Header {
        Header {
            plant: self.plant.clone(),
            plant_params: self.plant_params.clone(),
            state_dim: self.state_dim,
            n_actions: self.n_actions,
            n_transitions: self.len(),
            n_episodes: self.episodes.len(),
            metadata: self.metadata.clone(),
        }
    }

    /// Counts by status and episode end, and the reward range.
    pub fn summary(&self) -> Summary {
        let mut summary = Summary::default();
        for s in &self.statuses {
            summary.transitions_by_status[usize::from(s.code())] += 1;
        }
        for e in &self.episodes {
            match e.end {
                EpisodeEnd::Open => summary.episodes_open += 1,
                EpisodeEnd::Truncated => summary.episodes_truncated += 1,
                EpisodeEnd::Terminated => match self.statuses[e.start + e.len - 1] {
                    Status::Goal => summary.episodes_goal += 1,
                    _ => summary.episodes_failure += 1,
                },
            }
        }
        summary.reward_range = self.rewards.iter().fold(None, |acc, &r| {
            Some(acc.map_or((r, r), |(lo, hi)| (lo.min(r), hi.max(r))))
        });
        summary
    }

    /// Whether the last episode is open (accepts more transitions through [`Self::push`]).
    pub fn has_open_episode(&self) -> bool {
        self.episodes
            .last()
            .is_some_and(|e| e.end == EpisodeEnd::Open)
    }

    /// Appends one transition to the open episode, opening a new episode if the last one has
    /// ended (or the set is empty). A terminal `status` ends the episode as
    /// [`EpisodeEnd::Terminated`].
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `state` or `next_state` does not have `state_dim()` values,
    /// [`Error::ActionOutOfRange`] unless `action < n_actions()`, [`Error::NonFinite`] for a NaN
    /// or infinite value (its row is the index the transition would have). Nothing is appended on
    /// error.
    pub fn push(
        &mut self,
        state: &[f64],
        action: u32,
        reward: f64,
        next_state: &[f64],
        status: Status,
    ) -> Result<()> {
        check_transition(
            self.state_dim,
            self.n_actions,
            self.len() as u64,
            state,
            action,
            reward,
            next_state,
        )?;
        if !self.has_open_episode() {
            self.episodes.push(Episode {
                start: self.len(),
                len: 0,
                end: EpisodeEnd::Open,
            });
        }
        self.states.extend_from_slice(state);
        self.actions.push(action);
        self.rewards.push(reward);
        self.next_states.extend_from_slice(next_state);
        self.statuses.push(status);
        if let Some(last) = self.episodes.last_mut() {
            last.len += 1;
            if status.is_terminal() {
                last.end = EpisodeEnd::Terminated;
            }
        }
        Ok(())
    }

    /// Ends the open episode as truncated (a step limit was hit: its last transition bootstraps).
    ///
    /// # Errors
    /// [`Error::NoOpenEpisode`] if the last episode has already ended or the set is empty.
    pub fn end_episode(&mut self) -> Result<()> {
        match self.episodes.last_mut() {
            Some(e) if e.end == EpisodeEnd::Open => {
                e.end = EpisodeEnd::Truncated;
                Ok(())
            }
            _ => Err(Error::NoOpenEpisode),
        }
    }

    /// An empty episode builder with this set's dimensions.
    pub fn new_episode(&self) -> EpisodeBuilder {
        EpisodeBuilder {
            inner: Self::new(self.state_dim, self.n_actions)
                .expect("the set's own dimensions are valid"),
        }
    }

    /// Appends a whole episode after the last one, in one step.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if the builder was made for another state dimension or
    /// number of actions, [`Error::EmptyEpisode`] if it holds no transition,
    /// [`Error::EpisodeOpen`] if the set's last episode is still open. Nothing is appended on
    /// error.
    pub fn append_episode(&mut self, episode: EpisodeBuilder) -> Result<()> {
        let e = episode.inner;
        check_dim("episode state", self.state_dim, e.state_dim)?;
        check_dim("episode action set", self.n_actions, e.n_actions)?;
        if e.is_empty() {
            return Err(Error::EmptyEpisode);
        }
        if self.has_open_episode() {
            return Err(Error::EpisodeOpen);
        }
        let start = self.len();
        self.states.extend_from_slice(&e.states);
        self.actions.extend_from_slice(&e.actions);
        self.rewards.extend_from_slice(&e.rewards);
        self.next_states.extend_from_slice(&e.next_states);
        self.statuses.extend_from_slice(&e.statuses);
        self.episodes.push(Episode {
            start,
            len: e.actions.len(),
            end: e.episodes[0].end,
        });
        Ok(())
    }

    /// Builds a set from columns read from a file, validating every invariant.
    pub(crate) fn from_columns(c: Columns) -> Result<Self> {
        check_dims(c.state_dim as u64, c.n_actions as u64)?;
        check_params(&c.plant_params)?;
        let n = c.actions.len();
        let d = c.state_dim;
        let lengths = [
            ("states", c.states.len(), n * d),
            ("rewards", c.rewards.len(), n),
            ("next states", c.next_states.len(), n * d),
            ("statuses", c.status_codes.len(), n),
        ];
        for (what, found, expected) in lengths {
            if found != expected {
                return Err(Error::Malformed {
                    part: "payload",
                    reason: format!(
                        "the {what} column should hold {expected} values, but holds {found}"
                    ),
                });
            }
        }
        let mut statuses = Vec::with_capacity(n);
        for i in 0..n {
            let row = i as u64;
            check_transition(
                d,
                c.n_actions,
                row,
                &c.states[i * d..(i + 1) * d],
                c.actions[i],
                c.rewards[i],
                &c.next_states[i * d..(i + 1) * d],
            )?;
            let code = c.status_codes[i];
            statuses.push(Status::from_code(code).ok_or(Error::InvalidStatus { row, code })?);
        }
        let episodes = check_episodes(&c.episodes, &statuses)?;
        Ok(Self {
            plant: c.plant,
            plant_params: c.plant_params,
            metadata: c.metadata,
            state_dim: d,
            n_actions: c.n_actions,
            states: c.states,
            actions: c.actions,
            rewards: c.rewards,
            next_states: c.next_states,
            statuses,
            episodes,
        })
    }
}

fn check_params(params: &BTreeMap<String, f64>) -> Result<()> {
    match params.iter().find(|(_, v)| !v.is_finite()) {
        None => Ok(()),
        Some((name, &value)) => Err(Error::NonFiniteParameter {
            name: name.clone(),
            value,
        }),
    }
}

/// Checks that (length, end code) pairs partition the transitions consistently with the statuses.
fn check_episodes(raw: &[(u64, u8)], statuses: &[Status]) -> Result<Vec<Episode>> {
    let invalid = |reason: String| Error::InvalidEpisodes { reason };
    let mut episodes = Vec::with_capacity(raw.len());
    let mut start = 0usize;
    for (k, &(len, code)) in raw.iter().enumerate() {
        let end = EpisodeEnd::from_code(code).ok_or_else(|| {
            invalid(format!(
                "episode {k} has end code {code}, but the end code should be 0, 1 or 2"
            ))
        })?;
        let remaining = statuses.len() - start;
        if len == 0 || len > remaining as u64 {
            return Err(invalid(format!(
                "episode {k} should hold between 1 and {remaining} transitions, but holds {len}"
            )));
        }
        let len = len as usize;
        let range = start..start + len;
        if let Some(j) = statuses[range.start..range.end - 1]
            .iter()
            .position(|s| s.is_terminal())
        {
            return Err(invalid(format!(
                "transition {} is terminal but is not the last of episode {k}",
                start + j
            )));
        }
        let last_terminal = statuses[range.end - 1].is_terminal();
        if last_terminal != (end == EpisodeEnd::Terminated) {
            return Err(invalid(format!(
                "episode {k} is {end}, but its last transition's status is {}",
                statuses[range.end - 1]
            )));
        }
        if end == EpisodeEnd::Open && k + 1 != raw.len() {
            return Err(invalid(format!(
                "episode {k} is open, but only the last episode can be"
            )));
        }
        episodes.push(Episode { start, len, end });
        start += len;
    }
    if start != statuses.len() {
        return Err(invalid(format!(
            "the episodes cover {start} transitions, but the set holds {}",
            statuses.len()
        )));
    }
    Ok(episodes)
}

/// One episode under construction, appended to a set in one step by
/// [`TransitionSet::append_episode`].
///
/// Useful when episodes are collected apart (on other threads, say) and appended in order.
#[derive(Debug, Clone)]
pub struct EpisodeBuilder {
    inner: TransitionSet,
}

impl EpisodeBuilder {
    /// An empty episode for states of dimension `state_dim` and `n_actions` actions.
    ///
    /// # Errors
    /// [`Error::InvalidDimension`] as for [`TransitionSet::new`].
    pub fn new(state_dim: usize, n_actions: usize) -> Result<Self> {
        Ok(Self {
            inner: TransitionSet::new(state_dim, n_actions)?,
        })
    }

    /// Appends one transition; a terminal `status` ends the episode.
    ///
    /// # Errors
    /// As for [`TransitionSet::push`] (rows count the episode's own steps), and
    /// [`Error::EpisodeEnded`] if the episode has already ended.
    pub fn push(
        &mut self,
        state: &[f64],
        action: u32,
        reward: f64,
        next_state: &[f64],
        status: Status,
    ) -> Result<()> {
        if let Some(e) = self.inner.episodes.last()
            && e.end != EpisodeEnd::Open
        {
            return Err(Error::EpisodeEnded {
                end: e.end.as_str(),
            });
        }
        self.inner.push(state, action, reward, next_state, status)
    }

    /// Marks the episode as truncated (cut short by a step limit).
    ///
    /// # Errors
    /// [`Error::NoOpenEpisode`] if it is empty or has already ended.
    pub fn truncate(&mut self) -> Result<()> {
        self.inner.end_episode()
    }

    /// The number of transitions so far.
    pub fn len(&self) -> usize {
        self.inner.len()
    }

    /// Whether it holds no transition yet.
    pub fn is_empty(&self) -> bool {
        self.inner.is_empty()
    }

    /// How it has ended so far ([`EpisodeEnd::Open`] while it can grow).
    pub fn end(&self) -> EpisodeEnd {
        self.inner
            .episodes
            .last()
            .map_or(EpisodeEnd::Open, |e| e.end)
    }
}
