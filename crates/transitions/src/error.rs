//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong when building, reading or writing a transition set.
///
/// Messages are lower-case sentences that say what was expected and what was found.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file does not start with the `.fqt` magic bytes.
    #[error(
        "bad magic: a .fqt file starts with the bytes {expected:02x?}, but this one starts with {found:02x?}"
    )]
    BadMagic {
        /// The magic bytes of the format.
        expected: [u8; 8],
        /// The first bytes of the file (at most 8).
        found: Vec<u8>,
    },

    /// The file's format version is not one this build reads (a newer writer, or garbage).
    #[error("unsupported format version {found}: this build reads version {supported}")]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The version this build reads and writes.
        supported: u32,
    },

    /// The file ends before a part that its own framing announces.
    #[error("truncated file: the {part} needs {needed} bytes, but only {available} are present")]
    Truncated {
        /// The part that does not fit (`magic`, `version`, `lengths`, `file`).
        part: &'static str,
        /// The number of bytes the part needs, counted from the start of the file.
        needed: u128,
        /// The number of bytes present.
        available: u64,
    },

    /// The file goes on after the checksum.
    #[error("trailing bytes: the framing announces {expected} bytes, but the file holds {found}")]
    TrailingBytes {
        /// The file size that the framing announces.
        expected: u64,
        /// The actual file size.
        found: u64,
    },

    /// The stored CRC-32 does not match the bytes it covers.
    #[error(
        "checksum mismatch: the file stores crc32 {stored:#010x}, but its contents hash to {computed:#010x}"
    )]
    ChecksumMismatch {
        /// The checksum stored in the file.
        stored: u32,
        /// The checksum of the bytes as read.
        computed: u32,
    },

    /// The header length is above the format's limit.
    #[error("header too large: the header length should be at most {max} bytes, but is {len}")]
    HeaderTooLarge {
        /// The header length in the file.
        len: u64,
        /// The largest header this format allows.
        max: u64,
    },

    /// The header's counts need a payload of another size than the one present.
    #[error(
        "payload size mismatch: {n_transitions} transitions of dimension {state_dim} in {n_episodes} \
         episodes need a payload of {needed} bytes, but the file holds {available}"
    )]
    PayloadSize {
        /// The number of transitions the header claims.
        n_transitions: u64,
        /// The state dimension the header claims.
        state_dim: u64,
        /// The number of episodes the header claims.
        n_episodes: u64,
        /// The payload size those counts need.
        needed: u128,
        /// The payload size in the file.
        available: u64,
    },

    /// A part of the file does not decode (bad encoding, invalid UTF-8, a non-canonical map…).
    #[error("malformed {part}: {reason}")]
    Malformed {
        /// The part (`header`, `payload`).
        part: &'static str,
        /// What is wrong with it.
        reason: String,
    },

    /// A dimension (state dimension, number of actions) is outside its allowed range.
    #[error("{field} should be in [{min}, {max}], but is {value}")]
    InvalidDimension {
        /// The field (`state_dim`, `n_actions`).
        field: &'static str,
        /// The smallest allowed value.
        min: u64,
        /// The largest allowed value.
        max: u64,
        /// The value found.
        value: u64,
    },

    /// A state (or next state) has another length than the set's state dimension.
    #[error("dimension mismatch: {what} should have {expected} values, but has {found}")]
    DimensionMismatch {
        /// What has the wrong length (`state`, `next_state`, `csv columns`).
        what: &'static str,
        /// The set's state dimension.
        expected: usize,
        /// The length found.
        found: usize,
    },

    /// An action index is not below the number of actions.
    #[error(
        "action out of range in row {row}: action should be in [0, {n_actions}), but is {action}"
    )]
    ActionOutOfRange {
        /// The transition's index in the set (0-based).
        row: u64,
        /// The action index found.
        action: u64,
        /// The set's number of actions.
        n_actions: usize,
    },

    /// A state, next state or reward is NaN or infinite.
    #[error(
        "non-finite value in row {row}, column {column}: every value should be finite, but this one is {value}"
    )]
    NonFinite {
        /// The transition's index in the set (0-based). The CSV reader reports the same fault as
        /// [`Error::Csv`], by the file's line.
        row: u64,
        /// The column's name as in the CSV header (`s0`, `reward`, `ns3`, …).
        column: String,
        /// The value found.
        value: f64,
    },

    /// A plant parameter is NaN or infinite.
    #[error(
        "non-finite plant parameter {name}: every parameter should be finite, but this one is {value}"
    )]
    NonFiniteParameter {
        /// The parameter's name.
        name: String,
        /// The value found.
        value: f64,
    },

    /// A stored status code is not one of continuing (0), goal (1), failure (2).
    #[error("invalid status in row {row}: the status code should be 0, 1 or 2, but is {code}")]
    InvalidStatus {
        /// The transition's index in the set (0-based).
        row: u64,
        /// The code found.
        code: u8,
    },

    /// The episode boundaries are inconsistent with the transitions.
    #[error("invalid episodes: {reason}")]
    InvalidEpisodes {
        /// What is inconsistent.
        reason: String,
    },

    /// An operation needs an open episode, and there is none.
    #[error("no open episode: the last episode has ended (or the set is empty)")]
    NoOpenEpisode,

    /// A new episode cannot be appended while the last one is still open.
    #[error("the last episode is still open: end it (end_episode) before appending another")]
    EpisodeOpen,

    /// An episode without transitions cannot be appended.
    #[error(
        "empty episode: an episode should hold at least one transition, but this one holds none"
    )]
    EmptyEpisode,

    /// A transition was pushed onto an episode that has already ended.
    #[error("episode already ended ({end}): no transition can follow its end")]
    EpisodeEnded {
        /// How the episode ended (`terminated`, `truncated`).
        end: &'static str,
    },

    /// An I/O operation on a file failed.
    #[error("i/o error on {}: {source}", path.display())]
    Io {
        /// The file (or directory) concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },

    /// A CSV file is not well formed.
    #[error("csv error at line {line}, column {column}: {message}")]
    Csv {
        /// The line of the file (1-based, comment lines included).
        line: u64,
        /// The column's name (or `-` when the whole record is at fault).
        column: String,
        /// What is wrong.
        message: String,
    },

    /// A CSV header does not have the columns of the format.
    #[error("csv header should be `{expected}`, but is `{found}`")]
    CsvHeader {
        /// The header expected for the number of columns found (or its shape).
        expected: String,
        /// The header found.
        found: String,
    },

    /// The codec failed to encode (it cannot, for in-memory buffers; kept for a swapped codec).
    #[error("encoding failed: {reason}")]
    Encode {
        /// What went wrong.
        reason: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
