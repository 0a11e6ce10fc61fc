//! An approximator of your own in fitted Q iteration: a table over the mountain car's state box,
//! one value per (cell, action), each fitted to the mean of its targets, on the mc-50 schedule.
//! Run with `cargo run --release -p fqi --example tabular`.

#![allow(clippy::print_stdout)] // An example program reports on standard output.

use fqi::{ActionValues, Approximator, ExperimentConfig, FqiError, Transitions};
use fqi_plants::{BoxDimension, MountainCar, MountainCarParams, Plant};

/// One value per (cell, action) of a grid over the state box, states beyond it in border cells.
#[derive(Debug, Clone)]
pub struct Table {
    /// The state box.
    pub state_box: Vec<BoxDimension>,
    /// Cells per dimension.
    pub cells: usize,
    /// The values, cell by cell (the last dimension's index fastest), actions side by side.
    pub values: Vec<f64>,
}

impl Table {
    /// The entry of (state, action).
    pub fn index(&self, state: &[f64], action: usize) -> usize {
        let cell = state.iter().zip(&self.state_box).fold(0, |cell, (&x, b)| {
            let k = ((x - b.lo) / (b.hi - b.lo) * self.cells as f64)
                .floor()
                .max(0.0) as usize;
            cell * self.cells + k.min(self.cells - 1)
        });
        cell * self.n_actions() + action
    }
}

impl ActionValues for Table {
    fn n_actions(&self) -> usize {
        self.values.len() / self.cells.pow(self.state_box.len() as u32)
    }

    fn value(&self, state: &[f64], action: usize) -> f64 {
        self.values[self.index(state, action)]
    }
}

impl Approximator for Table {
    type Encoding = ();
    fn new_encoding(&self) {}

    fn fit(&mut self, data: &Transitions, targets: &[f64]) -> Result<bool, FqiError> {
        let mut sums = vec![(0.0, 0.0); self.values.len()];
        for (l, y) in targets.iter().enumerate() {
            let (sum, count) = &mut sums[self.index(data.state(l), data.action(l))];
            (*sum, *count) = (*sum + y, *count + 1.0);
        }
        for (v, (sum, n)) in self.values.iter_mut().zip(sums) {
            *v = if n > 0.0 { sum / n } else { *v };
        }
        Ok(self.values.iter().all(|v| v.is_finite()))
    }

    fn reset(&mut self) {
        self.values.fill(0.0);
    }
}

fn main() -> Result<(), FqiError> {
    let experiment = ExperimentConfig::mc_50().check()?;
    let plant = MountainCar::new(MountainCarParams::paper())?;
    let table = Table {
        state_box: plant.state_box().to_vec(),
        cells: 20,
        values: vec![0.0; 20 * 20 * plant.n_actions()],
    };
    let config = &experiment.run_configs()[0];
    let outcome = fqi::fitted_q_iteration_on(&plant, table, config, 0, "tabular")?;
    for e in outcome.result.evaluations.iter().step_by(10) {
        println!("N = {:3}: success rate {:.3}", e.n, e.success_rate);
    }
    Ok(())
}
