//! The crate's one error type.

use thiserror::Error;

/// Why a [`LayoutParams`](crate::LayoutParams) was rejected by
/// [`check`](crate::LayoutParams::check).
///
/// Every message names the field, the allowed range and the value seen. Dimensions are counted
/// from 0, in the order of [`LayoutParams::dims`](crate::LayoutParams::dims).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// `n_grids` is 0.
    #[error("n_grids should be at least 1, but is {n_grids}")]
    NGrids {
        /// The value seen.
        n_grids: usize,
    },
    /// `n_actions` is 0.
    #[error("n_actions should be at least 1, but is {n_actions}")]
    NActions {
        /// The value seen.
        n_actions: usize,
    },
    /// The box has no dimension.
    #[error("dims should hold at least 1 dimension, but holds 0")]
    NoDimensions,
    /// A resolution is 0 or too large for `u32` cell indices.
    #[error("resolution of dimension {dimension} should be in [1, {max}], but is {resolution}")]
    Resolution {
        /// The dimension.
        dimension: usize,
        /// The largest allowed resolution.
        max: u32,
        /// The value seen.
        resolution: u32,
    },
    /// A bound is NaN or infinite.
    #[error("{bound} of dimension {dimension} should be finite, but is {value}")]
    NonFiniteBound {
        /// The dimension.
        dimension: usize,
        /// `"lo"` or `"hi"`.
        bound: &'static str,
        /// The value seen.
        value: f64,
    },
    /// `lo ≥ hi`.
    #[error("lo of dimension {dimension} should be below hi ({hi}), but is {lo}")]
    EmptyInterval {
        /// The dimension.
        dimension: usize,
        /// The lower bound seen.
        lo: f64,
        /// The upper bound seen.
        hi: f64,
    },
    /// The cell width `(hi − lo) / resolution` overflows or underflows.
    #[error(
        "cell width (hi - lo) / resolution of dimension {dimension} should be finite and \
         positive with a finite inverse, but is {width}"
    )]
    CellWidth {
        /// The dimension.
        dimension: usize,
        /// The width computed.
        width: f64,
    },
    /// An explicit displacement vector does not have one entry per dimension.
    #[error(
        "displacement vector should have {expected} entries (one per dimension), but has {found}"
    )]
    DisplacementLength {
        /// The number of dimensions.
        expected: usize,
        /// The length seen.
        found: usize,
    },
    /// The hash table cannot give every grid at least one cell for every action, or is too large
    /// for `u32` indices.
    #[error(
        "hash_table_size should be in [{min}, {max}] (at least n_grids × n_actions), but is {hash_table_size}"
    )]
    HashTableSize {
        /// `n_grids × n_actions`.
        min: u128,
        /// The largest table (`u32::MAX`).
        max: u32,
        /// The value seen.
        hash_table_size: usize,
    },
    /// Without hashing, the features do not fit `u32` indices.
    #[error(
        "n_features should be at most {max} (indices are u32; enable hashing for larger \
         layouts), but is {n_features}"
    )]
    TooManyFeatures {
        /// The largest number of features (`u32::MAX`).
        max: u32,
        /// The number of features the layout would have (saturated at `u128::MAX`).
        n_features: u128,
    },
}
