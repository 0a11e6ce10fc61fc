//! `cargo xtask rollout`: a plant's trajectory under an open-loop action sequence, as CSV
//! (model.md §7).

use std::fmt::Write as _;

use clap::{Args, ValueEnum};
use fqi_plants::{Acrobot, MountainCar, Plant, rollout};
use nalgebra::SVector;

use crate::Failure;

/// The plants `rollout` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PlantName {
    /// The car on the hill (state x,xdot; actions 0 = −4, 1 = +4).
    MountainCar,
    /// The acrobot (state theta1,theta2,theta1dot,theta2dot; actions 0 = −1, 1 = 0, 2 = +1).
    Acrobot,
}

/// Arguments of `cargo xtask rollout`.
#[derive(Debug, Args)]
pub(crate) struct RolloutArgs {
    /// The plant.
    #[arg(long, value_enum)]
    plant: PlantName,
    /// The start state, comma-separated (`x,xdot` or `theta1,theta2,theta1dot,theta2dot`).
    #[arg(long, allow_hyphen_values = true)]
    state: String,
    /// The action indices, comma-separated (may be empty).
    #[arg(long, default_value = "")]
    actions: String,
}

/// Runs the task: prints the trajectory as CSV to standard output.
pub(crate) fn run(args: &RolloutArgs) -> Result<(), Failure> {
    let csv = match args.plant {
        PlantName::MountainCar => trajectory(&MountainCar::paper(), &args.state, &args.actions)?,
        PlantName::Acrobot => trajectory(&Acrobot::paper(), &args.state, &args.actions)?,
    };
    #[allow(clippy::print_stdout)]
    {
        print!("{csv}");
    }
    Ok(())
}

/// The CSV text of the rollout: header `step,<state names>,action,reward,status`, row 0 the start.
fn trajectory<P: Plant<D>, const D: usize>(
    plant: &P,
    state: &str,
    actions: &str,
) -> Result<String, Failure> {
    let values = parse_state(state)?;
    if values.len() != D {
        return Err(Failure::input(format!(
            "--state for {} should have {D} values ({}), but has {}",
            plant.name(),
            plant.state_names().join(","),
            values.len()
        )));
    }
    let start = SVector::<f64, D>::from_column_slice(&values);
    let actions = parse_actions(actions, plant.n_actions())?;
    let steps = rollout(plant, &start, &actions).map_err(Failure::input)?;

    let mut out = String::new();
    let names = plant.state_names().join(",");
    // Writing to a String cannot fail.
    let _ = writeln!(out, "step,{names},action,reward,status");
    let _ = writeln!(out, "0,{},,,start", join(start.as_slice()));
    for (k, (step, action)) in steps.iter().zip(&actions).enumerate() {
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

/// Floats with Rust's `{}`, which prints the shortest text that parses back to the same f64.
fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

fn parse_state(text: &str) -> Result<Vec<f64>, Failure> {
    text.split(',')
        .enumerate()
        .map(|(k, word)| {
            let word = word.trim();
            let value: f64 = word.parse().map_err(|_| {
                Failure::input(format!(
                    "--state value {} should be a number, but is {word:?}",
                    k + 1
                ))
            })?;
            if value.is_finite() {
                Ok(value)
            } else {
                Err(Failure::input(format!(
                    "--state value {} should be finite, but is {word}",
                    k + 1
                )))
            }
        })
        .collect()
}

fn parse_actions(text: &str, n_actions: usize) -> Result<Vec<usize>, Failure> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    text.split(',')
        .enumerate()
        .map(|(k, word)| {
            let word = word.trim();
            match word.parse::<usize>() {
                Ok(a) if a < n_actions => Ok(a),
                _ => Err(Failure::input(format!(
                    "--actions entry {} should be an action index in 0..{n_actions}, but is {word:?}",
                    k + 1
                ))),
            }
        })
        .collect()
}
