//! The codec: bincode 2 with serde, used here and nowhere else, so that it can be swapped.
//!
//! Both parts use bincode's little-endian fixed-width integer encoding, so the payload's size is
//! a function of the header's counts alone and the loader checks it exactly before decoding.
//!
//! - The header is a bincode-encoded struct whose strings are *borrowed* from the input and
//!   whose maps are `BTreeMap`s (which serde fills entry by entry, without preallocating), under
//!   bincode's `with_limit` of [`MAX_HEADER_BYTES`]: decoding allocates only for data actually
//!   present. It must also be canonical: re-encoding it gives the same bytes (no duplicate or
//!   unsorted map keys).
//! - The payload is a tuple of columns, each encoded as a serde *tuple* of known length (no length
//!   prefix): states (n·d `f64`), actions (n `u32`), rewards (n `f64`), next states (n·d `f64`),
//!   status codes (n `u8`), then per episode its length (`u64`) and end code (`u8`). The decoder
//!   is a `DeserializeSeed` that knows the lengths from the validated header, so every column is
//!   allocated once, at its exact size, which the caller has already checked against the bytes
//!   present. (bincode's limit is a compile-time constant, so it cannot follow the file's size;
//!   the exact size check does that job for the payload.)

use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;

use bincode::config::{self, Configuration, Fixint, Limit, LittleEndian};
use serde::de::{DeserializeSeed, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{Error, Result};
use crate::set::{Columns, TransitionSet};

/// The largest header the format allows, in bytes.
pub(crate) const MAX_HEADER_BYTES: usize = 1 << 20;

const HEADER_CONFIG: Configuration<LittleEndian, Fixint, Limit<MAX_HEADER_BYTES>> =
    PAYLOAD_CONFIG.with_limit::<MAX_HEADER_BYTES>();
const PAYLOAD_CONFIG: Configuration<LittleEndian, Fixint> = config::standard()
    .with_little_endian()
    .with_fixed_int_encoding();

/// Bytes per transition in the payload for state dimension d: two states, an action, a reward and
/// a status code.
pub(crate) fn transition_bytes(state_dim: u64) -> u128 {
    16 * u128::from(state_dim) + 4 + 8 + 1
}

/// Bytes per episode in the payload: its length and its end code.
pub(crate) const EPISODE_BYTES: u128 = 8 + 1;

/// The header as encoded (strings borrowed, counts as `u64`), and as decoded before its counts
/// are trusted.
#[derive(Serialize, Deserialize)]
pub(crate) struct HeaderWire<'a> {
    plant: &'a str,
    plant_params: BTreeMap<&'a str, f64>,
    pub(crate) state_dim: u64,
    pub(crate) n_actions: u64,
    pub(crate) n_transitions: u64,
    pub(crate) n_episodes: u64,
    metadata: BTreeMap<&'a str, &'a str>,
}

fn encode_error(e: bincode::error::EncodeError) -> Error {
    Error::Encode {
        reason: e.to_string(),
    }
}

/// Encodes the header of `set`.
pub(crate) fn encode_header(set: &TransitionSet) -> Result<Vec<u8>> {
    let wire = HeaderWire {
        plant: set.plant(),
        plant_params: set
            .plant_params()
            .iter()
            .map(|(k, &v)| (k.as_str(), v))
            .collect(),
        state_dim: set.state_dim() as u64,
        n_actions: set.n_actions() as u64,
        n_transitions: set.len() as u64,
        n_episodes: set.episodes().len() as u64,
        metadata: set
            .metadata()
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect(),
    };
    bincode::serde::encode_to_vec(wire, HEADER_CONFIG).map_err(encode_error)
}

/// The value of `decoded`, bincode's decoding of `bytes`, if it used every byte: otherwise
/// [`Error::Malformed`] of `part` (whose `what` fill fewer bytes).
fn whole<T>(
    part: &'static str,
    what: &str,
    bytes: &[u8],
    decoded: std::result::Result<(T, usize), bincode::error::DecodeError>,
) -> Result<T> {
    let malformed = |reason: String| Error::Malformed { part, reason };
    let (value, used) = decoded.map_err(|e| malformed(e.to_string()))?;
    if used != bytes.len() {
        return Err(malformed(format!(
            "the {part} length is {} bytes, but its {what} fill {used}",
            bytes.len()
        )));
    }
    Ok(value)
}

/// Decodes a header that must fill `bytes` exactly and be canonical.
pub(crate) fn decode_header(bytes: &[u8]) -> Result<HeaderWire<'_>> {
    let decoded = bincode::serde::borrow_decode_from_slice(bytes, HEADER_CONFIG);
    let wire: HeaderWire<'_> = whole("header", "fields", bytes, decoded)?;
    let again = bincode::serde::encode_to_vec(&wire, HEADER_CONFIG).map_err(encode_error)?;
    if again != bytes {
        return Err(Error::Malformed {
            part: "header",
            reason: "its maps are not in canonical form (duplicate or unsorted keys)".to_owned(),
        });
    }
    Ok(wire)
}

/// A column written as a serde tuple: its values with no length prefix.
struct Column<I>(I);

impl<I: ExactSizeIterator + Clone> Serialize for Column<I>
where
    I::Item: Serialize,
{
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut tuple = serializer.serialize_tuple(self.0.len())?;
        for v in self.0.clone() {
            tuple.serialize_element(&v)?;
        }
        tuple.end()
    }
}

/// Encodes the payload of `set` onto the end of `out`.
pub(crate) fn encode_payload(set: &TransitionSet, out: &mut Vec<u8>) -> Result<()> {
    let payload = (
        Column(set.states().iter()),
        Column(set.actions().iter()),
        Column(set.rewards().iter()),
        Column(set.next_states().iter()),
        Column(set.statuses().iter().map(|s| s.code())),
        // Per episode its length (`u64`) and end code (`u8`).
        Column(set.episodes().iter().map(|e| (e.len as u64, e.end.code()))),
    );
    bincode::serde::encode_into_std_write(payload, out, PAYLOAD_CONFIG)
        .map(|_| ())
        .map_err(encode_error)
}

/// Decodes a column of exactly `len` values, allocated once at that size.
struct ColumnSeed<T> {
    len: usize,
    _t: PhantomData<T>,
}

impl<'de, T: Deserialize<'de>> DeserializeSeed<'de> for ColumnSeed<T> {
    type Value = Vec<T>;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Vec<T>, D::Error> {
        deserializer.deserialize_tuple(self.len, self)
    }
}

impl<'de, T: Deserialize<'de>> Visitor<'de> for ColumnSeed<T> {
    type Value = Vec<T>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a column of {} values", self.len)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut values = Vec::with_capacity(self.len);
        while values.len() < self.len {
            match seq.next_element()? {
                Some(v) => values.push(v),
                None => return Err(serde::de::Error::invalid_length(values.len(), &self)),
            }
        }
        Ok(values)
    }
}

/// The column lengths of a payload, known from a validated header.
struct PayloadSeed {
    n: usize,
    d: usize,
    n_episodes: usize,
}

type PayloadColumns = (
    Vec<f64>,
    Vec<u32>,
    Vec<f64>,
    Vec<f64>,
    Vec<u8>,
    Vec<(u64, u8)>,
);

impl<'de> DeserializeSeed<'de> for PayloadSeed {
    type Value = PayloadColumns;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Self::Value, D::Error> {
        deserializer.deserialize_tuple(6, self)
    }
}

impl<'de> Visitor<'de> for PayloadSeed {
    type Value = PayloadColumns;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the six payload columns")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        fn next<'de, A: SeqAccess<'de>, T: Deserialize<'de>>(
            seq: &mut A,
            len: usize,
            index: usize,
            visitor: &PayloadSeed,
        ) -> Result<Vec<T>, A::Error> {
            seq.next_element_seed(ColumnSeed {
                len,
                _t: PhantomData,
            })?
            .ok_or_else(|| serde::de::Error::invalid_length(index, visitor))
        }
        let (n, nd) = (self.n, self.n * self.d);
        Ok((
            next(&mut seq, nd, 0, &self)?,
            next(&mut seq, n, 1, &self)?,
            next(&mut seq, n, 2, &self)?,
            next(&mut seq, nd, 3, &self)?,
            next(&mut seq, n, 4, &self)?,
            next(&mut seq, self.n_episodes, 5, &self)?,
        ))
    }
}

/// Decodes a payload whose size the caller has checked against the header's counts, and hands
/// the columns to the set's validation.
pub(crate) fn decode_payload(bytes: &[u8], header: HeaderWire<'_>) -> Result<TransitionSet> {
    // The caller checked n·(16d + 13) + 9·episodes == bytes.len(), so these fit in usize.
    let seed = PayloadSeed {
        n: header.n_transitions as usize,
        d: header.state_dim as usize,
        n_episodes: header.n_episodes as usize,
    };
    let decoded = bincode::serde::seed_decode_from_slice(seed, bytes, PAYLOAD_CONFIG);
    let (states, actions, rewards, next_states, status_codes, episodes) =
        whole("payload", "columns", bytes, decoded)?;
    TransitionSet::from_columns(Columns {
        plant: header.plant.to_owned(),
        plant_params: header
            .plant_params
            .iter()
            .map(|(&k, &v)| (k.to_owned(), v))
            .collect(),
        metadata: header
            .metadata
            .iter()
            .map(|(&k, &v)| (k.to_owned(), v.to_owned()))
            .collect(),
        state_dim: header.state_dim as usize,
        n_actions: header.n_actions as usize,
        states,
        actions,
        rewards,
        next_states,
        status_codes,
        episodes,
    })
}
