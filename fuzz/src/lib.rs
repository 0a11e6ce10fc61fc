//! Shared oracles of the fuzz targets: an allocation recorder and bit-exact comparisons.
//!
//! The recorder (`fqi-testing`, shared with the workspace's tests) is installed here as the
//! global allocator of every target that links this crate. It keeps the largest single allocation request since the
//! last [`largest_allocation`] call, so that a target can assert that a loader "allocates no more
//! than the file's size allows" (model.md §9 R1), not only that it does not crash.

use fqi_transitions::TransitionSet;

fqi_testing::record_allocations!();

/// The largest allocation request of a call, from the recording allocator installed here.
pub use fqi_testing::largest_allocation;

/// Every stored number of a set as bits (`==` on `f64` equates `0.0` and `-0.0`).
pub fn bits(set: &TransitionSet) -> Vec<u64> {
    let mut out: Vec<u64> = set.states().iter().map(|v| v.to_bits()).collect();
    out.extend(set.rewards().iter().map(|v| v.to_bits()));
    out.extend(set.next_states().iter().map(|v| v.to_bits()));
    out.extend(set.plant_params().values().map(|v| v.to_bits()));
    out
}

/// Asserts that two sets are equal, floats bit for bit.
#[track_caller]
pub fn assert_identical(a: &TransitionSet, b: &TransitionSet) {
    assert_eq!(a, b, "the sets differ");
    assert!(bits(a) == bits(b), "the sets differ in the bits of a float");
}
