//! `OUT/<experiment>/summary.csv` (model.md §7): one row per learner, metric and point; every
//! numeric cell parses back to the same `f64` (`inf`, `nan` for the undefined).

use super::curves::{LearnerCurves, Metric};

/// The CSV text for the curves of one experiment's learners.
pub(crate) fn summary_csv(learners: &[LearnerCurves]) -> Result<String, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record([
        "learner",
        "metric",
        "n",
        "runs",
        "mean",
        "std",
        "ci95_low",
        "ci95_high",
        "median",
    ])?;
    for learner in learners {
        for metric in Metric::ALL {
            for (n, s) in learner.curve(metric) {
                writer.write_record([
                    learner.learner.clone(),
                    metric.key().to_owned(),
                    n.to_string(),
                    s.runs.to_string(),
                    cell(s.mean),
                    cell(s.std),
                    cell(s.ci_low),
                    cell(s.ci_high),
                    cell(s.median),
                ])?;
            }
        }
    }
    let bytes = writer.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

fn cell(x: f64) -> String {
    if x.is_nan() {
        "nan".to_owned()
    } else if x.is_infinite() || x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        // Rust writes the infinities `inf` and `-inf`.
        x.to_string()
    } else {
        // Rust's `{:e}` is also the shortest form that parses back to the same f64.
        format!("{x:e}")
    }
}
