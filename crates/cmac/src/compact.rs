//! The LMS fit on a compact copy of the weights that the training set touches.
//!
//! A fit reads and writes only the weights of features that some row activates, and on episode
//! data at acrobot size those are a few per cent of the table (docs/performance.md, "The LMS fit
//! on the weights it touches"): the touched weights lie scattered over megabytes, a few to a
//! cache line, so a fit in the table's own numbering misses the caches often, although all it
//! touches would fit in L2.
//!
//! [`Compact`] renumbers the touched features in the order in which the rows first activate them
//! (row by row, in row order), and holds the matrix in that numbering. The fit copies the touched
//! weights into a dense array in that order, presents TF to the rule there, and copies them back.
//! A sweep then walks the dense array roughly forward (the cells a trajectory enters for the first
//! time are numbered one after another), and the whole array stays in L2.
//!
//! Why it is the same: the LMS rule reads and writes weights only through the rows' indices, and
//! the renumbering is one-to-one on the touched features, so the dense fit performs the same
//! operations on the same values in the same order; a feature that a row holds twice is renumbered
//! to one index held twice. The weights outside the rows are neither read nor written in either
//! numbering. Hence the same bits (tested against the rules in [`crate::dispatch`]).

use crate::rows::{self, UncheckedRule};
use crate::rules::eq::{Lms, Sequence};

/// A feature matrix renumbered by first activation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Compact {
    /// `features[j]` is the feature renumbered to `j`: the touched features in order of first
    /// activation.
    pub(crate) features: Vec<u32>,
    /// The matrix with every index `features[j]` replaced by `j`, row-major as the original.
    pub(crate) rows: Vec<u32>,
}

impl Compact {
    /// Renumbers the row-major `idx` whose largest entry is `max_index` (`None` iff `idx` is
    /// empty).
    pub(crate) fn build(idx: &[u32], max_index: Option<u32>) -> Self {
        let Some(max) = max_index else {
            return Self {
                features: Vec::new(),
                rows: Vec::new(),
            };
        };
        let mut number = vec![u32::MAX; max as usize + 1];
        let mut features = Vec::new();
        let rows = idx
            .iter()
            .map(|&i| {
                let j = &mut number[i as usize];
                if *j == u32::MAX {
                    // At most max + 1 ≤ 2³² touched features, numbered below 2³² − 1.
                    *j = features.len() as u32;
                    features.push(i);
                }
                *j
            })
            .collect();
        Self { features, rows }
    }
}

/// Presents TF to the LMS rule on the touched weights of `w`, copied into a dense array in the
/// order of `c` and back: the same updates, in the same order and with the same bits, as
/// [`rows::present`] on `w` and the original matrix. (The averagers keep a flag per weight, in
/// the table's numbering, and do not come here.)
///
/// # Safety
/// `c` was built from a matrix whose entries are all below `w.len()`; `c.rows.len() ==
/// targets.len() * m`; every entry of a `Rows` order below `targets.len()`.
pub(crate) unsafe fn present(
    rule: &mut Lms,
    c: &Compact,
    w: &mut [f64],
    m: usize,
    targets: &[f64],
    seq: Sequence<'_>,
) {
    let mut dense: Vec<f64> = c.features.iter().map(|&f| w[f as usize]).collect();
    let (d, i) = (&mut dense[..], &c.rows[..]);
    // SAFETY: the entries of `c.rows` are the numbers 0..features.len() = dense.len(), and the
    // other conditions are the caller's; `Fixed::<M>` runs only where m = M.
    unsafe {
        match m {
            10 => rows::present(&mut Fixed::<10>(rule), d, i, m, targets, seq),
            20 => rows::present(&mut Fixed::<20>(rule), d, i, m, targets, seq),
            _ => rows::present(rule, d, i, m, targets, seq),
        }
    }
    for (&f, &v) in c.features.iter().zip(&dense) {
        w[f as usize] = v;
    }
}

/// The LMS rule with the row length known at compile time, for the grid counts of the paper's
/// layouts (10 and 20): the loops over a row unroll completely, with the same additions in the
/// same order.
struct Fixed<'a, const M: usize>(&'a mut Lms);

impl<const M: usize> UncheckedRule for Fixed<'_, M> {
    #[inline(always)]
    unsafe fn apply_unchecked(&mut self, w: *mut f64, row: *const u32, m: usize, y: f64) {
        debug_assert_eq!(m, M);
        // SAFETY: forwarded precondition, with m = M.
        unsafe { self.0.apply_unchecked(w, row, M, y) }
    }
}

#[cfg(test)]
mod tests {
    use super::Compact;

    #[test]
    fn features_are_numbered_by_first_activation() {
        // Two rows of three indices; feature 7 twice in the second row.
        let c = Compact::build(&[9, 2, 7, 2, 7, 7], Some(9));
        assert_eq!(c.features, [9, 2, 7]);
        assert_eq!(c.rows, [0, 1, 2, 1, 2, 2]);
        let back: Vec<u32> = c.rows.iter().map(|&j| c.features[j as usize]).collect();
        assert_eq!(back, [9, 2, 7, 2, 7, 7]);
    }

    #[test]
    fn an_empty_matrix_touches_nothing() {
        let c = Compact::build(&[], None);
        assert!(c.features.is_empty() && c.rows.is_empty());
    }
}
