//! Tree-ensemble regressors for fitted Q iteration: extremely randomized trees, totally
//! randomized trees and tree bagging (Ernst, Geurts & Wehenkel 2005; Geurts, Ernst & Wehenkel
//! 2006; Breiman 1996).
//!
//! A [`Forest`] is fitted on (inputs, targets), inputs row-major `&[f64]` with a dimension, from
//! validated parameters ([`ForestParams`] → [`ForestParams::check`] → [`ValidForestParams`]) and
//! a seed. It predicts batches ([`Forest::predict`]), gives its predictions at the training
//! inputs without a lookup ([`Forest::training_predictions`]), and recomputes its leaf values
//! from new targets with the structure kept ([`Forest::refit`]): with totally randomized trees,
//! whose structure never looks at the outputs, that makes fitted Q iteration on a fixed set of
//! transitions iterate a fixed averager, which converges (Ernst et al. 2005, §4.3 and
//! Appendix). The crate knows nothing of plants or of fitted Q iteration.
//!
//! | method ([`Method`]) | split at a node of samples S |
//! |---|---|
//! | `extra-trees` | K attributes drawn among the non-constant ones, one uniform cut point each in S's range, the best by variance reduction; stop also at a constant output |
//! | `totally-randomized` | one attribute, one uniform cut point; the outputs are never read |
//! | `tree-bagging` | the best cut over every attribute and every threshold (halfway between consecutive distinct values) by variance reduction (CART); stop also at a constant output |
//!
//! Extra-Trees and totally randomized trees grow on the whole training set (no bootstrap); tree
//! bagging grows each tree on its own bootstrap replicate (n draws with replacement, held as
//! weights). All split every node of at least n_min samples (draws, for tree bagging) and
//! predict with the mean of the outputs of a leaf; the ensemble predicts with the mean over its
//! trees.
//!
//! # Design
//!
//! A tree is a flat array of 12-byte nodes in depth-first preorder (the left child is the next
//! node; the right child's index and the tested attribute share one 32-bit link; a leaf holds
//! its value in place of the threshold, and its number, which indexes the leaves' runs of the
//! sample order that [`Forest::refit`] and [`Forest::training_predictions`] read), and growing
//! allocates nothing per node: the samples (one column per attribute, the outputs and the
//! sample indices) are partitioned between two buffer
//! sets in one pass per node, a node's rows contiguous in one and its children's in the other,
//! so every pass over a node streams through memory; the K candidate cuts are scored in one pass.
//! The trees are independent, so they are grown in parallel (rayon), each from its own ChaCha8
//! stream (the ensemble seed, stream = the tree's index), and collected in index order: the
//! forest is the same bits whatever the number of threads. Prediction copies a chunk of inputs by
//! column (in the Morton order of their attributes) and partitions them down each tree the same
//! way (a node reached by a few inputs sends them on one at a time), and sums each input's trees
//! in tree order, the same bits as the plain one-input lookup ([`Forest::predict_one`]). A
//! forest that will only be looked up can drop the sample order ([`Forest::forget_samples`]):
//! fully grown, it then holds about 24 bytes per training sample and tree. A forest fitted again
//! in place ([`Forest::fit_again`]) reuses its trees' memory, as fitted Q iteration, which
//! replaces its ensembles at every iteration, wants.
//!
//! Decisions where the papers leave a choice (also in `docs/decisions.md`):
//! - The test is x ≤ a_c and a_c = lo + u (hi − lo), u uniform in [0, 1) (a_c = lo if rounding
//!   gives hi), so both children are non-empty.
//! - The K attributes are a partial Fisher–Yates draw from the node's non-constant attributes in
//!   index order; with fewer than K non-constant attributes all of them are tried.
//! - Candidates are compared by (Σ_l y)²/|S_l| + (Σ_r y)²/|S_r|, which orders them exactly as
//!   Geurts et al.'s relative variance reduction does (see the derivation in the source); of
//!   equal scores the first drawn wins.
//! - A leaf's value is the sum of its outputs in the order growing left them, divided by their
//!   count (weighted by the draws, for tree bagging); [`Forest::refit`] sums in the same order.
//! - Tree bagging draws its replicate with `random_range(0..n)` on `u32`, its only use of the
//!   random stream; its CART scan reads the node's samples sorted by each attribute (sorted once
//!   per tree, equal values in index order, the lists partitioned stably at every split), and
//!   of equal scores the first attribute and the smallest cut win.
//!
//! # Example
//!
//! ```
//! use fqi_trees::{Forest, ForestParams};
//!
//! // y = x₀ on a grid of 100 points of [0, 1] × [0, 1].
//! let inputs: Vec<f64> = (0..100).flat_map(|i| [(i % 10) as f64 / 9.0, (i / 10) as f64 / 9.0]).collect();
//! let targets: Vec<f64> = inputs.chunks(2).map(|x| x[0]).collect();
//! let params = ForestParams::extra_trees(2).check()?;
//! let forest = Forest::fit(&params, &inputs, 2, &targets, 7)?;
//! let y = forest.predict(&[0.5, 0.5])?;
//! assert!((y[0] - 0.5).abs() < 0.1);
//! # Ok::<(), fqi_trees::TreesError>(())
//! ```
//!
//! # References
//! - D. Ernst, P. Geurts, L. Wehenkel, "Tree-Based Batch Mode Reinforcement Learning", JMLR 6
//!   (2005) 503–556: fitted Q iteration with tree ensembles, §4 (the tree methods), §5.3 (the car
//!   on the hill).
//! - P. Geurts, D. Ernst, L. Wehenkel, "Extremely randomized trees", Machine Learning 63 (2006)
//!   3–42: the Extra-Trees algorithm, Table 1, and its score.

#![deny(unsafe_code)]
#![deny(missing_docs)]

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod cart;
mod error;
mod forest;
mod lookup;
mod node;
mod params;
mod partition;
mod split;
mod tree;

pub use error::TreesError;
pub use forest::{Forest, Leaves};
pub use params::{ForestParams, Method, ValidForestParams};

// The README's example, compiled and run with the doctests (never built otherwise).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
