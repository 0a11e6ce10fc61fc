//! The equations themselves, on plain slices with checked indexing: the bottom layer that the
//! learners, the Q-function and the fast passes build on.

/// Number of partial sums of a sum of active weights.
pub(crate) const LANES: usize = 4;

/// Combines the partial sums, in the one fixed order.
#[inline(always)]
pub(crate) fn combine(l: [f64; LANES]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

/// Σ_k w[row_k + offset] in the crate's order: lane j adds the terms k ≡ j (mod 4) in row order,
/// then (lane 0 + lane 1) + (lane 2 + lane 3).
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

/// Σ_{i∈A(x)} w_i, the sum of the active weights of one input (its m features), in the crate's
/// order of additions.
///
/// # Panics
/// If an index is not below `w.len()`.
#[inline(always)]
pub fn sum(w: &[f64], features: &[u32]) -> f64 {
    sum_offset(w, features, 0)
}

/// A NaN sum wins the max (divergence stays visible in targets).
#[inline(always)]
pub(crate) fn max_update(best: f64, s: f64) -> f64 {
    if s > best || s.is_nan() { s } else { best }
}

/// max_a Σ_k w[b_k + a] over the actions of one row of base indices.
#[inline(always)]
pub(crate) fn max_action_sum(w: &[f64], bases: &[u32], n_actions: usize) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for a in 0..n_actions {
        best = max_update(best, sum_offset(w, bases, a));
    }
    best
}

/// The weights and how a pass reads them: m features per input, the actions of a (grid, cell)
/// adjacent, and the readout's divisor (m for a mean, none for a sum).
#[derive(Clone, Copy)]
pub(crate) struct Weights<'a> {
    pub(crate) w: &'a [f64],
    pub(crate) m: usize,
    pub(crate) n_actions: usize,
    pub(crate) divisor: Option<f64>,
}

impl Weights<'_> {
    /// A sum of active weights read out: divided by the divisor, if any.
    #[inline(always)]
    pub(crate) fn read(&self, s: f64) -> f64 {
        match self.divisor {
            Some(d) => s / d,
            None => s,
        }
    }
}

/// The Bellman targets' inputs: y_l = r_l if the transition is terminal, else
/// r_l + γ max_a Q̂(s′_l, a).
#[derive(Clone, Copy)]
pub(crate) struct Bellman<'a> {
    pub(crate) rewards: &'a [f64],
    pub(crate) terminal: &'a [bool],
    pub(crate) discount: f64,
}

/// `out[l]` = Q̂(x_l) for every row of `idx`.
pub(crate) fn values(q: Weights<'_>, idx: &[u32], out: &mut [f64]) {
    for (o, row) in out.iter_mut().zip(idx.chunks_exact(q.m)) {
        *o = q.read(sum(q.w, row));
    }
}

/// The target pass: `out[l]` = r_l if terminal, else r_l + γ · max_a Q̂(s′_l, a); with no
/// Bellman inputs, `out[l]` = max_a Q̂(s′_l, a).
pub(crate) fn targets(
    q: Weights<'_>,
    bases: &[u32],
    bellman: Option<Bellman<'_>>,
    out: &mut [f64],
) {
    for (l, (o, row)) in out.iter_mut().zip(bases.chunks_exact(q.m)).enumerate() {
        let max = || q.read(max_action_sum(q.w, row, q.n_actions));
        *o = match bellman {
            None => max(),
            Some(b) if b.terminal[l] => b.rewards[l],
            Some(b) => b.rewards[l] + b.discount * max(),
        };
    }
}

/// One pattern update of a learning rule.
pub(crate) trait Rule {
    /// The update of the weights of `row` towards the target `y`.
    fn apply(&mut self, w: &mut [f64], row: &[u32], y: f64);
}

/// The LMS rule, the paper's (2): e = y − Σ_{i∈A(x)} w_i, then w_i += scale · e for every
/// i ∈ A(x), with scale = α (or α/m, normalized, computed once per fit).
pub(crate) struct Lms {
    pub(crate) scale: f64,
}

impl Rule for Lms {
    #[inline(always)]
    fn apply(&mut self, w: &mut [f64], row: &[u32], y: f64) {
        let step = self.scale * (y - sum(w, row));
        for &i in row {
            w[i as usize] += step;
        }
    }
}

/// The averager rule, the paper's (4)–(5): w_i = y on the first update of i since
/// initialisation, else w_i = (1 − α) w_i + α y, with both factors computed once per pattern.
/// `updated` is a bit set over the weights.
pub(crate) struct Averager<'a> {
    pub(crate) alpha: f64,
    pub(crate) updated: &'a mut [u64],
}

impl Averager<'_> {
    /// (1 − α, α y): the factors of one pattern's update.
    #[inline(always)]
    pub(crate) fn factors(&self, y: f64) -> (f64, f64) {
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

/// Presents TF to `rule`, pattern by pattern, in the order of `seq`.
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

/// The exact-mean CMAC: w_i = (Σ of the targets of the rows that activate i) / (their count),
/// the sums taken in row order; a weight that no row activates keeps its value. `sums` and
/// `counts` are scratch space of one entry per weight.
pub(crate) fn exact_mean(
    w: &mut [f64],
    idx: &[u32],
    m: usize,
    targets: &[f64],
    sums: &mut [f64],
    counts: &mut [u32],
) {
    sums.fill(0.0);
    counts.fill(0);
    for (row, &y) in idx.chunks_exact(m).zip(targets) {
        for &i in row {
            let i = i as usize;
            sums[i] += y;
            counts[i] += 1;
        }
    }
    for ((w, &s), &c) in w.iter_mut().zip(sums.iter()).zip(counts.iter()) {
        if c > 0 {
            *w = s / f64::from(c);
        }
    }
}
