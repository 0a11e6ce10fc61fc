//! `cargo xtask rollout`: a plant's trajectory under an open-loop action sequence, as CSV
//! (model.md §7): the arguments, then `fqi_paper::rollout`.

use clap::{Args, ValueEnum};
use fqi_paper::PaperError;
use fqi_paper::rollout::trajectory_csv;
use fqi_plants::{Acrobot, MountainCar, Plant};
use nalgebra::SVector;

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
#[allow(clippy::print_stdout)]
pub(crate) fn run(args: &RolloutArgs) -> Result<(), PaperError> {
    let csv = match args.plant {
        PlantName::MountainCar => trajectory(&MountainCar::paper(), &args.state, &args.actions)?,
        PlantName::Acrobot => trajectory(&Acrobot::paper(), &args.state, &args.actions)?,
    };
    print!("{csv}");
    Ok(())
}

/// The CSV text of the rollout, after checking the start's length against the plant.
fn trajectory<P: Plant<D>, const D: usize>(
    plant: &P,
    state: &str,
    actions: &str,
) -> Result<String, PaperError> {
    let values = parse_state(state)?;
    if values.len() != D {
        return Err(PaperError::input(format!(
            "--state for {} should have {D} values ({}), but has {}",
            plant.name(),
            plant.state_names().join(","),
            values.len()
        )));
    }
    let start = SVector::<f64, D>::from_column_slice(&values);
    let actions = parse_actions(actions, plant.n_actions())?;
    trajectory_csv(plant, &start, &actions).map_err(PaperError::input)
}

fn parse_state(text: &str) -> Result<Vec<f64>, PaperError> {
    parse_list(text, "--state value", |word| match word.parse::<f64>() {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err(format!("be finite, but is {word}")),
        Err(_) => Err(format!("be a number, but is {word:?}")),
    })
}

fn parse_actions(text: &str, n_actions: usize) -> Result<Vec<usize>, PaperError> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    parse_list(text, "--actions entry", |word| {
        match word.parse::<usize>() {
            Ok(a) if a < n_actions => Ok(a),
            _ => Err(format!(
                "be an action index in 0..{n_actions}, but is {word:?}"
            )),
        }
    })
}

/// The comma-separated entries of `text`, each trimmed and parsed by `parse`, whose error says
/// what the entry should be; the message names the entry as `<what> <k>` (1-based).
fn parse_list<T>(
    text: &str,
    what: &str,
    parse: impl Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, PaperError> {
    text.split(',')
        .enumerate()
        .map(|(k, word)| {
            parse(word.trim())
                .map_err(|should| PaperError::input(format!("{what} {} should {should}", k + 1)))
        })
        .collect()
}
