//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong when configuring or running fitted Q iteration.
///
/// Configuration errors name the field (as a dotted path in the TOML file, such as
/// `fqi.discount`), the allowed range and the value seen.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FqiError {
    /// A configuration field is out of its allowed range.
    #[error("{field} should be {expected}, but is {value}")]
    OutOfRange {
        /// The field, as a dotted path (`fqi.discount`, `tiles.n_grids`, `learners[2].alpha`).
        field: String,
        /// The allowed range, in words (`in [0, 1)`, `at least 1`).
        expected: String,
        /// The value seen, as written.
        value: String,
    },
    /// A TOML configuration could not be parsed (syntax, unknown field, wrong type).
    #[error("invalid configuration: {0}")]
    Toml(#[from] toml::de::Error),
    /// A configuration could not be printed as TOML.
    #[error("cannot print the configuration as toml: {0}")]
    TomlPrint(#[from] toml::ser::Error),
    /// A name that should be one of a fixed list is not.
    #[error("unknown {what} `{name}`; expected one of: {expected}")]
    UnknownName {
        /// What kind of name (`experiment`, `learner`).
        what: &'static str,
        /// The name seen.
        name: String,
        /// The names allowed, comma-separated.
        expected: String,
    },
    /// A transition file does not fit the plant of the configuration.
    #[error("transition file {path} does not fit the plant `{plant}`: {reason}")]
    TransitionsMismatch {
        /// The file.
        path: PathBuf,
        /// The plant of the configuration.
        plant: String,
        /// What does not fit.
        reason: String,
    },
}

impl FqiError {
    /// An [`FqiError::OutOfRange`] for `field`.
    pub(crate) fn range(
        field: impl Into<String>,
        expected: impl Into<String>,
        value: impl std::fmt::Display,
    ) -> Self {
        FqiError::OutOfRange {
            field: field.into(),
            expected: expected.into(),
            value: value.to_string(),
        }
    }
}
