//! The validated layout and the encoders.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::params::{cells, default_displacement};
use crate::{Error, LayoutParams, Offsets};

/// A validated tile-coding layout: `n_grids` shifted regular grids over a d-dimensional box, one
/// cell per discrete action.
///
/// Built by [`LayoutParams::check`]; immutable afterwards, so the features of a state never
/// depend on which states were encoded before. Encoding allocates nothing; offsets, strides and
/// inverse widths are computed once, at construction.
///
/// # Feature index
/// The feature of grid k, cell (c_0, …, c_{d−1}) and action a is
/// `base(k, c) + a` with, without hashing,
/// `base(k, c) = (k · Π_j cells_j + Σ_j c_j · Π_{i>j} cells_i) · n_actions`
/// (row-major, dimension 0 most significant); with hashing,
/// `base(k, c) = (k · slots + h_k(c)) · n_actions` where `slots = ⌊hash_table_size /
/// (n_grids · n_actions)⌋` and `h_k` is a fixed 64-bit hash of the cell indices, seeded by the
/// grid. Either way the features of all actions of one (grid, cell) are adjacent, every input
/// activates exactly `n_grids` distinct features (each grid owns its own block of indices, even
/// when hashed), and every index is a `u32` below [`n_features`](Self::n_features).
///
/// # Non-finite coordinates
/// Encoding is infallible. A NaN coordinate is treated as `lo`; ±∞ clamps to `hi`/`lo` on a
/// non-wrapping dimension and is treated as `lo` on a wrapping one.
///
/// # Serde
/// Serialised as its [`LayoutParams`]; deserialising validates them again, so an invalid
/// serialised layout is rejected with the [`Error`] of [`LayoutParams::check`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LayoutParams", into = "LayoutParams")]
pub struct Layout {
    params: LayoutParams,
    n_features: usize,
    dims: Vec<Dim>,
    /// Offsets in units of 1/`denominator` cell widths, dimension-major with each dimension
    /// padded to `padded_grids` entries: `numerators[j * padded_grids + k]` = m_kj with
    /// u_kj = m_kj / denominator, m_kj < denominator; the padding is 0.
    numerators: Vec<u32>,
    /// `n_grids` rounded up to a multiple of [`LANES`].
    padded_grids: usize,
    /// The numerators biased ([`bias`]) and laid out for the encoder: entry `c * dim + j` holds
    /// dimension j of grids `c * LANES .. (c + 1) * LANES` (padding: bias(0)).
    lane_numerators: Vec<[i32; LANES]>,
    /// `grid_base` in chunks of [`LANES`].
    lane_base: Vec<[u32; LANES]>,
    /// The common denominator Q of the offsets: `n_grids` for displacement offsets (which are
    /// then exact), 2³⁰ for random ones.
    denominator: u32,
    /// The first feature of each grid: `k · (features per grid)`, padded with 0 to
    /// `padded_grids` entries.
    grid_base: Vec<u32>,
    /// With hashing, the number of cells (slots) of each grid's block.
    hash_slots: Option<u64>,
}

/// One dimension, precomputed for encoding.
#[derive(Debug, Clone, Copy)]
struct Dim {
    lo: f64,
    hi: f64,
    /// n / (hi − lo), the inverse cell width: encoding multiplies, never divides.
    inv_width: f64,
    /// The resolution n as a float.
    n: f64,
    /// The resolution n.
    resolution: u32,
    wraps: bool,
    /// `n_actions · Π_{i>j} cells_i`: the index step of one cell along this dimension.
    stride: u32,
}

impl Dim {
    /// The position (x − lo)/w in cell widths: in [0, n] on a non-wrapping dimension (clamped),
    /// in [0, n) on a wrapping one (reduced modulo n).
    #[inline(always)]
    fn position(&self, x: f64) -> f64 {
        let t = (x - self.lo) * self.inv_width;
        if self.wraps {
            if t >= 0.0 && t < self.n {
                t
            } else {
                wrap_slow(t, self.n)
            }
        } else {
            // `f64::max` returns the other operand for NaN: a NaN coordinate lands at lo. At and
            // above hi the position is n exactly, whatever the rounding of (hi − lo) · (1/w).
            let t = t.max(0.0).min(self.n);
            if x >= self.hi { self.n } else { t }
        }
    }

    /// Splits position `t` (from [`position`](Self::position)) into its cell q = ⌊t⌋ and the
    /// threshold s = Q − ⌊frac(t) · Q⌋ ∈ [1, Q]: in a grid shifted by m/Q cell widths the cell is
    /// ⌊t + m/Q⌋ = q + [m ≥ s], exactly (m and Q are integers).
    #[inline(always)]
    fn split(t: f64, denominator: u32) -> (u32, u32) {
        // t ≥ 0, so the conversion (truncation) is the floor that model.md §3 asks for.
        let q = t as u32;
        let phi = t - f64::from(q);
        let r = ((phi * f64::from(denominator)) as u32).min(denominator - 1);
        (q, denominator - r)
    }

    /// The cell of cell q and threshold s (from [`split`](Self::split)) in a grid shifted by
    /// m/Q cell widths.
    #[inline(always)]
    fn cell(&self, (q, s): (u32, u32), m: u32) -> u32 {
        let c = q + u32::from(m >= s);
        // On a wrapping dimension q < n, so c ≤ n and one subtraction is the modulo; on a
        // non-wrapping one q ≤ n and q = n only with s = Q > m, so c ≤ n already.
        if self.wraps && c >= self.resolution {
            c - self.resolution
        } else {
            c
        }
    }
}

#[cold]
fn wrap_slow(t: f64, n: f64) -> f64 {
    let mut r = t.rem_euclid(n);
    // r may round up to n (the same point as 0 on the circle); ∞ and NaN give NaN.
    if r >= n {
        r -= n;
    }
    if r >= 0.0 && r < n { r } else { 0.0 }
}

/// The number of grids the encoder handles at once (the offsets are padded to a multiple).
const LANES: usize = 4;

/// Up to this many dimensions, the encoder keeps per-dimension terms on the stack.
const MAX_FAST_DIM: usize = 8;

/// Maps u32 order to i32 order.
#[inline(always)]
fn bias(v: u32) -> i32 {
    (v ^ 0x8000_0000) as i32
}

/// The denominator of random offsets: u_kj = m_kj / 2³⁰.
const RANDOM_DENOMINATOR: u32 = 1 << 30;

/// The offsets u_kj = m_kj / Q ∈ [0, 1) of every grid as numerators m (dimension-major, each
/// dimension padded to `gp` grids) and their denominator Q.
fn offset_numerators(params: &LayoutParams, gp: usize) -> (Vec<u32>, u32) {
    let g = params.n_grids;
    let d = params.dims.len();
    let from_delta = |delta: &[u32]| {
        let mut m = vec![0; gp * d];
        for (j, &dj) in delta.iter().enumerate() {
            for k in 0..g {
                // frac(k·δ/g) = ((k·δ) mod g) / g, exactly.
                let num = (k as u128 * u128::from(dj)) % g as u128;
                m[j * gp + k] = u32::try_from(num).expect("validated: n_grids ≤ u32::MAX");
            }
        }
        (m, u32::try_from(g).expect("validated: n_grids ≤ u32::MAX"))
    };
    match &params.offsets {
        Offsets::Displacement => from_delta(&default_displacement(g, d)),
        Offsets::Uniform => from_delta(&vec![1; d]),
        Offsets::Explicit(delta) => from_delta(delta),
        Offsets::Random { seed } => {
            let mut rng = ChaCha8Rng::seed_from_u64(*seed);
            let mut m = vec![0; gp * d];
            for k in 0..g {
                for j in 0..d {
                    m[j * gp + k] = rng.random_range(0..RANDOM_DENOMINATOR);
                }
            }
            (m, RANDOM_DENOMINATOR)
        }
    }
}

/// Seeds the hash of grid `k`.
#[inline(always)]
fn hash_seed(k: usize) -> u64 {
    splitmix64(0x6a09_e667_f3bc_c909 ^ k as u64)
}

/// Folds cell index `c` into hash `h`.
#[inline(always)]
fn hash_mix(h: u64, c: u32) -> u64 {
    (h.rotate_left(23) ^ u64::from(c)).wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// The SplitMix64 finaliser (Steele, Lea & Flood 2014): a fixed, portable 64-bit mixer. The
/// hashed layouts use it to seed and to spread their grids' hashes; `fqi` derives its ChaCha8
/// keys with it, so that the one mixer is defined once, in the lowest crate that needs it.
#[inline(always)]
pub fn splitmix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Layout {
    /// Builds the layout from parameters that passed [`LayoutParams::validate`].
    pub(crate) fn build(params: LayoutParams) -> Self {
        let n_grids = params.n_grids;
        let n_actions = params.n_actions as u128;
        // Strides from the last dimension (fastest) to the first.
        let mut dims = Vec::with_capacity(params.dims.len());
        let mut stride = n_actions;
        for dim in params.dims.iter().rev() {
            // Without hashing, stride · cells ≤ n_features ≤ u32::MAX (validated); with hashing
            // the strides are unused, and saturate instead of overflowing.
            let n = f64::from(dim.resolution);
            dims.push(Dim {
                lo: dim.lo,
                hi: dim.hi,
                inv_width: n / (dim.hi - dim.lo),
                n,
                resolution: dim.resolution,
                wraps: dim.wraps,
                stride: u32::try_from(stride).unwrap_or(u32::MAX),
            });
            stride = stride.saturating_mul(u128::from(cells(dim)));
        }
        dims.reverse();
        let (per_grid, hash_slots) = match params.hash_table_size {
            None => (stride, None),
            Some(size) => {
                let slots = size as u128 / (n_grids as u128 * n_actions);
                (slots * n_actions, Some(slots as u64))
            }
        };
        let n_features = per_grid * n_grids as u128;
        let padded_grids = n_grids.next_multiple_of(LANES);
        let grid_base: Vec<u32> = (0..padded_grids)
            .map(|k| {
                if k < n_grids {
                    u32::try_from(k as u128 * per_grid).expect("validated: n_features ≤ u32::MAX")
                } else {
                    0
                }
            })
            .collect();
        let (numerators, denominator) = offset_numerators(&params, padded_grids);
        let d = params.dims.len();
        let n_chunks = padded_grids / LANES;
        let lane_numerators = (0..n_chunks * d)
            .map(|e| {
                let (c, j) = (e / d, e % d);
                std::array::from_fn(|i| bias(numerators[j * padded_grids + c * LANES + i]))
            })
            .collect();
        let lane_base: Vec<[u32; LANES]> = (0..n_chunks)
            .map(|c| std::array::from_fn(|i| grid_base[c * LANES + i]))
            .collect();
        Self {
            lane_numerators,
            lane_base,
            numerators,
            padded_grids,
            denominator,
            n_features: usize::try_from(n_features).expect("validated: n_features ≤ u32::MAX"),
            dims,
            grid_base,
            hash_slots,
            params,
        }
    }

    /// The parameters this layout was built from.
    pub fn params(&self) -> &LayoutParams {
        &self.params
    }

    /// The number of features: `n_grids · Π_j cells_j · n_actions` without hashing (cells_j = n
    /// on a wrapping dimension, n + 1 otherwise); with hashing, `hash_table_size` rounded down to
    /// a multiple of `n_grids · n_actions`. At most `u32::MAX`.
    pub fn n_features(&self) -> usize {
        self.n_features
    }

    /// The number of grids, which is the number of features every input activates.
    pub fn n_grids(&self) -> usize {
        self.params.n_grids
    }

    /// The number of discrete actions.
    pub fn n_actions(&self) -> usize {
        self.params.n_actions
    }

    /// The state dimension d.
    pub fn dim(&self) -> usize {
        self.dims.len()
    }

    /// Whether the cells are hashed into a table.
    pub fn is_hashed(&self) -> bool {
        self.hash_slots.is_some()
    }

    /// The offset o_kj of grid `grid` along dimension `dimension`, in state units (in
    /// [0, w_j)).
    ///
    /// # Panics
    /// If `grid ≥ n_grids` or `dimension ≥ dim`.
    pub fn offset(&self, grid: usize, dimension: usize) -> f64 {
        self.check_grid(grid);
        let dim = &self.dims[dimension];
        f64::from(self.numerators[dimension * self.padded_grids + grid])
            / f64::from(self.denominator)
            / dim.inv_width
    }

    /// Writes the cell indices (c_0, …, c_{d−1}) of `state` in grid `grid` into `out`.
    ///
    /// # Panics
    /// If `grid ≥ n_grids`, `state.len() != dim` or `out.len() != dim`.
    pub fn cells(&self, state: &[f64], grid: usize, out: &mut [u32]) {
        self.check_state(state);
        self.check_grid(grid);
        assert_eq!(
            out.len(),
            self.dim(),
            "the output buffer should hold dim cell indices"
        );
        for (j, (dim, &x)) in self.dims.iter().zip(state).enumerate() {
            let split = Dim::split(dim.position(x), self.denominator);
            out[j] = dim.cell(split, self.numerators[j * self.padded_grids + grid]);
        }
    }

    /// Writes the `n_grids` base features of `state` (the features of action 0; those of
    /// action a are `base + a`) into `out`, one per grid in grid order.
    ///
    /// # Panics
    /// If `state.len() != dim` or `out.len() != n_grids`: buffer sizes are programming errors,
    /// not user input.
    #[inline]
    pub fn encode_base(&self, state: &[f64], out: &mut [u32]) {
        self.encode_offset(state, 0, out);
    }

    /// Writes the `n_grids` active features of (`state`, `action`) into `out`, one per grid in
    /// grid order.
    ///
    /// # Panics
    /// If `state.len() != dim`, `out.len() != n_grids` or `action ≥ n_actions`.
    #[inline]
    pub fn encode(&self, state: &[f64], action: usize, out: &mut [u32]) {
        self.check_action(action);
        self.encode_offset(state, action as u32, out);
    }

    /// The `n_grids` active features of (`state`, `action`) as an iterator that allocates
    /// nothing and computes one grid per step (slower per feature than [`encode`](Self::encode),
    /// which shares the per-dimension work between grids).
    ///
    /// # Panics
    /// If `state.len() != dim` or `action ≥ n_actions` (when called, not when iterated).
    pub fn features<'a>(&'a self, state: &'a [f64], action: usize) -> Features<'a> {
        self.check_state(state);
        self.check_action(action);
        Features {
            layout: self,
            state,
            splits: self.fast_splits(state),
            action: action as u32,
            grid: 0,
        }
    }

    /// Encodes many states: `states` holds n states row-major (n × d); the result holds their
    /// base features row-major (n × `n_grids`).
    ///
    /// # Panics
    /// If `states.len()` is not a multiple of `dim`.
    pub fn encode_base_batch(&self, states: &[f64]) -> Vec<u32> {
        let d = self.dim();
        assert!(
            states.len().is_multiple_of(d),
            "states should hold whole rows of {d} coordinates, but holds {} values",
            states.len()
        );
        let mut out = vec![0; states.len() / d * self.n_grids()];
        self.encode_base_batch_into(states, &mut out);
        out
    }

    /// [`encode_base_batch`](Self::encode_base_batch) into a caller's buffer.
    ///
    /// # Panics
    /// If `states.len()` is not a multiple of `dim` or `out.len()` is not
    /// `states.len() / dim · n_grids`.
    pub fn encode_base_batch_into(&self, states: &[f64], out: &mut [u32]) {
        let (d, g) = (self.dim(), self.n_grids());
        assert!(
            states.len().is_multiple_of(d) && out.len() == states.len() / d * g,
            "states ({} values) and out ({} indices) should hold n × {d} and n × {g} values",
            states.len(),
            out.len()
        );
        for (state, out) in states.chunks_exact(d).zip(out.chunks_exact_mut(g)) {
            self.encode_offset(state, 0, out);
        }
    }

    /// Encodes many (state, action) inputs: `states` holds n states row-major (n × d) and
    /// `actions` their n actions; the result holds their active features row-major
    /// (n × `n_grids`).
    ///
    /// # Panics
    /// If `states.len() != actions.len() · dim` or an action is ≥ `n_actions`.
    pub fn encode_batch(&self, states: &[f64], actions: &[u32]) -> Vec<u32> {
        let mut out = vec![0; actions.len() * self.n_grids()];
        self.encode_batch_into(states, actions, &mut out);
        out
    }

    /// [`encode_batch`](Self::encode_batch) into a caller's buffer.
    ///
    /// # Panics
    /// If `states.len() != actions.len() · dim`, `out.len() != actions.len() · n_grids` or an
    /// action is ≥ `n_actions`.
    pub fn encode_batch_into(&self, states: &[f64], actions: &[u32], out: &mut [u32]) {
        let (d, g) = (self.dim(), self.n_grids());
        assert!(
            states.len() == actions.len() * d && out.len() == actions.len() * g,
            "states ({} values) and out ({} indices) should hold {} × {d} and {} × {g} values",
            states.len(),
            out.len(),
            actions.len(),
            actions.len()
        );
        for ((state, &action), out) in states
            .chunks_exact(d)
            .zip(actions)
            .zip(out.chunks_exact_mut(g))
        {
            self.check_action(action as usize);
            self.encode_offset(state, action, out);
        }
    }

    /// The common kernel: the features of all grids plus `add` (the action).
    #[inline]
    fn encode_offset(&self, state: &[f64], add: u32, out: &mut [u32]) {
        self.check_state(state);
        let g = self.n_grids();
        assert_eq!(
            out.len(),
            g,
            "the output buffer should hold n_grids = {g} indices"
        );
        if self.hash_slots.is_some() {
            // The positions once per dimension, then the cells and the hash per grid.
            let splits = self.fast_splits(state);
            for (k, o) in out.iter_mut().enumerate() {
                *o = self.grid_feature_at(state, &splits, k) + add;
            }
            return;
        }
        // Per dimension, the position is computed once: grid k then adds c · stride with
        // c = q + [m_kj ≥ s], that is base + (step if m_kj ≥ s); on a wrapping dimension c = n is
        // cell 0, so the step from q = n − 1 takes q · stride back off.
        let terms = |dim: &Dim, x: f64| {
            let (q, s) = Dim::split(dim.position(x), self.denominator);
            let base = q * dim.stride;
            let step = if dim.wraps && q + 1 == dim.resolution {
                base.wrapping_neg()
            } else {
                dim.stride
            };
            (base, step, s)
        };
        let gp = self.padded_grids;
        let d = self.dims.len();
        if d <= MAX_FAST_DIM {
            // Grid-chunk outer, dimension inner: the accumulators of LANES grids stay in
            // registers across the dimensions, and the fixed-size inner loop is integer
            // compare-select-add that vectorises. The terms are splatted once per state; the
            // comparison is signed on biased values (SSE2 has no unsigned compare).
            let mut per_dim = [(0u32, 0u32, 0i32); MAX_FAST_DIM];
            for (t, (dim, &x)) in per_dim.iter_mut().zip(self.dims.iter().zip(state)) {
                let (base, step, s) = terms(dim, x);
                *t = (base, step, bias(s));
            }
            let per_dim = &per_dim[..d];
            let chunk = |c: usize| {
                let mut acc = self.lane_base[c];
                for a in &mut acc {
                    *a += add;
                }
                for (&(base, step, s), m) in per_dim
                    .iter()
                    .zip(&self.lane_numerators[c * d..(c + 1) * d])
                {
                    for (a, &mk) in acc.iter_mut().zip(m) {
                        // All ones where m ≥ s: a branch-free select.
                        let mask = u32::from(mk >= s).wrapping_neg();
                        *a = a.wrapping_add(base.wrapping_add(step & mask));
                    }
                }
                acc
            };
            let mut chunks = out.chunks_exact_mut(LANES);
            for (c, out) in (&mut chunks).enumerate() {
                out.copy_from_slice(&chunk(c));
            }
            let tail = chunks.into_remainder();
            if !tail.is_empty() {
                let n = tail.len();
                tail.copy_from_slice(&chunk(g / LANES)[..n]);
            }
        } else {
            for (o, &base) in out.iter_mut().zip(&self.grid_base) {
                *o = base + add;
            }
            for (j, (dim, &x)) in self.dims.iter().zip(state).enumerate() {
                let (base, step, s) = terms(dim, x);
                for (o, &mk) in out.iter_mut().zip(&self.numerators[j * gp..]) {
                    *o = o.wrapping_add(base.wrapping_add(if mk >= s { step } else { 0 }));
                }
            }
        }
    }

    /// The splits of `state`'s coordinates, computed once for every grid when the dimension is
    /// at most [`MAX_FAST_DIM`] (zeros otherwise: [`Layout::grid_feature_at`] then reads `state`).
    #[inline(always)]
    fn fast_splits(&self, state: &[f64]) -> [(u32, u32); MAX_FAST_DIM] {
        let mut splits = [(0, 0); MAX_FAST_DIM];
        if self.dims.len() <= MAX_FAST_DIM {
            for (sp, (dim, &x)) in splits.iter_mut().zip(self.dims.iter().zip(state)) {
                *sp = Dim::split(dim.position(x), self.denominator);
            }
        }
        splits
    }

    /// The base feature of grid `k` from the [`Layout::fast_splits`] of `state` (from `state`
    /// itself above [`MAX_FAST_DIM`] dimensions): used by the iterator and by hashing.
    #[inline(always)]
    fn grid_feature_at(&self, state: &[f64], splits: &[(u32, u32); MAX_FAST_DIM], k: usize) -> u32 {
        let d = self.dims.len();
        if d <= MAX_FAST_DIM {
            return self.grid_feature_from_splits(k, splits[..d].iter().copied());
        }
        let split = |(dim, &x): (&Dim, &f64)| Dim::split(dim.position(x), self.denominator);
        self.grid_feature_from_splits(k, self.dims.iter().zip(state).map(split))
    }

    /// The base feature of grid `k`, hashed or not, from the splits of the state's positions
    /// (one per dimension).
    #[inline(always)]
    fn grid_feature_from_splits(&self, k: usize, splits: impl Iterator<Item = (u32, u32)>) -> u32 {
        let gp = self.padded_grids;
        let cells = self
            .dims
            .iter()
            .zip(splits)
            .enumerate()
            .map(|(j, (dim, sp))| (dim, dim.cell(sp, self.numerators[j * gp + k])));
        let Some(slots) = self.hash_slots else {
            return cells.fold(self.grid_base[k], |index, (dim, c)| index + c * dim.stride);
        };
        let h = cells.fold(hash_seed(k), |h, (_, c)| hash_mix(h, c));
        // Lemire's multiply-shift reduction of the mixed hash into [0, slots).
        let slot = ((u128::from(splitmix64(h)) * u128::from(slots)) >> 64) as u64;
        let n_actions = self.params.n_actions as u64;
        // < n_features ≤ u32::MAX (validated).
        ((k as u64 * slots + slot) * n_actions) as u32
    }

    #[inline(always)]
    fn check_state(&self, state: &[f64]) {
        assert_eq!(
            state.len(),
            self.dims.len(),
            "the state should have dim = {} coordinates",
            self.dims.len()
        );
    }

    fn check_grid(&self, grid: usize) {
        let g = self.n_grids();
        assert!(
            grid < g,
            "grid {grid} is out of range for a layout of {g} grids"
        );
    }

    #[inline(always)]
    fn check_action(&self, action: usize) {
        let n = self.params.n_actions;
        assert!(
            action < n,
            "action {action} is out of range for {n} actions"
        );
    }
}

impl PartialEq for Layout {
    /// Layouts are equal when built from equal parameters (everything else derives from them).
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params
    }
}

impl TryFrom<LayoutParams> for Layout {
    type Error = Error;

    fn try_from(params: LayoutParams) -> Result<Self, Error> {
        params.validate()?;
        Ok(Self::build(params))
    }
}

impl From<Layout> for LayoutParams {
    fn from(layout: Layout) -> Self {
        layout.params
    }
}

/// The active features of one input, grid by grid, from [`Layout::features`].
#[derive(Debug, Clone)]
pub struct Features<'a> {
    layout: &'a Layout,
    state: &'a [f64],
    /// With at most `MAX_FAST_DIM` dimensions, the positions of the state, computed once.
    splits: [(u32, u32); MAX_FAST_DIM],
    action: u32,
    grid: usize,
}

impl Iterator for Features<'_> {
    type Item = u32;

    #[inline]
    fn next(&mut self) -> Option<u32> {
        if self.grid == self.layout.n_grids() {
            return None;
        }
        let base = self
            .layout
            .grid_feature_at(self.state, &self.splits, self.grid);
        self.grid += 1;
        Some(base + self.action)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.layout.n_grids() - self.grid;
        (left, Some(left))
    }
}

impl ExactSizeIterator for Features<'_> {}

impl std::iter::FusedIterator for Features<'_> {}
