//! The paper's claims of model.md §6 (C1–C6, X1, T1), each judged by a function with a fixed criterion.
//!
//! The criteria were fixed before any paper-scale result existed and are not tuned to results.
//! Where the paper leaves a threshold open, the choice is written in [`Claim::criterion`] and so in
//! `REPORT.md`. Shared definitions (all on the last evaluation point, statistics over runs):
//! - *diverges* / *converges*: model.md §5's test (non-finite, or final > both 1 and 100 × smallest)
//!   applied to the residual averaged over runs; *converges* is its negation.
//! - *high success rate*: mean success rate ≥ 0.9.
//! - *A does better than B*: A's mean success rate ≥ B's and A's mean capped steps (failures at
//!   the step limit) < B's.
//! - *A does as well as B*: A's mean success rate ≥ B's − 0.05 and A's mean capped steps ≤ 1.1 ×
//!   B's.

use std::fmt::Write as _;

use super::curves::{LearnerCurves, Metric, diverges, mean_residuals};
use super::load::{LearnerRuns, Results, Run, Theorem1};
use super::stats::Stat;

/// Success rate from which a policy counts as goal-reaching ("high success rate").
const HIGH_SUCCESS: f64 = 0.9;

/// The outcome of one claim.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// The numbers meet the criterion.
    Pass,
    /// They do not.
    Fail,
    /// A result it needs is absent; the reason names what is missing.
    NotRun(String),
}

impl Verdict {
    /// The word in the claims table.
    pub(crate) fn label(&self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::NotRun(_) => "not run",
        }
    }
}

/// One judged claim.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Claim {
    /// `C1` … `C6`, `X1`, `T1`.
    pub(crate) id: &'static str,
    /// The experiments it reads.
    pub(crate) experiments: &'static str,
    /// The claim, from model.md §6.
    pub(crate) statement: &'static str,
    /// The exact criterion.
    pub(crate) criterion: &'static str,
    /// The deciding numbers (or why it was not run).
    pub(crate) numbers: String,
    /// The few numbers that decide it, for a table cell (the ablations' tables; empty when
    /// not run).
    pub(crate) short: String,
    /// The outcome.
    pub(crate) verdict: Verdict,
}

/// All claims, in model.md §6's order.
pub(crate) fn judge_all(results: &Results) -> Vec<Claim> {
    vec![
        c1(results),
        c2(results),
        c3(results),
        c4(results),
        c5(results),
        c6(results),
        x1(results),
        t1(results),
    ]
}

/// `Ok((pass, deciding numbers, the few that decide it))`, or `Err(what is missing)`.
type Judgement = Result<(bool, String, String), String>;

fn claim(
    id: &'static str,
    experiments: &'static str,
    statement: &'static str,
    criterion: &'static str,
    judgement: Judgement,
) -> Claim {
    let (numbers, short, verdict) = match judgement {
        Ok((true, numbers, short)) => (numbers, short, Verdict::Pass),
        Ok((false, numbers, short)) => (numbers, short, Verdict::Fail),
        Err(missing) => (missing.clone(), String::new(), Verdict::NotRun(missing)),
    };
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
    let mean = mean_residuals(c);
    format!(
        "{} BR {}",
        display_name(&c.learner),
        num(mean.last().copied().unwrap_or(f64::NAN))
    )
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

fn need<'a>(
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
pub(crate) fn num(x: f64) -> String {
    if x.is_nan() {
        "n/a".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 {
            "∞".to_owned()
        } else {
            "−∞".to_owned()
        }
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
pub(crate) fn count(x: f64) -> String {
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
        num(mean.last().copied().unwrap_or(f64::NAN)),
        num(mean.iter().copied().fold(f64::INFINITY, f64::min)),
        num(last_median),
        c.diverging_runs,
        c.runs
    )
}

/// The learner's name as the paper writes it.
pub(crate) fn display_name(learner: &str) -> &str {
    match learner {
        "cmac" => "CMAC",
        "cmac-reset" => "CMAC (weight reset)",
        "acmac" => "A-CMAC",
        "aecmac" => "AE-CMAC",
        "aecmac-exact" => "exact-mean CMAC",
        other => other,
    }
}

/// C1: on `mc-50` the CMAC's averaged residual diverges, the A-CMAC's and AE-CMAC's converge.
pub(crate) fn c1(results: &Results) -> Claim {
    claim(
        "C1",
        "mc-50",
        "The CMAC's Bellman residual, averaged over the runs as in the paper's figures, diverges; \
         the A-CMAC's and AE-CMAC's converge.",
        "model.md §5's divergence test on the residual averaged over runs: CMAC diverges, A-CMAC and \
         AE-CMAC do not.",
        (|| {
            let [cmac, acmac, aecmac] = learners(results, "mc-50", ["cmac", "acmac", "aecmac"])?;
            let pass = diverges(&mean_residuals(&cmac))
                && !diverges(&mean_residuals(&acmac))
                && !diverges(&mean_residuals(&aecmac));
            Ok((
                pass,
                [residual(&cmac), residual(&acmac), residual(&aecmac)].join("; "),
                [&cmac, &acmac, &aecmac].map(residual_short).join(", "),
            ))
        })(),
    )
}

/// C2: on `mc-50` the A-CMAC's policy is good but not optimal, and beats the AE-CMAC's.
pub(crate) fn c2(results: &Results) -> Claim {
    claim(
        "C2",
        "mc-50",
        "The A-CMAC learns a good but not optimal policy (more than 17 steps, high success rate), \
         and does better than the AE-CMAC.",
        "At the last evaluation: A-CMAC mean steps over successful episodes > 17 and mean success \
         rate ≥ 0.9; A-CMAC does better than AE-CMAC (success rate ≥, capped steps <).",
        (|| {
            let [acmac, aecmac] = learners(results, "mc-50", ["acmac", "aecmac"])?;
            let good = acmac.last(Metric::StepsSuccess).mean > 17.0
                && acmac.last(Metric::SuccessRate).mean >= HIGH_SUCCESS;
            Ok((
                good && better(&acmac, &aecmac),
                [policy(&acmac), policy(&aecmac)].join("; "),
                format!(
                    "A-CMAC steps {}; {}",
                    num(acmac.last(Metric::StepsSuccess).mean),
                    [&acmac, &aecmac].map(policy_short).join(", ")
                ),
            ))
        })(),
    )
}

/// Whether a run's policy converged to a stable goal-reaching one: its last (up to) 5 evaluations
/// all have success rate ≥ 0.9 and differ by at most 0.05.
pub(crate) fn stable_policy(run: &Run) -> bool {
    let rates: Vec<f64> = run
        .evaluations
        .iter()
        .rev()
        .take(5)
        .map(|e| e.success_rate.unwrap_or(f64::NAN))
        .collect();
    if rates.is_empty() || rates.iter().any(|r| r.is_nan() || *r < HIGH_SUCCESS) {
        return false;
    }
    let hi = rates.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lo = rates.iter().copied().fold(f64::INFINITY, f64::min);
    hi - lo <= 0.05
}

fn stable_fraction(runs: &LearnerRuns) -> (usize, usize) {
    let stable = runs.runs.iter().filter(|r| stable_policy(r)).count();
    (stable, runs.runs.len())
}

/// C3: on `mc-150` the CMAC reaches a stable policy more often than on `mc-50` and beats both
/// averagers.
pub(crate) fn c3(results: &Results) -> Claim {
    claim(
        "C3",
        "mc-150 (and mc-50)",
        "With 150 episodes the CMAC converges to a stable policy more often and then beats both \
         averagers (final success rate and mean steps); its residual may still diverge.",
        "The fraction of CMAC runs with a stable policy (last 5 evaluations all with success rate \
         ≥ 0.9, within 0.05 of each other) is larger on mc-150 than on mc-50, and on mc-150 the \
         CMAC does better than A-CMAC and AE-CMAC (success rate ≥, capped steps <). Residual \
         divergence is reported, not judged.",
        (|| {
            let [cmac, acmac, aecmac] = learners(results, "mc-150", ["cmac", "acmac", "aecmac"])?;
            let few = need(results, "mc-50", "cmac")
                .map_err(|e| format!("{e} (needed for the stability comparison)"))?;
            let many = need(results, "mc-150", "cmac")?;
            let (s50, n50) = stable_fraction(few);
            let (s150, n150) = stable_fraction(many);
            let more_often = s150 as f64 / n150 as f64 > s50 as f64 / n50 as f64;
            let beats = better(&cmac, &acmac) && better(&cmac, &aecmac);
            let numbers = format!(
                "stable CMAC runs: mc-150 {s150}/{n150}, mc-50 {s50}/{n50}; {}; {}; {}; {}",
                policy(&cmac),
                policy(&acmac),
                policy(&aecmac),
                residual(&cmac)
            );
            let short = format!(
                "stable {s150}/{n150} vs {s50}/{n50}; {}",
                [&cmac, &acmac, &aecmac].map(policy_short).join(", ")
            );
            Ok((more_often && beats, numbers, short))
        })(),
    )
}

/// Mean over runs of the cumulative transitions after the last round.
pub(crate) fn final_transitions(runs: &LearnerRuns) -> f64 {
    let values: Vec<f64> = runs
        .runs
        .iter()
        .filter_map(|r| r.rounds.last().map(|&(_, t)| t as f64))
        .collect();
    Stat::of(&values).mean
}

/// C4: on `acrobot` the CMAC diverges, the averagers converge, the A-CMAC settles early on a
/// goal-reaching policy and collects the fewest transitions.
pub(crate) fn c4(results: &Results) -> Claim {
    claim(
        "C4",
        "acrobot",
        "The CMAC's residual diverges and the averagers' converge; the A-CMAC stabilises on a \
         goal-reaching policy early and so collects the fewest transitions (Table I order).",
        "model.md §5's test on the residual averaged over runs: CMAC diverges, A-CMAC and AE-CMAC do \
         not; the A-CMAC's mean success rate is ≥ 0.9 at every evaluation from one third of the \
         iterations on (N ≥ 200 of 600: the policies that explore rounds 3–6); its mean final \
         transition count is below the CMAC's and the AE-CMAC's.",
        (|| {
            let [cmac, acmac, aecmac] = learners(results, "acrobot", ["cmac", "acmac", "aecmac"])?;
            let residuals = diverges(&mean_residuals(&cmac))
                && !diverges(&mean_residuals(&acmac))
                && !diverges(&mean_residuals(&aecmac));
            let success = acmac.curve(Metric::SuccessRate);
            let last_n = success.last().map_or(0, |(n, _)| *n);
            let from = last_n.div_ceil(3);
            let late: Vec<f64> = success
                .iter()
                .filter(|(n, _)| *n >= from)
                .map(|(_, s)| s.mean)
                .collect();
            let lowest = late.iter().copied().fold(f64::INFINITY, f64::min);
            let early = !late.is_empty() && lowest >= HIGH_SUCCESS;
            let t = |l: &str| need(results, "acrobot", l).map(final_transitions);
            let (tc, ta, te) = (t("cmac")?, t("acmac")?, t("aecmac")?);
            let fewest = ta < tc && ta < te;
            let numbers = format!(
                "{}; {}; {}; A-CMAC lowest mean success rate from N = {from}: {}; final transitions \
                 CMAC {}, A-CMAC {}, AE-CMAC {} (paper 123,304, 63,230, 157,861)",
                residual(&cmac),
                residual(&acmac),
                residual(&aecmac),
                num(lowest),
                count(tc),
                count(ta),
                count(te)
            );
            let short = format!(
                "{}; A-CMAC min success {}; transitions {}/{}/{}",
                [&cmac, &acmac, &aecmac].map(residual_short).join(", "),
                num(lowest),
                count(tc),
                count(ta),
                count(te)
            );
            Ok((residuals && early && fewest, numbers, short))
        })(),
    )
}

/// C5: on `acrobot-large` the CMAC does much better than on `acrobot`, and the A-CMAC reaches
/// about 55 steps.
pub(crate) fn c5(results: &Results) -> Claim {
    claim(
        "C5",
        "acrobot-large (and acrobot)",
        "With 1,500 episodes the CMAC does much better than in `acrobot`; the A-CMAC reaches about \
         55 steps.",
        "\"Much better\": the CMAC's final mean capped steps (failures counted at the 1,000-step \
         limit) on acrobot-large are at most half of those on acrobot. \"About 55\": the A-CMAC's \
         final mean steps over successful test episodes lie in [44, 66] (55 ± 20%).",
        (|| {
            let [large_cmac, acmac] = learners(results, "acrobot-large", ["cmac", "acmac"])?;
            let small_cmac = curves(results, "acrobot", "cmac")
                .map_err(|e| format!("{e} (needed for the comparison)"))?;
            let large = large_cmac.last(Metric::StepsCapped).mean;
            let small = small_cmac.last(Metric::StepsCapped).mean;
            let steps = acmac.last(Metric::StepsSuccess).mean;
            let pass = large <= 0.5 * small && (44.0..=66.0).contains(&steps);
            let numbers = format!(
                "CMAC capped steps: acrobot-large {}, acrobot {}; acrobot-large {}; acrobot {}; \
                 A-CMAC steps {} (paper ≈55)",
                num(large),
                num(small),
                policy(&large_cmac),
                policy(&small_cmac),
                num(steps)
            );
            let short = format!(
                "CMAC capped {} vs {}; A-CMAC steps {}",
                num(large),
                num(small),
                num(steps)
            );
            Ok((pass, numbers, short))
        })(),
    )
}

/// C6: on `acrobot-reset` the CMAC with weight reset clearly beats the A-CMAC.
pub(crate) fn c6(results: &Results) -> Claim {
    claim(
        "C6",
        "acrobot-reset",
        "The CMAC with weight reset clearly beats the A-CMAC.",
        "\"Clearly\": at the last evaluation the CMAC with weight reset has a mean success rate ≥ \
         the A-CMAC's and its 95% interval of mean capped steps lies entirely below the A-CMAC's \
         (upper end < lower end).",
        (|| {
            let [reset, acmac] = learners(results, "acrobot-reset", ["cmac-reset", "acmac"])?;
            let r = reset.last(Metric::StepsCapped);
            let a = acmac.last(Metric::StepsCapped);
            let pass = reset.last(Metric::SuccessRate).mean >= acmac.last(Metric::SuccessRate).mean
                && r.ci_high < a.ci_low;
            let numbers = format!(
                "{}; {}; capped steps 95% intervals [{}, {}] vs [{}, {}]",
                policy(&reset),
                policy(&acmac),
                num(r.ci_low),
                num(r.ci_high),
                num(a.ci_low),
                num(a.ci_high)
            );
            let short = format!(
                "capped [{}, {}] vs [{}, {}]",
                num(r.ci_low),
                num(r.ci_high),
                num(a.ci_low),
                num(a.ci_high)
            );
            Ok((pass, numbers, short))
        })(),
    )
}

/// X1: the exact-mean CMAC does as well as the A-CMAC on `mc-50` and `acrobot`.
pub(crate) fn x1(results: &Results) -> Claim {
    claim(
        "X1",
        "mc-50, acrobot",
        "The exact-mean CMAC does as well as the A-CMAC on `mc-50` and `acrobot`, so the paper's \
         AE-CMAC falls behind because of α = 1/|TF|.",
        "On both experiments, at the last evaluation: exact-mean mean success rate ≥ A-CMAC's − \
         0.05 and exact-mean mean capped steps ≤ 1.1 × A-CMAC's. The AE-CMAC is shown beside.",
        (|| {
            let mut pass = true;
            let mut parts = Vec::new();
            let mut shorts = Vec::new();
            for experiment in ["mc-50", "acrobot"] {
                let [exact, acmac] = learners(results, experiment, ["aecmac-exact", "acmac"])?;
                pass &= as_well(&exact, &acmac);
                shorts.push(format!(
                    "{experiment}: {}",
                    [&exact, &acmac].map(policy_short).join(", ")
                ));
                let mut part = format!("{experiment}: {}; {}", policy(&exact), policy(&acmac));
                // The AE-CMAC is context only: shown when present, not needed for the verdict.
                if let Ok(aecmac) = curves(results, experiment, "aecmac") {
                    let _ = write!(part, "; {}", policy(&aecmac));
                }
                parts.push(part);
            }
            Ok((pass, parts.join(" — "), shorts.join("; ")))
        })(),
    )
}

/// Whether a residual sequence falls geometrically: at least 10 values, all finite, the last at
/// most 1e-3 × the largest, and a per-iteration factor (last / middle)^(1/(steps between)) below 1
/// over the second half (a last value of exactly 0 counts as converged).
pub(crate) fn falls_geometrically(residuals: &[f64]) -> bool {
    if residuals.len() < 10 || residuals.iter().any(|r| !r.is_finite() || *r < 0.0) {
        return false;
    }
    let last = residuals[residuals.len() - 1];
    let mid_index = residuals.len() / 2;
    let mid = residuals[mid_index];
    let largest = residuals.iter().copied().fold(0.0, f64::max);
    if last == 0.0 {
        return true;
    }
    let steps = (residuals.len() - 1 - mid_index) as f64;
    let factor = (last / mid).powf(1.0 / steps);
    last <= 1e-3 * largest && factor < 1.0
}

/// The mean per-iteration factor of a falling residual over the second half of the iterations,
/// as text: the factor, and where the residual reaches exactly 0 (a fixed point reached in
/// floating point), the factor up to the last positive value and the iteration (1-based) from
/// which it is 0.
fn geometric_factor(residuals: &[f64]) -> String {
    let Some(last_positive) = residuals.iter().rposition(|r| *r > 0.0) else {
        return "n/a".to_owned();
    };
    let mid_index = residuals.len() / 2;
    // Over the second half, or over everything before the residual reached 0 if that was
    // earlier.
    let from = if last_positive > mid_index {
        mid_index
    } else {
        0
    };
    let factor = if last_positive > from {
        let f =
            (residuals[last_positive] / residuals[from]).powf(1.0 / (last_positive - from) as f64);
        format!("{} per iteration", num(f))
    } else {
        "n/a".to_owned()
    };
    if last_positive + 1 == residuals.len() {
        factor
    } else {
        format!("{factor}, exactly 0 from iteration {}", last_positive + 2)
    }
}

/// T1's criterion on one measurement.
pub(crate) fn theorem1_holds(t: &Theorem1) -> bool {
    let meet = t.max_difference_same_untouched.is_some_and(|d| d <= 1e-6);
    let apart = t.max_difference_other_untouched.is_some_and(|d| d >= 1.0);
    falls_geometrically(&t.residuals_from_zero)
        && falls_geometrically(&t.residuals_from_random)
        && meet
        && t.n_untouched_features >= 1
        && apart
}

/// T1: Theorem 1 on a fixed `mc-50` transition set, from `results/mc-50/theorem1.json`.
pub(crate) fn t1(results: &Results) -> Claim {
    claim(
        "T1",
        "mc-50 (theorem1.json)",
        "On a fixed transition set the A-CMAC's Q-functions converge to one fixed point from any \
         initial weights of the features that training inputs activate; untouched features keep \
         their initial value, so two starts must agree on them.",
        "Both residual sequences (from zero and from random weights) fall geometrically: at least \
         10 values, all finite, the last ≤ 1e-3 × the largest and a per-iteration factor < 1 over \
         the second half. With the untouched features equal, the two limits differ by ≤ 1e-6 \
         everywhere measured; there is at least one untouched feature, and with it different the \
         limits differ by ≥ 1 (one unit of reward).",
        (|| {
            let t = results
                .experiment("mc-50")
                .and_then(|e| e.theorem1.as_ref())
                .ok_or_else(|| "no results/mc-50/theorem1.json".to_owned())?;
            let last = |r: &[f64]| r.last().copied().unwrap_or(f64::NAN);
            let numbers = format!(
                "run {}: residual from zero {} → {} (factor {}), from random {} → {} \
                 (factor {}); max difference, untouched equal {}, untouched different {}; {} \
                 untouched features",
                t.run,
                num(t.residuals_from_zero.first().copied().unwrap_or(f64::NAN)),
                num(last(&t.residuals_from_zero)),
                geometric_factor(&t.residuals_from_zero),
                num(t.residuals_from_random.first().copied().unwrap_or(f64::NAN)),
                num(last(&t.residuals_from_random)),
                geometric_factor(&t.residuals_from_random),
                num(t.max_difference_same_untouched.unwrap_or(f64::NAN)),
                num(t.max_difference_other_untouched.unwrap_or(f64::NAN)),
                t.n_untouched_features
            );
            let short = format!(
                "final residuals {}/{}; differences {}/{}",
                num(last(&t.residuals_from_zero)),
                num(last(&t.residuals_from_random)),
                num(t.max_difference_same_untouched.unwrap_or(f64::NAN)),
                num(t.max_difference_other_untouched.unwrap_or(f64::NAN))
            );
            Ok((theorem1_holds(t), numbers, short))
        })(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::load::{Evaluation, Experiment};

    /// A run with the given residuals, evaluations (n, success, steps, capped) every 100
    /// iterations from 0, and rounds.
    fn run(k: u64, residuals: &[f64], evals: &[(f64, f64, f64)], rounds: &[(u64, u64)]) -> Run {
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
                .map(|(i, &(s, m, c))| Evaluation {
                    n: 100 * i as u64,
                    success_rate: Some(s),
                    mean_steps_success: Some(m),
                    mean_steps_capped: Some(c),
                    ..Evaluation::default()
                })
                .collect(),
            rounds: rounds.to_vec(),
            diverged_at: None,
        }
    }

    /// Runs that all end with one policy; three copies with slightly different steps, so that
    /// intervals are non-degenerate.
    fn policy_runs(residuals: &[f64], success: f64, steps: f64, capped: f64) -> Vec<Run> {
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

    fn results(entries: Vec<(&str, &str, Vec<Run>)>) -> Results {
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
    fn check(judge: fn(&Results) -> Claim, results: &Results, expected: &str) {
        let claim = judge(results);
        assert_eq!(
            claim.verdict.label(),
            expected,
            "{}: {}",
            claim.id,
            claim.numbers
        );
    }

    const DIVERGING: [f64; 3] = [1.0, 10.0, 1000.0];
    const CONVERGING: [f64; 3] = [10.0, 1.0, 0.1];

    #[test]
    fn c1_residuals() {
        let make = |cmac: &[f64], acmac: &[f64]| {
            results(vec![
                ("mc-50", "cmac", policy_runs(cmac, 0.5, 50.0, 100.0)),
                ("mc-50", "acmac", policy_runs(acmac, 0.9, 40.0, 50.0)),
                ("mc-50", "aecmac", policy_runs(&CONVERGING, 0.9, 40.0, 50.0)),
            ])
        };
        check(c1, &make(&DIVERGING, &CONVERGING), "pass");
        check(c1, &make(&CONVERGING, &CONVERGING), "fail");
        check(c1, &make(&DIVERGING, &DIVERGING), "fail");
        // One run's infinite residual makes the mean infinite: diverged.
        let mut r = make(&CONVERGING, &CONVERGING);
        r.experiments[0].learners[0].runs[0].residuals[2].1 = f64::INFINITY;
        check(c1, &r, "pass");
        check(
            c1,
            &results(vec![(
                "mc-50",
                "cmac",
                policy_runs(&DIVERGING, 0.5, 1.0, 1.0),
            )]),
            "not run",
        );
        check(c1, &Results::default(), "not run");
    }

    #[test]
    fn c2_policy() {
        let make = |success: f64, steps: f64, capped: f64| {
            results(vec![
                (
                    "mc-50",
                    "acmac",
                    policy_runs(&CONVERGING, success, steps, capped),
                ),
                ("mc-50", "aecmac", policy_runs(&CONVERGING, 0.9, 30.0, 60.0)),
            ])
        };
        check(c2, &make(0.95, 30.0, 40.0), "pass");
        check(c2, &make(0.95, 17.0, 40.0), "fail"); // optimal, not "not optimal"
        check(c2, &make(0.85, 30.0, 40.0), "fail"); // success rate not high
        check(c2, &make(0.95, 30.0, 70.0), "fail"); // AE-CMAC better
        check(
            c2,
            &results(vec![(
                "mc-50",
                "acmac",
                policy_runs(&CONVERGING, 1.0, 30.0, 30.0),
            )]),
            "not run",
        );
    }

    #[test]
    fn stable_policies() {
        let evals = |rates: &[f64]| -> Vec<(f64, f64, f64)> {
            rates.iter().map(|&s| (s, 20.0, 30.0)).collect()
        };
        for (rates, expected) in [
            (vec![0.1, 0.95, 0.93, 0.97, 0.96, 0.94], true),
            (vec![0.95, 0.99, 0.9, 0.95, 0.96], false),
            (vec![0.95, 0.95, 0.85, 0.95, 0.95], false),
            (vec![0.0, 0.0, 0.0, 0.0, 0.0], false),
            (vec![], false),
        ] {
            assert_eq!(
                stable_policy(&run(0, &[], &evals(&rates), &[])),
                expected,
                "{rates:?}"
            );
        }
    }

    #[test]
    fn c3_more_samples() {
        let stable = [(0.95, 20.0, 25.0); 5];
        let unstable = [
            (0.95, 20.0, 25.0),
            (0.2, 20.0, 250.0),
            (0.9, 20.0, 40.0),
            (0.5, 20.0, 150.0),
            (0.95, 20.0, 25.0),
        ];
        let make = |mc150: &[(f64, f64, f64)], acmac_capped: f64| {
            let runs = |evals: &[(f64, f64, f64)]| {
                (0..3)
                    .map(|k| run(k, &DIVERGING, evals, &[]))
                    .collect::<Vec<_>>()
            };
            results(vec![
                ("mc-50", "cmac", runs(&unstable)),
                ("mc-150", "cmac", runs(mc150)),
                (
                    "mc-150",
                    "acmac",
                    policy_runs(&CONVERGING, 0.95, 30.0, acmac_capped),
                ),
                (
                    "mc-150",
                    "aecmac",
                    policy_runs(&CONVERGING, 0.9, 30.0, 60.0),
                ),
            ])
        };
        check(c3, &make(&stable, 40.0), "pass");
        check(c3, &make(&unstable, 40.0), "fail"); // not more often stable
        check(c3, &make(&stable, 20.0), "fail"); // the A-CMAC is faster
        let mut r = make(&stable, 40.0);
        r.experiments.remove(0);
        check(c3, &r, "not run");
    }

    #[test]
    fn c4_acrobot() {
        let rates = |dip: f64| {
            vec![
                (0.3, 80.0, 500.0),
                (0.7, 80.0, 300.0),
                (0.95, 60.0, 100.0),
                (0.95, 60.0, 100.0),
                (dip, 60.0, 100.0),
                (0.95, 60.0, 100.0),
                (0.97, 55.0, 80.0),
            ]
        };
        let make = |cmac_residual: &[f64], dip: f64, acmac_transitions: u64| {
            let runs = |residual: &[f64], evals: &[(f64, f64, f64)], t: u64| {
                (0..3)
                    .map(|k| run(k, residual, evals, &[(100, 25_000), (600, t + k)]))
                    .collect::<Vec<_>>()
            };
            results(vec![
                ("acrobot", "cmac", runs(cmac_residual, &rates(0.5), 120_000)),
                (
                    "acrobot",
                    "acmac",
                    runs(&CONVERGING, &rates(dip), acmac_transitions),
                ),
                ("acrobot", "aecmac", runs(&CONVERGING, &rates(0.9), 150_000)),
            ])
        };
        check(c4, &make(&DIVERGING, 0.95, 60_000), "pass");
        check(c4, &make(&CONVERGING, 0.95, 60_000), "fail"); // the CMAC converges
        check(c4, &make(&DIVERGING, 0.8, 60_000), "fail"); // not settled early
        check(c4, &make(&DIVERGING, 0.95, 130_000), "fail"); // not the fewest transitions
        check(c4, &Results::default(), "not run");
    }

    #[test]
    fn c5_large() {
        let make = |large_capped: f64, acmac_steps: f64| {
            results(vec![
                (
                    "acrobot",
                    "cmac",
                    policy_runs(&DIVERGING, 0.5, 200.0, 600.0),
                ),
                (
                    "acrobot-large",
                    "cmac",
                    policy_runs(&DIVERGING, 0.9, 100.0, large_capped),
                ),
                (
                    "acrobot-large",
                    "acmac",
                    policy_runs(&CONVERGING, 1.0, acmac_steps, acmac_steps),
                ),
            ])
        };
        check(c5, &make(250.0, 58.0), "pass");
        check(c5, &make(300.0, 44.0), "pass"); // both bounds are inclusive
        check(c5, &make(350.0, 58.0), "fail");
        check(c5, &make(250.0, 70.0), "fail");
        let mut r = make(250.0, 58.0);
        r.experiments.remove(0);
        check(c5, &r, "not run");
    }

    #[test]
    fn c6_reset() {
        let make = |reset: [f64; 3], success: f64| {
            let runs = |capped: [f64; 3], s: f64| {
                capped
                    .iter()
                    .enumerate()
                    .map(|(k, &c)| run(k as u64, &CONVERGING, &[(s, c, c)], &[]))
                    .collect::<Vec<_>>()
            };
            results(vec![
                ("acrobot-reset", "cmac-reset", runs(reset, success)),
                ("acrobot-reset", "acmac", runs([200.0, 210.0, 190.0], 0.95)),
            ])
        };
        check(c6, &make([100.0, 110.0, 105.0], 0.96), "pass");
        check(c6, &make([150.0, 250.0, 200.0], 0.96), "fail"); // intervals overlap
        check(c6, &make([100.0, 110.0, 105.0], 0.9), "fail"); // lower success rate
        check(
            c6,
            &results(vec![(
                "acrobot-reset",
                "acmac",
                policy_runs(&CONVERGING, 1.0, 1.0, 1.0),
            )]),
            "not run",
        );
    }

    #[test]
    fn x1_exact_mean() {
        let make = |acrobot_exact_capped: f64| {
            results(vec![
                ("mc-50", "acmac", policy_runs(&CONVERGING, 0.9, 50.0, 80.0)),
                (
                    "mc-50",
                    "aecmac-exact",
                    policy_runs(&CONVERGING, 0.86, 50.0, 88.0),
                ),
                (
                    "acrobot",
                    "acmac",
                    policy_runs(&CONVERGING, 0.95, 100.0, 150.0),
                ),
                (
                    "acrobot",
                    "aecmac-exact",
                    policy_runs(&CONVERGING, 0.95, 100.0, acrobot_exact_capped),
                ),
            ])
        };
        check(x1, &make(140.0), "pass");
        check(x1, &make(170.0), "fail");
        let mut r = make(140.0);
        r.experiments.remove(1);
        check(x1, &r, "not run");
    }

    #[test]
    fn t1_theorem() {
        let geometric: Vec<f64> = (0..50).map(|i| 100.0 * 0.8f64.powi(i)).collect();
        let flat: Vec<f64> = (0..50).map(|i| 1.0 + 0.001 * f64::from(i % 2)).collect();
        let make = |zero: &[f64], same: f64, other: f64, untouched: u64| {
            let mut r = results(vec![]);
            r.experiments.push(Experiment {
                id: "mc-50".to_owned(),
                learners: Vec::new(),
                theorem1: Some(Theorem1 {
                    experiment: "mc-50".to_owned(),
                    run: 0,
                    residuals_from_zero: zero.to_vec(),
                    residuals_from_random: geometric.clone(),
                    max_difference_same_untouched: Some(same),
                    max_difference_other_untouched: Some(other),
                    n_untouched_features: untouched,
                }),
            });
            r
        };
        check(t1, &make(&geometric, 1e-9, 7.5, 37), "pass");
        check(t1, &make(&flat, 1e-9, 7.5, 37), "fail"); // no geometric fall
        check(t1, &make(&geometric, 0.5, 7.5, 37), "fail"); // the starts do not meet
        check(t1, &make(&geometric, 1e-9, 0.1, 37), "fail"); // untouched features do not matter
        check(t1, &make(&geometric, 1e-9, 7.5, 0), "fail"); // nothing untouched to test
        check(t1, &Results::default(), "not run");
    }

    #[test]
    fn geometric_fall() {
        let mut exact = vec![4.0, 2.0, 1.0, 0.5, 0.25, 0.1, 0.01, 0.0, 0.0, 0.0];
        assert!(falls_geometrically(&exact));
        exact[9] = f64::INFINITY;
        assert!(!falls_geometrically(&exact));
        assert!(
            !falls_geometrically(&[1.0, 0.1, 0.01]),
            "too short to judge"
        );
        let rising: Vec<f64> = (0..20)
            .map(|i| {
                if i < 10 {
                    10f64.powi(-i)
                } else {
                    1e-9 * f64::from(i)
                }
            })
            .collect();
        assert!(!falls_geometrically(&rising));
    }

    #[test]
    fn geometric_factor_text() {
        // Halving every iteration: the factor over the second half is 0.5.
        let halving: Vec<f64> = (0..10).map(|i| 0.5f64.powi(i)).collect();
        assert_eq!(geometric_factor(&halving), "0.5000 per iteration");
        // Reaching exactly 0 at index 7 (iteration 8): the factor over the second half up to the
        // last positive value (indices 5 to 6).
        let exact = [4.0, 2.0, 1.0, 0.5, 0.25, 0.125, 0.0625, 0.0, 0.0, 0.0];
        assert_eq!(
            geometric_factor(&exact),
            "0.5000 per iteration, exactly 0 from iteration 8"
        );
        // 0 from the second iteration: no factor can be measured.
        assert_eq!(
            geometric_factor(&[3.0, 0.0, 0.0]),
            "n/a, exactly 0 from iteration 2"
        );
        assert_eq!(geometric_factor(&[0.0, 0.0]), "n/a");
    }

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
