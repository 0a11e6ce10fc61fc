//! Random streams (model.md §5.6): ChaCha8 generators derived from the master seed, the
//! experiment's seed key and the run.
//!
//! A stream is named by a purpose tag and a list of parts ([`stream_seed`]: FNV-1a of
//! `tag 0xff part 0xff part …`); its generator is [`rng_from_seed`] (a ChaCha8 key of four
//! SplitMix64 outputs). Nothing depends on `std::hash`, the platform or the Rust version.
//! Exploration does not depend on the learner, so with ε = 1 every learner of run k sees the same
//! transition set (common random numbers).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use SeedPart::{Int, Str};

/// One part of a stream's name.
#[derive(Debug, Clone, Copy)]
pub enum SeedPart<'a> {
    /// An integer (written as 8 little-endian bytes).
    Int(u64),
    /// A string (written as its UTF-8 bytes).
    Str(&'a str),
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a, 64 bits, of `bytes`, continuing from `hash`.
pub(crate) fn fnv1a(mut hash: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(FNV_PRIME);
    }
    hash
}

/// FNV-1a, 64 bits, of `bytes` from the offset basis.
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a(FNV_OFFSET, bytes)
}

/// One step of the SplitMix64 generator (Steele, Lea & Flood 2014): advance the state by the
/// golden-ratio increment, then apply the finaliser.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    fqi_tiles::splitmix64(*state)
}

/// The 64-bit seed of the stream `tag` with `parts` (see the module docs).
pub fn stream_seed(tag: &str, parts: &[SeedPart<'_>]) -> u64 {
    let mut h = fnv1a64(tag.as_bytes());
    for part in parts {
        h = fnv1a(h, &[0xff]);
        h = match part {
            SeedPart::Int(v) => fnv1a(h, &v.to_le_bytes()),
            SeedPart::Str(s) => fnv1a(h, s.as_bytes()),
        };
    }
    h
}

/// The ChaCha8 generator of a 64-bit stream seed: four SplitMix64 outputs as the key.
pub fn rng_from_seed(seed: u64) -> ChaCha8Rng {
    let mut state = seed;
    let mut key = [0u8; 32];
    for chunk in key.chunks_exact_mut(8) {
        chunk.copy_from_slice(&splitmix64(&mut state).to_le_bytes());
    }
    ChaCha8Rng::from_seed(key)
}

/// The seed of run `run`'s exploration stream.
pub fn exploration_seed(master: u64, key: &str, run: u32) -> u64 {
    stream_seed("explore", &[Int(master), Str(key), Int(run.into())])
}

/// The seed of the learner-internal stream of `learner` (its name) in run `run`.
pub fn learner_seed(master: u64, key: &str, learner: &str, run: u32) -> u64 {
    stream_seed(
        "learner",
        &[Int(master), Str(key), Str(learner), Int(run.into())],
    )
}

/// The seed of the stream that draws an experiment's evaluation start states.
pub fn evaluation_seed(master: u64, key: &str) -> u64 {
    stream_seed("eval", &[Int(master), Str(key)])
}

/// The seed of random tile offsets.
pub fn tiles_seed(master: u64, key: &str) -> u64 {
    stream_seed("tiles", &[Int(master), Str(key)])
}
