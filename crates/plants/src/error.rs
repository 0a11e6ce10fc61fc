//! The crate's error type.

use thiserror::Error;

/// What can go wrong when building a plant or driving an episode.
///
/// Plants are infallible once built from validated parameters; these errors come from parameter
/// validation ([`MountainCarParams::check`](crate::MountainCarParams::check),
/// [`AcrobotParams::check`](crate::AcrobotParams::check)) and from misuse of an
/// [`Episode`](crate::Episode).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlantsError {
    /// A parameter is NaN or infinite.
    #[error("{field} should be finite, but is {value}")]
    NonFinite {
        /// The parameter's name.
        field: &'static str,
        /// The value seen.
        value: f64,
    },
    /// A parameter that must be positive is zero or negative.
    #[error("{field} should be positive, but is {value}")]
    NonPositive {
        /// The parameter's name.
        field: &'static str,
        /// The value seen.
        value: f64,
    },
    /// A count that must be at least one is zero.
    #[error("{field} should be at least 1, but is 0")]
    Zero {
        /// The parameter's name.
        field: &'static str,
    },
    /// A parameter lies outside its allowed range.
    #[error("{field} should be in {range}, but is {value}")]
    OutOfRange {
        /// The parameter's name.
        field: &'static str,
        /// The allowed range, in interval notation.
        range: String,
        /// The value seen.
        value: f64,
    },
    /// An action index is not below the number of actions.
    #[error("action should be in 0..{n_actions}, but is {action}")]
    ActionOutOfRange {
        /// The action index given.
        action: usize,
        /// The number of actions of the plant.
        n_actions: usize,
    },
    /// A state holds a NaN or an infinite value.
    #[error("state component {index} should be finite, but is {value}")]
    NonFiniteState {
        /// The index of the offending component.
        index: usize,
        /// The value seen.
        value: f64,
    },
    /// [`Episode::step`](crate::Episode::step) was called before
    /// [`Episode::reset`](crate::Episode::reset).
    #[error("the episode should be reset before it is stepped, but it was not")]
    NotReset,
    /// [`Episode::step`](crate::Episode::step) was called after the episode had terminated or been
    /// truncated.
    #[error("the episode is over (terminated or truncated); reset it before stepping again")]
    EpisodeOver,
}

/// Checks that `value` is finite.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<(), PlantsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(PlantsError::NonFinite { field, value })
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), PlantsError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(PlantsError::NonPositive { field, value })
    }
}

/// The most RK4 sub-steps per control step a plant accepts: far beyond any accuracy need (the
/// mountain car's error is at rounding level from about 100), and small enough that a typo such
/// as an extra zero or three cannot turn one step into minutes of work.
pub const MAX_SUBSTEPS: usize = 10_000;

/// Checks a sub-step count: in 1..=[`MAX_SUBSTEPS`].
pub(crate) fn substeps(field: &'static str, value: usize) -> Result<(), PlantsError> {
    nonzero(field, value)?;
    if value > MAX_SUBSTEPS {
        return range_error(field, format!("[1, {MAX_SUBSTEPS}]"), value as f64);
    }
    Ok(())
}

/// [`PlantsError::OutOfRange`]: `field` should be in `range`, but is `value`.
pub(crate) fn range_error(
    field: &'static str,
    range: String,
    value: f64,
) -> Result<(), PlantsError> {
    Err(PlantsError::OutOfRange {
        field,
        range,
        value,
    })
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<(), PlantsError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        range_error(field, "[0, inf)".to_owned(), value)
    }
}

/// Checks that a count is at least one.
pub(crate) fn nonzero(field: &'static str, value: usize) -> Result<(), PlantsError> {
    if value == 0 {
        Err(PlantsError::Zero { field })
    } else {
        Ok(())
    }
}
