//! The kernel written with `core::arch` vectors (AVX2's four lanes): the operations of
//! `lanes::rk4_lanes` and `lanes::field` in the same order, vector by vector. The compiler does not
//! vectorise the fully unrolled loops of a short block by itself (it emits scalar code), and
//! the 32-lane arrays whose loops it does vectorise go through the stack between the stages.
//! The vector types also keep the trait generic for a wider instruction set (an AVX-512 kernel
//! of this shape is not kept: `docs/performance.md`).

use std::arch::x86_64::{
    __m256d, _CMP_GT_OQ, _mm256_add_pd, _mm256_blendv_pd, _mm256_cmp_pd, _mm256_div_pd,
    _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_sqrt_pd,
    _mm256_storeu_pd, _mm256_sub_pd,
};

use super::lanes::{Kernel, LANES, LEFT, MIXED, RIGHT};

/// AVX2 vectors per block.
const AVX2_VECTORS: usize = LANES / 4;
/// A vector of f64 lanes. Every operation is the correctly rounded IEEE one, lane by lane
/// (no fused multiply-add).
///
/// # Safety
/// Every method executes instructions of the vector's instruction set, which the CPU must
/// support; `load` and `store` touch `N` values from the pointer.
trait F64s: Copy {
    const N: usize;
    unsafe fn splat(x: f64) -> Self;
    unsafe fn load(p: *const f64) -> Self;
    unsafe fn store(self, p: *mut f64);
    unsafe fn add(self, o: Self) -> Self;
    unsafe fn sub(self, o: Self) -> Self;
    unsafe fn mul(self, o: Self) -> Self;
    unsafe fn div(self, o: Self) -> Self;
    unsafe fn sqrt(self) -> Self;
    /// `right` in the lanes where `x0 > 0` (ordered: NaN is not), else `left`.
    unsafe fn select_right(x0: Self, right: Self, left: Self) -> Self;
}

impl F64s for __m256d {
    const N: usize = 4;
    #[inline(always)]
    unsafe fn splat(x: f64) -> Self {
        // SAFETY: the caller guarantees AVX2 (the contract of `F64s`).
        unsafe { _mm256_set1_pd(x) }
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        // SAFETY: the caller guarantees AVX2 and four readable values at `p` (`F64s`).
        unsafe { _mm256_loadu_pd(p) }
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        // SAFETY: the caller guarantees AVX2 and four writable values at `p` (`F64s`).
        unsafe { _mm256_storeu_pd(p, self) }
    }
    #[inline(always)]
    unsafe fn add(self, o: Self) -> Self {
        // SAFETY: the caller guarantees AVX2 (the contract of `F64s`).
        unsafe { _mm256_add_pd(self, o) }
    }
    #[inline(always)]
    unsafe fn sub(self, o: Self) -> Self {
        // SAFETY: the caller guarantees AVX2 (the contract of `F64s`).
        unsafe { _mm256_sub_pd(self, o) }
    }
    #[inline(always)]
    unsafe fn mul(self, o: Self) -> Self {
        // SAFETY: the caller guarantees AVX2 (the contract of `F64s`).
        unsafe { _mm256_mul_pd(self, o) }
    }
    #[inline(always)]
    unsafe fn div(self, o: Self) -> Self {
        // SAFETY: the caller guarantees AVX2 (the contract of `F64s`).
        unsafe { _mm256_div_pd(self, o) }
    }
    #[inline(always)]
    unsafe fn sqrt(self) -> Self {
        // SAFETY: the caller guarantees AVX2 (the contract of `F64s`).
        unsafe { _mm256_sqrt_pd(self) }
    }
    #[inline(always)]
    unsafe fn select_right(x0: Self, right: Self, left: Self) -> Self {
        // SAFETY: the caller guarantees AVX2 (the contract of `F64s`).
        unsafe {
            let m = _mm256_cmp_pd::<_CMP_GT_OQ>(x0, _mm256_setzero_pd());
            _mm256_blendv_pd(left, right, m)
        }
    }
}

/// The AVX2 kernel: blocks of [`AVX2_VECTORS`] vectors of four lanes.
pub(super) struct Avx2;

impl Kernel<{ AVX2_VECTORS * 4 }> for Avx2 {
    #[inline(always)]
    unsafe fn rk4<const MODE: u8>(
        x: &[f64; AVX2_VECTORS * 4],
        v: &[f64; AVX2_VECTORS * 4],
        x0: &[f64; AVX2_VECTORS * 4],
        fm: &[f64; AVX2_VECTORS * 4],
        g: f64,
        h: f64,
    ) -> ([f64; AVX2_VECTORS * 4], [f64; AVX2_VECTORS * 4]) {
        // SAFETY: as this function's.
        unsafe { rk4::<__m256d, AVX2_VECTORS, { AVX2_VECTORS * 4 }, MODE>(x, v, x0, fm, g, h) }
    }
}

/// `K` vectors from `B = K · N` values.
#[inline(always)]
unsafe fn load<V: F64s, const K: usize, const B: usize>(a: &[f64; B]) -> [V; K] {
    assert!(B == K * V::N);
    // SAFETY: vector k reads a[k N .. (k + 1) N], inside the array.
    unsafe {
        let mut out = [V::splat(0.0); K];
        for (k, o) in out.iter_mut().enumerate() {
            *o = V::load(a.as_ptr().add(k * V::N));
        }
        out
    }
}

/// `B = K · N` values from `K` vectors.
#[inline(always)]
unsafe fn store<V: F64s, const K: usize, const B: usize>(vs: &[V; K]) -> [f64; B] {
    assert!(B == K * V::N);
    let mut out = [0.0; B];
    // SAFETY: vector k writes out[k N .. (k + 1) N], inside the array.
    unsafe {
        for (k, vk) in vs.iter().enumerate() {
            vk.store(out.as_mut_ptr().add(k * V::N));
        }
    }
    out
}

/// The constants of the field and of the stages, splatted once per sub-step.
#[derive(Clone, Copy)]
struct Consts<V> {
    one: V,
    two: V,
    five: V,
    fifteen: V,
    g: V,
}

/// `accel_left` vector by vector: hp = 2x + 1; (F/m − g hp − ẋ² hp 2, 1 + hp²).
#[inline(always)]
unsafe fn left<V: F64s>(x: V, v: V, fm: V, c: Consts<V>) -> (V, V) {
    // SAFETY: as the caller's.
    unsafe {
        let hp = c.two.mul(x).add(c.one);
        (
            fm.sub(c.g.mul(hp)).sub(v.mul(v).mul(hp).mul(c.two)),
            c.one.add(hp.mul(hp)),
        )
    }
}

/// `accel_right` vector by vector: s = 1 + 5x²;
/// ((F/m s⁴ + 15 x ẋ²) − g s² √s, s⁴ + s).
#[inline(always)]
unsafe fn right<V: F64s>(x: V, v: V, fm: V, c: Consts<V>) -> (V, V) {
    // SAFETY: as the caller's.
    unsafe {
        let s = c.one.add(c.five.mul(x).mul(x));
        let s2 = s.mul(s);
        let s4 = s2.mul(s2);
        (
            fm.mul(s4)
                .add(c.fifteen.mul(x).mul(v).mul(v))
                .sub(c.g.mul(s2).mul(s.sqrt())),
            s4.add(s),
        )
    }
}

/// `lanes::field` vector by vector.
#[inline(always)]
unsafe fn field<V: F64s, const K: usize, const MODE: u8>(
    x: &[V; K],
    v: &[V; K],
    x0: &[V; K],
    fm: &[V; K],
    c: Consts<V>,
) -> [V; K] {
    // SAFETY: as the caller's.
    unsafe {
        let mut a = [V::splat(0.0); K];
        for k in 0..K {
            let (x, v, fm) = (x[k], v[k], fm[k]);
            let (num, den) = match MODE {
                LEFT => left(x, v, fm, c),
                RIGHT => right(x, v, fm, c),
                _ => {
                    debug_assert_eq!(MODE, MIXED);
                    let (nl, dl) = left(x, v, fm, c);
                    let (nr, dr) = right(x, v, fm, c);
                    (
                        V::select_right(x0[k], nr, nl),
                        V::select_right(x0[k], dr, dl),
                    )
                }
            };
            // accel: num · (1/den).
            a[k] = num.mul(c.one.div(den));
        }
        a
    }
}

/// `lanes::rk4_lanes` vector by vector.
#[inline(always)]
unsafe fn rk4<V: F64s, const K: usize, const B: usize, const MODE: u8>(
    x: &[f64; B],
    v: &[f64; B],
    x0: &[f64; B],
    fm: &[f64; B],
    g: f64,
    h: f64,
) -> ([f64; B], [f64; B]) {
    // SAFETY: as the caller's.
    unsafe {
        let c = Consts {
            one: V::splat(1.0),
            two: V::splat(2.0),
            five: V::splat(5.0),
            fifteen: V::splat(15.0),
            g: V::splat(g),
        };
        let (hv, h2, h6) = (V::splat(h), V::splat(h / 2.0), V::splat(h / 6.0));
        let x: [V; K] = load(x);
        let v: [V; K] = load(v);
        let x0: [V; K] = load(x0);
        let fm: [V; K] = load(fm);
        let k1a = field::<V, K, MODE>(&x, &v, &x0, &fm, c);
        let mut ax = v;
        let mut av = k1a;
        let mut sx = x;
        let mut sv = v;
        for k in 0..K {
            sx[k] = x[k].add(v[k].mul(h2));
            sv[k] = v[k].add(k1a[k].mul(h2));
        }
        let k2a = field::<V, K, MODE>(&sx, &sv, &x0, &fm, c);
        for k in 0..K {
            ax[k] = ax[k].add(sv[k].mul(c.two));
            av[k] = av[k].add(k2a[k].mul(c.two));
            sx[k] = x[k].add(sv[k].mul(h2));
            sv[k] = v[k].add(k2a[k].mul(h2));
        }
        let k3a = field::<V, K, MODE>(&sx, &sv, &x0, &fm, c);
        for k in 0..K {
            ax[k] = ax[k].add(sv[k].mul(c.two));
            av[k] = av[k].add(k3a[k].mul(c.two));
            sx[k] = x[k].add(sv[k].mul(hv));
            sv[k] = v[k].add(k3a[k].mul(hv));
        }
        let k4a = field::<V, K, MODE>(&sx, &sv, &x0, &fm, c);
        let mut nx = x;
        let mut nv = v;
        for k in 0..K {
            nx[k] = x[k].add(ax[k].add(sv[k]).mul(h6));
            nv[k] = v[k].add(av[k].add(k4a[k]).mul(h6));
        }
        (store(&nx), store(&nv))
    }
}
