//! Fitted Q iteration with CMACs and ε-greedy exploration (Timmer & Riedmiller, ADPRL 2007).
//!
//! The paper's Fig. 1 as a plain function of a validated configuration, composed from the
//! workspace's plants (`fqi-plants`), transition sets (`fqi-transitions`), tile coding
//! (`fqi-tiles`) and learners (`fqi-cmac`):
//!
//! - [`ExperimentConfig`] / [`RunConfig`]: serde data (TOML) that rejects unknown fields;
//!   `check()` turns them into [`Experiment`] / [`ValidRunConfig`], naming any field out of range.
//! - The five experiments of SPEC §6 as presets: [`ExperimentConfig::mc_50`], …,
//!   [`ExperimentConfig::preset`].
//! - [`seeds`]: the documented derivation of every random stream from (master seed, key, …).
//! - [`RunResult`]: the fields of a `run-<k>.json` file.
//!
//! # References
//! T. Timmer and M. Riedmiller, "Fitted Q Iteration with CMACs", IEEE ADPRL 2007, §II (Fig. 1)
//! and §IV.
#![allow(dead_code)] // FIXME: the loop is wired to fqi-tiles and fqi-cmac when they land.

mod backend;
mod config;
mod error;
mod presets;
mod result;
mod run;
pub mod seeds;

pub use crate::config::{
    AcrobotConfig, Experiment, ExperimentConfig, FqiSettings, LearnerConfig, LearnerKind, LmsStep,
    MountainCarConfig, Offsets, Order, PlantConfig, RunConfig, SeedConfig, TilesConfig,
    ValidRunConfig, VelocityBounds,
};
pub use crate::error::FqiError;
pub use crate::presets::PRESET_NAMES;
pub use crate::result::{EvaluationRecord, IterationRecord, RoundRecord, RunResult, config_hash};
