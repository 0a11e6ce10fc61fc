//! model.md §6.3's T1 measurement: `OUT/results/mc-50/theorem1.json`, from `fqi::theorem1_check` on
//! the final transition set of the `mc-50` A-CMAC's run 0, with fixed [`ITERATIONS`] and
//! [`AMPLITUDE`] (those of `fqi`'s own Theorem 1 test, not tuned to the outcome) and the
//! experiment's master seed. The file is keyed by the run's `config_hash` and the check's
//! parameters; trees whose run is the same share one measurement.

use std::path::PathBuf;

use fqi::{Experiment, RunOutcome, ValidRunConfig};
use serde_json::Value;

use super::plan::Job;
use super::store::{self, Layout};

/// The experiment of T1.
pub(crate) const EXPERIMENT: &str = "mc-50";
/// The learner whose run's transition set is used.
pub(crate) const LEARNER: &str = "acmac";
/// The run whose transition set is used.
pub(crate) const RUN: u32 = 0;
/// Iterations of the check, as in `fqi`'s Theorem 1 test.
pub(crate) const ITERATIONS: usize = 2500;
/// The random starts' weights are uniform in [−AMPLITUDE, 0), as in `fqi`'s Theorem 1 test.
pub(crate) const AMPLITUDE: f64 = 1000.0;

/// What T1 is measured on, and where it is written.
#[derive(Debug, Clone)]
pub(crate) struct Target {
    /// The run configuration of `mc-50`'s A-CMAC.
    config: ValidRunConfig,
    /// Its `config_hash` for run [`RUN`].
    config_hash: String,
    /// The seed of the random starts: the experiment's master seed.
    seed: u64,
    /// `TREE/results/mc-50/theorem1.json` of every reproduction tree whose `mc-50` A-CMAC
    /// run 0 is this run (the default tree's and those of the readings that leave it unchanged
    /// share one measurement: the same bytes in each).
    paths: Vec<PathBuf>,
    /// The first tree's experiment, for messages: `mc-50` or `order-shuffled/mc-50`.
    pub(crate) label: String,
}

impl Target {
    /// The T1 targets of `experiments`: one per distinct run configuration of `mc-50`'s A-CMAC
    /// run 0 among `jobs` (this shard's), over every tree that holds it.
    pub(crate) fn find(
        experiments: &[Experiment],
        jobs: &[Job<ValidRunConfig>],
        layout: &Layout,
    ) -> Vec<Self> {
        let Some(experiment) = experiments.iter().find(|e| e.id() == EXPERIMENT) else {
            return Vec::new();
        };
        jobs.iter()
            .filter(|j| j.learner == LEARNER && j.run == RUN)
            .filter_map(|job| {
                let targets = job
                    .experiments
                    .iter()
                    .filter(|t| t.experiment == EXPERIMENT);
                let label = targets.clone().next()?.to_string();
                let paths = targets
                    .map(|t| layout.tree(&t.tree).results().join(EXPERIMENT))
                    .map(|dir| dir.join("theorem1.json"))
                    .collect();
                Some(Target {
                    label,
                    config: job.config.clone(),
                    config_hash: job.config_hash.clone(),
                    seed: experiment.config().seed.master,
                    paths,
                })
            })
            .collect()
    }

    /// Whether `job` is the run T1 is measured on.
    pub(crate) fn is_job(&self, job: &Job<ValidRunConfig>) -> bool {
        job.learner == LEARNER && job.run == RUN && job.config_hash == self.config_hash
    }

    /// Copies a complete measurement present in one tree to the trees that lack it (the same
    /// run, so the same bytes). Returns whether every tree is complete afterwards.
    ///
    /// # Errors
    /// The read or write error, naming the file.
    pub(crate) fn copy_complete(&self) -> Result<bool, String> {
        let Some(from) = self.paths.iter().find(|p| self.is_complete_at(p)) else {
            return Ok(false);
        };
        let bytes =
            std::fs::read(from).map_err(|e| format!("cannot read {}: {e}", from.display()))?;
        for path in self.paths.iter().filter(|p| !self.is_complete_at(p)) {
            store::write_atomic(path, &bytes)?;
        }
        Ok(true)
    }

    /// Whether the file at `path` is a complete measurement of this target.
    fn is_complete_at(&self, path: &std::path::Path) -> bool {
        let read = std::fs::read(path).ok();
        let Some(v) = read.and_then(|bytes| serde_json::from_slice::<Value>(&bytes).ok()) else {
            return false;
        };
        // Every field of `fqi::Theorem1Report`, with one entry per iteration in the series.
        let series = ["distance", "residuals_from_zero", "residuals_from_random"]
            .iter()
            .all(|k| v[k].as_array().is_some_and(|a| a.len() == ITERATIONS));
        let counts = [
            "n_features",
            "n_touched",
            "n_untouched_features",
            "n_untouched_read",
        ]
        .iter()
        .all(|k| v[k].is_u64());
        let limits = [
            "max_difference_same_untouched",
            "max_difference_other_untouched",
        ]
        .iter()
        .all(|k| v.get(k).is_some_and(|x| x.is_f64() || x.is_null()));
        series
            && counts
            && limits
            && v["experiment"] == EXPERIMENT
            && v["run"] == RUN
            && v["config_hash"] == self.config_hash.as_str()
            && v["n_iterations"] == ITERATIONS
            && v["amplitude"] == AMPLITUDE
            && v["seed"] == self.seed
    }

    /// Runs the check on `outcome` (the target run's) and writes the file atomically.
    ///
    /// # Errors
    /// `fqi`'s error or the write error, as text naming the file.
    pub(crate) fn measure(&self, outcome: &RunOutcome) -> Result<(), String> {
        let report = fqi::theorem1_check(outcome, ITERATIONS, AMPLITUDE, self.seed)
            .map_err(|e| format!("the Theorem 1 check on {EXPERIMENT} failed: {e}"))?;
        let encoding = |e: serde_json::Error| format!("cannot encode the Theorem 1 report: {e}");
        let mut v = serde_json::to_value(&report).map_err(encoding)?;
        if let Value::Object(fields) = &mut v {
            fields.insert("config_hash".into(), self.config_hash.clone().into());
            fields.insert("n_iterations".into(), ITERATIONS.into());
            fields.insert("amplitude".into(), AMPLITUDE.into());
            fields.insert("seed".into(), self.seed.into());
        }
        let mut bytes = serde_json::to_vec_pretty(&v).map_err(encoding)?;
        bytes.push(b'\n');
        for path in &self.paths {
            store::write_atomic(path, &bytes)?;
        }
        Ok(())
    }

    /// Computes the target run again and measures it (when its result was already complete).
    ///
    /// # Errors
    /// As [`Target::measure`], or the run's error.
    pub(crate) fn compute_and_measure(&self) -> Result<(), String> {
        let outcome = fqi::fitted_q_iteration(&self.config, RUN, EXPERIMENT)
            .map_err(|e| format!("the run {EXPERIMENT} {LEARNER} run {RUN} failed: {e}"))?;
        self.measure(&outcome)
    }
}
