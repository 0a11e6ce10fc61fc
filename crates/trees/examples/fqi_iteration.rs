//! One Extra-Trees fitted Q iteration on Ernst et al.'s car-on-the-hill data, timed on one
//! thread; and the data protocol's transition counts.
//!
//! `cargo run --release -p fqi-trees --example fqi_iteration -- [SETS]` prints the mean number
//! of transitions (and of r = +1 transitions) over SETS sets of 1,000 episodes (default 10),
//! then times iterations on the first set.

#![allow(clippy::print_stdout)]

#[path = "../benches/support/ernst_car.rs"]
mod ernst_car;

use ernst_car::{ByAction, NextValues, ernst_car_transitions, fqi_iteration, targets_after};
use fqi_trees::{ForestParams, TreesError};

fn main() -> Result<(), TreesError> {
    let sets: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("SETS should be a count"))
        .unwrap_or(10);
    let mut n = Vec::new();
    let mut goals = Vec::new();
    for set in 0..sets {
        let t = ernst_car_transitions(1000, 2005 + set);
        n.push(t.len() as f64);
        goals.push(t.n_goal() as f64);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sd = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0)).sqrt()
    };
    println!(
        "{sets} sets of 1000 episodes: transitions mean {:.1} (sd {:.1}, min {}, max {}), r = +1 mean {:.2} (sd {:.2})",
        mean(&n),
        sd(&n),
        n.iter().cloned().fold(f64::INFINITY, f64::min),
        n.iter().cloned().fold(0.0, f64::max),
        mean(&goals),
        sd(&goals)
    );

    let _pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build()
        .expect("a one-thread pool");
    let t = ernst_car_transitions(1000, 2005);
    let by = ByAction::new(&t);
    let params = ForestParams::extra_trees(2).check()?;
    let start = cpu_seconds();
    let targets = targets_after(&params, &t, &by, 10, 1)?;
    println!(
        "10 iterations on {} transitions: {:.3} s of thread CPU time",
        t.len(),
        cpu_seconds() - start
    );
    for next_values in [NextValues::Predict, NextValues::Linked] {
        let start = cpu_seconds();
        let y = fqi_iteration(&params, &t, &by, &targets, 100, next_values)?;
        println!(
            "iteration 11, {next_values:?}: {:.3} s of thread CPU time (mean target {:.6})",
            cpu_seconds() - start,
            y.iter().sum::<f64>() / y.len() as f64
        );
    }
    Ok(())
}

/// The calling thread's CPU time in seconds (`/proc/thread-self/schedstat`), or wall time since
/// the first call where that file is missing.
fn cpu_seconds() -> f64 {
    static ORIGIN: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map(|ns| ns / 1e9)
        .unwrap_or_else(|| {
            ORIGIN
                .get_or_init(std::time::Instant::now)
                .elapsed()
                .as_secs_f64()
        })
}
