//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in `fqi-cmac`: invalid parameters, mismatched shapes, and damaged
/// or unreadable Q-function files.
///
/// Learners are infallible once built from validated parameters on validated inputs; these errors
/// are raised at the boundaries (parameter checks, fit entry, file I/O).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CmacError {
    /// A parameter is outside its allowed range.
    #[error("{field} should be {expected}, but is {value}")]
    InvalidParameter {
        /// The parameter's name, as spelled in configurations.
        field: &'static str,
        /// The allowed range, in words (e.g. "in (0, 1]").
        expected: &'static str,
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
    /// A feature index is not below the number of features of the Q-function.
    #[error("feature indices should be below n_features = {n_features}, but one is {index}")]
    FeatureOutOfRange {
        /// The offending index (for base indices: base + n_actions − 1).
        index: u64,
        /// The number of features (weights) of the Q-function.
        n_features: usize,
    },
    /// An I/O error, with the path it happened on.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file that was read or written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the Q-function magic bytes.
    #[error("not a q-function file: the magic bytes should be {expected:?}, but are {found:?}")]
    BadMagic {
        /// The magic bytes of a Q-function file.
        expected: [u8; 8],
        /// The first bytes of the file (fewer if the file is shorter).
        found: Vec<u8>,
    },
    /// The file's format version is not one this build reads.
    #[error("q-function file version should be at most {supported}, but is {found}")]
    UnsupportedVersion {
        /// The newest version this build reads.
        supported: u32,
        /// The version in the file.
        found: u32,
    },
    /// The file is shorter (or longer) than its header says.
    #[error(
        "q-function file is truncated: the header announces {expected} bytes, but the file holds {actual}"
    )]
    Truncated {
        /// The total size the header announces.
        expected: u64,
        /// The actual size of the file.
        actual: u64,
    },
    /// The payload's checksum does not match the header's.
    #[error(
        "q-function file checksum mismatch: the header says {expected:#010x}, but the payload gives {actual:#010x}"
    )]
    ChecksumMismatch {
        /// The CRC32 stored in the header.
        expected: u32,
        /// The CRC32 of the payload read.
        actual: u32,
    },
    /// The payload passed its checksum but does not decode, or decodes to an inconsistent model.
    #[error("q-function file is invalid: {0}")]
    InvalidFile(String),
}

/// [`CmacError::InvalidParameter`]: `field` should be `expected`, but is `value`.
pub(crate) fn invalid(
    field: &'static str,
    expected: &'static str,
    value: impl ToString,
) -> CmacError {
    CmacError::InvalidParameter {
        field,
        expected,
        value: value.to_string(),
    }
}

/// [`CmacError::InvalidParameter`] if the size `field` is 0.
pub(crate) fn at_least_one(field: &'static str, value: usize) -> Result<(), CmacError> {
    if value == 0 {
        return Err(invalid(field, "at least 1", 0));
    }
    Ok(())
}

/// [`CmacError::ShapeMismatch`] unless `actual == expected`.
pub(crate) fn check_len(
    what: &'static str,
    expected: usize,
    actual: usize,
) -> Result<(), CmacError> {
    if expected != actual {
        return Err(CmacError::ShapeMismatch {
            what,
            expected,
            actual,
        });
    }
    Ok(())
}
