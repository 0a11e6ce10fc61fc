//! The claims on the acrobot (C4–C6): the learners on `acrobot`, the finer layout
//! (`acrobot-large`) and weight reset (`acrobot-reset`).

use super::*;

/// Mean over runs of the cumulative transitions after the last round.
pub fn final_transitions(runs: &LearnerRuns) -> f64 {
    let values: Vec<f64> = runs
        .runs
        .iter()
        .filter_map(|r| r.rounds.last().map(|&(_, t)| t as f64))
        .collect();
    Stat::of(&values).mean
}

/// C4: on `acrobot` the CMAC diverges, the averagers converge, the A-CMAC settles early on a
/// goal-reaching policy and collects the fewest transitions.
pub fn c4(results: &Results) -> Claim {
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
            let (lowest, [tc, ta, te]) = (num(lowest), [tc, ta, te].map(count));
            let numbers = format!(
                "{}; {}; {}; A-CMAC lowest mean success rate from N = {from}: {lowest}; final \
                 transitions CMAC {tc}, A-CMAC {ta}, AE-CMAC {te} (paper 123,304, 63,230, 157,861)",
                residual(&cmac),
                residual(&acmac),
                residual(&aecmac),
            );
            let short = format!(
                "{}; A-CMAC min success {lowest}; transitions {tc}/{ta}/{te}",
                [&cmac, &acmac, &aecmac].map(residual_short).join(", "),
            );
            Ok((Verdict::of(residuals && early && fewest), numbers, short))
        })(),
    )
}

/// C5: on `acrobot-large` the CMAC does much better than on `acrobot`, and the A-CMAC reaches
/// about 55 steps.
pub fn c5(results: &Results) -> Claim {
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
            let [large, small, steps] = [large, small, steps].map(num);
            let numbers = format!(
                "CMAC capped steps: acrobot-large {large}, acrobot {small}; acrobot-large {}; \
                 acrobot {}; A-CMAC steps {steps} (paper ≈55)",
                policy(&large_cmac),
                policy(&small_cmac),
            );
            let short = format!("CMAC capped {large} vs {small}; A-CMAC steps {steps}");
            Ok((Verdict::of(pass), numbers, short))
        })(),
    )
}

/// C6: on `acrobot-reset` the CMAC with weight reset clearly beats the A-CMAC.
pub fn c6(results: &Results) -> Claim {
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
            let [r_low, r_high, a_low, a_high] =
                [r.ci_low, r.ci_high, a.ci_low, a.ci_high].map(num);
            let numbers = format!(
                "{}; {}; capped steps 95% intervals [{r_low}, {r_high}] vs [{a_low}, {a_high}]",
                policy(&reset),
                policy(&acmac),
            );
            let short = format!("capped [{r_low}, {r_high}] vs [{a_low}, {a_high}]");

            Ok((Verdict::of(pass), numbers, short))
        })(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::claims::support::*;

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
}
