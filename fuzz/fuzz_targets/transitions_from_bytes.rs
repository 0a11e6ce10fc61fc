//! Fuzzes the `.fqt` loader, `TransitionSet::from_bytes` (model.md §9 R1).
//!
//! Oracles, for every input:
//! - no panic (a panic aborts the run and is a crash);
//! - the largest single allocation is at most `3 · len + 4096` bytes (the loader allocates no more
//!   than the file's size allows; the largest column a valid file can need is its episodes,
//!   24 bytes in memory for 9 in the file);
//! - on `Ok`, the set re-encodes to exactly the input bytes (the format is canonical), and those
//!   bytes load to an equal set, floats bit for bit.
//!
//! A random mutation almost never carries a valid CRC-32 or framing lengths, so each input is also
//! tried with its checksum rewritten, and with its payload length and checksum rewritten: that
//! lets the fuzzer reach the header and payload decoders and the set's validation behind them.

#![no_main]

use fqi_fuzz::{assert_identical, largest_allocation};
use fqi_transitions::TransitionSet;
use libfuzzer_sys::fuzz_target;

/// Magic (8), version (4), header length (8), payload length (8); CRC-32 (4) at the end.
const PREAMBLE: usize = 28;
const CHECKSUM: usize = 4;

fn check(bytes: &[u8]) {
    let (result, largest) = largest_allocation(|| TransitionSet::from_bytes(bytes));
    let bound = 3 * bytes.len() + 4096;
    assert!(
        largest <= bound,
        "loading {} bytes allocated {largest} bytes at once (bound {bound})",
        bytes.len()
    );
    if let Ok(set) = result {
        let again = set.to_bytes().expect("a loaded set encodes");
        assert!(
            again == bytes,
            "re-encoding a loaded file changes its bytes"
        );
        let back = TransitionSet::from_bytes(&again).expect("re-encoded bytes load");
        assert_identical(&set, &back);
    }
}

fn with_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let body = bytes.len() - CHECKSUM;
    let crc = crc32fast::hash(&bytes[..body]);
    bytes[body..].copy_from_slice(&crc.to_le_bytes());
    bytes
}

fuzz_target!(|data: &[u8]| {
    check(data);
    if data.len() < PREAMBLE + CHECKSUM {
        return;
    }
    let crc_fixed = with_checksum(data.to_vec());
    if crc_fixed != data {
        check(&crc_fixed);
    }
    let header_len = u64::from_le_bytes(data[12..20].try_into().expect("8 bytes"));
    let room = (data.len() - PREAMBLE - CHECKSUM) as u64;
    if header_len <= room {
        let mut framed = data.to_vec();
        framed[20..28].copy_from_slice(&(room - header_len).to_le_bytes());
        let framed = with_checksum(framed);
        if framed != crc_fixed {
            check(&framed);
        }
    }
});
