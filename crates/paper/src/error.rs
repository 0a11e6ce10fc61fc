//! The error of every fallible function of the crate.

use std::fmt::Display;

/// Why a reproduction, a report or a file task failed, as one lower-case sentence that names the
/// file, field or value at fault.
///
/// The two kinds are the command line's two exit statuses: 2 for [`PaperError::Input`], 1 for
/// anything else.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// Bad input: an unknown experiment or learner, a configuration out of range, a missing,
    /// damaged or conflicting result or transition file.
    #[error("{0}")]
    Input(String),
    /// Anything else: a file that cannot be written, a run or a figure that fails.
    #[error("{0}")]
    Failed(String),
}

impl PaperError {
    /// A [`PaperError::Input`] with `message`.
    pub fn input(message: impl Display) -> Self {
        PaperError::Input(message.to_string())
    }

    /// A [`PaperError::Failed`] with `message`.
    pub fn failed(message: impl Display) -> Self {
        PaperError::Failed(message.to_string())
    }
}
