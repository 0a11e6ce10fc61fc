//! Unchecked layout parameters and their validation.

use serde::{Deserialize, Serialize};

use crate::{Error, Layout};

/// The largest resolution of a dimension: a non-wrapping dimension has `resolution + 1` cells, and
/// cell indices are `u32`.
pub const MAX_RESOLUTION: u32 = u32::MAX - 1;

/// One dimension of the state box, unchecked.
///
/// [`LayoutParams::check`] requires finite bounds with `lo < hi` and a resolution in
/// [1, [`MAX_RESOLUTION`]].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DimensionParams {
    /// The lower bound.
    pub lo: f64,
    /// The upper bound.
    pub hi: f64,
    /// The number n of cells of width w = (hi − lo)/n that cover [lo, hi] (10 in the paper).
    pub resolution: u32,
    /// Whether the dimension is an angle that wraps around from `hi` to `lo`: it then has n
    /// cells and takes the cell index modulo n; otherwise it has n + 1 cells (the offsets push
    /// the last one past `hi`) and clamps coordinates into [lo, hi].
    pub wraps: bool,
}

impl DimensionParams {
    /// A dimension with the given bounds, resolution and wrap flag.
    pub fn new(lo: f64, hi: f64, resolution: u32, wraps: bool) -> Self {
        Self {
            lo,
            hi,
            resolution,
            wraps,
        }
    }

    /// A non-wrapping dimension: coordinates are clamped into [lo, hi].
    pub fn bounded(lo: f64, hi: f64, resolution: u32) -> Self {
        Self::new(lo, hi, resolution, false)
    }

    /// A wrapping dimension (an angle over [lo, hi)).
    pub fn wrapping(lo: f64, hi: f64, resolution: u32) -> Self {
        Self::new(lo, hi, resolution, true)
    }
}

/// How the grids are shifted against each other.
///
/// Grid k is shifted along dimension j by o_kj = u_kj · w_j with u_kj ∈ [0, 1): the cell index
/// is then floor((x − lo + o_kj) / w_j) (model.md §3).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Offsets {
    /// u_kj = frac(k · δ_j / n_grids) with δ the first d odd integers coprime with n_grids
    /// ([`default_displacement`]): (1, 3) for 10 grids, (1, 3, 7, 9) for 20 (Miller & Glanz;
    /// Sutton & Barto 2018 §9.5.4). The default.
    #[default]
    Displacement,
    /// u_kj = frac(k / n_grids) on every dimension (δ = 1, 1, …): the grids are shifted along the
    /// diagonal, the classic CMAC of Albus.
    Uniform,
    /// u_kj = m_kj / 2³⁰ with m_kj drawn uniformly from [0, 2³⁰) by a ChaCha8 generator seeded
    /// with `seed` (`random_range`), in the order grid 0 dimension 0, grid 0 dimension 1, …,
    /// grid 1 dimension 0, … (grid 0 is drawn too). The quantisation to 2⁻³⁰ cell widths keeps
    /// the cell computation exact integer arithmetic.
    Random {
        /// The seed of the ChaCha8 generator.
        seed: u64,
    },
    /// u_kj = frac(k · δ_j / n_grids) with the given displacement vector δ, one entry per
    /// dimension.
    Explicit(Vec<u32>),
}

/// The parameters of a tile-coding layout, unchecked; [`check`](Self::check) validates them into
/// a [`Layout`].
///
/// Serialised with serde; unknown fields are rejected. `offsets` defaults to
/// [`Offsets::Displacement`] and `hash_table_size` to none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutParams {
    /// The number of overlapping grids (tilings), at least 1: every input activates exactly this
    /// many features.
    pub n_grids: usize,
    /// The state box, one entry per state dimension (at least one).
    pub dims: Vec<DimensionParams>,
    /// The number of discrete actions, at least 1: every action has its own cell.
    pub n_actions: usize,
    /// How the grids are shifted against each other.
    #[serde(default)]
    pub offsets: Offsets,
    /// If set, the cells of each grid are hashed into a table of this many features (at least
    /// `n_grids × n_actions`, at most `u32::MAX`), for boxes whose full layout is too large. Off
    /// by default.
    #[serde(default)]
    pub hash_table_size: Option<usize>,
}

impl LayoutParams {
    /// A layout with default offsets ([`Offsets::Displacement`]) and no hashing.
    pub fn new(n_grids: usize, dims: Vec<DimensionParams>, n_actions: usize) -> Self {
        Self {
            n_grids,
            dims,
            n_actions,
            offsets: Offsets::Displacement,
            hash_table_size: None,
        }
    }

    /// The paper's mountain-car layout: 10 grids of resolution 10 over x ∈ [−2, 2],
    /// ẋ ∈ [−5, 5] (no wrapping; model.md §1.3), 2 actions: 10 · 11 · 11 · 2 = 2,420 features.
    ///
    /// The box repeats the plant's (tiles knows nothing of plants); to follow a plant whose box
    /// was changed, build the layout from its box with [`LayoutParams::new`].
    pub fn mountain_car() -> Self {
        Self::new(
            10,
            vec![
                DimensionParams::bounded(-2.0, 2.0, 10),
                DimensionParams::bounded(-5.0, 5.0, 10),
            ],
            2,
        )
    }

    /// The paper's acrobot layout: 20 grids of resolution 10 over θ₁, θ₂ ∈ [−π, π) (wrapping),
    /// θ̇₁ ∈ [−4π, 4π], θ̇₂ ∈ [−9π, 9π] (model.md §1.4), 3 actions:
    /// 20 · 10 · 10 · 11 · 11 · 3 = 726,000 features.
    pub fn acrobot() -> Self {
        use std::f64::consts::PI;
        Self::new(
            20,
            vec![
                DimensionParams::wrapping(-PI, PI, 10),
                DimensionParams::wrapping(-PI, PI, 10),
                DimensionParams::bounded(-4.0 * PI, 4.0 * PI, 10),
                DimensionParams::bounded(-9.0 * PI, 9.0 * PI, 10),
            ],
            3,
        )
    }

    /// The same parameters with the given offsets.
    pub fn with_offsets(mut self, offsets: Offsets) -> Self {
        self.offsets = offsets;
        self
    }

    /// The same parameters with hashing into a table of `hash_table_size` features.
    pub fn with_hash_table_size(mut self, hash_table_size: usize) -> Self {
        self.hash_table_size = Some(hash_table_size);
        self
    }

    /// Validates the parameters and builds the layout (offsets and strides are computed here,
    /// once).
    ///
    /// # Errors
    /// The first violated condition, in the order: `n_grids` ≥ 1, `n_actions` ≥ 1, at least one
    /// dimension; per dimension in order: finite `lo` and `hi`, `lo < hi`, `resolution` in
    /// [1, [`MAX_RESOLUTION`]], a finite positive cell width with a finite inverse; an explicit
    /// displacement vector of length d; `hash_table_size` in [`n_grids × n_actions`, `u32::MAX`]
    /// if set, else `n_features` ≤ `u32::MAX`.
    pub fn check(&self) -> Result<Layout, Error> {
        self.validate()?;
        Ok(Layout::build(self.clone()))
    }

    /// Everything [`check`](Self::check) checks; [`Layout::build`] relies on it.
    pub(crate) fn validate(&self) -> Result<(), Error> {
        if self.n_grids == 0 {
            return Err(Error::NGrids {
                n_grids: self.n_grids,
            });
        }
        if self.n_actions == 0 {
            return Err(Error::NActions {
                n_actions: self.n_actions,
            });
        }
        if self.dims.is_empty() {
            return Err(Error::NoDimensions);
        }
        for (dimension, dim) in self.dims.iter().enumerate() {
            for (bound, value) in [("lo", dim.lo), ("hi", dim.hi)] {
                if !value.is_finite() {
                    return Err(Error::NonFiniteBound {
                        dimension,
                        bound,
                        value,
                    });
                }
            }
            if dim.lo >= dim.hi {
                return Err(Error::EmptyInterval {
                    dimension,
                    lo: dim.lo,
                    hi: dim.hi,
                });
            }
            if dim.resolution == 0 || dim.resolution > MAX_RESOLUTION {
                return Err(Error::Resolution {
                    dimension,
                    max: MAX_RESOLUTION,
                    resolution: dim.resolution,
                });
            }
            let width = (dim.hi - dim.lo) / f64::from(dim.resolution);
            if !(width.is_finite() && width > 0.0 && (1.0 / width).is_finite()) {
                return Err(Error::CellWidth { dimension, width });
            }
        }
        if let Offsets::Explicit(delta) = &self.offsets
            && delta.len() != self.dims.len()
        {
            return Err(Error::DisplacementLength {
                expected: self.dims.len(),
                found: delta.len(),
            });
        }
        let per_grid_and_action = self.n_grids as u128 * self.n_actions as u128;
        match self.hash_table_size {
            Some(size) => {
                if (size as u128) < per_grid_and_action || size as u128 > u128::from(u32::MAX) {
                    return Err(Error::HashTableSize {
                        min: per_grid_and_action,
                        max: u32::MAX,
                        hash_table_size: size,
                    });
                }
            }
            None => {
                let n_features = self.dims.iter().fold(per_grid_and_action, |acc, dim| {
                    acc.saturating_mul(u128::from(cells(dim)))
                });
                if n_features > u128::from(u32::MAX) {
                    return Err(Error::TooManyFeatures {
                        max: u32::MAX,
                        n_features,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The number of cells of a dimension: n when it wraps, n + 1 otherwise.
pub(crate) fn cells(dim: &DimensionParams) -> u32 {
    if dim.wraps {
        dim.resolution
    } else {
        dim.resolution + 1
    }
}

/// The default displacement vector: the first `d` odd integers coprime with `n_grids` (model.md §3).
///
/// (1, 3) for 10 grids and d = 2; (1, 3, 7, 9) for 20 grids and d = 4. An odd δ that shares a
/// factor g with `n_grids` gives only `n_grids / g` distinct offsets (δ = 5 with 20 grids gives
/// 4), so that several grids coincide along that dimension; coprime entries give `n_grids`
/// distinct offsets in every dimension. `n_grids` = 0 is treated as 1 (every odd number).
///
/// # References
/// Miller & Glanz, *UNH_CMAC version 2.1* (1996); Sutton & Barto, *Reinforcement Learning: An
/// Introduction*, 2nd ed. (2018), §9.5.4.
pub fn default_displacement(n_grids: usize, d: usize) -> Vec<u32> {
    let n = n_grids.max(1) as u64;
    (1u64..)
        .step_by(2)
        .filter(|&delta| gcd(delta, n) == 1)
        .take(d)
        .map(|delta| u32::try_from(delta).expect("the first d odd numbers coprime with n fit u32"))
        .collect()
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}
