//! Parameter and input validation: typed errors naming the field and its range.

use fqi_trees::{Forest, ForestParams, TreesError};

#[track_caller]
fn check_invalid(params: ForestParams, message: &str) {
    let e = params.check().unwrap_err();
    assert!(matches!(e, TreesError::InvalidParameter { .. }));
    assert_eq!(e.to_string(), message);
}

#[track_caller]
fn check_fit_error(inputs: &[f64], dim: usize, targets: &[f64], k: u32, message: &str) {
    let mut p = ForestParams::extra_trees(2);
    p.k = k;
    let e = Forest::fit(&p.check().unwrap(), inputs, dim, targets, 0).unwrap_err();
    assert_eq!(e.to_string(), message);
}

#[test]
fn out_of_range_parameters_are_named() {
    let base = ForestParams::extra_trees(2);
    check_invalid(
        ForestParams { n_trees: 0, ..base },
        "n_trees should be at least 1, but is 0",
    );
    check_invalid(
        ForestParams { k: 0, ..base },
        "k should be at least 1, but is 0",
    );
    check_invalid(
        ForestParams { n_min: 1, ..base },
        "n_min should be at least 2, but is 1",
    );
    assert!(base.check().is_ok() && ForestParams::totally_randomized().check().is_ok());
}

#[test]
fn bad_training_data_is_named() {
    check_fit_error(
        &[0.0; 4],
        2,
        &[1.0, 2.0],
        3,
        "k should be in [1, 2] (the input dimension), but is 3",
    );
    check_fit_error(&[], 0, &[], 1, "dim should be at least 1, but is 0");
    check_fit_error(
        &[],
        2,
        &[],
        2,
        "the training set should hold at least one sample, but is empty",
    );
    check_fit_error(
        &[0.0; 5],
        2,
        &[1.0, 2.0],
        2,
        "number of input values should be 4, but is 5",
    );
    check_fit_error(
        &[0.0, 1.0, f64::INFINITY, 0.0],
        2,
        &[1.0, 2.0],
        2,
        "inputs should be finite, but the value at index 2 is inf",
    );
    check_fit_error(
        &[0.0; 4],
        2,
        &[1.0, f64::NAN],
        2,
        "targets should be finite, but the value at index 1 is NaN",
    );
}

#[test]
fn prediction_shapes_are_checked() {
    let p = ForestParams::extra_trees(2).check().unwrap();
    let f = Forest::fit(&p, &[0.0, 0.0, 1.0, 1.0], 2, &[0.0, 1.0], 0).unwrap();
    assert_eq!(
        f.predict(&[0.0; 3]).unwrap_err().to_string(),
        "number of input values should be 2, but is 3"
    );
    assert!(f.predict_one(&[0.5]).is_err());
    let mut out = [0.0; 2];
    assert!(f.predict_into(&[0.0; 2], &mut out).is_err());
    // A NaN query is not an error: it goes right at every test, to the sample (1, 1).
    assert_eq!(f.predict(&[f64::NAN, f64::NAN]).unwrap(), vec![1.0]);
}

#[test]
fn parameters_round_trip_through_serde_names() {
    let p = ForestParams::totally_randomized();
    assert_eq!(p.method.name(), "totally-randomized");
    assert_eq!(
        ForestParams::extra_trees(2).method.to_string(),
        "extra-trees"
    );
}
