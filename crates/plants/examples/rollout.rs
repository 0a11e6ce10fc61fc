//! Roll the car on the hill out open-loop, then run acrobot episodes with a simple policy.
//!
//! Run with `cargo run -p fqi-plants --example rollout`.

// An example is a program: printing is its job.
#![allow(clippy::print_stdout)]

use fqi_plants::{Acrobot, Episode, MountainCar, Plant, PlantsError, Status, rollout};
use nalgebra::{Vector2, Vector4};

fn main() -> Result<(), PlantsError> {
    // model.md §1.3's check value: from x = −0.3 at rest, 5 pushes left then 12 right reach the goal.
    let car = MountainCar::paper();
    let actions = [[0; 5].as_slice(), &[1; 12]].concat();
    let steps = rollout(&car, &Vector2::new(-0.3, 0.0), &actions)?;
    let names = car.state_names();
    for (k, step) in steps.iter().enumerate() {
        let s = step.next_state;
        println!(
            "step {:2}: {} = {:+.4}, {} = {:+.4}, reward {}, {}",
            k + 1,
            names[0],
            s[0],
            names[1],
            s[1],
            step.reward,
            step.status.as_str()
        );
    }

    // Acrobot episodes, Gymnasium style: torque in the direction of the second joint's motion
    // pumps energy into the swing.
    let mut episode = Episode::new(Acrobot::paper(), 1000)?;
    for seed in 0..5 {
        let start: Vector4<f64> = episode.reset(seed);
        if episode.is_over() {
            println!(
                "seed {seed}: start θ1 = {:+.3} is already a goal state",
                start[0]
            );
            continue;
        }
        let outcome = loop {
            let theta2dot = episode.state().map_or(0.0, |s| s[3]);
            let action = if theta2dot >= 0.0 { 2 } else { 0 };
            let step = episode.step(action)?;
            if step.terminated || step.truncated {
                break (step.status, step.truncated);
            }
        };
        let what = match outcome {
            (Status::Goal, _) => "reached the goal",
            (Status::Failure, _) => "failed",
            (_, true) => "was truncated",
            _ => unreachable!("the loop ends only on termination or truncation"),
        };
        println!("seed {seed}: {what} after {} steps", episode.steps());
    }
    Ok(())
}
