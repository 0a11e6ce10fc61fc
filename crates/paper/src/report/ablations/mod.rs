//! The ablation report, `ABLATIONS.md`, and `OUT/<experiment>/ablations.svg`, from the readings'
//! trees: each is judged by the same loader and claims as the default tree (model.md §6.2). An
//! experiment a reading does not apply to is the default's; `aecmac-exact-means` is the default tree
//! with the exact-mean CMAC in the AE-CMAC's role, and X1 is "n/a" under it.

use std::fmt::Write as _;
use std::path::Path;

mod figure;

pub(crate) use figure::render;

use super::claims::{self, Claim, Verdict};
use super::curves::{LearnerCurves, Metric};
use super::figures::colour;
use super::load::{self, LearnerRuns, Results};
use super::stats::Stat;
use crate::PaperError;
use crate::experiments::{EXPERIMENTS, display_name, experiment_rank, learner_rank};
use crate::readings::{ABLATIONS_DIR, READINGS, Reading};

/// The file name of an experiment's ablation figure, inside `OUT/<experiment>/`.
pub(crate) const FIGURE: &str = "ablations.svg";

/// One reading's results and judged claims.
#[derive(Debug, Clone)]
pub(crate) struct Judged {
    /// The reading.
    pub(crate) reading: Reading,
    /// Its results (the default's for the experiments it does not apply to).
    pub(crate) results: Results,
    /// Its claims, in model.md §6's order.
    pub(crate) claims: Vec<Claim>,
}

/// What a claim's cell says for a reading.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Cell {
    /// The reading does not apply to the claim (or the claim is not about the experiment).
    Dash,
    /// The claim cannot be judged under the reading (X1 under `aecmac-exact-means`).
    NotApplicable,
    /// The judged claim.
    Judged(Verdict, String),
}

impl Cell {
    fn markdown(&self) -> String {
        match self {
            Cell::Dash => "—".to_owned(),
            Cell::NotApplicable => "n/a".to_owned(),
            Cell::Judged(Verdict::NotRun(_), _) => "not run".to_owned(),
            Cell::Judged(v, short) => format!("**{}** {}", v.label(), short.replace('|', "\\|")),
        }
    }
}

/// Whether `reading` applies to `claim` (reads an experiment the reading changes).
fn claim_applies(reading: Reading, claim: &Claim) -> bool {
    if reading == Reading::AecmacExactMeans {
        return ["C1", "C2", "C3", "C4", "X1"].contains(&claim.id);
    }
    claim.reads().any(|e| reading.applies_to(e))
}

/// The claims' ids, in table order.
fn claim_ids() -> Vec<&'static str> {
    claims::judge_all(&Results::default())
        .iter()
        .map(|c| c.id)
        .collect()
}

/// The cell of claim `id` in experiment `experiment`'s table for `judged`.
pub(crate) fn cell(judged: &Judged, id: &str, experiment: &str) -> Cell {
    let Some(c) = judged.claims.iter().find(|c| c.id == id) else {
        return Cell::Dash;
    };
    if !c.reads().any(|e| e == experiment) || !claim_applies(judged.reading, c) {
        return Cell::Dash;
    }
    if judged.reading == Reading::AecmacExactMeans && id == "X1" {
        return Cell::NotApplicable;
    }
    Cell::Judged(c.verdict.clone(), c.short.clone())
}

/// The default results with the AE-CMAC's runs replaced by the exact-mean CMAC's.
fn exact_means(default: &Results) -> Results {
    let mut out = default.clone();
    for e in &mut out.experiments {
        let exact: Option<LearnerRuns> = e.learner("aecmac-exact").cloned();
        e.learners.retain(|l| l.learner != "aecmac");
        if let Some(mut exact) = exact {
            "aecmac".clone_into(&mut exact.learner);
            e.learners.push(exact);
        }
        e.learners.sort_by_key(|l| learner_rank(&l.learner));
    }
    out
}

/// Loads and judges every reading: the default tree is `default`; reading r's is
/// `out/ablations/<r>/results` (empty when absent: every claim "not run").
///
/// # Errors
/// As `load::load_results`, for a malformed file in a reading's tree.
pub(crate) fn judge_readings(out: &Path, default: &Results) -> Result<Vec<Judged>, PaperError> {
    let mut judged = Vec::new();
    for reading in READINGS {
        let results = match reading {
            Reading::Default => default.clone(),
            Reading::AecmacExactMeans => exact_means(default),
            r => {
                let dir = out.join(ABLATIONS_DIR).join(r.name()).join("results");
                let read = dir.is_dir().then(|| load::load_results(&dir));
                let mut results = read.transpose()?.unwrap_or_default();
                results.experiments.retain(|e| r.applies_to(&e.id));
                results.experiments.extend(
                    default
                        .experiments
                        .iter()
                        .filter(|e| !r.applies_to(&e.id))
                        .cloned(),
                );
                results.experiments.sort_by_key(|e| experiment_rank(&e.id));
                results
            }
        };
        let claims = claims::judge_all(&results);
        judged.push(Judged {
            reading,
            results,
            claims,
        });
    }
    Ok(judged)
}

/// Whether any reading other than the default has results.
pub(crate) fn any_reading_run(judged: &[Judged]) -> bool {
    judged.iter().any(|j| {
        j.reading.tree().is_some()
            && j.results
                .experiments
                .iter()
                .any(|e| j.reading.applies_to(&e.id) && !e.learners.is_empty())
    })
}

/// The file name of the ablation report, beside `REPORT.md`.
pub(crate) const REPORT: &str = "ABLATIONS.md";

/// The ablation report, `ABLATIONS.md`: a report of its own beside `REPORT.md`, so that the
/// default tree's report can be written and published without the readings' trees.
pub(crate) fn report(judged: &[Judged], experiments: &[String]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Ablation report: Fitted Q Iteration with CMACs\n\n\
         Each reading sets one choice that the paper leaves open to its alternative, everything \
         else at the default of model.md (`cargo xtask reproduce --ablations`). `default` is \
         the tree of [REPORT.md](REPORT.md); reading r's runs are under \
         `ablations/<r>/results/`, and a run that a reading does not change is the default's, \
         copied and not recomputed. An experiment a reading does \
         not apply to is the default's for that reading. A cell is the claim's verdict for the \
         reading with its deciding numbers (BR: final residual averaged over runs; a/b: final \
         mean success rate / mean capped steps); \"—\" when the claim is not about the experiment \
         or the reading does not apply to it, \"not run\" when a result is missing, \"n/a\" for X1 \
         under `aecmac-exact-means` (it would compare the exact-mean CMAC with itself). The \
         figure beside each table compares the readings' final success rate and capped steps per \
         learner, with 95% intervals over runs.\n\n\
         | reading | what changes | experiments |\n|---|---|---|"
    );
    for r in READINGS {
        let _ = writeln!(
            md,
            "| `{}` | {} | {} |",
            r.name(),
            r.what(),
            r.experiments().join(", ")
        );
    }
    md.push('\n');
    let ids = claim_ids();
    for experiment in EXPERIMENTS {
        let _ = writeln!(
            md,
            "## {experiment}\n\n| reading | {} |\n|---|{}",
            ids.join(" | "),
            "---|".repeat(ids.len())
        );
        for j in judged {
            let cells: Vec<String> = ids
                .iter()
                .map(|id| {
                    if j.reading.applies_to(experiment) {
                        cell(j, id, experiment).markdown()
                    } else {
                        "—".to_owned()
                    }
                })
                .collect();
            let _ = writeln!(md, "| `{}` | {} |", j.reading.name(), cells.join(" | "));
        }
        if experiments.iter().any(|e| e == experiment) {
            let _ = writeln!(
                md,
                "\n![{experiment}: final success rate and capped steps per reading]({experiment}/{FIGURE})"
            );
        }
        md.push('\n');
    }
    write_robustness(&mut md, judged);
    md
}

/// The readings under which claim `id` passed, failed and was not run (the readings that apply
/// to it; X1 not under `aecmac-exact-means`), as names.
fn tally(judged: &[Judged], id: &str) -> [Vec<&'static str>; 3] {
    let mut out: [Vec<&'static str>; 3] = Default::default();
    for j in judged {
        let Some(c) = j.claims.iter().find(|c| c.id == id) else {
            continue;
        };
        if claim_applies(j.reading, c) && !(j.reading == Reading::AecmacExactMeans && id == "X1") {
            let at = match c.verdict {
                Verdict::Pass => 0,
                Verdict::Fail => 1,
                Verdict::NotRun(_) | Verdict::Reported => 2,
            };
            out[at].push(j.reading.name());
        }
    }
    out
}

/// The kind of each claim over the readings: `robust` (passes under every reading run, at
/// least two), `hinges` (passes under some, fails under others), `fails` (under every one),
/// `passes` (under the only one run) or `not run`.
pub(crate) fn kinds(judged: &[Judged]) -> Vec<(&'static str, &'static str)> {
    claim_ids()
        .into_iter()
        .map(|id| {
            let [pass, fail, _] = tally(judged, id);
            let kind = match (pass.len(), fail.len()) {
                (0, 0) => "not run",
                (p, 0) if p >= 2 => "robust",
                (_, 0) => "passes",
                (0, _) => "fails",
                _ => "hinges",
            };
            (id, kind)
        })
        .collect()
}

fn write_robustness(md: &mut String, judged: &[Judged]) {
    let _ = writeln!(md, "## Robust claims and claims that hinge on a reading\n");
    let names = |v: &[&str]| -> String {
        v.iter()
            .map(|r| format!("`{r}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (id, kind) in kinds(judged) {
        let [pass, fail, not_run] = tally(judged, id);
        let line = match kind {
            "not run" => "not judged under any reading (no results)".to_owned(),
            "robust" => format!(
                "**robust**: passes under every reading run ({})",
                names(&pass)
            ),
            "passes" => format!("passes under the only reading run ({})", names(&pass)),
            "fails" => format!("fails under every reading run ({})", names(&fail)),
            _ => format!(
                "**hinges on a reading**: passes under {}; fails under {}",
                names(&pass),
                names(&fail)
            ),
        };
        let missing = if not_run.is_empty() || kind == "not run" {
            String::new()
        } else {
            format!(" (not run under {})", names(&not_run))
        };
        let _ = writeln!(md, "- **{id}**: {line}{missing}");
    }
    md.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::load::{Experiment, Run};

    fn runs(learner: &str, success: f64, capped: f64) -> LearnerRuns {
        LearnerRuns {
            learner: learner.to_owned(),
            runs: (0..2)
                .map(|k| Run {
                    run: k,
                    config: serde_json::Map::new(),
                    residuals: vec![(1, 1.0), (2, 0.5)],
                    evaluations: vec![load::evaluation(2, success, capped, capped + k as f64)],
                    rounds: vec![(10, 100)],
                    last_round: None,
                    diverged_at: None,
                })
                .collect(),
        }
    }

    fn results(learners: Vec<LearnerRuns>) -> Results {
        Results {
            experiments: vec![Experiment {
                id: "mc-50".to_owned(),
                learners,
                theorem1: None,
            }],
        }
    }

    #[test]
    fn exact_means_puts_the_exact_runs_in_the_aecmac_role() {
        let default = results(vec![
            runs("acmac", 0.9, 80.0),
            runs("aecmac", 0.2, 250.0),
            runs("aecmac-exact", 0.8, 90.0),
        ]);
        let exact = exact_means(&default);
        let e = exact.experiment("mc-50").unwrap();
        assert_eq!(
            e.learner("aecmac").unwrap().runs,
            default.runs("mc-50", "aecmac-exact").unwrap().runs
        );
        let names: Vec<&str> = e.learners.iter().map(|l| l.learner.as_str()).collect();
        assert_eq!(names, ["acmac", "aecmac", "aecmac-exact"]);
        // Without exact-mean runs the AE-CMAC's role is empty: its claims are not run.
        let exact = exact_means(&results(vec![runs("aecmac", 0.2, 250.0)]));
        assert!(exact.runs("mc-50", "aecmac").is_none());
    }

    #[test]
    fn cells_follow_the_readings_and_claims() {
        let judged = |reading| Judged {
            reading,
            results: Results::default(),
            claims: claims::judge_all(&Results::default()),
        };
        let not_run = |c: Cell| matches!(c, Cell::Judged(Verdict::NotRun(_), _));
        // Not about the experiment.
        assert_eq!(cell(&judged(Reading::Default), "C4", "mc-50"), Cell::Dash);
        // The reading applies to none of the claim's experiments.
        assert_eq!(
            cell(&judged(Reading::McPlainRk4), "C5", "acrobot"),
            Cell::Dash
        );
        assert_eq!(
            cell(&judged(Reading::RedrawGoalStarts), "T1", "mc-50"),
            Cell::Dash
        );
        // X1 reads mc-50 and acrobot: each plant's reading applies to it.
        assert!(not_run(cell(&judged(Reading::McPlainRk4), "X1", "acrobot")));
        assert!(not_run(cell(
            &judged(Reading::RedrawGoalStarts),
            "X1",
            "mc-50"
        )));
        // The exact-means reading: the AE-CMAC's claims, and X1 is n/a.
        assert_eq!(
            cell(&judged(Reading::AecmacExactMeans), "X1", "mc-50"),
            Cell::NotApplicable
        );
        assert_eq!(
            cell(&judged(Reading::AecmacExactMeans), "T1", "mc-50"),
            Cell::Dash
        );
        assert!(not_run(cell(
            &judged(Reading::AecmacExactMeans),
            "C4",
            "acrobot"
        )));
        assert!(not_run(cell(
            &judged(Reading::OrderShuffled),
            "C3",
            "mc-150"
        )));
    }

    /// Readings whose claims have the verdicts `verdicts` (C1, C2, ..., T1 in order).
    fn with_verdicts(reading: Reading, verdicts: [&str; 8]) -> Judged {
        let mut claims = claims::judge_all(&Results::default());
        for (c, v) in claims.iter_mut().zip(verdicts) {
            c.verdict = match v {
                "pass" => Verdict::Pass,
                "fail" => Verdict::Fail,
                _ => Verdict::NotRun("missing".to_owned()),
            };
            format!("{} numbers", c.id).clone_into(&mut c.short);
        }
        Judged {
            reading,
            results: Results::default(),
            claims,
        }
    }

    #[test]
    fn robust_and_hinging_claims() {
        let (p, f, n) = ("pass", "fail", "not run");
        let judged = vec![
            with_verdicts(Reading::Default, [p, p, f, p, p, n, p, p]),
            with_verdicts(Reading::OrderShuffled, [p, f, f, p, n, n, p, p]),
            with_verdicts(Reading::AecmacExactMeans, [p, p, f, f, p, p, f, f]),
            with_verdicts(Reading::RedrawGoalStarts, [f, f, f, p, p, n, p, f]),
        ];
        let md = report(&judged, &["mc-50".to_owned()]);
        let line = |id: &str| {
            md.lines()
                .find(|l| l.starts_with(&format!("- **{id}**: ")))
                .unwrap()
                .to_owned()
        };
        // C1: redraw-goal-starts does not apply to mc-50, so its fail does not count.
        assert_eq!(
            line("C1"),
            "- **C1**: **robust**: passes under every reading run (`default`, `order-shuffled`, \
             `aecmac-exact-means`)"
        );
        assert!(line("C2").contains(
            "**hinges on a reading**: passes under `default`, `aecmac-exact-means`; fails under \
             `order-shuffled`"
        ));
        assert!(line("C3").contains("fails under every reading run"));
        // C4: the exact-means reading's fail counts (it reads the AE-CMAC).
        assert!(
            line("C4").contains("fails under `aecmac-exact-means`"),
            "{}",
            line("C4")
        );
        // C5: the exact-means reading does not apply; order-shuffled was not run.
        assert_eq!(
            line("C5"),
            "- **C5**: **robust**: passes under every reading run (`default`, \
             `redraw-goal-starts`) (not run under `order-shuffled`)"
        );
        assert!(line("C6").contains("not judged under any reading"));
        // X1 is n/a under the exact-means reading: its fail does not count.
        assert!(line("X1").contains("**robust**"), "{}", line("X1"));
        assert!(!line("X1").contains("aecmac-exact-means"));
        // T1 reads mc-50 only: neither aecmac-exact-means nor redraw-goal-starts applies.
        assert!(line("T1").contains("**robust**"), "{}", line("T1"));
        // The cells: verdict and numbers, dashes where the reading does not apply.
        let mc50 = &md[md.find("\n## mc-50\n").unwrap()..];
        let row = |name: &str| {
            mc50.lines()
                .find(|l| l.starts_with(&format!("| `{name}`")))
                .unwrap()
                .to_owned()
        };
        assert_eq!(
            row("order-shuffled"),
            "| `order-shuffled` | **pass** C1 numbers | **fail** C2 numbers | **fail** C3 numbers \
             | — | — | — | **pass** X1 numbers | **pass** T1 numbers |"
        );
        assert_eq!(
            row("redraw-goal-starts"),
            "| `redraw-goal-starts` | — | — | — | — | — | — | — | — |"
        );
        // Readings absent from `judged` have no row; the figure is linked for mc-50 only.
        assert!(mc50.contains("](mc-50/ablations.svg)"));
        assert!(!md.contains("](acrobot/ablations.svg)"));
    }
}
