//! The SVG figures of one experiment, drawn with plotters' SVG backend: text as `<text>` elements
//! (no font needed), one `<polyline>` per learner in its own colour (split where a value cannot be
//! drawn), its band as a translucent `<polygon>`, a dot for an isolated point, and the legend beside
//! the plot. The bands are the 95% t-interval of the mean (of the geometric mean on a log axis) or,
//! for the median, the interquartile range; the log axes label their own decades.

use std::fmt::Display;

use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::curves::{LearnerCurves, Metric};
use super::stats::Stat;

mod catalogue;

use catalogue::Center;
pub(crate) use catalogue::{FigureSpec, figure_specs, score_by_episodes_spec};

/// The colour of a learner: fixed for the five known learners, then a cycle.
pub(crate) fn colour(learner: &str, index: usize) -> RGBColor {
    match learner {
        "cmac" => RGBColor(214, 39, 40),
        "cmac-reset" => RGBColor(255, 127, 14),
        "acmac" => RGBColor(31, 119, 180),
        "aecmac" => RGBColor(44, 160, 44),
        "aecmac-exact" => RGBColor(148, 103, 189),
        "extra-trees" => RGBColor(140, 86, 75),
        "totally-randomized-trees" => RGBColor(227, 119, 194),
        "tree-bagging" => RGBColor(188, 189, 34),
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

/// A drawing error as text.
pub(crate) fn err(e: impl Display) -> String {
    e.to_string()
}

/// A drawing area of the SVG backend.
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Legend entry `i` beside a plot: a short line in `colour` and `label`.
pub(crate) fn legend_entry(
    legend: &Area<'_>,
    i: usize,
    colour: RGBColor,
    label: String,
) -> Result<(), String> {
    let y = 60 + 24 * i as i32;
    legend
        .draw(&PathElement::new(
            vec![(8, y), (36, y)],
            colour.stroke_width(3),
        ))
        .map_err(err)?;
    text(legend, label, (44, y), 13, HPos::Left)
}

/// `label` in sans-serif of `size` on `area`, centred vertically on `at` and with its `h` end
/// there.
pub(crate) fn text(
    area: &Area<'_>,
    label: String,
    at: (i32, i32),
    size: u32,
    h: HPos,
) -> Result<(), String> {
    let style = ("sans-serif", size).into_text_style(area);
    area.draw(&Text::new(label, at, style.pos(Pos::new(h, VPos::Center))))
        .map_err(err)
}

/// The points of each learner's line and band in `spec`.
fn series(spec: &FigureSpec, learners: &[LearnerCurves]) -> Vec<Series> {
    learners
        .iter()
        .enumerate()
        .map(|(i, l)| Series {
            name: crate::experiments::display_name(&l.learner).to_owned(),
            colour: colour(&l.learner, i),
            points: l
                .curve(spec.metric)
                .iter()
                .map(|&(n, s): &(u64, Stat)| match (spec.center, spec.log) {
                    (Center::Mean, false) => (n as f64, s.mean, s.ci_low, s.ci_high),
                    (Center::Mean, true) => (n as f64, s.mean, s.log_ci_low, s.log_ci_high),
                    (Center::Median, _) => (n as f64, s.median, s.q1, s.q3),
                })
                .collect(),
        })
        .collect()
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
    let series = series(spec, learners);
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
                let first = lo.log10().floor() as i32;
                let last = ((hi.log10() + 1e-9).ceil() as i32).max(first + 1);
                (decade(first), decade(last))
            } else {
                (1e-3, 1e3)
            };
            let (labels, decades) = log_key_points(lo, hi);
            draw(
                &root,
                &title,
                spec,
                &series,
                x_max,
                (lo..hi)
                    .log_scale()
                    .with_key_points(labels)
                    .with_light_points(decades),
                (lo, hi),
            )?;
        } else {
            let (lo, hi) = if spec.metric == Metric::SuccessRate {
                (0.0, 1.0)
            } else if spec.metric == Metric::Score {
                // A score lies in [−1, 1]; below 0 when policies fail.
                let lo = values().fold(0.0, f64::min).max(-1.0);
                let hi = values().fold(0.0, f64::max).min(1.0);
                (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo).max(0.1))
            } else {
                // Bounded, so that the axis range and its ticks stay finite.
                (0.0, (values().fold(1.0, f64::max) * 1.05).min(1e300))
            };
            draw(&root, &title, spec, &series, x_max, lo..hi, (lo, hi))?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn draw<Y>(
    root: &Area<'_>,
    title: &str,
    spec: &FigureSpec,
    series: &[Series],
    x_max: f64,
    y_range: Y,
    (y_lo, y_hi): (f64, f64),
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
        .x_desc(spec.x_label)
        .y_desc(spec.y_label)
        .x_label_formatter(&|x| {
            if x.fract() == 0.0 {
                format!("{x:.0}")
            } else {
                format!("{x:.1}")
            }
        })
        // A linear axis through 0 may compute its zero tick as ±1e-17.
        .y_label_formatter(&|y| {
            if !spec.log && y.abs() < 1e-12 {
                "0".to_owned()
            } else {
                axis_number(*y)
            }
        })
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
        legend_entry(&legend, i, s.colour, label)?;
    }
    // The caption: what the line and the band are.
    let below = 60 + 24 * series.len() as i32 + 8;
    for (i, line) in spec.legend_caption().into_iter().enumerate() {
        text(&legend, line, (8, below + 17 * i as i32), 12, HPos::Left)?;
    }
    Ok(())
}

/// The labelled ticks of a log axis from `lo` to `hi` (both powers of ten): every k-th decade,
/// k chosen so that at most 12 are labelled, on multiples of k; and every decade for the light
/// mesh lines. plotters' own log ticks skip every value below f64::EPSILON (it takes them for
/// the axis's zero point), which left the decades under 1e-16 without a label.
fn log_key_points(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let first = lo.log10().round() as i32;
    let last = hi.log10().round() as i32;
    let span = (last - first).max(1);
    let k = (span + 11) / 12;
    let labels = (first..=last)
        .filter(|e| e.rem_euclid(k) == 0)
        .map(decade)
        .collect();
    let decades = if span <= 60 {
        (first..=last).map(decade).collect()
    } else {
        Vec::new()
    };
    (labels, decades)
}

/// 10^e, as exactly as an f64 holds it (the decimal literal `1e<e>`, not a power computed with
/// rounding), so that the axis ends and its labels are the same numbers.
fn decade(e: i32) -> f64 {
    format!("1e{e}").parse().unwrap_or(f64::NAN)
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
        // 0.1 rather than 0.10, 0.25 as it is.
        let text = format!("{y:.2}");
        text.trim_end_matches('0').to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::load::{LearnerRuns, Run};

    fn learner(name: &str, residuals: &[f64]) -> LearnerCurves {
        LearnerCurves::of(&LearnerRuns {
            learner: name.to_owned(),
            runs: residuals
                .iter()
                .enumerate()
                .map(|(k, &r)| Run {
                    run: k as u64,
                    config: serde_json::Map::new(),
                    residuals: vec![(1, r)],
                    evaluations: Vec::new(),
                    rounds: Vec::new(),
                    last_round: None,
                    diverged_at: None,
                })
                .collect(),
        })
    }

    /// On the log axis of the mean residual, the band is the geometric mean's interval and stays
    /// positive where the arithmetic interval reaches below zero (one run far above the others).
    #[test]
    fn log_band_stays_positive() {
        let spec = figure_specs("mc-50")
            .into_iter()
            .find(|s| s.file == "residual-mean.svg")
            .unwrap();
        let curves = [learner("cmac", &[1e-6, 2e-6, 100.0])];
        let arithmetic = curves[0].last(Metric::Residual);
        assert!(arithmetic.ci_low < 0.0, "{arithmetic:?}");
        let points = &series(&spec, &curves)[0].points;
        let (_, line, low, high) = points[0];
        assert_eq!(line, arithmetic.mean);
        let geometric = (1e-6f64.ln() + 2e-6f64.ln() + 100f64.ln()) / 3.0;
        assert!(low > 0.0 && low < geometric.exp() && geometric.exp() < high);
        assert!(
            spec.caption()
                .contains("95 % interval of the geometric mean")
        );
        // The linear figures keep the interval of the mean.
        let steps = figure_specs("mc-50").remove(0);
        assert!(steps.caption().contains("95 % interval of the mean"));
    }

    #[test]
    fn log_ticks_label_every_span_of_decades() {
        let (labels, decades) = log_key_points(1e-29, 1e17);
        assert!(labels.len() <= 13, "{labels:?}");
        assert!(labels.iter().any(|&v| v < 1e-16), "{labels:?}");
        assert!(labels.iter().all(|&v| (1e-29..=1e17).contains(&v)));
        // Labels every 4 decades, on multiples of 4: 1e-28, 1e-24, …, 1e16.
        assert_eq!(labels.first().copied(), Some(1e-28));
        assert_eq!(labels.last().copied(), Some(1e16));
        assert_eq!(decades.len(), 47);
        let (labels, _) = log_key_points(1e-3, 1e2);
        assert_eq!(labels, vec![1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2]);
        assert_eq!(axis_number(0.1), "0.1");
        assert_eq!(axis_number(1e-28), "1e-28");
    }
}
