//! The claims on the mountain car (C1–C3): the residuals and policies of `mc-50`, and what 150
//! episodes per round change (`mc-150`).

use super::*;

/// C1: on `mc-50` the CMAC's averaged residual diverges, the A-CMAC's and AE-CMAC's converge.
pub fn c1(results: &Results) -> Claim {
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
                Verdict::of(pass),
                [residual(&cmac), residual(&acmac), residual(&aecmac)].join("; "),
                [&cmac, &acmac, &aecmac].map(residual_short).join(", "),
            ))
        })(),
    )
}

/// C2: on `mc-50` the A-CMAC's policy is good but not optimal, and beats the AE-CMAC's.
pub fn c2(results: &Results) -> Claim {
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
                Verdict::of(good && better(&acmac, &aecmac)),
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
pub fn stable_policy(run: &Run) -> bool {
    let rates: Vec<f64> = run
        .evaluations
        .iter()
        .rev()
        .take(5)
        .map(|e| e.success_rate)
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
pub fn c3(results: &Results) -> Claim {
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
            Ok((Verdict::of(more_often && beats), numbers, short))
        })(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::claims::support::*;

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
}
