//! The partition of a node's rows between its two children, in the flat buffers of a grower:
//! the portable loop, the choice of vector kernels and their wrapper, and the branch-free
//! destination of a row.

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

/// The vector kernels that the CPU runs for the passes over a node of two attributes, chosen
/// once per tree: AVX-512 (F and VL, `avx512.rs`) where it exists, else AVX2 (`avx2.rs`), else
/// none (the portable loops). Every choice gives the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kernels {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Kernels {
    /// The best kernels this CPU runs.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if crate::avx512::available() {
                return Kernels::Avx512;
            }
            if crate::avx2::available() {
                return Kernels::Avx2;
            }
        }
        Kernels::Portable
    }
}

/// [`partition`] of a node of two attributes with a vector kernel (the same rows in the same
/// positions); the AVX-512 kernel also gives the children's bounds (left, right).
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub(crate) fn partition_vector(
    kernels: Kernels,
    n: usize,
    start: usize,
    end: usize,
    feature: usize,
    cut: f64,
    (xs, ys, is): (&[f64], &[f64], &[u32]),
    (xd, yd, id): (&mut [f64], &mut [f64], &mut [u32]),
) -> (usize, Option<([f64; 4], [f64; 4])>) {
    #[cfg(target_arch = "x86_64")]
    {
        use crate::avx512::{Rows2, Rows2Mut};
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
        match kernels {
            Kernels::Avx512 => {
                let (left, l, r) = crate::avx512::partition2(feature, cut, &src, &mut dst);
                (start + left, Some((l, r)))
            }
            Kernels::Avx2 => (
                start + crate::avx2::partition2(feature, cut, &src, &mut dst),
                None,
            ),
            Kernels::Portable => unreachable!("a vector kernel"),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (kernels, n, start, end, feature, cut, xs, ys, is, xd, yd, id);
        unreachable!("vector kernels exist on x86_64 only")
    }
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
