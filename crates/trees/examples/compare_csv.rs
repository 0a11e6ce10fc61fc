//! Writes the data of the scikit-learn comparison and this crate's predictions as CSV, for
//! `crates/trees/scripts/compare_sklearn.py` (which runs it; see there).
//!
//! `cargo run --release -p fqi-trees --example compare_csv -- DIR` writes into DIR:
//! - `train_<case>.csv` and `test_<case>.csv` (columns `x0,x1,y`) for each case;
//! - `ours_<case>.csv` (column `prediction`), the test predictions of Extra-Trees (M = 50,
//!   K = 2, n_min = 2) fitted on the training set with seed 1;
//! - `ours_bagging_<case>.csv`, the same for tree bagging (M = 50, n_min = 2);
//! - `car_train.csv` (`p,s,action,reward,next_p,next_s,terminal`): the 1,000 car episodes,
//!   for the timing of one fitted Q iteration.
//!
//! Cases: `friedman` (y = 10 sin(π x₀ x₁) + 20 (x₁ − 0.5)² + noise, 2,000 training points, 5,000
//! test points, uniform in [0, 1]²) and `car` (the car's states of action −4 with the targets of
//! fitted Q iteration's iteration 10, held-out: every fifth transition).

#![allow(clippy::print_stdout)]

#[path = "../benches/support/ernst_car.rs"]
mod ernst_car;

use std::fmt::Write as _;
use std::path::Path;

use ernst_car::{ByAction, ernst_car_transitions, targets_after};
use fqi_trees::{Forest, ForestParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn write_xy(path: &Path, x: &[f64], y: &[f64]) -> std::io::Result<()> {
    let mut s = String::from("x0,x1,y\n");
    for (x, y) in x.chunks(2).zip(y) {
        writeln!(s, "{},{},{}", x[0], x[1], y).expect("a string");
    }
    std::fs::write(path, s)
}

fn write_predictions(path: &Path, y: &[f64]) -> std::io::Result<()> {
    let mut s = String::from("prediction\n");
    for y in y {
        writeln!(s, "{y}").expect("a string");
    }
    std::fs::write(path, s)
}

fn friedman(n: usize, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..2 * n).map(|_| rng.random()).collect();
    let y = x
        .chunks(2)
        .map(|x| {
            let noise: f64 = rng.random_range(-0.5..0.5);
            10.0 * (std::f64::consts::PI * x[0] * x[1]).sin() + 20.0 * (x[1] - 0.5).powi(2) + noise
        })
        .collect();
    (x, y)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).ok_or("usage: compare_csv DIR")?;
    let dir = Path::new(&dir);
    std::fs::create_dir_all(dir)?;
    let params = ForestParams::extra_trees(2).check()?;
    let bagging = ForestParams::tree_bagging().check()?;

    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let (x_train, y_train) = friedman(2000, &mut rng);
    let (x_test, y_test) = friedman(5000, &mut rng);
    let mut cases = vec![("friedman", x_train, y_train, x_test, y_test)];

    let t = ernst_car_transitions(1000, 2005);
    let by = ByAction::new(&t);
    let targets = targets_after(&params, &t, &by, 10, 1)?;
    let (mut xa, mut ya, mut xb, mut yb) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, &l) in by.rows[0].iter().enumerate() {
        let (x, y) = if i % 5 == 4 {
            (&mut xb, &mut yb)
        } else {
            (&mut xa, &mut ya)
        };
        x.extend_from_slice(&t.states[2 * l..2 * l + 2]);
        y.push(targets[l]);
    }
    cases.push(("car", xa, ya, xb, yb));

    for (name, x_train, y_train, x_test, y_test) in &cases {
        write_xy(&dir.join(format!("train_{name}.csv")), x_train, y_train)?;
        write_xy(&dir.join(format!("test_{name}.csv")), x_test, y_test)?;
        let forest = Forest::fit(&params, x_train, 2, y_train, 1)?;
        write_predictions(
            &dir.join(format!("ours_{name}.csv")),
            &forest.predict(x_test)?,
        )?;
        let bagged = Forest::fit(&bagging, x_train, 2, y_train, 1)?;
        write_predictions(
            &dir.join(format!("ours_bagging_{name}.csv")),
            &bagged.predict(x_test)?,
        )?;
    }

    let mut s = String::from("p,s,action,reward,next_p,next_s,terminal\n");
    for l in 0..t.len() {
        writeln!(
            s,
            "{},{},{},{},{},{},{}",
            t.states[2 * l],
            t.states[2 * l + 1],
            t.actions[l],
            t.rewards[l],
            t.next_states[2 * l],
            t.next_states[2 * l + 1],
            u8::from(t.terminal[l])
        )?;
    }
    std::fs::write(dir.join("car_train.csv"), s)?;
    // The targets the car case was cut from, so that the timing fits the same problem.
    write_predictions(&dir.join("car_targets.csv"), &targets)?;
    println!(
        "wrote {} cases and the car's transitions to {}",
        cases.len(),
        dir.display()
    );
    Ok(())
}
