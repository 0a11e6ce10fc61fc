//! Row-major matrices of feature indices, validated once.

use std::sync::OnceLock;

use crate::CmacError;
use crate::compact::Compact;
use crate::error::at_least_one;
use crate::transposed::Transposed;

/// A row-major `n_rows × n_grids` matrix of `u32` feature indices: one row per transition, holding
/// either the m = `n_grids` active features of an input (s, u) or the `n_grids` base indices of a
/// state (the features of action 0; action a's features are base + a).
///
/// The matrix records its largest entry when it is built or extended, so that every pass over it
/// checks its bounds against a Q-function in O(1) and then runs without per-access bounds checks.
///
/// An A-CMAC or AE-CMAC fit in `Sweeps` or `Consecutive` order also needs the transposed index
/// (for each feature, the rows that activate it, 4 bytes per entry plus 12 per distinct feature):
/// the matrix builds it on that fit's first use and keeps it for the later fits. An LMS fit
/// likewise needs the matrix renumbered by first activation (4 bytes per entry plus 4 per touched
/// feature), built and kept the same way. [`extend_from_slice`](Self::extend_from_slice) drops
/// both, a clone starts without them, and they take no part in equality.
pub struct FeatureMatrix {
    indices: Vec<u32>,
    n_grids: usize,
    max_index: Option<u32>,
    transposed: OnceLock<Transposed>,
    compact: OnceLock<Compact>,
}

impl Clone for FeatureMatrix {
    fn clone(&self) -> Self {
        Self {
            indices: self.indices.clone(),
            n_grids: self.n_grids,
            max_index: self.max_index,
            transposed: OnceLock::new(),
            compact: OnceLock::new(),
        }
    }
}

impl PartialEq for FeatureMatrix {
    fn eq(&self, other: &Self) -> bool {
        self.n_grids == other.n_grids && self.indices == other.indices
    }
}

impl Eq for FeatureMatrix {}

impl std::fmt::Debug for FeatureMatrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FeatureMatrix")
            .field("indices", &self.indices)
            .field("n_grids", &self.n_grids)
            .field("max_index", &self.max_index)
            .finish_non_exhaustive()
    }
}

impl FeatureMatrix {
    /// An empty matrix with rows of `n_grids` indices.
    ///
    /// # Errors
    /// [`CmacError::InvalidParameter`] if `n_grids` is 0.
    pub fn new(n_grids: usize) -> Result<Self, CmacError> {
        Self::from_vec(Vec::new(), n_grids)
    }

    /// Wraps `indices` (row-major, `n_grids` per row).
    ///
    /// # Errors
    /// [`CmacError::InvalidParameter`] if `n_grids` is 0; [`CmacError::ShapeMismatch`] if the
    /// length is not a multiple of `n_grids`.
    pub fn from_vec(indices: Vec<u32>, n_grids: usize) -> Result<Self, CmacError> {
        at_least_one("n_grids", n_grids)?;
        check_rows(indices.len(), n_grids)?;
        let max_index = indices.iter().copied().max();
        Ok(Self {
            indices,
            n_grids,
            max_index,
            transposed: OnceLock::new(),
            compact: OnceLock::new(),
        })
    }

    /// Appends rows (row-major, `n_grids` per row), e.g. the features of newly collected
    /// transitions.
    ///
    /// # Errors
    /// [`CmacError::ShapeMismatch`] if the length is not a multiple of `n_grids`; the matrix is
    /// then unchanged.
    pub fn extend_from_slice(&mut self, rows: &[u32]) -> Result<(), CmacError> {
        check_rows(rows.len(), self.n_grids)?;
        // `None` (no index) orders below every `Some`.
        self.max_index = self.max_index.max(rows.iter().copied().max());
        self.indices.extend_from_slice(rows);
        if !rows.is_empty() {
            self.transposed.take();
            self.compact.take();
        }
        Ok(())
    }

    /// The number of rows (transitions).
    pub fn n_rows(&self) -> usize {
        self.indices.len() / self.n_grids
    }

    /// The number of indices per row.
    pub fn n_grids(&self) -> usize {
        self.n_grids
    }

    /// Whether the matrix has no rows.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The largest index, `None` for an empty matrix.
    pub fn max_index(&self) -> Option<u32> {
        self.max_index
    }

    /// All indices, row-major.
    pub fn as_slice(&self) -> &[u32] {
        &self.indices
    }

    /// Row `l`.
    ///
    /// # Panics
    /// If `l >= n_rows()`.
    pub fn row(&self, l: usize) -> &[u32] {
        &self.indices[l * self.n_grids..(l + 1) * self.n_grids]
    }

    /// The rows, in order.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, u32> {
        self.indices.chunks_exact(self.n_grids)
    }

    /// The transposed index, built on first use.
    ///
    /// The caller guarantees fewer than 2³² rows.
    pub(crate) fn transposed(&self) -> &Transposed {
        self.transposed
            .get_or_init(|| Transposed::build(&self.indices, self.n_grids, self.max_index))
    }

    /// The matrix renumbered by first activation, built on first use.
    pub(crate) fn compact(&self) -> &Compact {
        self.compact
            .get_or_init(|| Compact::build(&self.indices, self.max_index))
    }

    /// Unwraps the index vector.
    pub fn into_vec(self) -> Vec<u32> {
        self.indices
    }
}

fn check_rows(len: usize, n_grids: usize) -> Result<(), CmacError> {
    if !len.is_multiple_of(n_grids) {
        return Err(CmacError::ShapeMismatch {
            what: "number of indices (a multiple of n_grids)",
            expected: len - len % n_grids,
            actual: len,
        });
    }
    Ok(())
}
