//! Theorem 1 (model.md §6, T1) on a fixed mountain-car transition set.

use fqi::LearnerKind;

use crate::common::small_mc;

const ITERATIONS: usize = 2500;

#[test]
fn one_fixed_point_from_any_touched_start() {
    // A fixed set: 20 random episodes of mc-50's plant (2,412 transitions), collected by a run
    // with 1 iteration.
    let e = small_mc(20, 1, 1, 0, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let out = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let r = fqi::theorem1_check(&out, ITERATIONS, 1000.0, 7).unwrap();
    // Measured: 962 of the 2,420 features touched, 120 untouched ones read by next-state
    // inputs; distance 563 after iteration 1, 3.6 after 100, 6e-13 after 3,000 (a rate of
    // about 0.99 per iteration); with other values on the untouched features the limits stay
    // 530 apart.
    assert_eq!(r.n_features, 2420);
    assert!(r.n_touched > 500 && r.n_touched < 2420, "{}", r.n_touched);
    assert!(r.n_untouched_read > 10, "{}", r.n_untouched_read);
    assert_eq!(r.n_untouched_features, 2420 - r.n_touched);
    assert_eq!((r.experiment.as_str(), r.run), ("mc-small", 0));
    let last = r.max_difference_same_untouched;
    assert_eq!(last, *r.distance.last().unwrap());
    assert!(
        last < 1e-6,
        "the two starts should meet, but are {last:e} apart"
    );
    assert!(r.distance[0] > 1.0, "the starts should differ at first");
    // Geometric: over every window of 250 iterations the distance falls by a factor of 5 or
    // more (measured: about 12) until it reaches rounding level.
    for k in (0..ITERATIONS - 250).step_by(250) {
        if r.distance[k] > 1e-9 {
            assert!(
                r.distance[k + 250] < r.distance[k] / 5.0,
                "distance {:e} at {k}, {:e} at {}",
                r.distance[k],
                r.distance[k + 250],
                k + 250
            );
        }
        for br in [&r.residuals_from_zero, &r.residuals_from_random] {
            if br[k] > 1e-18 {
                assert!(
                    br[k + 250] < br[k] / 25.0,
                    "residual {:e} at {k}, {:e} at {}",
                    br[k],
                    br[k + 250],
                    k + 250
                );
            }
        }
    }
    assert!(*r.residuals_from_zero.last().unwrap() < 1e-12);
    // Untouched features keep their initial values and reach the limit through next states.
    assert!(
        r.max_difference_other_untouched > 1.0,
        "{}",
        r.max_difference_other_untouched
    );
}

#[test]
fn the_report_is_json_for_cargo_xtask_report() {
    let e = small_mc(3, 1, 1, 0, 1, &[LearnerKind::ACmac])
        .check()
        .unwrap();
    let out = fqi::fitted_q_iteration(&e.run_configs()[0], 0, e.id()).unwrap();
    let r = fqi::theorem1_check(&out, 5, 1000.0, 1).unwrap();
    let json = serde_json::to_value(&r).unwrap();
    for key in [
        "experiment",
        "run",
        "residuals_from_zero",
        "residuals_from_random",
        "max_difference_same_untouched",
        "max_difference_other_untouched",
        "n_untouched_features",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(json["residuals_from_zero"].as_array().unwrap().len(), 5);
}
