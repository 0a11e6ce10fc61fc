//! The paper's claims of model.md §6 (C1–C6, X1, T1), each judged by a function with the fixed
//! criterion of model.md §6.1, written in [`Claim::criterion`] and so in `REPORT.md`.

mod acrobot;
mod mountain_car;
mod theory;

pub use acrobot::{c4, c5, c6, final_transitions};
pub use mountain_car::{c1, c2, c3, stable_policy};
pub use theory::{falls_geometrically, t1, theorem1_holds, x1};

use std::fmt::Write as _;

use super::curves::{LearnerCurves, Metric, diverges, mean_residuals};
use super::load::{LearnerRuns, Results, Run, Theorem1};
use super::stats::Stat;
use crate::experiments::{EXPERIMENTS, display_name};

/// Success rate from which a policy counts as goal-reaching ("high success rate").
const HIGH_SUCCESS: f64 = 0.9;

/// The outcome of one claim.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// The numbers meet the criterion.
    Pass,
    /// They do not.
    Fail,
    /// A result it needs is absent; the reason names what is missing.
    NotRun(String),
    /// A finding that is reported with its numbers and not judged.
    Reported,
}

impl Verdict {
    /// The word in the claims table.
    pub fn label(&self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::NotRun(_) => "not run",
            Verdict::Reported => "reported",
        }
    }

    /// [`Verdict::Pass`] if `pass`, else [`Verdict::Fail`].
    pub(crate) fn of(pass: bool) -> Self {
        if pass { Verdict::Pass } else { Verdict::Fail }
    }
}

/// One judged claim.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// `C1` … `C6`, `X1`, `T1`.
    pub id: &'static str,
    /// The experiments it reads.
    pub experiments: &'static str,
    /// The claim, from model.md §6.
    pub statement: &'static str,
    /// The exact criterion.
    pub criterion: &'static str,
    /// The deciding numbers (or why it was not run).
    pub numbers: String,
    /// The few numbers that decide it, for a table cell (the ablations' tables; empty when
    /// not run).
    pub short: String,
    /// The outcome.
    pub verdict: Verdict,
}

impl Claim {
    /// The experiments it reads: the experiment ids named in [`Claim::experiments`].
    pub fn reads(&self) -> impl Iterator<Item = &'static str> {
        self.experiments
            .split([' ', ',', '(', ')'])
            .filter(|word| EXPERIMENTS.contains(word))
    }
}

/// All claims, in model.md §6's order.
pub fn judge_all(results: &Results) -> Vec<Claim> {
    Vec::from([c1, c2, c3, c4, c5, c6, x1, t1].map(|judge| judge(results)))
}

/// `Ok((verdict, deciding numbers, the few that decide it))`, or `Err(what is missing)`.
type Judgement = Result<(Verdict, String, String), String>;

pub(super) fn claim(
    id: &'static str,
    experiments: &'static str,
    statement: &'static str,
    criterion: &'static str,
    judgement: Judgement,
) -> Claim {
    let (verdict, numbers, short) = judgement
        .unwrap_or_else(|missing| (Verdict::NotRun(missing.clone()), missing, String::new()));
    Claim {
        id,
        experiments,
        statement,
        criterion,
        numbers,
        short,
        verdict,
    }
}

/// The final residual averaged over runs, short: "CMAC BR ∞".
fn residual_short(c: &LearnerCurves) -> String {
    let last = c.last(Metric::Residual).mean;
    format!("{} BR {}", display_name(&c.learner), num(last))
}

/// Final mean success rate and capped steps, short: "A-CMAC 0.9500/80.10".
fn policy_short(c: &LearnerCurves) -> String {
    format!(
        "{} {}/{}",
        display_name(&c.learner),
        num(c.last(Metric::SuccessRate).mean),
        num(c.last(Metric::StepsCapped).mean)
    )
}

pub(super) fn need<'a>(
    results: &'a Results,
    experiment: &str,
    learner: &str,
) -> Result<&'a LearnerRuns, String> {
    if results.experiment(experiment).is_none() {
        return Err(format!("no results for `{experiment}`"));
    }
    results
        .runs(experiment, learner)
        .ok_or_else(|| format!("no `{learner}` runs in `{experiment}`"))
}

fn curves(results: &Results, experiment: &str, learner: &str) -> Result<LearnerCurves, String> {
    need(results, experiment, learner).map(LearnerCurves::of)
}

/// A number for the claims table: about 4 significant digits, `∞` and `n/a` for the rest.
pub fn num(x: f64) -> String {
    if x.is_nan() {
        "n/a".to_owned()
    } else if x.is_infinite() {
        (if x > 0.0 { "∞" } else { "−∞" }).to_owned()
    } else if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-3) {
        format!("{x:.3e}")
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else if x.abs() >= 10.0 {
        format!("{x:.2}")
    } else if x.abs() >= 1.0 {
        format!("{x:.3}")
    } else {
        format!("{x:.4}")
    }
}

/// A count for the report: rounded, with thousands separators ("157,861").
pub fn count(x: f64) -> String {
    if !x.is_finite() {
        return num(x);
    }
    let digits = format!("{:.0}", x.abs());
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    if x < 0.0 && digits != "0" {
        format!("-{out}")
    } else {
        out
    }
}

fn better(a: &LearnerCurves, b: &LearnerCurves) -> bool {
    a.last(Metric::SuccessRate).mean >= b.last(Metric::SuccessRate).mean
        && a.last(Metric::StepsCapped).mean < b.last(Metric::StepsCapped).mean
}

fn as_well(a: &LearnerCurves, b: &LearnerCurves) -> bool {
    a.last(Metric::SuccessRate).mean >= b.last(Metric::SuccessRate).mean - 0.05
        && a.last(Metric::StepsCapped).mean <= 1.1 * b.last(Metric::StepsCapped).mean
}

/// "A-CMAC: success 0.95, steps 80.1 (capped 95.2)".
fn policy(c: &LearnerCurves) -> String {
    format!(
        "{}: success {}, steps {} (capped {})",
        display_name(&c.learner),
        num(c.last(Metric::SuccessRate).mean),
        num(c.last(Metric::StepsSuccess).mean),
        num(c.last(Metric::StepsCapped).mean)
    )
}

fn residual(c: &LearnerCurves) -> String {
    let mean = mean_residuals(c);
    let last_median = c.last(Metric::Residual).median;
    format!(
        "{} mean residual {} at the end (smallest {}, median {}; {} of {} runs diverge)",
        display_name(&c.learner),
        num(c.last(Metric::Residual).mean),
        num(mean.iter().copied().fold(f64::INFINITY, f64::min)),
        num(last_median),
        c.diverging_runs,
        c.runs
    )
}

fn learners<const K: usize>(
    results: &Results,
    experiment: &str,
    names: [&str; K],
) -> Result<[LearnerCurves; K], String> {
    let mut out = Vec::with_capacity(K);
    for name in names {
        out.push(curves(results, experiment, name)?);
    }
    out.try_into()
        .map_err(|_| "internal: learner count".to_owned())
}

/// What the claims' tests build their results from.
#[cfg(test)]
mod support {
    use super::*;
    use crate::report::load::{Experiment, evaluation};

    /// A run with the given residuals, evaluations (n, success, steps, capped) every 100
    /// iterations from 0, and rounds.
    pub(super) fn run(
        k: u64,
        residuals: &[f64],
        evals: &[(f64, f64, f64)],
        rounds: &[(u64, u64)],
    ) -> Run {
        Run {
            run: k,
            config: serde_json::Map::new(),
            residuals: residuals
                .iter()
                .enumerate()
                .map(|(i, r)| (i as u64 + 1, *r))
                .collect(),
            evaluations: evals
                .iter()
                .enumerate()
                .map(|(i, &(s, m, c))| evaluation(100 * i as u32, s, m, c))
                .collect(),
            rounds: rounds.to_vec(),
            last_round: None,
            diverged_at: None,
        }
    }

    /// Runs that all end with one policy; three copies with slightly different steps, so that
    /// intervals are non-degenerate.
    pub(super) fn policy_runs(
        residuals: &[f64],
        success: f64,
        steps: f64,
        capped: f64,
    ) -> Vec<Run> {
        (0..3)
            .map(|k| {
                let d = k as f64 - 1.0;
                run(
                    k,
                    residuals,
                    &[(success, steps + d, capped + d)],
                    &[(50, 6200)],
                )
            })
            .collect()
    }

    pub(super) fn results(entries: Vec<(&str, &str, Vec<Run>)>) -> Results {
        let mut results = Results::default();
        for (exp, learner, runs) in entries {
            let experiment = match results.experiments.iter_mut().position(|e| e.id == exp) {
                Some(i) => &mut results.experiments[i],
                None => {
                    results.experiments.push(Experiment {
                        id: exp.to_owned(),
                        learners: Vec::new(),
                        theorem1: None,
                    });
                    results.experiments.last_mut().unwrap()
                }
            };
            experiment.learners.push(LearnerRuns {
                learner: learner.to_owned(),
                runs,
            });
        }
        results
    }

    #[track_caller]
    pub(super) fn check(judge: fn(&Results) -> Claim, results: &Results, expected: &str) {
        let claim = judge(results);
        assert_eq!(
            claim.verdict.label(),
            expected,
            "{}: {}",
            claim.id,
            claim.numbers
        );
    }

    pub(super) const DIVERGING: [f64; 3] = [1.0, 10.0, 1000.0];
    pub(super) const CONVERGING: [f64; 3] = [10.0, 1.0, 0.1];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_numbers() {
        assert_eq!(count(157_861.0), "157,861");
        assert_eq!(count(999.4), "999");
        assert_eq!(count(1_000.0), "1,000");
        assert_eq!(num(f64::INFINITY), "∞");
        assert_eq!(num(f64::NAN), "n/a");
        assert_eq!(num(55.126), "55.13");
        assert_eq!(num(0.95), "0.9500");
        assert_eq!(num(123_456.0), "1.235e5");
    }
}
