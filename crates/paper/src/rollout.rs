//! A plant's trajectory under an open-loop action sequence, as CSV (model.md §7): what `cargo
//! xtask rollout` prints.

use std::fmt::Write as _;

use fqi_plants::{Plant, PlantsError, rollout};
use nalgebra::SVector;

/// The CSV text of the rollout of `actions` from `start`: header `step,<state names>,action,
/// reward,status`, row 0 the start, then one row per step. Floats are written with Rust's `{}`,
/// the shortest text that parses back to the same `f64`.
///
/// # Errors
/// The plant's error for a non-finite start or an action out of range.
pub fn trajectory_csv<P: Plant<D>, const D: usize>(
    plant: &P,
    start: &SVector<f64, D>,
    actions: &[usize],
) -> Result<String, PlantsError> {
    let steps = rollout(plant, start, actions)?;
    let mut out = String::new();
    let names = plant.state_names().join(",");
    // Writing to a String cannot fail.
    let _ = writeln!(out, "step,{names},action,reward,status");
    let _ = writeln!(out, "0,{},,,start", join(start.as_slice()));
    for (k, (step, action)) in steps.iter().zip(actions).enumerate() {
        let _ = writeln!(
            out,
            "{},{},{action},{},{}",
            k + 1,
            join(step.next_state.as_slice()),
            step.reward,
            step.status.as_str()
        );
    }
    Ok(out)
}

fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}
