//! The AVX-512 kernel on 256-bit vectors (AVX-512 VL: four f64 lanes with mask registers and
//! `compress`) for the partition of a node of two attributes, which also finds the children's
//! attribute bounds on the way. It is used only where [`available`] says the CPU has the
//! instructions; the portable code in `partition.rs` is the reference and the fallback, and the
//! kernel gives the same rows in the same positions (the unit test below compares them on random
//! data). The score sums and the range pass run the AVX2 kernels of `avx2.rs` on such a CPU too.
//! 512-bit vectors were measured slower here: the whole iteration ran slower with them
//! (`docs/performance.md`).

use crate::partition::{Rows2, Rows2Mut};
use std::arch::x86_64::{
    __m128i, __m256d, __mmask8, _CMP_LE_OQ, _mm_loadu_si128, _mm_mask_storeu_epi32,
    _mm_maskz_compress_epi32, _mm_shuffle_epi32, _mm256_cmp_pd_mask, _mm256_loadu_pd,
    _mm256_mask_max_pd, _mm256_mask_min_pd, _mm256_mask_storeu_pd, _mm256_maskz_compress_pd,
    _mm256_permute4x64_pd, _mm256_set1_pd, _mm256_storeu_pd,
};

/// Whether the CPU runs the kernels of this module (AVX-512 F and VL).
pub(crate) fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512vl")
}

/// The smallest and largest value of each attribute among a child's rows: minima of attributes
/// 0 and 1, then maxima (the layout of growing's bounds). The extremes are the exact ones; of
/// equal values either may be kept, so that a bound of ±0 may have the other sign than a pass
/// in row order gives (the caller recomputes a bound that is zero).
pub(crate) type Bounds2 = [f64; 4];

/// Growing's partition of a node of two attributes (`tree::partition`): the rows with
/// attribute `feature` ≤ `cut` forward from the start of `dst`, in their order, the others
/// backward from its end (the first of them last), and the children's bounds found on the way.
/// Returns the number of rows that go left and the bounds of the left and the right child.
///
/// # Panics
/// If the slices are not all of one length, or `feature` > 1.
pub(crate) fn partition2(
    feature: usize,
    cut: f64,
    src: &Rows2<'_>,
    dst: &mut Rows2Mut<'_>,
) -> (usize, Bounds2, Bounds2) {
    let n = src.y.len();
    assert!(feature < 2);
    assert!(src.x.iter().all(|c| c.len() == n) && src.index.len() == n);
    assert!(dst.x.iter().all(|c| c.len() == n) && dst.y.len() == n && dst.index.len() == n);
    assert!(available());
    // SAFETY: the CPU has AVX-512 F and VL (asserted above), and every slice holds `n` values
    // (asserted above), which is what `partition2_avx512` requires.
    #[allow(unsafe_code)]
    unsafe {
        partition2_avx512(feature, cut, src, dst)
    }
}

/// [`partition2`]'s body.
///
/// # Safety
/// The CPU must have AVX-512 F and VL, and every slice of `src` and `dst` must hold
/// `src.y.len()` values.
#[allow(unsafe_code)]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn partition2_avx512(
    feature: usize,
    cut: f64,
    src: &Rows2<'_>,
    dst: &mut Rows2Mut<'_>,
) -> (usize, Bounds2, Bounds2) {
    let n = src.y.len();
    let cut_v = _mm256_set1_pd(cut);
    let inf = _mm256_set1_pd(f64::INFINITY);
    let ninf = _mm256_set1_pd(f64::NEG_INFINITY);
    // Per child (left, right), per attribute.
    let (mut lo, mut hi) = ([[inf; 2]; 2], [[ninf; 2]; 2]);
    let (mut left, mut right) = (0usize, n);
    let mut i = 0;
    let (sx0, sx1, sy, si) = src.pointers();
    let (dx0, dx1, dy, di) = dst.pointers();
    while i + 4 <= n {
        // SAFETY (for every load and store of the loop): rows i..i + 4 exist (i + 4 ≤ n). The
        // stores write positions left..left + nl and right − nr..right, which lie in 0..n: the
        // rows not yet moved number right − left ≥ 4 before the block (left + rows moved +
        // (n − right) = i), so right − 4 ≥ left ≥ 0 and the masked lanes stay in the block's
        // four positions from `left` or up to `right`.
        let (v0, v1, vy, vi) = unsafe {
            (
                _mm256_loadu_pd(sx0.add(i)),
                _mm256_loadu_pd(sx1.add(i)),
                _mm256_loadu_pd(sy.add(i)),
                _mm_loadu_si128(si.add(i).cast::<__m128i>()),
            )
        };
        let split = if feature == 0 { v0 } else { v1 };
        let to_left: __mmask8 = _mm256_cmp_pd_mask::<_CMP_LE_OQ>(split, cut_v);
        let to_right = !to_left & 0x0f;
        let nl = to_left.count_ones() as usize;
        // The low nl lanes; the right side's nr = 4 − nl rows fill the high lanes, reversed
        // (lane l takes lane 3 − l), the first of them last.
        let low = ((1u8 << nl) - 1) as __mmask8;
        let high = !low & 0x0f;
        let store = |d: *mut f64, v: __m256d| {
            // SAFETY: see the loop's first comment.
            unsafe {
                _mm256_mask_storeu_pd(d.add(left), low, _mm256_maskz_compress_pd(to_left, v));
                let r =
                    _mm256_permute4x64_pd::<0b00_01_10_11>(_mm256_maskz_compress_pd(to_right, v));
                _mm256_mask_storeu_pd(d.add(right - 4), high, r);
            }
        };
        store(dx0, v0);
        store(dx1, v1);
        store(dy, vy);
        // SAFETY: see the loop's first comment.
        unsafe {
            let l = _mm_maskz_compress_epi32(to_left, vi);
            _mm_mask_storeu_epi32(di.add(left).cast::<i32>(), low, l);
            let r = _mm_shuffle_epi32::<0b00_01_10_11>(_mm_maskz_compress_epi32(to_right, vi));
            _mm_mask_storeu_epi32(di.add(right - 4).cast::<i32>(), high, r);
        }
        for (j, v) in [v0, v1].into_iter().enumerate() {
            lo[0][j] = _mm256_mask_min_pd(lo[0][j], to_left, v, lo[0][j]);
            hi[0][j] = _mm256_mask_max_pd(hi[0][j], to_left, v, hi[0][j]);
            lo[1][j] = _mm256_mask_min_pd(lo[1][j], to_right, v, lo[1][j]);
            hi[1][j] = _mm256_mask_max_pd(hi[1][j], to_right, v, hi[1][j]);
        }
        left += nl;
        right -= 4 - nl;
        i += 4;
    }
    let mut bounds = [[0.0; 4]; 2];
    let fold = |v: __m256d, f: fn(f64, f64) -> f64| {
        let mut a = [0.0; 4];
        // SAFETY: `a` holds four values.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        f(f(a[0], a[1]), f(a[2], a[3]))
    };
    for c in 0..2 {
        for j in 0..2 {
            bounds[c][j] = fold(lo[c][j], f64::min);
            bounds[c][2 + j] = fold(hi[c][j], f64::max);
        }
    }
    // The last rows one at a time, as the portable partition moves them.
    for i in i..n {
        let (x0, x1, y, index) = (src.x[0][i], src.x[1][i], src.y[i], src.index[i]);
        let goes_left = [x0, x1][feature] <= cut;
        let (to, c) = if goes_left {
            left += 1;
            (left - 1, 0)
        } else {
            right -= 1;
            (right, 1)
        };
        dst.x[0][to] = x0;
        dst.x[1][to] = x1;
        dst.y[to] = y;
        dst.index[to] = index;
        let b = &mut bounds[c];
        for (j, v) in [x0, x1].into_iter().enumerate() {
            b[j] = if v < b[j] { v } else { b[j] };
            b[2 + j] = if v > b[2 + j] { v } else { b[2 + j] };
        }
    }
    debug_assert_eq!(left, right);
    (left, bounds[0], bounds[1])
}

#[cfg(test)]
pub(crate) mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// Rows with repeated values and signed zeros, so that ties and the zero bounds occur.
    pub(crate) fn column(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
        (0..n)
            .map(|_| match rng.random_range(0..6) {
                0 => 0.0,
                1 => -0.0,
                2 => 0.5,
                _ => rng.random::<f64>() - 0.5,
            })
            .collect()
    }

    /// The partition of `partition.rs`, one row at a time.
    fn reference2(
        feature: usize,
        cut: f64,
        src: &Rows2<'_>,
    ) -> (usize, Vec<f64>, Vec<f64>, Vec<f64>, Vec<u32>) {
        let n = src.y.len();
        let (mut d0, mut d1, mut dy, mut di) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0; n]);
        let (mut left, mut right) = (0, n);
        for i in 0..n {
            let to = if src.x[feature][i] <= cut {
                left += 1;
                left - 1
            } else {
                right -= 1;
                right
            };
            d0[to] = src.x[0][i];
            d1[to] = src.x[1][i];
            dy[to] = src.y[i];
            di[to] = src.index[i];
        }
        (left, d0, d1, dy, di)
    }

    fn exact_range(v: &[f64]) -> (f64, f64) {
        let lo = v.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        let hi = v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        (lo, hi)
    }

    /// Checks a partition kernel against [`reference2`] on random nodes of 0 to 1,001 rows (with
    /// ties, signed zeros and cuts at zero and outside the values), and the bounds it gives, if
    /// any, against the exact extremes of each child.
    pub(crate) fn check_partition(
        seed: u64,
        partition: impl Fn(
            usize,
            f64,
            &Rows2<'_>,
            &mut Rows2Mut<'_>,
        ) -> (usize, Option<(Bounds2, Bounds2)>),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for n in (0..40).chain([63, 64, 65, 200, 1001]) {
            for feature in 0..2 {
                let x = [column(&mut rng, n), column(&mut rng, n)];
                let y: Vec<f64> = (0..n).map(|_| rng.random()).collect();
                let index: Vec<u32> = (0..n as u32).map(|i| i * 7 + 1).collect();
                let cut = [0.0, -0.0, 0.5, 0.1, -0.3, 2.0, -2.0][rng.random_range(0..7)];
                let src = Rows2 {
                    x: [&x[0], &x[1]],
                    y: &y,
                    index: &index,
                };
                let (left, r0, r1, ry, ri) = reference2(feature, cut, &src);
                let (mut d0, mut d1, mut dy, mut di) =
                    (vec![9.0; n], vec![9.0; n], vec![9.0; n], vec![9; n]);
                let mut dst = Rows2Mut {
                    x: [&mut d0, &mut d1],
                    y: &mut dy,
                    index: &mut di,
                };
                let (l, bounds) = partition(feature, cut, &src, &mut dst);
                assert_eq!(l, left, "n {n}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&d0), bits(&r0), "n {n}");
                assert_eq!(bits(&d1), bits(&r1), "n {n}");
                assert_eq!(bits(&dy), bits(&ry), "n {n}");
                assert_eq!(di, ri, "n {n}");
                let Some((bl, br)) = bounds else { continue };
                for (b, range) in [(bl, 0..left), (br, left..n)] {
                    if range.is_empty() {
                        continue;
                    }
                    for (j, c) in [&r0, &r1].into_iter().enumerate() {
                        let (lo, hi) = exact_range(&c[range.clone()]);
                        assert_eq!((b[j], b[2 + j]), (lo, hi), "n {n}");
                    }
                }
            }
        }
    }

    #[test]
    fn growing_partition_moves_the_rows_as_the_portable_one() {
        if available() {
            check_partition(3, |feature, cut, src, dst| {
                let (left, l, r) = partition2(feature, cut, src, dst);
                (left, Some((l, r)))
            });
        }
    }
}
