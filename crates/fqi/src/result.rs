//! Run results as serde data: the fields of SPEC §7's `run-<k>.json`.
//!
//! Non-finite numbers (a diverged residual, the mean steps of an evaluation without a success)
//! are written as `null` and read back as NaN.

use serde::{Deserialize, Serialize};

use crate::config::RunConfig;
use crate::seeds::fnv1a64;

/// The Bellman residual of one iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IterationRecord {
    /// The iteration N (1-based, counted across rounds).
    pub n: u32,
    /// BR_N = (1/|F|) Σ_l (Q̂_N(x_l) − Q̂_{N−1}(x_l))² over the distinct transitions of F.
    #[serde(with = "finite_or_null")]
    pub bellman_residual: f64,
}

/// One evaluation of the greedy policy on the experiment's fixed test starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvaluationRecord {
    /// The iteration N after which the policy was evaluated.
    pub n: u32,
    /// Fraction of test episodes that reached a goal state, in [0, 1].
    pub success_rate: f64,
    /// Mean steps over the successful episodes (NaN, written `null`, if there is none).
    #[serde(with = "finite_or_null")]
    pub mean_steps_success: f64,
    /// Mean steps over all episodes, failed or truncated ones counted at the test step limit.
    #[serde(with = "finite_or_null")]
    pub mean_steps_capped: f64,
}

/// Cumulative counts after one round (the paper's Table I).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoundRecord {
    /// Episodes collected so far (episodes that start in a goal state count, with no transition).
    pub episodes: u64,
    /// Transitions in F so far.
    pub transitions: u64,
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunResult {
    /// The experiment's id.
    pub experiment: String,
    /// The learner's name (`cmac`, `acmac`, `aecmac`, `aecmac-exact`, `cmac-reset`).
    pub learner: String,
    /// The run index k.
    pub run: u32,
    /// The 64-bit seed of the run's exploration stream (see [`crate::seeds`]).
    pub seed: u64,
    /// The whole run configuration.
    pub config: RunConfig,
    /// [`config_hash`] of `config` and `run`.
    pub config_hash: String,
    /// The Bellman residual of every iteration computed.
    pub iterations: Vec<IterationRecord>,
    /// The evaluations, every `eval_every` iterations and after the last.
    pub evaluations: Vec<EvaluationRecord>,
    /// Cumulative episodes and transitions after each round.
    pub rounds: Vec<RoundRecord>,
    /// The iteration at which a weight or target became non-finite, if one did.
    pub diverged_at: Option<u32>,
    /// Wall-clock time of the run (a measurement, not a result).
    pub wall_seconds: f64,
}

/// A stable hash of a run: FNV-1a (64 bits, as 16 lower-case hex digits) of the canonical JSON
/// of the run configuration (serde_json, fields in declaration order, no whitespace), followed by
/// the byte `0xff` and the run index as 4 little-endian bytes.
///
/// The experiment id is not part of it, so that two experiments that share a run (SPEC §6's
/// `acrobot-reset` and `acrobot`) share its result.
pub fn config_hash(config: &RunConfig, run: u32) -> String {
    // A RunConfig has only strings, integers, booleans and finite floats: serialising it cannot
    // fail, and a failure would be a bug worth a distinct hash rather than a panic.
    let json = serde_json::to_vec(config).unwrap_or_default();
    let mut h = fnv1a64(&json);
    h = crate::seeds::fnv1a(h, &[0xff]);
    h = crate::seeds::fnv1a(h, &run.to_le_bytes());
    format!("{h:016x}")
}

mod finite_or_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}
