//! Which figures each experiment has, what each draws (metric, line, band, axes), and which
//! figure of the paper it reproduces, in this project's words.

use crate::report::curves::Metric;

/// Which statistic a figure draws as its line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Center {
    /// The mean, with the 95% interval of the mean (of the geometric mean on a log axis).
    Mean,
    /// The median, with the interquartile range.
    Median,
}

/// A figure of the paper: its number and what it shows, in this project's words.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PaperFigure {
    /// "Fig. 4", "Figs. 6–7".
    pub(crate) number: &'static str,
    /// What the paper's figure shows and what the paper reads from it.
    pub(crate) description: &'static str,
}

/// One figure of an experiment.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FigureSpec {
    /// File name inside `OUT/<experiment>/`.
    pub(crate) file: &'static str,
    /// What it shows, for the title and the report's links.
    pub(crate) what: &'static str,
    /// The paper figure it reproduces (or why there is none).
    pub(crate) paper: String,
    /// The paper's figure this one reproduces, if it reproduces one.
    pub(crate) paper_figure: Option<PaperFigure>,
    pub(super) metric: Metric,
    pub(super) center: Center,
    pub(super) y_label: &'static str,
    pub(super) log: bool,
    /// The x axis's label ("iteration N").
    pub(super) x_label: &'static str,
}

impl FigureSpec {
    /// The title drawn on the figure.
    pub(crate) fn title(&self, experiment: &str) -> String {
        format!("{experiment}: {} ({})", self.what, self.paper)
    }

    /// What the line and the band are, in one sentence (the report's caption).
    pub(crate) fn caption(&self) -> String {
        let (line, band) = match (self.center, self.log) {
            (Center::Mean, false) => ("mean", "95 % interval of the mean (Student t)"),
            (Center::Mean, true) => (
                "mean",
                "95 % interval of the geometric mean (a Student-t interval on the log of the values)",
            ),
            (Center::Median, _) => ("median", "interquartile range (25 % to 75 % of the runs)"),
        };
        format!("Line: the {line} over runs; band: {band}.")
    }

    /// The caption drawn under the legend: the line and the band, in lines of at most 32
    /// characters.
    pub(super) fn legend_caption(&self) -> Vec<String> {
        let mut lines = Vec::new();
        let mut current = String::new();
        for word in self.caption().split(' ') {
            if !current.is_empty() && current.chars().count() + 1 + word.chars().count() > 32 {
                lines.push(std::mem::take(&mut current));
            }
            if !current.is_empty() {
                current.push(' ');
            }
            current.push_str(word);
        }
        lines.push(current);
        lines
    }
}

/// The paper's figures of each experiment, by figure kind: steps, success, residual.
fn paper_descriptions(experiment: &str) -> [Option<PaperFigure>; 3] {
    let fig = |number, description| {
        Some(PaperFigure {
            number,
            description,
        })
    };
    match experiment {
        "mc-50" => [
            fig(
                "Fig. 4",
                concat!(
                    "The paper's Fig. 4 shows, after 50 randomly sampled episodes (about 6,200 \
                     transitions) and averaged over 20 runs, ",
                    "the mean number of steps that the learned greedy policies need to reach the \
                     goal, tested on 1000 episodes from random start states, over the iterations N",
                    ". The paper reads from it that the CMAC does not settle on a stable policy, \
                     and that the A-CMAC's policy is good but longer than the optimal 17 steps."
                ),
            ),
            fig(
                "Fig. 5",
                "The paper's Fig. 5 shows the share of those 1000 test episodes that reach the \
                 goal, in the same setting (50 episodes, 20 runs).",
            ),
            fig(
                "Figs. 6–7",
                "The paper's Figs. 6 and 7 show the Bellman residual, the mean squared change of \
                 the Q-function from one iteration to the next over the training set, on a log \
                 scale (50 episodes): the CMAC's grows without bound, the averagers' converge.",
            ),
        ],
        "mc-150" => [
            fig(
                "Fig. 8",
                "The paper's Fig. 8 shows the steps to the goal as in Fig. 4, after 150 random \
                 episodes (about 18,600 transitions), averaged over 20 runs. With more data the \
                 paper's CMAC converges to a stable policy more often and then does better than \
                 both averagers.",
            ),
            fig(
                "Fig. 9",
                "The paper's Fig. 9 shows the success rate of the test episodes after 150 \
                 random episodes.",
            ),
            fig(
                "Figs. 10–11",
                "The paper's Figs. 10 and 11 show the Bellman residual after 150 episodes; the \
                 paper points out that the CMAC's residual may diverge even when its policy \
                 comes close to the optimum.",
            ),
        ],
        "acrobot" => [
            fig(
                "Fig. 12",
                concat!(
                    "The paper's Fig. 12 shows, over 6 rounds of 100 ε-greedy episodes with 100 \
                     iterations each and averaged over 10 runs, ",
                    "the mean number of steps that the learned greedy policies need to swing the \
                     tip above the line, tested on 1000 episodes of at most 1000 steps from \
                     random start states, over the iterations N",
                    "."
                ),
            ),
            fig(
                "Fig. 13",
                "The paper's Fig. 13 shows the share of those test episodes that reach the goal.",
            ),
            None,
        ],
        "acrobot-large" => [
            fig(
                "Fig. 14",
                "The paper's Fig. 14 shows the steps to the goal as in Fig. 12, with 3 rounds of \
                 500 episodes and 500 iterations each (1,500 episodes, about 242,720 \
                 transitions): the CMAC does much better than with 600 episodes, and the text \
                 adds that the A-CMAC reaches about 55 steps.",
            ),
            fig(
                "Fig. 15",
                "The paper's Fig. 15 shows the success rate of the test episodes after 1,500 \
                 episodes.",
            ),
            None,
        ],
        "acrobot-reset" => [
            fig(
                "Fig. 16",
                "The paper's Fig. 16 shows the steps to the goal of a CMAC whose weights are \
                 reset to zero before every iteration, against the A-CMAC, in the setting of \
                 Fig. 12: the CMAC with weight reset clearly does better.",
            ),
            None,
            None,
        ],
        _ => [None, None, None],
    }
}

/// What each figure kind of `experiment` reproduces: "paper Fig. 4", or why there is none.
fn paper_figures(experiment: &str, figures: &[Option<PaperFigure>; 3]) -> [String; 3] {
    let none = match experiment {
        "acrobot" | "acrobot-large" => "omitted in the paper",
        "acrobot-reset" => "not shown in the paper",
        _ => "no paper figure",
    };
    figures.map(|f| f.map_or_else(|| none.to_owned(), |f| format!("paper {}", f.number)))
}

/// "companion to paper Fig. 4" for a paper figure, else the reason there is none.
fn companion(paper: &str, relation: &str) -> String {
    if paper.starts_with("paper") {
        format!("{relation} {paper}")
    } else {
        paper.to_owned()
    }
}

/// The figures of `experiment`.
pub(crate) fn figure_specs(experiment: &str) -> Vec<FigureSpec> {
    let figures = paper_descriptions(experiment);
    let [steps, success, residual] = paper_figures(experiment, &figures);
    let [steps_fig, success_fig, residual_fig] = figures;
    // The residuals are drawn on a log axis, everything else on a linear one.
    let spec = |file, what, paper, paper_figure, metric, center, y_label| FigureSpec {
        file,
        what,
        paper,
        paper_figure,
        metric,
        center,
        y_label,
        log: metric == Metric::Residual,
        x_label: ITERATION,
    };
    let mut specs = vec![
        spec(
            "steps.svg",
            "steps to the goal, mean over runs",
            steps.clone(),
            steps_fig,
            Metric::StepsSuccess,
            Center::Mean,
            "mean steps of successful test episodes",
        ),
        spec(
            "steps-capped.svg",
            "steps with failures at the step limit, mean over runs",
            companion(&steps, "companion to"),
            None,
            Metric::StepsCapped,
            Center::Mean,
            "mean steps (failures count as the limit)",
        ),
        spec(
            "success.svg",
            "success rate, mean over runs",
            success,
            success_fig,
            Metric::SuccessRate,
            Center::Mean,
            "fraction of test episodes reaching the goal",
        ),
        spec(
            "residual-mean.svg",
            "Bellman residual, mean over runs",
            residual.clone(),
            residual_fig,
            Metric::Residual,
            Center::Mean,
            "Bellman residual (log scale)",
        ),
        spec(
            "residual-median.svg",
            "Bellman residual, median over runs",
            companion(&residual, "median beside the mean of"),
            None,
            Metric::Residual,
            Center::Median,
            "Bellman residual (log scale)",
        ),
    ];
    if crate::experiments::ERNST_CAR.contains(&experiment) {
        specs.insert(0, score_spec("score.svg", "score J against the iteration"));
    }
    specs
}

const ITERATION: &str = "iteration N";

/// Ernst et al.'s score J over the iterations (an `ernst-car` experiment's own figure).
fn score_spec(file: &'static str, what: &'static str) -> FigureSpec {
    FigureSpec {
        file,
        what,
        paper: "Ernst et al. 2005, Table 3 at N = 50".to_owned(),
        paper_figure: None,
        metric: Metric::Score,
        center: Center::Mean,
        y_label: "J: mean discounted return over the 17 × 17 grid",
        log: false,
        x_label: ITERATION,
    }
}

/// The score J of μ̂₅₀ against the episodes of the set, over the `ernst-car` experiments.
pub(crate) fn score_by_episodes_spec() -> FigureSpec {
    FigureSpec {
        x_label: "episodes in the set",
        ..score_spec("score-by-episodes.svg", "score J of the last policy")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_paper_figure_from_4_to_16_has_a_description() {
        let mut numbers = Vec::new();
        for experiment in crate::experiments::EXPERIMENTS {
            for spec in figure_specs(experiment) {
                if let Some(paper) = spec.paper_figure {
                    assert!(spec.paper.contains(paper.number), "{}", spec.paper);
                    assert!(paper.description.starts_with("The paper's Fig"));
                    numbers.push(paper.number);
                }
            }
        }
        let all = numbers.join(" ");
        for n in 4..=16 {
            assert!(
                all.contains(&format!(" {n}"))
                    || all.contains(&format!("{n}–"))
                    || all.contains(&format!("–{n}")),
                "Fig. {n} is missing: {all}"
            );
        }
    }
}
