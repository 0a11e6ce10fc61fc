//! The partition of a node's rows between its two children, in the flat buffers of a grower:
//! the portable loop, the AVX-512 kernel's wrapper and the branch-free destination of a row.

/// Moves the rows `start..end` of the source buffers (`xs` by column, `ys`, `is`) to the same
/// positions of the destination buffers, those with `split_column` ≤ `cut` forward from
/// `start`, the others backward from `end`, and returns where the right side begins.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn partition(
    n: usize,
    dim: usize,
    start: usize,
    end: usize,
    split_column: &[f64],
    cut: f64,
    (xs, ys, is): (&[f64], &[f64], &[u32]),
    (xd, yd, id): (&mut [f64], &mut [f64], &mut [u32]),
) -> usize {
    let size = end - start;
    let (ys, is) = (&ys[start..end], &is[start..end]);
    let (yd, id) = (&mut yd[start..end], &mut id[start..end]);
    let mut left = 0usize;
    let mut right = size;
    if dim == 2 {
        let (x0, x1) = (&xs[start..end], &xs[n + start..n + end]);
        let (d0, d1) = xd.split_at_mut(n);
        let (d0, d1) = (&mut d0[start..end], &mut d1[start..end]);
        // Each row is written at both ends and only one end moves on: a write at the end that
        // stays is overwritten by the next row to go there, or is the same row.
        for i in 0..size {
            let goes_left = split_column[i] <= cut;
            let (a, b) = (left, right - 1);
            d0[a] = x0[i];
            d0[b] = x0[i];
            d1[a] = x1[i];
            d1[b] = x1[i];
            yd[a] = ys[i];
            yd[b] = ys[i];
            id[a] = is[i];
            id[b] = is[i];
            left += usize::from(goes_left);
            right -= usize::from(!goes_left);
        }
    } else {
        for i in 0..size {
            let to = destination(split_column[i] <= cut, &mut left, &mut right);
            for j in 0..dim {
                xd[j * n + start + to] = xs[j * n + start + i];
            }
            yd[to] = ys[i];
            id[to] = is[i];
        }
    }
    debug_assert_eq!(left, right);
    start + left
}

/// [`partition`] of a node of two attributes with the AVX-512 kernel (the same rows in the same
/// positions), which also gives the children's bounds (left, right).
#[cfg(target_arch = "x86_64")]
#[allow(clippy::type_complexity)]
pub(crate) fn partition_avx512(
    n: usize,
    start: usize,
    end: usize,
    feature: usize,
    cut: f64,
    (xs, ys, is): (&[f64], &[f64], &[u32]),
    (xd, yd, id): (&mut [f64], &mut [f64], &mut [u32]),
) -> (usize, Option<([f64; 4], [f64; 4])>) {
    use crate::avx512::{Rows2, Rows2Mut, partition2};
    let (d0, d1) = xd.split_at_mut(n);
    let src = Rows2 {
        x: [&xs[start..end], &xs[n + start..n + end]],
        y: &ys[start..end],
        index: &is[start..end],
    };
    let mut dst = Rows2Mut {
        x: [&mut d0[start..end], &mut d1[start..end]],
        y: &mut yd[start..end],
        index: &mut id[start..end],
    };
    let (left, l, r) = partition2(feature, cut, &src, &mut dst);
    (start + left, Some((l, r)))
}

/// The stand-in for other targets: never called (`avx512` is false there).
#[cfg(not(target_arch = "x86_64"))]
#[allow(clippy::type_complexity)]
pub(crate) fn partition_avx512(
    _: usize,
    _: usize,
    _: usize,
    _: usize,
    _: f64,
    _: (&[f64], &[f64], &[u32]),
    _: (&mut [f64], &mut [f64], &mut [u32]),
) -> (usize, Option<([f64; 4], [f64; 4])>) {
    unreachable!("AVX-512 exists on x86_64 only")
}

/// The position of the next row, `left` if it goes left (and `left` moves on), else `right − 1`
/// (and `right` moves back); branch-free, since the side is unpredictable.
#[inline(always)]
pub(crate) fn destination(goes_left: bool, left: &mut usize, right: &mut usize) -> usize {
    // `black_box` keeps the compiler from turning the mask back into a branch, which would be
    // mispredicted for about every other row.
    let mask = std::hint::black_box(0usize.wrapping_sub(usize::from(goes_left)));
    let to = (*left & mask) | ((*right - 1) & !mask);
    *left += usize::from(goes_left);
    *right -= usize::from(!goes_left);
    to
}
