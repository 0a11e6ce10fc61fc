//! Configurations: what one run and one experiment need, as serde data (TOML), and their checks.
//!
//! Every struct rejects unknown fields. Counts are read as signed integers so that a negative
//! value reaches [`ExperimentConfig::check`] and gets an error that names its field, instead of a
//! parser message about an unsigned type. Checked configurations ([`Experiment`],
//! [`ValidRunConfig`]) can only be made by `check()`, and only they can be run.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use fqi_transitions::TransitionSet;

use fqi_cmac::{LearnerKind, LmsStep};
use fqi_plants::{AcrobotParams, MountainCarParams, Plant};

use crate::error::FqiError;

/// The plant and its parameters; `name` selects the plant, the other fields are the plant's
/// parameter struct (`fqi_plants::MountainCarParams`, `fqi_plants::AcrobotParams`).
///
/// Serialized as an internally tagged enum; deserialized by hand (see the `Deserialize` impl) so
/// that a parse error inside the plant's table names its field (`plant.n_substeps`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "name", rename_all = "kebab-case")]
pub enum PlantConfig {
    /// The car on the hill (model.md §1.3), state (x, ẋ).
    MountainCar(MountainCarParams),
    /// The acrobot (model.md §1.4), state (θ₁, θ₂, θ̇₁, θ̇₂).
    Acrobot(AcrobotParams),
    /// A plant of the caller's, run with [`crate::fitted_q_iteration_on`]; `label` names it in
    /// results.
    Custom(CustomPlantConfig),
}

impl PlantConfig {
    /// The plant's name, in kebab case, as in the TOML `name` field.
    pub fn name(&self) -> &str {
        match self {
            PlantConfig::MountainCar(_) => "mountain-car",
            PlantConfig::Acrobot(_) => "acrobot",
            PlantConfig::Custom(c) => &c.label,
        }
    }
}

const PLANT_NAMES: &[&str] = &["mountain-car", "acrobot", "custom"];

// serde's derived internally tagged enums buffer the table before they pick the variant, and the
// errors of that second pass lose the key: `n_substeps = -1` was reported as "invalid value:
// integer `-1`, expected usize" at `[plant]`, naming no field. This reads the table, picks the
// variant by `name`, and deserializes the rest through `toml::Value`, whose errors keep the key.
impl<'de> Deserialize<'de> for PlantConfig {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let mut table = toml::Table::deserialize(deserializer)?;
        let name = match table.remove("name") {
            Some(toml::Value::String(name)) => name,
            Some(other) => {
                return Err(D::Error::custom(format!(
                    "plant.name should be one of `{}`, but is {other}",
                    PLANT_NAMES.join("`, `")
                )));
            }
            None => return Err(D::Error::missing_field("name")),
        };
        let rest = toml::Value::Table(table);
        let named = |e: toml::de::Error| {
            // A value error's display ends with "in `key`"; an unknown field's names the field.
            let text = e.to_string();
            match text.trim_end().rsplit_once("\nin `") {
                Some((_, key)) => D::Error::custom(format!(
                    "plant.{}: {}",
                    key.trim_end_matches('`'),
                    e.message()
                )),
                None => D::Error::custom(format!("plant: {}", e.message())),
            }
        };
        match name.as_str() {
            "mountain-car" => rest.try_into().map(PlantConfig::MountainCar).map_err(named),
            "acrobot" => rest.try_into().map(PlantConfig::Acrobot).map_err(named),
            "custom" => rest.try_into().map(PlantConfig::Custom).map_err(named),
            other => Err(D::Error::unknown_variant(other, PLANT_NAMES)),
        }
    }
}

/// A plant that the caller builds and hands to [`crate::fitted_q_iteration_on`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomPlantConfig {
    /// The plant's name, recorded in results.
    pub label: String,
}

/// How the grids of a layout are displaced against each other (model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Offsets {
    /// δ = the first d odd integers coprime with `n_grids` (the default displacement).
    Displacement,
    /// δ = (1, 1, …): every grid shifted along the diagonal.
    Uniform,
    /// Seeded random offsets; the seed derives from (master seed, seed key), see [`crate::seeds`].
    Random,
}

/// The tile-coding layout over the plant's state box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TilesConfig {
    /// Number of overlapping grids m (10 for the mountain car, 20 for the acrobot), at least 1.
    pub n_grids: i64,
    /// Cells per dimension n (10 in the paper), at least 1.
    pub resolution: i64,
    /// Grid displacement.
    pub offsets: Offsets,
}

/// The order in which the training set TF is presented (model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Order {
    /// `n_duplicates` passes over the transitions in collection order (the paper's).
    Sweeps,
    /// Each pattern `n_duplicates` times in a row.
    Consecutive,
    /// One seeded shuffle of TF per iteration.
    Shuffled,
}

/// One learner of an experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerConfig {
    /// Which learner.
    pub kind: LearnerKind,
    /// Learning rate α in (0, 1] (0.01 in the paper). The AE-CMAC uses 1/|TF| and the
    /// exact-mean CMAC no rate; for them α is checked but not used.
    pub alpha: f64,
    /// The LMS step rule (used by `cmac` only).
    pub lms_step: LmsStep,
    /// Start every iteration from zero weights (the paper's last experiment) instead of the
    /// previous iteration's weights.
    pub weight_reset: bool,
}

impl LearnerConfig {
    /// A learner of the paper's setting: α = 0.01, per-weight LMS step, warm start.
    pub fn paper(kind: LearnerKind) -> Self {
        LearnerConfig {
            kind,
            alpha: 0.01,
            lms_step: LmsStep::PerWeight,
            weight_reset: false,
        }
    }

    /// The name of the learner in result paths: the kind, with `-reset` for weight reset
    /// (`cmac`, `acmac`, `aecmac`, `aecmac-exact`, `cmac-reset`).
    pub fn name(&self) -> String {
        if self.weight_reset {
            format!("{}-reset", self.kind.name())
        } else {
            self.kind.name().to_owned()
        }
    }
}

/// The seeds of an experiment (model.md §5).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedConfig {
    /// The master seed (2007 by default).
    pub master: u64,
    /// The experiment's seed key (non-empty): its id, or another experiment's id to share its
    /// runs.
    pub key: String,
}

/// The settings of the algorithm (the paper's Fig. 1 with its evaluation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FqiSettings {
    /// Rounds of the main loop (explore, then infer), at least 1.
    pub rounds: i64,
    /// New episodes per round, at least 0 (0 with a transition file: pure batch mode).
    pub episodes_per_round: i64,
    /// Iterations of the inference loop per round, at least 1.
    pub iterations_per_round: i64,
    /// Exploration rate ε in [0, 1] (1: pure random exploration).
    pub epsilon: f64,
    /// Discount γ in [0, 1) (0.98 in the paper).
    pub discount: f64,
    /// Copies of each transition in the training set TF (10 in the paper), at least 1.
    pub n_duplicates: i64,
    /// Presentation order of TF.
    pub order: Order,
    /// Evaluate the greedy policy every this many iterations (and after the last), at least 1.
    pub eval_every: i64,
    /// Test episodes per evaluation (1000 in the paper), in [0, 1000000] (0: no evaluation).
    pub n_eval_episodes: i64,
    /// Step limit of an exploration episode, at least 1.
    pub max_steps_learn: i64,
    /// Step limit of a test episode, at least 1.
    pub max_steps_test: i64,
}

/// The configuration of one run: one plant, one layout, one learner, one schedule, one seed key.
///
/// It is what a result file records as `config`, and what its `config_hash` is computed from
/// (together with the run index): two experiments that share a run configuration share results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Seeds.
    pub seed: SeedConfig,
    /// A transition file whose transitions form F before the first round (offline mode,
    /// model.md §7): a `.fqt` file, or a `.csv` file in the format of `transitions convert` (chosen
    /// by the extension, case-insensitive). With `episodes_per_round = 0` FQI iterates on that
    /// fixed set. [`RunConfig::check`] reads and validates the file; a relative path is resolved
    /// against the folder given to [`RunConfig::check_in`] (the configuration file's folder for
    /// `cargo xtask run`), and is recorded as written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions: Option<PathBuf>,
    /// The algorithm's settings.
    pub fqi: FqiSettings,
    /// The plant.
    pub plant: PlantConfig,
    /// The layout.
    pub tiles: TilesConfig,
    /// The learner.
    pub learner: LearnerConfig,
}

/// The transition file of an offline configuration, read and validated once by `check()`.
#[derive(Debug)]
struct OfflineTransitions {
    /// The path the file was read from (resolved against the configuration's folder).
    path: PathBuf,
    /// The transitions, as read.
    set: TransitionSet,
    /// The CRC-32 of the set's `.fqt` encoding: for a `.fqt` file the checksum its last four bytes
    /// hold (the loader accepts only canonical files, which encode back to the same bytes).
    crc32: u32,
}

/// A run configuration that passed [`RunConfig::check`]; in offline mode it holds the transition
/// file's contents as read by the check, so that the run uses exactly the transitions whose
/// checksum its [`config_hash`](ValidRunConfig::config_hash) covers.
#[derive(Debug, Clone)]
pub struct ValidRunConfig {
    config: RunConfig,
    offline: Option<Arc<OfflineTransitions>>,
}

impl PartialEq for ValidRunConfig {
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config && self.transitions_crc32() == other.transitions_crc32()
    }
}

impl std::ops::Deref for ValidRunConfig {
    type Target = RunConfig;
    fn deref(&self) -> &RunConfig {
        &self.config
    }
}

impl ValidRunConfig {
    /// The configuration as data.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// In offline mode, the CRC-32 of the transition file's contents (see
    /// [`crate::config_hash`]); `None` without a transition file.
    pub fn transitions_crc32(&self) -> Option<u32> {
        self.offline.as_ref().map(|o| o.crc32)
    }

    /// In offline mode, the transitions read from the file by the check.
    pub fn offline_transitions(&self) -> Option<&TransitionSet> {
        self.offline.as_ref().map(|o| &o.set)
    }

    /// In offline mode, the path the transition file was read from (a relative path of the
    /// configuration resolved against its folder).
    pub fn transitions_path(&self) -> Option<&Path> {
        self.offline.as_ref().map(|o| o.path.as_path())
    }

    /// The hash that keys run `run` of this configuration: [`crate::config_hash`] of the
    /// configuration, the transition file's checksum (offline mode) and `run`.
    pub fn config_hash(&self, run: u32) -> String {
        crate::config_hash(&self.config, self.transitions_crc32(), run)
    }
}

/// An experiment (model.md §6): a base configuration, the learners to compare and the number of runs.
///
/// Printed with [`ExperimentConfig::to_toml`], it parses back with
/// [`ExperimentConfig::from_toml`] to the same value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The experiment's id (`mc-50`, …), used in result paths: ASCII letters, digits, `-`, `_`
    /// and `.`, not starting with `.`.
    pub id: String,
    /// Runs per learner, at least 1.
    pub runs: i64,
    /// Seeds.
    pub seed: SeedConfig,
    /// A transition file for offline mode (see [`RunConfig::transitions`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions: Option<PathBuf>,
    /// The algorithm's settings.
    pub fqi: FqiSettings,
    /// The plant.
    pub plant: PlantConfig,
    /// The layout.
    pub tiles: TilesConfig,
    /// The learners, at least one, with distinct names.
    pub learners: Vec<LearnerConfig>,
}

/// An experiment that passed [`ExperimentConfig::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    config: ExperimentConfig,
    run_configs: Vec<ValidRunConfig>,
}

impl Experiment {
    /// The experiment as data.
    pub fn config(&self) -> &ExperimentConfig {
        &self.config
    }

    /// The experiment's id.
    pub fn id(&self) -> &str {
        &self.config.id
    }

    /// Runs per learner.
    pub fn runs(&self) -> u32 {
        self.config.runs as u32
    }

    /// The run configuration of each learner, in the order of `learners`.
    pub fn run_configs(&self) -> &[ValidRunConfig] {
        &self.run_configs
    }
}

fn at_least(field: &str, value: i64, min: i64) -> Result<(), FqiError> {
    if value < min {
        return Err(FqiError::range(field, format!("at least {min}"), value));
    }
    Ok(())
}

fn in_range(field: &str, value: f64, ok: bool, expected: &str) -> Result<(), FqiError> {
    if !ok || !value.is_finite() {
        return Err(FqiError::range(field, expected, value));
    }
    Ok(())
}

// The largest count a field may take: u32, so that counts fit every index type used below.
const MAX_COUNT: i64 = u32::MAX as i64;

/// The most test episodes of one evaluation: 1000 times the paper's 1000.
const MAX_EVAL_EPISODES: i64 = 1_000_000;

fn count(field: &str, value: i64, min: i64) -> Result<(), FqiError> {
    at_least(field, value, min)?;
    if value > MAX_COUNT {
        return Err(FqiError::range(
            field,
            format!("at most {MAX_COUNT}"),
            value,
        ));
    }
    Ok(())
}

impl FqiSettings {
    fn check(&self, offline: bool) -> Result<(), FqiError> {
        count("fqi.rounds", self.rounds, 1)?;
        count("fqi.episodes_per_round", self.episodes_per_round, 0)?;
        if !offline && self.episodes_per_round == 0 {
            return Err(FqiError::range(
                "fqi.episodes_per_round",
                "at least 1 without a transition file",
                0,
            ));
        }
        count("fqi.iterations_per_round", self.iterations_per_round, 1)?;
        let total = self.rounds.saturating_mul(self.iterations_per_round);
        if total > MAX_COUNT {
            return Err(FqiError::range(
                "fqi.iterations_per_round",
                format!("at most {MAX_COUNT} iterations in all (rounds × iterations_per_round)"),
                self.iterations_per_round,
            ));
        }
        in_range(
            "fqi.epsilon",
            self.epsilon,
            (0.0..=1.0).contains(&self.epsilon),
            "in [0, 1]",
        )?;
        in_range(
            "fqi.discount",
            self.discount,
            (0.0..1.0).contains(&self.discount),
            "in [0, 1)",
        )?;
        count("fqi.n_duplicates", self.n_duplicates, 1)?;
        count("fqi.eval_every", self.eval_every, 1)?;
        count("fqi.n_eval_episodes", self.n_eval_episodes, 0)?;
        // The test start states are drawn and held at once: bound them, so that a typo cannot
        // ask for an allocation of many gigabytes before the first step.
        if self.n_eval_episodes > MAX_EVAL_EPISODES {
            return Err(FqiError::range(
                "fqi.n_eval_episodes",
                format!("at most {MAX_EVAL_EPISODES} (the test start states are held in memory)"),
                self.n_eval_episodes,
            ));
        }
        count("fqi.max_steps_learn", self.max_steps_learn, 1)?;
        count("fqi.max_steps_test", self.max_steps_test, 1)?;
        Ok(())
    }
}

impl PlantConfig {
    fn check(&self) -> Result<(), FqiError> {
        match self {
            PlantConfig::MountainCar(p) => p.check()?,
            PlantConfig::Acrobot(p) => p.check()?,
            PlantConfig::Custom(c) => {
                if c.label.is_empty() {
                    return Err(FqiError::range("plant.label", "a non-empty name", "\"\""));
                }
            }
        }
        Ok(())
    }
}

impl TilesConfig {
    fn check(&self) -> Result<(), FqiError> {
        count("tiles.n_grids", self.n_grids, 1)?;
        count("tiles.resolution", self.resolution, 1)?;
        Ok(())
    }
}

impl LearnerConfig {
    fn check(&self, field: &str) -> Result<(), FqiError> {
        in_range(
            &format!("{field}.alpha"),
            self.alpha,
            self.alpha > 0.0 && self.alpha <= 1.0,
            "in (0, 1]",
        )
    }
}

/// Reads the transition file `path` of an offline configuration (a relative path against
/// `base`) and checks it against the plant: the plant's name (when the file names one), the state
/// dimension and the number of actions.
fn load_offline(
    path: &Path,
    base: &Path,
    plant: &PlantConfig,
) -> Result<Arc<OfflineTransitions>, FqiError> {
    let resolved = if path.is_relative() {
        base.join(path)
    } else {
        path.to_owned()
    };
    let file_error = |source| FqiError::TransitionFile {
        path: resolved.clone(),
        source,
    };
    let is_csv = resolved
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let set = if is_csv {
        TransitionSet::load_csv(&resolved)
    } else {
        TransitionSet::load(&resolved)
    }
    .map_err(file_error)?;
    let built_in = match plant {
        PlantConfig::MountainCar(p) => {
            let plant = fqi_plants::MountainCar::new(*p)?;
            Some((plant.name(), plant.state_box().len(), plant.n_actions()))
        }
        PlantConfig::Acrobot(p) => {
            let plant = fqi_plants::Acrobot::new(*p)?;
            Some((plant.name(), plant.state_box().len(), plant.n_actions()))
        }
        PlantConfig::Custom(_) => None,
    };
    if let Some((name, state_dim, n_actions)) = built_in {
        let mismatch = |what: String| FqiError::TransitionsMismatch {
            reason: format!("{}: {what}", resolved.display()),
        };
        if !set.plant().is_empty() && set.plant() != name {
            return Err(mismatch(format!(
                "the file holds transitions of the plant `{}`, not `{name}`",
                set.plant()
            )));
        }
        if set.state_dim() != state_dim {
            return Err(mismatch(format!(
                "the states should have {state_dim} values (the plant `{name}`), but have {}",
                set.state_dim()
            )));
        }
        if set.n_actions() != n_actions {
            return Err(mismatch(format!(
                "the file should have {n_actions} actions (the plant `{name}`), but has {}",
                set.n_actions()
            )));
        }
    }
    let bytes = set.to_bytes().map_err(file_error)?;
    let crc32 = bytes
        .last_chunk::<4>()
        .map_or(0, |tail| u32::from_le_bytes(*tail));
    Ok(Arc::new(OfflineTransitions {
        path: resolved,
        set,
        crc32,
    }))
}

impl RunConfig {
    /// Checks every field against its range and, in offline mode, reads and checks the transition
    /// file (a relative path is taken as relative to the current directory; see
    /// [`RunConfig::check_in`]).
    ///
    /// # Errors
    /// [`FqiError::OutOfRange`] naming the first field out of range; for the transition file,
    /// [`FqiError::TransitionFile`] (it cannot be read or is not valid) or
    /// [`FqiError::TransitionsMismatch`] (another plant, state dimension or number of actions).
    pub fn check(self) -> Result<ValidRunConfig, FqiError> {
        self.check_in(Path::new(""))
    }

    /// [`RunConfig::check`], with a relative `transitions` path resolved against `base` (the
    /// folder of the configuration file).
    ///
    /// # Errors
    /// As [`RunConfig::check`].
    pub fn check_in(self, base: &Path) -> Result<ValidRunConfig, FqiError> {
        self.check_fields()?;
        let offline = match &self.transitions {
            Some(path) => Some(load_offline(path, base, &self.plant)?),
            None => None,
        };
        Ok(ValidRunConfig {
            config: self,
            offline,
        })
    }

    fn check_fields(&self) -> Result<(), FqiError> {
        if self.seed.key.is_empty() {
            return Err(FqiError::range("seed.key", "a non-empty name", "\"\""));
        }
        self.fqi.check(self.transitions.is_some())?;
        self.plant.check()?;
        self.tiles.check()?;
        self.learner.check("learner")?;
        // The combination: the layout over the plant's box, and the learner's own checks.
        let built_in = match &self.plant {
            PlantConfig::MountainCar(p) => {
                let plant = fqi_plants::MountainCar::new(*p)?;
                Some((plant.state_box().to_vec(), plant.n_actions()))
            }
            PlantConfig::Acrobot(p) => {
                let plant = fqi_plants::Acrobot::new(*p)?;
                Some((plant.state_box().to_vec(), plant.n_actions()))
            }
            PlantConfig::Custom(_) => None,
        };
        if let Some((state_box, n_actions)) = built_in {
            crate::run::layout_params(&state_box, n_actions, self).check()?;
        }
        crate::run::learner_params(self, 0)?;
        Ok(())
    }

    /// Parses a run configuration from TOML (unchecked).
    ///
    /// # Errors
    /// [`FqiError::Toml`] on a syntax error, an unknown field or a wrong type.
    pub fn from_toml(text: &str) -> Result<Self, FqiError> {
        Ok(toml::from_str(text)?)
    }

    /// Prints the configuration as TOML.
    ///
    /// # Errors
    /// [`FqiError::TomlPrint`] if a value has no TOML form (a non-finite float).
    pub fn to_toml(&self) -> Result<String, FqiError> {
        Ok(toml::to_string(self)?)
    }
}

impl ExperimentConfig {
    /// Checks every field against its range, that learner names are distinct and, in offline
    /// mode, the transition file (read once for every learner; a relative path is relative to
    /// the current directory, see [`ExperimentConfig::check_in`]).
    ///
    /// # Errors
    /// [`FqiError::OutOfRange`] naming the first field out of range; the transition file's errors
    /// as for [`RunConfig::check`].
    pub fn check(self) -> Result<Experiment, FqiError> {
        self.check_in(Path::new(""))
    }

    /// [`ExperimentConfig::check`], with a relative `transitions` path resolved against `base`
    /// (the folder of the configuration file).
    ///
    /// # Errors
    /// As [`ExperimentConfig::check`].
    pub fn check_in(self, base: &Path) -> Result<Experiment, FqiError> {
        count("runs", self.runs, 1)?;
        // The id names a directory of the results (`results/<id>/…`): a path separator or `..`
        // would write outside the output directory.
        let id_ok = self
            .id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b));
        if self.id.is_empty() || !id_ok || self.id.starts_with('.') {
            return Err(FqiError::range(
                "id",
                "a non-empty name of ASCII letters, digits, `-`, `_` and `.`, not starting with `.`",
                format!("{:?}", self.id),
            ));
        }
        if self.learners.is_empty() {
            return Err(FqiError::range(
                "learners",
                "a list of at least one learner",
                "[]",
            ));
        }
        let mut run_configs = Vec::with_capacity(self.learners.len());
        let mut offline = None;
        for (i, learner) in self.learners.iter().enumerate() {
            learner.check(&format!("learners[{i}]"))?;
            if self.learners[..i]
                .iter()
                .any(|l| l.name() == learner.name())
            {
                return Err(FqiError::range(
                    format!("learners[{i}]"),
                    "a learner whose name (kind, with -reset for weight reset) is not already listed",
                    learner.name(),
                ));
            }
            let config = self.run_config(learner.clone());
            config.check_fields()?;
            // Read the file once, after the fields passed, and share it between the learners.
            if let (None, Some(path)) = (&offline, &config.transitions) {
                offline = Some(load_offline(path, base, &config.plant)?);
            }
            run_configs.push(ValidRunConfig {
                config,
                offline: offline.clone(),
            });
        }
        Ok(Experiment {
            config: self,
            run_configs,
        })
    }

    /// The (unchecked) run configuration of `learner` in this experiment.
    pub fn run_config(&self, learner: LearnerConfig) -> RunConfig {
        RunConfig {
            seed: self.seed.clone(),
            transitions: self.transitions.clone(),
            fqi: self.fqi.clone(),
            plant: self.plant.clone(),
            tiles: self.tiles.clone(),
            learner,
        }
    }

    /// Parses an experiment from TOML (unchecked).
    ///
    /// # Errors
    /// [`FqiError::Toml`] on a syntax error, an unknown field or a wrong type.
    pub fn from_toml(text: &str) -> Result<Self, FqiError> {
        Ok(toml::from_str(text)?)
    }

    /// Prints the experiment as TOML, in the format that [`ExperimentConfig::from_toml`] reads.
    ///
    /// # Errors
    /// [`FqiError::TomlPrint`] if a value has no TOML form (a non-finite float).
    pub fn to_toml(&self) -> Result<String, FqiError> {
        Ok(toml::to_string(self)?)
    }
}
