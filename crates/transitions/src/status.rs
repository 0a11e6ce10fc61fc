//! Transition statuses and episode boundaries.

use std::ops::Range;

use serde::{Deserialize, Serialize};

/// How a transition ended: the episode goes on, or its next state is a goal or a failure state.
///
/// This mirrors `fqi_plants::Status` without depending on it: the `fqi` crate converts. Goal and
/// failure are terminal (absorbing): the target of such a transition is its reward alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum Status {
    /// The next state is neither a goal nor a failure state (file code 0).
    Continuing = 0,
    /// The next state is a goal state, terminal (file code 1).
    Goal = 1,
    /// The next state violates the plant's constraints, terminal (file code 2).
    Failure = 2,
}

impl Status {
    /// All statuses, in file-code order.
    pub const ALL: [Status; 3] = [Status::Continuing, Status::Goal, Status::Failure];

    /// Whether the transition ends its episode (goal or failure).
    pub fn is_terminal(self) -> bool {
        !matches!(self, Status::Continuing)
    }

    /// The lower-case name used in CSV files (`continuing`, `goal`, `failure`).
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Continuing => "continuing",
            Status::Goal => "goal",
            Status::Failure => "failure",
        }
    }

    /// The status of a lower-case name, if it is one.
    pub fn from_name(name: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|s| s.as_str() == name)
    }

    /// The one-byte code stored in `.fqt` files.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The status of a file code, if it is one.
    pub fn from_code(code: u8) -> Option<Status> {
        Status::ALL.get(usize::from(code)).copied()
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How an episode ended.
///
/// An episode is `Terminated` exactly when its last transition is terminal (goal or failure);
/// `Truncated` when it was cut short (a step limit, the end of a log) and its last transition
/// bootstraps; `Open` when more transitions may still be appended to it (only the last episode of
/// a set can be open).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum EpisodeEnd {
    /// Still open: the last episode of the set, to be continued (file code 0).
    Open = 0,
    /// Ended in a goal or failure state (file code 1).
    Terminated = 1,
    /// Cut short by a time limit; its last transition is not terminal (file code 2).
    Truncated = 2,
}

impl EpisodeEnd {
    /// The lower-case name (`open`, `terminated`, `truncated`).
    pub fn as_str(self) -> &'static str {
        match self {
            EpisodeEnd::Open => "open",
            EpisodeEnd::Terminated => "terminated",
            EpisodeEnd::Truncated => "truncated",
        }
    }

    /// The one-byte code stored in `.fqt` files.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The end of a file code, if it is one.
    pub fn from_code(code: u8) -> Option<EpisodeEnd> {
        use EpisodeEnd::*;
        [Open, Terminated, Truncated]
            .get(usize::from(code))
            .copied()
    }
}

impl std::fmt::Display for EpisodeEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One episode of a transition set: a contiguous range of transitions and how it ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Episode {
    /// The index of its first transition.
    pub start: usize,
    /// The number of its transitions (at least 1).
    pub len: usize,
    /// How it ended.
    pub end: EpisodeEnd,
}

impl Episode {
    /// The indices of its transitions, `start..start + len`.
    pub fn range(&self) -> Range<usize> {
        self.start..self.start + self.len
    }
}
