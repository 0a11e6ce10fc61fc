//! The plain loops: the same arithmetic as the crate's passes, in the same order, with checked
//! indexing and no prefetching.
//!
//! They exist so that tests can check that the fast passes are bit-identical to a straightforward
//! implementation, and so that benchmarks can report the speed-up over a plain loop measured in
//! the same run (SPEC §8 P3). Use the methods of [`Learner`] and [`QFunction`] in real code.

use crate::learner::Kernel;
use crate::{CmacError, FeatureMatrix, FitReport, Learner, QFunction, kernels};

/// [`Learner::fit`] with plain loops.
///
/// # Errors
/// As [`Learner::fit`].
pub fn fit(
    learner: &mut Learner,
    inputs: &FeatureMatrix,
    targets: &[f64],
) -> Result<FitReport, CmacError> {
    learner.fit_with(inputs, targets, Kernel::Plain)
}

/// [`QFunction::values`] with a plain loop.
///
/// # Errors
/// As [`QFunction::values`].
pub fn values(q: &QFunction, features: &FeatureMatrix, out: &mut [f64]) -> Result<(), CmacError> {
    q.check_inputs(features)?;
    crate::qfunction::check_len("length of out", features.n_rows(), out.len())?;
    kernels::values(
        q.weights(),
        features.as_slice(),
        q.n_grids(),
        q.divisor_for_reference(),
        out,
    );
    Ok(())
}

/// [`QFunction::max_values`] with a plain loop.
///
/// # Errors
/// As [`QFunction::max_values`].
pub fn max_values(
    q: &QFunction,
    next_bases: &FeatureMatrix,
    out: &mut [f64],
) -> Result<(), CmacError> {
    q.check_base_inputs(next_bases, out)?;
    kernels::targets(
        q.weights(),
        next_bases.as_slice(),
        q.n_grids(),
        q.n_actions(),
        q.divisor_for_reference(),
        None,
        out,
    );
    Ok(())
}

/// [`QFunction::targets`] with a plain loop.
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
    q.check_target_inputs(next_bases, rewards, terminal, discount, out)?;
    kernels::targets(
        q.weights(),
        next_bases.as_slice(),
        q.n_grids(),
        q.n_actions(),
        q.divisor_for_reference(),
        Some((rewards, terminal, discount)),
        out,
    );
    Ok(())
}
