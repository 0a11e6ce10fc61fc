//! The score of an optimal policy on Ernst et al.'s car on the hill (model.md §1.7): the mean,
//! over their 17 × 17 grid of states p = −1 + 0.125 i, s = −3 + 0.375 j, of the best discounted
//! return (γ = 0.95) over every action sequence, found by [`fewest_steps`] up to 40 steps.
//!
//! Run with `cargo run --release -p fqi-plants --example ernst_optimum` (about 100 s of CPU
//! time, spread over the machine's cores).

// An example is a program: printing is its job.
#![allow(clippy::print_stdout)]

use fqi_plants::{MountainCar, MountainCarParams, PlantsError, Reach, fewest_steps};
use nalgebra::Vector2;

fn main() -> Result<(), PlantsError> {
    let car = MountainCar::new(MountainCarParams::ernst())?;
    let rewards = car.params().rewards;
    let grid: Vec<Vector2<f64>> = (0..17)
        .flat_map(|i| {
            (0..17).map(move |j| Vector2::new(-1.0 + 0.125 * i as f64, -3.0 + 0.375 * j as f64))
        })
        .collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Interleaved, so that every thread gets hard and easy states.
    let reach: Vec<(usize, Reach)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                let (car, grid) = (&car, &grid);
                scope.spawn(move || {
                    (t..grid.len())
                        .step_by(threads)
                        .map(|k| fewest_steps(car, &grid[k], 40).map(|r| (k, r)))
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        let mut all = Vec::new();
        for w in workers {
            all.extend(w.join().expect("a search thread panicked")?);
        }
        Ok::<_, PlantsError>(all)
    })?;
    let (mut score, mut goals, mut failures, mut open, mut longest) = (0.0, 0, 0, 0, 0);
    for &(_, r) in &reach {
        score += r.discounted_return(0.95, rewards.goal, rewards.failure);
        match r {
            Reach::Goal(t) => {
                goals += 1;
                longest = longest.max(t);
            }
            Reach::Failure(_) => failures += 1,
            Reach::Open => open += 1,
        }
    }
    println!(
        "optimal score J* = {:.4} over {} states: {goals} reach the goal (the farthest in {longest} steps), {failures} cannot avoid a failure, {open} undecided within 40 steps",
        score / grid.len() as f64,
        grid.len()
    );
    Ok(())
}
