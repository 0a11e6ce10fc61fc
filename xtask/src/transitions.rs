//! `cargo xtask transitions inspect|convert`: look into and convert transition files (model.md §7),
//! through `fqi_paper::transitions`.
//!
//! The format is chosen by extension: `.fqt` is the binary format, `.csv` the text form. A file
//! that does not load gives the loader's typed error and exit status 2.

use std::path::PathBuf;

use clap::{Args, Subcommand};
use fqi_paper::PaperError;
use fqi_paper::transitions::{Form, inspect, load, save};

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

/// Runs a `transitions` task.
#[allow(clippy::print_stdout)]
pub(crate) fn run(args: TransitionsArgs) -> Result<(), PaperError> {
    match args.command {
        TransitionsCommand::Inspect { file } => {
            let (set, form) = load(&file)?;
            let text = inspect(&file, &set, form);
            print!("{text}");
            Ok(())
        }
        TransitionsCommand::Convert { input, output } => {
            // The output's extension is checked before the input is read.
            Form::of(&output)?;
            let (set, _) = load(&input)?;
            save(&set, &output)
        }
    }
}
