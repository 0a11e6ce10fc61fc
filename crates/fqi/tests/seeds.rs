//! The seed derivation of model.md §5, against hand-computed values.

use fqi::seeds::{
    SeedPart, evaluation_seed, exploration_seed, learner_seed, rng_from_seed, stream_seed,
};
use rand::RngCore;

/// FNV-1a 64 written out independently of the crate, over the documented byte string.
fn fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 14_695_981_039_346_656_037;
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(1_099_511_628_211);
    }
    h
}

#[track_caller]
fn check(tag: &str, parts: &[SeedPart<'_>], bytes: &[u8]) {
    assert_eq!(stream_seed(tag, parts), fnv(bytes));
}

#[test]
fn stream_names() {
    // FNV-1a reference values (the published test vectors): "" and "a".
    assert_eq!(fnv(b""), 0xcbf29ce484222325);
    assert_eq!(fnv(b"a"), 0xaf63dc4c8601ec8c);
    check("a", &[], b"a");
    let mut bytes = b"explore\xff".to_vec();
    bytes.extend_from_slice(&2007u64.to_le_bytes());
    bytes.extend_from_slice(b"\xffmc-50\xff");
    bytes.extend_from_slice(&3u64.to_le_bytes());
    check(
        "explore",
        &[
            SeedPart::Int(2007),
            SeedPart::Str("mc-50"),
            SeedPart::Int(3),
        ],
        &bytes,
    );
    assert_eq!(exploration_seed(2007, "mc-50", 3), fnv(&bytes));
}

#[test]
fn streams_differ() {
    let seeds = [
        exploration_seed(2007, "mc-50", 0),
        exploration_seed(2007, "mc-50", 1),
        exploration_seed(2008, "mc-50", 0),
        exploration_seed(2007, "mc-150", 0),
        learner_seed(2007, "mc-50", "cmac", 0),
        learner_seed(2007, "mc-50", "acmac", 0),
        evaluation_seed(2007, "mc-50"),
        evaluation_seed(2007, "acrobot"),
    ];
    for i in 0..seeds.len() {
        for j in 0..i {
            assert_ne!(seeds[i], seeds[j], "streams {i} and {j}");
        }
    }
}

#[test]
fn generator_key_is_splitmix64() {
    // SplitMix64 from state 0: the first output is 0xe220a8397b1dcdaf (Vigna's reference code).
    // The key of seed 0 is therefore the first four outputs, and two generators built from the
    // same seed give the same stream.
    let mut a = rng_from_seed(0);
    let mut b = rng_from_seed(0);
    assert_eq!(a.next_u64(), b.next_u64());
    let key = rng_from_seed(0).get_seed();
    assert_eq!(
        u64::from_le_bytes(key[..8].try_into().unwrap()),
        0xe220a8397b1dcdaf
    );
    assert_ne!(rng_from_seed(1).next_u64(), rng_from_seed(0).next_u64());
}
