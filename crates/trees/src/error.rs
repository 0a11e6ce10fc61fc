//! The crate's one error type.

/// Everything that can go wrong in `fqi-trees`: invalid parameters and inputs that do not fit
/// together.
///
/// A [`Forest`](crate::Forest) is infallible once fitted; these errors are raised at the
/// boundaries (parameter checks, fit, refit and prediction entry).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TreesError {
    /// A parameter is outside its allowed range.
    #[error("{field} should be {expected}, but is {value}")]
    InvalidParameter {
        /// The parameter's name, as spelled in configurations.
        field: &'static str,
        /// The allowed range, in words (e.g. "at least 1").
        expected: String,
        /// The value seen, formatted.
        value: String,
    },
    /// Two inputs that must agree in size do not.
    #[error("{what} should be {expected}, but is {actual}")]
    ShapeMismatch {
        /// What was measured (e.g. "number of targets").
        what: &'static str,
        /// The size required by the other inputs.
        expected: usize,
        /// The size seen.
        actual: usize,
    },
    /// A training input or target is NaN or infinite.
    #[error("{what} should be finite, but the value at index {index} is {value}")]
    NonFinite {
        /// `inputs` or `targets`.
        what: &'static str,
        /// The index of the value in the flat slice.
        index: usize,
        /// The value seen.
        value: f64,
    },
    /// There is nothing to fit on.
    #[error("the training set should hold at least one sample, but is empty")]
    Empty,
    /// A refit of a forest that no longer holds its training samples' leaves
    /// ([`Forest::forget_samples`](crate::Forest::forget_samples)).
    #[error("the forest forgot its training samples, which a refit needs: fit a new forest")]
    SamplesForgotten,
    /// More samples than the trees' 32-bit node links can index: 2^(30 − ⌈log₂ dim⌉) for
    /// inputs of `dim` attributes.
    #[error("the training set should hold at most {max} samples, but holds {actual}")]
    TooManySamples {
        /// The largest number of samples.
        max: usize,
        /// The number given.
        actual: usize,
    },
}
