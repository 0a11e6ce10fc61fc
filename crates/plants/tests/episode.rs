//! The episode runner: termination, truncation, misuse; `rollout`.

use std::f64::consts::PI;

use fqi_plants::{Acrobot, Episode, MountainCar, Plant, PlantsError, Status, rollout};
use nalgebra::{Vector2, Vector4};

#[test]
fn truncation_is_not_termination() {
    // Pushing left from x = 0 at rest never reaches the goal or fails in 5 steps.
    let mut episode = Episode::new(MountainCar::paper(), 5).unwrap();
    episode.reset_to(Vector2::new(0.0, 0.0)).unwrap();
    for k in 1..=5 {
        let step = episode.step(0).unwrap();
        assert_eq!(step.status, Status::Continuing);
        assert_eq!(step.reward, -1.0);
        assert!(!step.terminated);
        assert_eq!(step.truncated, k == 5, "step {k}");
        assert_eq!(episode.steps(), k);
    }
    assert!(episode.is_over());
    assert_eq!(episode.step(0).unwrap_err(), PlantsError::EpisodeOver);
}

#[test]
fn the_goal_terminates_with_reward_zero() {
    let actions = [[0; 5].as_slice(), &[1; 12]].concat();
    let mut episode = Episode::new(MountainCar::paper(), 17).unwrap();
    episode.reset_to(Vector2::new(-0.3, 0.0)).unwrap();
    let mut last = None;
    for &a in &actions {
        last = Some(episode.step(a).unwrap());
    }
    let last = last.unwrap();
    assert_eq!(last.status, Status::Goal);
    assert_eq!(last.reward, 0.0);
    // Terminated on the last allowed step: terminated, not truncated.
    assert!(last.terminated && !last.truncated);
}

#[test]
fn failure_terminates_with_reward_minus_1000() {
    // Fast to the left, past x = −2.
    let mut episode = Episode::new(MountainCar::paper(), 300).unwrap();
    episode.reset_to(Vector2::new(-1.95, -4.0)).unwrap();
    let step = episode.step(0).unwrap();
    assert_eq!(step.status, Status::Failure);
    assert_eq!(step.reward, -1000.0);
    assert!(step.terminated);
}

#[test]
fn misuse_is_an_error_not_a_panic() {
    let mut episode = Episode::new(Acrobot::paper(), 500).unwrap();
    assert_eq!(episode.step(0).unwrap_err(), PlantsError::NotReset);
    episode.reset_to(Vector4::new(0.1, 0.0, 0.0, 0.0)).unwrap();
    assert_eq!(
        episode.step(3).unwrap_err(),
        PlantsError::ActionOutOfRange {
            action: 3,
            n_actions: 3
        }
    );
    assert!(matches!(
        episode.reset_to(Vector4::new(0.0, f64::NAN, 0.0, 0.0)),
        Err(PlantsError::NonFiniteState { index: 1, .. })
    ));
    assert!(matches!(
        Episode::new(Acrobot::paper(), 0),
        Err(PlantsError::Zero { field: "max_steps" })
    ));
}

#[test]
fn a_goal_start_ends_the_episode_at_once() {
    let mut episode = Episode::new(Acrobot::paper(), 500).unwrap();
    episode
        .reset_to(Vector4::new(PI * 0.9, 0.0, 0.0, 0.0))
        .unwrap();
    assert!(episode.is_over());
    assert_eq!(episode.step(1).unwrap_err(), PlantsError::EpisodeOver);
    // Seeds whose start is a goal state exist, and their episodes are over at once.
    let goal_seed = (0..100).find(|&seed| {
        let s = episode.reset(seed);
        Acrobot::paper().is_goal(&s)
    });
    assert!(goal_seed.is_some());
    episode.reset(goal_seed.unwrap());
    assert!(episode.is_over());
}

#[test]
fn rollout_steps_from_a_goal_state_and_stops_after_a_terminal_step() {
    let acrobot = Acrobot::paper();
    let start = Vector4::new(PI * 0.9, 0.0, 0.0, 0.0);
    assert!(acrobot.is_goal(&start));
    let steps = rollout(&acrobot, &start, &[1, 1, 1]).unwrap();
    // The plant is a generative model: from a goal state, the step is taken and ends in a goal.
    assert_eq!(steps.len(), 1);
    assert_eq!(steps[0].status, Status::Goal);
    assert_eq!(
        rollout(&acrobot, &start, &[1, 7]).unwrap_err(),
        PlantsError::ActionOutOfRange {
            action: 7,
            n_actions: 3
        }
    );
    assert!(
        rollout(
            &MountainCar::paper(),
            &Vector2::new(f64::INFINITY, 0.0),
            &[]
        )
        .is_err()
    );
}

#[test]
fn acrobot_wraps_angles_and_clips_or_terminates() {
    let acrobot = Acrobot::paper();
    // A fast spin: the angles come back wrapped into [−π, π).
    let s = Vector4::new(3.1, -3.1, 12.0, -12.0);
    let step = acrobot.step(&s, 1);
    assert!((-PI..PI).contains(&step.next_state[0]) && (-PI..PI).contains(&step.next_state[1]));
    // Above the bound: failure with termination, clipped with Gymnasium's choice.
    let fast = Vector4::new(0.0, 0.0, 30.0, 0.0);
    let terminated = acrobot.step(&fast, 1);
    assert_eq!(terminated.status, Status::Failure);
    assert_eq!(terminated.reward, -1000.0);
    let clipped = Acrobot::new(fqi_plants::AcrobotParams::gymnasium())
        .unwrap()
        .step(&fast, 1);
    assert_ne!(clipped.status, Status::Failure);
    assert!(clipped.next_state[2].abs() <= 4.0 * PI);
    assert_eq!(clipped.next_state[0], terminated.next_state[0]);
}
