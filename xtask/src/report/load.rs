//! Reading `OUT/results/`: run files and `theorem1.json`, grouped by experiment and learner.
//!
//! Merging shards is reading every file present: shards write disjoint run files. The directory
//! decides the grouping (`results/<experiment>/<learner>/run-<k>.json`); a file whose `learner`
//! or `run` disagrees with its path is rejected, since it would be counted twice or under the
//! wrong name. Files that are not named `run-<k>.json` (temporary files of an atomic write, saved
//! transition sets) are ignored.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer};

use crate::Failure;

/// One run of one learner, as read from its `run-<k>.json`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Run {
    /// The run index k.
    pub(crate) run: u64,
    /// The whole run configuration (an object).
    pub(crate) config: serde_json::Map<String, serde_json::Value>,
    /// `(n, bellman_residual)` per iteration; a null (non-finite) residual is `+∞`.
    pub(crate) residuals: Vec<(u64, f64)>,
    /// The evaluations, in file order.
    pub(crate) evaluations: Vec<Evaluation>,
    /// Cumulative `(episodes, transitions)` per round.
    pub(crate) rounds: Vec<(u64, u64)>,
    /// The iteration at which a weight or target became non-finite, if any.
    pub(crate) diverged_at: Option<u64>,
}

/// One evaluation point of a run; `None` stands for a null (non-finite or undefined) number.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
pub(crate) struct Evaluation {
    /// The iteration N after which the greedy policy was tested.
    pub(crate) n: u64,
    /// Fraction of test episodes that reached the goal.
    #[serde(deserialize_with = "nullable")]
    pub(crate) success_rate: Option<f64>,
    /// Mean steps over the successful test episodes (null when none succeeded).
    #[serde(deserialize_with = "nullable")]
    pub(crate) mean_steps_success: Option<f64>,
    /// Mean steps with failed or truncated episodes counted at the step limit.
    #[serde(deserialize_with = "nullable")]
    pub(crate) mean_steps_capped: Option<f64>,
    /// How many test starts are goal states (absent in files written before it was recorded).
    #[serde(default)]
    pub(crate) goal_starts: Option<u64>,
    /// Mean steps over the successful episodes from starts that are not goal states.
    #[serde(default)]
    pub(crate) mean_steps_success_non_goal: Option<f64>,
    /// Mean steps over the starts that are not goal states, failures counted at the limit.
    #[serde(default)]
    pub(crate) mean_steps_capped_non_goal: Option<f64>,
}

/// The Theorem 1 measurement of one experiment, read from `results/<experiment>/theorem1.json`.
///
/// The A-CMAC iterates on one fixed transition set of the experiment twice: from zero weights and
/// from random weights. `max_difference_same_untouched` is the largest |Q̂_a − Q̂_b| over the
/// measured inputs between the two limits when the features that no training input activates hold
/// the same value in both starts; `max_difference_other_untouched` the same when they differ.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub(crate) struct Theorem1 {
    /// The experiment whose transition set was used (required; the directory decides).
    #[allow(dead_code)]
    pub(crate) experiment: String,
    /// The run whose transition set was used.
    pub(crate) run: u64,
    /// Bellman residual per iteration from zero weights (null = non-finite, read as `+∞`).
    #[serde(deserialize_with = "residual_list")]
    pub(crate) residuals_from_zero: Vec<f64>,
    /// Bellman residual per iteration from random weights.
    #[serde(deserialize_with = "residual_list")]
    pub(crate) residuals_from_random: Vec<f64>,
    /// Largest difference of the two limits, untouched features equal in both starts.
    #[serde(deserialize_with = "nullable")]
    pub(crate) max_difference_same_untouched: Option<f64>,
    /// Largest difference of the two limits, untouched features different in the two starts.
    #[serde(deserialize_with = "nullable")]
    pub(crate) max_difference_other_untouched: Option<f64>,
    /// Number of features that no training input activates.
    pub(crate) n_untouched_features: u64,
}

/// All runs of one learner in one experiment, ordered by run index.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LearnerRuns {
    /// The learner's name (`cmac`, `acmac`, ...).
    pub(crate) learner: String,
    /// Its runs.
    pub(crate) runs: Vec<Run>,
}

/// Everything read for one experiment.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Experiment {
    /// The experiment id (`mc-50`, ...).
    pub(crate) id: String,
    /// Its learners in report order (see [`learner_rank`]).
    pub(crate) learners: Vec<LearnerRuns>,
    /// Its Theorem 1 measurement, if present.
    pub(crate) theorem1: Option<Theorem1>,
}

impl Experiment {
    /// The runs of `learner`, if any were read.
    pub(crate) fn learner(&self, learner: &str) -> Option<&LearnerRuns> {
        self.learners
            .iter()
            .find(|l| l.learner == learner && !l.runs.is_empty())
    }
}

/// Everything read from `OUT/results/`.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Results {
    /// The experiments in report order (see [`experiment_rank`]).
    pub(crate) experiments: Vec<Experiment>,
}

impl Results {
    /// The experiment `id`, if any of its files were read.
    pub(crate) fn experiment(&self, id: &str) -> Option<&Experiment> {
        self.experiments.iter().find(|e| e.id == id)
    }

    /// The runs of `learner` in experiment `id`.
    pub(crate) fn runs(&self, id: &str, learner: &str) -> Option<&LearnerRuns> {
        self.experiment(id)?.learner(learner)
    }

    /// The number of run files read.
    pub(crate) fn n_runs(&self) -> usize {
        self.experiments
            .iter()
            .flat_map(|e| &e.learners)
            .map(|l| l.runs.len())
            .sum()
    }
}

/// The experiments of model.md §6, in the paper's order.
pub(crate) const EXPERIMENTS: [&str; 5] = [
    "mc-50",
    "mc-150",
    "acrobot",
    "acrobot-large",
    "acrobot-reset",
];

/// The learners of model.md §7, in report order.
pub(crate) const LEARNERS: [&str; 5] = ["cmac", "cmac-reset", "acmac", "aecmac", "aecmac-exact"];

/// Sort key of an experiment id: the paper's order first, then others by name.
pub(crate) fn experiment_rank(id: &str) -> (usize, String) {
    let rank = EXPERIMENTS
        .iter()
        .position(|e| *e == id)
        .unwrap_or(EXPERIMENTS.len());
    (rank, id.to_owned())
}

/// Sort key of a learner name: model.md §7's order first, then others by name.
pub(crate) fn learner_rank(name: &str) -> (usize, String) {
    let rank = LEARNERS
        .iter()
        .position(|l| *l == name)
        .unwrap_or(LEARNERS.len());
    (rank, name.to_owned())
}

/// The raw run file; unknown fields are tolerated, every listed one is required.
#[derive(Deserialize)]
struct RunFile {
    #[allow(dead_code)]
    experiment: String,
    learner: String,
    run: u64,
    #[allow(dead_code)]
    seed: serde_json::Value,
    config: serde_json::Map<String, serde_json::Value>,
    #[allow(dead_code)]
    config_hash: String,
    iterations: Vec<IterationRecord>,
    evaluations: Vec<Evaluation>,
    rounds: Vec<RoundRecord>,
    #[serde(deserialize_with = "nullable")]
    diverged_at: Option<u64>,
    #[allow(dead_code)]
    #[serde(deserialize_with = "nullable")]
    wall_seconds: Option<f64>,
}

#[derive(Deserialize)]
struct IterationRecord {
    n: u64,
    #[serde(deserialize_with = "nullable")]
    bellman_residual: Option<f64>,
}

#[derive(Deserialize)]
struct RoundRecord {
    episodes: u64,
    transitions: u64,
}

/// A field that must be present but may be null. (A plain `Option` field would also accept a
/// missing one; with `deserialize_with`, serde reports a missing field as an error.)
fn nullable<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    Option::<T>::deserialize(d)
}

fn residual_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let values = Vec::<Option<f64>>::deserialize(d)?;
    Ok(values
        .into_iter()
        .map(|v| v.unwrap_or(f64::INFINITY))
        .collect())
}

/// Reads every run file and `theorem1.json` under `results`.
///
/// # Errors
/// A missing or unreadable `results` directory, an unreadable or malformed file (the message names
/// its path and, from serde, the field), or a file whose `learner` or `run` disagrees with its path.
pub(crate) fn load_results(results: &Path) -> Result<Results, Failure> {
    if !results.is_dir() {
        return Err(Failure::input(format!(
            "no results directory at {}: run `cargo xtask reproduce` first, or pass the --out of \
             a reproduction",
            results.display()
        )));
    }
    let mut experiments = Vec::new();
    for exp_dir in sorted_dirs(results)? {
        let id = file_name(&exp_dir);
        let mut learners = Vec::new();
        for learner_dir in sorted_dirs(&exp_dir)? {
            let learner = file_name(&learner_dir);
            let mut runs = BTreeMap::new();
            for entry in read_dir(&learner_dir)? {
                let Some(k) = run_index(&entry) else { continue };
                if !entry.is_file() {
                    continue;
                }
                let run = read_run(&entry, &learner, k)?;
                if runs.insert(k, run).is_some() {
                    return Err(Failure::input(format!(
                        "{}: a second file for run {k} of `{learner}` in `{id}`",
                        entry.display()
                    )));
                }
            }
            if !runs.is_empty() {
                learners.push(LearnerRuns {
                    learner,
                    runs: runs.into_values().collect(),
                });
            }
        }
        learners.sort_by_key(|l| learner_rank(&l.learner));
        let theorem_path = exp_dir.join("theorem1.json");
        let theorem1 = if theorem_path.is_file() {
            Some(parse_file::<Theorem1>(&theorem_path)?)
        } else {
            None
        };
        if !learners.is_empty() || theorem1.is_some() {
            experiments.push(Experiment {
                id,
                learners,
                theorem1,
            });
        }
    }
    experiments.sort_by_key(|e| experiment_rank(&e.id));
    Ok(Results { experiments })
}

fn read_run(path: &Path, learner: &str, k: u64) -> Result<Run, Failure> {
    let file: RunFile = parse_file(path)?;
    if file.learner != learner {
        return Err(Failure::input(format!(
            "{}: field `learner` should be \"{learner}\" (its directory), but is \"{}\"",
            path.display(),
            file.learner
        )));
    }
    if file.run != k {
        return Err(Failure::input(format!(
            "{}: field `run` should be {k} (its file name), but is {}",
            path.display(),
            file.run
        )));
    }
    Ok(Run {
        run: file.run,
        config: file.config,
        residuals: file
            .iterations
            .iter()
            .map(|i| (i.n, i.bellman_residual.unwrap_or(f64::INFINITY)))
            .collect(),
        evaluations: file.evaluations,
        rounds: file
            .rounds
            .iter()
            .map(|r| (r.episodes, r.transitions))
            .collect(),
        diverged_at: file.diverged_at,
    })
}

fn parse_file<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, Failure> {
    let text = fs::read_to_string(path)
        .map_err(|e| Failure::input(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| Failure::input(format!("malformed result file {}: {e}", path.display())))
}

/// `k` for a file named `run-<k>.json`.
fn run_index(path: &Path) -> Option<u64> {
    let name = path.file_name()?.to_str()?;
    let digits = name.strip_prefix("run-")?.strip_suffix(".json")?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

fn read_dir(dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    let entries = fs::read_dir(dir)
        .map_err(|e| Failure::input(format!("cannot read directory {}: {e}", dir.display())))?;
    let mut paths = Vec::new();
    for entry in entries {
        let entry = entry
            .map_err(|e| Failure::input(format!("cannot read directory {}: {e}", dir.display())))?;
        paths.push(entry.path());
    }
    paths.sort();
    Ok(paths)
}

fn sorted_dirs(dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    Ok(read_dir(dir)?.into_iter().filter(|p| p.is_dir()).collect())
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}
