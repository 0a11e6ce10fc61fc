//! The crate's error type.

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
    /// The plant's parameters are invalid (the message names the field, under `plant.`).
    #[error("plant.{0}")]
    Plant(#[from] fqi_plants::PlantsError),
    /// The tile layout is invalid for the plant's state box.
    #[error("tiles: {0}")]
    Tiles(#[from] fqi_tiles::Error),
    /// A learner rejected its parameters or inputs.
    #[error("learner: {0}")]
    Learner(#[from] fqi_cmac::CmacError),
    /// A tree ensemble rejected its parameters or inputs.
    #[error("trees: {0}")]
    Trees(#[from] fqi_trees::TreesError),
    /// A plant that only the caller can build was given to [`crate::fitted_q_iteration`].
    #[error("plant `{0}` is not built in: run it with fitted_q_iteration_on")]
    CustomPlant(String),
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
    /// A transition set does not fit the plant or layout of the configuration.
    #[error("the transitions do not fit the plant: {reason}")]
    TransitionsMismatch {
        /// What does not fit (with the file, if there is one).
        reason: String,
    },
    /// The transition file of an offline configuration cannot be read or is not valid.
    #[error("transitions = {}: {source}", path.display())]
    TransitionFile {
        /// The file, as resolved.
        path: std::path::PathBuf,
        /// The loader's error.
        source: fqi_transitions::Error,
    },
    /// A transition set or file could not be built, read or written.
    #[error("transitions: {0}")]
    Transitions(#[from] fqi_transitions::Error),
    /// The caller's cancellation check asked a run to stop
    /// ([`crate::fitted_q_iteration_cancellable`]).
    #[error("the run was cancelled")]
    Cancelled,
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
