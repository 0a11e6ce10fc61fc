//! `fitted_q_iteration_cancellable`: a run that is not cancelled is the plain run bit for bit; a
//! cancelled one stops at the first check that says so.

use std::cell::Cell;

use fqi::{FqiError, LearnerKind};

use crate::common::{json_without_time, small_mc};

#[test]
fn uncancelled_run_equals_the_plain_run_and_cancelling_stops_it() {
    let e = small_mc(6, 20, 10, 20, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let config = &e.run_configs()[0];
    let plain = fqi::fitted_q_iteration(config, 0, e.id()).unwrap();
    let asked = Cell::new(0u32);
    let never = || {
        asked.set(asked.get() + 1);
        false
    };
    let checked = fqi::fitted_q_iteration_cancellable(config, 0, e.id(), &never).unwrap();
    assert_eq!(
        json_without_time(&checked.result),
        json_without_time(&plain.result)
    );
    // One check per exploration episode, per iteration and per evaluation.
    assert_eq!(asked.get(), 6 + 20 + 2);
    let after = Cell::new(0u32);
    let at_ten = || {
        after.set(after.get() + 1);
        after.get() >= 10
    };
    let err = fqi::fitted_q_iteration_cancellable(config, 0, e.id(), &at_ten).unwrap_err();
    assert!(matches!(err, FqiError::Cancelled), "{err}");
    assert_eq!(after.get(), 10);
}
