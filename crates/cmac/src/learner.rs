//! The learners: one type, four rules.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::dispatch::{self, Path, Presentation, Update};
use crate::error::check_len;
use crate::rules::eq::exact_mean;
use crate::{
    CmacError, Dims, FeatureMatrix, LearnerKind, LmsStep, Order, QFunction, Readout,
    ValidLearnerParams,
};

/// What one fit did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitReport {
    /// |TF|: the number of pattern updates (transitions × `n_duplicates`); for the exact-mean
    /// CMAC the number of patterns whose mean was taken.
    pub n_patterns: u64,
    /// The learning rate used: α for `cmac` and `acmac`, 1/|TF| for `aecmac`, `None` for
    /// `aecmac-exact` and for an empty training set.
    pub alpha: Option<f64>,
    /// Whether every weight is finite after the fit. `false` means the learner diverged (or was
    /// given a non-finite target): model.md §5 stops the run there.
    pub finite: bool,
}

/// A CMAC learner of model.md §4: its Q-function plus the state its rule keeps between fits (the
/// "updated since initialisation" flags of the averagers, the shuffle stream).
///
/// Build it from [`ValidLearnerParams`] and the sizes of a tile-coding layout, then call
/// [`fit`](Self::fit) once per iteration of fitted Q iteration with the (fixed) training inputs
/// and the iteration's targets. Fits warm-start from the previous weights unless the parameters
/// ask for weight reset.
#[derive(Debug, Clone)]
pub struct Learner {
    params: ValidLearnerParams,
    q: QFunction,
    /// Bit i set: weight i has been updated since initialisation (A-CMAC, AE-CMAC).
    updated: Vec<u64>,
    /// The shuffle stream of [`Order::Shuffled`].
    rng: Option<ChaCha8Rng>,
    /// TF expanded and shuffled ([`Order::Shuffled`]), reused between fits.
    order: Vec<u32>,
    /// Per-feature sums and counts of the exact-mean CMAC, reused between fits.
    sums: Vec<f64>,
    counts: Vec<u32>,
}

impl Learner {
    /// A learner with all weights 0 and no weight updated yet.
    ///
    /// # Errors
    /// As [`QFunction::new`]: `n_grids` and `n_actions` at least 1, `n_features` in [1, 2³²] and
    /// a multiple of `n_actions`.
    pub fn new(params: &ValidLearnerParams, dims: Dims) -> Result<Self, CmacError> {
        let n_features = dims.n_features;
        let readout = if params.kind.is_averager() {
            Readout::Mean
        } else {
            Readout::Sum
        };
        let q = QFunction::new(dims, readout)?;
        let averager = matches!(params.kind, LearnerKind::ACmac | LearnerKind::AeCmac);
        let exact = params.kind == LearnerKind::AeCmacExact;
        // The per-weight state of the rule: flag words of the averagers, scratch of the exact mean.
        let n_flags = if averager { n_features.div_ceil(64) } else { 0 };
        let n_scratch = if exact { n_features } else { 0 };
        Ok(Self {
            params: *params,
            updated: vec![0; n_flags],
            rng: (params.order == Order::Shuffled && !exact)
                .then(|| ChaCha8Rng::seed_from_u64(params.shuffle_seed)),
            order: Vec::new(),
            sums: vec![0.0; n_scratch],
            counts: vec![0; n_scratch],
            q,
        })
    }

    /// A learner for the features of a tile-coding layout.
    ///
    /// # Errors
    /// As [`new`](Self::new) (a layout's sizes always pass).
    pub fn for_layout(
        params: &ValidLearnerParams,
        layout: &fqi_tiles::Layout,
    ) -> Result<Self, CmacError> {
        Self::new(params, Dims::of(layout))
    }

    /// The parameters the learner was built with.
    pub fn params(&self) -> &ValidLearnerParams {
        &self.params
    }

    /// The current Q-function (Q̂_N after the N-th fit).
    pub fn q_function(&self) -> &QFunction {
        &self.q
    }

    /// The current Q-function, to set initial weights (model.md §6 T1). Setting a weight does not mark
    /// it as updated: an averager's first update of it still overwrites it with the target.
    pub fn q_function_mut(&mut self) -> &mut QFunction {
        &mut self.q
    }

    /// Unwraps the Q-function.
    pub fn into_q_function(self) -> QFunction {
        self.q
    }

    /// Whether weight `i` has been updated since initialisation (always `false` for the LMS CMAC
    /// and the exact-mean CMAC, which keep no such state).
    ///
    /// # Panics
    /// If `i >= n_features` for an A-CMAC or AE-CMAC.
    pub fn is_updated(&self, i: usize) -> bool {
        if self.updated.is_empty() {
            return false;
        }
        assert!(i < self.q.n_features(), "feature index out of range");
        self.updated[i >> 6] & (1 << (i & 63)) != 0
    }

    /// Zero weights and a fresh "never updated" state, as when the learner was built. (The
    /// shuffle stream is not rewound.)
    pub fn reset(&mut self) {
        self.q.weights_mut().fill(0.0);
        self.updated.fill(0);
    }

    /// Fits the Q-function to the training set TF: the rows of `inputs` (the m active features of
    /// each transition's (s, u)) with one target each, every row presented `n_duplicates` times in
    /// the parameters' order. Starts from the current weights (warm start) unless the parameters
    /// ask for weight reset.
    ///
    /// The numbers are bit-identical to [`rules::fit`](crate::rules::fit)'s; the A-CMAC and
    /// AE-CMAC in `Sweeps` and `Consecutive` order use the transposed index that `inputs` builds
    /// on first use and keeps (see [`FeatureMatrix`]).
    ///
    /// # Errors
    /// [`CmacError::ShapeMismatch`] if `inputs.n_grids() != n_grids`, if `targets` has not one
    /// entry per row, or if there are more than 2³² − 1 rows; [`CmacError::FeatureOutOfRange`] if
    /// an index is not below `n_features`. On error the weights are unchanged.
    pub fn fit(&mut self, inputs: &FeatureMatrix, targets: &[f64]) -> Result<FitReport, CmacError> {
        self.fit_on(inputs, targets, Path::Fast)
    }

    pub(crate) fn fit_on(
        &mut self,
        inputs: &FeatureMatrix,
        targets: &[f64],
        path: Path,
    ) -> Result<FitReport, CmacError> {
        self.q.check_inputs(inputs)?;
        let n = inputs.n_rows();
        check_len("number of targets", n, targets.len())?;
        if n > u32::MAX as usize {
            return Err(CmacError::ShapeMismatch {
                what: "number of training rows (at most 2^32 - 1)",
                expected: u32::MAX as usize,
                actual: n,
            });
        }
        if self.params.weight_reset {
            self.reset();
        }
        let d = self.params.n_duplicates as usize;
        let n_patterns = n as u64 * d as u64;
        let m = self.q.n_grids();
        let idx = inputs.as_slice();

        let alpha = match self.params.kind {
            LearnerKind::AeCmacExact => {
                let w = self.q.weights_mut();
                exact_mean(w, idx, m, targets, &mut self.sums, &mut self.counts);
                None
            }
            _ if n == 0 => None,
            kind => {
                let alpha = match kind {
                    LearnerKind::AeCmac => 1.0 / n_patterns as f64,
                    _ => self.params.alpha,
                };
                self.present(kind, alpha, inputs, targets, path);
                Some(alpha)
            }
        };
        Ok(FitReport {
            n_patterns,
            alpha,
            finite: self.q.is_finite(),
        })
    }

    fn present(
        &mut self,
        kind: LearnerKind,
        alpha: f64,
        inputs: &FeatureMatrix,
        targets: &[f64],
        path: Path,
    ) {
        let d = self.params.n_duplicates as usize;
        if let Some(rng) = self.rng.as_mut() {
            shuffle_patterns(&mut self.order, targets.len(), d, rng);
        }
        let update = match kind {
            LearnerKind::Cmac => Update::Lms {
                scale: match self.params.lms_step {
                    LmsStep::PerWeight => alpha,
                    LmsStep::Normalized => alpha / self.q.n_grids() as f64,
                },
            },
            _ => Update::Averager {
                alpha,
                updated: &mut self.updated,
            },
        };
        let presentation = Presentation {
            inputs,
            targets,
            order: self.params.order,
            d,
            shuffled: &self.order,
        };
        let w = self.q.weights_mut();
        // SAFETY: `fit_on` checked that every index is below n_features = w.len() (the bit set
        // of an averager covers n_features bits), that there is one target per row and fewer
        // than 2^32 rows; the shuffled order holds row ids below targets.len().
        unsafe { dispatch::fit(presentation, update, w, path) };
    }
}

/// TF as row ids (the sweep order: rows 0..n, `d` times), shuffled by Fisher–Yates with indices
/// drawn as `u64` from `rng` (portable: the same seed gives the same order on every platform).
fn shuffle_patterns(order: &mut Vec<u32>, n: usize, d: usize, rng: &mut ChaCha8Rng) {
    order.clear();
    for _ in 0..d {
        order.extend(0..n as u32);
    }
    for i in (1..order.len()).rev() {
        let j = rng.random_range(0..=i as u64) as usize;
        order.swap(i, j);
    }
}
