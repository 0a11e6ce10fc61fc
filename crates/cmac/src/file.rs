//! The Q-function file (`.fqq`, model.md §4.10): a learned Q-function with its tile-coding
//! layout, versioned and checksummed. bincode (2, with serde) is used in this module and nowhere
//! else.
//!
//! Loading checks, in this order: the magic, the version, that the file holds exactly the
//! announced payload, that the payload can hold the announced weights, the checksum, then decodes
//! the layout's parameters and the Q-function, checks that the layout's grids fit the weights
//! present, builds the layout, and checks that layout and Q-function agree. Every failure is a
//! typed [`CmacError`]; nothing panics. Decoding allocates only for data actually present (serde
//! caps every preallocation, and the weights are checked against the payload's size first), and
//! `n_grids`, which sizes the layout's tables, is checked against the weights present (every grid
//! has at least one feature) before the layout is built, so that a forged `n_grids` of 2³¹ in a
//! 200-byte file is an error, not an allocation of gigabytes (`docs/reliability.md`).

use std::io::Write;
use std::path::Path;

use fqi_tiles::{Layout, LayoutParams};

use crate::{CmacError, QFunction};

/// The magic bytes of a Q-function file.
const MAGIC: [u8; 8] = *b"FQICMACQ";
/// The format version this build writes and the newest it reads.
const VERSION: u32 = 1;
const HEADER: usize = 32;

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
}

/// Serializes `(layout, q)` into the file format.
fn encode(layout: &Layout, q: &QFunction) -> Result<Vec<u8>, CmacError> {
    let payload = bincode::serde::encode_to_vec((layout, q), config())
        .map_err(|e| CmacError::InvalidFile(format!("cannot encode: {e}")))?;
    let mut bytes = Vec::with_capacity(HEADER + payload.len());
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&(q.n_features() as u64).to_le_bytes());
    let crc = checksum(&bytes[8..28], &payload);
    bytes.extend_from_slice(&crc.to_le_bytes());
    bytes.extend_from_slice(&payload);
    Ok(bytes)
}

fn checksum(header: &[u8], payload: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(header);
    h.update(payload);
    h.finalize()
}

/// The `N` bytes at the start of `b` (the caller checked that they are present).
fn le<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut a = [0; N];
    a.copy_from_slice(&b[..N]);
    a
}

/// Parses the file format, up to the layout's parameters and the Q-function.
fn decode(bytes: &[u8]) -> Result<(LayoutParams, QFunction), CmacError> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(CmacError::BadMagic {
            expected: MAGIC,
            found: bytes[..bytes.len().min(MAGIC.len())].to_vec(),
        });
    }
    let actual = bytes.len() as u64;
    if bytes.len() < HEADER {
        return Err(CmacError::Truncated {
            expected: HEADER as u64,
            actual,
        });
    }
    let version = u32::from_le_bytes(le(&bytes[8..12]));
    if version > VERSION || version == 0 {
        return Err(CmacError::UnsupportedVersion {
            supported: VERSION,
            found: version,
        });
    }
    let payload_len = u64::from_le_bytes(le(&bytes[12..20]));
    let expected = (HEADER as u64).saturating_add(payload_len);
    if expected != actual {
        return Err(CmacError::Truncated { expected, actual });
    }
    let n_weights = u64::from_le_bytes(le(&bytes[20..28]));
    if n_weights.saturating_mul(8) > payload_len {
        return Err(CmacError::InvalidFile(format!(
            "the header announces {n_weights} weights, more than the {payload_len}-byte payload holds"
        )));
    }
    let payload = &bytes[HEADER..];
    let stored = u32::from_le_bytes(le(&bytes[28..32]));
    let computed = checksum(&bytes[8..28], payload);
    if stored != computed {
        return Err(CmacError::ChecksumMismatch {
            expected: stored,
            actual: computed,
        });
    }
    let ((layout, q), used): ((LayoutParams, QFunction), usize) =
        bincode::serde::decode_from_slice(payload, config())
            .map_err(|e| CmacError::InvalidFile(format!("cannot decode the payload: {e}")))?;
    if used != payload.len() {
        return Err(CmacError::InvalidFile(format!(
            "{} bytes after the payload",
            payload.len() - used
        )));
    }
    if q.n_features() as u64 != n_weights {
        return Err(CmacError::InvalidFile(format!(
            "the header announces {n_weights} weights, the payload holds {}",
            q.n_features()
        )));
    }
    Ok((layout, q))
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, synced, then renamed.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CmacError> {
    let io = |source| CmacError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Encodes a Q-function and its layout in the Q-function file format (see
/// [`save_q_function`]).
///
/// # Errors
/// [`CmacError::ShapeMismatch`] if the layout and the Q-function disagree on the number of
/// features, grids or actions.
pub fn encode_q_function(layout: &Layout, q: &QFunction) -> Result<Vec<u8>, CmacError> {
    q.check_layout(layout)?;
    encode(layout, q)
}

/// Decodes a Q-function file's bytes (see [`load_q_function`]).
///
/// # Errors
/// As [`load_q_function`], without the I/O error.
pub fn decode_q_function(bytes: &[u8]) -> Result<(Layout, QFunction), CmacError> {
    // `Layout` deserializes from `LayoutParams` (same bytes); decoding the parameters first
    // bounds `n_grids` before the layout's per-grid tables are allocated: every grid of a valid
    // layout has at least one feature, and the file holds one weight per feature.
    let (params, q) = decode(bytes)?;
    if params.n_grids > q.n_features() {
        return Err(CmacError::InvalidFile(format!(
            "the layout has n_grids = {}, but the file holds only {} weights (at least one per grid)",
            params.n_grids,
            q.n_features()
        )));
    }
    let invalid = |e: String| CmacError::InvalidFile(format!("the layout is invalid: {e}"));
    let layout = params.check().map_err(|e| invalid(e.to_string()))?;
    q.check_layout(&layout)
        .map_err(|e| invalid(e.to_string()))?;
    Ok((layout, q))
}

/// Saves a learned Q-function with its tile-coding layout, atomically (a temporary file beside
/// `path`, then a rename), in the versioned, checksummed format of this module: magic
/// `FQICMACQ`, version, payload length, number of weights, CRC32, then the bincode payload.
///
/// # Errors
/// [`CmacError::ShapeMismatch`] if layout and Q-function disagree; [`CmacError::Io`] with the
/// path if the file cannot be written.
pub fn save_q_function(
    path: impl AsRef<Path>,
    layout: &Layout,
    q: &QFunction,
) -> Result<(), CmacError> {
    write_atomic(path.as_ref(), &encode_q_function(layout, q)?)
}

/// Loads a Q-function and its layout saved by [`save_q_function`].
///
/// # Errors
/// [`CmacError::Io`] if the file cannot be read; [`CmacError::BadMagic`],
/// [`CmacError::UnsupportedVersion`], [`CmacError::Truncated`], [`CmacError::ChecksumMismatch`]
/// or [`CmacError::InvalidFile`] if it is not an intact Q-function file of a version this build
/// reads. Never panics, whatever the file holds.
pub fn load_q_function(path: impl AsRef<Path>) -> Result<(Layout, QFunction), CmacError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| CmacError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode_q_function(&bytes)
}
