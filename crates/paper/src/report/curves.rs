//! Per-learner curves over runs and model.md §5's divergence test.

use super::load::{LearnerRuns, Run, defined};
use super::stats::{Curve, Stat, curve};

/// The quantities recorded per iteration or evaluation point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// The Bellman residual BR_N (per iteration).
    Residual,
    /// The test success rate (per evaluation).
    SuccessRate,
    /// Mean steps over successful test episodes (per evaluation).
    StepsSuccess,
    /// Mean steps with failed or truncated episodes counted at the step limit (per evaluation).
    StepsCapped,
    /// Ernst et al.'s score J, the mean discounted return over the grid (per evaluation, with a
    /// score only; model.md §5.12).
    Score,
}

impl Metric {
    /// All metrics, in `summary.csv` order.
    pub const ALL: [Metric; 5] = [
        Metric::Residual,
        Metric::SuccessRate,
        Metric::StepsSuccess,
        Metric::StepsCapped,
        Metric::Score,
    ];

    /// The name in `summary.csv` (the run file's field name).
    pub fn key(self) -> &'static str {
        match self {
            Metric::Residual => "bellman_residual",
            Metric::SuccessRate => "success_rate",
            Metric::StepsSuccess => "mean_steps_success",
            Metric::StepsCapped => "mean_steps_capped",
            Metric::Score => "mean_discounted_return",
        }
    }

    /// The per-run points of this metric.
    fn points(self, run: &Run) -> Vec<(u64, Option<f64>)> {
        let field: fn(&fqi::EvaluationRecord) -> f64 = match self {
            Metric::Residual => return run.residuals.iter().map(|&(n, r)| (n, Some(r))).collect(),
            // Only the points that have a score: none without one, none after a divergence.
            Metric::Score => {
                return run
                    .evaluations
                    .iter()
                    .filter_map(|e| Some((u64::from(e.n), Some(e.mean_discounted_return?))))
                    .collect();
            }
            Metric::SuccessRate => |e| e.success_rate,
            Metric::StepsSuccess => |e| e.mean_steps_success,
            Metric::StepsCapped => |e| e.mean_steps_capped,
        };
        run.evaluations
            .iter()
            .map(|e| (u64::from(e.n), defined(field(e))))
            .collect()
    }
}

/// The curves of one learner over its runs.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerCurves {
    /// The learner's name.
    pub learner: String,
    /// The number of runs.
    pub runs: usize,
    /// The number of runs whose residual diverges ([`run_diverges`]).
    pub diverging_runs: usize,
    curves: [Curve; 5],
}

impl LearnerCurves {
    /// The curves of `runs`.
    pub fn of(runs: &LearnerRuns) -> Self {
        let curves = Metric::ALL.map(|m| curve(runs.runs.iter().flat_map(|r| m.points(r))));
        Self {
            learner: runs.learner.clone(),
            runs: runs.runs.len(),
            diverging_runs: runs.runs.iter().filter(|r| run_diverges(r)).count(),
            curves,
        }
    }

    /// Curves of `learner` with only `metric`'s (a figure over another axis than N: the score
    /// against the number of episodes).
    pub(crate) fn with_curve(learner: &str, runs: usize, metric: Metric, points: Curve) -> Self {
        let mut curves: [Curve; 5] = Default::default();
        curves[metric as usize] = points;
        Self {
            learner: learner.to_owned(),
            runs,
            diverging_runs: 0,
            curves,
        }
    }

    /// The curve of `metric`.
    pub fn curve(&self, metric: Metric) -> &Curve {
        // The variants are declared in the order of `Metric::ALL`.
        &self.curves[metric as usize]
    }

    /// The statistics at the last point of `metric` (NaN everywhere if there is none).
    pub fn last(&self, metric: Metric) -> Stat {
        self.curve(metric)
            .last()
            .map_or_else(|| Stat::of(&[]), |(_, s)| *s)
    }
}

/// model.md §5: a residual sequence diverges if a value is non-finite, or if its final value exceeds
/// both 1 and 100 times its smallest value. An empty sequence does not diverge.
pub fn diverges(values: &[f64]) -> bool {
    let Some(&last) = values.last() else {
        return false;
    };
    if values.iter().any(|v| !v.is_finite()) {
        return true;
    }
    let smallest = values.iter().copied().fold(f64::INFINITY, f64::min);
    last > 1.0 && last > 100.0 * smallest
}

/// Whether one run's residual diverges (model.md §5), counting a recorded `diverged_at` as divergence.
pub fn run_diverges(run: &Run) -> bool {
    let values: Vec<f64> = run.residuals.iter().map(|&(_, r)| r).collect();
    run.diverged_at.is_some() || diverges(&values)
}

/// The residual averaged over runs, per iteration (the paper's figures).
pub fn mean_residuals(curves: &LearnerCurves) -> Vec<f64> {
    curves
        .curve(Metric::Residual)
        .iter()
        .map(|(_, s)| s.mean)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn divergence_definition() {
        for (values, expected) in [
            (vec![], false),
            (vec![5.0, 1.0, 0.5], false),
            (vec![0.01, 0.5, 2.0], true),
            (vec![0.01, 0.5, 0.9], false),    // final below 1
            (vec![50.0, 10.0, 200.0], false), // final below 100 × smallest
            (vec![50.0, 1.0, 101.0], true),
            (vec![1.0, f64::INFINITY, 1.0], true),
            (vec![0.0, 1.5], true),
        ] {
            assert_eq!(diverges(&values), expected, "{values:?}");
        }
    }
}
