//! Fuzzes the Q-function file loader, `fqi_cmac::decode_q_function` (the `.fqq` format of
//! `fqi-cmac`, model.md §4 and §9 R1).
//!
//! Oracles, for every input:
//! - no panic;
//! - the largest single allocation is at most `16 · len + 1 MiB` bytes (the loader allocates for
//!   data actually present: weights are 8 bytes each in the file, and the layout's per-grid
//!   tables are bounded by the weights and dimensions that the file holds);
//! - on `Ok`, the layout and Q-function re-encode to exactly the input bytes (the format is
//!   canonical; comparing bytes also compares NaN weights, which `==` cannot).
//!
//! As for `.fqt` files, each input is also tried with its CRC-32 rewritten, and with its payload
//! length and CRC-32 rewritten, so that the fuzzer reaches the payload decoder.

#![no_main]

use fqi_cmac::{decode_q_function, encode_q_function};
use fqi_fuzz::largest_allocation;
use libfuzzer_sys::fuzz_target;

/// Magic (8), version (4), payload length (8), number of weights (8), CRC-32 (4).
const HEADER: usize = 32;

fn check(bytes: &[u8]) {
    let (result, largest) = largest_allocation(|| decode_q_function(bytes));
    let bound = 16 * bytes.len() + (1 << 20);
    assert!(
        largest <= bound,
        "loading {} bytes allocated {largest} bytes at once (bound {bound})",
        bytes.len()
    );
    if let Ok((layout, q)) = result {
        let again = encode_q_function(&layout, &q).expect("a loaded q-function encodes");
        assert!(
            again == bytes,
            "re-encoding a loaded file changes its bytes"
        );
    }
}

/// The CRC-32 of bytes 8..28 followed by the payload, stored at 28..32.
fn with_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let mut h = crc32fast::Hasher::new();
    h.update(&bytes[8..28]);
    h.update(&bytes[HEADER..]);
    let crc = h.finalize();
    bytes[28..32].copy_from_slice(&crc.to_le_bytes());
    bytes
}

fuzz_target!(|data: &[u8]| {
    check(data);
    if data.len() < HEADER {
        return;
    }
    let crc_fixed = with_checksum(data.to_vec());
    if crc_fixed != data {
        check(&crc_fixed);
    }
    let mut framed = data.to_vec();
    framed[12..20].copy_from_slice(&((data.len() - HEADER) as u64).to_le_bytes());
    let framed = with_checksum(framed);
    if framed != crc_fixed {
        check(&framed);
    }
});
