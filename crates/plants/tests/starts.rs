//! Start samplers: bounds, the acrobot's goal starts, determinism.

use std::f64::consts::PI;

use fqi_plants::{Acrobot, AcrobotParams, Episode, MountainCar, MountainCarParams, Plant};
use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn draws<P: Plant<D>, const D: usize>(plant: &P, seed: u64, n: usize) -> Vec<SVector<f64, D>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| plant.sample_start(&mut rng)).collect()
}

#[test]
fn mountain_car_starts_are_within_bounds() {
    let starts = draws(&MountainCar::paper(), 1, 10_000);
    assert!(
        starts
            .iter()
            .all(|s| (-0.5..=0.5).contains(&s[0]) && s[1] == 0.0)
    );
    // Uniform: both halves and both tails are hit.
    assert!(starts.iter().any(|s| s[0] < -0.49) && starts.iter().any(|s| s[0] > 0.49));
    let mean = starts.iter().map(|s| s[0]).sum::<f64>() / starts.len() as f64;
    assert!(mean.abs() < 0.01, "mean {mean}");
    let narrow = MountainCar::new(MountainCarParams {
        start_x: [0.1, 0.2],
        ..MountainCarParams::paper()
    })
    .unwrap();
    assert!(
        draws(&narrow, 2, 1000)
            .iter()
            .all(|s| (0.1..=0.2).contains(&s[0]))
    );
}

#[test]
fn acrobot_starts_are_within_bounds_and_a_third_are_goals() {
    let acrobot = Acrobot::paper();
    let starts = draws(&acrobot, 3, 30_000);
    assert!(
        starts
            .iter()
            .all(|s| (-PI..=PI).contains(&s[0]) && s[1] == 0.0 && s[2] == 0.0 && s[3] == 0.0)
    );
    let goals = starts.iter().filter(|s| acrobot.is_goal(s)).count();
    // P(|θ₁| > 2π/3) = 1/3; 30,000 draws put the share within ±0.015 with overwhelming odds.
    let share = goals as f64 / starts.len() as f64;
    assert!(
        (1.0 / 3.0 - 0.015..1.0 / 3.0 + 0.015).contains(&share),
        "share of goal starts {share}"
    );
    // The goal test agrees with |θ₁| > 2π/3 on these starts.
    for s in &starts {
        if (s[0].abs() - 2.0 * PI / 3.0).abs() > 1e-9 {
            assert_eq!(
                acrobot.is_goal(s),
                s[0].abs() > 2.0 * PI / 3.0,
                "θ₁ = {}",
                s[0]
            );
        }
    }
}

#[test]
fn acrobot_redraws_goal_starts_when_asked() {
    let acrobot = Acrobot::new(AcrobotParams {
        redraw_goal_starts: true,
        ..AcrobotParams::paper()
    })
    .unwrap();
    let starts = draws(&acrobot, 3, 30_000);
    assert!(starts.iter().all(|s| !acrobot.is_goal(s)));
    assert!(starts.iter().all(|s| s[0].abs() <= 2.0 * PI / 3.0 + 1e-12));
    // Still spread over the whole non-goal interval.
    assert!(starts.iter().any(|s| s[0] < -2.0) && starts.iter().any(|s| s[0] > 2.0));
}

#[test]
fn identical_seeds_give_identical_draws() {
    let bits = |v: Vec<SVector<f64, 4>>| {
        v.iter()
            .flat_map(|s| s.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    let a = Acrobot::paper();
    assert_eq!(bits(draws(&a, 9, 100)), bits(draws(&a, 9, 100)));
    assert_ne!(bits(draws(&a, 9, 100)), bits(draws(&a, 10, 100)));
    let car = MountainCar::paper();
    let x = |v: Vec<SVector<f64, 2>>| v.iter().map(|s| s[0].to_bits()).collect::<Vec<_>>();
    assert_eq!(x(draws(&car, 4, 100)), x(draws(&car, 4, 100)));
    // The episode runner's reset(seed) is the first draw of the seed's stream.
    let mut episode = Episode::new(car, 300).unwrap();
    assert_eq!(episode.reset(4), draws(&car, 4, 1)[0]);
    assert_eq!(episode.reset(4), episode.reset(4));
}
