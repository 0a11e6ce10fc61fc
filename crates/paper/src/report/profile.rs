//! What an experiment's results are (the paper's preset, the quick profile or the user's own), and
//! the check that a report never merges runs of different configurations; both decided from the
//! run files' `config` alone, the master seed left out.

use std::collections::BTreeMap;
use std::path::Path;

use fqi::ExperimentConfig;
use serde_json::{Map, Value};

use super::load::{Experiment, Results};
use crate::PaperError;

/// What produced an experiment's results.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Profile {
    /// The experiment has the id of one of the paper's presets (and is not the quick profile).
    Paper,
    /// Every run has the configuration of the preset under `reproduce --quick`.
    Quick,
    /// An experiment whose id is not a preset's: the user's own (`cargo xtask run`), which the
    /// paper's claims do not judge.
    Custom,
}

/// The line that the report and the terminal summary begin with for a quick profile.
pub const QUICK_NOTICE: &str =
    "quick profile: a smoke run, the verdicts are not meaningful at this scale";

/// A run configuration without its master seed.
fn without_master(config: &Map<String, Value>) -> Map<String, Value> {
    let mut config = config.clone();
    if let Some(Value::Object(seed)) = config.get_mut("seed") {
        seed.remove("master");
    } else {
        // A seed that is a bare value is the seed itself.
        config.remove("seed");
    }
    config
}

/// The run configurations (as JSON objects, without the master seed) of each learner of the
/// preset `id`, under the quick profile if `quick`.
fn preset_configs(id: &str, quick: bool) -> Option<BTreeMap<String, Map<String, Value>>> {
    let mut preset = ExperimentConfig::preset(id).ok()?;
    if quick {
        crate::experiments::quick(&mut preset);
    }
    let mut out = BTreeMap::new();
    for learner in &preset.learners {
        let Ok(Value::Object(config)) = serde_json::to_value(preset.run_config(learner.clone()))
        else {
            return None;
        };
        out.insert(learner.name(), without_master(&config));
    }
    Some(out)
}

fn matches(e: &Experiment, configs: &BTreeMap<String, Map<String, Value>>) -> bool {
    e.learners.iter().all(|l| {
        configs.get(&l.learner).is_some_and(|expected| {
            l.runs
                .iter()
                .all(|r| without_master(&r.config) == *expected)
        })
    })
}

/// The profile of `e`'s results.
pub fn profile(e: &Experiment) -> Profile {
    if e.learners.is_empty() {
        // Only a Theorem 1 measurement, which `reproduce` writes for the preset `mc-50` alone.
        return Profile::Paper;
    }
    if preset_configs(&e.id, true).is_some_and(|c| matches(e, &c)) {
        return Profile::Quick;
    }
    // The claims are tied to the paper's experiment ids: results under one of them are judged
    // as the paper's (the Settings table shows any setting that differs from the preset).
    let id = e.id.as_str();
    if crate::experiments::EXPERIMENTS.contains(&id) || crate::experiments::ERNST_CAR.contains(&id)
    {
        Profile::Paper
    } else {
        Profile::Custom
    }
}

/// Every experiment's id and profile, in report order.
pub fn profiles(results: &Results) -> Vec<(String, Profile)> {
    results
        .experiments
        .iter()
        .map(|e| (e.id.clone(), profile(e)))
        .collect()
}

/// Flattens a JSON object into dotted keys with compact JSON values.
pub fn flatten(prefix: &str, value: &Value, out: &mut BTreeMap<String, String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.to_string());
        }
    }
}

/// The first setting in which `a` and `b` differ, with both values (`—` for an absent one).
fn first_difference(a: &Map<String, Value>, b: &Map<String, Value>) -> String {
    let (mut fa, mut fb) = (BTreeMap::new(), BTreeMap::new());
    flatten("", &Value::Object(a.clone()), &mut fa);
    flatten("", &Value::Object(b.clone()), &mut fb);
    let keys: std::collections::BTreeSet<&String> = fa.keys().chain(fb.keys()).collect();
    let show = |v: Option<&String>| v.map_or("—".to_owned(), Clone::clone);
    match keys.into_iter().find(|key| fa.get(*key) != fb.get(*key)) {
        Some(key) => format!(
            "{key}: {} there, {} here",
            show(fa.get(key)),
            show(fb.get(key))
        ),
        None => "the same settings in another form".to_owned(),
    }
}

/// Checks that every run of an experiment has the same configuration, apart from the master seed
/// and, across learners, the `learner` table; with `across_learners` false, only the runs of each
/// learner are compared (a reading of `--ablations` changes some learners only).
///
/// # Errors
/// [`PaperError::Input`], naming the first run file whose configuration differs, the file it was
/// compared with and the first setting that differs.
pub fn check_consistent(
    results: &Results,
    results_dir: &Path,
    across_learners: bool,
) -> Result<(), PaperError> {
    let path = |id: &str, learner: &str, run: u64| {
        results_dir
            .join(id)
            .join(learner)
            .join(format!("run-{run}.json"))
    };
    for e in &results.experiments {
        let mut reference: Option<(String, u64, Map<String, Value>)> = None;
        for l in &e.learners {
            if !across_learners {
                reference = None;
            }
            for r in &l.runs {
                let mut config = without_master(&r.config);
                if across_learners {
                    config.remove("learner");
                }
                match &reference {
                    None => reference = Some((l.learner.clone(), r.run, config)),
                    Some((learner, run, expected)) if *expected != config => {
                        return Err(PaperError::input(format!(
                            "{} has another configuration than {} ({}): a report never merges \
                             runs of different configurations. Move one of them away, or rerun \
                             into this directory with --fresh",
                            path(&e.id, &l.learner, r.run).display(),
                            path(&e.id, learner, *run).display(),
                            first_difference(expected, &config)
                        )));
                    }
                    Some(_) => {}
                }
            }
        }
    }
    Ok(())
}
