//! Parameter validation: one case per kind of error, each naming its field.

use fqi_plants::{
    Acrobot, AcrobotParams, MAX_SUBSTEPS, MountainCar, MountainCarParams, PlantsError,
};

#[track_caller]
fn check_car(edit: impl FnOnce(&mut MountainCarParams), expected: PlantsError, message: &str) {
    let mut params = MountainCarParams::paper();
    edit(&mut params);
    let error = MountainCar::new(params).unwrap_err();
    assert_eq!(error, expected);
    assert_eq!(error.to_string(), message);
    assert_eq!(params.check().unwrap_err(), expected);
}

#[track_caller]
fn check_acrobot(edit: impl FnOnce(&mut AcrobotParams), expected: PlantsError, message: &str) {
    let mut params = AcrobotParams::paper();
    edit(&mut params);
    let error = Acrobot::new(params).unwrap_err();
    assert_eq!(error, expected);
    assert_eq!(error.to_string(), message);
}

#[test]
fn the_largest_substep_count_is_accepted() {
    let car = MountainCarParams {
        n_substeps: MAX_SUBSTEPS,
        gravity: 0.0,
        ..MountainCarParams::paper()
    };
    car.check().unwrap();
    let acrobot = AcrobotParams {
        n_substeps: MAX_SUBSTEPS,
        gravity: 0.0,
        ..AcrobotParams::paper()
    };
    acrobot.check().unwrap();
}

#[test]
fn presets_are_valid() {
    MountainCarParams::paper().check().unwrap();
    AcrobotParams::paper().check().unwrap();
    AcrobotParams::gymnasium().check().unwrap();
    assert_eq!(
        MountainCar::new(MountainCarParams::paper()).unwrap(),
        MountainCar::paper()
    );
    assert_eq!(
        Acrobot::new(AcrobotParams::paper()).unwrap(),
        Acrobot::paper()
    );
}

#[test]
fn mountain_car_errors_name_the_field() {
    use PlantsError::*;
    check_car(
        |p| p.dt = 0.0,
        NonPositive {
            field: "dt",
            value: 0.0,
        },
        "dt should be positive, but is 0",
    );
    check_car(
        |p| p.dt = -0.1,
        NonPositive {
            field: "dt",
            value: -0.1,
        },
        "dt should be positive, but is -0.1",
    );
    check_car(
        |p| p.n_substeps = 0,
        Zero {
            field: "n_substeps",
        },
        "n_substeps should be at least 1, but is 0",
    );
    check_car(
        |p| p.n_substeps = 10_001,
        OutOfRange {
            field: "n_substeps",
            range: "[1, 10000]".to_owned(),
            value: 10_001.0,
        },
        "n_substeps should be in [1, 10000], but is 10001",
    );
    check_car(
        |p| p.gravity = -9.81,
        OutOfRange {
            field: "gravity",
            range: "[0, inf)".to_owned(),
            value: -9.81,
        },
        "gravity should be in [0, inf), but is -9.81",
    );
    check_car(
        |p| p.mass = -1.0,
        NonPositive {
            field: "mass",
            value: -1.0,
        },
        "mass should be positive, but is -1",
    );
    check_car(
        |p| p.gravity = f64::INFINITY,
        NonFinite {
            field: "gravity",
            value: f64::INFINITY,
        },
        "gravity should be finite, but is inf",
    );
    check_car(
        |p| p.forces[1] = f64::NEG_INFINITY,
        NonFinite {
            field: "forces[1]",
            value: f64::NEG_INFINITY,
        },
        "forces[1] should be finite, but is -inf",
    );
    check_car(
        |p| p.velocity_limit = 0.0,
        NonPositive {
            field: "velocity_limit",
            value: 0.0,
        },
        "velocity_limit should be positive, but is 0",
    );
    check_car(
        |p| p.goal_x = 3.0,
        OutOfRange {
            field: "goal_x",
            range: "(-2, 2]".into(),
            value: 3.0,
        },
        "goal_x should be in (-2, 2], but is 3",
    );
    check_car(
        |p| p.start_x = [0.5, -0.5],
        OutOfRange {
            field: "start_x[1]",
            range: "[0.5, 2]".into(),
            value: -0.5,
        },
        "start_x[1] should be in [0.5, 2], but is -0.5",
    );
}

#[test]
fn nan_is_rejected_and_named() {
    let mut params = MountainCarParams::paper();
    params.x_limit = f64::NAN;
    let message = params.check().unwrap_err().to_string();
    assert_eq!(message, "x_limit should be finite, but is NaN");
    let mut params = AcrobotParams::paper();
    params.lc2 = f64::NAN;
    let message = params.check().unwrap_err().to_string();
    assert_eq!(message, "lc2 should be finite, but is NaN");
}

#[test]
fn acrobot_errors_name_the_field() {
    use PlantsError::*;
    check_acrobot(
        |p| p.n_substeps = 10_001,
        OutOfRange {
            field: "n_substeps",
            range: "[1, 10000]".to_owned(),
            value: 10_001.0,
        },
        "n_substeps should be in [1, 10000], but is 10001",
    );
    check_acrobot(
        |p| p.gravity = -9.8,
        OutOfRange {
            field: "gravity",
            range: "[0, inf)".to_owned(),
            value: -9.8,
        },
        "gravity should be in [0, inf), but is -9.8",
    );
    check_acrobot(
        |p| p.m2 = 0.0,
        NonPositive {
            field: "m2",
            value: 0.0,
        },
        "m2 should be positive, but is 0",
    );
    check_acrobot(
        |p| p.i1 = -2.0,
        NonPositive {
            field: "i1",
            value: -2.0,
        },
        "i1 should be positive, but is -2",
    );
    check_acrobot(
        |p| p.dt = -0.2,
        NonPositive {
            field: "dt",
            value: -0.2,
        },
        "dt should be positive, but is -0.2",
    );
    check_acrobot(
        |p| p.n_substeps = 0,
        Zero {
            field: "n_substeps",
        },
        "n_substeps should be at least 1, but is 0",
    );
    check_acrobot(
        |p| p.torques[0] = f64::INFINITY,
        NonFinite {
            field: "torques[0]",
            value: f64::INFINITY,
        },
        "torques[0] should be finite, but is inf",
    );
    check_acrobot(
        |p| p.max_theta2dot = -1.0,
        NonPositive {
            field: "max_theta2dot",
            value: -1.0,
        },
        "max_theta2dot should be positive, but is -1",
    );
}

#[test]
fn plants_are_send_and_sync() {
    const fn assert_send_sync<T: Send + Sync>() {}
    const _: () = assert_send_sync::<MountainCar>();
    const _: () = assert_send_sync::<Acrobot>();
    const _: () = assert_send_sync::<fqi_plants::Episode<Acrobot, 4>>();
}
