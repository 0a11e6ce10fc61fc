//! The score of an optimal policy on Ernst et al.'s car on the hill (model.md §1.7): the mean,
//! over their 17 × 17 grid of states p = −1 + 0.125 i, s = −3 + 0.375 j, of the best discounted
//! return (γ = 0.95) over every action sequence, found by [`fewest_steps`] up to 40 steps.
//!
//! Run with `cargo run --release -p fqi-plants --example ernst_optimum` (about 100 s of CPU
//! time, spread over the machine's cores). With `-- euler`, first the distance per control step
//! between this plant and Ernst et al.'s own integration (100 Euler steps of 0.001 s) over a
//! 41 × 41 grid of the box, then the score on theirs (docs/decisions.md).

// An example is a program: printing is its job.
#![allow(clippy::print_stdout)]

use fqi_plants::{
    BoxDimension, MountainCar, MountainCarParams, Plant, PlantsError, Reach, Step, fewest_steps,
};
use nalgebra::{SVector, Vector2};

/// Ernst et al.'s integration of the same car: 100 Euler steps of 0.001 s a control step.
struct Euler(MountainCar);

impl Plant<2> for Euler {
    fn name(&self) -> &'static str {
        "mountain-car-euler"
    }
    fn state_names(&self) -> [&'static str; 2] {
        self.0.state_names()
    }
    fn action_values(&self) -> &[f64] {
        self.0.action_values()
    }
    fn step(&self, state: &SVector<f64, 2>, action: usize) -> Step<2> {
        let force = self.0.action_values()[action];
        let mut y = *state;
        for _ in 0..100 {
            y += 0.001 * self.0.derivative(&y, force);
        }
        let status = self.0.status(&y);
        Step {
            next_state: y,
            reward: self.0.params().rewards.of(status),
            status,
        }
    }
    fn sample_start<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> SVector<f64, 2> {
        self.0.sample_start(rng)
    }
    fn is_goal(&self, state: &SVector<f64, 2>) -> bool {
        self.0.is_goal(state)
    }
    fn state_box(&self) -> [BoxDimension; 2] {
        self.0.state_box()
    }
}

/// The best return from every grid state, searched on as many threads as the machine has.
fn optimum<P: Plant<2>>(plant: &P, grid: &[Vector2<f64>]) -> Result<Vec<Reach>, PlantsError> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|scope| {
        // Interleaved, so that every thread gets hard and easy states.
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    (t..grid.len())
                        .step_by(threads)
                        .map(|k| fewest_steps(plant, &grid[k], 40).map(|r| (k, r)))
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        let mut reach = vec![Reach::Open; grid.len()];
        for w in workers {
            for (k, r) in w.join().expect("a search thread panicked")? {
                reach[k] = r;
            }
        }
        Ok(reach)
    })
}

fn report(reach: &[Reach], car: &MountainCar) {
    let rewards = car.params().rewards;
    let (mut score, mut goals, mut failures, mut open, mut longest) = (0.0, 0, 0, 0, 0);
    for &r in reach {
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
        "optimal score J* = {:.4} over {} states: {goals} reach the goal (the farthest in \
         {longest} steps), {failures} cannot avoid a failure, {open} undecided within 40 steps",
        score / reach.len() as f64,
        reach.len()
    );
}

fn main() -> Result<(), PlantsError> {
    let car = MountainCar::new(MountainCarParams::ernst())?;
    let grid = |n: usize, dp: f64, ds: f64| -> Vec<Vector2<f64>> {
        (0..n)
            .flat_map(|i| {
                (0..n).map(move |j| Vector2::new(-1.0 + dp * i as f64, -3.0 + ds * j as f64))
            })
            .collect()
    };
    let scored = grid(17, 0.125, 0.375);
    let ours = optimum(&car, &scored)?;
    report(&ours, &car);
    if std::env::args().nth(1).as_deref() == Some("euler") {
        let euler = Euler(car);
        let mut distance: Vec<f64> = grid(41, 0.05, 0.15)
            .iter()
            .flat_map(|s| (0..2).map(move |a| (s, a)))
            .map(|(s, a)| (car.step(s, a).next_state - euler.step(s, a).next_state).amax())
            .collect();
        distance.sort_by(f64::total_cmp);
        let at = |q: f64| distance[((distance.len() - 1) as f64 * q) as usize];
        println!(
            "Euler at 0.001 s against this plant, per control step: median {:.1e}, 99th \
             percentile {:.1e}, largest {:.1e}",
            at(0.5),
            at(0.99),
            at(1.0)
        );
        let theirs = optimum(&euler, &scored)?;
        let same = ours.iter().zip(&theirs).filter(|(a, b)| a == b).count();
        print!("with Euler: ");
        report(&theirs, &car);
        println!(
            "the same answer as this plant's at {same} of {} states",
            scored.len()
        );
    }
    Ok(())
}
