//! CMAC learners for fitted Q iteration: the LMS CMAC, the averager A-CMAC, the AE-CMAC and an
//! exact-mean CMAC (model.md §4).
//!
//! A tile-coded Q-function ([`QFunction`]) holds one f64 weight per feature, all 0 at first. An
//! input x = (s, u) activates m = `n_grids` features A(x); the learners differ in how they read
//! and update those weights (the module [`rules`] writes each rule as the paper's equation reads;
//! it is the reference that the fast passes are held to, bit for bit):
//!
//! | learner ([`LearnerKind`]) | Q̂(x) | update per training pattern (x, y) |
//! |---|---|---|
//! | `cmac` | Σ_{i∈A(x)} w_i | e = y − Q̂(x) once, then w_i += α e (rule (2); or α e / m) |
//! | `acmac` | (1/m) Σ w_i | w_i = y on its first update since initialisation, else (1 − α) w_i + α y (rule (4)) |
//! | `aecmac` | (1/m) Σ w_i | the A-CMAC rule with α = 1/\|TF\|, \|TF\| = n_duplicates × transitions |
//! | `aecmac-exact` | (1/m) Σ w_i | w_i = mean of the targets of all patterns activating i (untouched weights keep their value) |
//!
//! The principal types: [`LearnerParams`] (unchecked, serde) → [`ValidLearnerParams`] via
//! [`LearnerParams::check`] → [`Learner`] (sized by named [`Dims`]), whose [`fit`](Learner::fit)
//! takes the training inputs as a [`FeatureMatrix`] (n × m `u32` feature indices, row-major) plus
//! one target per row. The
//! [`QFunction`] view answers single queries (value, values of all actions from base indices,
//! greedy action) and runs the batched passes of the fitted Q iteration loop
//! ([`values`](QFunction::values), [`max_values`](QFunction::max_values),
//! [`targets`](QFunction::targets), and [`targets_and_values`](QFunction::targets_and_values),
//! which gives the next targets and the values of the training inputs in one pass, with the
//! [`RowLinks`] of the transition set).
//!
//! # Design
//!
//! The learners see feature indices and targets, never states or plants. The inference loop's
//! inputs never change between iterations, so fitted Q iteration encodes its transition set once
//! and every iteration is two passes over flat index arrays. The passes run without bounds
//! checks, which is safe because a [`FeatureMatrix`] records its largest index when it is built
//! and every pass compares it with the number of weights once. One private dispatch point
//! chooses the fast paths (row by row, with prefetch in shuffled fits only; the LMS fit on a
//! dense copy of the weights the rows touch, renumbered by first activation; the averagers in
//! `Sweeps` and `Consecutive` order weight by weight over a transposed index that the matrix
//! keeps; the targets and values fused over the [`RowLinks`] of episode data); no speed switch
//! is part of the API. Every fast path does the arithmetic of model.md §4.9 in the order of the
//! rules of [`rules`], so the results are bit-identical (tested), and a fit reports whether
//! every weight is still finite ([`FitReport::finite`]).
//!
//! # Example
//!
//! ```
//! use fqi_cmac::{Dims, FeatureMatrix, Learner, LearnerParams};
//!
//! # fn main() -> Result<(), fqi_cmac::CmacError> {
//! // Two grids, two actions, 8 features: base indices are multiples of 2, action a adds a.
//! let params = LearnerParams { alpha: 0.5, n_duplicates: 2, ..LearnerParams::acmac() }.check()?;
//! let dims = Dims { n_features: 8, n_grids: 2, n_actions: 2 };
//! let mut learner = Learner::new(&params, dims)?;
//!
//! // Three transitions: the active features of their (state, action) inputs, and their targets.
//! let inputs = FeatureMatrix::from_vec(vec![0, 4, 1, 5, 2, 6], 2)?;
//! let report = learner.fit(&inputs, &[-1.0, -3.0, 2.0])?;
//! assert!(report.finite);
//!
//! let q = learner.q_function();
//! // Features 0 and 4 were set to -1 by their first update and then kept -1.
//! assert_eq!(q.value(&[0, 4]), -1.0);
//! // The state with bases [0, 4]: action 0 is worth -1, action 1 -3; the greedy action is 0.
//! let mut values = [0.0; 2];
//! q.action_values(&[0, 4], &mut values);
//! assert_eq!(values, [-1.0, -3.0]);
//! assert_eq!(q.greedy_action(&[0, 4]), 0);
//!
//! // The target pass for next states with these bases: y = r + γ max_a Q̂(s′, a).
//! let next_bases = FeatureMatrix::from_vec(vec![0, 4, 2, 6], 2)?;
//! let mut y = [0.0; 2];
//! q.targets(&next_bases, &[-1.0, 0.0], &[false, true], 0.5, &mut y)?;
//! assert_eq!(y, [-1.5, 0.0]);
//! # Ok(())
//! # }
//! ```
//!
//! # References
//!
//! - T. Timmer and M. Riedmiller, "Fitted Q Iteration with CMACs", IEEE ADPRL 2007, §III-A (the
//!   CMAC and rule (2)), §III-B (the A-CMAC, rule (4), Theorem 1), §III-C (weighted versus equally
//!   weighted averages, α = 1/|TF|).
//! - J. S. Albus, "A new approach to manipulator control: the cerebellar model articulation
//!   controller (CMAC)", J. Dynamic Systems, Measurement and Control 97(3), 1975.
//! - G. J. Gordon, "Stable function approximation in dynamic programming", ICML 1995 (averagers
//!   and exaggerators).

pub mod rules;

mod compact;
mod dispatch;
mod error;
mod features;
mod file;
mod fused;
mod learner;
mod params;
mod qfunction;
mod rows;
mod transposed;

pub use error::CmacError;
pub use features::FeatureMatrix;
pub use file::{decode_q_function, encode_q_function, load_q_function, save_q_function};
pub use learner::{FitReport, Learner};
pub use params::{LearnerKind, LearnerParams, LmsStep, Order, ValidLearnerParams};
pub use qfunction::{
    Dims, QFunction, Readout, RowLinks, greedy_action_of, greedy_action_random_ties_of,
};

// The README's example, compiled and run with the doctests (never built otherwise).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
