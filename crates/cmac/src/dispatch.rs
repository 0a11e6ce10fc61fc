//! The one place that chooses a fast path. Every pass of [`Learner`](crate::Learner) and
//! [`QFunction`](crate::QFunction) checks its inputs, then calls one of these functions, which
//! picks the loops:
//!
//! - a fit of the averagers (A-CMAC, AE-CMAC) in `Sweeps` or `Consecutive` order runs weight by
//!   weight over the transposed index ([`crate::transposed`], 16 weights side by side, on AVX
//!   where the CPU has it);
//! - an LMS fit runs row by row on a dense copy of the weights that the rows touch, renumbered
//!   by first activation ([`crate::compact`]);
//! - every fit runs row by row without bounds checks ([`crate::rows`]), prefetching the
//!   weights a few patterns ahead only in `Shuffled` order: in collection order consecutive
//!   transitions share most of their cells and the hardware already holds their weights;
//! - the value and target passes run row by row ([`crate::rows`]) and the fused pass over linked
//!   rows ([`crate::fused`]), none of them prefetching: their rows come in collection order.
//!
//! [`Path::Rules`] runs the plain loops of [`crate::rules`] instead, for the reference API;
//! [`Path::Baseline`] is the fast path on the baseline instruction set (tests check it on every
//! machine).

use crate::compact;
use crate::rows::{self, UncheckedRule};
use crate::rules::eq::{self, Averager, Lms, Rule, Sequence};
use crate::transposed::{Isa, Repeat, average_transposed};
use crate::{FeatureMatrix, Order};

/// Which loops a fit runs.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Path {
    /// The fastest on this CPU.
    Fast,
    /// [`Path::Fast`] on the baseline instruction set.
    #[cfg_attr(not(test), allow(dead_code))]
    Baseline,
    /// The plain loops of [`crate::rules`].
    Rules,
}

/// The rule a fit presents TF to.
pub(crate) enum Update<'a> {
    /// The LMS rule (2) with its per-fit step scale (α or α/m).
    Lms { scale: f64 },
    /// The averager rule (4) with its "updated since initialisation" bit set.
    Averager { alpha: f64, updated: &'a mut [u64] },
}

/// One presentation of TF: the training inputs, one target per row, and the order.
pub(crate) struct Presentation<'a> {
    pub(crate) inputs: &'a FeatureMatrix,
    pub(crate) targets: &'a [f64],
    pub(crate) order: Order,
    /// Presentations of each row.
    pub(crate) d: usize,
    /// TF expanded and shuffled (row ids), for [`Order::Shuffled`]; unused otherwise.
    pub(crate) shuffled: &'a [u32],
}

/// Presents TF to the rule on `path`.
///
/// # Safety
/// Every index of `p.inputs` is below `w.len()` (and, for the averager, below 64 ·
/// `updated.len()`), `p.targets` has one entry per row and there are fewer than 2³² rows; in
/// `Shuffled` order every entry of `p.shuffled` is below the number of rows.
pub(crate) unsafe fn fit(p: Presentation<'_>, mut update: Update<'_>, w: &mut [f64], path: Path) {
    let (idx, m, targets) = (p.inputs.as_slice(), p.inputs.n_grids(), p.targets);
    if let Update::Averager { alpha, updated } = &mut update
        && path != Path::Rules
    {
        let repeat = match p.order {
            Order::Sweeps => Some(Repeat::Sweeps(p.d)),
            Order::Consecutive => Some(Repeat::Consecutive(p.d)),
            Order::Shuffled => None,
        };
        if let Some(repeat) = repeat {
            let isa = if path == Path::Fast {
                Isa::Detect
            } else {
                Isa::Baseline
            };
            let t = p.inputs.transposed();
            average_transposed(t, w, updated, targets, *alpha, repeat, isa);
            return;
        }
    }
    let seq = match p.order {
        Order::Sweeps => Sequence::Sweeps(p.d),
        Order::Consecutive => Sequence::Consecutive(p.d),
        Order::Shuffled => Sequence::Rows(p.shuffled),
    };
    match update {
        Update::Lms { scale } if path != Path::Rules => {
            // SAFETY: the precondition of `fit`: the compact matrix's indices are below its dense
            // length, the original's below `w.len()`.
            unsafe { compact::present(&mut Lms { scale }, p.inputs.compact(), w, m, targets, seq) }
        }
        Update::Lms { scale } => run(&mut Lms { scale }, w, idx, m, targets, seq, path),
        Update::Averager { alpha, updated } => {
            let mut rule = Averager { alpha, updated };
            run(&mut rule, w, idx, m, targets, seq, path);
        }
    }

    fn run<R: Rule + UncheckedRule>(
        rule: &mut R,
        w: &mut [f64],
        idx: &[u32],
        m: usize,
        targets: &[f64],
        seq: Sequence<'_>,
        path: Path,
    ) {
        match path {
            Path::Rules => eq::present(rule, w, idx, m, targets, seq),
            // SAFETY: the precondition of `fit`, which is that of `rows::present`.
            Path::Fast | Path::Baseline => unsafe { rows::present(rule, w, idx, m, targets, seq) },
        }
    }
}

// The value, max and target passes run row by row, the fused pass over linked rows.
pub(crate) use crate::fused::targets_and_values;
pub(crate) use crate::rows::{targets, values};

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::Path;
    use crate::{Dims, FeatureMatrix, Learner, LearnerKind, LearnerParams, Order};

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(100))]

        /// Every path (this CPU's fastest, the baseline instruction set, the rules) gives the
        /// same weights, flags and reports, fit after fit, for every learner and order.
        #[test]
        fn every_path_gives_the_bits_of_the_rules(
            kind_pick in 0u8..4, order_pick in 0u8..3, seed in any::<u64>(),
            n_cells in 1usize..40, n_actions in 1usize..4,
            m in prop_oneof![1usize..7, Just(10), Just(20)], n in 0usize..80,
            d in 1u32..4, alpha in 0.001f64..=1.0, weight_reset in any::<bool>(),
            raw in proptest::collection::vec(any::<u32>(), 0..1600),
            ys in proptest::collection::vec(-5.0f64..5.0, 80),
        ) {
            let kind = [LearnerKind::Cmac, LearnerKind::ACmac, LearnerKind::AeCmac,
                LearnerKind::AeCmacExact][kind_pick as usize];
            let order = match order_pick {
                0 => Order::Sweeps,
                1 => Order::Consecutive,
                _ => Order::Shuffled,
            };
            let params = LearnerParams {
                alpha, n_duplicates: d, order, shuffle_seed: seed, weight_reset,
                ..LearnerParams::paper(kind)
            }.check().unwrap();
            let n_features = n_cells * n_actions;
            let idx: Vec<u32> = (0..n * m)
                .map(|j| raw.get(j).copied().unwrap_or(j as u32) % n_features as u32)
                .collect();
            let inputs = FeatureMatrix::from_vec(idx, m).unwrap();
            let dims = Dims { n_features, n_grids: m, n_actions };
            let mut rules = Learner::new(&params, dims).unwrap();
            let (mut fast, mut baseline) = (rules.clone(), rules.clone());
            for it in 0..3 {
                let y: Vec<f64> = (0..n).map(|l| ys[(l + 7 * it) % ys.len()]).collect();
                let expected = rules.fit_on(&inputs, &y, Path::Rules).unwrap();
                let bits = |l: &Learner| -> Vec<u64> {
                    l.q_function().weights().iter().map(|w| w.to_bits()).collect()
                };
                for (learner, path) in [(&mut fast, Path::Fast), (&mut baseline, Path::Baseline)] {
                    prop_assert_eq!(learner.fit_on(&inputs, &y, path).unwrap(), expected);
                    prop_assert_eq!(bits(learner), bits(&rules), "{:?}", path);
                    for i in 0..n_features {
                        prop_assert_eq!(learner.is_updated(i), rules.is_updated(i));
                    }
                }
            }
        }
    }
}
