//! Run results as serde data: the fields of model.md §7's `run-<k>.json`.
//!
//! Non-finite numbers (a diverged residual, the mean steps of an evaluation without a success)
//! are written as `null` and read back as NaN.

use serde::{Deserialize, Serialize};

use crate::config::RunConfig;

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
    /// How many of the test starts are goal states (each a success in 0 steps, counted in the
    /// three fields above). The test starts are one draw per experiment, so this is the same in
    /// every evaluation of an experiment. `None` in files written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_starts: Option<u32>,
    /// Mean steps over the successful episodes that did not start in a goal state (NaN, written
    /// `null`, if there is none, or in files written before it was recorded).
    #[serde(default = "nan", with = "finite_or_null")]
    pub mean_steps_success_non_goal: f64,
    /// Mean steps over the episodes that did not start in a goal state, failed or truncated ones
    /// counted at the test step limit (NaN, written `null`, if every start is a goal state).
    #[serde(default = "nan", with = "finite_or_null")]
    pub mean_steps_capped_non_goal: f64,
    /// With a score (`fqi.score`, model.md §5.12): Ernst et al.'s J, the mean over the test starts
    /// of the greedy policy's discounted return (`None` without a score, and after a divergence:
    /// a diverged Q-function has no policy to score).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_discounted_return: Option<f64>,
}

/// A field that must be present but may be null (serde reads a missing plain `Option` field as
/// `None`, but not one with a deserializer of its own).
fn present_or_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    Option::<u32>::deserialize(d)
}

fn nan() -> f64 {
    f64::NAN
}

/// Cumulative counts after one round (the paper's Table I).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoundRecord {
    /// Episodes collected so far (episodes that start in a goal state count, with no transition).
    pub episodes: u64,
    /// Transitions in F so far.
    pub transitions: u64,
    /// With a score (`fqi.score`): the transitions of F that end in a goal state (Ernst et al.
    /// count those of reward +1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_transitions: Option<u64>,
    /// With a score: the transitions of F that end in a failure state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_transitions: Option<u64>,
    /// With a score: the episodes of F cut at the exploration step limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truncated_episodes: Option<u64>,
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
    /// The 64-bit seed of the run's exploration stream (see [`crate::seeds`]), written as a
    /// decimal string so that every JSON reader keeps it exact (half of all seeds are above 2⁶³,
    /// and JavaScript's numbers are exact only up to 2⁵³); a bare number, as files written
    /// before carry it, is read too.
    #[serde(with = "u64_as_string")]
    pub seed: u64,
    /// The whole run configuration.
    pub config: RunConfig,
    /// In offline mode, the CRC-32 of the transition file's contents as 8 lower-case hex digits
    /// ([`crate::ValidRunConfig::transitions_crc32`]); absent without a transition file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions_crc32: Option<String>,
    /// [`config_hash`](crate::config_hash) of `config`, `transitions_crc32` and `run`.
    pub config_hash: String,
    /// The Bellman residual of every iteration computed.
    pub iterations: Vec<IterationRecord>,
    /// The evaluations, every `eval_every` iterations and after the last.
    pub evaluations: Vec<EvaluationRecord>,
    /// Cumulative episodes and transitions after each round.
    pub rounds: Vec<RoundRecord>,
    /// The iteration at which a weight or target became non-finite, if one did (`null` if none:
    /// the field is required, so that a file cut short of it does not read as converged).
    #[serde(deserialize_with = "present_or_null")]
    pub diverged_at: Option<u32>,
    /// Wall-clock time of the run (a measurement, not a result).
    pub wall_seconds: f64,
}

mod u64_as_string {
    use serde::{Deserialize, Deserializer, Serializer, de::Error as _};

    pub(super) fn serialize<S: Serializer>(v: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(v)
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        Number(u64),
        Text(String),
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        match Either::deserialize(d)? {
            Either::Number(n) => Ok(n),
            Either::Text(t) => t.parse().map_err(|_| {
                D::Error::custom(format!(
                    "seed should be an integer in [0, 2^64) or its decimal string, but is {t:?}"
                ))
            }),
        }
    }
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
