//! Fuzzes the CSV import, `TransitionSet::read_csv` (model.md §2, §9 R1).
//!
//! Oracles, for every input:
//! - no panic;
//! - the largest single allocation is at most `16 · len + 65536` bytes (a parsed row costs about
//!   a hundred bytes in memory for at least 17 characters of text, doubled by vector growth);
//! - on `Ok`: export (the CSV and its sidecar) and re-import give an equal set, floats bit for bit; the export is a fixed
//!   point (exporting the re-imported set gives the same text); and the binary form round-trips
//!   too (CSV can express nothing that the `.fqt` format cannot store).

#![no_main]

use fqi_fuzz::{assert_identical, largest_allocation};
use fqi_transitions::TransitionSet;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (result, largest) = largest_allocation(|| TransitionSet::read_csv(data));
    let bound = 16 * data.len() + 65536;
    assert!(
        largest <= bound,
        "reading {} bytes of csv allocated {largest} bytes at once (bound {bound})",
        data.len()
    );
    let Ok(set) = result else {
        return;
    };
    let text = set.to_csv_string().expect("a read set exports");
    let meta = set.csv_meta_string();
    let back = TransitionSet::parse_csv_with_meta(&text, &meta).expect("exported csv re-imports");
    assert_identical(&set, &back);
    let again = back.to_csv_string().expect("a re-imported set exports");
    let again_meta = back.csv_meta_string();
    assert!(
        again == text && again_meta == meta,
        "export is not a fixed point:\n{meta}{text}\n---\n{again_meta}{again}"
    );
    let bytes = set.to_bytes().expect("a read set encodes");
    let loaded = TransitionSet::from_bytes(&bytes).expect("its encoding loads");
    assert_identical(&set, &loaded);
});
