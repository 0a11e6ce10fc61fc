//! The two seams between the algorithm and its parts: a state encoder (tile coding) and a
//! learner on feature indices. The loop in [`crate::run`] is written against these, and the
//! workspace's `fqi-tiles` layout and `fqi-cmac` learners implement them in this module.

/// Turns a state into the base indices of its active features (the features of action 0); the
/// features of action `a` are `base + a` (docs/ARCHITECTURE.md, the feature index contract).
pub(crate) trait Encoder: Sync {
    /// Active features per input (the number of grids m).
    fn n_grids(&self) -> usize;
    /// Writes the `n_grids` base indices of `state` into `out`.
    fn encode_base(&self, state: &[f64], out: &mut [u32]);
}

/// A learner on precomputed feature indices: `features` and `next_bases` are row-major matrices
/// with `n_grids` columns.
pub(crate) trait Learner {
    /// Fits Q̂_N to the training set built from the distinct transitions' `features` and
    /// `targets` (duplication, presentation order and weight reset are the learner's).
    fn fit(&mut self, features: &[u32], targets: &[f64]);
    /// Q̂ of every row of `features`.
    fn values(&self, features: &[u32], out: &mut [f64]);
    /// max_u Q̂(s′, u) of every row of `next_bases`.
    fn max_values(&self, next_bases: &[u32], out: &mut [f64]);
    /// Q̂(s, u) of every action u of one state given its base indices.
    fn state_values(&self, bases: &[u32], out: &mut [f64]);
}
