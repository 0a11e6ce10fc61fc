//! A harness for profiling one Extra-Trees fitted Q iteration on Ernst et al.'s car data under
//! `valgrind --tool=callgrind` or `perf record`, without the ten iterations that make its targets
//! (they are computed once and cached in a file).
//!
//! `cargo run --release -p fqi-trees --example iteration_profile -- CACHE [MODE] [TREES]`:
//! - CACHE: a file holding the targets of iteration 10 on set 0 (seed 2005), written on the
//!   first run (little-endian f64) and read on later ones;
//! - MODE `iter` (the default): one iteration with every next state looked up
//!   (`NextValues::Predict`), then one taking linked next states from the leaves
//!   (`NextValues::Linked`), each timed on the thread's CPU clock; MODE `fit`: fit action −4's
//!   ensemble and predict it at every next state, timed apart;
//! - TREES: the number of trees for MODE `fit` (default 50; M = 50 for `iter`).
//!
//! Everything runs on a rayon pool of one thread, the calling one.

#![allow(clippy::print_stdout)]

#[path = "../benches/support/ernst_car.rs"]
mod ernst_car;

use ernst_car::{ByAction, NextValues, ernst_car_transitions, fqi_iteration, targets_after};
use fqi_trees::{Forest, ForestParams};

/// The calling thread's CPU time in seconds, or wall time where schedstat is missing.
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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let cache = args
        .next()
        .ok_or("usage: iteration_profile CACHE [iter|fit] [TREES]")?;
    let mode = args.next().unwrap_or_else(|| "iter".to_owned());
    let n_trees: u32 = args.next().map_or(Ok(50), |s| s.parse())?;
    let _pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build()?;
    let t = ernst_car_transitions(1000, 2005);
    let by = ByAction::new(&t);
    let params = ForestParams::extra_trees(2).check()?;
    let targets: Vec<f64> = match std::fs::read(&cache) {
        Ok(bytes) if bytes.len() == 8 * t.len() => bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect(),
        _ => {
            let y = targets_after(&params, &t, &by, 10, 1)?;
            let bytes: Vec<u8> = y.iter().flat_map(|v| v.to_le_bytes()).collect();
            std::fs::write(&cache, bytes)?;
            y
        }
    };
    match mode.as_str() {
        "fit" => {
            let p = ForestParams {
                n_trees,
                ..ForestParams::extra_trees(2)
            }
            .check()?;
            let y: Vec<f64> = by.rows[0].iter().map(|&l| targets[l]).collect();
            let start = cpu_seconds();
            let forest = Forest::fit(&p, &by.inputs[0], 2, &y, 5)?;
            let fit = cpu_seconds() - start;
            let start = cpu_seconds();
            let q = forest.predict(&t.next_states)?;
            let predict = cpu_seconds() - start;
            let nodes: usize = forest.n_nodes().iter().sum();
            println!(
                "{n_trees} trees on {} samples ({} nodes per tree): fit {fit:.3} s, predict at {} next states {predict:.3} s of thread CPU time (mean {:.9})",
                y.len(),
                nodes / forest.n_trees(),
                t.len(),
                q.iter().sum::<f64>() / q.len() as f64
            );
        }
        "iter" => {
            for next_values in [NextValues::Predict, NextValues::Linked] {
                let start = cpu_seconds();
                let y = fqi_iteration(&params, &t, &by, &targets, 100, next_values)?;
                println!(
                    "one iteration on {} transitions, {next_values:?}: {:.3} s of thread CPU time (mean target {:.9})",
                    t.len(),
                    cpu_seconds() - start,
                    y.iter().sum::<f64>() / y.len() as f64
                );
            }
        }
        other => return Err(format!("MODE should be iter or fit, but is {other}").into()),
    }
    Ok(())
}
