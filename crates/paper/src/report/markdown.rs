//! `OUT/REPORT.md`: results present, the claims table with its criteria, the transition counts
//! beside the paper's (Table I), the settings read from the run configurations, and the figures.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use super::claims::{Claim, Verdict, count, final_transitions, num};
use super::curves::{LearnerCurves, Metric};
use super::figures::figure_specs;
use super::load::{Experiment, Results, defined};
use super::profile::QUICK_NOTICE;
use super::stats::{Stat, positive_mean_interval};
use crate::experiments::{display_name, learner_rank};

/// The paper's Table I: (learner, cumulative episodes, transitions).
const TABLE_I: [(&str, u64, u64); 9] = [
    ("cmac", 100, 27_250),
    ("cmac", 300, 97_658),
    ("cmac", 600, 123_304),
    ("acmac", 100, 27_075),
    ("acmac", 300, 49_111),
    ("acmac", 600, 63_230),
    ("aecmac", 100, 26_340),
    ("aecmac", 300, 79_333),
    ("aecmac", 600, 157_861),
];

/// The paper's approximate transition counts of the other experiments (its text).
const PAPER_TRANSITIONS: [(&str, &str); 3] = [
    ("mc-50", "≈6,200"),
    ("mc-150", "≈18,600"),
    ("acrobot-large", "≈242,720"),
];

/// The whole `REPORT.md`; `quick` and `custom` are the experiments of the quick profile and of
/// the user's own (see [`super::profile::Profile`]), `ernst` is the section of
/// Ernst et al.'s benchmark when it ran, and `ablations` whether readings were run (their report
/// is `ABLATIONS.md`, which a short section "Ablations" points to).
///
/// A report whose experiments are all of the user's own (`cargo xtask run`) describes them:
/// settings, the last evaluation, test starts and figures, with no paper claim. Otherwise it is
/// the reproduction report, whose claims judge the presets only; experiments that are not a
/// preset get their last evaluation in a section of their own.
pub(crate) fn report_markdown(
    results: &Results,
    quick: &[String],
    custom: &[String],
    claims: &[Claim],
    ernst: Option<&str>,
    ablations: bool,
) -> String {
    let ticked = |ids: &[String]| -> String {
        let ids: Vec<String> = ids.iter().map(|id| format!("`{id}`")).collect();
        ids.join(", ")
    };
    let mut md = String::new();
    if !custom.is_empty() && custom.len() == results.experiments.len() {
        let _ = writeln!(
            md,
            "# Experiment report: {}\n\nWritten by `cargo xtask report` from the {} run files under `results/` (all shards \
             present are merged): the settings of the experiment, its last evaluation, its test \
             starts and its curves. It is not a preset of the paper (`cargo xtask preset NAME` \
             prints those), so none of the paper's claims is judged here.\n",
            ticked(custom),
            results.n_runs()
        );
        write_present(&mut md, results);
        write_last_evaluation(&mut md, results, custom);
        write_test_starts(&mut md, results);
        write_settings(&mut md, results);
        write_figures(&mut md, results);
        write_method(&mut md);
        return md;
    }
    let _ = writeln!(md, "# Reproduction report: Fitted Q Iteration with CMACs\n");
    if !quick.is_empty() {
        let _ = writeln!(
            md,
            "**{QUICK_NOTICE}** ({}: `cargo xtask reproduce --quick`; the paper's scale is \
             `cargo xtask reproduce`).\n",
            ticked(quick)
        );
    }
    let _ = writeln!(
        md,
        "Timmer & Riedmiller, ADPRL 2007. Written by `cargo xtask report` from the {} run files \
         under `results/` (all shards present are merged). Every number below is computed from \
         those files; the criteria of the claims were fixed before any result was seen.\n",
        results.n_runs()
    );
    if !custom.is_empty() {
        let _ = writeln!(
            md,
            "Not a preset of the paper, so not judged by its claims: {} (see \"Experiments of \
             your own\").\n",
            ticked(custom)
        );
    }
    write_present(&mut md, results);
    write_claims(&mut md, claims);
    write_transitions(&mut md, results);
    write_test_starts(&mut md, results);
    if let Some(section) = ernst {
        md.push_str(section);
    }
    if !custom.is_empty() {
        let _ = writeln!(md, "## Experiments of your own\n");
        write_last_evaluation(&mut md, results, custom);
    }
    write_settings(&mut md, results);
    write_figures(&mut md, results);
    if ablations {
        let _ = writeln!(
            md,
            "## Ablations\n\nEach claim judged under each reading of the paper's open choices \
             (`cargo xtask reproduce --ablations`): the ablation report, \
             [ABLATIONS.md](ABLATIONS.md).\n"
        );
    }
    write_method(&mut md);
    md
}

/// The interval of a statistic: `mean (low – high)`, or the mean alone for a single run.
pub(super) fn with_interval(s: &Stat) -> String {
    if s.runs < 2 {
        num(s.mean)
    } else {
        format!("{} ({} – {})", num(s.mean), num(s.ci_low), num(s.ci_high))
    }
}

/// Per learner of the experiments that are not a preset: the last evaluation and residual.
fn write_last_evaluation(md: &mut String, results: &Results, custom: &[String]) {
    let _ = writeln!(
        md,
        "### Last evaluation\n\nMeans over runs at the last evaluation point, with 95% intervals; \
         the residual is the median over runs of the last iteration's.\n\n\
         | experiment | learner | runs | success rate | steps (successful episodes) | steps \
         (failures at the limit) | Bellman residual, median | transitions |\n\
         |---|---|---|---|---|---|---|---|"
    );
    for e in results
        .experiments
        .iter()
        .filter(|e| custom.contains(&e.id))
    {
        for l in &e.learners {
            let c = LearnerCurves::of(l);
            let _ = writeln!(
                md,
                "| `{}` | {} | {} | {} | {} | {} | {} | {} |",
                e.id,
                display_name(&l.learner),
                c.runs,
                with_interval(&c.last(Metric::SuccessRate)),
                with_interval(&c.last(Metric::StepsSuccess)),
                with_interval(&c.last(Metric::StepsCapped)),
                num(c.last(Metric::Residual).median),
                count(final_transitions(l))
            );
        }
    }
    md.push('\n');
}

/// The goal starts among the test starts, and the steps over the other starts.
fn write_test_starts(md: &mut String, results: &Results) {
    let _ = writeln!(
        md,
        "## Test starts\n\n\
         Every evaluation of an experiment runs from the same test starts: one draw per \
         experiment (from the master seed and the seed key), shared by every learner and run. \
         The means over runs therefore carry that one draw's sampling error on top of the \
         run-to-run spread, and the 95% intervals, which measure the spread only, do not include \
         it. A test episode that starts in a goal state is a success in 0 steps (model.md §5; about a \
         third of the acrobot's starts): the table gives how many there are and, at the last \
         evaluation (means over runs), the steps over the starts that are not goal states beside \
         the paper's measure.\n\n\
         | experiment | learner | test starts | goal starts | steps (successful episodes, goal \
         starts as 0) | steps (successful episodes from other starts) | steps (other starts, \
         failures at the limit) |\n|---|---|---|---|---|---|---|"
    );
    for e in &results.experiments {
        for l in &e.learners {
            let last: Vec<_> = l.runs.iter().filter_map(|r| r.evaluations.last()).collect();
            if last.is_empty() {
                continue;
            }
            let n_starts: BTreeSet<String> = l
                .runs
                .iter()
                .filter_map(|r| r.config.get("fqi")?.get("n_eval_episodes"))
                .map(ToString::to_string)
                .collect();
            let goal: BTreeSet<Option<u32>> = last.iter().map(|v| v.goal_starts).collect();
            let goal = match goal.iter().collect::<Vec<_>>().as_slice() {
                [Some(g)] => g.to_string(),
                [None] => "not recorded".to_owned(),
                _ => "varies by run".to_owned(),
            };
            let stat = |f: fn(&fqi::EvaluationRecord) -> f64| {
                let values: Vec<f64> = last.iter().filter_map(|v| defined(f(v))).collect();
                if values.is_empty() {
                    "n/a".to_owned()
                } else {
                    with_interval(&Stat::of(&values))
                }
            };
            let _ = writeln!(
                md,
                "| `{}` | {} | {} | {goal} | {} | {} | {} |",
                e.id,
                display_name(&l.learner),
                n_starts.into_iter().collect::<Vec<_>>().join(", "),
                stat(|v| v.mean_steps_success),
                stat(|v| v.mean_steps_success_non_goal),
                stat(|v| v.mean_steps_capped_non_goal),
            );
        }
    }
    md.push('\n');
}

/// A verdict for a claims table: in bold when judged or reported.
pub(super) fn verdict_cell(verdict: &Verdict) -> String {
    match verdict {
        Verdict::NotRun(_) => "not run".to_owned(),
        v => format!("**{}**", v.label()),
    }
}

/// Text for a table cell: `|` escaped, on one line.
pub(super) fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace('\n', " ")
}

fn write_present(md: &mut String, results: &Results) {
    let _ = writeln!(md, "## Results present\n");
    if results.experiments.is_empty() {
        let _ = writeln!(md, "No result files were found.\n");
        return;
    }
    let _ = writeln!(
        md,
        "| experiment | learner | runs (paper's) | runs whose residual diverges (model.md §5) |\n|---|---|---|---|"
    );
    for e in &results.experiments {
        for l in &e.learners {
            let c = LearnerCurves::of(l);
            // The paper's runs are its preset's.
            let paper = fqi::ExperimentConfig::preset(&e.id)
                .map_or("—".to_owned(), |p| p.runs.to_string());
            let _ = writeln!(
                md,
                "| `{}` | {} | {} ({paper}) | {} |",
                e.id,
                display_name(&l.learner),
                c.runs,
                c.diverging_runs
            );
        }
        if e.theorem1.is_some() {
            let _ = writeln!(md, "| `{}` | Theorem 1 measurement | 1 | — |", e.id);
        }
    }
    md.push('\n');
}

fn write_claims(md: &mut String, claims: &[Claim]) {
    let _ = writeln!(
        md,
        "## Claims\n\n| claim | experiments | verdict | deciding numbers |\n|---|---|---|---|"
    );
    for c in claims {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            c.id,
            cell(c.experiments),
            verdict_cell(&c.verdict),
            cell(&c.numbers)
        );
    }
    let _ = writeln!(
        md,
        "\n### Criteria\n\nAll on the last evaluation point, statistics over runs. *Diverges*: \
         model.md §5's test (a non-finite value, or a final value above both 1 and 100 × the smallest) \
         on the residual averaged over runs; *converges* is its negation. *High success rate*: \
         mean success rate ≥ 0.9. *A does better than B*: A's mean success rate ≥ B's and A's \
         mean capped steps (failed or truncated episodes counted at the step limit) < B's. *A does \
         as well as B*: A's mean success rate ≥ B's − 0.05 and A's mean capped steps ≤ 1.1 × B's. \
         *Not run*: a result the claim needs is absent.\n"
    );
    for c in claims {
        let _ = writeln!(
            md,
            "- **{}** ({}): {} *Criterion:* {}",
            c.id, c.experiments, c.statement, c.criterion
        );
    }
    md.push('\n');
}

/// Per cumulative episode count: the transitions' statistics over runs and the 95% interval of
/// their mean that stays above zero ([`positive_mean_interval`]).
fn grouped_transitions(e: &Experiment, learner: &str) -> BTreeMap<u64, (Stat, (f64, f64))> {
    let mut by_episodes: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    if let Some(l) = e.learner(learner) {
        for r in &l.runs {
            for &(episodes, transitions) in &r.rounds {
                by_episodes
                    .entry(episodes)
                    .or_default()
                    .push(transitions as f64);
            }
        }
    }
    by_episodes
        .into_iter()
        .map(|(k, v)| (k, (Stat::of(&v), positive_mean_interval(&v))))
        .collect()
}

fn write_transitions(md: &mut String, results: &Results) {
    let _ = writeln!(
        md,
        "## Transitions collected\n\n### Table I (`acrobot`): cumulative episodes → transitions\n"
    );
    match results.experiment("acrobot") {
        None => {
            let _ = writeln!(md, "Not run.\n");
        }
        Some(e) => {
            let _ = writeln!(
                md,
                "| learner | episodes | transitions, mean over runs (95% interval) | paper | measured / paper |\n|---|---|---|---|---|"
            );
            for learner in e.learners.iter().map(|l| l.learner.as_str()) {
                for (episodes, (s, (lo, hi))) in grouped_transitions(e, learner) {
                    let paper = TABLE_I
                        .iter()
                        .find(|(l, ep, _)| *l == learner && *ep == episodes)
                        .map(|t| t.2);
                    let _ = writeln!(
                        md,
                        "| {} | {episodes} | {} ({} – {}) | {} | {} |",
                        display_name(learner),
                        count(s.mean),
                        count(lo),
                        count(hi),
                        paper.map_or("—".to_owned(), |p| count(p as f64)),
                        paper.map_or("—".to_owned(), |p| format!("{:.2}", s.mean / p as f64))
                    );
                }
            }
            md.push('\n');
        }
    }
    let _ = writeln!(
        md,
        "### Mountain car and `acrobot-large`: transitions after the last round\n\n\
         | experiment | learner | episodes | transitions, mean over runs (min – max) | paper |\n\
         |---|---|---|---|---|"
    );
    for (id, paper) in PAPER_TRANSITIONS {
        let Some(e) = results.experiment(id) else {
            let _ = writeln!(md, "| `{id}` | — | — | not run | {paper} |");
            continue;
        };
        for l in &e.learners {
            let finals: Vec<(u64, f64)> = l
                .runs
                .iter()
                .filter_map(|r| r.rounds.last().map(|&(ep, t)| (ep, t as f64)))
                .collect();
            let values: Vec<f64> = finals.iter().map(|f| f.1).collect();
            let episodes: BTreeSet<u64> = finals.iter().map(|f| f.0).collect();
            let s = Stat::of(&values);
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let episodes: Vec<String> = episodes.iter().map(u64::to_string).collect();
            let _ = writeln!(
                md,
                "| `{id}` | {} | {} | {} ({} – {}) | {paper} |",
                display_name(&l.learner),
                episodes.join(", "),
                count(s.mean),
                count(lo),
                count(hi)
            );
        }
    }
    md.push('\n');
    if let Some(l) = results.runs("acrobot-large", "acmac") {
        let c = LearnerCurves::of(l);
        let s = c.last(Metric::StepsSuccess);
        let _ = writeln!(
            md,
            "`acrobot-large` A-CMAC steps to the goal at the last evaluation (mean over successful \
             test episodes, mean over runs): {} (95% interval {} – {}); the paper: ≈55.\n",
            num(s.mean),
            num(s.ci_low),
            num(s.ci_high)
        );
    }
}

/// [`super::profile::flatten`], with each value cut to at most 80 characters for a table cell.
fn flatten(prefix: &str, value: &serde_json::Value, out: &mut BTreeMap<String, String>) {
    super::profile::flatten(prefix, value, out);
    for text in out.values_mut() {
        if text.chars().count() > 80 {
            *text = text.chars().take(77).collect::<String>() + "...";
        }
    }
}

fn write_settings(md: &mut String, results: &Results) {
    let _ = writeln!(
        md,
        "## Settings\n\nRead from the `config` of the run files. A value shared by every run of the \
         experiment is shown as it is; otherwise per learner, or \"varies by run\" (e.g. seeds).\n"
    );
    for e in &results.experiments {
        if e.learners.is_empty() {
            continue;
        }
        let _ = writeln!(md, "### `{}`\n\n| setting | value |\n|---|---|", e.id);
        // key -> learner -> distinct values
        let mut table: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
        for l in &e.learners {
            for r in &l.runs {
                let mut flat = BTreeMap::new();
                flatten("", &serde_json::Value::Object(r.config.clone()), &mut flat);
                for (k, v) in flat {
                    table
                        .entry(k)
                        .or_default()
                        .entry(l.learner.clone())
                        .or_default()
                        .insert(v);
                }
            }
        }
        for (key, per_learner) in &table {
            let all: BTreeSet<&String> = per_learner.values().flatten().collect();
            let value = if all.len() == 1 && per_learner.len() == e.learners.len() {
                format!("`{}`", all.iter().next().map_or("", |s| s.as_str()))
            } else if per_learner.values().all(|v| v.len() == 1) {
                let mut learners: Vec<_> = per_learner.iter().collect();
                learners.sort_by_key(|(l, _)| learner_rank(l));
                learners
                    .into_iter()
                    .map(|(l, v)| {
                        format!(
                            "{}: `{}`",
                            display_name(l),
                            v.iter().next().map_or("", |s| s.as_str())
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            } else {
                format!("varies by run ({} distinct values)", all.len())
            };
            let _ = writeln!(md, "| `{}` | {} |", cell(key), cell(&value));
        }
        md.push('\n');
    }
}

/// Every figure inline, under the number of the paper's figure it reproduces and beside the
/// paper's description of it; figures that reproduce none say what they add.
fn write_figures(md: &mut String, results: &Results) {
    let _ = writeln!(
        md,
        "## Figures\n\nEach figure is shown under the number of the paper's figure it reproduces, \
         with what the paper's figure shows; the others are companions that the paper does not \
         have. The numbers behind every line and band are in each experiment's `summary.csv`.\n"
    );
    for e in results
        .experiments
        .iter()
        .filter(|e| !e.learners.is_empty())
    {
        let _ = writeln!(md, "### `{}`\n", e.id);
        for spec in figure_specs(&e.id) {
            let _ = match spec.paper_figure {
                Some(paper) => writeln!(
                    md,
                    "#### Paper {}: {}\n\n{}\n",
                    paper.number, spec.what, paper.description
                ),
                None => writeln!(md, "#### {} ({})\n", capitalised(spec.what), spec.paper),
            };
            let _ = writeln!(
                md,
                "![{}]({}/{})\n\n{}\n",
                spec.title(&e.id),
                e.id,
                spec.file,
                spec.caption()
            );
        }
        let _ = writeln!(md, "Numbers: [summary.csv]({}/summary.csv)\n", e.id);
    }
}

fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    chars.next().map_or_else(String::new, |c| {
        c.to_uppercase().collect::<String>() + chars.as_str()
    })
}

fn write_method(md: &mut String) {
    let _ = writeln!(
        md,
        "## How the numbers are computed\n\n\
         - Per iteration (residual) and per evaluation point (success rate, mean steps of \
           successful test episodes, mean steps with failures counted at the step limit), over \
           runs: the mean, the sample standard deviation (n − 1), the 95% Student-t interval mean \
           ± t(0.975, n − 1) · sd / √n, and the median; `summary.csv` holds them all.\n\
         - Transition counts cannot be negative, so their 95% interval is the modified \
           Cox interval for a log-normal mean: exp(m + s²/2 ± t(0.975, n − 1) · √(s²/n + \
           s⁴/(2(n − 1)))), with m and s the mean and standard deviation of the logarithms of the \
           counts over runs; both ends are positive (n/a for one run).\n\
         - A null (non-finite) residual is read as +∞: the mean over runs is then +∞, as in the \
           paper's figures, and its deviation and interval are undefined (`nan` in `summary.csv`, \
           n/a here); the median stays finite while fewer than half of the runs diverged. A null \
           step count (no successful episode) is left out of that point's statistics.\n\
         - A run's residual diverges (model.md §5) if it became non-finite, or if its final value \
           exceeds both 1 and 100 times its smallest value in the run."
    );
}
