//! The claims on the averagers' theory: the exact-mean CMAC against the A-CMAC (X1), and
//! Theorem 1's unique fixed point (T1).

use super::*;

/// X1: the exact-mean CMAC does as well as the A-CMAC on `mc-50` and `acrobot`.
pub fn x1(results: &Results) -> Claim {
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
            Ok((Verdict::of(pass), parts.join(" — "), shorts.join("; ")))
        })(),
    )
}

/// Whether a residual sequence falls geometrically: at least 10 values, all finite, the last at
/// most 1e-3 × the largest, and a per-iteration factor (last / middle)^(1/(steps between)) below 1
/// over the second half (a last value of exactly 0 counts as converged).
pub fn falls_geometrically(residuals: &[f64]) -> bool {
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
pub fn theorem1_holds(t: &Theorem1) -> bool {
    let meet = t.max_difference_same_untouched.is_some_and(|d| d <= 1e-6);
    let apart = t.max_difference_other_untouched.is_some_and(|d| d >= 1.0);
    falls_geometrically(&t.residuals_from_zero)
        && falls_geometrically(&t.residuals_from_random)
        && meet
        && t.n_untouched_features >= 1
        && apart
}

/// T1: Theorem 1 on a fixed `mc-50` transition set, from `results/mc-50/theorem1.json`.
pub fn t1(results: &Results) -> Claim {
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
            let (zero, random) = (&t.residuals_from_zero, &t.residuals_from_random);
            let [
                zero_first,
                zero_last,
                random_first,
                random_last,
                same,
                other,
            ] = [
                zero.first().copied(),
                zero.last().copied(),
                random.first().copied(),
                random.last().copied(),
                t.max_difference_same_untouched,
                t.max_difference_other_untouched,
            ]
            .map(|x| num(x.unwrap_or(f64::NAN)));
            let numbers = format!(
                "run {}: residual from zero {zero_first} → {zero_last} (factor {}), from random \
                 {random_first} → {random_last} (factor {}); max difference, untouched equal \
                 {same}, untouched different {other}; {} untouched features",
                t.run,
                geometric_factor(zero),
                geometric_factor(random),
                t.n_untouched_features
            );
            let short =
                format!("final residuals {zero_last}/{random_last}; differences {same}/{other}");
            Ok((Verdict::of(theorem1_holds(t)), numbers, short))
        })(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::claims::support::*;
    use crate::report::load::Experiment;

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
}
