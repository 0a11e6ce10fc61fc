//! AVX2 kernels (four f64 lanes) for three passes over a node of growing: the partition of a
//! node of two attributes where the CPU has AVX2 but not AVX-512 (`avx512.rs` has that one), and,
//! on either CPU, the range pass and the sums that score two candidate cuts. AVX2 has no
//! `compress` and no cheap masked store, so the partition packs each block of four rows with a
//! permutation from a table indexed by the block's mask, and stores all four lanes at each end:
//! the lanes past the rows that go to a side land in positions not yet final, which later rows
//! overwrite (see [`partition2`]). The portable code in `partition.rs` and `split.rs` stays the
//! reference: the kernels give the same rows in the same positions, the same bounds and the same
//! sums in the same lanes (the unit tests below compare them on random data).

use std::arch::x86_64::{
    __m128i, __m256d, __m256i, _CMP_LE_OQ, _mm_loadu_si128, _mm_storeu_si128, _mm256_add_pd,
    _mm256_and_pd, _mm256_castpd_ps, _mm256_castps_pd, _mm256_castsi128_si256,
    _mm256_castsi256_si128, _mm256_cmp_pd, _mm256_loadu_pd, _mm256_loadu_si256, _mm256_max_pd,
    _mm256_min_pd, _mm256_movemask_pd, _mm256_permutevar8x32_epi32, _mm256_permutevar8x32_ps,
    _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd,
};

use crate::partition::{Rows2, Rows2Mut, move_rows2};

/// Whether the CPU runs the kernels of this module (AVX2).
pub(crate) fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// The permutations of a block of four rows, by the mask of the rows that go left (bit l for
/// lane l): `[left, right]`, each as 32-bit lane indices for `vpermps`/`vpermd`. `left` moves
/// the rows that go left to the low lanes in their order; `right` moves the others to the high
/// lanes reversed, the first of them to lane 3. `f64` lanes take two 32-bit lanes each (`wide`);
/// the sample indices one (`!wide`).
const fn permutations(wide: bool) -> [[[u32; 8]; 2]; 16] {
    let mut table = [[[0u32; 8]; 2]; 16];
    let mut mask = 0;
    while mask < 16 {
        let (mut n_left, mut n_right) = (0, 0);
        let mut lane = 0;
        while lane < 4 {
            let (side, to) = if mask & (1 << lane) != 0 {
                n_left += 1;
                (0, n_left - 1)
            } else {
                n_right += 1;
                (1, 4 - n_right)
            };
            if wide {
                table[mask][side][2 * to] = 2 * lane as u32;
                table[mask][side][2 * to + 1] = 2 * lane as u32 + 1;
            } else {
                table[mask][side][to] = lane as u32;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
}

/// [`permutations`] of the `f64` columns.
static WIDE: [[[u32; 8]; 2]; 16] = permutations(true);
/// [`permutations`] of the sample indices.
static NARROW: [[[u32; 8]; 2]; 16] = permutations(false);

/// Growing's partition of a node of two attributes (`partition::partition`): the rows with
/// attribute `feature` ≤ `cut` forward from the start of `dst` in their order, the others
/// backward from its end, the first of them last. Returns the number of rows that go left.
///
/// Each block of four rows is stored whole at both ends, `left..left + 4` and
/// `right − 4..right`, while at least eight rows are still to be moved: the two stores then lie
/// in the positions not yet final (`left..right`) and do not overlap, and each lane that holds no
/// row of that side lies in the positions still to be filled, so a later store overwrites it.
/// The last rows are moved one at a time by the portable loop.
///
/// # Panics
/// If the slices are not all of one length, or `feature` > 1.
pub(crate) fn partition2(
    feature: usize,
    cut: f64,
    src: &Rows2<'_>,
    dst: &mut Rows2Mut<'_>,
) -> usize {
    let n = src.y.len();
    assert!(feature < 2);
    assert!(src.x.iter().all(|c| c.len() == n) && src.index.len() == n);
    assert!(dst.x.iter().all(|c| c.len() == n) && dst.y.len() == n && dst.index.len() == n);
    assert!(available());
    // SAFETY: the CPU has AVX2 (asserted above), and every slice holds `n` values (asserted
    // above), which is what `partition2_avx2` requires.
    #[allow(unsafe_code)]
    let (left, right, moved) = unsafe { partition2_avx2(feature, cut, src, dst) };
    move_rows2(feature, cut, src, dst, moved, left, right)
}

/// [`partition2`]'s blocks of four rows: returns `left`, `right` and the number of rows moved.
///
/// # Safety
/// The CPU must have AVX2, and every slice of `src` and `dst` must hold `src.y.len()` values.
#[allow(unsafe_code)]
#[target_feature(enable = "avx2")]
unsafe fn partition2_avx2(
    feature: usize,
    cut: f64,
    src: &Rows2<'_>,
    dst: &mut Rows2Mut<'_>,
) -> (usize, usize, usize) {
    let n = src.y.len();
    let cut_v = _mm256_set1_pd(cut);
    let (mut left, mut right) = (0usize, n);
    let mut i = 0;
    let (sx0, sx1, sy, si) = src.pointers();
    let split = src.x[feature].as_ptr();
    let (dx0, dx1, dy, di) = dst.pointers();
    while i + 8 <= n {
        // SAFETY (for every load and store of the loop): rows i..i + 4 exist (i + 8 ≤ n). The
        // rows not yet moved number right − left = n − i ≥ 8 (left + rows moved + (n − right)
        // = i), so the stores' positions left..left + 4 and right − 4..right lie in 0..n.
        let (vs, v0, v1, vy, vi) = unsafe {
            (
                _mm256_loadu_pd(split.add(i)),
                _mm256_loadu_pd(sx0.add(i)),
                _mm256_loadu_pd(sx1.add(i)),
                _mm256_loadu_pd(sy.add(i)),
                _mm256_castsi128_si256(_mm_loadu_si128(si.add(i).cast::<__m128i>())),
            )
        };
        let mask = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(vs, cut_v)) as usize;
        let [wide_l, wide_r] = lanes(&WIDE[mask & 15]);
        let [narrow_l, narrow_r] = lanes(&NARROW[mask & 15]);
        let store = |d: *mut f64, v: __m256d| {
            let v = _mm256_castpd_ps(v);
            // SAFETY: see the loop's first comment.
            unsafe {
                let l = _mm256_castps_pd(_mm256_permutevar8x32_ps(v, wide_l));
                _mm256_storeu_pd(d.add(left), l);
                let r = _mm256_castps_pd(_mm256_permutevar8x32_ps(v, wide_r));
                _mm256_storeu_pd(d.add(right - 4), r);
            }
        };
        store(dx0, v0);
        store(dx1, v1);
        store(dy, vy);
        // SAFETY: see the loop's first comment.
        unsafe {
            let l = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(vi, narrow_l));
            _mm_storeu_si128(di.add(left).cast::<__m128i>(), l);
            let r = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(vi, narrow_r));
            _mm_storeu_si128(di.add(right - 4).cast::<__m128i>(), r);
        }
        let nl = mask.count_ones() as usize;
        left += nl;
        right -= 4 - nl;
        i += 4;
    }
    (left, right, i)
}

/// A table entry's two permutations as vectors.
#[allow(unsafe_code)]
#[target_feature(enable = "avx2")]
fn lanes(entry: &[[u32; 8]; 2]) -> [__m256i; 2] {
    // SAFETY: each permutation holds eight 32-bit lanes.
    entry.map(|p| unsafe { _mm256_loadu_si256(p.as_ptr().cast::<__m256i>()) })
}

/// The smallest and largest value of `v`, as `split::range_portable` finds them (row r in lane
/// r mod 4, each lane keeping the first of equal values, the lanes folded in order), so the
/// same bits, a zero's sign included.
///
/// An AVX-512 CPU has AVX2 too, so this serves both kernel sets.
pub(crate) fn range(v: &[f64]) -> (f64, f64) {
    assert!(available());
    // SAFETY: the CPU has AVX2 (asserted above).
    #[allow(unsafe_code)]
    unsafe {
        range_avx2(v)
    }
}

/// [`range`]'s body.
///
/// # Safety
/// The CPU must have AVX2.
#[allow(unsafe_code)]
#[target_feature(enable = "avx2")]
unsafe fn range_avx2(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    // `min(x, lo)` is x if x < lo, else lo (and `max` alike): the portable pass's select.
    let (mut lo, mut hi) = (
        _mm256_set1_pd(f64::INFINITY),
        _mm256_set1_pd(f64::NEG_INFINITY),
    );
    let p = v.as_ptr();
    let mut i = 0;
    while i + 4 <= n {
        // SAFETY: rows i..i + 4 exist (i + 4 ≤ n).
        let x = unsafe { _mm256_loadu_pd(p.add(i)) };
        lo = _mm256_min_pd(x, lo);
        hi = _mm256_max_pd(x, hi);
        i += 4;
    }
    let (mut l, mut h) = ([0.0; 4], [0.0; 4]);
    // SAFETY: `l` and `h` hold four values each.
    unsafe {
        _mm256_storeu_pd(l.as_mut_ptr(), lo);
        _mm256_storeu_pd(h.as_mut_ptr(), hi);
    }
    for (k, &x) in v[i..].iter().enumerate() {
        l[k] = if x < l[k] { x } else { l[k] };
        h[k] = if x > h[k] { x } else { h[k] };
    }
    let lo = l.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let hi = h.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    (lo, hi)
}

/// The scores' sums of two candidate cuts (`split::left_count_and_sum_2`): the sum of `y` and,
/// per candidate, the number of rows at most its cut and the sum of their outputs, with the same
/// lanes as the portable pass (row r in lane r mod 4, the lanes folded pairwise), so the same
/// bits. An AVX-512 CPU runs it too.
///
/// # Panics
/// If `xa` or `xb` is shorter than `y`.
pub(crate) fn left_count_and_sum_2(
    xa: &[f64],
    cut_a: f64,
    xb: &[f64],
    cut_b: f64,
    y: &[f64],
) -> (f64, (f64, f64), (f64, f64)) {
    let (xa, xb) = (&xa[..y.len()], &xb[..y.len()]);
    assert!(available());
    // SAFETY: the CPU has AVX2 (asserted above) and `xa` and `xb` are as long as `y` (sliced
    // above), as `left_count_and_sum_2_avx2` requires.
    #[allow(unsafe_code)]
    unsafe {
        left_count_and_sum_2_avx2(xa, cut_a, xb, cut_b, y)
    }
}

/// [`left_count_and_sum_2`]'s body.
///
/// # Safety
/// The CPU must have AVX2, and `xa`, `xb` and `y` must be of one length.
#[allow(unsafe_code)]
#[target_feature(enable = "avx2")]
unsafe fn left_count_and_sum_2_avx2(
    xa: &[f64],
    cut_a_value: f64,
    xb: &[f64],
    cut_b_value: f64,
    y: &[f64],
) -> (f64, (f64, f64), (f64, f64)) {
    let n = y.len();
    let (cut_a, cut_b) = (_mm256_set1_pd(cut_a_value), _mm256_set1_pd(cut_b_value));
    let (mut sum_a, mut sum_b) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    let mut total = _mm256_setzero_pd();
    let (mut count_a, mut count_b) = (0u32, 0u32);
    let (pa, pb, py) = (xa.as_ptr(), xb.as_ptr(), y.as_ptr());
    let mut i = 0;
    while i + 4 <= n {
        // SAFETY: rows i..i + 4 exist in all three slices (i + 4 ≤ n, one length).
        let (vy, va, vb) = unsafe {
            (
                _mm256_loadu_pd(py.add(i)),
                _mm256_loadu_pd(pa.add(i)),
                _mm256_loadu_pd(pb.add(i)),
            )
        };
        let left_a = _mm256_cmp_pd::<_CMP_LE_OQ>(va, cut_a);
        let left_b = _mm256_cmp_pd::<_CMP_LE_OQ>(vb, cut_b);
        // A lane out of the mask adds +0.0, as the portable pass does.
        sum_a = _mm256_add_pd(sum_a, _mm256_and_pd(left_a, vy));
        sum_b = _mm256_add_pd(sum_b, _mm256_and_pd(left_b, vy));
        total = _mm256_add_pd(total, vy);
        count_a += _mm256_movemask_pd(left_a).count_ones();
        count_b += _mm256_movemask_pd(left_b).count_ones();
        i += 4;
    }
    let (cut_a, cut_b) = (cut_a_value, cut_b_value);
    let mut s = [0.0; 8];
    let mut t = [0.0; 4];
    // SAFETY: `s` holds eight values and `t` four.
    unsafe {
        _mm256_storeu_pd(s.as_mut_ptr(), sum_a);
        _mm256_storeu_pd(s.as_mut_ptr().add(4), sum_b);
        _mm256_storeu_pd(t.as_mut_ptr(), total);
    }
    let (mut count_a, mut count_b) = (count_a as usize, count_b as usize);
    for l in 0..n - i {
        let (y, a, b) = (y[i + l], xa[i + l], xb[i + l]);
        t[l] += y;
        let (left_a, left_b) = (a <= cut_a, b <= cut_b);
        count_a += usize::from(left_a);
        count_b += usize::from(left_b);
        s[l] += crate::split::keep(left_a, y);
        s[4 + l] += crate::split::keep(left_b, y);
    }
    let fold = |s: &[f64]| (s[0] + s[1]) + (s[2] + s[3]);
    (
        fold(&t),
        (count_a as f64, fold(&s[..4])),
        (count_b as f64, fold(&s[4..])),
    )
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::avx512::tests::{check_partition, column};

    #[test]
    fn permutations_pack_each_side_in_order() {
        for mask in 0..16usize {
            let lanes: Vec<u32> = (0..4).collect();
            let left: Vec<u32> = lanes
                .iter()
                .copied()
                .filter(|l| mask & (1 << l) != 0)
                .collect();
            let right: Vec<u32> = lanes
                .iter()
                .copied()
                .filter(|l| mask & (1 << l) == 0)
                .collect();
            let [l, r] = NARROW[mask];
            assert_eq!(&l[..left.len()], &left[..], "mask {mask:04b}");
            let reversed: Vec<u32> = right.iter().rev().copied().collect();
            assert_eq!(&r[4 - right.len()..4], &reversed[..], "mask {mask:04b}");
            let [wl, wr] = WIDE[mask];
            // The f64 lanes move as the indices' lanes (the lanes that hold no row aside).
            for k in 0..left.len() {
                assert_eq!([wl[2 * k], wl[2 * k + 1]], [2 * l[k], 2 * l[k] + 1]);
            }
            for k in 4 - right.len()..4 {
                assert_eq!([wr[2 * k], wr[2 * k + 1]], [2 * r[k], 2 * r[k] + 1]);
            }
        }
    }

    #[test]
    fn growing_partition_moves_the_rows_as_the_portable_one() {
        if available() {
            check_partition(4, |feature, cut, src, dst| {
                (partition2(feature, cut, src, dst), None)
            });
        }
    }

    #[test]
    fn ranges_are_those_of_the_portable_pass() {
        if !available() {
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for n in (0..40).chain([64, 101, 1000]) {
            let v = column(&mut rng, n);
            let bits = |(lo, hi): (f64, f64)| [lo.to_bits(), hi.to_bits()];
            let portable = crate::split::range_portable(&v);
            assert_eq!(bits(range(&v)), bits(portable), "n {n}");
        }
    }

    #[test]
    fn score_sums_are_those_of_the_portable_pass() {
        if !available() {
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        for n in (1..40).chain([64, 101, 1000]) {
            let (xa, xb, y) = (
                column(&mut rng, n),
                column(&mut rng, n),
                column(&mut rng, n),
            );
            let (cut_a, cut_b) = (rng.random::<f64>() - 0.5, [0.0, -0.0, 0.5][n % 3]);
            let fast = left_count_and_sum_2(&xa, cut_a, &xb, cut_b, &y);
            let portable = crate::split::left_count_and_sum_2_portable(&xa, cut_a, &xb, cut_b, &y);
            let bits = |(t, (ca, sa), (cb, sb)): (f64, (f64, f64), (f64, f64))| {
                [t, ca, sa, cb, sb].map(f64::to_bits)
            };
            assert_eq!(bits(fast), bits(portable), "n {n}");
        }
    }
}
