//! `OUT/<experiment>/ablations.svg`: each reading's final policy per learner, beside the
//! default's.

use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::*;
use crate::report::figures::{Area, err, legend_entry, text};

/// One reading's row of the figure: per learner, its final success rate and capped steps.
struct Row {
    reading: &'static str,
    learners: Vec<(String, Stat, Stat)>,
}

fn rows(judged: &[Judged], experiment: &str) -> Vec<Row> {
    judged
        .iter()
        .filter(|j| j.reading.applies_to(experiment))
        .map(|j| Row {
            reading: j.reading.name(),
            learners: j
                .results
                .experiment(experiment)
                .into_iter()
                .flat_map(|e| &e.learners)
                .filter(|l| !l.runs.is_empty())
                .map(|l| {
                    let c = LearnerCurves::of(l);
                    let success = c.last(Metric::SuccessRate);
                    (l.learner.clone(), success, c.last(Metric::StepsCapped))
                })
                .collect(),
        })
        .collect()
}

/// The largest test step limit (`fqi.max_steps_test`) among `experiment`'s runs (∞ if none).
fn step_limit(judged: &[Judged], experiment: &str) -> f64 {
    judged
        .iter()
        .filter_map(|j| j.results.experiment(experiment))
        .flat_map(|e| &e.learners)
        .flat_map(|l| &l.runs)
        .filter_map(|r| r.config.get("fqi")?.get("max_steps_test")?.as_f64())
        .reduce(f64::max)
        .unwrap_or(f64::INFINITY)
}

/// Draws `OUT/<experiment>/ablations.svg`: one row per reading that applies to `experiment`,
/// two panels (final mean success rate; final mean capped steps), one dot per learner with its
/// 95% interval over runs as a whisker, the learners' colours as in the other figures.
///
/// # Errors
/// A plotters drawing error, as text (not expected with the in-memory SVG backend).
pub(crate) fn render(judged: &[Judged], experiment: &str) -> Result<String, String> {
    let rows = rows(judged, experiment);
    let mut learners: Vec<String> = rows
        .iter()
        .flat_map(|r| r.learners.iter().map(|l| l.0.clone()))
        .collect();
    learners.sort_by_key(|l| learner_rank(l));
    learners.dedup();
    let n = rows.len().max(1);
    // Capped steps never exceed the test step limit: a wider interval (few runs) is cut there.
    let limit = step_limit(judged, experiment);
    let capped_max = rows
        .iter()
        .flat_map(|r| r.learners.iter().flat_map(|l| [l.2.mean, l.2.ci_high]))
        .filter(|v| v.is_finite())
        .fold(1.0, f64::max)
        .min(limit)
        * 1.05;
    let (width, height) = (1100u32, 110 + 44 * n as u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let titled = root
            .titled(
                &format!(
                    "{experiment}: the readings at the last evaluation, mean and 95% interval"
                ),
                ("sans-serif", 18),
            )
            .map_err(err)?;
        let (plots, legend) = titled.split_horizontally(width - 190);
        let (left, right) = plots.split_horizontally((width - 190) / 2 + 80);
        panel(
            &left,
            "final success rate",
            (0.0, 1.0),
            &rows,
            &learners,
            true,
            |l| l.1,
        )?;
        panel(
            &right,
            "final mean steps, failures at the limit",
            (0.0, capped_max),
            &rows,
            &learners,
            false,
            |l| l.2,
        )?;
        for (i, learner) in learners.iter().enumerate() {
            let label = display_name(learner).to_owned();
            legend_entry(&legend, i, colour(learner, i), label)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// One panel: readings top to bottom, the value of `stat` on the horizontal axis.
fn panel(
    area: &Area<'_>,
    x_desc: &str,
    (lo, hi): (f64, f64),
    rows: &[Row],
    learners: &[String],
    names: bool,
    stat: impl Fn(&(String, Stat, Stat)) -> Stat,
) -> Result<(), String> {
    let n = rows.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(if names { 160 } else { 10 })
        .build_cartesian_2d(lo..hi, -0.5..(n as f64 - 0.5))
        .map_err(err)?;
    let decimals = if hi <= 1.0 { 1 } else { 0 };
    chart
        .configure_mesh()
        .disable_y_mesh()
        .light_line_style(TRANSPARENT)
        .y_labels(0)
        .x_labels(6)
        .x_desc(x_desc)
        .x_label_formatter(&|x| format!("{x:.decimals$}"))
        .draw()
        .map_err(err)?;
    // The chart's coordinates are the backend's pixels; the area draws relative to its corner.
    let base = area.get_base_pixel();
    let k = learners.len().max(1) as f64;
    for (i, row) in rows.iter().enumerate() {
        let y0 = (n - 1 - i) as f64;
        if names {
            let (px, py) = chart.backend_coord(&(lo, y0));
            let (px, py) = (px - base.0, py - base.1);
            let label = if row.learners.is_empty() {
                format!("{} (not run)", row.reading)
            } else {
                row.reading.to_owned()
            };
            text(area, label, (px - 8, py), 13, HPos::Right)?;
        }
        for l in &row.learners {
            let j = learners.iter().position(|x| *x == l.0).unwrap_or(0);
            let y = y0 + (j as f64 - (k - 1.0) / 2.0) * 0.7 / k;
            let c = colour(&l.0, j);
            let s = stat(l);
            if s.ci_low.is_finite() && s.ci_high.is_finite() {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(s.ci_low.clamp(lo, hi), y), (s.ci_high.clamp(lo, hi), y)],
                        c.stroke_width(2),
                    )))
                    .map_err(err)?;
            }
            if s.mean.is_finite() {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (s.mean.clamp(lo, hi), y),
                        4,
                        c.filled(),
                    )))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}
