//! Every row of the reference vectors, step by step, and every trajectory open-loop.
//!
//! `acrobot.csv` comes from Gymnasium's `Acrobot-v1` dynamics (book, one RK4 step of 0.2 s) with
//! the paper's termination; `mountain_car.csv` from a tight-tolerance ODE solver.

use std::f64::consts::{PI, TAU};

use fqi_plants::{Acrobot, MountainCar, Plant, Status, rollout};
use nalgebra::SVector;

use crate::common::{Row, read_vectors, trajectories};

/// The largest component difference, angles (`wraps[i]`) compared on the circle.
fn distance(a: &[f64], b: &[f64], wraps: &[bool]) -> f64 {
    a.iter()
        .zip(b)
        .zip(wraps)
        .map(|((x, y), &w)| {
            let d = x - y;
            if w { (d + PI).rem_euclid(TAU) - PI } else { d }.abs()
        })
        .fold(0.0, f64::max)
}

#[track_caller]
fn check<P: Plant<D>, const D: usize>(plant: &P, file: &str, tolerance: f64, min_rows: usize) {
    let rows = read_vectors(file, D);
    let wraps: Vec<bool> = plant.state_box().iter().map(|b| b.wraps).collect();
    let trajs = trajectories(&rows);
    let mut checked = 0;
    let mut worst = 0.0f64;
    for traj in &trajs {
        for pair in traj.windows(2) {
            let (from, to): (&Row, &Row) = (&pair[0], &pair[1]);
            let state = SVector::<f64, D>::from_column_slice(&from.state);
            let action = to.action.expect("a step row has an action");
            let step = plant.step(&state, action);
            let d = distance(step.next_state.as_slice(), &to.state, &wraps);
            worst = worst.max(d);
            assert!(
                d <= tolerance,
                "{file} traj {} step {}: {:?} vs {:?} (distance {d:e})",
                to.traj,
                to.step,
                step.next_state.as_slice(),
                to.state
            );
            assert_eq!(
                Some(step.status),
                to.status,
                "{file} traj {} step {}",
                to.traj,
                to.step
            );
            assert_eq!(
                Some(step.reward),
                to.reward,
                "{file} traj {} step {}",
                to.traj,
                to.step
            );
            checked += 1;
        }
        // Open loop: the same actions from the start reach the same final status.
        let start = SVector::<f64, D>::from_column_slice(&traj[0].state);
        let actions: Vec<usize> = traj[1..].iter().map(|r| r.action.unwrap()).collect();
        let steps = rollout(plant, &start, &actions).unwrap();
        assert_eq!(
            steps.len(),
            actions.len(),
            "{file} traj {}: length",
            traj[0].traj
        );
        assert_eq!(
            steps.last().map(|s| s.status),
            traj.last().unwrap().status,
            "{file} traj {}: final status",
            traj[0].traj
        );
    }
    assert!(checked >= min_rows, "{file}: {checked} rows checked");
}

#[test]
fn acrobot_rows_within_1e_9() {
    check(&Acrobot::paper(), "acrobot.csv", 1e-9, 790);
}

#[test]
fn mountain_car_rows_within_1e_6() {
    check(&MountainCar::paper(), "mountain_car.csv", 1e-6, 810);
}

#[test]
fn vector_files_hold_every_status() {
    for (file, dim) in [("acrobot.csv", 4), ("mountain_car.csv", 2)] {
        let rows = read_vectors(file, dim);
        for status in [Status::Continuing, Status::Goal] {
            assert!(
                rows.iter().any(|r| r.status == Some(status)),
                "{file}: {status:?}"
            );
        }
    }
    let rows = read_vectors("mountain_car.csv", 2);
    assert!(rows.iter().any(|r| r.status == Some(Status::Failure)));
}
