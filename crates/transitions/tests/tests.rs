//! Integration tests of `fqi-transitions`, one module per topic.

fqi_testing::record_allocations!();

use std::collections::BTreeMap;

use fqi_testing::largest_allocation;
use fqi_transitions::{Error, Status, TransitionSet};

mod binary;
mod csv;
mod files;
mod set;

/// A small set with every feature: plant and parameters, metadata, goal, failure, truncated and
/// open episodes, a negative zero and a subnormal.
fn small_set() -> TransitionSet {
    let mut set = TransitionSet::new(2, 3).unwrap();
    let params = BTreeMap::from([("dt".to_owned(), 0.05), ("mass".to_owned(), 1.0)]);
    set.set_plant("mountain-car", params).unwrap();
    set.metadata_mut()
        .insert("seed".to_owned(), "42".to_owned());
    set.metadata_mut().insert(
        "note".to_owned(),
        "tab\there, newline\nthere, \\ too".to_owned(),
    );
    set.push(&[-0.5, 0.0], 2, -1.0, &[-0.49, -0.0], Status::Continuing)
        .unwrap();
    set.push(&[-0.49, -0.0], 2, 0.0, &[0.5, 0.02], Status::Goal)
        .unwrap();
    set.push(&[0.1, 5e-324], 0, -1000.0, &[-1.3, 1e300], Status::Failure)
        .unwrap();
    set.push(&[0.3, 0.1], 1, -1.0, &[0.31, 0.1], Status::Continuing)
        .unwrap();
    set.end_episode().unwrap();
    set.push(&[0.7, -0.2], 1, -1.0, &[0.69, -0.21], Status::Continuing)
        .unwrap();
    set
}

/// Every stored number as bits, for bit-exact comparisons (`==` on f64 equates 0.0 and -0.0).
fn bits(set: &TransitionSet) -> Vec<u64> {
    let mut out: Vec<u64> = set.states().iter().map(|v| v.to_bits()).collect();
    out.extend(set.rewards().iter().map(|v| v.to_bits()));
    out.extend(set.next_states().iter().map(|v| v.to_bits()));
    out.extend(set.plant_params().values().map(|v| v.to_bits()));
    out.extend(set.actions().iter().map(|&a| u64::from(a)));
    out
}

/// Asserts that two sets are equal, floats compared bit for bit.
#[track_caller]
fn assert_identical(a: &TransitionSet, b: &TransitionSet) {
    assert_eq!(a, b);
    assert_eq!(bits(a), bits(b));
}

/// The error of a result that should have failed.
#[track_caller]
fn error_of<T: std::fmt::Debug>(r: Result<T, Error>) -> Error {
    match r {
        Ok(v) => panic!("expected an error, got {v:?}"),
        Err(e) => e,
    }
}
