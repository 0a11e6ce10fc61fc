//! Reading `OUT/results/`: run files and `theorem1.json`, grouped by the directories
//! (`<experiment>/<learner>/run-<k>.json`). A file whose `learner` or `run` disagrees with its path
//! is rejected; files of other names (temporary files, transition sets) are ignored.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use fqi::{EvaluationRecord, RunResult};
use serde::{Deserialize, Deserializer};

use crate::PaperError;
use crate::experiments::{experiment_rank, learner_rank};

/// One run of one learner, as the report reads it from its `run-<k>.json` (an
/// [`fqi::RunResult`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The run index k.
    pub run: u64,
    /// The whole run configuration, as a JSON object.
    pub config: serde_json::Map<String, serde_json::Value>,
    /// `(n, bellman_residual)` per iteration; a null (non-finite) residual is `+∞`.
    pub residuals: Vec<(u64, f64)>,
    /// The evaluations, in file order (a null number is NaN).
    pub evaluations: Vec<EvaluationRecord>,
    /// Cumulative `(episodes, transitions)` per round.
    pub rounds: Vec<(u64, u64)>,
    /// The last round's record, with the terminal counts of a run with a score.
    pub last_round: Option<fqi::RoundRecord>,
    /// The iteration at which a weight or target became non-finite, if any.
    pub diverged_at: Option<u64>,
}

impl Run {
    /// The report's view of `result`.
    pub fn of(result: RunResult) -> Self {
        let config = match serde_json::to_value(&result.config) {
            Ok(serde_json::Value::Object(config)) => config,
            _ => serde_json::Map::new(),
        };
        Run {
            run: u64::from(result.run),
            config,
            residuals: result
                .iterations
                .iter()
                .map(|i| (u64::from(i.n), finite_or_inf(i.bellman_residual)))
                .collect(),
            evaluations: result.evaluations,
            rounds: result
                .rounds
                .iter()
                .map(|r| (r.episodes, r.transitions))
                .collect(),
            last_round: result.rounds.last().copied(),
            diverged_at: result.diverged_at.map(u64::from),
        }
    }
}

/// A non-finite residual (null in the file, NaN once read) as `+∞`.
fn finite_or_inf(x: f64) -> f64 {
    if x.is_nan() { f64::INFINITY } else { x }
}

/// `Some(x)` for a number, `None` for NaN (a null in the run file: non-finite or undefined).
pub fn defined(x: f64) -> Option<f64> {
    (!x.is_nan()).then_some(x)
}

/// The Theorem 1 measurement of one experiment, read from `results/<experiment>/theorem1.json`.
///
/// The A-CMAC iterates on one fixed transition set of the experiment twice: from zero weights and
/// from random weights. `max_difference_same_untouched` is the largest |Q̂_a − Q̂_b| over the
/// measured inputs between the two limits when the features that no training input activates hold
/// the same value in both starts; `max_difference_other_untouched` the same when they differ.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Theorem1 {
    /// The experiment whose transition set was used (required; the directory decides).
    pub experiment: String,
    /// The run whose transition set was used.
    pub run: u64,
    /// Bellman residual per iteration from zero weights (null = non-finite, read as `+∞`).
    #[serde(deserialize_with = "residual_list")]
    pub residuals_from_zero: Vec<f64>,
    /// Bellman residual per iteration from random weights.
    #[serde(deserialize_with = "residual_list")]
    pub residuals_from_random: Vec<f64>,
    /// Largest difference of the two limits, untouched features equal in both starts.
    #[serde(deserialize_with = "nullable")]
    pub max_difference_same_untouched: Option<f64>,
    /// Largest difference of the two limits, untouched features different in the two starts.
    #[serde(deserialize_with = "nullable")]
    pub max_difference_other_untouched: Option<f64>,
    /// Number of features that no training input activates.
    pub n_untouched_features: u64,
}

/// All runs of one learner in one experiment, ordered by run index.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerRuns {
    /// The learner's name (`cmac`, `acmac`, ...).
    pub learner: String,
    /// Its runs.
    pub runs: Vec<Run>,
}

/// Everything read for one experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// The experiment id (`mc-50`, ...).
    pub id: String,
    /// Its learners in report order (see [`learner_rank`]).
    pub learners: Vec<LearnerRuns>,
    /// Its Theorem 1 measurement, if present.
    pub theorem1: Option<Theorem1>,
}

impl Experiment {
    /// The runs of `learner`, if any were read.
    pub fn learner(&self, learner: &str) -> Option<&LearnerRuns> {
        self.learners
            .iter()
            .find(|l| l.learner == learner && !l.runs.is_empty())
    }
}

/// Everything read from `OUT/results/`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Results {
    /// The experiments in report order (see [`experiment_rank`]).
    pub experiments: Vec<Experiment>,
}

impl Results {
    /// The experiment `id`, if any of its files were read.
    pub fn experiment(&self, id: &str) -> Option<&Experiment> {
        self.experiments.iter().find(|e| e.id == id)
    }

    /// The runs of `learner` in experiment `id`.
    pub fn runs(&self, id: &str, learner: &str) -> Option<&LearnerRuns> {
        self.experiment(id)?.learner(learner)
    }

    /// The number of run files read.
    pub fn n_runs(&self) -> usize {
        self.experiments
            .iter()
            .flat_map(|e| &e.learners)
            .map(|l| l.runs.len())
            .sum()
    }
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
pub fn load_results(results: &Path) -> Result<Results, PaperError> {
    if !results.is_dir() {
        return Err(PaperError::input(format!(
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
                let Some(k) = run_index(&entry).filter(|_| entry.is_file()) else {
                    continue;
                };
                let run = read_run(&entry, &learner, k)?;
                if runs.insert(k, run).is_some() {
                    return Err(PaperError::input(format!(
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
        let theorem1 = theorem_path
            .is_file()
            .then(|| parse_file::<Theorem1>(&theorem_path))
            .transpose()?;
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

fn read_run(path: &Path, learner: &str, k: u64) -> Result<Run, PaperError> {
    let file: RunResult = parse_file(path)?;
    if file.learner != learner {
        return Err(PaperError::input(format!(
            "{}: field `learner` should be \"{learner}\" (its directory), but is \"{}\"",
            path.display(),
            file.learner
        )));
    }
    if u64::from(file.run) != k {
        return Err(PaperError::input(format!(
            "{}: field `run` should be {k} (its file name), but is {}",
            path.display(),
            file.run
        )));
    }
    Ok(Run::of(file))
}

fn parse_file<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, PaperError> {
    let text = fs::read_to_string(path)
        .map_err(|e| PaperError::input(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| PaperError::input(format!("malformed result file {}: {e}", path.display())))
}

/// `k` for a file named `run-<k>.json`.
fn run_index(path: &Path) -> Option<u64> {
    let name = path.file_name()?.to_str()?;
    let digits = name.strip_prefix("run-")?.strip_suffix(".json")?;
    // Digits only (`parse` also takes a sign); an empty name does not parse.
    digits
        .bytes()
        .all(|b| b.is_ascii_digit())
        .then(|| digits.parse().ok())?
}

fn read_dir(dir: &Path) -> Result<Vec<PathBuf>, PaperError> {
    let unreadable = |e: std::io::Error| {
        PaperError::input(format!("cannot read directory {}: {e}", dir.display()))
    };
    let mut paths = fs::read_dir(dir)
        .map_err(unreadable)?
        .map(|entry| entry.map(|e| e.path()).map_err(unreadable))
        .collect::<Result<Vec<_>, _>>()?;
    paths.sort();
    Ok(paths)
}

fn sorted_dirs(dir: &Path) -> Result<Vec<PathBuf>, PaperError> {
    Ok(read_dir(dir)?.into_iter().filter(|p| p.is_dir()).collect())
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// An evaluation record of `success`, `steps` and `capped` at iteration `n`, the same over the
/// starts that are not goal states (so that records compare equal): for the report's tests.
#[cfg(test)]
pub(crate) fn evaluation(n: u32, success: f64, steps: f64, capped: f64) -> EvaluationRecord {
    EvaluationRecord {
        n,
        success_rate: success,
        mean_steps_success: steps,
        mean_steps_capped: capped,
        goal_starts: None,
        mean_steps_success_non_goal: steps,
        mean_steps_capped_non_goal: capped,
        mean_discounted_return: None,
    }
}
