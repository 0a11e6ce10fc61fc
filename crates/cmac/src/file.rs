//! The Q-function file (`.fqq`): a learned Q-function with its tile-coding layout, versioned and
//! checksummed. bincode (2, with serde) is used in this module and nowhere else.
//!
//! Layout of the file, all integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 0..8 | magic `FQICMACQ` |
//! | 8..12 | format version (`u32`, currently 1) |
//! | 12..20 | payload length in bytes (`u64`) |
//! | 20..28 | number of weights (`u64`) |
//! | 28..32 | CRC32 (IEEE, `crc32fast`) of bytes 8..28 followed by the payload |
//! | 32.. | payload: bincode (little-endian, fixed-width integers) of (layout, Q-function) |
//!
//! Loading checks, in this order: the magic, the version, that the file holds exactly the
//! announced payload, that the payload can hold the announced weights, the checksum, then decodes
//! the layout's parameters and the Q-function, checks that the layout's grids fit the weights
//! present, builds the layout, and checks that layout and Q-function agree (features, grids,
//! actions). Every failure is a typed [`CmacError`]; nothing panics. The loader reads the file
//! once (so it allocates what the file holds) and decoding allocates only for data actually
//! present (serde caps every preallocation, and the weights are checked against the payload's size
//! first). Building a layout allocates tables of `n_grids` × d entries, and `n_grids` is a number
//! in the file: it is checked first against the weights present (every grid has at least one
//! feature), so that a forged `n_grids` of 2³¹ in a 200-byte file is an error, not an allocation
//! of gigabytes (found by the `qfunction_from_bytes` fuzz target, see `docs/reliability.md`).

use std::io::Write;
use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use fqi_tiles::{Layout, LayoutParams};

use crate::{CmacError, QFunction};

/// The magic bytes of a Q-function file.
pub(crate) const MAGIC: [u8; 8] = *b"FQICMACQ";
/// The format version this build writes and the newest it reads.
pub(crate) const VERSION: u32 = 1;
const HEADER: usize = 32;

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
}

/// Serializes `(layout, q)` into the file format.
pub(crate) fn encode<L: Serialize>(layout: &L, q: &QFunction) -> Result<Vec<u8>, CmacError> {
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

fn le_u64(b: &[u8]) -> u64 {
    let mut a = [0; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

fn le_u32(b: &[u8]) -> u32 {
    let mut a = [0; 4];
    a.copy_from_slice(&b[..4]);
    u32::from_le_bytes(a)
}

/// Parses the file format; `consistent` checks that layout and Q-function agree.
pub(crate) fn decode<L: DeserializeOwned>(
    bytes: &[u8],
    consistent: impl FnOnce(&L, &QFunction) -> Result<(), String>,
) -> Result<(L, QFunction), CmacError> {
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
    let version = le_u32(&bytes[8..12]);
    if version > VERSION || version == 0 {
        return Err(CmacError::UnsupportedVersion {
            supported: VERSION,
            found: version,
        });
    }
    let payload_len = le_u64(&bytes[12..20]);
    let expected = (HEADER as u64).saturating_add(payload_len);
    if expected != actual {
        return Err(CmacError::Truncated { expected, actual });
    }
    let n_weights = le_u64(&bytes[20..28]);
    if n_weights.saturating_mul(8) > payload_len {
        return Err(CmacError::InvalidFile(format!(
            "the header announces {n_weights} weights, more than the {payload_len}-byte payload holds"
        )));
    }
    let payload = &bytes[HEADER..];
    let stored = le_u32(&bytes[28..32]);
    let computed = checksum(&bytes[8..28], payload);
    if stored != computed {
        return Err(CmacError::ChecksumMismatch {
            expected: stored,
            actual: computed,
        });
    }
    let ((layout, q), used): ((L, QFunction), usize) =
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
    consistent(&layout, &q).map_err(CmacError::InvalidFile)?;
    Ok((layout, q))
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, synced, then renamed.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CmacError> {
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

/// Reads a whole file.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>, CmacError> {
    std::fs::read(path).map_err(|source| CmacError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn layout_agrees(layout: &Layout, q: &QFunction) -> Result<(), String> {
    let pairs = [
        ("n_features", layout.n_features(), q.n_features()),
        ("n_grids", layout.n_grids(), q.n_grids()),
        ("n_actions", layout.n_actions(), q.n_actions()),
    ];
    for (what, l, f) in pairs {
        if l != f {
            return Err(format!(
                "the layout has {what} = {l}, but the q-function has {f}"
            ));
        }
    }
    Ok(())
}

/// Encodes a Q-function and its layout in the Q-function file format (see
/// [`save_q_function`]).
///
/// # Errors
/// [`CmacError::ShapeMismatch`] if the layout and the Q-function disagree on the number of
/// features, grids or actions.
pub fn encode_q_function(layout: &Layout, q: &QFunction) -> Result<Vec<u8>, CmacError> {
    let pairs = [
        (
            "n_features of the layout",
            q.n_features(),
            layout.n_features(),
        ),
        ("n_grids of the layout", q.n_grids(), layout.n_grids()),
        ("n_actions of the layout", q.n_actions(), layout.n_actions()),
    ];
    for (what, expected, actual) in pairs {
        if expected != actual {
            return Err(CmacError::ShapeMismatch {
                what,
                expected,
                actual,
            });
        }
    }
    encode(layout, q)
}

/// Decodes a Q-function file's bytes (see [`load_q_function`]).
///
/// # Errors
/// As [`load_q_function`], without the I/O error.
pub fn decode_q_function(bytes: &[u8]) -> Result<(Layout, QFunction), CmacError> {
    // `Layout` deserializes from `LayoutParams` (same bytes); decoding the parameters first lets
    // `grids_fit` bound `n_grids` before the layout's per-grid tables are allocated.
    let (params, q) = decode::<LayoutParams>(bytes, grids_fit)?;
    let layout = params
        .check()
        .map_err(|e| CmacError::InvalidFile(format!("the layout is invalid: {e}")))?;
    layout_agrees(&layout, &q).map_err(CmacError::InvalidFile)?;
    Ok((layout, q))
}

/// Every grid of a valid layout has at least one feature, and the file holds one weight per
/// feature: more grids than weights is a damaged file, caught before building the layout.
fn grids_fit(params: &LayoutParams, q: &QFunction) -> Result<(), String> {
    if params.n_grids > q.n_features() {
        return Err(format!(
            "the layout has n_grids = {}, but the file holds only {} weights (at least one per grid)",
            params.n_grids,
            q.n_features()
        ));
    }
    Ok(())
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
    decode_q_function(&read(path.as_ref())?)
}
