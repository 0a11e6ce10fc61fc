//! The one table of names (the experiment ids are `fqi`'s [`PRESET_NAMES`], the learners of
//! model.md §7 are [`LEARNERS`]) and the experiments to run: the presets (model.md §6) transformed by
//! the quick profile ([`quick`], one transformation for every preset, so that shared runs stay
//! shared), the run count, the seed and a learner filter, or a user's TOML file.

use std::path::Path;

use fqi::{Experiment, ExperimentConfig, PRESET_NAMES};

use crate::PaperError;

/// The experiment ids of model.md §6, in the paper's order: `fqi`'s preset names.
pub const EXPERIMENTS: [&str; 5] = PRESET_NAMES;

/// The experiments of Ernst et al.'s car on the hill (model.md §6.4), by data size: `fqi`'s
/// `ernst-car-<n>` presets for n in [`fqi::ERNST_CAR_EPISODES`]. `ernst-car` names all three.
pub const ERNST_CAR: [&str; 3] = ["ernst-car-100", "ernst-car-300", "ernst-car-1000"];

/// The name of the three [`ERNST_CAR`] experiments on the command line.
pub const ERNST_CAR_GROUP: &str = "ernst-car";

/// The learners of model.md §7 as `(name, the paper's name)`, in the order the command line lists
/// them. The name is the one in configurations, result paths and on the command line; the report
/// shows each learner beside its weight-reset variant ([`learner_rank`]).
pub const LEARNERS: [(&str, &str); 8] = [
    ("cmac", "CMAC"),
    ("acmac", "A-CMAC"),
    ("aecmac", "AE-CMAC"),
    ("aecmac-exact", "exact-mean CMAC"),
    ("cmac-reset", "CMAC (weight reset)"),
    ("extra-trees", "Extra-Trees"),
    ("totally-randomized-trees", "Totally Randomized Trees"),
    ("tree-bagging", "Tree Bagging"),
];

/// The learner's name as the paper writes it (`A-CMAC`); a name that is not one of [`LEARNERS`]
/// is returned as it is.
pub fn display_name(learner: &str) -> &str {
    LEARNERS
        .iter()
        .find(|(name, _)| *name == learner)
        .map_or(learner, |(_, paper)| paper)
}

/// Sort key of an experiment id: the paper's order first, then [`ERNST_CAR`], then others by
/// name.
pub fn experiment_rank(id: &str) -> (usize, String) {
    let rank = EXPERIMENTS
        .iter()
        .chain(&ERNST_CAR)
        .position(|e| *e == id)
        .unwrap_or(EXPERIMENTS.len() + ERNST_CAR.len());
    (rank, id.to_owned())
}

/// Sort key of a learner name in the report: the learners of [`LEARNERS`], each followed by its
/// weight-reset variant, then any other name by name.
pub fn learner_rank(name: &str) -> (usize, String) {
    let position = |n: &str| LEARNERS.iter().position(|(l, _)| *l == n);
    let rank = match (
        position(name),
        name.strip_suffix("-reset").and_then(position),
    ) {
        (Some(_), Some(base)) => 2 * base + 1,
        (Some(own), None) => 2 * own,
        (None, _) => 2 * LEARNERS.len(),
    };
    (rank, name.to_owned())
}

/// The experiments `names` (the paper's five when it is empty; with `all`, also
/// [`ERNST_CAR`]), checked against [`EXPERIMENTS`] and [`ERNST_CAR`] (`ernst-car` names its three),
/// in the order given, without repetition.
///
/// # Errors
/// [`PaperError::Input`] naming an unknown experiment and the known ones.
pub fn experiment_names(names: &[String], all: bool) -> Result<Vec<String>, PaperError> {
    let mut wanted: Vec<&str> = names.iter().map(String::as_str).collect();
    if all {
        wanted.extend(EXPERIMENTS.iter().chain(&ERNST_CAR));
    } else if wanted.is_empty() {
        wanted.extend(EXPERIMENTS);
    }
    let mut out: Vec<String> = Vec::new();
    for name in wanted {
        let ids: &[&str] = if name == ERNST_CAR_GROUP {
            &ERNST_CAR
        } else if EXPERIMENTS.contains(&name) || ERNST_CAR.contains(&name) {
            std::slice::from_ref(&name)
        } else {
            return Err(PaperError::input(format!(
                "unknown experiment `{name}`; expected one of: {}, {ERNST_CAR_GROUP} ({})",
                EXPERIMENTS.join(", "),
                ERNST_CAR.join(", ")
            )));
        };
        for id in ids {
            if !out.iter().any(|o| o == id) {
                out.push((*id).to_owned());
            }
        }
    }
    Ok(out)
}

/// The learner filter `names` (as `--learners` gives it), checked against [`LEARNERS`], without
/// repetition; empty means every learner.
///
/// # Errors
/// [`PaperError::Input`] naming an unknown learner and the known ones.
pub fn learner_filter(names: &[String]) -> Result<Vec<String>, PaperError> {
    let mut out: Vec<String> = Vec::new();
    for name in names {
        let name = name.trim();
        if !LEARNERS.iter().any(|(l, _)| *l == name) {
            let known: Vec<&str> = LEARNERS.iter().map(|(l, _)| *l).collect();
            return Err(PaperError::input(format!(
                "unknown learner `{name}` in --learners; expected one of: {}",
                known.join(", ")
            )));
        }
        if !out.iter().any(|n| n == name) {
            out.push(name.to_owned());
        }
    }
    Ok(out)
}

/// The quick smoke profile of an experiment: at most 2 runs and 2 rounds, a tenth of the
/// episodes per round (at least 2, at most 20), at most 20 iterations per round with an
/// evaluation every 10, and 50 test episodes (a score keeps its grid). Everything else (plant, layout, learners, step
/// limits, seeds) stays as in the preset, so every learner of every experiment runs, and T1 is
/// measured as at paper scale.
pub fn quick(e: &mut ExperimentConfig) {
    e.runs = e.runs.min(2);
    e.fqi.rounds = e.fqi.rounds.min(2);
    e.fqi.episodes_per_round = (e.fqi.episodes_per_round / 10).clamp(2, 20);
    e.fqi.iterations_per_round = e.fqi.iterations_per_round.min(20);
    e.fqi.eval_every = e.fqi.eval_every.min(10);
    // A score's grid fixes the test episodes (its points).
    if e.fqi.score.is_none() {
        e.fqi.n_eval_episodes = e.fqi.n_eval_episodes.min(50);
    }
}

/// Keeps the learners named in `learners` (all when it is empty). Returns whether any is left.
fn keep_learners(e: &mut ExperimentConfig, learners: &[String]) -> bool {
    if !learners.is_empty() {
        e.learners.retain(|l| learners.contains(&l.name()));
    }
    !e.learners.is_empty()
}

/// An error of the experiment from `origin` (a file, a preset), as a [`PaperError::Input`].
fn at<E: std::fmt::Display>(origin: &str) -> impl Fn(E) -> PaperError + '_ {
    move |err| PaperError::input(format!("{origin}: {err}"))
}

fn no_learner_left(ids: &[String], learners: &[String]) -> PaperError {
    PaperError::input(format!(
        "no experiment selected ({}) has a learner of --learners {}",
        ids.join(", "),
        learners.join(",")
    ))
}

/// The presets `names`, transformed by `--quick`, `--runs`, `--seed` and `--learners`, checked.
/// An experiment with none of the learners asked for is left out.
///
/// # Errors
/// [`PaperError::Input`] if no experiment has a learner asked for, or a transformed preset fails
/// its check.
pub fn presets(
    names: &[String],
    quick_profile: bool,
    runs: Option<u32>,
    seed: Option<u64>,
    learners: &[String],
) -> Result<Vec<Experiment>, PaperError> {
    let mut out = Vec::new();
    for name in names {
        let mut e = ExperimentConfig::preset(name).map_err(PaperError::input)?;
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
            out.push(e.check().map_err(at(&format!("experiment {name}")))?);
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
/// [`PaperError::Input`] if the file cannot be read, does not parse (an unknown field is named),
/// a field is out of range (named, with its range), it has none of the learners asked for, or
/// its transition file is missing, damaged or of another plant.
pub fn from_file(path: &Path, learners: &[String]) -> Result<Experiment, PaperError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| PaperError::input(format!("cannot read {origin}: {e}")))?;
    let mut e = ExperimentConfig::from_toml(&text).map_err(at(&origin))?;
    if !keep_learners(&mut e, learners) {
        return Err(no_learner_left(std::slice::from_ref(&e.id), learners));
    }
    // A relative transition file is the configuration file's neighbour, wherever it is run from.
    let base = path.parent().unwrap_or(Path::new(""));
    e.check_in(base).map_err(at(&origin))
}
