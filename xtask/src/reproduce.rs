//! `cargo xtask reproduce` and `cargo xtask run`: the arguments, then `fqi_paper::reproduce`
//! (model.md §7). The default output is `target/reproduce` (`reproduce-quick` with `--quick`, `run`
//! for `run`) under the workspace root, found from xtask's manifest directory at build time, or
//! under the current directory when that no longer holds a `Cargo.toml`.

use std::path::{Path, PathBuf};

use clap::Args;
use fqi_paper::PaperError;
use fqi_paper::experiments::{self, experiment_names, learner_filter};
use fqi_paper::report::QUICK_NOTICE;
use fqi_paper::reproduce::{Options, Shard};

/// The default output of `reproduce --quick`, under the workspace's `target/`: a smoke run never
/// shares a directory with a paper-scale reproduction unless `--out` says so.
pub(crate) const QUICK_OUT: &str = "reproduce-quick";

/// Run the paper's experiments and write the report.
#[derive(Debug, Args)]
pub(crate) struct ReproduceArgs {
    /// Experiments to run (default: the paper's five): mc-50, mc-150, acrobot, acrobot-large,
    /// acrobot-reset; and Ernst et al.'s car on the hill, ernst-car (its three data sizes,
    /// ernst-car-100, ernst-car-300, ernst-car-1000).
    #[arg(value_name = "EXPERIMENT")]
    pub(crate) experiments: Vec<String>,
    /// Every experiment: the paper's five and ernst-car.
    #[arg(long)]
    pub(crate) all: bool,
    /// A scaled-down smoke profile: few runs, episodes, iterations and test episodes (well under
    /// a minute for all five experiments); its verdicts mean nothing at this scale. Default
    /// output: target/reproduce-quick.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Runs per learner, instead of each experiment's own number (at least 1).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) runs: Option<u32>,
    /// The master seed of every random stream (default: 2007, as in the presets).
    #[arg(long, value_name = "S")]
    pub(crate) seed: Option<u64>,
    /// Also every reading of the paper's open choices (order, offsets, AE-CMAC, goal starts,
    /// integrator, LMS step), each in OUT/ablations/READING/, reusing every run a reading leaves
    /// unchanged; the report gains a section "Ablations".
    #[arg(long)]
    pub(crate) ablations: bool,
    #[command(flatten)]
    pub(crate) common: CommonArgs,
}

/// Run a user's own experiment (a TOML file in the format `cargo xtask preset` prints).
#[derive(Debug, Args)]
#[command(
    after_help = "Offline mode: a top-level key `transitions = \"FILE\"` (beside `id` and \
`runs`) names a transition file, `.fqt` or `.csv` (the CSV of `cargo xtask transitions convert`), \
whose transitions form F before the first round; with `episodes_per_round = 0` FQI iterates on \
that fixed set. A relative path is relative to the configuration file's folder. The file is \
checked (it loads, its plant, state dimension and actions match) before any run starts, and the \
results are keyed by its contents."
)]
pub(crate) struct RunArgs {
    /// The experiment's configuration (TOML; unknown fields and out-of-range values are errors;
    /// an optional `transitions = "FILE"` runs offline, see below).
    #[arg(long, value_name = "FILE.toml")]
    pub(crate) config: PathBuf,
    #[command(flatten)]
    pub(crate) common: CommonArgs,
}

/// The flags that `reproduce` and `run` share.
#[derive(Debug, Args)]
pub(crate) struct CommonArgs {
    /// Output directory (default, in the workspace: target/reproduce, target/reproduce-quick with
    /// --quick, target/run for `run`). A complete result of another configuration in it is never
    /// replaced without --fresh.
    #[arg(long, value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Runs computed at once: the thread pool's size (default: the available cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) jobs: Option<u32>,
    /// Compute only part K of N of the runs (1 ≤ K ≤ N), for a batch scheduler; `report`
    /// merges the parts.
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<Shard>,
    /// Recompute every run, ignoring results already present and replacing results of another
    /// configuration.
    #[arg(long)]
    pub(crate) fresh: bool,
    /// Only these learners, comma-separated: cmac, acmac, aecmac, aecmac-exact, cmac-reset,
    /// extra-trees, totally-randomized-trees, tree-bagging.
    #[arg(long, value_name = "A,B", value_delimiter = ',')]
    pub(crate) learners: Vec<String>,
    /// Store each run's final transition set beside its result (`run-<k>.fqt`).
    #[arg(long)]
    pub(crate) save_transitions: bool,
}

/// `OUT` by default: `target/<sub>` under the workspace root (see the module docs).
pub(crate) fn default_out(sub: &str) -> PathBuf {
    match Path::new(env!("CARGO_MANIFEST_DIR")).parent() {
        Some(root) if root.join("Cargo.toml").is_file() => root.join("target").join(sub),
        _ => PathBuf::from("target").join(sub),
    }
}

/// The reproduction's options from the shared flags, writing to `target/<default>` without
/// `--out`.
fn options(common: &CommonArgs, default: &str) -> Options {
    Options {
        out: common.out.clone().unwrap_or_else(|| default_out(default)),
        threads: common.jobs.map_or_else(
            || std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
            |n| n as usize,
        ),
        shard: common.shard,
        fresh: common.fresh,
        save_transitions: common.save_transitions,
    }
}

/// Runs `cargo xtask reproduce`.
///
/// # Errors
/// Exit status 2 for bad flags; 1 for an output directory that cannot be written or a run that
/// fails.
#[allow(clippy::print_stderr)]
pub(crate) fn reproduce(args: &ReproduceArgs) -> Result<(), PaperError> {
    let names = experiment_names(&args.experiments, args.all)?;
    let learners = learner_filter(&args.common.learners)?;
    let experiments = experiments::presets(&names, args.quick, args.runs, args.seed, &learners)?;
    if args.quick {
        eprintln!("{QUICK_NOTICE}");
    }
    let options = options(
        &args.common,
        if args.quick { QUICK_OUT } else { "reproduce" },
    );
    let summary = fqi_paper::reproduce::reproduce(&experiments, args.ablations, &options)?;
    crate::report::print_summary(&summary);
    Ok(())
}

/// Runs `cargo xtask run --config FILE.toml`.
///
/// # Errors
/// Exit status 2 for a configuration that cannot be read, parsed or checked (the message names
/// the field); otherwise as [`reproduce`].
pub(crate) fn run(args: &RunArgs) -> Result<(), PaperError> {
    let learners = learner_filter(&args.common.learners)?;
    let experiment = experiments::from_file(&args.config, &learners)?;
    let options = options(&args.common, "run");
    let summary =
        fqi_paper::reproduce::reproduce(std::slice::from_ref(&experiment), false, &options)?;
    crate::report::print_summary(&summary);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quick_profile_has_a_default_output_of_its_own() {
        let paper = default_out("reproduce");
        let quick = default_out(QUICK_OUT);
        assert_ne!(paper, quick);
        assert!(quick.ends_with("target/reproduce-quick"), "{quick:?}");
        assert_eq!(paper.parent(), quick.parent());
    }
}
