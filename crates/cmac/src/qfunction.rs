//! The Q-function view: weights plus how an input reads them.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::dispatch;
use crate::error::{at_least_one, check_len, invalid};
use crate::fused::{self, Linked, UNLINKED};
use crate::rules::eq::{Bellman, Weights, sum_offset};
use crate::{CmacError, FeatureMatrix};

/// The sizes of a tile-coded Q-function, by name: how many weights, how many features an input
/// activates, and how many actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Dims {
    /// The number of features (weights): in [1, 2³²] and a multiple of `n_actions`.
    pub n_features: usize,
    /// The number of features an input activates, m (one per grid): at least 1.
    pub n_grids: usize,
    /// The number of discrete actions: at least 1.
    pub n_actions: usize,
}

impl Dims {
    /// The sizes of a tile-coding layout's features.
    pub fn of(layout: &fqi_tiles::Layout) -> Self {
        Self {
            n_features: layout.n_features(),
            n_grids: layout.n_grids(),
            n_actions: layout.n_actions(),
        }
    }
}

/// How a Q-function reads its active weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Readout {
    /// Q̂(x) = Σ_{i∈A(x)} w_i (the LMS CMAC).
    Sum,
    /// Q̂(x) = (1/m) Σ_{i∈A(x)} w_i (the averagers, the paper's (6)).
    Mean,
}

/// A tile-coded Q-function: `n_features` f64 weights (all 0 when built, so Q̂₀ = 0), read by inputs
/// that activate `n_grids` features each, over `n_actions` discrete actions.
///
/// Feature layout (the `fqi-tiles` contract): the features of action a of a state are its base
/// indices + a, so all actions of one (grid, cell) are adjacent in memory and the values of all
/// actions of a state come from `n_grids` short runs of adjacent weights.
///
/// Single-input methods ([`value`](Self::value), [`action_values`](Self::action_values), the greedy
/// actions) index the weights directly and panic on an out-of-range index, as slice indexing does;
/// the batched passes take a [`FeatureMatrix`], check its bounds once in O(1) and return an error
/// instead.
///
/// # Serde
/// Serialized as its fields; deserializing validates them as [`from_weights`](Self::from_weights)
/// does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "QFunctionData")]
pub struct QFunction {
    weights: Vec<f64>,
    n_grids: usize,
    n_actions: usize,
    readout: Readout,
}

/// The serialized fields of a [`QFunction`], before validation.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct QFunctionData {
    weights: Vec<f64>,
    n_grids: usize,
    n_actions: usize,
    readout: Readout,
}

impl TryFrom<QFunctionData> for QFunction {
    type Error = CmacError;

    fn try_from(d: QFunctionData) -> Result<Self, CmacError> {
        let dims = Dims {
            n_features: d.weights.len(),
            n_grids: d.n_grids,
            n_actions: d.n_actions,
        };
        Self::from_weights(d.weights, dims, d.readout)
    }
}

impl QFunction {
    /// A Q-function with all weights 0.
    ///
    /// # Errors
    /// [`CmacError::InvalidParameter`] if `n_grids` or `n_actions` is 0, or if `n_features` is 0,
    /// above 2³² (indices are `u32`) or not a multiple of `n_actions` (the tiles layout).
    pub fn new(dims: Dims, readout: Readout) -> Result<Self, CmacError> {
        if dims.n_features as u64 > MAX_FEATURES {
            return Err(invalid_features(dims.n_features));
        }
        let weights = vec![0.0; dims.n_features];
        Self::from_weights(weights, dims, readout)
    }

    /// A Q-function with the given weights, one per feature of `dims`.
    ///
    /// # Errors
    /// As [`new`](Self::new); [`CmacError::ShapeMismatch`] if `weights.len()` is not
    /// `dims.n_features`.
    pub fn from_weights(
        weights: Vec<f64>,
        dims: Dims,
        readout: Readout,
    ) -> Result<Self, CmacError> {
        let n_features = dims.n_features;
        check_len("number of weights (n_features)", n_features, weights.len())?;
        at_least_one("n_grids", dims.n_grids)?;
        at_least_one("n_actions", dims.n_actions)?;
        let n = weights.len();
        if n == 0 || n as u64 > MAX_FEATURES || !n.is_multiple_of(dims.n_actions) {
            return Err(invalid_features(n));
        }
        Ok(Self {
            weights,
            n_grids: dims.n_grids,
            n_actions: dims.n_actions,
            readout,
        })
    }

    /// The weights, one per feature.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The weights, to set initial values (e.g. to test that two starts meet, model.md §6 T1).
    pub fn weights_mut(&mut self) -> &mut [f64] {
        &mut self.weights
    }

    /// The number of features (weights).
    pub fn n_features(&self) -> usize {
        self.weights.len()
    }

    /// The number of features an input activates, m.
    pub fn n_grids(&self) -> usize {
        self.n_grids
    }

    /// The number of discrete actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// How inputs read the weights.
    pub fn readout(&self) -> Readout {
        self.readout
    }

    /// Checks that a tile-coding layout's features are this Q-function's.
    ///
    /// # Errors
    /// [`CmacError::ShapeMismatch`] if the layout has another number of features, grids or
    /// actions.
    pub fn check_layout(&self, layout: &fqi_tiles::Layout) -> Result<(), CmacError> {
        check_len(
            "n_features of the layout",
            self.n_features(),
            layout.n_features(),
        )?;
        check_len("n_grids of the layout", self.n_grids, layout.n_grids())?;
        check_len(
            "n_actions of the layout",
            self.n_actions,
            layout.n_actions(),
        )
    }

    /// Whether every weight is finite. A learner that diverged has an infinite or NaN weight.
    pub fn is_finite(&self) -> bool {
        self.weights.iter().all(|w| w.is_finite())
    }

    fn divisor(&self) -> Option<f64> {
        (self.readout == Readout::Mean).then_some(self.n_grids as f64)
    }

    /// The weights and how a pass reads them.
    pub(crate) fn reader(&self) -> Weights<'_> {
        Weights {
            w: &self.weights,
            m: self.n_grids,
            n_actions: self.n_actions,
            divisor: self.divisor(),
        }
    }

    /// Q̂(x) of one input from its m active features.
    ///
    /// # Panics
    /// If `features.len() != n_grids` or an index is not below `n_features`.
    pub fn value(&self, features: &[u32]) -> f64 {
        assert_eq!(
            features.len(),
            self.n_grids,
            "an input has n_grids features"
        );
        self.reader()
            .read(crate::rules::sum(&self.weights, features))
    }

    /// The values of all actions of a state from its base indices: `out[a]` = Q̂(s, a), whose
    /// features are `bases[k] + a`.
    ///
    /// # Panics
    /// If `bases.len() != n_grids`, `out.len() != n_actions` or a base + a is not below
    /// `n_features`.
    pub fn action_values(&self, bases: &[u32], out: &mut [f64]) {
        self.assert_bases(bases);
        assert_eq!(out.len(), self.n_actions, "one value per action");
        for (a, o) in out.iter_mut().enumerate() {
            *o = self.action_value(bases, a);
        }
    }

    fn assert_bases(&self, bases: &[u32]) {
        let m = self.n_grids;
        assert_eq!(bases.len(), m, "a state has n_grids base indices");
    }

    fn action_value(&self, bases: &[u32], a: usize) -> f64 {
        self.reader().read(sum_offset(&self.weights, bases, a))
    }

    /// The greedy action of a state, ties broken towards the lowest action index (the rule of the
    /// evaluation episodes, model.md §5). NaN values are never preferred; if every value is NaN the
    /// result is action 0.
    ///
    /// # Panics
    /// As [`action_values`](Self::action_values).
    pub fn greedy_action(&self, bases: &[u32]) -> usize {
        self.assert_bases(bases);
        greedy_action_of(self.n_actions, |a| self.action_value(bases, a))
    }

    /// The greedy action of a state, ties broken uniformly at random (the rule of exploration,
    /// model.md §5). Draws one number from `rng` only when two or more actions tie; NaN values are
    /// never preferred, and if every value is NaN all actions tie.
    ///
    /// # Panics
    /// As [`action_values`](Self::action_values).
    pub fn greedy_action_random_ties<R: Rng + ?Sized>(&self, bases: &[u32], rng: &mut R) -> usize {
        self.assert_bases(bases);
        greedy_action_random_ties_of(self.n_actions, |a| self.action_value(bases, a), rng)
    }

    /// Checks that `m` has `n_grids` indices per row and that its largest index plus `extra` is
    /// below `n_features` (`what` names the matrix's grids in the error).
    fn check_matrix(
        &self,
        m: &FeatureMatrix,
        what: &'static str,
        extra: u64,
    ) -> Result<(), CmacError> {
        check_len(what, self.n_grids, m.n_grids())?;
        if let Some(top) = m.max_index().map(|max| u64::from(max) + extra)
            && top >= self.weights.len() as u64
        {
            return Err(CmacError::FeatureOutOfRange {
                index: top,
                n_features: self.weights.len(),
            });
        }
        Ok(())
    }

    pub(crate) fn check_inputs(&self, m: &FeatureMatrix) -> Result<(), CmacError> {
        self.check_matrix(m, "n_grids of the feature matrix", 0)
    }

    fn check_bases(&self, m: &FeatureMatrix) -> Result<(), CmacError> {
        self.check_matrix(m, "n_grids of the base matrix", self.n_actions as u64 - 1)
    }

    /// The batched value pass: `out[l]` = Q̂(x_l) for every row of `features` (e.g. the training
    /// inputs, for the Bellman residual). The numbers are those of [`value`](Self::value) on
    /// each row.
    ///
    /// # Errors
    /// [`CmacError::ShapeMismatch`] if `features.n_grids() != n_grids` or `out` has not one slot
    /// per row; [`CmacError::FeatureOutOfRange`] if an index is not below `n_features`.
    pub fn values(&self, features: &FeatureMatrix, out: &mut [f64]) -> Result<(), CmacError> {
        self.check_value_inputs(features, out)?;
        // SAFETY: the checks above establish the kernel's precondition.
        unsafe { dispatch::values(self.reader(), features.as_slice(), out) };
        Ok(())
    }

    /// The batched max pass: `out[l]` = max_a Q̂(s′_l, a) for every row of base indices
    /// `next_bases`. A NaN action value makes the max NaN, so that divergence stays visible.
    ///
    /// # Errors
    /// [`CmacError::ShapeMismatch`] if `next_bases.n_grids() != n_grids` or `out` has not one
    /// slot per row; [`CmacError::FeatureOutOfRange`] if a base + n_actions − 1 is not below
    /// `n_features`.
    pub fn max_values(&self, next_bases: &FeatureMatrix, out: &mut [f64]) -> Result<(), CmacError> {
        self.check_base_inputs(next_bases, out)?;
        // SAFETY: the checks above establish the kernel's precondition.
        unsafe { dispatch::targets(self.reader(), next_bases.as_slice(), None, out) };
        Ok(())
    }

    /// The batched greedy pass: `out[l]` = the greedy action of the state with base indices
    /// `bases.row(l)`, ties towards the lowest index (as [`greedy_action`](Self::greedy_action));
    /// e.g. for many evaluation episodes stepped together.
    ///
    /// # Errors
    /// As [`max_values`](Self::max_values).
    pub fn greedy_actions(&self, bases: &FeatureMatrix, out: &mut [u32]) -> Result<(), CmacError> {
        self.check_bases(bases)?;
        check_len("length of out", bases.n_rows(), out.len())?;
        let (m, idx) = (self.n_grids, bases.as_slice());
        for (l, o) in out.iter_mut().enumerate() {
            *o = self.greedy_action(&idx[l * m..(l + 1) * m]) as u32;
        }
        Ok(())
    }

    /// The fused target pass of fitted Q iteration: `out[l]` = `rewards[l]` if `terminal[l]`,
    /// else `rewards[l] + discount · max_a Q̂(s′_l, a)` (a terminal row reads no weights).
    ///
    /// # Errors
    /// [`CmacError::InvalidParameter`] if `discount` is not in [0, 1]; otherwise as
    /// [`max_values`](Self::max_values), and [`CmacError::ShapeMismatch`] if `rewards` or
    /// `terminal` has not one entry per row.
    pub fn targets(
        &self,
        next_bases: &FeatureMatrix,
        rewards: &[f64],
        terminal: &[bool],
        discount: f64,
        out: &mut [f64],
    ) -> Result<(), CmacError> {
        let bellman = self.check_target_inputs(next_bases, rewards, terminal, discount, out)?;
        let bases = next_bases.as_slice();
        // SAFETY: the checks above establish the kernel's precondition.
        unsafe { dispatch::targets(self.reader(), bases, Some(bellman), out) };
        Ok(())
    }

    /// The target pass and the value pass of fitted Q iteration in one pass over the weights:
    /// `targets` as [`targets`](Self::targets) gives them (`rewards[l]` if `terminal[l]`, else
    /// `rewards[l] + discount · max_a Q̂(s′_l, a)`) and `values[l]` = Q̂(x_l) as
    /// [`values`](Self::values) gives it for the rows of `features`, bit for bit.
    ///
    /// Where `links` records that row l's features are row l − 1's next-state bases plus an
    /// action a (episode data: x_l = (s′_{l−1}, a_l)), Q̂(x_l) is the sum of action a that the
    /// target pass of row l − 1 computes anyway, with the same terms in the same order; the other
    /// rows (episode starts) read their own features. After a fit this gives the values of the
    /// Bellman residual and the next iteration's targets for about the cost of the targets alone.
    ///
    /// # Errors
    /// As [`targets`](Self::targets) and [`values`](Self::values) (the same checks on `features`
    /// and `values`), and [`CmacError::ShapeMismatch`] if `links` was not built for matrices of
    /// this shape and this number of actions (its rows, grids or actions differ).
    #[allow(clippy::too_many_arguments)]
    pub fn targets_and_values(
        &self,
        features: &FeatureMatrix,
        next_bases: &FeatureMatrix,
        links: &RowLinks,
        rewards: &[f64],
        terminal: &[bool],
        discount: f64,
        targets: &mut [f64],
        values: &mut [f64],
    ) -> Result<(), CmacError> {
        let bellman = self.check_target_inputs(next_bases, rewards, terminal, discount, targets)?;
        self.check_inputs(features)?;
        let n = next_bases.n_rows();
        check_len("number of feature rows", n, features.n_rows())?;
        check_len("length of values", n, values.len())?;
        check_len("number of rows of the links", n, links.len())?;
        check_len("n_grids of the links", self.n_grids, links.n_grids)?;
        check_len("n_actions of the links", self.n_actions, links.n_actions)?;
        let rows = Linked {
            bases: next_bases.as_slice(),
            features: features.as_slice(),
            links: &links.links,
        };
        // SAFETY: the checks above establish the kernel's precondition.
        unsafe { dispatch::targets_and_values(self.reader(), rows, bellman, targets, values) };
        Ok(())
    }

    /// The checks of a target pass; its Bellman inputs.
    pub(crate) fn check_target_inputs<'a>(
        &self,
        next_bases: &FeatureMatrix,
        rewards: &'a [f64],
        terminal: &'a [bool],
        discount: f64,
        out: &[f64],
    ) -> Result<Bellman<'a>, CmacError> {
        if !(0.0..=1.0).contains(&discount) {
            return Err(invalid("discount", "in [0, 1]", discount));
        }
        self.check_bases(next_bases)?;
        let n = next_bases.n_rows();
        check_len("number of rewards", n, rewards.len())?;
        check_len("number of terminal flags", n, terminal.len())?;
        check_len("length of out", n, out.len())?;
        Ok(Bellman {
            rewards,
            terminal,
            discount,
        })
    }

    pub(crate) fn check_value_inputs(
        &self,
        features: &FeatureMatrix,
        out: &[f64],
    ) -> Result<(), CmacError> {
        self.check_inputs(features)?;
        check_len("length of out", features.n_rows(), out.len())
    }

    pub(crate) fn check_base_inputs(
        &self,
        next_bases: &FeatureMatrix,
        out: &[f64],
    ) -> Result<(), CmacError> {
        self.check_bases(next_bases)?;
        check_len("length of out", next_bases.n_rows(), out.len())
    }
}

/// Which rows of a transition set continue the row before them, for
/// [`QFunction::targets_and_values`]: row l ≥ 1 is linked, with action a, if its m active
/// features are exactly row l − 1's next-state base indices plus a (a < `n_actions`), grid by
/// grid. In episode data that holds for every transition but an episode's first (x_l = (s′_{l−1},
/// a_l)); the links are computed from the indices themselves, never assumed from the episodes.
///
/// Built from the two matrices in one pass over their indices (O(n·m) comparisons, no weights);
/// rebuild it when the matrices grow.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RowLinks {
    links: Vec<u32>,
    n_grids: usize,
    n_actions: usize,
}

impl RowLinks {
    /// The links of the rows of `features` (the active features of each (s_l, u_l)) to the rows
    /// of `next_bases` (the base indices of each s′_l) for `n_actions` actions.
    ///
    /// # Errors
    /// [`CmacError::InvalidParameter`] if `n_actions` is 0; [`CmacError::ShapeMismatch`] if the
    /// matrices differ in their number of grids or rows.
    pub fn new(
        features: &FeatureMatrix,
        next_bases: &FeatureMatrix,
        n_actions: usize,
    ) -> Result<Self, CmacError> {
        at_least_one("n_actions", n_actions)?;
        let m = features.n_grids();
        check_len("n_grids of the base matrix", m, next_bases.n_grids())?;
        check_len(
            "number of rows of the base matrix",
            features.n_rows(),
            next_bases.n_rows(),
        )?;
        let mut links = Vec::with_capacity(features.n_rows());
        fused::links(
            features.as_slice(),
            next_bases.as_slice(),
            m,
            n_actions,
            &mut links,
        );
        Ok(Self {
            links,
            n_grids: m,
            n_actions,
        })
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.links.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.links.is_empty()
    }

    /// The action that links row `l` to row `l − 1`, or `None` if row `l` is not linked (or
    /// out of range).
    pub fn action(&self, l: usize) -> Option<usize> {
        let a = *self.links.get(l)?;
        (a != UNLINKED).then_some(a as usize)
    }

    /// The number of linked rows.
    pub fn n_linked(&self) -> usize {
        self.links.iter().filter(|&&a| a != UNLINKED).count()
    }
}

/// The greedy action among `n_actions` actions whose values `value` reads, ties broken towards
/// the lowest action index (the rule of [`QFunction::greedy_action`]): a NaN value is never
/// preferred, and if every value is NaN the result is action 0.
pub fn greedy_action_of(n_actions: usize, value: impl Fn(usize) -> f64) -> usize {
    let (mut best, mut best_value) = (0, f64::NEG_INFINITY);
    for a in 0..n_actions {
        let v = value(a);
        if v > best_value {
            (best, best_value) = (a, v);
        }
    }
    best
}

/// The greedy action among `n_actions` actions whose values `value` reads, ties broken uniformly
/// at random (the rule of [`QFunction::greedy_action_random_ties`]): one draw from `rng` only when
/// two or more actions tie; a NaN value is never preferred, and if every value is NaN all actions
/// tie. `value` must be pure: the second pass over the actions sees the values of the first.
pub fn greedy_action_random_ties_of<R: Rng + ?Sized>(
    n_actions: usize,
    value: impl Fn(usize) -> f64,
    rng: &mut R,
) -> usize {
    let (mut best_value, mut first, mut n_ties) = (f64::NEG_INFINITY, 0, 0usize);
    for a in 0..n_actions {
        let v = value(a);
        if v > best_value {
            (best_value, first, n_ties) = (v, a, 1);
        } else if v == best_value || (v.is_nan() && best_value == f64::NEG_INFINITY) {
            n_ties += 1;
        }
    }
    if n_ties <= 1 {
        return first;
    }
    let pick = rng.random_range(0..n_ties);
    let tied = |v: f64| v == best_value || (v.is_nan() && best_value == f64::NEG_INFINITY);
    (0..n_actions)
        .filter(|&a| tied(value(a)))
        .nth(pick)
        .unwrap_or(first)
}

/// Indices are `u32`, so at most 2³² features.
const MAX_FEATURES: u64 = 1 << 32;

fn invalid_features(n: usize) -> CmacError {
    invalid("n_features", "in [1, 2^32] and a multiple of n_actions", n)
}
