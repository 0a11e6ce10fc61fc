//! Ernst et al.'s car on the hill (model.md §6.4): their Table 3 beside ours, the check of the data
//! protocol, the claims E1–E4 with the criteria fixed before any result was seen, and the figure of
//! the score against the size of the set.

use std::fmt::Write as _;

use super::claims::{Claim, Verdict, claim, count, need, num};
use super::curves::{LearnerCurves, Metric, diverges, mean_residuals};
use super::figures;
use super::load::{LearnerRuns, Results};
use super::markdown::{cell, verdict_cell, with_interval};
use super::stats::{Stat, positive_mean_interval};
use crate::experiments::{ERNST_CAR, ERNST_CAR_GROUP, display_name, learner_rank};

/// The episodes of each experiment of [`ERNST_CAR`], in its order (`fqi`'s sizes).
const EPISODES: [u32; 3] = fqi::ERNST_CAR_EPISODES;

/// Ernst et al.'s Table 3: the method, our learner of it (if we run it) and the score of μ̂₅₀ for
/// 100, 300 and 1,000 episodes.
const TABLE_3: [(&str, Option<&str>, [f64; 3]); 4] = [
    ("Extra-Trees", Some("extra-trees"), [0.12, 0.25, 0.29]),
    ("Tree Bagging", Some("tree-bagging"), [-0.09, 0.24, 0.30]),
    (
        "Totally Randomized Trees",
        Some("totally-randomized-trees"),
        [0.11, 0.14, 0.18],
    ),
    ("kNN (best k)", None, [0.02, 0.18, 0.23]),
];

/// Ernst et al.'s transitions of 1,000 episodes, and those with r = +1 among them.
const ERNST_TRANSITIONS: f64 = 58_090.0;
const ERNST_GOAL_TRANSITIONS: f64 = 18.0;

/// The optimal score by search (model.md §1.7), and Ernst et al.'s.
const J_STAR: f64 = 0.3567;
const J_STAR_ERNST: f64 = 0.360;

/// The smallest tolerance of E1 and E2.
const MIN_TOLERANCE: f64 = 0.03;

/// The file of the figure of the score against the episodes, under `OUT/ernst-car/`.
pub(crate) const FIGURE: &str = "score-by-episodes.svg";

/// Whether any `ernst-car` experiment has results.
pub(crate) fn present(results: &Results) -> bool {
    ERNST_CAR.iter().any(|id| {
        results
            .experiment(id)
            .is_some_and(|e| !e.learners.is_empty())
    })
}

/// The final score of each run of `runs` that has one: J at its last evaluation (a diverged run
/// has none).
fn final_scores(runs: &LearnerRuns) -> Vec<f64> {
    runs.runs
        .iter()
        .filter_map(|r| r.evaluations.last()?.mean_discounted_return)
        .collect()
}

/// The runs of `learner` in the experiment of each size, or what is missing.
fn by_size<'a>(results: &'a Results, learner: &str) -> Result<[&'a LearnerRuns; 3], String> {
    let [small, medium, large] = ERNST_CAR.map(|id| need(results, id, learner));
    Ok([small?, medium?, large?])
}

/// E1–E4, in order.
pub(crate) fn judge(results: &Results) -> Vec<Claim> {
    vec![
        reproduces(results, "E1", "extra-trees", 0),
        reproduces(results, "E2", "totally-randomized-trees", 2),
        e3(results),
        e4(results),
    ]
}

/// The experiments every claim of Ernst et al.'s benchmark reads.
const READS: &str = "ernst-car-100, ernst-car-300, ernst-car-1000";

/// E1 (Extra-Trees) and E2 (totally randomized trees): Ernst et al.'s score within max(0.03,
/// 2 sd) of our mean final score at every size.
fn reproduces(results: &Results, id: &'static str, learner: &str, row: usize) -> Claim {
    let (statement, criterion) = if row == 0 {
        (
            "Extra-Trees fitted Q iteration reproduces Ernst et al.'s scores of μ̂₅₀ (Table 3) at \
             1,000, 300 and 100 episodes.",
            "At every size: |Ernst et al.'s Extra-Trees score − our mean final J| ≤ max(0.03, 2 \
             sd), sd the sample standard deviation of the final J over our sets.",
        )
    } else {
        (
            "Totally randomized trees (structure frozen) reproduce Ernst et al.'s scores of μ̂₅₀ \
             (Table 3) at 1,000, 300 and 100 episodes.",
            "At every size: |Ernst et al.'s totally randomized trees' score − our mean final J| ≤ \
             max(0.03, 2 sd), sd over our sets.",
        )
    };
    let judgement = by_size(results, learner).and_then(|runs| {
        let (mut pass, mut numbers, mut short) = (true, Vec::new(), Vec::new());
        for (i, runs) in runs.iter().enumerate() {
            let scores = final_scores(runs);
            if scores.is_empty() {
                return Err(format!(
                    "no `{learner}` run of `{}` has a score",
                    ERNST_CAR[i]
                ));
            }
            let s = Stat::of(&scores);
            let theirs = TABLE_3[row].2[i];
            // One set has no sd: the tolerance is then the smallest.
            let tolerance = MIN_TOLERANCE.max(2.0 * s.std);
            let difference = (theirs - s.mean).abs();
            let within = difference <= tolerance;
            pass &= within;
            let (ours, theirs) = (num(s.mean), num(theirs));
            numbers.push(format!(
                "{} episodes: ours {ours} (sd {}, {} runs), Ernst et al. {theirs}, |difference| {} \
                 {} {}",
                count(EPISODES[i] as f64),
                num(s.std),
                s.runs,
                num(difference),
                if within { "≤" } else { ">" },
                num(tolerance)
            ));
            short.push(format!("{}: {ours} vs {theirs}", EPISODES[i]));
        }
        Ok((Verdict::of(pass), numbers.join("; "), short.join(", ")))
    });
    claim(id, READS, statement, criterion, judgement)
}

/// The final mean residual and the runs that diverge, short: "BR 1.2e-9, 0 of 10 runs diverge".
fn residual_numbers(c: &LearnerCurves) -> String {
    format!(
        "final mean residual {}, {} of {} runs diverge",
        num(c.last(Metric::Residual).mean),
        c.diverging_runs,
        c.runs
    )
}

/// E3: on each fixed set, frozen totally randomized trees converge; Extra-Trees shown beside.
fn e3(results: &Results) -> Claim {
    let judgement = by_size(results, "totally-randomized-trees").map(|runs| {
        let extra = by_size(results, "extra-trees").ok();
        let (mut pass, mut numbers, mut short) = (true, Vec::new(), Vec::new());
        for (i, runs) in runs.iter().enumerate() {
            let c = LearnerCurves::of(runs);
            let converges = !diverges(&mean_residuals(&c));
            pass &= converges;
            let beside = extra.map_or_else(
                || "Extra-Trees not run".to_owned(),
                |e| {
                    let c = LearnerCurves::of(e[i]);
                    let word = if diverges(&mean_residuals(&c)) {
                        "diverges"
                    } else {
                        "converges"
                    };
                    format!("Extra-Trees (not judged): {word}, {}", residual_numbers(&c))
                },
            );
            numbers.push(format!(
                "{} episodes: totally randomized trees {}, {}; {beside}",
                count(EPISODES[i] as f64),
                if converges { "converge" } else { "diverge" },
                residual_numbers(&c)
            ));
            let last = c.last(Metric::Residual).mean;
            short.push(format!("{}: BR {}", EPISODES[i], num(last)));
        }
        (Verdict::of(pass), numbers.join("; "), short.join(", "))
    });
    claim(
        "E3",
        READS,
        "On a fixed set, the residual of totally randomized trees with frozen structure converges \
         (they are an averager, as the paper's thesis has it for the A-CMAC).",
        "At every size, model.md §5's divergence test on the residual of totally randomized trees \
         averaged over runs: it does not diverge. The Extra-Trees' residual is reported beside, \
         not judged.",
        judgement,
    )
}

/// Every learner of the `ernst-car` experiments, in report order.
fn learners(results: &Results) -> Vec<String> {
    let mut names: Vec<String> = ERNST_CAR
        .iter()
        .filter_map(|id| results.experiment(id))
        .flat_map(|e| e.learners.iter().map(|l| l.learner.clone()))
        .collect();
    names.sort_by_key(|n| learner_rank(n));
    names.dedup();
    names
}

/// The mean final score of `learner` at size `i` with its interval, if it ran there.
fn score_at(results: &Results, learner: &str, i: usize) -> Option<(Stat, usize)> {
    let runs = results.runs(ERNST_CAR[i], learner)?;
    let scores = final_scores(runs);
    Some((Stat::of(&scores), runs.runs.len() - scores.len()))
}

/// E4: the CMACs against the trees, reported.
fn e4(results: &Results) -> Claim {
    let names = learners(results);
    let judgement = if names.is_empty() {
        Err("no results for `ernst-car`".to_owned())
    } else {
        let mut numbers = Vec::new();
        let mut short = Vec::new();
        for (i, episodes) in EPISODES.iter().enumerate() {
            let mut ranked: Vec<(&str, Stat)> = names
                .iter()
                .filter_map(|n| Some((n.as_str(), score_at(results, n, i)?.0)))
                .filter(|(_, s)| s.runs > 0)
                .collect();
            ranked.sort_by(|a, b| b.1.mean.total_cmp(&a.1.mean));
            let Some((best, s)) = ranked.first() else {
                continue;
            };
            let apart = ranked.get(1).map_or(String::new(), |(second, t)| {
                let relation = if s.runs < 2 || t.runs < 2 {
                    "one run, no interval; the next"
                } else if s.ci_low > t.ci_high {
                    "its 95 % interval above that of the next"
                } else {
                    "its 95 % interval overlapping that of the next"
                };
                format!(
                    ", {relation}, {} {}",
                    display_name(second),
                    with_interval(t)
                )
            });
            numbers.push(format!(
                "{} episodes: highest mean {} {}{apart}",
                count(*episodes as f64),
                display_name(best),
                with_interval(s)
            ));
            short.push(format!("{episodes}: {}", display_name(best)));
        }
        Ok((Verdict::Reported, numbers.join("; "), short.join(", ")))
    };
    claim(
        "E4",
        READS,
        "The CMAC learners against the tree ensembles on Ernst et al.'s benchmark: which scores \
         higher at which size (new; reported, not judged).",
        "Reported: every learner's mean final J with its 95 % interval at every size (the table \
         above), and the learner with the highest mean at each size.",
        judgement,
    )
}

/// The figure of every learner's mean final score against the episodes of the set.
///
/// # Errors
/// A drawing error, as text.
pub(crate) fn render(results: &Results) -> Result<String, String> {
    let curves: Vec<LearnerCurves> = learners(results)
        .iter()
        .map(|name| {
            let mut points = Vec::new();
            let mut runs = 0;
            for (i, episodes) in EPISODES.iter().enumerate() {
                if let Some((s, diverged)) = score_at(results, name, i) {
                    runs = runs.max(s.runs + diverged);
                    if s.runs > 0 {
                        points.push((u64::from(*episodes), s));
                    }
                }
            }
            LearnerCurves::with_curve(name, runs, Metric::Score, points)
        })
        .collect();
    figures::render(&figures::score_by_episodes_spec(), ERNST_CAR_GROUP, &curves)
}

/// The report's section.
pub(crate) fn section(results: &Results, claims: &[Claim]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Ernst et al.'s car on the hill\n\n\
         Ernst, Geurts & Wehenkel (2005), \"Tree-Based Batch Mode Reinforcement Learning\", the \
         paper's reference [3], fit Q with tree ensembles on the car on the hill with its own box, \
         rewards and γ = 0.95 (model.md §1.7, §6.4). Each `ernst-car-<n>` experiment fits every \
         learner on the same sets of n random episodes, 50 iterations, and scores μ̂₅₀ by J, the \
         mean discounted return over the 17 × 17 grid of states (model.md §5.12). The optimal \
         score, by search, is J* = {} (Ernst et al.: {}).\n",
        num(J_STAR),
        num(J_STAR_ERNST)
    );
    write_table_3(&mut md, results);
    write_data(&mut md, results);
    let _ = writeln!(
        md,
        "### Claims E1–E4\n\nCriteria fixed before any result was seen (model.md §6.4). J is the \
         last evaluation's (N = 50 at full scale); a run whose Q-function diverged has no policy \
         and no score, and is left out of the means (the table above says how many).\n\n\
         | claim | verdict | deciding numbers |\n|---|---|---|"
    );
    for c in claims {
        let (verdict, numbers) = (verdict_cell(&c.verdict), cell(&c.numbers));
        let _ = writeln!(md, "| {} | {verdict} | {numbers} |", c.id);
    }
    md.push('\n');
    for c in claims {
        let _ = writeln!(
            md,
            "- **{}**: {} *Criterion:* {}",
            c.id, c.statement, c.criterion
        );
    }
    let _ = writeln!(
        md,
        "\n### The score against the size of the set\n\n![score J against the episodes]({ERNST_CAR_GROUP}/{FIGURE})\n\n\
         Line: the mean over runs of the final J; band: 95 % interval of the mean (Student t). \
         The score against the iteration, and the residuals of E3, are the figures of each \
         `ernst-car-<n>` experiment under \"Figures\".\n"
    );
    md
}

/// Their Table 3 beside ours: every learner's mean final score at each size.
fn write_table_3(md: &mut String, results: &Results) {
    let _ = writeln!(
        md,
        "### Ernst et al.'s Table 3 beside ours\n\n\
         The score J of μ̂₅₀: our mean over sets with its 95 % interval, and Ernst et al.'s.\n\n\
         | learner | 100 episodes: ours | Ernst et al. | 300: ours | Ernst et al. | 1,000: ours | Ernst et al. |\n\
         |---|---|---|---|---|---|---|"
    );
    let theirs = |learner: &str, i: usize| {
        TABLE_3
            .iter()
            .find(|t| t.1 == Some(learner))
            .map_or("—".to_owned(), |t| num(t.2[i]))
    };
    for name in learners(results) {
        let mut row = format!("| {} ", display_name(&name));
        for i in 0..3 {
            let ours = match score_at(results, &name, i) {
                None => "not run".to_owned(),
                Some((s, 0)) => with_interval(&s),
                Some((s, diverged)) => format!("{} ({diverged} diverged)", with_interval(&s)),
            };
            let _ = write!(row, "| {ours} | {} ", theirs(&name, i));
        }
        let _ = writeln!(md, "{row}|");
    }
    let ran = learners(results);
    for (method, ours, scores) in TABLE_3 {
        if ours.is_some_and(|l| ran.iter().any(|n| n == l)) {
            continue;
        }
        let [small, medium, large] = scores.map(num);
        let _ = writeln!(
            md,
            "| {method} | not run | {small} | not run | {medium} | not run | {large} |"
        );
    }
    let _ = writeln!(
        md,
        "| optimal policy (J*, by search) | {0} | {1} | {0} | {1} | {0} | {1} |\n",
        num(J_STAR),
        num(J_STAR_ERNST)
    );
}

/// The data: transitions per set against Ernst et al.'s 58,090 (18 with r = +1).
fn write_data(md: &mut String, results: &Results) {
    let _ = writeln!(
        md,
        "### The data\n\n\
         All learners of a run fit the same set. Per size, over the sets: the transitions, those \
         that end in the goal (r = +1) and in a failure (r = −1), and the episodes cut at the \
         exploration step limit. Ernst et al. report 58,090 transitions for 1,000 episodes, 18 \
         of them with r = +1.\n\n\
         | episodes | sets | transitions, mean (95 % interval) | Ernst et al. | goal transitions, mean (min – max) | Ernst et al. | failure transitions, mean | episodes cut |\n\
         |---|---|---|---|---|---|---|---|"
    );
    for (i, id) in ERNST_CAR.iter().enumerate() {
        // Every learner of a run has the same set: the first learner's runs give them.
        let Some(runs) = results.experiment(id).and_then(|e| e.learners.first()) else {
            let _ = writeln!(
                md,
                "| {} | not run | | | | | | |",
                count(EPISODES[i] as f64)
            );
            continue;
        };
        let last: Vec<_> = runs.runs.iter().filter_map(|r| r.last_round).collect();
        let transitions: Vec<f64> = last.iter().map(|r| r.transitions as f64).collect();
        let goals: Vec<f64> = last
            .iter()
            .filter_map(|r| r.goal_transitions.map(|g| g as f64))
            .collect();
        let failures: Vec<f64> = last
            .iter()
            .filter_map(|r| r.failure_transitions.map(|g| g as f64))
            .collect();
        let cut: u64 = last.iter().filter_map(|r| r.truncated_episodes).sum();
        let s = Stat::of(&transitions);
        let (lo, hi) = positive_mean_interval(&transitions);
        let g = Stat::of(&goals);
        let (g_lo, g_hi) = (
            goals.iter().copied().fold(f64::INFINITY, f64::min),
            goals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        // Ernst et al. give their counts for 1,000 episodes only.
        let theirs = |x: f64| {
            if EPISODES[i] == 1000 {
                count(x)
            } else {
                "—".to_owned()
            }
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} ({} – {}) | {} | {} ({} – {}) | {} | {} | {cut} |",
            count(EPISODES[i] as f64),
            last.len(),
            count(s.mean),
            count(lo),
            count(hi),
            theirs(ERNST_TRANSITIONS),
            num(g.mean),
            count(g_lo),
            count(g_hi),
            theirs(ERNST_GOAL_TRANSITIONS),
            num(Stat::of(&failures).mean),
        );
    }
    md.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::load::{Experiment, Run, evaluation};

    /// A run whose residuals are `residuals` and whose last evaluation (N = 50) scores `score`.
    fn run(k: u64, residuals: &[f64], score: Option<f64>) -> Run {
        let mut last = evaluation(50, 0.5, 40.0, 100.0);
        last.mean_discounted_return = score;
        Run {
            run: k,
            config: serde_json::Map::new(),
            residuals: residuals
                .iter()
                .enumerate()
                .map(|(i, r)| (i as u64 + 1, *r))
                .collect(),
            evaluations: vec![last],
            rounds: vec![(1000, 60_000)],
            last_round: None,
            diverged_at: None,
        }
    }

    const CONVERGING: [f64; 4] = [1.0, 0.1, 0.01, 0.001];
    const DIVERGING: [f64; 4] = [1.0, 10.0, 200.0, 5000.0];

    /// Ten runs per size of each `(learner, residuals, scores per size)`, the scores spread by
    /// ±`spread` around the given means.
    fn results(learners: &[(&str, &[f64], [f64; 3])], spread: f64) -> Results {
        let experiments = ERNST_CAR
            .iter()
            .enumerate()
            .map(|(i, id)| Experiment {
                id: (*id).to_owned(),
                learners: learners
                    .iter()
                    .map(|(name, residuals, scores)| LearnerRuns {
                        learner: (*name).to_owned(),
                        runs: (0..10)
                            .map(|k| {
                                let d = if k % 2 == 0 { spread } else { -spread };
                                run(k, residuals, Some(scores[i] + d))
                            })
                            .collect(),
                    })
                    .collect(),
                theorem1: None,
            })
            .collect();
        Results { experiments }
    }

    fn verdict_of(claims: &[Claim], id: &str) -> &'static str {
        claims.iter().find(|c| c.id == id).unwrap().verdict.label()
    }

    #[test]
    fn the_experiment_ids_name_fqi_s_sizes() {
        for (id, episodes) in ERNST_CAR.iter().zip(EPISODES) {
            assert_eq!(*id, format!("ernst-car-{episodes}"));
        }
    }

    #[test]
    fn e1_and_e2_hold_ernst_et_al_s_scores_to_two_sd_or_0_03() {
        // Ernst et al.'s scores: Extra-Trees 0.12, 0.25, 0.29; totally randomized 0.11, 0.14, 0.18.
        let ours = |et: [f64; 3], trt: [f64; 3], spread: f64| {
            judge(&results(
                &[
                    ("extra-trees", &CONVERGING, et),
                    ("totally-randomized-trees", &CONVERGING, trt),
                ],
                spread,
            ))
        };
        let claims = ours([0.14, 0.23, 0.31], [0.11, 0.14, 0.18], 0.001);
        assert_eq!(verdict_of(&claims, "E1"), "pass"); // 0.02 off, within 0.03
        assert_eq!(verdict_of(&claims, "E2"), "pass");
        let claims = ours([0.16, 0.25, 0.29], [0.11, 0.14, 0.10], 0.001);
        assert_eq!(verdict_of(&claims, "E1"), "fail"); // 0.04 off at 100 episodes
        assert_eq!(verdict_of(&claims, "E2"), "fail"); // 0.08 off at 1,000
        // A wide spread widens the tolerance to 2 sd: sd ≈ 0.0527 for ±0.05.
        let claims = ours([0.20, 0.25, 0.29], [0.11, 0.14, 0.18], 0.05);
        assert_eq!(verdict_of(&claims, "E1"), "pass");
        assert!(
            claims[0].numbers.contains("100 episodes: ours 0.2000"),
            "{}",
            claims[0].numbers
        );
        // A size without results is not run; so is a learner without scores.
        let mut r = results(&[("extra-trees", &CONVERGING, [0.12, 0.25, 0.29])], 0.0);
        r.experiments.remove(1);
        assert_eq!(verdict_of(&judge(&r), "E1"), "not run");
        assert_eq!(verdict_of(&judge(&r), "E2"), "not run");
    }

    #[test]
    fn e3_judges_the_frozen_averager_and_shows_extra_trees_beside() {
        let scores = [0.1, 0.2, 0.3];
        let claims = judge(&results(
            &[
                ("extra-trees", &DIVERGING, scores),
                ("totally-randomized-trees", &CONVERGING, scores),
            ],
            0.0,
        ));
        assert_eq!(verdict_of(&claims, "E3"), "pass");
        let e3 = &claims[2].numbers;
        assert!(e3.contains("Extra-Trees (not judged): diverges"), "{e3}");
        let claims = judge(&results(
            &[("totally-randomized-trees", &DIVERGING, scores)],
            0.0,
        ));
        assert_eq!(verdict_of(&claims, "E3"), "fail");
    }

    #[test]
    fn e4_names_the_highest_score_at_each_size_and_judges_nothing() {
        let claims = judge(&results(
            &[
                ("acmac", &CONVERGING, [0.2, 0.1, 0.1]),
                ("extra-trees", &CONVERGING, [0.1, 0.25, 0.3]),
            ],
            0.01,
        ));
        assert_eq!(verdict_of(&claims, "E4"), "reported");
        let e4 = &claims[3].numbers;
        assert!(
            e4.starts_with("100 episodes: highest mean A-CMAC 0.2000"),
            "{e4}"
        );
        assert!(
            e4.contains("300 episodes: highest mean Extra-Trees"),
            "{e4}"
        );
        assert!(
            e4.contains("its 95 % interval above that of the next"),
            "{e4}"
        );
        assert_eq!(verdict_of(&judge(&Results::default()), "E4"), "not run");
    }

    #[test]
    fn a_diverged_run_has_no_score_and_is_counted() {
        let mut r = results(&[("cmac", &CONVERGING, [0.1, 0.2, 0.3])], 0.0);
        r.experiments[0].learners[0].runs[3].evaluations[0].mean_discounted_return = None;
        let (s, diverged) = score_at(&r, "cmac", 0).unwrap();
        assert_eq!((s.runs, diverged), (9, 1));
        let section = section(&r, &judge(&r));
        assert!(section.contains("(1 diverged)"), "{section}");
        assert!(
            section.contains("| Extra-Trees | not run | 0.1200 |"),
            "{section}"
        );
    }
}
