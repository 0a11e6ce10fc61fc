//! The fused pass: the target pass and the value pass of fitted Q iteration in one pass over the
//! weights, for rows that continue the row before them (episode data).
//!
//! A linked row l (its m features are row l − 1's next-state bases + a, so x_l = (s′_{l−1}, a))
//! takes Q̂(x_l) from action a's sum of row l − 1's bases, which the target pass computes in the
//! same lanes and order as [`crate::rules::sum`] would (hence the same bits). The other rows
//! (episode starts) sum their own features. A terminal row whose successor is linked still sums
//! its bases (for the successor), although its target is its reward alone. The pass is
//! specialised for 2 to 4 actions; other action counts take the target pass and the value pass.

use crate::rows::{self, action_sums, sum_row};
use crate::rules::eq::{Bellman, Weights, max_update};

/// The mark of a row that is not linked to the row before it.
pub(crate) const UNLINKED: u32 = u32::MAX;

/// The rows of a fused pass: the next-state bases (for the targets), the features (for the
/// values) and the links between them.
#[derive(Clone, Copy)]
pub(crate) struct Linked<'a> {
    pub(crate) bases: &'a [u32],
    pub(crate) features: &'a [u32],
    pub(crate) links: &'a [u32],
}

/// The links of the rows of `features` to the rows before them in `bases`: `out[l]` = a if
/// l ≥ 1 and `features` row l is `bases` row l − 1 plus a (a < `n_actions`) in every grid, else
/// [`UNLINKED`].
pub(crate) fn links(
    features: &[u32],
    bases: &[u32],
    m: usize,
    n_actions: usize,
    out: &mut Vec<u32>,
) {
    out.clear();
    let rows = features.chunks_exact(m).zip(bases.chunks_exact(m));
    let mut prev: Option<&[u32]> = None;
    for (f, b) in rows {
        let link = match prev {
            Some(p) => {
                let a = u64::from(f[0]).wrapping_sub(u64::from(p[0]));
                let linked = a < n_actions as u64
                    && a < u64::from(UNLINKED)
                    && f.iter()
                        .zip(p)
                        .all(|(&fi, &pi)| u64::from(fi) == u64::from(pi) + a);
                if linked { a as u32 } else { UNLINKED }
            }
            None => UNLINKED,
        };
        out.push(link);
        prev = Some(b);
    }
}

/// `targets` as the target pass gives them and `values` as the value pass gives them on the
/// features, in one pass.
///
/// # Safety
/// `bases.len() == features.len() == targets.len() * m`, `values`, `links`, `rewards` and
/// `terminal` hold `targets.len()` entries; every base + n_actions − 1 and every feature index
/// below `w.len()`. (Links are read with bounds checks on the action sums: a wrong link gives a
/// wrong value, never an out-of-bounds read.)
pub(crate) unsafe fn targets_and_values(
    q: Weights<'_>,
    rows: Linked<'_>,
    bellman: Bellman<'_>,
    targets: &mut [f64],
    values: &mut [f64],
) {
    // SAFETY: forwarded precondition.
    unsafe {
        match q.n_actions {
            2 => fused_n::<2>(q, rows, bellman, targets, values),
            3 => fused_n::<3>(q, rows, bellman, targets, values),
            4 => fused_n::<4>(q, rows, bellman, targets, values),
            // Other action counts take the two passes, which give the same bits.
            _ => {
                rows::targets(q, rows.bases, Some(bellman), targets);
                rows::values(q, rows.features, values);
            }
        }
    }
}

/// Whether row `l` needs its action sums: for its own target, or for the next row's value.
///
/// # Safety
/// `l < n` ≤ the lengths of `terminal` and `links`.
#[inline(always)]
unsafe fn needs_sums(terminal: &[bool], links: &[u32], l: usize, n: usize) -> bool {
    // SAFETY: forwarded precondition.
    unsafe { !*terminal.get_unchecked(l) || (l + 1 < n && *links.get_unchecked(l + 1) != UNLINKED) }
}

/// The target of a row from the max of its action sums (as the target pass computes it).
#[inline(always)]
fn target(q: Weights<'_>, reward: f64, terminal: bool, discount: f64, max: f64) -> f64 {
    if terminal {
        reward
    } else {
        reward + discount * q.read(max)
    }
}

#[inline(always)]
unsafe fn fused_n<const A: usize>(
    q: Weights<'_>,
    rows: Linked<'_>,
    b: Bellman<'_>,
    targets: &mut [f64],
    values: &mut [f64],
) {
    let n = targets.len();
    let (wp, m) = (q.w.as_ptr(), q.m);
    let (bp, fp) = (rows.bases.as_ptr(), rows.features.as_ptr());
    // The action sums of the previous row's bases (valid whenever the current row is linked:
    // the previous row then needed its sums).
    let mut prev = [0.0f64; A];
    for l in 0..n {
        // SAFETY (the whole body): rows l < n are inside `bases` and `features`, their indices
        // (bases + A − 1) are below `w.len()`, and l < n is inside every other slice, all by the
        // precondition.
        unsafe {
            let link = *rows.links.get_unchecked(l);
            let v = if link == UNLINKED {
                sum_row(wp, fp.add(l * m), m)
            } else {
                prev[link as usize]
            };
            *values.get_unchecked_mut(l) = q.read(v);
            let t = *b.terminal.get_unchecked(l);
            let r = *b.rewards.get_unchecked(l);
            *targets.get_unchecked_mut(l) = if needs_sums(b.terminal, rows.links, l, n) {
                prev = action_sums::<A>(wp, bp.add(l * m), m);
                let mut best = f64::NEG_INFINITY;
                for s in prev {
                    best = max_update(best, s);
                }
                target(q, r, t, b.discount, best)
            } else {
                r
            };
        }
    }
}
