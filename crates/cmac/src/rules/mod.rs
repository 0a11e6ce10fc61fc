//! The learners' rules as the paper writes them: the reference that every fast pass of this crate
//! is held to, bit for bit.
//!
//! An input x = (s, u) activates m = `n_grids` features A(x), and
//!
//! - the LMS CMAC reads Q̂(x) = Σ_{i∈A(x)} w_i and updates, per pattern (x, y), the paper's (2):
//!   e = y − Q̂(x), then w_i ← w_i + α e for every i ∈ A(x) (or α e / m, [`LmsStep::Normalized`](crate::LmsStep::Normalized));
//! - the averagers (A-CMAC, AE-CMAC) read Q̂(x) = (1/m) Σ_{i∈A(x)} w_i and update, the paper's
//!   (4)–(5): w_i ← y on the first update of i since initialisation, else
//!   w_i ← (1 − α) w_i + α y; the AE-CMAC takes α = 1/|TF|;
//! - the exact-mean CMAC sets w_i to the mean of the targets of all patterns that activate i;
//! - a target is y = r if the transition is terminal, else r + γ max_a Q̂(s′, a).
//!
//! The functions here run those rules in plain loops with checked indexing, pattern by pattern
//! in the parameters' presentation order ([`Order`]). [`Learner::fit`] and the passes of
//! [`QFunction`] give the same bits faster (unchecked rows, the averagers weight by weight over
//! a transposed index, the target and value passes fused); the crate's tests hold them to these
//! functions, and its benchmarks report the speed-up over them. Use the methods of [`Learner`]
//! and [`QFunction`] in real code.
//!
//! The arithmetic that defines the learners' numbers, which both share:
//! - a sum of active weights ([`sum`]) runs in 4 partial sums: lane j starts at `0.0` and adds
//!   the terms k ≡ j (mod 4) in row order, and the sum is (lane 0 + lane 1) + (lane 2 + lane 3);
//!   a mean is that sum divided by m;
//! - the LMS step is `scale · (y − Q̂(x))` with `scale` = α, or α/m computed once per fit;
//! - the averager update is `(1 − α) · w + (α · y)`, both factors computed once per pattern;
//! - the max over actions of means is the max of the sums divided by m (division by m > 0 is
//!   monotone), and a NaN sum wins the max;
//! - the exact mean sums the targets of distinct transitions in row order (duplicates do not
//!   change a mean).
//!
//! [`Order`]: crate::Order

use crate::dispatch::Path;
use crate::{CmacError, FeatureMatrix, FitReport, Learner, QFunction};

pub(crate) mod eq;

pub use eq::sum;

/// [`Learner::fit`] by the rules, pattern by pattern.
///
/// # Errors
/// As [`Learner::fit`].
pub fn fit(
    learner: &mut Learner,
    inputs: &FeatureMatrix,
    targets: &[f64],
) -> Result<FitReport, CmacError> {
    learner.fit_on(inputs, targets, Path::Rules)
}

/// [`QFunction::values`] by the rules: Q̂(x_l) of every row.
///
/// # Errors
/// As [`QFunction::values`].
pub fn values(q: &QFunction, features: &FeatureMatrix, out: &mut [f64]) -> Result<(), CmacError> {
    q.check_value_inputs(features, out)?;
    eq::values(q.reader(), features.as_slice(), out);
    Ok(())
}

/// [`QFunction::max_values`] by the rules: max_a Q̂(s′_l, a) of every row.
///
/// # Errors
/// As [`QFunction::max_values`].
pub fn max_values(
    q: &QFunction,
    next_bases: &FeatureMatrix,
    out: &mut [f64],
) -> Result<(), CmacError> {
    q.check_base_inputs(next_bases, out)?;
    eq::targets(q.reader(), next_bases.as_slice(), None, out);
    Ok(())
}

/// [`QFunction::targets`] by the rules: y_l = r_l if terminal, else r_l + γ max_a Q̂(s′_l, a).
///
/// # Errors
/// As [`QFunction::targets`].
pub fn targets(
    q: &QFunction,
    next_bases: &FeatureMatrix,
    rewards: &[f64],
    terminal: &[bool],
    discount: f64,
    out: &mut [f64],
) -> Result<(), CmacError> {
    let bellman = q.check_target_inputs(next_bases, rewards, terminal, discount, out)?;
    eq::targets(q.reader(), next_bases.as_slice(), Some(bellman), out);
    Ok(())
}
