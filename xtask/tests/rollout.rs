//! `cargo xtask rollout`: good runs checked against the reference vectors, and bad input.

use crate::xtask;

/// Bad input: exit status 2 (not a panic's 101), nothing on stdout, and a message naming the
/// problem.
#[track_caller]
fn check_rejected(args: &[&str], expected_in_message: &str) {
    let out = xtask(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}");
    assert!(stderr.contains(expected_in_message), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
}

#[test]
fn bad_input_is_rejected_with_a_message() {
    let mc = ["rollout", "--plant", "mountain-car"];
    let with = |extra: &[&'static str]| [mc.as_slice(), extra].concat();
    check_rejected(
        &with(&["--state", "0.1", "--actions", "0"]),
        "should have 2 values (x,xdot), but has 1",
    );
    check_rejected(
        &with(&["--state", "0.1,0,0", "--actions", "0"]),
        "but has 3",
    );
    check_rejected(
        &with(&["--state", "0.1,abc", "--actions", "0"]),
        "--state value 2 should be a number, but is \"abc\"",
    );
    check_rejected(
        &with(&["--state", "0.1,", "--actions", "0"]),
        "--state value 2 should be a number",
    );
    check_rejected(
        &with(&["--state", "NaN,0", "--actions", "0"]),
        "--state value 1 should be finite, but is NaN",
    );
    check_rejected(
        &with(&["--state", "0,inf", "--actions", "0"]),
        "--state value 2 should be finite",
    );
    check_rejected(
        &with(&["--state", "0,0", "--actions", "0,2"]),
        "--actions entry 2 should be an action index in 0..2, but is \"2\"",
    );
    check_rejected(
        &with(&["--state", "0,0", "--actions", "0,-1"]),
        "--actions entry 2 should be an action index in 0..2",
    );
    check_rejected(
        &with(&["--state", "0,0", "--actions", "x"]),
        "--actions entry 1",
    );
    check_rejected(
        &[
            "rollout",
            "--plant",
            "acrobot",
            "--state",
            "0,0",
            "--actions",
            "1",
        ],
        "should have 4 values (theta1,theta2,theta1dot,theta2dot), but has 2",
    );
    check_rejected(
        &[
            "rollout",
            "--plant",
            "acrobot",
            "--state",
            "0,0,0,0",
            "--actions",
            "3",
        ],
        "in 0..3, but is \"3\"",
    );
    check_rejected(
        &[
            "rollout",
            "--plant",
            "cart-pole",
            "--state",
            "0,0",
            "--actions",
            "1",
        ],
        "cart-pole",
    );
    check_rejected(
        &["rollout", "--plant", "acrobot", "--actions", "1"],
        "--state",
    );
}

/// The reference rows of one trajectory: `traj,step,<state>,action,reward,status`.
fn reference(file: &str, traj: &str) -> Vec<Vec<String>> {
    let path = format!(
        "{}/../crates/plants/tests/data/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).expect("the vector file is readable");
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect::<Vec<_>>())
        .filter(|f| f[0] == traj)
        .collect()
}

#[track_caller]
fn check_against_vectors(plant: &str, file: &str, traj: &str, dim: usize, tolerance: f64) {
    let rows = reference(file, traj);
    assert!(rows.len() > 5);
    let state = rows[0][2..2 + dim].join(",");
    let actions: Vec<&str> = rows[1..].iter().map(|r| r[dim + 2].as_str()).collect();
    let out = xtask(&[
        "rollout",
        "--plant",
        plant,
        "--state",
        &state,
        "--actions",
        &actions.join(","),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let expected_header: Vec<&str> =
        include_str!("../../crates/plants/tests/data/mountain_car.csv")
            .lines()
            .next()
            .unwrap()
            .split(',')
            .collect();
    if plant == "mountain-car" {
        assert_eq!(header, expected_header[1..].join(","));
    }
    let got: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(got.len(), rows.len(), "one row per step");
    for (g, r) in got.iter().zip(&rows) {
        assert_eq!(g[0], r[1], "step");
        for k in 0..dim {
            let (a, b): (f64, f64) = (g[1 + k].parse().unwrap(), r[2 + k].parse().unwrap());
            assert!((a - b).abs() <= tolerance, "step {}: {a} vs {b}", r[1]);
        }
        assert_eq!(g[dim + 1], r[dim + 2], "action");
        if r[dim + 3].is_empty() {
            assert!(g[dim + 2].is_empty());
        } else {
            let (a, b): (f64, f64) = (g[dim + 2].parse().unwrap(), r[dim + 3].parse().unwrap());
            assert_eq!(a, b, "reward at step {}", r[1]);
        }
        assert_eq!(g[dim + 3], r[dim + 4], "status");
    }
    // Row 0 is the start exactly as given: the printed floats parse back to the same f64.
    for k in 0..dim {
        let (a, b): (f64, f64) = (
            got[0][1 + k].parse().unwrap(),
            rows[0][2 + k].parse().unwrap(),
        );
        assert_eq!(a.to_bits(), b.to_bits());
    }
}

#[test]
fn rollout_matches_the_reference_vectors() {
    // Trajectory 2 of the car ends in the goal; trajectory 12 of the acrobot runs its 60 actions out.
    check_against_vectors("mountain-car", "mountain_car.csv", "2", 2, 1e-5);
    check_against_vectors("acrobot", "acrobot.csv", "12", 4, 1e-8);
}

#[test]
fn rollout_stops_after_the_goal() {
    let out = xtask(&[
        "rollout",
        "--plant",
        "mountain-car",
        "--state",
        "-0.3,0",
        "--actions",
        "0,0,0,0,0,1,1,1,1,1,1,1,1,1,1,1,1,1,1",
    ]);
    assert!(out.status.success());
    let csv = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "step,x,xdot,action,reward,status");
    assert_eq!(lines[1], "0,-0.3,0,,,start");
    assert_eq!(lines.len(), 1 + 18, "header, start and 17 steps");
    assert!(
        lines[18].starts_with("17,") && lines[18].ends_with(",1,0,goal"),
        "{}",
        lines[18]
    );
    assert!(lines[17].ends_with(",1,-1,continuing"));
}
