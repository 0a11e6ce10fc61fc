//! Transition sets for batch reinforcement learning, with a durable, versioned, checksummed file
//! format.
//!
//! A [`TransitionSet`] is the set F of fitted Q iteration: transitions (s, u, r, s′, status)
//! stored column-wise for any state dimension d, with episode boundaries ([`Episode`],
//! [`EpisodeEnd`]), in collection order. The learners read it through zero-copy views
//! ([`TransitionSet::states`], [`TransitionSet::next_state`], [`TransitionSet::actions`],
//! [`TransitionSet::rewards`], [`TransitionSet::is_terminal`]); states are `&[f64]` rows.
//! Transitions are appended one at a time ([`TransitionSet::push`],
//! [`TransitionSet::end_episode`]) or a whole episode at once ([`EpisodeBuilder`],
//! [`TransitionSet::append_episode`]); every append is validated and all-or-nothing.
//!
//! This crate does not depend on the plants: it has its own [`Status`] (continuing, goal,
//! failure), and the `fqi` crate converts.
//!
//! Why column-wise: the inference loop of FQI reads all next states in one pass (targets) and
//! all states, actions and targets in another (fitting). Contiguous columns make those passes
//! sequential reads, and let the file payload be the columns as they are in memory.
//!
//! # Files
//!
//! [`TransitionSet::save`] and [`TransitionSet::load`] (or [`TransitionSet::to_bytes`] and
//! [`TransitionSet::from_bytes`]) use the binary `.fqt` format; [`TransitionSet::save_csv`] and
//! [`TransitionSet::load_csv`] a CSV text form, one transition a row, that starts with its column
//! row `episode,step,s0..s{d-1},action,reward,ns0..ns{d-1},status` (so `pandas.read_csv(path)`
//! and Python's `csv.DictReader` read it as it is), and a sidecar file [`csv_meta_path`]
//! (`NAME.meta`) for the header fields that the columns cannot carry (plant, parameters, number
//! of actions, metadata). Both forms round-trip bit-exactly.
//!
//! The sidecar holds `#` lines, one field a line, tab-separated, with backslash, tab, newline and
//! carriage return escaped as `\\`, `\t`, `\n`, `\r`: `# fqi-transitions csv⇥1`, `# plant⇥NAME`,
//! `# plant_param⇥NAME⇥VALUE` (one per parameter), `# n_actions⇥N`, `# metadata⇥KEY⇥VALUE` (one
//! per entry), and `# last_episode⇥open` when the last episode is still open (`⇥` is a tab). The
//! older layout, the same lines before the column row of the CSV itself, is still read. All are
//! optional on import: without them the plant is unknown (empty), the number of actions is the
//! largest action index plus one, and the last episode is truncated; other `#` lines are
//! comments. Episode and step numbers must count up from 0; an episode ends as terminated exactly
//! when its last status is goal or failure. Floats are printed with Rust's `{}` (the shortest
//! decimal that parses back to the same `f64`).
//! Saving is atomic: a temporary file in the same directory, fsync, rename.
//!
//! ## The `.fqt` format, version 1
//!
//! All integers are little-endian.
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 8 | magic [`MAGIC`] = `89 46 51 54 0d 0a 1a 0a` (`\x89FQT\r\n\x1a\n`) |
//! | 8 | 4 | format version, `u32` ([`FORMAT_VERSION`] = 1) |
//! | 12 | 8 | header length H, `u64` (at most 1 MiB) |
//! | 20 | 8 | payload length P, `u64` |
//! | 28 | H | header, bincode (below) |
//! | 28 + H | P | payload, bincode (below) |
//! | 28 + H + P | 4 | CRC-32 (IEEE, `crc32fast`), `u32`, of bytes `0 .. 28 + H + P` |
//!
//! The file is exactly 32 + H + P bytes. The checksum covers the magic, version and lengths as
//! well as header and payload, so that every single-bit error anywhere is detected.
//!
//! The header and payload are encoded with bincode 2 (serde), little-endian, fixed-width
//! integers (`u64` for lengths and counts), in one module so that the codec can be swapped.
//! Strings are a `u64` byte length then UTF-8 bytes; maps a `u64` entry count then the entries
//! in ascending key order (duplicates rejected).
//!
//! Header, in order: `plant` (string), `plant_params` (map string → `f64`), `state_dim` d
//! (`u64`, 1 ..= 65,536), `n_actions` (`u64`, 1 ..= 2³² − 1), `n_transitions` n (`u64`),
//! `n_episodes` e (`u64`), `metadata` (map string → string).
//!
//! Payload, columns with no length prefixes (the header gives the lengths), so
//! P = n · (16d + 13) + 9e exactly:
//!
//! | column | values | each |
//! |---|---|---|
//! | states | n · d, row-major | `f64` |
//! | actions | n | `u32`, below `n_actions` |
//! | rewards | n | `f64` |
//! | next states | n · d, row-major | `f64` |
//! | statuses | n | `u8`: 0 continuing, 1 goal, 2 failure |
//! | episodes | e | `u64` length ≥ 1, then `u8` end: 0 open, 1 terminated, 2 truncated |
//!
//! Loading checks magic, version, lengths against the file size, checksum, header, then that
//! P equals the size the header's counts need, *before* any allocation that depends on a count:
//! a header that claims 10¹² transitions in a 100-byte file is an [`Error::PayloadSize`], not an
//! allocation. Then every value: finite states, rewards and parameters, actions in range, status
//! and end codes, episodes that partition the transitions (terminal statuses only as the last
//! transition of a terminated episode, an open episode only last). The loader never panics; a
//! file from a newer writer is [`Error::UnsupportedVersion`].
//!
//! # Example
//!
//! ```
//! use fqi_transitions::{Status, TransitionSet};
//!
//! # fn main() -> Result<(), fqi_transitions::Error> {
//! let mut set = TransitionSet::new(2, 3)?;
//! set.push(&[-0.5, 0.0], 2, -1.0, &[-0.49, 0.01], Status::Continuing)?;
//! set.push(&[-0.49, 0.01], 2, 0.0, &[0.5, 0.02], Status::Goal)?; // ends the episode
//! set.push(&[0.1, 0.0], 0, -1.0, &[0.09, -0.01], Status::Continuing)?;
//! set.end_episode()?; // truncated by a step limit
//!
//! assert_eq!(set.len(), 3);
//! assert_eq!(set.next_state(1), &[0.5, 0.02]);
//! assert!(set.is_terminal(1));
//! assert_eq!(set.episodes()[1].range(), 2..3);
//!
//! let bytes = set.to_bytes()?;
//! assert_eq!(TransitionSet::from_bytes(&bytes)?, set);
//! let csv = set.to_csv_string()?; // starts with the column row
//! let meta = set.csv_meta_string(); // the sidecar: plant, parameters, metadata
//! assert!(csv.starts_with("episode,step,s0,s1,action,reward,ns0,ns1,status\n"));
//! assert_eq!(TransitionSet::parse_csv_with_meta(&csv, &meta)?, set);
//! # Ok(())
//! # }
//! ```

#![forbid(unsafe_code)]

mod codec;
mod csv_io;
mod error;
mod file;
mod set;
mod status;

pub use crate::csv_io::csv_meta_path;
pub use crate::error::{Error, Result};
pub use crate::file::{FORMAT_VERSION, MAGIC};
pub use crate::set::{
    EpisodeBuilder, Header, MAX_N_ACTIONS, MAX_STATE_DIM, Summary, TransitionSet,
};
pub use crate::status::{Episode, EpisodeEnd, Status};

// The README's example, compiled and run with the doctests (never built otherwise).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
