//! The `.fqt` framing (magic, version, lengths, checksum), loading and atomic saving.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::codec::{self, EPISODE_BYTES, MAX_HEADER_BYTES};
use crate::error::{Error, Result};
use crate::set::{TransitionSet, check_dims};

/// The eight bytes every `.fqt` file starts with. Like PNG's signature, the non-ASCII first byte
/// and the CR LF / EOF bytes make text-mode transfers and accidental text files fail loudly.
pub const MAGIC: [u8; 8] = *b"\x89FQT\r\n\x1a\n";

/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Magic (8), version (4), header length (8), payload length (8).
const PREAMBLE_BYTES: usize = 28;

/// The trailing CRC-32.
const CHECKSUM_BYTES: usize = 4;

/// The `N` bytes at `at` (the caller checked that they are present).
fn read<const N: usize>(bytes: &[u8], at: usize) -> [u8; N] {
    let mut b = [0; N];
    b.copy_from_slice(&bytes[at..at + N]);
    b
}

fn truncated(part: &'static str, needed: u128, available: usize) -> Error {
    Error::Truncated {
        part,
        needed,
        available: available as u64,
    }
}

impl TransitionSet {
    /// Encodes the set in the `.fqt` format (see the crate docs for the byte layout).
    ///
    /// # Errors
    /// [`Error::Encode`] if the codec fails (it does not, for valid sets) or the header exceeds
    /// the format's 1 MiB limit ([`Error::HeaderTooLarge`]).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let header = codec::encode_header(self)?;
        let payload_len = self.len() as u128 * codec::transition_bytes(self.state_dim() as u64)
            + self.episodes().len() as u128 * EPISODE_BYTES;
        let capacity = PREAMBLE_BYTES + header.len() + payload_len as usize + CHECKSUM_BYTES;
        let mut out = Vec::with_capacity(capacity);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u64).to_le_bytes());
        out.extend_from_slice(&(payload_len as u64).to_le_bytes());
        out.extend_from_slice(&header);
        codec::encode_payload(self, &mut out)?;
        debug_assert_eq!(out.len() + CHECKSUM_BYTES, capacity);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        Ok(out)
    }

    /// Decodes and validates a `.fqt` file held in memory.
    ///
    /// Checks, in order: magic, version, framing lengths against the bytes present, checksum,
    /// header (encoding, dimensions), payload size against the header's counts (before any
    /// allocation that depends on them), payload encoding, then every invariant of the set
    /// (finite values, actions in range, status codes, episode boundaries). Allocations are
    /// bounded by a small multiple of `bytes.len()`. Never panics.
    ///
    /// # Errors
    /// [`Error::BadMagic`], [`Error::UnsupportedVersion`], [`Error::Truncated`],
    /// [`Error::TrailingBytes`], [`Error::ChecksumMismatch`], [`Error::HeaderTooLarge`],
    /// [`Error::Malformed`], [`Error::InvalidDimension`], [`Error::PayloadSize`], and the
    /// validation errors of [`TransitionSet::push`] and the episode checks
    /// ([`Error::InvalidStatus`], [`Error::InvalidEpisodes`], [`Error::NonFiniteParameter`]).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let len = bytes.len();
        let head = &bytes[..len.min(MAGIC.len())];
        if head != &MAGIC[..head.len()] {
            return Err(Error::BadMagic {
                expected: MAGIC,
                found: head.to_vec(),
            });
        }
        if len < MAGIC.len() {
            return Err(truncated("magic", MAGIC.len() as u128, len));
        }
        if len < 12 {
            return Err(truncated("version", 12, len));
        }
        let version = u32::from_le_bytes(read(bytes, 8));
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        if len < PREAMBLE_BYTES {
            return Err(truncated("lengths", PREAMBLE_BYTES as u128, len));
        }
        let header_len = u64::from_le_bytes(read(bytes, 12));
        let payload_len = u64::from_le_bytes(read(bytes, 20));
        if header_len > MAX_HEADER_BYTES as u64 {
            return Err(Error::HeaderTooLarge {
                len: header_len,
                max: MAX_HEADER_BYTES as u64,
            });
        }
        let total = PREAMBLE_BYTES as u128
            + u128::from(header_len)
            + u128::from(payload_len)
            + CHECKSUM_BYTES as u128;
        if (len as u128) < total {
            return Err(truncated("file", total, len));
        }
        if len as u128 > total {
            return Err(Error::TrailingBytes {
                expected: total as u64,
                found: len as u64,
            });
        }
        // From here on every offset is below `len`.
        let body_end = len - CHECKSUM_BYTES;
        let stored = u32::from_le_bytes(read(bytes, body_end));
        let computed = crc32fast::hash(&bytes[..body_end]);
        if stored != computed {
            return Err(Error::ChecksumMismatch { stored, computed });
        }
        let header_end = PREAMBLE_BYTES + header_len as usize;
        let header = codec::decode_header(&bytes[PREAMBLE_BYTES..header_end])?;
        check_dims(header.state_dim, header.n_actions)?;
        // The counts decide every allocation below: check them against the bytes present first.
        let needed = u128::from(header.n_transitions) * codec::transition_bytes(header.state_dim)
            + u128::from(header.n_episodes) * EPISODE_BYTES;
        if needed != u128::from(payload_len) {
            return Err(Error::PayloadSize {
                n_transitions: header.n_transitions,
                state_dim: header.state_dim,
                n_episodes: header.n_episodes,
                needed,
                available: payload_len,
            });
        }
        codec::decode_payload(&bytes[header_end..body_end], header)
    }

    /// Loads and validates a `.fqt` file.
    ///
    /// # Errors
    /// [`Error::Io`] (with the path) if the file cannot be read; otherwise as
    /// [`TransitionSet::from_bytes`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = fs::read(path).map_err(io_at(path))?;
        Self::from_bytes(&bytes)
    }

    /// Saves the set as a `.fqt` file, atomically: the bytes go to a temporary file in the same
    /// directory, which is flushed to disk and then renamed over `path`. A reader sees the old
    /// file or the new one, never a mixture; on error the old file is untouched and the temporary
    /// file is removed.
    ///
    /// # Errors
    /// [`Error::Io`] with the path concerned; [`Error::Encode`] as for [`Self::to_bytes`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        write_atomic(path.as_ref(), &self.to_bytes()?)
    }
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The [`Error::Io`] of an i/o error on `path`.
pub(crate) fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> Error + use<> {
    let path = path.to_owned();
    move |source| Error::Io { path, source }
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        io_at(path)(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names no file",
        ))
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(file_name);
    temp_name.push(format!(
        ".{}.{}.tmp",
        std::process::id(),
        TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let temp = dir.join(temp_name);
    let mut file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp)
        .map_err(io_at(&temp))?;
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .map_err(io_at(&temp))
        .and_then(|()| {
            drop(file);
            fs::rename(&temp, path).map_err(io_at(path))
        });
    if let Err(e) = written {
        // Best effort: the temporary file is ours, and the error that matters is the first one.
        let _ = fs::remove_file(&temp);
        return Err(e);
    }
    sync_dir(&dir)
}

/// Flushes the directory entry of a rename to disk (POSIX needs the directory fsynced).
#[cfg(unix)]
fn sync_dir(dir: &Path) -> Result<()> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io_at(dir))
}

#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> Result<()> {
    Ok(())
}
