//! Learner parameters: unchecked (serde, public fields) and validated.

use serde::{Deserialize, Serialize};

use crate::CmacError;
use crate::error::{at_least_one, invalid};

/// Which of the learners of model.md §4 to use. Serialized as `cmac`, `acmac`, `aecmac` and
/// `aecmac-exact`, the learner names of the command line and the result files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LearnerKind {
    /// The LMS CMAC: Q̂(x) = Σ w_i, rule (2) of the paper.
    #[serde(rename = "cmac")]
    Cmac,
    /// The averager A-CMAC: Q̂(x) = (1/m) Σ w_i, rule (4) of the paper.
    #[serde(rename = "acmac")]
    ACmac,
    /// The AE-CMAC: the A-CMAC rule with α = 1/|TF| (the paper's own remark, model.md §4).
    #[serde(rename = "aecmac")]
    AeCmac,
    /// The exact-mean CMAC (an extension): every weight is the exact mean of the targets of the
    /// patterns that activate it.
    #[serde(rename = "aecmac-exact")]
    AeCmacExact,
}

impl LearnerKind {
    /// The learner's name as serialized (`cmac`, `acmac`, `aecmac`, `aecmac-exact`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Cmac => "cmac",
            Self::ACmac => "acmac",
            Self::AeCmac => "aecmac",
            Self::AeCmacExact => "aecmac-exact",
        }
    }

    /// Whether the Q-function of this learner is the mean (rather than the sum) of the active
    /// weights: true for the three averagers.
    pub fn is_averager(self) -> bool {
        !matches!(self, Self::Cmac)
    }
}

impl std::fmt::Display for LearnerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// The order in which the training set TF (the transitions duplicated `n_duplicates` times) is
/// presented to an order-dependent learner (CMAC, A-CMAC, AE-CMAC; the exact-mean CMAC ignores it).
/// Serialized as `sweeps`, `consecutive` and `shuffled`, as in `fqi.order` of a run configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Order {
    /// `n_duplicates` passes over the transitions in collection order (the paper's "presented in
    /// ascending order"; memory access stays local). The default.
    #[default]
    Sweeps,
    /// Each transition `n_duplicates` times in a row, transitions in collection order.
    Consecutive,
    /// One shuffle of TF per fit, drawn from a ChaCha8 stream seeded with
    /// [`LearnerParams::shuffle_seed`] when the learner is built; successive fits draw successive
    /// shuffles from that stream (weight reset does not rewind it).
    Shuffled,
}

/// How far each active weight of the LMS CMAC moves per pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LmsStep {
    /// w_i += α e: the paper's rule (2). The default.
    #[default]
    PerWeight,
    /// w_i += (α / m) e: the usual tile-coding convention (Sutton & Barto), for ablations.
    Normalized,
}

/// Unchecked parameters of a learner. Turn them into [`ValidLearnerParams`] with
/// [`check`](Self::check); only validated parameters build a [`Learner`](crate::Learner).
///
/// The presets ([`cmac`](Self::cmac), [`acmac`](Self::acmac), …) hold the paper's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerParams {
    /// The learner.
    pub kind: LearnerKind,
    /// Learning rate α in (0, 1]; 0.01 in every experiment of the paper. Used by `cmac` and
    /// `acmac`; `aecmac` uses α = 1/|TF| instead and `aecmac-exact` has no learning rate, but the
    /// value is validated for every kind, so that a configuration is valid or not whatever the kind.
    pub alpha: f64,
    /// How many times every transition is presented per fit, at least 1; 10 in the paper.
    pub n_duplicates: u32,
    /// Presentation order of the training set (default: sweeps).
    #[serde(default)]
    pub order: Order,
    /// Seed of the shuffle stream of [`Order::Shuffled`] (derive it from the run's seeds); unused
    /// in the other orders. Default 0.
    #[serde(default)]
    pub shuffle_seed: u64,
    /// Step of the LMS CMAC (default: per weight, rule (2)); ignored by the averagers.
    #[serde(default)]
    pub lms_step: LmsStep,
    /// Start every fit from zero weights and a fresh "never updated" state (the paper's last
    /// experiment) instead of the previous fit's weights (warm start, the default).
    #[serde(default)]
    pub weight_reset: bool,
}

impl LearnerParams {
    /// The paper's settings for `kind`: α = 0.01, 10 duplicates, sweeps, rule (2), warm start.
    pub fn paper(kind: LearnerKind) -> Self {
        Self {
            kind,
            alpha: 0.01,
            n_duplicates: 10,
            order: Order::Sweeps,
            shuffle_seed: 0,
            lms_step: LmsStep::PerWeight,
            weight_reset: false,
        }
    }

    /// The paper's LMS CMAC.
    pub fn cmac() -> Self {
        Self::paper(LearnerKind::Cmac)
    }

    /// The paper's A-CMAC.
    pub fn acmac() -> Self {
        Self::paper(LearnerKind::ACmac)
    }

    /// The paper's AE-CMAC.
    pub fn aecmac() -> Self {
        Self::paper(LearnerKind::AeCmac)
    }

    /// The exact-mean CMAC with the paper's other settings.
    pub fn aecmac_exact() -> Self {
        Self::paper(LearnerKind::AeCmacExact)
    }

    /// Validates every field.
    ///
    /// # Errors
    /// [`CmacError::InvalidParameter`] naming the first field out of range: `alpha` outside
    /// (0, 1] (NaN included) or `n_duplicates` = 0.
    pub fn check(&self) -> Result<ValidLearnerParams, CmacError> {
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(invalid("alpha", "in (0, 1]", self.alpha));
        }
        at_least_one("n_duplicates", self.n_duplicates as usize)?;
        Ok(ValidLearnerParams(*self))
    }
}

/// Validated learner parameters: the only way to build a [`Learner`](crate::Learner). They read
/// as the [`LearnerParams`] they were checked from (`params.alpha`, …).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidLearnerParams(LearnerParams);

impl ValidLearnerParams {
    /// The parameters as they were checked.
    pub fn params(&self) -> &LearnerParams {
        &self.0
    }
}

impl std::ops::Deref for ValidLearnerParams {
    type Target = LearnerParams;

    fn deref(&self) -> &LearnerParams {
        &self.0
    }
}
