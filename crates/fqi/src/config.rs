//! Configurations: what one run and one experiment need, as serde data (TOML).
//!
//! Every struct rejects unknown fields. Counts are read as signed integers so that a negative
//! value reaches [`ExperimentConfig::check`] and gets an error that names its field, instead of a
//! parser message about an unsigned type; the checks (`check.rs`) return them typed.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use fqi_cmac::{LmsStep, Order};
use fqi_plants::{AcrobotParams, MountainCarParams};
use fqi_trees::Method;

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

/// Which approximator a learner is: one of the four CMAC learners of `fqi-cmac` (model.md §4) or
/// one of the tree ensembles of `fqi-trees` (model.md §5.11). Serialized as `cmac`, `acmac`,
/// `aecmac`, `aecmac-exact`, `extra-trees`, `totally-randomized-trees` and `tree-bagging`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LearnerKind {
    /// The LMS CMAC, rule (2) of the paper.
    #[serde(rename = "cmac")]
    Cmac,
    /// The averager A-CMAC, rule (4) of the paper.
    #[serde(rename = "acmac")]
    ACmac,
    /// The AE-CMAC: the A-CMAC rule with α = 1/|TF|.
    #[serde(rename = "aecmac")]
    AeCmac,
    /// The exact-mean CMAC: every weight the mean of the targets of the patterns that activate it.
    #[serde(rename = "aecmac-exact")]
    AeCmacExact,
    /// Extremely randomized trees, one ensemble per action (Ernst et al.'s Extra-Trees).
    #[serde(rename = "extra-trees")]
    ExtraTrees,
    /// Totally randomized trees, one ensemble per action.
    #[serde(rename = "totally-randomized-trees")]
    TotallyRandomizedTrees,
    /// Tree bagging (bootstrapped CART trees), one ensemble per action.
    #[serde(rename = "tree-bagging")]
    TreeBagging,
}

impl LearnerKind {
    /// The kind's name as serialized.
    pub fn name(self) -> &'static str {
        match self.cmac() {
            Some(kind) => kind.name(),
            None => match self {
                Self::ExtraTrees => "extra-trees",
                Self::TotallyRandomizedTrees => "totally-randomized-trees",
                _ => "tree-bagging",
            },
        }
    }

    /// The CMAC learner of this kind, if it is one.
    pub fn cmac(self) -> Option<fqi_cmac::LearnerKind> {
        use fqi_cmac::LearnerKind as K;
        Some(match self {
            Self::Cmac => K::Cmac,
            Self::ACmac => K::ACmac,
            Self::AeCmac => K::AeCmac,
            Self::AeCmacExact => K::AeCmacExact,
            _ => return None,
        })
    }

    /// The tree method of this kind, if it is a tree ensemble.
    pub fn tree_method(self) -> Option<Method> {
        match self {
            Self::ExtraTrees => Some(Method::ExtraTrees),
            Self::TotallyRandomizedTrees => Some(Method::TotallyRandomized),
            Self::TreeBagging => Some(Method::TreeBagging),
            _ => None,
        }
    }
}

impl std::fmt::Display for LearnerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

impl From<fqi_cmac::LearnerKind> for LearnerKind {
    fn from(kind: fqi_cmac::LearnerKind) -> Self {
        use fqi_cmac::LearnerKind as K;
        match kind {
            K::Cmac => Self::Cmac,
            K::ACmac => Self::ACmac,
            K::AeCmac => Self::AeCmac,
            K::AeCmacExact => Self::AeCmacExact,
        }
    }
}

/// The settings of a tree-ensemble learner (model.md §5.11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TreesConfig {
    /// Trees per ensemble M, at least 1 (50 in Ernst et al.).
    pub n_trees: i64,
    /// Attributes tried at each split K, in [1, state dimension] (Extra-Trees; the other
    /// methods ignore it).
    pub k: i64,
    /// The smallest node that is split n_min, at least 2.
    pub n_min: i64,
    /// Keep an ensemble's structure while F stays the same set, and refit only its leaves
    /// (the averager of Ernst et al. for totally randomized trees), instead of growing it anew
    /// at every iteration.
    pub frozen: bool,
}

impl TreesConfig {
    /// Ernst et al.'s settings for `kind` on a state of dimension `dim`: M = 50, n_min = 2,
    /// K = `dim` for Extra-Trees; the structure frozen for totally randomized trees only.
    pub fn ernst(kind: LearnerKind, dim: i64) -> Self {
        TreesConfig {
            n_trees: 50,
            k: if kind == LearnerKind::ExtraTrees {
                dim
            } else {
                1
            },
            n_min: 2,
            frozen: kind == LearnerKind::TotallyRandomizedTrees,
        }
    }
}

/// One learner of an experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerConfig {
    /// Which learner.
    pub kind: LearnerKind,
    /// Learning rate α in (0, 1] (0.01 in the paper). The AE-CMAC uses 1/|TF| and the
    /// exact-mean CMAC and the trees no rate; for them α is checked but not used.
    pub alpha: f64,
    /// The LMS step rule (used by `cmac` only).
    pub lms_step: LmsStep,
    /// Start every iteration from zero weights (the paper's last experiment) instead of the
    /// previous iteration's weights (CMAC learners only: a tree ensemble's fit replaces it).
    pub weight_reset: bool,
    /// The tree settings: required for a tree learner, and only there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trees: Option<TreesConfig>,
}

impl LearnerConfig {
    /// A learner of the paper's setting: α = 0.01, per-weight LMS step, warm start.
    pub fn paper(kind: impl Into<LearnerKind>) -> Self {
        LearnerConfig {
            kind: kind.into(),
            alpha: 0.01,
            lms_step: LmsStep::PerWeight,
            weight_reset: false,
            trees: None,
        }
    }

    /// A tree learner with Ernst et al.'s settings ([`TreesConfig::ernst`]) for a state of
    /// dimension `dim` (α and the LMS step as in [`LearnerConfig::paper`], unused).
    pub fn ernst_trees(kind: LearnerKind, dim: i64) -> Self {
        LearnerConfig {
            trees: Some(TreesConfig::ernst(kind, dim)),
            ..LearnerConfig::paper(kind)
        }
    }

    /// The name of the learner in result paths: the kind, with `-reset` for weight reset
    /// (`cmac`, `acmac`, `aecmac`, `aecmac-exact`, `cmac-reset`), and for trees whose `frozen`
    /// is not their kind's default (frozen for totally randomized trees only) `-frozen` or
    /// `-regrown` (`extra-trees`, `totally-randomized-trees`, `totally-randomized-trees-regrown`).
    pub fn name(&self) -> String {
        let name = self.kind.name();
        let default_frozen = self.kind == LearnerKind::TotallyRandomizedTrees;
        match self.trees {
            _ if self.weight_reset => format!("{name}-reset"),
            Some(t) if t.frozen && !default_frozen => format!("{name}-frozen"),
            Some(t) if !t.frozen && default_frozen => format!("{name}-regrown"),
            _ => name.to_owned(),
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
    /// Ernst et al.'s score J (model.md §5.12): the test starts are a grid over the plant's
    /// state box, and each evaluation also records the mean discounted return. Absent: the
    /// test starts are draws from the plant's start distribution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub score: Option<ScoreConfig>,
}

/// Ernst et al.'s evaluation protocol (model.md §5.12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScoreConfig {
    /// Points of the grid of test starts per state dimension, ends of the state box included,
    /// at least 2 (17 in Ernst et al.); `fqi.n_eval_episodes` must be the grid's size, `grid`
    /// to the power of the state dimension.
    pub grid: i64,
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

/// `from_toml` and `to_toml`, the inverse of each other, for each configuration type.
macro_rules! toml_text {
    ($($ty:ident: $what:literal),*) => {$(
        impl $ty {
            #[doc = concat!("Parses ", $what, " from TOML (unchecked).")]
            ///
            /// # Errors
            /// [`FqiError::Toml`] on a syntax error, an unknown field or a wrong type.
            pub fn from_toml(text: &str) -> Result<Self, FqiError> {
                Ok(toml::from_str(text)?)
            }

            #[doc = concat!("Prints ", $what, " as TOML, in the format that `from_toml` reads.")]
            ///
            /// # Errors
            /// [`FqiError::TomlPrint`] if a value has no TOML form (a non-finite float).
            pub fn to_toml(&self) -> Result<String, FqiError> {
                Ok(toml::to_string(self)?)
            }
        }
    )*};
}

toml_text!(RunConfig: "a run configuration", ExperimentConfig: "an experiment");

impl ExperimentConfig {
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
}
