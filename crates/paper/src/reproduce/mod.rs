//! Experiments → result files → report (model.md §7): what `cargo xtask reproduce` and `cargo
//! xtask run` do, through [`reproduce`].
//!
//! One module per step: [`plan`] (experiments × learners × runs → jobs keyed by `config_hash`, shared
//! runs merged, `--shard K/N`), `schedule` (complete results skipped, shared ones copied, the rest
//! computed on a rayon pool and written atomically through [`crate::store`], with `progress` on
//! standard error), `theorem1` (T1's measurement, model.md §6.3), then the report
//! ([`crate::report::write_report`]). With `--ablations` the default tree and every reading's tree
//! ([`crate::readings`], model.md §6.2) are one job list. The layout, the resume rule and the shards
//! are model.md §7's.

pub(crate) mod jobs;
pub mod plan;
mod progress;
mod schedule;
mod theorem1;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use fqi::{Experiment, ValidRunConfig};

pub use plan::Shard;

use crate::PaperError;
use crate::readings::READINGS;
use crate::report::ReportSummary;
use crate::store;
use plan::PlannedExperiment;

/// How a reproduction runs: where it writes, on how many threads, which part of the runs, and
/// what it keeps.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Options {
    /// The output directory `OUT`. A complete result of another configuration in it is never
    /// replaced unless `fresh` is set.
    pub out: PathBuf,
    /// Runs computed at once: the thread pool's size (at least 1).
    pub threads: usize,
    /// Compute only this part of the runs (the report merges the parts).
    pub shard: Option<Shard>,
    /// Recompute every run, ignoring results already present and replacing results of another
    /// configuration.
    pub fresh: bool,
    /// Store each run's final transition set beside its result (`run-<k>.fqt`).
    pub save_transitions: bool,
}

/// Runs `experiments` (checked, as [`crate::experiments::presets`] or
/// [`crate::experiments::from_file`] give them) into `options.out`, measures T1 in each tree
/// that holds `mc-50`, and writes the report over every result present. With `ablations`, every
/// reading of [`crate::readings`] that applies is run too, each in its own tree.
///
/// Progress goes to standard error.
///
/// # Errors
/// [`PaperError::Input`] for a reading whose configuration fails its check, or a complete result
/// of another configuration in `OUT` (without `fresh`); [`PaperError::Failed`] for an output
/// directory that cannot be written or a run that fails; as [`crate::report::write_report`].
pub fn reproduce(
    experiments: &[Experiment],
    ablations: bool,
    options: &Options,
) -> Result<ReportSummary, PaperError> {
    let planned = if ablations {
        with_readings(experiments)?
    } else {
        jobs::planned(experiments)
    };
    // Plan (shared runs merged), shard, execute, measure T1, then write the report.
    let out = &options.out;
    let all = plan::plan(&planned, ValidRunConfig::config_hash);
    let shared = all.iter().filter(|j| j.experiments.len() > 1).count();
    let n_all = all.len();
    let jobs = plan::select_shard(all, options.shard);
    let threads = options.threads;
    let ids: Vec<&str> = experiments.iter().map(|e| e.id()).collect();
    let shard = options.shard.map_or_else(String::new, |s| {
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
    let t1 = theorem1::Target::find(experiments, &jobs, &layout);
    let measured: Vec<AtomicBool> = t1.iter().map(|_| AtomicBool::new(false)).collect();
    let outcome = schedule::execute(&jobs, &layout, options, |job| {
        let targets: Vec<_> = t1
            .iter()
            .zip(&measured)
            .filter(|(t, _)| t.is_job(job))
            .collect();
        if targets.is_empty() {
            return jobs::compute(job);
        }
        // T1 measures the CMAC's own outcome (its Q-function and encoded transitions).
        let outcome = jobs::compute_cmac(job)?;
        for (t1, measured) in targets {
            if options.fresh || !t1.copy_complete()? {
                t1.measure(&outcome)?;
            }
            measured.store(true, Ordering::SeqCst);
        }
        Ok(outcome.into())
    })?;
    note(&format!(
        "{} runs computed, {} already complete, {} copied from a shared run; results in {}",
        outcome.computed,
        outcome.reused,
        outcome.copied,
        layout.results().display()
    ));
    let fail = PaperError::Failed;
    for (t1, measured) in t1.iter().zip(measured) {
        if measured.into_inner() || t1.copy_complete().map_err(fail)? {
            continue;
        }
        note(&format!(
            "computing {} {} run {} again for the Theorem 1 check (T1)",
            t1.label,
            theorem1::LEARNER,
            theorem1::RUN
        ));
        t1.compute_and_measure().map_err(fail)?;
    }
    // The report reads every result present, so after the last shard it covers them all.
    crate::report::write_report(out)
}

/// The planner's view of the default tree and every reading's tree, for `experiments` (the base
/// experiments, already transformed by the quick profile, the run count, the seed and the
/// learner filter).
///
/// # Errors
/// As [`crate::readings::Reading::run_configs`].
fn with_readings(
    experiments: &[Experiment],
) -> Result<Vec<PlannedExperiment<ValidRunConfig>>, PaperError> {
    let mut out = jobs::planned(experiments);
    for reading in READINGS {
        let Some(tree) = reading.tree() else { continue };
        for experiment in experiments.iter().filter(|e| reading.applies_to(e.id())) {
            out.push(PlannedExperiment {
                tree: tree.clone(),
                id: experiment.id().to_owned(),
                runs: experiment.runs(),
                learners: reading.run_configs(experiment)?,
            });
        }
    }
    Ok(out)
}

/// A line on standard error.
#[allow(clippy::print_stderr)]
fn note(text: &str) {
    eprintln!("{text}");
}

#[cfg(test)]
mod tests {
    use fqi::ExperimentConfig;

    use super::*;

    fn preset(name: &str) -> Experiment {
        ExperimentConfig::preset(name).unwrap().check().unwrap()
    }

    #[test]
    fn the_plan_shares_unaffected_runs_across_trees() {
        let experiments = [preset("mc-50"), preset("acrobot-reset")];
        let planned = with_readings(&experiments).unwrap();
        // The default tree, then 6 reading trees of mc-50 (all but redraw-goal-starts) and 6 of
        // acrobot-reset (all but mc-plain-rk4).
        assert_eq!(planned.len(), 2 + 6 + 6);
        let jobs = plan::plan(&planned, ValidRunConfig::config_hash);
        let job = |tree: &str, experiment: &str, learner: &str| {
            jobs.iter()
                .find(|j| {
                    j.learner == learner
                        && j.run == 0
                        && j.experiments
                            .iter()
                            .any(|t| t.tree == tree && t.experiment == experiment)
                })
                .unwrap()
        };
        let trees = |tree: &str, experiment: &str, learner: &str| -> Vec<String> {
            job(tree, experiment, learner)
                .experiments
                .iter()
                .map(|t| t.to_string())
                .collect()
        };
        assert_eq!(
            trees("", "mc-50", "aecmac-exact"),
            [
                "mc-50",
                "order-consecutive/mc-50",
                "order-shuffled/mc-50",
                "lms-normalized/mc-50"
            ]
        );
        assert_eq!(
            trees("", "mc-50", "acmac"),
            ["mc-50", "lms-normalized/mc-50"]
        );
        assert_eq!(
            trees("ablations/mc-plain-rk4", "mc-50", "acmac"),
            ["mc-plain-rk4/mc-50"]
        );
        assert_eq!(
            trees("", "acrobot-reset", "acmac"),
            ["acrobot-reset", "lms-normalized/acrobot-reset"]
        );
        // Per experiment, runs: mc-50 4 learners × 20; acrobot-reset 2 × 10. Distinct jobs:
        // default 100; order ×2: 3×20 + 2×10 each; offsets ×2: 80 + 20 each; rk4: 80;
        // redraw: 20; lms: 20 + 10.
        assert_eq!(jobs.len(), 100 + 2 * 80 + 2 * 100 + 80 + 20 + 30);
    }
}
