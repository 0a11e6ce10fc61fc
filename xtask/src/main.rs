//! Project tasks for fqi-cmac, run as `cargo xtask <task>`.
//!
//! The experiment logic lives in the library crates (the paper's experiments and report in
//! `fqi-paper`); each task here parses its arguments and calls them. With no arguments, the tasks
//! are listed.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};
use fqi_paper::PaperError;

mod bench;
mod preset;
mod report;
mod reproduce;
mod rollout;
mod transitions;

/// Project tasks for fqi-cmac.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// The tasks.
#[derive(Debug, Subcommand)]
enum Command {
    /// Prints an experiment of the paper (model.md §6) as TOML, the format that `run` reads.
    Preset(preset::PresetArgs),
    /// Steps a plant open-loop from a state and prints the trajectory as CSV.
    Rollout(rollout::RolloutArgs),
    /// Inspect and convert transition files (`.fqt` binary, `.csv` text).
    Transitions(transitions::TransitionsArgs),
    /// Run the paper's experiments (default: all five, at paper scale) and write the report.
    Reproduce(reproduce::ReproduceArgs),
    /// Run your own experiment from a TOML file, through the same machinery as `reproduce`.
    Run(reproduce::RunArgs),
    /// Rebuild summaries, figures and REPORT.md from the results present (merging shards).
    Report(report::ReportArgs),
    /// Measures the performance figures of model.md §8 (a table, or one JSON object with --json).
    Bench(bench::BenchArgs),
}

#[allow(clippy::print_stdout, clippy::print_stderr)]
fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), PaperError> = match cli.command {
        None => {
            let help = Cli::command().render_help();
            println!("{help}");
            Ok(())
        }
        Some(Command::Preset(args)) => preset::run(&args),
        Some(Command::Rollout(args)) => rollout::run(&args),
        Some(Command::Transitions(args)) => transitions::run(args),
        Some(Command::Reproduce(args)) => reproduce::reproduce(&args),
        Some(Command::Run(args)) => reproduce::run(&args),
        Some(Command::Report(args)) => report::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            // 2 for bad input or a damaged file, 1 for anything else.
            ExitCode::from(if matches!(e, PaperError::Input(_)) {
                2
            } else {
                1
            })
        }
    }
}
