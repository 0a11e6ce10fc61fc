//! The inner loops, in two versions with the same arithmetic in the same order: the plain loops
//! (checked indexing, no prefetch; used by [`crate::reference`]) and the fast loops (no bounds
//! checks, optional software prefetch of the weights a few patterns ahead). The averagers in
//! `Sweeps` and `Consecutive` order have a third, weight by weight over the transposed index
//! ([`average_transposed`]), whose updates are per weight the same as the row loops'.
//!
//! Every fast loop is `unsafe` with one precondition, established once per pass by its caller from
//! a [`FeatureMatrix`](crate::FeatureMatrix)'s recorded maximum: every weight index it touches is
//! below `w.len()` (for base indices: base + n_actions − 1 < `w.len()`), and the index slice holds
//! exactly `m` indices per target or output.
//!
//! The arithmetic, which both versions share and which defines the learners' numbers:
//! - a sum of active weights runs in [`LANES`] = 4 lanes to shorten the chain of dependent
//!   additions (the LMS update waits on it): lane j starts at `0.0` and adds the terms k ≡ j
//!   (mod 4) in row order, and the sum is (lane 0 + lane 1) + (lane 2 + lane 3);
//! - the LMS step is `scale · (y − Q̂(x))`, with `scale` = α (rule (2)) or α/m (normalized);
//! - the averager update is `(1 − α) · w + (α · y)`, both factors computed once per pattern, and
//!   `w = y` for a weight never updated since initialisation;
//! - a mean of active weights is the sum divided by m; the max over actions of means is the max of
//!   the sums divided by m (division by m > 0 is monotone, so this equals the max of the means).

use crate::transposed::Transposed;

/// How many patterns ahead the fast loops prefetch the weights. At acrobot size a pattern takes
/// 10–30 ns and a miss to L3 or memory 15–100 ns, so four patterns cover the latency without
/// evicting what is still needed.
pub(crate) const PREFETCH_DISTANCE: usize = 4;

/// Hints the CPU to bring the cache line of `p` into L1. A no-op off x86_64. Never faults, whatever
/// the address.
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
pub(crate) unsafe fn prefetch_row(w: *const f64, row: *const u32, m: usize) {
    for k in 0..m {
        // SAFETY: the caller guarantees the row is readable.
        let i = unsafe { *row.add(k) } as usize;
        prefetch(w.wrapping_add(i));
    }
}

/// Prefetches the weights of all actions of one row of base indices (first and last action's
/// cache lines: the actions of a (grid, cell) are adjacent).
///
/// # Safety
/// `row..row + m` must be readable.
#[inline(always)]
pub(crate) unsafe fn prefetch_bases(w: *const f64, row: *const u32, m: usize, n_actions: usize) {
    for k in 0..m {
        // SAFETY: the caller guarantees the row is readable.
        let b = unsafe { *row.add(k) } as usize;
        prefetch(w.wrapping_add(b));
        prefetch(w.wrapping_add(b + n_actions - 1));
    }
}

/// Number of partial sums of a sum of active weights.
pub(crate) const LANES: usize = 4;

/// Combines the partial sums, in the one fixed order.
#[inline(always)]
fn combine(l: [f64; LANES]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

/// Σ of the weights of `row` + `offset` in the crate's order (plain loop).
#[inline(always)]
pub(crate) fn sum_offset(w: &[f64], row: &[u32], offset: usize) -> f64 {
    let mut l = [0.0; LANES];
    let mut chunks = row.chunks_exact(LANES);
    for c in &mut chunks {
        l[0] += w[c[0] as usize + offset];
        l[1] += w[c[1] as usize + offset];
        l[2] += w[c[2] as usize + offset];
        l[3] += w[c[3] as usize + offset];
    }
    for (lane, &i) in l.iter_mut().zip(chunks.remainder()) {
        *lane += w[i as usize + offset];
    }
    combine(l)
}

/// Σ of the weights of `row` (plain loop).
#[inline(always)]
pub(crate) fn sum_row(w: &[f64], row: &[u32]) -> f64 {
    sum_offset(w, row, 0)
}

/// Σ of the weights of `row`, unchecked, in the order of [`sum_row`].
///
/// # Safety
/// `row..row + m` readable and every index below the length of `w`'s allocation.
#[inline(always)]
pub(crate) unsafe fn sum_row_unchecked(w: *const f64, row: *const u32, m: usize) -> f64 {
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

/// One pattern update of a learning rule, in a plain and an unchecked version.
pub(crate) trait Rule {
    /// Plain update of the weights of `row` towards `y`.
    fn apply(&mut self, w: &mut [f64], row: &[u32], y: f64);

    /// The same update without bounds checks.
    ///
    /// # Safety
    /// `row..row + m` readable and every index below the length of `w`'s allocation (and of the
    /// rule's own per-weight state).
    unsafe fn apply_unchecked(&mut self, w: *mut f64, row: *const u32, m: usize, y: f64);
}

/// The LMS rule (2): e = y − Σ w_i, then w_i += scale · e.
pub(crate) struct Lms {
    pub(crate) scale: f64,
}

impl Rule for Lms {
    #[inline(always)]
    fn apply(&mut self, w: &mut [f64], row: &[u32], y: f64) {
        let step = self.scale * (y - sum_row(w, row));
        for &i in row {
            w[i as usize] += step;
        }
    }

    #[inline(always)]
    unsafe fn apply_unchecked(&mut self, w: *mut f64, row: *const u32, m: usize, y: f64) {
        // SAFETY: forwarded precondition.
        let step = self.scale * (y - unsafe { sum_row_unchecked(w, row, m) });
        for k in 0..m {
            // SAFETY: forwarded precondition.
            unsafe { *w.add(*row.add(k) as usize) += step };
        }
    }
}

/// The averager rule (4): w_i = y on the first update since initialisation, else
/// (1 − α) w_i + α y. `updated` is a bit set over the weights.
pub(crate) struct Averager<'a> {
    pub(crate) alpha: f64,
    pub(crate) updated: &'a mut [u64],
}

impl Averager<'_> {
    #[inline(always)]
    fn factors(&self, y: f64) -> (f64, f64) {
        (1.0 - self.alpha, self.alpha * y)
    }
}

impl Rule for Averager<'_> {
    #[inline(always)]
    fn apply(&mut self, w: &mut [f64], row: &[u32], y: f64) {
        let (keep, ay) = self.factors(y);
        for &i in row {
            let i = i as usize;
            let (word, bit) = (i >> 6, 1u64 << (i & 63));
            if self.updated[word] & bit == 0 {
                w[i] = y;
                self.updated[word] |= bit;
            } else {
                w[i] = keep * w[i] + ay;
            }
        }
    }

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

/// The sequence in which the patterns of TF are presented.
#[derive(Clone, Copy)]
pub(crate) enum Sequence<'a> {
    /// `d` passes over rows 0..n.
    Sweeps(usize),
    /// Row 0 `d` times, then row 1 `d` times, …
    Consecutive(usize),
    /// The rows in the order given (TF already expanded and shuffled).
    Rows(&'a [u32]),
}

/// Presents TF to `rule` with plain loops.
pub(crate) fn present<R: Rule>(
    rule: &mut R,
    w: &mut [f64],
    idx: &[u32],
    m: usize,
    targets: &[f64],
    seq: Sequence<'_>,
) {
    let row = |l: usize| &idx[l * m..(l + 1) * m];
    match seq {
        Sequence::Sweeps(d) => {
            for _ in 0..d {
                for (l, &y) in targets.iter().enumerate() {
                    rule.apply(w, row(l), y);
                }
            }
        }
        Sequence::Consecutive(d) => {
            for (l, &y) in targets.iter().enumerate() {
                for _ in 0..d {
                    rule.apply(w, row(l), y);
                }
            }
        }
        Sequence::Rows(order) => {
            for &l in order {
                let l = l as usize;
                rule.apply(w, row(l), targets[l]);
            }
        }
    }
}

/// Presents TF to `rule` with prefetching, unchecked loops; the same updates in the same order as
/// [`present`].
///
/// # Safety
/// `idx.len() == targets.len() * m`, every entry of `idx` below `w.len()` (and below the rule's
/// per-weight state), every entry of a `Rows` order below `targets.len()`.
pub(crate) unsafe fn present_fast<R: Rule>(
    rule: &mut R,
    w: &mut [f64],
    idx: &[u32],
    m: usize,
    targets: &[f64],
    seq: Sequence<'_>,
    prefetch_rows: bool,
) {
    let n = targets.len();
    let wp = w.as_mut_ptr();
    let ip = idx.as_ptr();
    let yp = targets.as_ptr();
    // SAFETY (all blocks below): rows l < n start at l·m and hold m indices inside `idx`; their
    // entries index `w` in bounds; l < n reads `targets` in bounds. All by the precondition.
    match seq {
        Sequence::Sweeps(d) => {
            for _ in 0..d {
                for l in 0..n {
                    if prefetch_rows && l + PREFETCH_DISTANCE < n {
                        unsafe { prefetch_row(wp, ip.add((l + PREFETCH_DISTANCE) * m), m) };
                    }
                    unsafe { rule.apply_unchecked(wp, ip.add(l * m), m, *yp.add(l)) };
                }
            }
        }
        Sequence::Consecutive(d) => {
            for l in 0..n {
                // The next row is needed d patterns later: one row ahead is enough.
                if prefetch_rows && l + 1 < n {
                    unsafe { prefetch_row(wp, ip.add((l + 1) * m), m) };
                }
                let y = unsafe { *yp.add(l) };
                for _ in 0..d {
                    unsafe { rule.apply_unchecked(wp, ip.add(l * m), m, y) };
                }
            }
        }
        Sequence::Rows(order) => {
            let len = order.len();
            let op = order.as_ptr();
            for p in 0..len {
                // Random rows: first bring the index row itself in, then (later) its weights.
                if prefetch_rows && p + 2 * PREFETCH_DISTANCE < len {
                    let l = unsafe { *op.add(p + 2 * PREFETCH_DISTANCE) } as usize;
                    prefetch(ip.wrapping_add(l * m));
                }
                if prefetch_rows && p + PREFETCH_DISTANCE < len {
                    let l = unsafe { *op.add(p + PREFETCH_DISTANCE) } as usize;
                    unsafe { prefetch_row(wp, ip.add(l * m), m) };
                }
                let l = unsafe { *op.add(p) } as usize;
                unsafe { rule.apply_unchecked(wp, ip.add(l * m), m, *yp.add(l)) };
            }
        }
    }
}

/// `out[l]` = Σ of the weights of row l, divided by `divisor` if given (plain loop).
pub(crate) fn values(w: &[f64], idx: &[u32], m: usize, divisor: Option<f64>, out: &mut [f64]) {
    for (o, row) in out.iter_mut().zip(idx.chunks_exact(m)) {
        let s = sum_row(w, row);
        *o = match divisor {
            Some(d) => s / d,
            None => s,
        };
    }
}

/// [`values`] with prefetching and without bounds checks.
///
/// # Safety
/// `idx.len() == out.len() * m`, every entry of `idx` below `w.len()`.
pub(crate) unsafe fn values_fast(
    w: &[f64],
    idx: &[u32],
    m: usize,
    divisor: Option<f64>,
    out: &mut [f64],
    prefetch_rows: bool,
) {
    let n = out.len();
    let wp = w.as_ptr();
    let ip = idx.as_ptr();
    for (l, o) in out.iter_mut().enumerate() {
        // SAFETY: by the precondition, rows l < n are inside `idx` and index `w` in bounds.
        unsafe {
            if prefetch_rows && l + PREFETCH_DISTANCE < n {
                prefetch_row(wp, ip.add((l + PREFETCH_DISTANCE) * m), m);
            }
            let s = sum_row_unchecked(wp, ip.add(l * m), m);
            *o = match divisor {
                Some(d) => s / d,
                None => s,
            };
        }
    }
}

/// max over a of Σ_k w[b_k + a]; a NaN sum makes the result NaN (divergence stays visible).
#[inline(always)]
fn max_update(best: f64, s: f64) -> f64 {
    if s > best || s.is_nan() { s } else { best }
}

/// The max over actions of the action sums of one row of bases (plain loop).
#[inline(always)]
pub(crate) fn max_action_sum(w: &[f64], row: &[u32], n_actions: usize) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for a in 0..n_actions {
        best = max_update(best, sum_offset(w, row, a));
    }
    best
}

/// The sum of every action of one row of bases, unchecked: `out[a]` = Σ_k w[b_k + a] in the
/// crate's order (lane j adds the terms k ≡ j (mod 4) in row order, then [`combine`]), so that
/// `out[a]` equals [`sum_row`] of the row whose indices are the bases + a, bit for bit.
///
/// # Safety
/// `row..row + m` readable, every base + A − 1 below the length of `w`'s allocation; `A` > 0.
#[inline(always)]
unsafe fn action_sums_unchecked<const A: usize>(
    w: *const f64,
    row: *const u32,
    m: usize,
) -> [f64; A] {
    // All actions in one sweep over the row: each (grid, cell) block is read once. The loops
    // are unrolled over the lanes so that the A × 4 partial sums stay in registers; every
    // sum still adds its terms k ≡ j (mod 4) in row order, so the numbers equal the plain
    // loop's.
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
unsafe fn action_sum_unchecked(w: *const f64, row: *const u32, m: usize, a: usize) -> f64 {
    let mut l = [0.0; LANES];
    for k in 0..m {
        // SAFETY: forwarded precondition.
        l[k % LANES] += unsafe { *w.add(*row.add(k) as usize + a) };
    }
    combine(l)
}

/// [`max_action_sum`] without bounds checks, with the action count known at compile time
/// (`A` > 0) or given at run time (`A` = 0).
///
/// # Safety
/// `row..row + m` readable, every base + n_actions − 1 below the length of `w`'s allocation.
#[inline(always)]
unsafe fn max_action_sum_unchecked<const A: usize>(
    w: *const f64,
    row: *const u32,
    m: usize,
    n_actions: usize,
) -> f64 {
    let mut best = f64::NEG_INFINITY;
    if A > 0 {
        // SAFETY: forwarded precondition (A = n_actions).
        for s in unsafe { action_sums_unchecked::<A>(w, row, m) } {
            best = max_update(best, s);
        }
    } else {
        for a in 0..n_actions {
            // SAFETY: forwarded precondition.
            best = max_update(best, unsafe { action_sum_unchecked(w, row, m, a) });
        }
    }
    best
}

/// The target pass: `out[l]` = r_l if terminal, else r_l + γ · max_a Q̂(s′_l, a); with `rewards`
/// = `None`, `out[l]` = max_a Q̂(s′_l, a) for every row (plain loop).
pub(crate) fn targets(
    w: &[f64],
    bases: &[u32],
    m: usize,
    n_actions: usize,
    divisor: Option<f64>,
    bellman: Option<(&[f64], &[bool], f64)>,
    out: &mut [f64],
) {
    for (l, (o, row)) in out.iter_mut().zip(bases.chunks_exact(m)).enumerate() {
        let max = |w: &[f64]| {
            let s = max_action_sum(w, row, n_actions);
            match divisor {
                Some(d) => s / d,
                None => s,
            }
        };
        *o = match bellman {
            None => max(w),
            Some((rewards, terminal, discount)) => {
                if terminal[l] {
                    rewards[l]
                } else {
                    rewards[l] + discount * max(w)
                }
            }
        };
    }
}

/// [`targets`] with prefetching and without bounds checks.
///
/// # Safety
/// `bases.len() == out.len() * m`; every base + n_actions − 1 below `w.len()`; `n_actions` in
/// 1..=8 or any value ≥ 1 (the general path); `rewards` and `terminal` at least `out.len()` long.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn targets_fast(
    w: &[f64],
    bases: &[u32],
    m: usize,
    n_actions: usize,
    divisor: Option<f64>,
    bellman: Option<(&[f64], &[bool], f64)>,
    out: &mut [f64],
    prefetch_rows: bool,
) {
    // SAFETY: forwarded precondition.
    unsafe {
        match n_actions {
            2 => targets_fast_n::<2>(w, bases, m, n_actions, divisor, bellman, out, prefetch_rows),
            3 => targets_fast_n::<3>(w, bases, m, n_actions, divisor, bellman, out, prefetch_rows),
            4 => targets_fast_n::<4>(w, bases, m, n_actions, divisor, bellman, out, prefetch_rows),
            _ => targets_fast_n::<0>(w, bases, m, n_actions, divisor, bellman, out, prefetch_rows),
        }
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn targets_fast_n<const A: usize>(
    w: &[f64],
    bases: &[u32],
    m: usize,
    n_actions: usize,
    divisor: Option<f64>,
    bellman: Option<(&[f64], &[bool], f64)>,
    out: &mut [f64],
    prefetch_rows: bool,
) {
    let n = out.len();
    let wp = w.as_ptr();
    let bp = bases.as_ptr();
    let max = |l: usize| {
        // SAFETY: row l < n is inside `bases` and its bases index `w` in bounds (precondition).
        let s = unsafe { max_action_sum_unchecked::<A>(wp, bp.add(l * m), m, n_actions) };
        match divisor {
            Some(d) => s / d,
            None => s,
        }
    };
    for l in 0..n {
        if prefetch_rows && l + PREFETCH_DISTANCE < n {
            // SAFETY: the row is inside `bases`.
            unsafe { prefetch_bases(wp, bp.add((l + PREFETCH_DISTANCE) * m), m, n_actions) };
        }
        // SAFETY: l < n ≤ the lengths of `out`, `rewards` and `terminal`.
        unsafe {
            *out.get_unchecked_mut(l) = match bellman {
                None => max(l),
                Some((rewards, terminal, discount)) => {
                    if *terminal.get_unchecked(l) {
                        *rewards.get_unchecked(l)
                    } else {
                        *rewards.get_unchecked(l) + discount * max(l)
                    }
                }
            };
        }
    }
}

/// The mark of a row that is not linked to the row before it (see [`targets_and_values_fast`]).
pub(crate) const UNLINKED: u32 = u32::MAX;

/// The target pass and the value pass in one: `targets` as [`targets_fast`] with Bellman
/// targets, and `values` as [`values_fast`] on `features`, where a linked row (`links[l]` = a,
/// the row's indices are row l − 1's bases + a) takes its sum from action a's sum of row l − 1's
/// bases, which the target pass computes anyway and whose terms and order are the same (hence
/// the same bits). The other rows sum their own indices. A terminal row whose successor is
/// linked still sums its bases (for the successor), although its target is its reward alone.
///
/// # Safety
/// `bases.len() == features.len() == targets.len() * m`, `values`, `links`, `rewards` and
/// `terminal` hold `targets.len()` entries; every base + n_actions − 1 and every feature index
/// below `w.len()`. (Links are read with bounds checks: a wrong link gives a wrong value, never
/// an out-of-bounds read.)
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn targets_and_values_fast(
    w: &[f64],
    bases: &[u32],
    features: &[u32],
    links: &[u32],
    m: usize,
    n_actions: usize,
    divisor: Option<f64>,
    bellman: (&[f64], &[bool], f64),
    targets: &mut [f64],
    values: &mut [f64],
    prefetch_rows: bool,
) {
    // SAFETY: forwarded precondition.
    unsafe {
        match n_actions {
            2 => fused_n::<2>(
                w,
                bases,
                features,
                links,
                m,
                divisor,
                bellman,
                targets,
                values,
                prefetch_rows,
            ),
            3 => fused_n::<3>(
                w,
                bases,
                features,
                links,
                m,
                divisor,
                bellman,
                targets,
                values,
                prefetch_rows,
            ),
            4 => fused_n::<4>(
                w,
                bases,
                features,
                links,
                m,
                divisor,
                bellman,
                targets,
                values,
                prefetch_rows,
            ),
            _ => fused_general(
                w,
                bases,
                features,
                links,
                m,
                n_actions,
                divisor,
                bellman,
                targets,
                values,
                prefetch_rows,
            ),
        }
    }
}

/// Divides by the readout's divisor, if any.
#[inline(always)]
fn read(s: f64, divisor: Option<f64>) -> f64 {
    match divisor {
        Some(d) => s / d,
        None => s,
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

/// The target of a row from the max of its action sums (as [`targets_fast_n`] computes it).
#[inline(always)]
fn target(reward: f64, terminal: bool, discount: f64, max: f64, divisor: Option<f64>) -> f64 {
    if terminal {
        reward
    } else {
        reward + discount * read(max, divisor)
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn fused_n<const A: usize>(
    w: &[f64],
    bases: &[u32],
    features: &[u32],
    links: &[u32],
    m: usize,
    divisor: Option<f64>,
    (rewards, terminal, discount): (&[f64], &[bool], f64),
    targets: &mut [f64],
    values: &mut [f64],
    prefetch_rows: bool,
) {
    let n = targets.len();
    let wp = w.as_ptr();
    let (bp, fp) = (bases.as_ptr(), features.as_ptr());
    // The action sums of the previous row's bases (valid whenever the current row is linked:
    // the previous row then needed its sums).
    let mut prev = [0.0f64; A];
    for l in 0..n {
        // SAFETY (the whole body): rows l < n are inside `bases` and `features`, their indices
        // (bases + A − 1) are below `w.len()`, and l < n is inside every other slice, all by the
        // precondition.
        unsafe {
            if prefetch_rows && l + PREFETCH_DISTANCE < n {
                prefetch_bases(wp, bp.add((l + PREFETCH_DISTANCE) * m), m, A);
            }
            let link = *links.get_unchecked(l);
            let v = if link == UNLINKED {
                sum_row_unchecked(wp, fp.add(l * m), m)
            } else {
                prev[link as usize]
            };
            *values.get_unchecked_mut(l) = read(v, divisor);
            let t = *terminal.get_unchecked(l);
            let r = *rewards.get_unchecked(l);
            *targets.get_unchecked_mut(l) = if needs_sums(terminal, links, l, n) {
                prev = action_sums_unchecked::<A>(wp, bp.add(l * m), m);
                let mut best = f64::NEG_INFINITY;
                for s in prev {
                    best = max_update(best, s);
                }
                target(r, t, discount, best, divisor)
            } else {
                r
            };
        }
    }
}

#[allow(clippy::too_many_arguments)]
unsafe fn fused_general(
    w: &[f64],
    bases: &[u32],
    features: &[u32],
    links: &[u32],
    m: usize,
    n_actions: usize,
    divisor: Option<f64>,
    (rewards, terminal, discount): (&[f64], &[bool], f64),
    targets: &mut [f64],
    values: &mut [f64],
    prefetch_rows: bool,
) {
    let n = targets.len();
    let wp = w.as_ptr();
    let (bp, fp) = (bases.as_ptr(), features.as_ptr());
    let mut prev = vec![0.0f64; n_actions];
    for l in 0..n {
        // SAFETY (the whole body): as in `fused_n`, with n_actions for A.
        unsafe {
            if prefetch_rows && l + PREFETCH_DISTANCE < n {
                prefetch_bases(wp, bp.add((l + PREFETCH_DISTANCE) * m), m, n_actions);
            }
            let link = *links.get_unchecked(l);
            let v = if link == UNLINKED {
                sum_row_unchecked(wp, fp.add(l * m), m)
            } else {
                prev[link as usize]
            };
            *values.get_unchecked_mut(l) = read(v, divisor);
            let t = *terminal.get_unchecked(l);
            let r = *rewards.get_unchecked(l);
            *targets.get_unchecked_mut(l) = if needs_sums(terminal, links, l, n) {
                let mut best = f64::NEG_INFINITY;
                for (a, p) in prev.iter_mut().enumerate() {
                    *p = action_sum_unchecked(wp, bp.add(l * m), m, a);
                    best = max_update(best, *p);
                }
                target(r, t, discount, best, divisor)
            } else {
                r
            };
        }
    }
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

/// How an averager pass over the transposed index repeats TF.
#[derive(Clone, Copy)]
pub(crate) enum Repeat {
    /// `d` passes over rows 0..n ([`Sequence::Sweeps`]).
    Sweeps(usize),
    /// Each row `d` times in a row ([`Sequence::Consecutive`]).
    Consecutive(usize),
}

/// Features updated side by side by [`average_transposed`]: 16 independent chains of dependent
/// multiply-adds, four AVX registers (eight SSE2 registers), enough to hide the latency of each
/// chain.
const BLOCK: usize = 16;

/// At most this many steps of a block are gathered at once (a buffer of α·y of at most 1 MiB,
/// which stays in L2 while the sweeps run over it). A block whose lists are longer gathers each
/// sweep again, chunk by chunk.
const CHUNK: usize = 8_192;

/// How many row ids ahead the gather of [`average_transposed`] prefetches the targets.
const GATHER_PREFETCH: usize = 16;

/// Steps per tile of the gather: a tile of α·y (4 KiB) stays in L1 while its lanes fill it.
const GATHER_TILE: usize = 128;

/// The averager rule (4) over TF, weight by weight: the same updates as [`present`] with
/// [`Averager`] in `Sweeps` or `Consecutive` order, hence the same bits.
///
/// Why it is the same: an averager update of weight i reads only w_i, the pattern's target and
/// the "updated" flag of i, so the final weights depend, weight by weight, only on the sequence of
/// targets of the patterns that activate that weight, in presentation order. For
/// `Sweeps(d)` that sequence is the weight's row list (ascending, as the transposed index holds
/// it) d times; for `Consecutive(d)` each entry of the list d times in a row. Running the
/// sequences of [`BLOCK`] weights side by side performs, per weight, the same operations
/// (`w = y` on a first update, else `keep · w + α·y` with `keep = 1 − α` and `α·y` rounded
/// as in [`Averager`]; never fused) in the same order.
///
/// A block's weights have lists of about the same length (the index orders features by length);
/// a weight whose list has ended steps with `1 · w + (−0)`, which returns every w exactly
/// (−0.0, infinities and NaN payloads included).
///
/// `simd`: use AVX where the CPU has it (the same bits: multiplication and addition are
/// correctly rounded whatever the instruction set, and nothing is fused).
///
/// # Panics
/// If a feature of `t` is not below `w.len()` and below 64 · `updated.len()`, or a row not below
/// `targets.len()` (the callers establish both from the matrix's recorded maximum).
pub(crate) fn average_transposed(
    t: &Transposed,
    w: &mut [f64],
    updated: &mut [u64],
    targets: &[f64],
    alpha: f64,
    repeat: Repeat,
    simd: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if simd && std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX, as checked just above.
        unsafe { average_transposed_avx(t, w, updated, targets, alpha, repeat) };
        return;
    }
    let _ = simd;
    average_transposed_lanes(t, w, updated, targets, alpha, repeat);
}

/// [`average_transposed_lanes`] compiled for AVX.
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn average_transposed_avx(
    t: &Transposed,
    w: &mut [f64],
    updated: &mut [u64],
    targets: &[f64],
    alpha: f64,
    repeat: Repeat,
) {
    average_transposed_lanes(t, w, updated, targets, alpha, repeat);
}

/// One step of every lane with the common factor `keep`.
#[inline(always)]
fn step_keep(wl: &mut [f64; BLOCK], keep: f64, a: &[f64]) {
    let a: &[f64; BLOCK] = a.try_into().expect("a block of steps");
    for j in 0..BLOCK {
        wl[j] = keep * wl[j] + a[j];
    }
}

/// One step of every lane, where the lanes from `ended` on have reached the end of their
/// lists: they step with the factor 1 (and their α·y entries are −0).
#[inline(always)]
fn step_tail(wl: &mut [f64; BLOCK], keep: f64, step: usize, len: &[usize; BLOCK], a: &[f64]) {
    let a: &[f64; BLOCK] = a.try_into().expect("a block of steps");
    for j in 0..BLOCK {
        let k = if step < len[j] { keep } else { 1.0 };
        wl[j] = k * wl[j] + a[j];
    }
}

/// One block of [`average_transposed`]: up to [`BLOCK`] features and their row lists.
struct Block {
    /// The lanes in use; lanes past them have empty lists (they step as the identity and are not
    /// written back).
    lanes: usize,
    /// Where each lane's list starts in `Transposed::rows`, and its length.
    start: [usize; BLOCK],
    len: [usize; BLOCK],
    /// The shortest and the longest list.
    lmin: usize,
    lmax: usize,
    /// Whether the lane's weight has not been updated since initialisation, and the target of
    /// its first row.
    fresh: [bool; BLOCK],
    y0: [f64; BLOCK],
}

/// Fills `abuf` with α·y of the steps t0..t1 of every lane (−0 past a lane's end). Tile by tile
/// and lane by lane within a tile: each lane's row ids stream in order, the target reads are
/// independent of each other (and prefetched a few ahead: the hardware cannot see through the
/// row ids), and the tile being written stays in L1.
#[inline(always)]
fn gather(
    blk: &Block,
    rows: &[u32],
    targets: &[f64],
    alpha: f64,
    abuf: &mut [f64],
    t0: usize,
    t1: usize,
) {
    let tp = targets.as_ptr();
    let mut s0 = t0;
    while s0 < t1 {
        let s1 = (s0 + GATHER_TILE).min(t1);
        for j in 0..BLOCK {
            let list = &rows[blk.start[j]..blk.start[j] + blk.len[j]];
            let real = blk.len[j].clamp(s0, s1);
            for step in s0..real {
                if let Some(&ahead) = list.get(step + GATHER_PREFETCH) {
                    prefetch(tp.wrapping_add(ahead as usize));
                }
                abuf[(step - t0) * BLOCK + j] = alpha * targets[list[step] as usize];
            }
            for step in real..s1 {
                abuf[(step - t0) * BLOCK + j] = -0.0;
            }
        }
        s0 = s1;
    }
}

/// The first update of every lane (step 0 of the first pass): w = y for a weight never updated
/// since initialisation, else the rule.
#[inline(always)]
fn first(blk: &Block, wl: &mut [f64; BLOCK], keep: f64, abuf: &[f64]) {
    for j in 0..blk.lanes {
        wl[j] = if blk.fresh[j] {
            blk.y0[j]
        } else {
            keep * wl[j] + abuf[j]
        };
    }
}

/// Steps s..t1 of the chunk gathered from step t0 on, each `reps` times.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run(
    blk: &Block,
    wl: &mut [f64; BLOCK],
    keep: f64,
    abuf: &[f64],
    t0: usize,
    s: usize,
    t1: usize,
    reps: usize,
) {
    let hot = blk.lmin.clamp(s, t1);
    for a in abuf[(s - t0) * BLOCK..(hot - t0) * BLOCK].chunks_exact(BLOCK) {
        for _ in 0..reps {
            step_keep(wl, keep, a);
        }
    }
    let tail = abuf[(hot - t0) * BLOCK..(t1 - t0) * BLOCK].chunks_exact(BLOCK);
    for (step, a) in (hot..t1).zip(tail) {
        for _ in 0..reps {
            step_tail(wl, keep, step, &blk.len, a);
        }
    }
}

#[inline(always)]
fn average_transposed_lanes(
    t: &Transposed,
    w: &mut [f64],
    updated: &mut [u64],
    targets: &[f64],
    alpha: f64,
    repeat: Repeat,
) {
    let d = match repeat {
        Repeat::Sweeps(d) | Repeat::Consecutive(d) => d,
    };
    if d == 0 {
        return;
    }
    // The factors of `Averager::factors`, computed the same way.
    let keep = 1.0 - alpha;
    // Sized for the longest list (up to CHUNK steps).
    let longest = t.starts.windows(2).map(|s| s[1] - s[0]).max().unwrap_or(0);
    let mut abuf = vec![0.0f64; BLOCK * longest.min(CHUNK)];
    let n_blocked = t.features.len();
    let mut b = 0;
    while b < n_blocked {
        let mut blk = Block {
            lanes: BLOCK.min(n_blocked - b),
            start: [0; BLOCK],
            len: [0; BLOCK],
            lmin: 0,
            lmax: 0,
            fresh: [false; BLOCK],
            y0: [0.0; BLOCK],
        };
        let mut wl = [0.0f64; BLOCK];
        for j in 0..blk.lanes {
            let f = t.features[b + j] as usize;
            blk.start[j] = t.starts[b + j];
            blk.len[j] = t.starts[b + j + 1] - blk.start[j];
            wl[j] = w[f];
            blk.fresh[j] = updated[f >> 6] & (1u64 << (f & 63)) == 0;
            blk.y0[j] = targets[t.rows[blk.start[j]] as usize];
        }
        blk.lmin = blk.len.iter().copied().min().unwrap_or(0);
        blk.lmax = blk.len.iter().copied().max().unwrap_or(0);
        let (lmax, rows) = (blk.lmax, t.rows.as_slice());
        match repeat {
            Repeat::Sweeps(d) => {
                let single = lmax <= CHUNK;
                for pass in 0..d {
                    let mut t0 = 0;
                    while t0 < lmax {
                        let t1 = (t0 + CHUNK).min(lmax);
                        if pass == 0 || !single {
                            gather(&blk, rows, targets, alpha, &mut abuf, t0, t1);
                        }
                        let mut s = t0;
                        if pass == 0 && t0 == 0 {
                            first(&blk, &mut wl, keep, &abuf);
                            s = 1;
                        }
                        run(&blk, &mut wl, keep, &abuf, t0, s, t1, 1);
                        t0 = t1;
                    }
                }
            }
            Repeat::Consecutive(d) => {
                let mut t0 = 0;
                while t0 < lmax {
                    let t1 = (t0 + CHUNK).min(lmax);
                    gather(&blk, rows, targets, alpha, &mut abuf, t0, t1);
                    let mut s = t0;
                    if t0 == 0 {
                        first(&blk, &mut wl, keep, &abuf);
                        for _ in 1..d {
                            step_tail(&mut wl, keep, 0, &blk.len, &abuf[..BLOCK]);
                        }
                        s = 1;
                    }
                    run(&blk, &mut wl, keep, &abuf, t0, s, t1, d);
                    t0 = t1;
                }
            }
        }
        for (&f, &v) in t.features[b..b + blk.lanes].iter().zip(&wl) {
            let f = f as usize;
            w[f] = v;
            updated[f >> 6] |= 1u64 << (f & 63);
        }
        b += blk.lanes;
    }
}
