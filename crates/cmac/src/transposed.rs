//! The transposed index of a feature matrix: for each feature, the ascending list of the rows
//! that activate it (a CSR), with the features ordered by the length of their list.
//!
//! The averager passes in [`Order::Sweeps`](crate::Order::Sweeps) and
//! [`Order::Consecutive`](crate::Order::Consecutive) order run weight by weight over it
//! ([`average_transposed`]). A [`FeatureMatrix`](crate::FeatureMatrix) builds it on first use and
//! keeps it until it is extended, so fitted Q iteration builds it once per transition-set growth
//! and reuses it in every iteration of the round.

use crate::rows::prefetch;

/// The instruction set of the weight-by-weight pass.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Isa {
    /// AVX where the CPU has it, else the baseline.
    Detect,
    /// The baseline instruction set, whatever the CPU (the path of machines without AVX).
    Baseline,
}

/// The transposed index of an `n × m` matrix of feature indices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Transposed {
    /// The features that at least one row activates, by ascending length of their row list
    /// (ties by ascending feature index), so that the features a block of the averager pass runs
    /// side by side have lists of about the same length.
    pub(crate) features: Vec<u32>,
    /// `rows[starts[b]..starts[b + 1]]` are the rows of `features[b]`; `features.len() + 1`
    /// entries.
    pub(crate) starts: Vec<usize>,
    /// The row lists, each ascending; a row that holds a feature k times is listed k times.
    /// `n · m` entries in all.
    pub(crate) rows: Vec<u32>,
}

impl Transposed {
    /// Transposes the row-major `idx` (`m` indices per row) whose largest entry is `max_index`.
    ///
    /// The caller guarantees that the matrix has fewer than 2³² rows (a row id is a `u32`) and
    /// that `max_index` is the largest entry (`None` iff `idx` is empty).
    pub(crate) fn build(idx: &[u32], m: usize, max_index: Option<u32>) -> Self {
        let Some(max) = max_index else {
            return Self {
                features: Vec::new(),
                starts: vec![0],
                rows: Vec::new(),
            };
        };
        let mut count = vec![0usize; max as usize + 1];
        let mut first = vec![u32::MAX; max as usize + 1];
        for (l, row) in idx.chunks_exact(m).enumerate() {
            for &i in row {
                count[i as usize] += 1;
                first[i as usize] = first[i as usize].min(l as u32);
            }
        }
        let mut features: Vec<u32> = (0..=max).filter(|&i| count[i as usize] > 0).collect();
        // Equal lengths by first row: features first seen together mostly appear in the same
        // rows (one episode passes through them), so a block reads the same targets. Ties by
        // feature index: the index is a function of the matrix alone.
        features.sort_unstable_by_key(|&i| (count[i as usize], first[i as usize], i));
        drop(first);
        let mut starts = Vec::with_capacity(features.len() + 1);
        // `count` becomes each feature's write cursor into `rows`.
        let mut at = 0;
        starts.push(0);
        for &f in &features {
            let c = count[f as usize];
            count[f as usize] = at;
            at += c;
            starts.push(at);
        }
        let mut rows = vec![0u32; idx.len()];
        for (l, row) in idx.chunks_exact(m).enumerate() {
            for &i in row {
                let cursor = &mut count[i as usize];
                rows[*cursor] = l as u32;
                *cursor += 1;
            }
        }
        Self {
            features,
            starts,
            rows,
        }
    }
}

/// How an averager pass over the transposed index repeats TF.
#[derive(Clone, Copy)]
pub(crate) enum Repeat {
    /// `d` passes over rows 0..n (as `Sequence::Sweeps`).
    Sweeps(usize),
    /// Each row `d` times in a row (as `Sequence::Consecutive`).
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

/// The averager rule (4) over TF, weight by weight: the same updates as the rules' pattern by
/// pattern presentation with the averager in `Sweeps` or `Consecutive` order, hence the same
/// bits.
///
/// Why it is the same: an averager update of weight i reads only w_i, the pattern's target and
/// the "updated" flag of i, so the final weights depend, weight by weight, only on the sequence of
/// targets of the patterns that activate that weight, in presentation order. For
/// `Sweeps(d)` that sequence is the weight's row list (ascending, as the transposed index holds
/// it) d times; for `Consecutive(d)` each entry of the list d times in a row. Running the
/// sequences of [`BLOCK`] weights side by side performs, per weight, the same operations
/// (`w = y` on a first update, else `keep · w + α·y` with `keep = 1 − α` and `α·y` rounded
/// as in the averager rule; never fused) in the same order.
///
/// A block's weights have lists of about the same length (the index orders features by length);
/// a weight whose list has ended steps with `1 · w + (−0)`, which returns every w exactly
/// (−0.0, infinities and NaN payloads included).
///
/// `isa`: [`Isa::Detect`] runs on AVX where the CPU has it (the same bits: multiplication and
/// addition are correctly rounded whatever the instruction set, and nothing is fused).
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
    isa: Isa,
) {
    #[cfg(target_arch = "x86_64")]
    if isa == Isa::Detect && std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX, as checked just above.
        unsafe { average_transposed_avx(t, w, updated, targets, alpha, repeat) };
        return;
    }
    let _ = isa;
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

/// Steps `s..t1` of the chunk gathered from step `t0` on.
#[derive(Clone, Copy)]
struct Span {
    t0: usize,
    s: usize,
    t1: usize,
}

/// The steps of `span`, each `reps` times.
#[inline(always)]
fn run(blk: &Block, wl: &mut [f64; BLOCK], keep: f64, abuf: &[f64], span: Span, reps: usize) {
    let Span { t0, s, t1 } = span;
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
    // The factors of the averager rule, computed the same way.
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
                        run(&blk, &mut wl, keep, &abuf, Span { t0, s, t1 }, 1);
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
                    run(&blk, &mut wl, keep, &abuf, Span { t0, s, t1 }, d);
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
