//! Fitted Q iteration with CMACs and ε-greedy exploration (Timmer & Riedmiller, ADPRL 2007).
//!
//! The paper's Fig. 1 as a plain function of a validated configuration, composed from the
//! workspace's plants (`fqi-plants`), transition sets (`fqi-transitions`), tile coding
//! (`fqi-tiles`) and learners (`fqi-cmac`):
//!
//! - [`ExperimentConfig`] / [`RunConfig`]: serde data (TOML) that rejects unknown fields;
//!   `check()` turns them into [`Experiment`] / [`ValidRunConfig`] (with typed [`Counts`]),
//!   naming any field out of range with its allowed range. Only checked configurations run.
//! - The five experiments of model.md §6 as presets ([`ExperimentConfig::mc_50`], …,
//!   [`ExperimentConfig::preset`]), printable as TOML in the format that is read back.
//! - [`fitted_q_iteration`] (one run on a built-in plant with the configured learner),
//!   [`run_experiment`] (every run, in parallel, bit-identical for any thread count), and
//!   [`fitted_q_iteration_on`] (any approximator on any plant, yours or a built-in one).
//! - [`Approximator`] and [`ActionValues`]: what the loop asks of a Q-function approximator
//!   (targets, fit, greedy actions, the values of the Bellman residual, warm start and reset,
//!   model.md §5.10). The four CMAC learners implement them through [`Cmac`].
//! - [`RunResult`]: the fields of a `run-<k>.json` file; [`seeds`]: how every random stream is
//!   derived; [`theorem1_check`]: the check of the paper's Theorem 1 on a fixed transition set.
//!
//! # Design
//!
//! The loop (`run.rs`) reads as Fig. 1 and is generic over the approximator, monomorphised. An
//! approximator encodes each transition once, when it enters F (its [`Approximator::Encoding`]),
//! and every iteration is then passes over that encoding. Evaluation steps all test episodes
//! together through `Plant::step_batch`, and replays the previous evaluation's trajectories where
//! the greedy policy has not changed (the same records as stepping them). Where the paper is
//! silent, the crate does what model.md §5 specifies.
//!
//! # Example
//!
//! ```
//! use fqi::{ExperimentConfig, LearnerKind};
//!
//! # fn main() -> Result<(), fqi::FqiError> {
//! // The mc-50 preset, scaled down: 10 random episodes, 20 iterations, one learner.
//! let mut experiment = ExperimentConfig::mc_50();
//! experiment.fqi.episodes_per_round = 10;
//! experiment.fqi.iterations_per_round = 20;
//! experiment.fqi.n_eval_episodes = 20;
//! experiment.learners.retain(|l| l.kind == LearnerKind::ACmac);
//! // Presets are data: print one as TOML, edit it, read it back.
//! let text = experiment.to_toml()?;
//! let experiment = ExperimentConfig::from_toml(&text)?.check()?;
//!
//! let outcome = fqi::fitted_q_iteration(&experiment.run_configs()[0], 0, experiment.id())?;
//! let result = &outcome.result;
//! assert_eq!(result.iterations.len(), 20);
//! assert_eq!(result.evaluations.len(), 2); // after iterations 10 and 20
//! assert_eq!(result.rounds[0].episodes, 10);
//! assert_eq!(result.rounds[0].transitions as usize, outcome.transitions.len());
//! # Ok(())
//! # }
//! ```
//!
//! # References
//! T. Timmer and M. Riedmiller, "Fitted Q Iteration with CMACs", IEEE ADPRL 2007, §II (Fig. 1),
//! §III-B (Theorem 1) and §IV (the experiments).

#![forbid(unsafe_code)]

// Dependencies point one way: error, seeds → config → check → presets, result → transitions →
// approximator → cmac → explore, evaluate → run → theorem1 (docs/ARCHITECTURE.md).
mod approximator;
mod check;
mod cmac;
mod config;
mod error;
mod evaluate;
mod explore;
mod presets;
mod result;
mod run;
mod score;
pub mod seeds;
mod theorem1;
mod transitions;
mod trees;

pub use crate::approximator::{ActionValues, Approximator};
pub use crate::check::{Counts, Experiment, ValidRunConfig, config_hash};
pub use crate::cmac::{Cmac, CmacEncoding, EncodedTransitions};
pub use crate::config::{
    CustomPlantConfig, ExperimentConfig, FqiSettings, LearnerConfig, LearnerKind, Offsets,
    PlantConfig, RunConfig, ScoreConfig, SeedConfig, TilesConfig, TreesConfig,
};
pub use crate::error::FqiError;
pub use crate::evaluate::{TestSteps, evaluation_starts};
pub use crate::presets::{ERNST_CAR_EPISODES, PRESET_NAMES};
pub use crate::result::{EvaluationRecord, IterationRecord, RoundRecord, RunResult};
pub use crate::run::{
    Outcome, RunData, RunOutcome, fitted_q_iteration, fitted_q_iteration_cancellable,
    fitted_q_iteration_on, run_configured, run_experiment,
};
pub use crate::score::{discounted_returns, grid_states};
pub use crate::theorem1::{Theorem1Report, theorem1_check};
pub use crate::transitions::Transitions;
pub use crate::trees::{ByAction, TreeEnsembles};
pub use fqi_cmac::{LmsStep, Order};

// The README's example, compiled and run with the doctests (never built otherwise).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
