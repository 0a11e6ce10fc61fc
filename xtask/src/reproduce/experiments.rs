//! The experiments to run, from the `fqi` crate's presets (model.md §6) or a user's TOML file, and
//! the bridge from the scheduler's jobs to `fqi`'s run function.
//!
//! `--quick` is [`quick`]: one transformation applied to every preset, so that runs which two
//! presets share at paper scale (`acrobot-reset`'s A-CMAC runs are `acrobot`'s) are still shared.

use std::path::Path;

use fqi::{Experiment, ExperimentConfig, RunOutcome, RunResult, ValidRunConfig};

use super::plan::{Job, PlannedExperiment};
use super::schedule::Computed;
use super::store::RunRecord;
use crate::Failure;

/// The quick smoke profile of an experiment: at most 2 runs and 2 rounds, a tenth of the
/// episodes per round (at least 2, at most 20), at most 20 iterations per round with an
/// evaluation every 10, and 50 test episodes. Everything else (plant, layout, learners, step
/// limits, seeds) stays as in the preset, so every learner of every experiment runs, and T1 is
/// measured as at paper scale (see [`super::theorem1`]).
///
/// Measured on the 2-core reference machine under load: all five experiments (30 runs) in 1.1 s
/// to 2.8 s of wall time with `cargo xtask reproduce --quick`, the Theorem 1 check included; and
/// xtask's `tests/reproduce.rs`, which reproduces the quick profile about a dozen times, in
/// 5–16 s (the longer with a paper-scale reproduction running beside it).
pub(crate) fn quick(e: &mut ExperimentConfig) {
    e.runs = e.runs.min(2);
    e.fqi.rounds = e.fqi.rounds.min(2);
    e.fqi.episodes_per_round = (e.fqi.episodes_per_round / 10).clamp(2, 20);
    e.fqi.iterations_per_round = e.fqi.iterations_per_round.min(20);
    e.fqi.eval_every = e.fqi.eval_every.min(10);
    e.fqi.n_eval_episodes = e.fqi.n_eval_episodes.min(50);
}

/// Keeps the learners named in `learners` (all when it is empty). Returns whether any is left.
fn keep_learners(e: &mut ExperimentConfig, learners: &[String]) -> bool {
    if !learners.is_empty() {
        e.learners.retain(|l| learners.contains(&l.name()));
    }
    !e.learners.is_empty()
}

fn checked(e: ExperimentConfig, origin: &str) -> Result<Experiment, Failure> {
    e.check()
        .map_err(|err| Failure::input(format!("{origin}: {err}")))
}

fn no_learner_left(ids: &[String], learners: &[String]) -> Failure {
    Failure::input(format!(
        "no experiment selected ({}) has a learner of --learners {}",
        ids.join(", "),
        learners.join(",")
    ))
}

/// The presets `names`, transformed by `--quick`, `--runs`, `--seed` and `--learners`, checked.
/// An experiment with none of the learners asked for is left out.
///
/// # Errors
/// Exit status 2 if no experiment has a learner asked for, or a transformed preset fails its
/// check.
pub(crate) fn presets(
    names: &[String],
    quick_profile: bool,
    runs: Option<u32>,
    seed: Option<u64>,
    learners: &[String],
) -> Result<Vec<Experiment>, Failure> {
    let mut out = Vec::new();
    for name in names {
        let mut e = ExperimentConfig::preset(name).map_err(Failure::input)?;
        if quick_profile {
            quick(&mut e);
        }
        if let Some(runs) = runs {
            e.runs = i64::from(runs);
        }
        if let Some(seed) = seed {
            e.seed.master = seed;
        }
        if keep_learners(&mut e, learners) {
            out.push(checked(e, &format!("experiment {name}"))?);
        }
    }
    if out.is_empty() {
        return Err(no_learner_left(names, learners));
    }
    Ok(out)
}

/// The experiment of a TOML file (the format of `cargo xtask preset`), restricted to
/// `learners`, checked.
///
/// A relative `transitions` path is resolved against the folder of `path`, and the transition
/// file is read and checked against the plant here, before any run starts.
///
/// # Errors
/// Exit status 2 if the file cannot be read, does not parse (an unknown field is named), a field
/// is out of range (named, with its range), it has none of the learners asked for, or its
/// transition file is missing, damaged or of another plant.
pub(crate) fn from_file(path: &Path, learners: &[String]) -> Result<Experiment, Failure> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::input(format!("cannot read {origin}: {e}")))?;
    let mut e = ExperimentConfig::from_toml(&text)
        .map_err(|err| Failure::input(format!("{origin}: {err}")))?;
    if !keep_learners(&mut e, learners) {
        return Err(no_learner_left(std::slice::from_ref(&e.id), learners));
    }
    // A relative transition file is the configuration file's neighbour, wherever it is run from.
    let base = path.parent().unwrap_or(Path::new(""));
    e.check_in(base)
        .map_err(|err| Failure::input(format!("{origin}: {err}")))
}

/// The planner's view of checked experiments.
pub(crate) fn planned(experiments: &[Experiment]) -> Vec<PlannedExperiment<ValidRunConfig>> {
    experiments
        .iter()
        .map(|e| PlannedExperiment {
            tree: String::new(),
            id: e.id().to_owned(),
            runs: e.runs(),
            learners: e
                .run_configs()
                .iter()
                .map(|c| (c.config().learner.name(), c.clone()))
                .collect(),
        })
        .collect()
}

/// A job's identity: `fqi`'s hash of the run configuration and the run index.
pub(crate) fn hash(config: &ValidRunConfig, run: u32) -> String {
    config.config_hash(run)
}

/// Computes one run with `fqi::fitted_q_iteration` under the job's first experiment id (the
/// scheduler rewrites it for the others).
///
/// # Errors
/// `fqi`'s error, as text naming the run.
pub(crate) fn compute(job: &Job<ValidRunConfig>) -> Result<RunOutcome, String> {
    fqi::fitted_q_iteration(&job.config, job.run, &job.experiments[0].experiment)
        .map_err(|e| format!("the run {} failed: {e}", job.name()))
}

/// What the scheduler keeps of a run: its result and, when `save_transitions` is set, its final
/// transition set.
pub(crate) fn computed(outcome: RunOutcome, save_transitions: bool) -> Computed<RunResult> {
    Computed {
        record: outcome.result,
        transitions: save_transitions.then(|| outcome.transitions.into_transition_set()),
    }
}

impl RunRecord for RunResult {
    fn experiment(&self) -> &str {
        &self.experiment
    }

    fn set_experiment(&mut self, id: &str) {
        id.clone_into(&mut self.experiment);
    }

    fn learner(&self) -> &str {
        &self.learner
    }

    fn run(&self) -> u32 {
        self.run
    }

    fn config_hash(&self) -> &str {
        &self.config_hash
    }
}
