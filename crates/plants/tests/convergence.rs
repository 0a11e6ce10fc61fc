//! RK4's fourth order on both plants, and the acrobot's energy with zero torque.

use fqi_plants::{Acrobot, AcrobotParams, MountainCar, MountainCarParams, Plant};
use nalgebra::{SVector, Vector2, Vector4};

fn car(n_substeps: usize) -> MountainCar {
    MountainCar::new(MountainCarParams {
        n_substeps,
        ..MountainCarParams::paper()
    })
    .unwrap()
}

fn acrobot(n_substeps: usize) -> Acrobot {
    Acrobot::new(AcrobotParams {
        n_substeps,
        ..AcrobotParams::paper()
    })
    .unwrap()
}

/// Errors of one control step against a 4096-sub-step solution, for 1, 2, 4, … sub-steps, and
/// checks that doubling the sub-steps divides the error by about 2^4 = 16.
#[track_caller]
fn check<const D: usize>(step: impl Fn(usize) -> SVector<f64, D>, ns: &[usize]) -> Vec<f64> {
    let fine = step(4096);
    let errors: Vec<f64> = ns.iter().map(|&n| (step(n) - fine).amax()).collect();
    for (w, pair) in errors.windows(2).zip(ns.windows(2)) {
        assert_eq!(pair[1], 2 * pair[0]);
        let ratio = w[0] / w[1];
        assert!(
            (11.0..22.0).contains(&ratio),
            "errors {errors:?}: ratio {ratio} at {pair:?}"
        );
    }
    errors
}

#[test]
fn mountain_car_left_branch_is_fourth_order() {
    // x stays below 0 over the step: one smooth field.
    let s = Vector2::new(-0.8, 0.5);
    check(|n| car(n).step(&s, 1).next_state, &[1, 2, 4, 8]);
    assert!(car(4096).step(&s, 1).next_state[0] < 0.0);
}

#[test]
fn mountain_car_right_branch_is_fourth_order() {
    let s = Vector2::new(0.5, -0.3);
    check(|n| car(n).step(&s, 0).next_state, &[1, 2, 4, 8]);
    assert!(car(4096).step(&s, 0).next_state[0] > 0.0);
}

#[test]
fn mountain_car_across_the_kink_is_fourth_order_with_the_split() {
    let s = Vector2::new(-0.05, 1.0);
    check(|n| car(n).step(&s, 1).next_state, &[2, 4, 8, 16]);
    assert!(car(4096).step(&s, 1).next_state[0] > 0.0);
}

#[test]
fn acrobot_is_fourth_order() {
    // Angles stay away from ±π over the step, so wrapping plays no part.
    let s = Vector4::new(1.0, 0.5, 1.0, -2.0);
    check(|n| acrobot(n).step(&s, 2).next_state, &[2, 4, 8, 16]);
}

/// The largest |E(t) − E(0)| over 100 control steps (20 s) with zero torque, where
/// E = ½ (d₁ θ̇₁² + 2 d₂ θ̇₁ θ̇₂ + (m₂ l_c2² + I₂) θ̇₂²) − (m₁ l_c1 + m₂ l₁) g cos θ₁ − m₂ l_c2 g cos(θ₁ + θ₂)
/// with d₁ = m₁ l_c1² + m₂ (l₁² + l_c2² + 2 l₁ l_c2 cos θ₂) + I₁ + I₂ and
/// d₂ = m₂ (l_c2² + l₁ l_c2 cos θ₂) + I₂, written out here independently of `Acrobot::energy`.
fn energy_drift(n_substeps: usize) -> f64 {
    let plant = acrobot(n_substeps);
    let energy = |s: &Vector4<f64>| {
        let (t1, t2, w1, w2) = (s[0], s[1], s[2], s[3]);
        let (m1, m2, l1, lc1, lc2, i1, i2, g) = (1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 9.8);
        let d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * t2.cos()) + i1 + i2;
        let d2 = m2 * (lc2 * lc2 + l1 * lc2 * t2.cos()) + i2;
        let d3 = m2 * lc2 * lc2 + i2;
        0.5 * (d1 * w1 * w1 + 2.0 * d2 * w1 * w2 + d3 * w2 * w2)
            - (m1 * lc1 + m2 * l1) * g * t1.cos()
            - m2 * lc2 * g * (t1 + t2).cos()
    };
    let mut s = Vector4::new(1.5, -0.5, 0.0, 0.0);
    let e0 = energy(&s);
    assert!((plant.energy(&s) - e0).abs() < 1e-12);
    let mut drift = 0.0f64;
    for _ in 0..100 {
        let step = plant.step(&s, 1);
        assert!(
            !step.status.is_terminal(),
            "the swing stays within the bounds"
        );
        s = step.next_state;
        drift = drift.max((energy(&s) - e0).abs());
    }
    drift
}

#[test]
fn acrobot_energy_drift_falls_with_more_substeps() {
    let drifts: Vec<f64> = [1, 2, 4, 8].iter().map(|&n| energy_drift(n)).collect();
    for w in drifts.windows(2) {
        assert!(w[1] < w[0] / 8.0, "drifts {drifts:?}");
    }
    assert!(drifts[3] < 1e-4, "drifts {drifts:?}");
}
