//! The bridge from the scheduler's jobs to `fqi`'s run function.

use fqi::{Experiment, RunData, RunOutcome, ValidRunConfig};

use super::plan::{Job, PlannedExperiment};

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

/// Computes one run with `fqi::run_configured` (any learner) under the job's first experiment
/// id (the scheduler rewrites it for the others).
///
/// # Errors
/// `fqi`'s error, as text naming the run.
pub(crate) fn compute(job: &Job<ValidRunConfig>) -> Result<RunData, String> {
    let experiment = &job.experiments[0].experiment;
    fqi::run_configured(&job.config, job.run, experiment, &|| false)
        .map_err(|e| format!("the run {} failed: {e}", job.name()))
}

/// Computes one run of a CMAC learner with `fqi::fitted_q_iteration`, keeping its Q-function.
///
/// # Errors
/// `fqi`'s error, as text naming the run.
pub(crate) fn compute_cmac(job: &Job<ValidRunConfig>) -> Result<RunOutcome, String> {
    fqi::fitted_q_iteration(&job.config, job.run, &job.experiments[0].experiment)
        .map_err(|e| format!("the run {} failed: {e}", job.name()))
}
