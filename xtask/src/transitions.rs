//! `cargo xtask transitions inspect|convert`: look into and convert transition files (model.md §7).
//!
//! The format is chosen by extension: `.fqt` is the binary format, `.csv` the text form. A file
//! that does not load gives the loader's typed error and exit status 2.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use fqi_transitions::{FORMAT_VERSION, TransitionSet};

use crate::Failure;

/// Inspect and convert transition files.
#[derive(Debug, Args)]
pub(crate) struct TransitionsArgs {
    #[command(subcommand)]
    command: TransitionsCommand,
}

#[derive(Debug, Subcommand)]
enum TransitionsCommand {
    /// Print a transition file's plant, dimensions, counts by status and reward range.
    Inspect {
        /// The file (`.fqt` or `.csv`).
        file: PathBuf,
    },
    /// Convert a transition file between the binary (`.fqt`) and CSV (`.csv`) forms.
    Convert {
        /// The file to read (`.fqt` or `.csv`).
        input: PathBuf,
        /// The file to write (`.fqt` or `.csv`), atomically.
        output: PathBuf,
    },
}

/// The two file forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Form {
    Binary,
    Csv,
}

fn form_of(path: &Path) -> Result<Form, Failure> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("fqt") => Ok(Form::Binary),
        Some("csv") => Ok(Form::Csv),
        _ => Err(Failure::input(format!(
            "{}: the extension should be .fqt (binary) or .csv (text)",
            path.display()
        ))),
    }
}

fn load(path: &Path) -> Result<(TransitionSet, Form), Failure> {
    let form = form_of(path)?;
    let set = match form {
        Form::Binary => TransitionSet::load(path),
        Form::Csv => TransitionSet::load_csv(path),
    };
    set.map(|s| (s, form))
        .map_err(|e| Failure::input(format!("{}: {e}", path.display())))
}

/// Runs a `transitions` task.
pub(crate) fn run(args: TransitionsArgs) -> Result<(), Failure> {
    match args.command {
        TransitionsCommand::Inspect { file } => {
            let (set, form) = load(&file)?;
            let text = inspect(&file, &set, form);
            #[allow(clippy::print_stdout)]
            {
                print!("{text}");
            }
            Ok(())
        }
        TransitionsCommand::Convert { input, output } => {
            let out_form = form_of(&output)?;
            let (set, _) = load(&input)?;
            let saved = match out_form {
                Form::Binary => set.save(&output),
                Form::Csv => set.save_csv(&output),
            };
            saved.map_err(|e| Failure {
                code: 1,
                message: format!("{}: {e}", output.display()),
            })
        }
    }
}

fn inspect(path: &Path, set: &TransitionSet, form: Form) -> String {
    let s = set.summary();
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(out, "file: {}", path.display());
    let _ = match form {
        Form::Binary => writeln!(out, "format: fqt version {FORMAT_VERSION}"),
        Form::Csv => writeln!(out, "format: csv"),
    };
    let plant = if set.plant().is_empty() {
        "(unknown)"
    } else {
        set.plant()
    };
    let _ = writeln!(out, "plant: {plant}");
    for (name, value) in set.plant_params() {
        let _ = writeln!(out, "  {name} = {value}");
    }
    let _ = writeln!(out, "state dimension: {}", set.state_dim());
    let _ = writeln!(out, "actions: {}", set.n_actions());
    let [continuing, goal, failure] = s.transitions_by_status;
    let _ = writeln!(
        out,
        "transitions: {} (continuing {continuing}, goal {goal}, failure {failure})",
        set.len()
    );
    let _ = writeln!(
        out,
        "episodes: {} (goal {}, failure {}, truncated {}, open {})",
        set.episodes().len(),
        s.episodes_goal,
        s.episodes_failure,
        s.episodes_truncated,
        s.episodes_open
    );
    let _ = match s.reward_range {
        Some((lo, hi)) => writeln!(out, "reward range: [{lo}, {hi}]"),
        None => writeln!(out, "reward range: (no transitions)"),
    };
    if !set.metadata().is_empty() {
        let _ = writeln!(out, "metadata:");
        for (key, value) in set.metadata() {
            let _ = writeln!(out, "  {key} = {}", value.escape_debug());
        }
    }
    out
}
