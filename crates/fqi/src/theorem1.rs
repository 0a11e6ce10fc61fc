//! The check of Theorem 1 (model.md §5.9) on a fixed transition set: A-CMAC fitted Q iteration
//! from starts that agree on the untouched features meets one fixed point, from starts that do
//! not it may stay apart (setting initial weights does not mark them as updated).

use fqi_cmac::{FeatureMatrix, Learner, LearnerParams};
use rand::Rng;
use serde::Serialize;

use crate::approximator::bellman_residual;
use crate::error::FqiError;
use crate::run::RunOutcome;
use crate::seeds;

/// The measurements of [`theorem1_check`], serialisable as the `theorem1.json` that
/// `cargo xtask report` reads (non-finite numbers as null).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Theorem1Report {
    /// The experiment whose transition set was used.
    pub experiment: String,
    /// The run whose transition set was used.
    pub run: u32,
    /// Features of the layout.
    pub n_features: usize,
    /// Features that some training input activates ("touched").
    pub n_touched: usize,
    /// Features that no training input activates.
    pub n_untouched_features: usize,
    /// Untouched features that some next-state input (s′, u) reads.
    pub n_untouched_read: usize,
    /// Per iteration N: sup over the training inputs and all (s′, u) of |Q̂_N − Q̂′_N| between the
    /// zero start and the start that is random on the touched features.
    pub distance: Vec<f64>,
    /// Per iteration: the Bellman residual from zero weights.
    pub residuals_from_zero: Vec<f64>,
    /// Per iteration: the Bellman residual from the start random on the touched features.
    pub residuals_from_random: Vec<f64>,
    /// The last entry of `distance`: the two limits when the untouched features are equal (0).
    pub max_difference_same_untouched: f64,
    /// The same sup distance after the last iteration between the zero start and a start that is
    /// random on the untouched features too.
    pub max_difference_other_untouched: f64,
}

/// Runs A-CMAC fitted Q iteration (the run's α and `n_duplicates`, sweeps, warm start, its
/// discount) for `n_iterations` on the final transition set of `outcome` from three starts: all
/// weights 0; weights uniform in [−`amplitude`, 0) on the touched features and 0 elsewhere; and
/// that start with the untouched features uniform in [−`amplitude`, 0) too. The random weights
/// come from the stream `theorem1` of `seed` (see [`crate::seeds`]).
///
/// # Errors
/// [`FqiError::Learner`] if the run's learner parameters are not valid for an A-CMAC.
pub fn theorem1_check(
    outcome: &RunOutcome,
    n_iterations: usize,
    amplitude: f64,
    seed: u64,
) -> Result<Theorem1Report, FqiError> {
    let (data, config) = (&outcome.transitions, &outcome.result.config);
    let (n_features, n_actions) = (outcome.layout.n_features(), outcome.layout.n_actions());
    // The A-CMAC of the paper's setting (sweeps, no weight reset) with the run's α and duplicates.
    let params = LearnerParams {
        alpha: config.learner.alpha,
        n_duplicates: config.fqi.n_duplicates as u32,
        ..LearnerParams::acmac()
    }
    .check()?;
    let (features, next_bases) = (data.features(), data.next_bases());
    let mut touched = vec![false; n_features];
    for &f in features.as_slice() {
        touched[f as usize] = true;
    }
    // Every (s′, u) input, for the distance and the count of untouched features read.
    let mut next_inputs = Vec::with_capacity(data.len() * features.n_grids() * n_actions);
    for row in next_bases.rows() {
        for a in 0..n_actions as u32 {
            next_inputs.extend(row.iter().map(|b| b + a));
        }
    }
    let mut untouched_read = vec![false; n_features];
    for &f in &next_inputs {
        if let Some(r) = untouched_read.get_mut(f as usize) {
            *r = !touched[f as usize];
        }
    }
    let next_inputs = FeatureMatrix::from_vec(next_inputs, features.n_grids())?;

    let stream = seeds::stream_seed("theorem1", &[seeds::SeedPart::Int(seed)]);
    let mut rng = seeds::rng_from_seed(stream);
    let random: Vec<f64> = (0..n_features)
        .map(|_| -amplitude * rng.random::<f64>())
        .collect();
    // From zero; random on the touched features; random on every feature.
    let mut starts = Vec::with_capacity(3);
    for variant in 0..3 {
        let mut learner = Learner::for_layout(&params, &outcome.layout)?;
        let w = learner.q_function_mut().weights_mut();
        for i in 0..n_features {
            w[i] = match (variant, touched[i]) {
                (1 | 2, true) | (2, false) => random[i],
                _ => 0.0,
            };
        }
        starts.push(learner);
    }

    let n = data.len();
    let (mut y, mut pred_new) = (vec![0.0; n], vec![0.0; n]);
    let mut pred = vec![vec![0.0; n]; 3];
    for (learner, p) in starts.iter().zip(&mut pred) {
        learner.q_function().values(features, p)?;
    }
    let mut residuals: [Vec<f64>; 3] = Default::default();
    let mut distance = Vec::with_capacity(n_iterations);
    for _ in 0..n_iterations {
        for ((learner, p), r) in starts.iter_mut().zip(&mut pred).zip(&mut residuals) {
            let (rewards, terminal) = (data.rewards(), data.terminal());
            let discount = config.fqi.discount;
            learner
                .q_function()
                .targets(next_bases, rewards, terminal, discount, &mut y)?;
            learner.fit(features, &y)?;
            learner.q_function().values(features, &mut pred_new)?;
            r.push(bellman_residual(&pred_new, p));
            std::mem::swap(p, &mut pred_new);
        }
        distance.push(sup_distance(
            &starts[0],
            &starts[1],
            features,
            &next_inputs,
        )?);
    }
    let other_untouched = sup_distance(&starts[0], &starts[2], features, &next_inputs)?;
    let n_touched = touched.iter().filter(|&&t| t).count();
    let [residuals_from_zero, residuals_from_random, _] = residuals;
    Ok(Theorem1Report {
        experiment: outcome.result.experiment.clone(),
        run: outcome.result.run,
        n_features,
        n_touched,
        n_untouched_features: n_features - n_touched,
        n_untouched_read: untouched_read.iter().filter(|&&r| r).count(),
        max_difference_same_untouched: distance.last().copied().unwrap_or(f64::NAN),
        max_difference_other_untouched: other_untouched,
        distance,
        residuals_from_zero,
        residuals_from_random,
    })
}

fn sup_distance(
    a: &Learner,
    b: &Learner,
    features: &FeatureMatrix,
    next_inputs: &FeatureMatrix,
) -> Result<f64, FqiError> {
    let mut sup: f64 = 0.0;
    for inputs in [features, next_inputs] {
        let mut va = vec![0.0; inputs.n_rows()];
        let mut vb = vec![0.0; inputs.n_rows()];
        a.q_function().values(inputs, &mut va)?;
        b.q_function().values(inputs, &mut vb)?;
        for (x, y) in va.iter().zip(&vb) {
            sup = sup.max((x - y).abs());
        }
    }
    Ok(sup)
}
