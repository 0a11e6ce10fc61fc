//! Scoring a node's split candidates: the sums and counts of Geurts et al.'s variance-reduction
//! score, in passes of W lanes that the compiler vectorises.

use crate::partition::Kernels;

/// The candidate (attribute, cut point) of the largest score (the first of equal ones), the
/// candidates scored two at a time in one pass over the node's rows.
pub(crate) fn best_candidate<'a>(
    kernels: Kernels,
    candidates: &[(usize, f64)],
    column: impl Fn(usize) -> &'a [f64],
    y: &[f64],
) -> (usize, f64) {
    let size = y.len() as f64;
    let mut sum = None;
    let mut best = candidates[0];
    let mut best_score = f64::NEG_INFINITY;
    let mut consider = |(n_left, sum_left): (f64, f64), sum: f64, c: (usize, f64)| {
        let sum_right = sum - sum_left;
        let score = sum_left * sum_left / n_left + sum_right * sum_right / (size - n_left);
        if score > best_score {
            best_score = score;
            best = c;
        }
    };
    for pair in candidates.chunks(2) {
        match *pair {
            [a, b] => {
                let (xa, xb) = (column(a.0), column(b.0));
                let (total, sa, sb) = left_count_and_sum_2(kernels, xa, a.1, xb, b.1, y);
                let total = *sum.get_or_insert(total);
                consider(sa, total, a);
                consider(sb, total, b);
            }
            [a] => {
                let total = *sum.get_or_insert_with(|| lane_sum(y));
                consider(left_count_and_sum(column(a.0), y, a.1), total, a);
            }
            _ => unreachable!("chunks of 1 or 2"),
        }
    }
    best
}

/// Lanes of the vectorised passes.
pub(crate) const W: usize = 4;

/// The smallest and largest value of `v`: [`range_portable`], or a vector kernel with its lanes
/// if `kernels` names one.
pub(crate) fn range(kernels: Kernels, v: &[f64]) -> (f64, f64) {
    match kernels {
        #[cfg(target_arch = "x86_64")]
        Kernels::Avx2 | Kernels::Avx512 => crate::avx2::range(v),
        Kernels::Portable => range_portable(v),
    }
}

/// The smallest and largest value (in W lanes, a form the compiler vectorises).
pub(crate) fn range_portable(v: &[f64]) -> (f64, f64) {
    let mut lo = [f64::INFINITY; W];
    let mut hi = [f64::NEG_INFINITY; W];
    let chunks = v.chunks_exact(W);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..W {
            lo[l] = if c[l] < lo[l] { c[l] } else { lo[l] };
            hi[l] = if c[l] > hi[l] { c[l] } else { hi[l] };
        }
    }
    for (l, &v) in rest.iter().enumerate() {
        lo[l] = if v < lo[l] { v } else { lo[l] };
        hi[l] = if v > hi[l] { v } else { hi[l] };
    }
    let lo = lo.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let hi = hi.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    (lo, hi)
}

/// `y` if `left`, else +0.0: the select of the score sums, by a mask rather than a branch
/// (which side a row takes is unpredictable, and the compiler makes a select a branch unless
/// `black_box` keeps the mask a mask).
#[inline(always)]
pub(crate) fn keep(left: bool, y: f64) -> f64 {
    let mask = std::hint::black_box(0u64.wrapping_sub(u64::from(left)));
    f64::from_bits(y.to_bits() & mask)
}

/// The sum of `v` in W lanes (for scores only: leaf values are summed in row order).
fn lane_sum(v: &[f64]) -> f64 {
    let mut s = [0.0; W];
    let chunks = v.chunks_exact(W);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..W {
            s[l] += c[l];
        }
    }
    for (l, &v) in rest.iter().enumerate() {
        s[l] += v;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// The number of values of `column` at most `cut`, and the sum of their outputs `y`.
///
/// Candidates are compared by (Σ_l y)²/|S_l| + (Σ_r y)²/|S_r|, which orders them as Geurts et
/// al.'s relative variance reduction (var(S) − |S_l|/|S| var(S_l) − |S_r|/|S| var(S_r)) / var(S)
/// does: within one node var(S) and |S| are fixed, |S| var(S) = Σy² − (Σy)²/|S|, and
/// |S_l| var(S_l) + |S_r| var(S_r) = Σy² − (Σ_l y)²/|S_l| − (Σ_r y)²/|S_r|.
fn left_count_and_sum(column: &[f64], y: &[f64], cut: f64) -> (f64, f64) {
    let mut count = [0.0; W];
    let mut sum = [0.0; W];
    let xc = column.chunks_exact(W);
    let yc = y.chunks_exact(W);
    let (xr, yr) = (xc.remainder(), yc.remainder());
    // Branch-free: a mask keeps y or makes it +0.0 (the sides are unpredictable).
    let step = |count: &mut f64, sum: &mut f64, x: f64, y: f64| {
        let mask = 0u64.wrapping_sub(u64::from(x <= cut));
        *count += f64::from_bits(1f64.to_bits() & mask);
        *sum += f64::from_bits(y.to_bits() & mask);
    };
    for (xc, yc) in xc.zip(yc) {
        for l in 0..W {
            step(&mut count[l], &mut sum[l], xc[l], yc[l]);
        }
    }
    for l in 0..xr.len() {
        step(&mut count[l], &mut sum[l], xr[l], yr[l]);
    }
    (
        (count[0] + count[1]) + (count[2] + count[3]),
        (sum[0] + sum[1]) + (sum[2] + sum[3]),
    )
}

/// [`lane_sum`] of `y` and [`left_count_and_sum`] of two candidates, in one pass: a vector
/// kernel if `kernels` names one, else the portable pass (the same lanes, so the same bits).
fn left_count_and_sum_2(
    kernels: Kernels,
    xa: &[f64],
    cut_a: f64,
    xb: &[f64],
    cut_b: f64,
    y: &[f64],
) -> (f64, (f64, f64), (f64, f64)) {
    match kernels {
        #[cfg(target_arch = "x86_64")]
        Kernels::Avx2 | Kernels::Avx512 => {
            crate::avx2::left_count_and_sum_2(xa, cut_a, xb, cut_b, y)
        }
        Kernels::Portable => left_count_and_sum_2_portable(xa, cut_a, xb, cut_b, y),
    }
}

/// [`left_count_and_sum_2`] in portable code, the reference (the same lanes as [`lane_sum`] and
/// [`left_count_and_sum`], so the same bits: a count is an integer, exact in any order, and a
/// masked-out output adds ±0.0, which leaves a sum started at +0.0 unchanged, as the +0.0 of
/// the mask does).
pub(crate) fn left_count_and_sum_2_portable(
    xa: &[f64],
    cut_a: f64,
    xb: &[f64],
    cut_b: f64,
    y: &[f64],
) -> (f64, (f64, f64), (f64, f64)) {
    let mut total = [0.0; W];
    let (mut sum_a, mut sum_b) = ([0.0; W], [0.0; W]);
    let (mut count_a, mut count_b) = (0usize, 0usize);
    let len = y.len();
    let (xa, xb) = (&xa[..len], &xb[..len]);
    let (yc, ac, bc) = (y.chunks_exact(W), xa.chunks_exact(W), xb.chunks_exact(W));
    let (yr, ar, br) = (yc.remainder(), ac.remainder(), bc.remainder());
    for ((y, a), b) in yc.zip(ac).zip(bc) {
        for l in 0..W {
            total[l] += y[l];
            let (left_a, left_b) = (a[l] <= cut_a, b[l] <= cut_b);
            count_a += usize::from(left_a);
            count_b += usize::from(left_b);
            sum_a[l] += if left_a { y[l] } else { 0.0 };
            sum_b[l] += if left_b { y[l] } else { 0.0 };
        }
    }
    for l in 0..yr.len() {
        total[l] += yr[l];
        let (left_a, left_b) = (ar[l] <= cut_a, br[l] <= cut_b);
        count_a += usize::from(left_a);
        count_b += usize::from(left_b);
        sum_a[l] += if left_a { yr[l] } else { 0.0 };
        sum_b[l] += if left_b { yr[l] } else { 0.0 };
    }
    let fold = |s: [f64; W]| (s[0] + s[1]) + (s[2] + s[3]);
    (
        fold(total),
        (count_a as f64, fold(sum_a)),
        (count_b as f64, fold(sum_b)),
    )
}
