//! The partition of a node's rows between its two children, in the flat buffers of a grower:
//! the portable loops, the choice of vector kernels and their entry, the rows of a node of two
//! attributes, and the branch-free destination of a row.

/// Moves the rows `start..end` of the source buffers (`xs` by column, `ys`, `is`) to the same
/// positions of the destination buffers, those with attribute `feature` ≤ `cut` forward from
/// `start`, the others backward from `end`, and returns where the right side begins; a node of
/// two attributes with the `kernels` given (the same rows in the same positions), the AVX-512
/// one also giving the children's bounds (left, right).
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[inline(always)]
pub(crate) fn partition(
    kernels: Kernels,
    n: usize,
    dim: usize,
    start: usize,
    end: usize,
    feature: usize,
    cut: f64,
    (xs, ys, is): (&[f64], &[f64], &[u32]),
    (xd, yd, id): (&mut [f64], &mut [f64], &mut [u32]),
) -> (usize, Option<([f64; 4], [f64; 4])>) {
    let size = end - start;
    let (ys, is) = (&ys[start..end], &is[start..end]);
    let (yd, id) = (&mut yd[start..end], &mut id[start..end]);
    if dim == 2 {
        let (d0, d1) = xd.split_at_mut(n);
        let src = Rows2 {
            x: [&xs[start..end], &xs[n + start..n + end]],
            y: ys,
            index: is,
        };
        let mut dst = Rows2Mut {
            x: [&mut d0[start..end], &mut d1[start..end]],
            y: yd,
            index: id,
        };
        return match kernels {
            #[cfg(target_arch = "x86_64")]
            Kernels::Avx512 => {
                let (left, l, r) = crate::avx512::partition2(feature, cut, &src, &mut dst);
                (start + left, Some((l, r)))
            }
            #[cfg(target_arch = "x86_64")]
            Kernels::Avx2 => (
                start + crate::avx2::partition2(feature, cut, &src, &mut dst),
                None,
            ),
            Kernels::Portable => (
                start + move_rows2(feature, cut, &src, &mut dst, 0, 0, size),
                None,
            ),
        };
    }
    let split_column = &xs[feature * n + start..feature * n + end];
    let (mut left, mut right) = (0usize, size);
    for i in 0..size {
        let to = destination(split_column[i] <= cut, &mut left, &mut right);
        for j in 0..dim {
            xd[j * n + start + to] = xs[j * n + start + i];
        }
        yd[to] = ys[i];
        id[to] = is[i];
    }
    debug_assert_eq!(left, right);
    (start + left, None)
}

/// The portable partition of a node of two attributes from row `from` on, its left side
/// ending at `left` and its right side beginning at `right` so far (0 and the node's size for
/// the whole node); returns the number of rows that go left.
///
/// Each row is written at both ends and only one end moves on: a write at the end that stays is
/// overwritten by the next row to go there, or is the same row.
#[inline(always)]
pub(crate) fn move_rows2(
    feature: usize,
    cut: f64,
    src: &Rows2<'_>,
    dst: &mut Rows2Mut<'_>,
    from: usize,
    mut left: usize,
    mut right: usize,
) -> usize {
    let size = src.y.len();
    let split_column = src.x[feature];
    let ([x0, x1], ys, is) = (src.x, src.y, src.index);
    let [d0, d1] = &mut dst.x;
    let (yd, id) = (&mut *dst.y, &mut *dst.index);
    for i in from..size {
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
    debug_assert_eq!(left, right);
    left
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

/// A node's rows of two attributes to read: the columns, the outputs and the sample indices,
/// all of the node's length.
pub(crate) struct Rows2<'a> {
    pub(crate) x: [&'a [f64]; 2],
    pub(crate) y: &'a [f64],
    pub(crate) index: &'a [u32],
}

/// The children's rows to write, at the same positions as [`Rows2`].
pub(crate) struct Rows2Mut<'a> {
    pub(crate) x: [&'a mut [f64]; 2],
    pub(crate) y: &'a mut [f64],
    pub(crate) index: &'a mut [u32],
}

#[cfg(target_arch = "x86_64")]
impl Rows2<'_> {
    /// Where the columns, the outputs and the indices begin, for the kernels' loads.
    pub(crate) fn pointers(&self) -> (*const f64, *const f64, *const f64, *const u32) {
        let [x0, x1] = self.x;
        (
            x0.as_ptr(),
            x1.as_ptr(),
            self.y.as_ptr(),
            self.index.as_ptr(),
        )
    }
}

#[cfg(target_arch = "x86_64")]
impl Rows2Mut<'_> {
    /// Where the columns, the outputs and the indices begin, for the kernels' stores.
    pub(crate) fn pointers(&mut self) -> (*mut f64, *mut f64, *mut f64, *mut u32) {
        let [x0, x1] = &mut self.x;
        let (y, index) = (self.y.as_mut_ptr(), self.index.as_mut_ptr());
        (x0.as_mut_ptr(), x1.as_mut_ptr(), y, index)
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
