//! The fast row-by-row passes: the loops of [`crate::rules`] without bounds checks, with the
//! action sums of a row of bases in one sweep, and (for shuffled fits) software prefetch of the
//! weights a few patterns ahead. The same operations in the same order as the rules, hence the
//! same bits.
//!
//! Every function here is `unsafe` with one precondition, which [`crate::dispatch`] establishes
//! once per pass from a [`FeatureMatrix`](crate::FeatureMatrix)'s recorded maximum: every weight
//! index it touches is below `w.len()` (for base indices: base + n_actions − 1 < `w.len()`), and
//! the index slice holds exactly `m` indices per target or output.

use crate::rules::eq::{Averager, Bellman, LANES, Lms, Sequence, Weights, combine, max_update};

/// How many patterns ahead a shuffled fit prefetches the weights. At acrobot size a pattern takes
/// 10–30 ns and a miss to L3 or memory 15–100 ns, so four patterns cover the latency without
/// evicting what is still needed.
const PREFETCH_DISTANCE: usize = 4;

/// Hints the CPU to bring the cache line of `p` into L1. A no-op off x86_64. Never faults,
/// whatever the address.
#[inline(always)]
pub(crate) fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: prefetch is a hint; it does not dereference the pointer and cannot fault.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p.cast::<i8>())
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = p;
    }
}

/// Prefetches the weights of one row of feature indices.
///
/// # Safety
/// `row..row + m` must be readable; the weight addresses themselves may be anything.
#[inline(always)]
unsafe fn prefetch_row(w: *const f64, row: *const u32, m: usize) {
    for k in 0..m {
        // SAFETY: the caller guarantees the row is readable.
        let i = unsafe { *row.add(k) } as usize;
        prefetch(w.wrapping_add(i));
    }
}

/// Σ of the weights of `row`, unchecked, in the order of [`crate::rules::sum`].
///
/// # Safety
/// `row..row + m` readable and every index below the length of `w`'s allocation.
#[inline(always)]
pub(crate) unsafe fn sum_row(w: *const f64, row: *const u32, m: usize) -> f64 {
    // SAFETY (all reads): the caller guarantees them in bounds.
    let at = |k: usize| unsafe { *w.add(*row.add(k) as usize) };
    let mut l = [0.0; LANES];
    let full = m - m % LANES;
    let mut k = 0;
    while k < full {
        l[0] += at(k);
        l[1] += at(k + 1);
        l[2] += at(k + 2);
        l[3] += at(k + 3);
        k += LANES;
    }
    // Constant lane indices keep the partial sums in registers.
    let rem = m - full;
    if rem > 0 {
        l[0] += at(full);
    }
    if rem > 1 {
        l[1] += at(full + 1);
    }
    if rem > 2 {
        l[2] += at(full + 2);
    }
    combine(l)
}

/// A rule's pattern update without bounds checks.
pub(crate) trait UncheckedRule {
    /// [`Rule::apply`](crate::rules::eq::Rule::apply), unchecked.
    ///
    /// # Safety
    /// `row..row + m` readable and every index below the length of `w`'s allocation (and of the
    /// rule's own per-weight state).
    unsafe fn apply_unchecked(&mut self, w: *mut f64, row: *const u32, m: usize, y: f64);
}

impl UncheckedRule for Lms {
    #[inline(always)]
    unsafe fn apply_unchecked(&mut self, w: *mut f64, row: *const u32, m: usize, y: f64) {
        // SAFETY: forwarded precondition.
        let step = self.scale * (y - unsafe { sum_row(w, row, m) });
        for k in 0..m {
            // SAFETY: forwarded precondition.
            unsafe { *w.add(*row.add(k) as usize) += step };
        }
    }
}

impl UncheckedRule for Averager<'_> {
    #[inline(always)]
    unsafe fn apply_unchecked(&mut self, w: *mut f64, row: *const u32, m: usize, y: f64) {
        let (keep, ay) = self.factors(y);
        let flags = self.updated.as_mut_ptr();
        for k in 0..m {
            // SAFETY: forwarded precondition; the bit set holds ceil(n_features / 64) words, so
            // word i / 64 exists for every index i below n_features.
            unsafe {
                let i = *row.add(k) as usize;
                let (word, bit) = (flags.add(i >> 6), 1u64 << (i & 63));
                let wi = w.add(i);
                if *word & bit == 0 {
                    *wi = y;
                    *word |= bit;
                } else {
                    *wi = keep * *wi + ay;
                }
            }
        }
    }
}

/// Presents TF to `rule`, unchecked; the same updates in the same order as
/// [`crate::rules::eq::present`]. A shuffled sequence ([`Sequence::Rows`]) prefetches the index
/// rows and then the weights of the patterns ahead (its accesses are scattered); sweeps and
/// consecutive presentation do not (consecutive episode transitions share most of their cells,
/// and the hardware already holds their weights).
///
/// # Safety
/// `idx.len() == targets.len() * m`, every entry of `idx` below `w.len()` (and below the rule's
/// per-weight state), every entry of a `Rows` order below `targets.len()`.
pub(crate) unsafe fn present<R: UncheckedRule>(
    rule: &mut R,
    w: &mut [f64],
    idx: &[u32],
    m: usize,
    targets: &[f64],
    seq: Sequence<'_>,
) {
    let n = targets.len();
    let wp = w.as_mut_ptr();
    let ip = idx.as_ptr();
    let yp = targets.as_ptr();
    // By the precondition, rows l < n start at l·m and hold m indices inside `idx`, their entries
    // index `w` in bounds, and l < n reads `targets` in bounds.
    match seq {
        Sequence::Sweeps(d) => {
            for _ in 0..d {
                for l in 0..n {
                    // SAFETY: l < n: the row and the target are in bounds (precondition).
                    unsafe { rule.apply_unchecked(wp, ip.add(l * m), m, *yp.add(l)) };
                }
            }
        }
        Sequence::Consecutive(d) => {
            for l in 0..n {
                // SAFETY: l < n = targets.len().
                let y = unsafe { *yp.add(l) };
                for _ in 0..d {
                    // SAFETY: l < n: the row is in bounds (precondition).
                    unsafe { rule.apply_unchecked(wp, ip.add(l * m), m, y) };
                }
            }
        }
        Sequence::Rows(order) => {
            let len = order.len();
            let op = order.as_ptr();
            for p in 0..len {
                // Random rows: first bring the index row itself in, then (later) its weights.
                if p + 2 * PREFETCH_DISTANCE < len {
                    // SAFETY: p + 2·PREFETCH_DISTANCE < len = order.len().
                    let l = unsafe { *op.add(p + 2 * PREFETCH_DISTANCE) } as usize;
                    prefetch(ip.wrapping_add(l * m));
                }
                if p + PREFETCH_DISTANCE < len {
                    // SAFETY: p + PREFETCH_DISTANCE < len, and the row id it holds is below n
                    // (precondition), so the row is readable.
                    let l = unsafe { *op.add(p + PREFETCH_DISTANCE) } as usize;
                    // SAFETY: as just above.
                    unsafe { prefetch_row(wp, ip.add(l * m), m) };
                }
                // SAFETY: p < len = order.len().
                let l = unsafe { *op.add(p) } as usize;
                // SAFETY: l < n (precondition): the row and the target are in bounds.
                unsafe { rule.apply_unchecked(wp, ip.add(l * m), m, *yp.add(l)) };
            }
        }
    }
}

/// `out[l]` = Q̂(x_l) of every row of `idx`, unchecked.
///
/// # Safety
/// `idx.len() == out.len() * m`, every entry of `idx` below `w.len()`.
pub(crate) unsafe fn values(q: Weights<'_>, idx: &[u32], out: &mut [f64]) {
    let (wp, ip, m) = (q.w.as_ptr(), idx.as_ptr(), q.m);
    for (l, o) in out.iter_mut().enumerate() {
        // SAFETY: by the precondition, rows l < n are inside `idx` and index `w` in bounds.
        *o = q.read(unsafe { sum_row(wp, ip.add(l * m), m) });
    }
}

/// The sum of every action of one row of bases, unchecked: `out[a]` = Σ_k w[b_k + a] in the
/// crate's order (lane j adds the terms k ≡ j (mod 4) in row order, then [`combine`]), so that
/// `out[a]` equals [`crate::rules::sum`] of the row whose indices are the bases + a, bit for bit.
///
/// # Safety
/// `row..row + m` readable, every base + A − 1 below the length of `w`'s allocation; `A` > 0.
#[inline(always)]
pub(crate) unsafe fn action_sums<const A: usize>(
    w: *const f64,
    row: *const u32,
    m: usize,
) -> [f64; A] {
    // All actions in one sweep over the row: each (grid, cell) block is read once. The loops
    // are unrolled over the lanes so that the A × 4 partial sums stay in registers; every
    // sum still adds its terms k ≡ j (mod 4) in row order, so the numbers equal the rules'.
    // Lane-major accumulators: acc[j] holds lane j of every action, so that adding the A
    // adjacent weights of a (grid, cell) is one contiguous add the compiler vectorises.
    let mut acc = [[0.0f64; A]; LANES];
    // SAFETY (all reads): forwarded precondition; a < A.
    let at = |k: usize, a: usize| unsafe { *w.add(*row.add(k) as usize + a) };
    let full = m - m % LANES;
    let mut k = 0;
    while k < full {
        for (j, lane) in acc.iter_mut().enumerate() {
            for (a, acc) in lane.iter_mut().enumerate() {
                *acc += at(k + j, a);
            }
        }
        k += LANES;
    }
    // Constant lane indices keep the partial sums in registers.
    let rem = m - full;
    for j in 0..LANES - 1 {
        if rem > j {
            for (a, acc) in acc[j].iter_mut().enumerate() {
                *acc += at(full + j, a);
            }
        }
    }
    let mut out = [0.0f64; A];
    for (a, o) in out.iter_mut().enumerate() {
        *o = combine([acc[0][a], acc[1][a], acc[2][a], acc[3][a]]);
    }
    out
}

/// The sum of action `a` of one row of bases, unchecked, in the crate's order (the general path
/// of any action count).
///
/// # Safety
/// `row..row + m` readable, every base + a below the length of `w`'s allocation.
#[inline(always)]
unsafe fn action_sum(w: *const f64, row: *const u32, m: usize, a: usize) -> f64 {
    let mut l = [0.0; LANES];
    for k in 0..m {
        // SAFETY: forwarded precondition.
        l[k % LANES] += unsafe { *w.add(*row.add(k) as usize + a) };
    }
    combine(l)
}

/// The max over actions of the action sums of one row of bases, unchecked, with the action
/// count known at compile time (`A` > 0) or given at run time (`A` = 0).
///
/// # Safety
/// `row..row + m` readable, every base + n_actions − 1 below the length of `w`'s allocation.
#[inline(always)]
unsafe fn max_action_sum<const A: usize>(
    w: *const f64,
    row: *const u32,
    m: usize,
    n_actions: usize,
) -> f64 {
    let mut best = f64::NEG_INFINITY;
    if A > 0 {
        // SAFETY: forwarded precondition (A = n_actions).
        for s in unsafe { action_sums::<A>(w, row, m) } {
            best = max_update(best, s);
        }
    } else {
        for a in 0..n_actions {
            // SAFETY: forwarded precondition.
            best = max_update(best, unsafe { action_sum(w, row, m, a) });
        }
    }
    best
}

/// The target pass, unchecked: `out[l]` = r_l if terminal, else r_l + γ · max_a Q̂(s′_l, a);
/// with no Bellman inputs, `out[l]` = max_a Q̂(s′_l, a).
///
/// # Safety
/// `bases.len() == out.len() * m`; every base + n_actions − 1 below `w.len()`; `n_actions` ≥ 1;
/// `rewards` and `terminal` at least `out.len()` long.
pub(crate) unsafe fn targets(
    q: Weights<'_>,
    bases: &[u32],
    bellman: Option<Bellman<'_>>,
    out: &mut [f64],
) {
    // SAFETY: forwarded precondition.
    unsafe {
        match q.n_actions {
            2 => targets_n::<2>(q, bases, bellman, out),
            3 => targets_n::<3>(q, bases, bellman, out),
            4 => targets_n::<4>(q, bases, bellman, out),
            _ => targets_n::<0>(q, bases, bellman, out),
        }
    }
}

#[inline(always)]
unsafe fn targets_n<const A: usize>(
    q: Weights<'_>,
    bases: &[u32],
    bellman: Option<Bellman<'_>>,
    out: &mut [f64],
) {
    let (wp, bp, m) = (q.w.as_ptr(), bases.as_ptr(), q.m);
    let max = |l: usize| {
        // SAFETY: row l < n is inside `bases` and its bases index `w` in bounds (precondition).
        q.read(unsafe { max_action_sum::<A>(wp, bp.add(l * m), m, q.n_actions) })
    };
    for l in 0..out.len() {
        // SAFETY: l < n ≤ the lengths of `out`, `rewards` and `terminal`.
        unsafe {
            *out.get_unchecked_mut(l) = match bellman {
                None => max(l),
                Some(b) => {
                    if *b.terminal.get_unchecked(l) {
                        *b.rewards.get_unchecked(l)
                    } else {
                        *b.rewards.get_unchecked(l) + b.discount * max(l)
                    }
                }
            };
        }
    }
}
