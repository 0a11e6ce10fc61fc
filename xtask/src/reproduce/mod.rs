//! `cargo xtask reproduce` and `cargo xtask run`: experiments → result files → report (model.md §7).
//!
//! The pipeline, one module per step:
//! 1. `experiments`: the experiments named on the command line (presets of model.md §6, or a
//!    user's TOML file for `run`), transformed by `--quick`, `--runs`, `--seed` and
//!    `--learners`, checked by the `fqi` crate.
//! 2. [`plan`]: experiments × learners × runs → jobs keyed by `config_hash`; a run shared by two
//!    experiments is one job; `--shard K/N` keeps a deterministic part.
//! 3. [`schedule`]: complete results are skipped, shared ones copied, the rest computed on a
//!    rayon pool (`--jobs`) and written atomically ([`store`]) as each finishes, with
//!    [`progress`] on standard error.
//!    Each run is `fqi::fitted_q_iteration` on the job's configuration.
//! 4. [`theorem1`]: when `mc-50` is reproduced, T1's measurement (`results/mc-50/theorem1.json`)
//!    on the transition set of its A-CMAC's run 0.
//! 5. The report (`cargo xtask report`) over everything present in `OUT/results/` (and, after
//!    `--ablations`, in each reading's tree).
//!
//! `reproduce --ablations` ([`ablations`]) plans the default tree and one tree per reading of
//! the paper's open choices (`OUT/ablations/<reading>/`, the default layout inside) as one job
//! list: a run that a reading leaves unchanged is one job with a target in each tree, computed
//! at most once and copied to the others; `--shard`, `--jobs`, `--fresh` and resuming work over
//! the whole list as they do over one tree. The layout:
//!
//! ```text
//! OUT/results/<experiment>/<learner>/run-<k>.json        the default reading (model.md's)
//! OUT/results/mc-50/theorem1.json
//! OUT/<experiment>/{summary.csv,*.svg,ablations.svg}     figures (ablations.svg: all readings)
//! OUT/REPORT.md                                          with a section "Ablations"
//! OUT/ablations/<reading>/results/<experiment>/<learner>/run-<k>.json
//! OUT/ablations/<reading>/results/mc-50/theorem1.json    when the reading applies to mc-50
//! ```
//!
//! A reading's tree holds only the experiments it applies to, with the base experiment ids;
//! `aecmac-exact-means` has none (the report reads the default tree for it). Ablations are not
//! part of the default `reproduce`.
//!
//! Decisions where the paper is silent:
//! - The default output directory is `target/reproduce` (for `reproduce --quick`:
//!   `target/reproduce-quick`; for `run`: `target/run`, so that neither a smoke run nor a user's
//!   experiment named like a preset ever mixes with the paper's results) under the
//!   workspace root, found as the parent of xtask's manifest directory at build time; if that
//!   directory no longer holds a `Cargo.toml` (a moved binary), under the current directory. So
//!   `cargo xtask reproduce` writes to the same place from any subdirectory. A relative `--out`
//!   is relative to the current directory, as usual for command-line paths.
//! - `--shard K/N` splits the jobs (after shared runs are merged) sorted by `config_hash`: job i
//!   of that order is in shard `i mod N + 1`. Shards of the same command line are disjoint and
//!   together complete; the split does not depend on the order of the experiments named.
//! - A result file is complete when it parses as a result and its `experiment`, `learner`, `run`
//!   and `config_hash` are those of the job; anything else (missing, truncated, corrupt) is
//!   recomputed and replaced atomically. A complete result of another configuration (another
//!   `config_hash`) is not replaced: the command stops with exit status 2 before writing anything,
//!   unless `--fresh` is given. With `--save-transitions` a run is complete only if its
//!   `run-<k>.fqt` exists too.
//! - A shared run's result is written for each experiment with that experiment's id in its
//!   `experiment` field; every other byte is the same.

pub(crate) mod ablations;
mod experiments;
mod plan;
mod progress;
mod schedule;
mod store;
mod theorem1;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;

pub(crate) use experiments::quick as quick_profile;
pub(crate) use plan::Shard;
pub(crate) use store::write_atomic;

use crate::Failure;

/// The default output of `reproduce --quick`, under the workspace's `target/`: a smoke run never
/// shares a directory with a paper-scale reproduction unless `--out` says so.
pub(crate) const QUICK_OUT: &str = "reproduce-quick";

/// The learner names of model.md §7.
pub(crate) const LEARNERS: [&str; 5] = ["cmac", "acmac", "aecmac", "aecmac-exact", "cmac-reset"];

/// Run the paper's experiments and write the report.
#[derive(Debug, Args)]
pub(crate) struct ReproduceArgs {
    /// Experiments to run (default: all five): mc-50, mc-150, acrobot, acrobot-large,
    /// acrobot-reset.
    #[arg(value_name = "EXPERIMENT")]
    pub(crate) experiments: Vec<String>,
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
    /// Only these learners, comma-separated: cmac, acmac, aecmac, aecmac-exact, cmac-reset.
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

/// The `--learners` filter, checked against the names of model.md §7 (empty: every learner).
fn learner_filter(names: &[String]) -> Result<Vec<String>, Failure> {
    let mut out: Vec<String> = Vec::new();
    for name in names {
        let name = name.trim();
        if !LEARNERS.contains(&name) {
            return Err(Failure::input(format!(
                "unknown learner `{name}` in --learners; expected one of: {}",
                LEARNERS.join(", ")
            )));
        }
        if !out.iter().any(|n| n == name) {
            out.push(name.to_owned());
        }
    }
    Ok(out)
}

/// The thread count: `--jobs`, or the available cores.
fn threads(jobs: Option<u32>) -> usize {
    jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
        |n| n as usize,
    )
}

/// The experiment ids of model.md §6, in the paper's order.
pub(crate) const EXPERIMENTS: [&str; 5] = [
    "mc-50",
    "mc-150",
    "acrobot",
    "acrobot-large",
    "acrobot-reset",
];

/// The experiments named on the command line (all five when none is), checked, in the order
/// given, without repetition.
fn experiment_names(names: &[String]) -> Result<Vec<String>, Failure> {
    if names.is_empty() {
        return Ok(EXPERIMENTS.iter().map(|&s| s.to_owned()).collect());
    }
    let mut out: Vec<String> = Vec::new();
    for name in names {
        if !EXPERIMENTS.contains(&name.as_str()) {
            return Err(Failure::input(format!(
                "unknown experiment `{name}`; expected one of: {}",
                EXPERIMENTS.join(", ")
            )));
        }
        if !out.contains(name) {
            out.push(name.clone());
        }
    }
    Ok(out)
}

/// Runs `cargo xtask reproduce`.
///
/// # Errors
/// Exit status 2 for bad flags; 1 for an output directory that cannot be written or a run that
/// fails.
pub(crate) fn reproduce(args: &ReproduceArgs) -> Result<(), Failure> {
    let names = experiment_names(&args.experiments)?;
    let learners = learner_filter(&args.common.learners)?;
    let experiments = experiments::presets(&names, args.quick, args.runs, args.seed, &learners)?;
    let planned = if args.ablations {
        ablations::planned(&experiments)?
    } else {
        experiments::planned(&experiments)
    };
    if args.quick {
        note(crate::report::QUICK_NOTICE);
    }
    let out = args
        .common
        .out
        .clone()
        .unwrap_or_else(|| default_out(if args.quick { QUICK_OUT } else { "reproduce" }));
    run_experiments(&experiments, &planned, &args.common, &out)
}

/// Runs `cargo xtask run --config FILE.toml`.
///
/// # Errors
/// Exit status 2 for a configuration that cannot be read, parsed or checked (the message names
/// the field); otherwise as [`reproduce`].
pub(crate) fn run(args: &RunArgs) -> Result<(), Failure> {
    let learners = learner_filter(&args.common.learners)?;
    let experiment = experiments::from_file(&args.config, &learners)?;
    let out = args
        .common
        .out
        .clone()
        .unwrap_or_else(|| default_out("run"));
    let experiments = std::slice::from_ref(&experiment);
    run_experiments(
        experiments,
        &experiments::planned(experiments),
        &args.common,
        &out,
    )
}

/// Plans, shards and executes `planned` (the trees of `experiments`), measures T1 in each tree
/// that holds `mc-50`, then writes the report.
///
/// # Errors
/// As [`schedule::execute`]; a failed Theorem 1 check or report.
fn run_experiments(
    experiments: &[fqi::Experiment],
    planned: &[plan::PlannedExperiment<fqi::ValidRunConfig>],
    common: &CommonArgs,
    out: &Path,
) -> Result<(), Failure> {
    let all = plan::plan(planned, experiments::hash);
    let shared = all.iter().filter(|j| j.experiments.len() > 1).count();
    let n_all = all.len();
    let jobs = plan::select_shard(all, common.shard);
    let threads = threads(common.jobs);
    let ids: Vec<&str> = experiments.iter().map(|e| e.id()).collect();
    let shard = common.shard.map_or_else(String::new, |s| {
        format!(", shard {s}: {} of them", jobs.len())
    });
    let mut trees: Vec<&str> = planned.iter().map(|p| p.tree.as_str()).collect();
    trees.dedup();
    let (sharers, trees) = if trees.len() > 1 {
        (
            "experiments or trees",
            format!(" in {} trees (default and readings)", trees.len()),
        )
    } else {
        ("experiments", String::new())
    };
    note(&format!(
        "{}{trees}: {n_all} runs ({shared} shared by two {sharers}){shard}; {threads} threads; output in {}",
        ids.join(", "),
        out.display()
    ));
    let layout = store::Layout::new(out);
    let options = schedule::Options {
        threads,
        fresh: common.fresh,
        save_transitions: common.save_transitions,
    };
    let t1 = theorem1::Target::find(experiments, &jobs, &layout);
    let measured: Vec<AtomicBool> = t1.iter().map(|_| AtomicBool::new(false)).collect();
    let outcome = schedule::execute(&jobs, &layout, &options, |job| {
        let outcome = experiments::compute(job)?;
        for (t1, measured) in t1.iter().zip(&measured).filter(|(t, _)| t.is_job(job)) {
            if common.fresh || !t1.copy_complete()? {
                t1.measure(&outcome)?;
            }
            measured.store(true, Ordering::SeqCst);
        }
        Ok(experiments::computed(outcome, common.save_transitions))
    })?;
    note(&format!(
        "{} runs computed, {} already complete, {} copied from a shared run; results in {}",
        outcome.computed,
        outcome.reused,
        outcome.copied,
        layout.results().display()
    ));
    let fail = |message: String| Failure { code: 1, message };
    for (t1, measured) in t1.iter().zip(measured) {
        if measured.into_inner() || t1.copy_complete().map_err(fail)? {
            continue;
        }
        note(&format!(
            "computing {} {} run {} again for the Theorem 1 check (T1)",
            t1.label(),
            theorem1::LEARNER,
            theorem1::RUN
        ));
        t1.compute_and_measure().map_err(fail)?;
    }
    // The report reads every result present, so after the last shard it covers them all.
    crate::report::run(&crate::report::ReportArgs {
        out: Some(out.to_owned()),
        publish: None,
    })
}

#[allow(clippy::print_stderr)]
fn note(text: &str) {
    eprintln!("{text}");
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
