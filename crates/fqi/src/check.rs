//! The checks of the configurations: [`ValidRunConfig`] and [`Experiment`], which only `check()`
//! makes and only they can be run, with their counts typed ([`Counts`]) and, in offline mode, the
//! transition file read; and the run's [`config_hash`].

use std::num::{NonZeroU32, NonZeroUsize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fqi_cmac::{LearnerParams, ValidLearnerParams};
use fqi_plants::{Acrobot, BoxDimension, MountainCar, Plant};
use fqi_tiles::{DimensionParams, LayoutParams};
use fqi_transitions::TransitionSet;
use fqi_trees::{ForestParams, ValidForestParams};

use crate::config::{
    ExperimentConfig, FqiSettings, LearnerConfig, Offsets, PlantConfig, RunConfig,
};
use crate::error::FqiError;
use crate::seeds;

/// The transition file of an offline configuration, read and validated once by `check()`.
#[derive(Debug)]
struct OfflineTransitions {
    /// The path the file was read from (resolved against the configuration's folder).
    path: PathBuf,
    set: TransitionSet,
    /// The CRC-32 of the set's `.fqt` encoding: for a `.fqt` file the checksum its last four bytes
    /// hold (the loader accepts only canonical files, which encode back to the same bytes).
    crc32: u32,
}

/// The counts of a checked run configuration, typed: zero only where a count may be 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// Rounds of the main loop (`fqi.rounds`).
    pub rounds: NonZeroU32,
    /// New episodes per round (`fqi.episodes_per_round`; 0 only in offline mode).
    pub episodes_per_round: u32,
    /// Iterations of the inference loop per round (`fqi.iterations_per_round`).
    pub iterations_per_round: NonZeroU32,
    /// Iterations in all, the last N: `rounds` × `iterations_per_round`.
    pub iterations: NonZeroU32,
    /// Copies of each transition in TF (`fqi.n_duplicates`).
    pub n_duplicates: NonZeroU32,
    /// Evaluate every this many iterations (`fqi.eval_every`).
    pub eval_every: NonZeroU32,
    /// Test episodes per evaluation (`fqi.n_eval_episodes`; 0: no evaluation).
    pub n_eval_episodes: usize,
    /// Step limit of an exploration episode (`fqi.max_steps_learn`).
    pub max_steps_learn: NonZeroUsize,
    /// Step limit of a test episode (`fqi.max_steps_test`).
    pub max_steps_test: NonZeroUsize,
    /// Grids of the layout (`tiles.n_grids`).
    pub n_grids: NonZeroUsize,
    /// Cells per dimension (`tiles.resolution`).
    pub resolution: NonZeroU32,
    /// Points per dimension of the grid of test starts (`fqi.score.grid`), with a score.
    pub score_grid: Option<NonZeroU32>,
}

/// A run configuration that passed [`RunConfig::check`], with its counts typed and, in offline
/// mode, the transitions whose checksum its [`config_hash`](ValidRunConfig::config_hash) covers.
#[derive(Debug, Clone)]
pub struct ValidRunConfig {
    config: RunConfig,
    counts: Counts,
    offline: Option<Arc<OfflineTransitions>>,
}

impl PartialEq for ValidRunConfig {
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config && self.transitions_crc32() == other.transitions_crc32()
    }
}

impl ValidRunConfig {
    /// The configuration as data.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// The counts, typed.
    pub fn counts(&self) -> &Counts {
        &self.counts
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
        config_hash(&self.config, self.transitions_crc32(), run)
    }

    /// The layout parameters of the run on a plant with this state box and number of actions:
    /// the configured resolution and offsets (a random layout's seed from (master, key)).
    pub(crate) fn layout_params(
        &self,
        state_box: &[BoxDimension],
        n_actions: usize,
    ) -> LayoutParams {
        let (config, resolution) = (&self.config, self.counts.resolution.get());
        let dims = state_box
            .iter()
            .map(|b| DimensionParams::new(b.lo, b.hi, resolution, b.wraps))
            .collect();
        let offsets = match config.tiles.offsets {
            Offsets::Displacement => fqi_tiles::Offsets::Displacement,
            Offsets::Uniform => fqi_tiles::Offsets::Uniform,
            Offsets::Random => fqi_tiles::Offsets::Random {
                seed: seeds::tiles_seed(config.seed.master, &config.seed.key),
            },
        };
        LayoutParams::new(self.counts.n_grids.get(), dims, n_actions).with_offsets(offsets)
    }

    /// The learner parameters of run `run`: the configured learner with the experiment's
    /// duplicates and order (a shuffle's seed from the learner stream of model.md §5.6), and
    /// `weight_reset` off: fitted Q iteration resets the approximator itself before each fit.
    pub(crate) fn learner_params(&self, run: u32) -> Result<ValidLearnerParams, FqiError> {
        let (config, seed) = (&self.config, &self.config.seed);
        let Some(kind) = config.learner.kind.cmac() else {
            let expected = "a CMAC learner (`cmac`, `acmac`, `aecmac`, `aecmac-exact`)";
            return Err(FqiError::range(
                "learner.kind",
                expected,
                config.learner.name(),
            ));
        };
        Ok(LearnerParams {
            kind,
            alpha: config.learner.alpha,
            n_duplicates: self.counts.n_duplicates.get(),
            order: config.fqi.order,
            shuffle_seed: seeds::learner_seed(seed.master, &seed.key, &config.learner.name(), run),
            lms_step: config.learner.lms_step,
            weight_reset: false,
        }
        .check()?)
    }

    /// The ensemble parameters of a tree learner (`None` for a CMAC learner).
    pub(crate) fn forest_params(&self) -> Result<Option<ValidForestParams>, FqiError> {
        self.config.learner.forest_params("learner")
    }

    /// The checks that need the plant's state dimension `dim`: a tree learner's K at most `dim`,
    /// and with a score the test episodes the grid's points.
    pub(crate) fn check_shape(&self, dim: usize) -> Result<(), FqiError> {
        if let Some(t) = &self.config.learner.trees {
            let ok = usize::try_from(t.k).is_ok_and(|k| k <= dim);
            if !ok && self.config.learner.kind == crate::LearnerKind::ExtraTrees {
                let expected = format!("at most the state dimension, {dim}");
                return Err(FqiError::range("learner.trees.k", expected, t.k));
            }
        }
        if let Some(grid) = self.counts.score_grid {
            let points = u32::try_from(dim)
                .ok()
                .and_then(|d| u64::from(grid.get()).checked_pow(d))
                .filter(|&p| p <= u64::from(MAX_EVAL_EPISODES));
            let Some(points) = points else {
                let expected =
                    format!("a grid of at most {MAX_EVAL_EPISODES} points in {dim} dimensions");
                return Err(FqiError::range("fqi.score.grid", expected, grid.get()));
            };
            if self.counts.n_eval_episodes as u64 != points {
                let expected = format!(
                    "{points}, the points of the grid (fqi.score.grid = {grid} in {dim} dimensions)"
                );
                return Err(FqiError::range(
                    "fqi.n_eval_episodes",
                    expected,
                    self.counts.n_eval_episodes,
                ));
            }
        }
        Ok(())
    }
}

/// A stable hash of run `run` of `config` (model.md §5.8): FNV-1a (64 bits, as 16 lower-case hex
/// digits) of the configuration's canonical JSON, in offline mode the byte `0xfe` and the
/// transition file's CRC-32 ([`ValidRunConfig::transitions_crc32`]), then the byte `0xff` and
/// `run` (little-endian). Two experiments that share a run share its hash; a changed transition
/// file changes it.
pub fn config_hash(config: &RunConfig, transitions_crc32: Option<u32>, run: u32) -> String {
    // A RunConfig has only strings, integers, booleans and finite floats: serialising it cannot
    // fail, and a failure would be a bug worth a distinct hash rather than a panic.
    let json = serde_json::to_vec(config).unwrap_or_default();
    let mut h = seeds::fnv1a64(&json);
    if let Some(crc) = transitions_crc32 {
        h = seeds::fnv1a(h, &[0xfe]);
        h = seeds::fnv1a(h, &crc.to_le_bytes());
    }
    h = seeds::fnv1a(h, &[0xff]);
    h = seeds::fnv1a(h, &run.to_le_bytes());
    format!("{h:016x}")
}

/// An experiment that passed [`ExperimentConfig::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    config: ExperimentConfig,
    runs: NonZeroU32,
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
        self.runs.get()
    }

    /// The run configuration of each learner, in the order of `learners`.
    pub fn run_configs(&self) -> &[ValidRunConfig] {
        &self.run_configs
    }
}

fn in_range(field: &str, value: f64, ok: bool, expected: &str) -> Result<(), FqiError> {
    if !ok || !value.is_finite() {
        return Err(FqiError::range(field, expected, value));
    }
    Ok(())
}

/// The most test episodes of one evaluation: 1000 times the paper's 1000 (the test start states
/// are drawn and held at once, so a typo must not ask for gigabytes before the first step).
const MAX_EVAL_EPISODES: u32 = 1_000_000;

/// A count in [min, `u32::MAX`] (so that counts fit every index type of a run).
fn count(field: &str, value: i64, min: i64) -> Result<u32, FqiError> {
    if value < min {
        return Err(FqiError::range(field, format!("at least {min}"), value));
    }
    u32::try_from(value).map_err(|_| FqiError::range(field, format!("at most {}", u32::MAX), value))
}

/// A count in [1, `u32::MAX`].
fn positive(field: &str, value: i64) -> Result<NonZeroU32, FqiError> {
    NonZeroU32::new(count(field, value, 1)?)
        .ok_or_else(|| FqiError::range(field, "at least 1", value))
}

/// A count in [1, `u32::MAX`], as a size.
fn positive_size(field: &str, value: i64) -> Result<NonZeroUsize, FqiError> {
    NonZeroUsize::try_from(positive(field, value)?)
        .map_err(|_| FqiError::range(field, format!("at most {}", usize::MAX), value))
}

impl FqiSettings {
    /// The counts of these settings and of the layout's `n_grids` and `resolution`, checked
    /// (these last).
    fn check(&self, offline: bool, n_grids: i64, resolution: i64) -> Result<Counts, FqiError> {
        let rounds = positive("fqi.rounds", self.rounds)?;
        let episodes_per_round = count("fqi.episodes_per_round", self.episodes_per_round, 0)?;
        if !offline && episodes_per_round == 0 {
            let expected = "at least 1 without a transition file";
            return Err(FqiError::range("fqi.episodes_per_round", expected, 0));
        }
        let iterations_per_round = positive("fqi.iterations_per_round", self.iterations_per_round)?;
        let iterations = rounds.checked_mul(iterations_per_round).ok_or_else(|| {
            let expected = "iterations in all (rounds × iterations_per_round)";
            let expected = format!("at most {} {expected}", u32::MAX);
            FqiError::range(
                "fqi.iterations_per_round",
                expected,
                self.iterations_per_round,
            )
        })?;
        let epsilon_ok = (0.0..=1.0).contains(&self.epsilon);
        in_range("fqi.epsilon", self.epsilon, epsilon_ok, "in [0, 1]")?;
        let discount_ok = (0.0..1.0).contains(&self.discount);
        in_range("fqi.discount", self.discount, discount_ok, "in [0, 1)")?;
        let n_duplicates = positive("fqi.n_duplicates", self.n_duplicates)?;
        let eval_every = positive("fqi.eval_every", self.eval_every)?;
        let n_eval_episodes = count("fqi.n_eval_episodes", self.n_eval_episodes, 0)?;
        if n_eval_episodes > MAX_EVAL_EPISODES {
            let expected =
                format!("at most {MAX_EVAL_EPISODES} (the test start states are held in memory)");
            return Err(FqiError::range(
                "fqi.n_eval_episodes",
                expected,
                n_eval_episodes,
            ));
        }
        Ok(Counts {
            rounds,
            episodes_per_round,
            iterations_per_round,
            iterations,
            n_duplicates,
            eval_every,
            // At most 10⁶, which every `usize` of 32 bits or more holds.
            n_eval_episodes: n_eval_episodes as usize,
            max_steps_learn: positive_size("fqi.max_steps_learn", self.max_steps_learn)?,
            max_steps_test: positive_size("fqi.max_steps_test", self.max_steps_test)?,
            n_grids: positive_size("tiles.n_grids", n_grids)?,
            resolution: positive("tiles.resolution", resolution)?,
            score_grid: self
                .score
                .map(|s| count("fqi.score.grid", s.grid, 2))
                .transpose()?
                .and_then(NonZeroU32::new),
        })
    }
}

/// What the checks need of a built-in plant: its name, state box and number of actions.
struct Shape {
    name: &'static str,
    state_box: Vec<BoxDimension>,
    n_actions: usize,
}

impl PlantConfig {
    /// Checks the plant's parameters (a custom plant's label); the shape of a built-in plant.
    fn check(&self) -> Result<Option<Shape>, FqiError> {
        fn shape<const D: usize>(p: &impl Plant<D>) -> Option<Shape> {
            Some(Shape {
                name: p.name(),
                state_box: p.state_box().to_vec(),
                n_actions: p.n_actions(),
            })
        }
        Ok(match self {
            PlantConfig::MountainCar(p) => shape(&MountainCar::new(*p)?),
            PlantConfig::Acrobot(p) => shape(&Acrobot::new(*p)?),
            PlantConfig::Custom(c) if c.label.is_empty() => {
                return Err(FqiError::range("plant.label", "a non-empty name", "\"\""));
            }
            PlantConfig::Custom(_) => None,
        })
    }
}

impl LearnerConfig {
    fn check(&self, field: &str) -> Result<(), FqiError> {
        let ok = self.alpha > 0.0 && self.alpha <= 1.0;
        in_range(&format!("{field}.alpha"), self.alpha, ok, "in (0, 1]")?;
        let (name, expected, value) = match (self.kind.tree_method(), &self.trees) {
            (Some(_), None) => (
                "trees",
                "a table [trees] (n_trees, k, n_min, frozen) for a tree learner",
                "none",
            ),
            (None, Some(_)) => (
                "trees",
                "absent for a CMAC learner (only tree learners have trees)",
                "a table",
            ),
            (Some(_), Some(_)) if self.weight_reset => (
                "weight_reset",
                "false for a tree learner (every fit grows or refits anew)",
                "true",
            ),
            (Some(_), Some(_)) => return self.forest_params(field).map(|_| ()),
            (None, None) => return Ok(()),
        };
        Err(FqiError::range(format!("{field}.{name}"), expected, value))
    }

    /// The checked ensemble parameters of a tree learner (`None` for a CMAC learner).
    fn forest_params(&self, field: &str) -> Result<Option<ValidForestParams>, FqiError> {
        let (Some(method), Some(t)) = (self.kind.tree_method(), &self.trees) else {
            return Ok(None);
        };
        let field = |name: &str| format!("{field}.trees.{name}");
        let params = ForestParams {
            method,
            n_trees: positive(&field("n_trees"), t.n_trees)?.get(),
            k: positive(&field("k"), t.k)?.get(),
            n_min: count(&field("n_min"), t.n_min, 2)?,
        };
        Ok(Some(params.check()?))
    }
}

/// [`FqiError::TransitionsMismatch`] naming `path` unless `set` holds transitions of the plant
/// `name` (or of an unnamed plant) with states of `state_dim` values and `n_actions` actions.
pub(crate) fn check_plant_fits(
    set: &TransitionSet,
    path: &Path,
    name: &str,
    state_dim: usize,
    n_actions: usize,
) -> Result<(), FqiError> {
    let reason = if !set.plant().is_empty() && set.plant() != name {
        format!(
            "the file holds transitions of the plant `{}`, not `{name}`",
            set.plant()
        )
    } else if set.state_dim() != state_dim {
        let seen = set.state_dim();
        format!("the states should have {state_dim} values (the plant `{name}`), but have {seen}")
    } else if set.n_actions() != n_actions {
        let seen = set.n_actions();
        format!("the file should have {n_actions} actions (the plant `{name}`), but has {seen}")
    } else {
        return Ok(());
    };
    let reason = format!("{}: {reason}", path.display());
    Err(FqiError::TransitionsMismatch { reason })
}

/// Reads the transition file `path` of an offline configuration (a relative path against
/// `base`) and checks it against a built-in plant.
fn load_offline(
    path: &Path,
    base: &Path,
    shape: Option<&Shape>,
) -> Result<Arc<OfflineTransitions>, FqiError> {
    let path = base.join(path);
    let file_error = |source| FqiError::TransitionFile {
        path: path.clone(),
        source,
    };
    let is_csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let set = if is_csv {
        TransitionSet::load_csv(&path)
    } else {
        TransitionSet::load(&path)
    }
    .map_err(file_error)?;
    if let Some(s) = shape {
        check_plant_fits(&set, &path, s.name, s.state_box.len(), s.n_actions)?;
    }
    let bytes = set.to_bytes().map_err(file_error)?;
    let crc32 = bytes
        .last_chunk::<4>()
        .map_or(0, |tail| u32::from_le_bytes(*tail));
    Ok(Arc::new(OfflineTransitions { path, set, crc32 }))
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
        let (mut valid, shape) = self.check_fields()?;
        if let Some(path) = &valid.config.transitions {
            valid.offline = Some(load_offline(path, base, shape.as_ref())?);
        }
        Ok(valid)
    }

    /// The checks of every field and of the layout and learner they make, without the file.
    fn check_fields(self) -> Result<(ValidRunConfig, Option<Shape>), FqiError> {
        if self.seed.key.is_empty() {
            return Err(FqiError::range("seed.key", "a non-empty name", "\"\""));
        }
        let (offline, tiles) = (self.transitions.is_some(), &self.tiles);
        let counts = self.fqi.check(offline, tiles.n_grids, tiles.resolution)?;
        let shape = self.plant.check()?;
        self.learner.check("learner")?;
        let valid = ValidRunConfig {
            config: self,
            counts,
            offline: None,
        };
        // The combination: the layout over the plant's box, and the learner's own checks.
        if let Some(s) = &shape {
            valid.layout_params(&s.state_box, s.n_actions).check()?;
            valid.check_shape(s.state_box.len())?;
        }
        if valid.config.learner.kind.cmac().is_some() {
            valid.learner_params(0)?;
        }
        Ok((valid, shape))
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
        let runs = positive("runs", self.runs)?;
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
            let expected = "a list of at least one learner";
            return Err(FqiError::range("learners", expected, "[]"));
        }
        let mut run_configs: Vec<ValidRunConfig> = Vec::with_capacity(self.learners.len());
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
            let (mut valid, shape) = self.run_config(learner.clone()).check_fields()?;
            // Read the file once, after the fields passed, and share it between the learners.
            valid.offline = match (run_configs.first(), &valid.config.transitions) {
                (Some(first), _) => first.offline.clone(),
                (None, Some(path)) => Some(load_offline(path, base, shape.as_ref())?),
                (None, None) => None,
            };
            run_configs.push(valid);
        }
        Ok(Experiment {
            config: self,
            runs,
            run_configs,
        })
    }
}
