//! The `.fqt` format: round trips, damaged files, forged headers, allocation bounds.

use proptest::prelude::*;

use fqi_transitions::{EpisodeEnd, Error, FORMAT_VERSION, MAGIC, Status, TransitionSet};

use crate::{assert_identical, error_of, largest_allocation, small_set};

/// Patches `bytes` at `offset` and rewrites the checksum, so that only the loader's validation
/// behind the checksum can catch the change (what a fuzzer or a buggy writer produces).
fn forge(bytes: &[u8], offset: usize, patch: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    out[offset..offset + patch.len()].copy_from_slice(patch);
    let body = out.len() - 4;
    let crc = crc32fast::hash(&out[..body]);
    out[body..].copy_from_slice(&crc.to_le_bytes());
    out
}

fn header_len(bytes: &[u8]) -> usize {
    u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize
}

/// The offset of the payload (the first state value).
fn payload_offset(bytes: &[u8]) -> usize {
    28 + header_len(bytes)
}

/// Loads forged bytes and checks the error's message.
#[track_caller]
fn check_rejected(bytes: &[u8], message: &str) {
    let e = error_of(TransitionSet::from_bytes(bytes));
    assert_eq!(e.to_string(), message);
}

#[test]
fn layout_matches_the_documented_table() {
    let set = small_set();
    let bytes = set.to_bytes().unwrap();
    assert_eq!(bytes[..8], MAGIC);
    assert_eq!(&bytes[..8], b"\x89FQT\r\n\x1a\n");
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()),
        FORMAT_VERSION
    );
    let h = header_len(&bytes);
    let p = u64::from_le_bytes(bytes[20..28].try_into().unwrap()) as usize;
    // 5 transitions of dimension 2 in 4 episodes: 5 * (16 * 2 + 13) + 4 * 9.
    assert_eq!(p, 5 * 45 + 36);
    assert_eq!(bytes.len(), 28 + h + p + 4);
    let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap());
    assert_eq!(crc, crc32fast::hash(&bytes[..bytes.len() - 4]));
    // The header starts with the plant's name, a u64 length then its bytes.
    assert_eq!(u64::from_le_bytes(bytes[28..36].try_into().unwrap()), 12);
    assert_eq!(&bytes[36..48], b"mountain-car");
    // The payload starts with the first state, little-endian f64.
    let at = payload_offset(&bytes);
    assert_eq!(
        f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()),
        -0.5
    );
    // The status column comes after states, actions, rewards and next states.
    let statuses = at + 5 * 2 * 8 + 5 * 4 + 5 * 8 + 5 * 2 * 8;
    assert_eq!(bytes[statuses..statuses + 5], [0, 1, 2, 0, 0]);
    // Then the episodes: length u64, end code u8.
    let episodes = statuses + 5;
    assert_eq!(
        u64::from_le_bytes(bytes[episodes..episodes + 8].try_into().unwrap()),
        2
    );
    assert_eq!(bytes[episodes + 8], EpisodeEnd::Terminated.code());
}

#[test]
fn small_set_round_trips_bit_exactly() {
    let set = small_set();
    let bytes = set.to_bytes().unwrap();
    let back = TransitionSet::from_bytes(&bytes).unwrap();
    assert_identical(&set, &back);
    assert_eq!(back.to_bytes().unwrap(), bytes, "encoding is canonical");
    assert_eq!(back.state(0)[1].to_bits(), 0.0f64.to_bits());
    assert_eq!(back.next_state(0)[1].to_bits(), (-0.0f64).to_bits());
    assert_eq!(back.state(2)[1], 5e-324);
}

#[test]
fn every_truncation_is_truncated() {
    let bytes = small_set().to_bytes().unwrap();
    for len in 0..bytes.len() {
        let (result, largest) = largest_allocation(|| TransitionSet::from_bytes(&bytes[..len]));
        let e = error_of(result);
        assert!(matches!(e, Error::Truncated { .. }), "length {len}: {e}");
        assert!(largest <= 1024, "length {len}: allocated {largest} bytes");
    }
}

#[test]
fn every_bit_flip_is_detected() {
    let bytes = small_set().to_bytes().unwrap();
    let mut damaged = bytes.clone();
    for byte in 0..bytes.len() {
        for bit in 0..8 {
            damaged[byte] ^= 1 << bit;
            let (result, largest) = largest_allocation(|| TransitionSet::from_bytes(&damaged));
            let e = error_of(result);
            let expected = match byte {
                0..8 => matches!(e, Error::BadMagic { .. }),
                8..12 => matches!(e, Error::UnsupportedVersion { supported: 1, .. }),
                12..28 => matches!(
                    e,
                    Error::Truncated { .. }
                        | Error::TrailingBytes { .. }
                        | Error::HeaderTooLarge { .. }
                ),
                _ => matches!(e, Error::ChecksumMismatch { .. }),
            };
            assert!(expected, "byte {byte}, bit {bit}: unexpected error {e}");
            assert!(
                largest <= 1024,
                "byte {byte}, bit {bit}: allocated {largest} bytes"
            );
            damaged[byte] ^= 1 << bit;
        }
    }
    assert_eq!(damaged, bytes);
}

#[test]
fn trailing_bytes_are_rejected() {
    let mut bytes = small_set().to_bytes().unwrap();
    let len = bytes.len() as u64;
    bytes.push(0);
    check_rejected(
        &bytes,
        &format!(
            "trailing bytes: the framing announces {len} bytes, but the file holds {}",
            len + 1
        ),
    );
}

#[test]
fn wrong_magic_is_bad_magic() {
    let e = error_of(TransitionSet::from_bytes(
        b"episode,step,s0,action,reward,ns0,status\n",
    ));
    assert!(matches!(e, Error::BadMagic { .. }), "{e}");
    assert!(
        e.to_string()
            .starts_with("bad magic: a .fqt file starts with the bytes")
    );
    let e = error_of(TransitionSet::from_bytes(b"\x89FQx"));
    assert!(
        matches!(e, Error::BadMagic { ref found, .. } if found == b"\x89FQx"),
        "{e}"
    );
}

#[test]
fn a_future_version_is_unsupported() {
    let bytes = small_set().to_bytes().unwrap();
    for version in [2u32, 7, u32::MAX, 0] {
        let mut future = bytes.clone();
        future[8..12].copy_from_slice(&version.to_le_bytes());
        let e = error_of(TransitionSet::from_bytes(&future));
        assert!(
            matches!(e, Error::UnsupportedVersion { found, supported: 1 } if found == version),
            "{e}"
        );
    }
    let mut future = bytes;
    future[8] = 2;
    check_rejected(
        &future,
        "unsupported format version 2: this build reads version 1",
    );
}

/// An empty set of dimension 1 with no plant: 28 + 56 + 0 + 4 = 88 bytes; the header fields are
/// plant (8), plant_params (8), state_dim, n_actions, n_transitions, n_episodes, metadata (8 each).
fn empty_file() -> Vec<u8> {
    let bytes = TransitionSet::new(1, 1).unwrap().to_bytes().unwrap();
    assert_eq!(bytes.len(), 88);
    bytes
}

const N_TRANSITIONS_AT: usize = 28 + 8 + 8 + 8 + 8;

#[test]
fn a_header_claiming_1e12_transitions_is_rejected_without_allocating() {
    // The recorder itself sees allocations (so the bounds below can fail).
    let (v, largest) = largest_allocation(|| vec![1u8; 5000]);
    assert!(largest >= 5000 && v.len() == 5000);
    let bytes = empty_file();
    let claim = forge(
        &bytes,
        N_TRANSITIONS_AT,
        &1_000_000_000_000u64.to_le_bytes(),
    );
    let (result, largest) = largest_allocation(|| TransitionSet::from_bytes(&claim));
    let e = error_of(result);
    assert!(
        matches!(
            e,
            Error::PayloadSize {
                n_transitions: 1_000_000_000_000,
                available: 0,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "payload size mismatch: 1000000000000 transitions of dimension 1 in 0 episodes need a \
         payload of 29000000000000 bytes, but the file holds 0"
    );
    assert!(
        largest <= 256,
        "allocated {largest} bytes for an 88-byte file"
    );

    // The same claim with a payload length to match is a truncated file.
    let mut both = forge(&claim, 20, &29_000_000_000_000u64.to_le_bytes());
    let (result, largest) = largest_allocation(|| TransitionSet::from_bytes(&both));
    assert!(matches!(
        error_of(result),
        Error::Truncated { part: "file", .. }
    ));
    assert!(largest <= 256);
    // And with the maximal counts nothing overflows.
    both = forge(&claim, N_TRANSITIONS_AT, &u64::MAX.to_le_bytes());
    both = forge(&both, 20, &u64::MAX.to_le_bytes());
    assert!(matches!(
        error_of(TransitionSet::from_bytes(&both)),
        Error::Truncated { .. }
    ));
}

#[test]
fn forged_headers_are_validated() {
    let bytes = empty_file();
    let state_dim_at = N_TRANSITIONS_AT - 16;
    check_rejected(
        &forge(&bytes, state_dim_at, &0u64.to_le_bytes()),
        "state_dim should be in [1, 65536], but is 0",
    );
    check_rejected(
        &forge(&bytes, state_dim_at + 8, &0u64.to_le_bytes()),
        "n_actions should be in [1, 4294967295], but is 0",
    );
    // A plant name that claims more bytes than the header holds.
    let e = error_of(TransitionSet::from_bytes(&forge(
        &bytes,
        28,
        &u64::MAX.to_le_bytes(),
    )));
    assert!(matches!(e, Error::Malformed { part: "header", .. }), "{e}");
    let (result, largest) = largest_allocation(|| {
        TransitionSet::from_bytes(&forge(&bytes, 28, &1_000_000u64.to_le_bytes()))
    });
    assert!(matches!(
        error_of(result),
        Error::Malformed { part: "header", .. }
    ));
    assert!(largest <= 1024, "allocated {largest} bytes");
    // A header length above the limit.
    check_rejected(
        &forge(&bytes, 12, &(1u64 << 21).to_le_bytes()),
        "header too large: the header length should be at most 1048576 bytes, but is 2097152",
    );
}

#[test]
fn forged_payloads_are_validated() {
    let set = small_set();
    let bytes = set.to_bytes().unwrap();
    let at = payload_offset(&bytes);
    let (actions, rewards) = (at + 80, at + 80 + 20);
    let statuses = at + 80 + 20 + 40 + 80;
    let episodes = statuses + 5;
    check_rejected(
        &forge(&bytes, at + 3 * 8, &f64::NAN.to_le_bytes()),
        "non-finite value in row 1, column s1: every value should be finite, but this one is NaN",
    );
    check_rejected(
        &forge(&bytes, rewards + 8 * 4, &f64::INFINITY.to_le_bytes()),
        "non-finite value in row 4, column reward: every value should be finite, but this one is inf",
    );
    check_rejected(
        &forge(&bytes, actions + 4, &3u32.to_le_bytes()),
        "action out of range in row 1: action should be in [0, 3), but is 3",
    );
    check_rejected(
        &forge(&bytes, statuses + 3, &[7]),
        "invalid status in row 3: the status code should be 0, 1 or 2, but is 7",
    );
    check_rejected(
        &forge(&bytes, statuses + 1, &[Status::Continuing.code()]),
        "invalid episodes: episode 0 is terminated, but its last transition's status is continuing",
    );
    check_rejected(
        &forge(&bytes, statuses, &[Status::Goal.code()]),
        "invalid episodes: transition 0 is terminal but is not the last of episode 0",
    );
    check_rejected(
        &forge(&bytes, episodes, &3u64.to_le_bytes()),
        "invalid episodes: transition 1 is terminal but is not the last of episode 0",
    );
    check_rejected(
        &forge(&bytes, episodes, &0u64.to_le_bytes()),
        "invalid episodes: episode 0 should hold between 1 and 5 transitions, but holds 0",
    );
    check_rejected(
        &forge(&bytes, episodes + 2 * 9 + 8, &[EpisodeEnd::Open.code()]),
        "invalid episodes: episode 2 is open, but only the last episode can be",
    );
    check_rejected(
        &forge(&bytes, episodes + 3 * 9 + 8, &[9]),
        "invalid episodes: episode 3 has end code 9, but the end code should be 0, 1 or 2",
    );
    check_rejected(
        &forge(&bytes, episodes + 3 * 9, &2u64.to_le_bytes()),
        "invalid episodes: episode 3 should hold between 1 and 1 transitions, but holds 2",
    );
}

fn finite() -> impl Strategy<Value = f64> {
    use proptest::num::f64::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO
}

/// How an episode of a generated set ends.
#[derive(Debug, Clone, Copy)]
enum Ending {
    Goal,
    Failure,
    Truncated,
    Open,
}

/// A random set: dimension 1 to 4, 1 to 5 actions, up to 6 episodes of 1 to 5 transitions, any
/// finite floats, plant parameters and metadata with tabs, newlines and backslashes.
pub(crate) fn arbitrary_set() -> impl Strategy<Value = TransitionSet> {
    (1usize..=4, 1u32..=5).prop_flat_map(|(d, n_actions)| {
        let transition = (
            prop::collection::vec(finite(), d),
            0..n_actions,
            finite(),
            prop::collection::vec(finite(), d),
        );
        let ending = prop_oneof![
            Just(Ending::Goal),
            Just(Ending::Failure),
            Just(Ending::Truncated),
            Just(Ending::Open)
        ];
        let episode = (prop::collection::vec(transition, 1..=5), ending);
        let text = "[a-z\\t\\n\\\\=,# é]{0,8}";
        (
            prop::collection::vec(episode, 0..=6),
            text,
            prop::collection::btree_map(text, finite(), 0..3),
            prop::collection::btree_map(text, text, 0..3),
        )
            .prop_map(move |(episodes, plant, params, metadata)| {
                let mut set = TransitionSet::new(d, n_actions as usize).unwrap();
                set.set_plant(&plant, params).unwrap();
                *set.metadata_mut() = metadata;
                let last = episodes.len().saturating_sub(1);
                for (k, (steps, ending)) in episodes.iter().enumerate() {
                    // Only the last episode may stay open.
                    let ending = match ending {
                        Ending::Open if k != last => Ending::Truncated,
                        e => *e,
                    };
                    for (j, (s, a, r, ns)) in steps.iter().enumerate() {
                        let status = match ending {
                            Ending::Goal if j + 1 == steps.len() => Status::Goal,
                            Ending::Failure if j + 1 == steps.len() => Status::Failure,
                            _ => Status::Continuing,
                        };
                        set.push(s, *a, *r, ns, status).unwrap();
                    }
                    if matches!(ending, Ending::Truncated) {
                        set.end_episode().unwrap();
                    }
                }
                set
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_sets_round_trip_bit_exactly(set in arbitrary_set()) {
        let bytes = set.to_bytes().unwrap();
        let back = TransitionSet::from_bytes(&bytes).unwrap();
        assert_identical(&set, &back);
        prop_assert_eq!(back.to_bytes().unwrap(), bytes);
    }

    #[test]
    fn random_damage_never_panics(set in arbitrary_set(), at in any::<prop::sample::Index>(), value in any::<u8>()) {
        let mut bytes = set.to_bytes().unwrap();
        let i = at.index(bytes.len());
        let original = bytes[i];
        bytes[i] = value;
        let result = TransitionSet::from_bytes(&bytes);
        prop_assert_eq!(result.is_ok(), value == original);
    }
}
