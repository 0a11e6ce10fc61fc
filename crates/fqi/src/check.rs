//! The checks of the configurations: [`ValidRunConfig`] and [`Experiment`], which only `check()`
//! makes and only they can be run, with their counts typed ([`Counts`]) and, in offline mode, the
//! transition file read; the parameters of the lower crates (the layout, the learner) that a
//! checked configuration gives; and the run's [`config_hash`].

use std::num::{NonZeroU32, NonZeroUsize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fqi_cmac::{LearnerParams, ValidLearnerParams};
use fqi_plants::{BoxDimension, Plant};
use fqi_tiles::{DimensionParams, LayoutParams};
use fqi_transitions::TransitionSet;

use crate::config::{
    ExperimentConfig, FqiSettings, LearnerConfig, Offsets, PlantConfig, RunConfig, TilesConfig,
};
use crate::error::FqiError;
use crate::seeds;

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
}

/// A run configuration that passed [`RunConfig::check`]: the configuration as data, its counts
/// typed ([`Counts`]) and, in offline mode, the transition file's contents as read by the check,
/// so that the run uses exactly the transitions whose checksum its
/// [`config_hash`](ValidRunConfig::config_hash) covers.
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
        layout_params(&self.config, &self.counts, state_box, n_actions)
    }

    /// The learner parameters of run `run`: the configured learner with the experiment's
    /// duplicates and order (a shuffle's seed from the learner stream of model.md §5.6), and
    /// `weight_reset` off: fitted Q iteration resets the approximator itself before each fit.
    pub(crate) fn learner_params(&self, run: u32) -> Result<ValidLearnerParams, FqiError> {
        learner_params(&self.config, &self.counts, run, false)
    }
}

fn layout_params(
    config: &RunConfig,
    counts: &Counts,
    state_box: &[BoxDimension],
    n_actions: usize,
) -> LayoutParams {
    let resolution = counts.resolution.get();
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
    LayoutParams::new(counts.n_grids.get(), dims, n_actions).with_offsets(offsets)
}

fn learner_params(
    config: &RunConfig,
    counts: &Counts,
    run: u32,
    weight_reset: bool,
) -> Result<ValidLearnerParams, FqiError> {
    Ok(LearnerParams {
        kind: config.learner.kind,
        alpha: config.learner.alpha,
        n_duplicates: counts.n_duplicates.get(),
        order: config.fqi.order,
        shuffle_seed: seeds::learner_seed(
            config.seed.master,
            &config.seed.key,
            &config.learner.name(),
            run,
        ),
        lms_step: config.learner.lms_step,
        weight_reset,
    }
    .check()?)
}

/// A stable hash of a run: FNV-1a (64 bits, as 16 lower-case hex digits) of the canonical JSON
/// of the run configuration (serde_json, fields in declaration order, no whitespace); in offline
/// mode followed by the byte `0xfe` and the transition file's CRC-32 (`transitions_crc32`, see
/// [`ValidRunConfig::transitions_crc32`]) as 4 little-endian bytes; then the byte `0xff` and the
/// run index as 4 little-endian bytes.
///
/// The experiment id is not part of it, so that two experiments that share a run (model.md §6's
/// `acrobot-reset` and `acrobot`) share its result. The file's checksum is, so that a result
/// never outlives the transitions it was computed on; a configuration without a transition file
/// hashes exactly as before the checksum existed. [`ValidRunConfig::config_hash`] passes the
/// checksum of the file its check read.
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

/// A count in [min, `MAX_COUNT`].
fn count(field: &str, value: i64, min: i64) -> Result<u32, FqiError> {
    at_least(field, value, min)?;
    u32::try_from(value).map_err(|_| FqiError::range(field, format!("at most {MAX_COUNT}"), value))
}

/// A count in [1, `MAX_COUNT`].
fn positive(field: &str, value: i64) -> Result<NonZeroU32, FqiError> {
    NonZeroU32::new(count(field, value, 1)?)
        .ok_or_else(|| FqiError::range(field, "at least 1", value))
}

/// A count in [1, `MAX_COUNT`], as a size.
fn positive_size(field: &str, value: i64) -> Result<NonZeroUsize, FqiError> {
    NonZeroUsize::try_from(positive(field, value)?)
        .map_err(|_| FqiError::range(field, format!("at most {}", usize::MAX), value))
}

impl FqiSettings {
    /// The counts of these settings and of `tiles`, checked (these first).
    fn check(&self, offline: bool, tiles: &TilesConfig) -> Result<Counts, FqiError> {
        let rounds = positive("fqi.rounds", self.rounds)?;
        let episodes_per_round = count("fqi.episodes_per_round", self.episodes_per_round, 0)?;
        if !offline && episodes_per_round == 0 {
            return Err(FqiError::range(
                "fqi.episodes_per_round",
                "at least 1 without a transition file",
                0,
            ));
        }
        let iterations_per_round = positive("fqi.iterations_per_round", self.iterations_per_round)?;
        let iterations = rounds.checked_mul(iterations_per_round).ok_or_else(|| {
            FqiError::range(
                "fqi.iterations_per_round",
                format!("at most {MAX_COUNT} iterations in all (rounds × iterations_per_round)"),
                self.iterations_per_round,
            )
        })?;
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
        let n_duplicates = positive("fqi.n_duplicates", self.n_duplicates)?;
        let eval_every = positive("fqi.eval_every", self.eval_every)?;
        let n_eval_episodes = count("fqi.n_eval_episodes", self.n_eval_episodes, 0)?;
        // The test start states are drawn and held at once: bound them, so that a typo cannot
        // ask for an allocation of many gigabytes before the first step.
        if self.n_eval_episodes > MAX_EVAL_EPISODES {
            return Err(FqiError::range(
                "fqi.n_eval_episodes",
                format!("at most {MAX_EVAL_EPISODES} (the test start states are held in memory)"),
                self.n_eval_episodes,
            ));
        }
        let n_eval_episodes = usize::try_from(n_eval_episodes).map_err(|_| {
            FqiError::range(
                "fqi.n_eval_episodes",
                format!("at most {}", usize::MAX),
                self.n_eval_episodes,
            )
        })?;
        Ok(Counts {
            rounds,
            episodes_per_round,
            iterations_per_round,
            iterations,
            n_duplicates,
            eval_every,
            n_eval_episodes,
            max_steps_learn: positive_size("fqi.max_steps_learn", self.max_steps_learn)?,
            max_steps_test: positive_size("fqi.max_steps_test", self.max_steps_test)?,
            n_grids: positive_size("tiles.n_grids", tiles.n_grids)?,
            resolution: positive("tiles.resolution", tiles.resolution)?,
        })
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
        let counts = self.check_fields()?;
        let offline = match &self.transitions {
            Some(path) => Some(load_offline(path, base, &self.plant)?),
            None => None,
        };
        Ok(ValidRunConfig {
            config: self,
            counts,
            offline,
        })
    }

    fn check_fields(&self) -> Result<Counts, FqiError> {
        if self.seed.key.is_empty() {
            return Err(FqiError::range("seed.key", "a non-empty name", "\"\""));
        }
        let counts = self.fqi.check(self.transitions.is_some(), &self.tiles)?;
        self.plant.check()?;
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
            layout_params(self, &counts, &state_box, n_actions).check()?;
        }
        learner_params(self, &counts, 0, self.learner.weight_reset)?;
        Ok(counts)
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
            let counts = config.check_fields()?;
            // Read the file once, after the fields passed, and share it between the learners.
            if let (None, Some(path)) = (&offline, &config.transitions) {
                offline = Some(load_offline(path, base, &config.plant)?);
            }
            run_configs.push(ValidRunConfig {
                config,
                counts,
                offline: offline.clone(),
            });
        }
        Ok(Experiment {
            config: self,
            runs,
            run_configs,
        })
    }
}
