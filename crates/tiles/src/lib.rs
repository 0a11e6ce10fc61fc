//! Tile coding (CMAC layouts) over continuous state boxes with discrete actions.
//!
//! A [`Layout`] lays `n_grids` regular grids over a d-dimensional box, each shifted against the
//! others, and gives every discrete action its own cell (model.md §3). An input (state, action)
//! activates exactly one feature per grid: `n_grids` binary features, which is what the CMAC
//! learners of `fqi-cmac` sum or average.
//!
//! - [`LayoutParams`] (unchecked, serde) with [`DimensionParams`] per dimension and [`Offsets`];
//!   [`LayoutParams::check`] validates them into a [`Layout`] or an [`Error`] that names the
//!   field, the allowed range and the value. The paper's layouts are
//!   [`LayoutParams::mountain_car`] (2,420 features) and [`LayoutParams::acrobot`] (726,000).
//! - [`Layout::encode_base`] writes the `n_grids` base features of a state (those of action 0)
//!   into a caller's buffer; the features of action a are `base + a`, because the features of
//!   all actions of one (grid, cell) are adjacent in the index. [`Layout::encode`] adds the
//!   action, [`Layout::features`] is a non-allocating iterator, and
//!   [`Layout::encode_batch`] / [`Layout::encode_base_batch`] turn a whole transition set into a
//!   flat n × `n_grids` index matrix at once.
//!
//! # Cells
//! Along dimension j with resolution n and bounds [lo, hi], the cell width is
//! w = (hi − lo)/n and grid k is shifted by o_kj = u_kj · w with u_kj ∈ [0, 1)
//! ([`Offsets`]; by default u_kj = frac(k · δ_j / n_grids) with δ the first d odd integers
//! coprime with `n_grids`, [`default_displacement`]). The cell index is
//! c = floor((x − lo + o_kj)/w): a floor, never a truncation toward zero, so negative
//! coordinates land where they should. A non-wrapping dimension clamps x into [lo, hi] first and
//! has n + 1 cells (0 ..= n); a wrapping dimension takes c mod n and has n cells.
//!
//! # Design
//! The layout is computed once, at construction: strides, inverse cell widths (encoding
//! multiplies, never divides) and the offsets as exact fractions u_kj = m_kj / Q of a cell width
//! (Q = `n_grids` for the displacement, uniform and explicit offsets; Q = 2³⁰ for random ones).
//! Encoding a state then costs one floating-point position t = (x − lo)/w per dimension, split
//! into q = ⌊t⌋ and r = ⌊frac(t) · Q⌋; the cell of grid k is q + [m_kj + r ≥ Q], integer work
//! that the encoder does for four grids at a time in vector registers. This is exact where a
//! per-grid ⌊t + u_kj⌋ in floating point would round, and it is a pure function of the state:
//! allocation-free, and independent of which states were encoded before.
//!
//! Wrong buffer or state lengths and out-of-range actions are programming errors and panic (each
//! method says when under `# Panics`); there are no `try_` variants. Invalid parameters, which
//! are user input, are errors of [`LayoutParams::check`], also when a layout is deserialised.
//!
//! Optional hashing ([`LayoutParams::hash_table_size`], off by default) gives each grid its own
//! block of the table and hashes the cells of the grid into it, so that every input still
//! activates exactly `n_grids` distinct features (the condition of the paper's Theorem 1) and
//! the actions of a cell stay adjacent; only cells of the same grid can collide.
//!
//! # Example
//! ```
//! use fqi_tiles::{DimensionParams, LayoutParams};
//!
//! # fn main() -> Result<(), fqi_tiles::Error> {
//! // The paper's mountain-car layout: 10 grids of resolution 10 over x and ẋ, 2 actions.
//! let params = LayoutParams::new(
//!     10,
//!     vec![DimensionParams::bounded(-2.0, 2.0, 10), DimensionParams::bounded(-5.0, 5.0, 10)],
//!     2,
//! );
//! let layout = params.check()?;
//! assert_eq!(layout.n_features(), 10 * 11 * 11 * 2);
//!
//! let mut base = vec![0; layout.n_grids()];
//! layout.encode_base(&[-0.5, 0.3], &mut base);
//! let mut features = vec![0; layout.n_grids()];
//! layout.encode(&[-0.5, 0.3], 1, &mut features);
//! for (b, f) in base.iter().zip(&features) {
//!     assert_eq!(*f, *b + 1); // the actions of one (grid, cell) are adjacent
//!     assert!((*f as usize) < layout.n_features());
//! }
//! assert!(layout.features(&[-0.5, 0.3], 1).eq(features.iter().copied()));
//!
//! // Bad parameters are errors that name the field.
//! let bad = LayoutParams::new(0, params.dims.clone(), 2).check().unwrap_err();
//! assert_eq!(bad.to_string(), "n_grids should be at least 1, but is 0");
//! # Ok(())
//! # }
//! ```
//!
//! # References
//! - J. S. Albus, "A new approach to manipulator control: the cerebellar model articulation
//!   controller (CMAC)", *Journal of Dynamic Systems, Measurement, and Control* 97(3), 1975.
//! - W. T. Miller and F. H. Glanz, *UNH_CMAC version 2.1: The University of New Hampshire
//!   implementation of the Cerebellar Model Arithmetic Computer*, 1996 (the displacement vector).
//! - R. S. Sutton and A. G. Barto, *Reinforcement Learning: An Introduction*, 2nd ed., 2018,
//!   §9.5.4 (tile coding, asymmetric offsets).
//! - S. Timmer and M. Riedmiller, "Fitted Q Iteration with CMACs", ADPRL 2007, §III (the layouts).

#![forbid(unsafe_code)]

mod error;
mod layout;
mod params;

pub use crate::error::Error;
pub use crate::layout::{Features, Layout, splitmix64};
pub use crate::params::{
    DimensionParams, LayoutParams, MAX_RESOLUTION, Offsets, default_displacement,
};

// The README's example, compiled and run with the doctests (never built otherwise).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
