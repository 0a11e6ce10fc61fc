//! The SVG figures of one experiment, drawn with plotters' SVG backend.
//!
//! Text is written as SVG `<text>` elements and laid out with plotters' built-in size estimate
//! (neither its `ttf` nor its `ab_glyph` feature is enabled), so drawing needs no font file and no
//! system font: the viewer renders the text. Each learner is one line in its own colour (a
//! `<polyline>`, split where a value cannot be drawn: non-finite, or not positive on the log axis)
//! with its band as a translucent `<polygon>` of the same colour, a dot for an isolated point,
//! and one legend entry beside the plot (a short `<polyline>` in that colour and a `<text>` with
//! the learner's name). So a test finds one series per learner as one distinct non-black
//! `<polyline>` stroke colour per learner, and its name once among the `<text>` elements.
//!
//! Five figures per experiment: `steps.svg` (mean steps over successful test episodes, the
//! paper's "steps to the goal"), `steps-capped.svg` (failed or truncated episodes counted at the
//! step limit), `success.svg`, `residual-mean.svg` (the residual averaged over runs, as in the
//! paper, log axis) and `residual-median.svg` (its median, log axis). Bands: the 95% t-interval
//! of the mean; the interquartile range for the median figure.

use std::fmt::Display;

use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::curves::{LearnerCurves, Metric};
use super::stats::Stat;

/// Which statistic a figure draws as its line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Center {
    /// The mean, with its 95% interval.
    Mean,
    /// The median, with the interquartile range.
    Median,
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
    metric: Metric,
    center: Center,
    y_label: &'static str,
    log: bool,
}

impl FigureSpec {
    /// The title drawn on the figure.
    pub(crate) fn title(&self, experiment: &str) -> String {
        format!("{experiment}: {} ({})", self.what, self.paper)
    }
}

/// The paper figures each experiment reproduces, by figure kind: steps, success, residual.
fn paper_figures(experiment: &str) -> [&'static str; 3] {
    match experiment {
        "mc-50" => ["paper Fig. 4", "paper Fig. 5", "paper Figs. 6–7"],
        "mc-150" => ["paper Fig. 8", "paper Fig. 9", "paper Figs. 10–11"],
        "acrobot" => ["paper Fig. 12", "paper Fig. 13", "omitted in the paper"],
        "acrobot-large" => ["paper Fig. 14", "paper Fig. 15", "omitted in the paper"],
        "acrobot-reset" => [
            "paper Fig. 16",
            "not shown in the paper",
            "not shown in the paper",
        ],
        _ => ["no paper figure", "no paper figure", "no paper figure"],
    }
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
    let [steps, success, residual] = paper_figures(experiment);
    let spec = |file, what, paper, metric, center, y_label, log| FigureSpec {
        file,
        what,
        paper,
        metric,
        center,
        y_label,
        log,
    };
    vec![
        spec(
            "steps.svg",
            "steps to the goal, mean over runs",
            steps.to_owned(),
            Metric::StepsSuccess,
            Center::Mean,
            "mean steps of successful test episodes",
            false,
        ),
        spec(
            "steps-capped.svg",
            "steps with failures at the step limit, mean over runs",
            companion(steps, "companion to"),
            Metric::StepsCapped,
            Center::Mean,
            "mean steps (failures count as the limit)",
            false,
        ),
        spec(
            "success.svg",
            "success rate, mean over runs",
            success.to_owned(),
            Metric::SuccessRate,
            Center::Mean,
            "fraction of test episodes reaching the goal",
            false,
        ),
        spec(
            "residual-mean.svg",
            "Bellman residual, mean over runs",
            residual.to_owned(),
            Metric::Residual,
            Center::Mean,
            "Bellman residual (log scale)",
            true,
        ),
        spec(
            "residual-median.svg",
            "Bellman residual, median over runs",
            companion(residual, "median beside the mean of"),
            Metric::Residual,
            Center::Median,
            "Bellman residual (log scale)",
            true,
        ),
    ]
}

/// The colour of a learner: fixed for the five known learners, then a cycle.
pub(crate) fn colour(learner: &str, index: usize) -> RGBColor {
    match learner {
        "cmac" => RGBColor(214, 39, 40),
        "cmac-reset" => RGBColor(255, 127, 14),
        "acmac" => RGBColor(31, 119, 180),
        "aecmac" => RGBColor(44, 160, 44),
        "aecmac-exact" => RGBColor(148, 103, 189),
        _ => [
            RGBColor(127, 127, 127),
            RGBColor(140, 86, 75),
            RGBColor(23, 190, 207),
        ][index % 3],
    }
}

/// Width of the plot; the legend takes the 230 pixels to its right.
const LEGEND_X: u32 = 720;

/// One learner's points: (n, line value, band low, band high).
struct Series {
    name: String,
    colour: RGBColor,
    points: Vec<(f64, f64, f64, f64)>,
}

fn err(e: impl Display) -> String {
    e.to_string()
}

/// Draws one figure as SVG text.
///
/// # Errors
/// A plotters drawing error, as text (not expected with the in-memory SVG backend).
pub(crate) fn render(
    spec: &FigureSpec,
    experiment: &str,
    learners: &[LearnerCurves],
) -> Result<String, String> {
    let series: Vec<Series> = learners
        .iter()
        .enumerate()
        .map(|(i, l)| Series {
            name: super::claims::display_name(&l.learner).to_owned(),
            colour: colour(&l.learner, i),
            points: l
                .curve(spec.metric)
                .iter()
                .map(|&(n, s): &(u64, Stat)| match spec.center {
                    Center::Mean => (n as f64, s.mean, s.ci_low, s.ci_high),
                    Center::Median => (n as f64, s.median, s.q1, s.q3),
                })
                .collect(),
        })
        .collect();
    let x_max = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(1.0, f64::max);
    let drawable = |v: f64| v.is_finite() && (!spec.log || v > 0.0);
    let values = || {
        series
            .iter()
            .flat_map(|s| s.points.iter().flat_map(|p| [p.1, p.2, p.3]))
            .filter(|v| drawable(*v))
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (LEGEND_X + 230, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let title = spec.title(experiment);
        if spec.log {
            let lo = values().fold(f64::INFINITY, f64::min);
            let hi = values().fold(f64::NEG_INFINITY, f64::max);
            // Keep the decades representable: 10^floor(log10) of a subnormal is 0, of 1e308 is ∞;
            // and at most 290 decades, since plotters' log axis computes hi / lo, which must
            // stay finite (an infinite ratio makes its tick loop run for ever).
            let (lo, hi) = (lo.max(1e-300), hi.min(1e300));
            let lo = lo.max(hi * 1e-290);
            let (lo, hi) = if lo.is_finite() && lo <= hi {
                (
                    10f64.powf(lo.log10().floor()),
                    10f64.powf((hi.log10() + 1e-9).ceil()).max(lo * 10.0),
                )
            } else {
                (1e-3, 1e3)
            };
            draw(
                &root,
                &title,
                spec,
                &series,
                x_max,
                (lo..hi).log_scale(),
                lo,
                hi,
            )?;
        } else {
            let (lo, hi) = if spec.metric == Metric::SuccessRate {
                (0.0, 1.0)
            } else {
                // Bounded, so that the axis range and its ticks stay finite.
                (0.0, (values().fold(1.0, f64::max) * 1.05).min(1e300))
            };
            draw(&root, &title, spec, &series, x_max, lo..hi, lo, hi)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[allow(clippy::too_many_arguments)]
fn draw<Y>(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    spec: &FigureSpec,
    series: &[Series],
    x_max: f64,
    y_range: Y,
    y_lo: f64,
    y_hi: f64,
) -> Result<(), String>
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let titled = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let (plot, legend) = titled.split_horizontally(LEGEND_X);
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(0.0..x_max, y_range)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("iteration N")
        .y_desc(spec.y_label)
        .x_label_formatter(&|x| {
            if x.fract() == 0.0 {
                format!("{x:.0}")
            } else {
                format!("{x:.1}")
            }
        })
        .y_label_formatter(&|y| axis_number(*y))
        .draw()
        .map_err(err)?;
    let drawable = |v: f64| v.is_finite() && (!spec.log || v > 0.0);
    let clamp = |v: f64| {
        if v.is_nan() { v } else { v.clamp(y_lo, y_hi) }
    };
    for s in series {
        // Bands first, so that every line lies on top of every band.
        for run in segments(&s.points, |p| {
            drawable(p.1) && !p.2.is_nan() && !p.3.is_nan()
        }) {
            let mut polygon: Vec<(f64, f64)> = run.iter().map(|p| (p.0, clamp(p.3))).collect();
            polygon.extend(run.iter().rev().map(|p| (p.0, clamp(p.2))));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    polygon,
                    s.colour.mix(0.18).filled(),
                )))
                .map_err(err)?;
        }
    }
    for s in series {
        for run in segments(&s.points, |p| drawable(p.1)) {
            if let [p] = run {
                // A line of one point is invisible: mark it.
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (p.0, p.1),
                        3,
                        s.colour.filled(),
                    )))
                    .map_err(err)?;
            }
            chart
                .draw_series(LineSeries::new(
                    run.iter().map(|p| (p.0, p.1)),
                    s.colour.stroke_width(2),
                ))
                .map_err(err)?;
        }
    }
    // The legend sits beside the plot, so that it never hides a line.
    for (i, s) in series.iter().enumerate() {
        let label = if !s.points.iter().any(|p| drawable(p.1)) {
            format!("{} (no finite values)", s.name)
        } else if let Some(p) = s.points.iter().find(|p| p.1 == f64::INFINITY) {
            // The paper's "diverged to infinity": say where the line ends for that reason.
            format!("{} (∞ from N = {})", s.name, p.0)
        } else {
            s.name.clone()
        };
        let y = 60 + 24 * i as i32;
        legend
            .draw(&PathElement::new(
                vec![(8, y), (36, y)],
                s.colour.stroke_width(3),
            ))
            .map_err(err)?;
        legend
            .draw(&Text::new(
                label,
                (44, y),
                ("sans-serif", 13)
                    .into_text_style(&legend)
                    .pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// Maximal runs of consecutive points that satisfy `keep`.
fn segments<T, F: Fn(&T) -> bool>(points: &[T], keep: F) -> Vec<&[T]> {
    points
        .split(|p| !keep(p))
        .filter(|run| !run.is_empty())
        .collect()
}

fn axis_number(y: f64) -> String {
    if y != 0.0 && (y.abs() >= 1e5 || y.abs() < 1e-2) {
        format!("{y:.0e}")
    } else if y.fract() == 0.0 {
        format!("{y:.0}")
    } else {
        format!("{y:.2}")
    }
}
