//! Result files → `summary.csv`, SVG figures and `REPORT.md` (model.md §7): what `cargo xtask
//! report` does, through [`write_report`], also called by `reproduce` after its runs.
//!
//! Input: every `OUT/results/<experiment>/<learner>/run-<k>.json` present (merging shards is
//! reading them all) and `theorem1.json` (model.md §6.3). With `OUT/ablations/`, every reading's
//! tree is judged too (`ablations`), in a report of its own, `ABLATIONS.md`. Every file is
//! written atomically, and the outputs hold no time stamp: the same result files give the same
//! bytes.

mod ablations;
pub mod claims;
pub mod curves;
mod ernst;
mod figures;
pub mod load;
mod markdown;
pub mod profile;
pub mod stats;
mod summary;

use std::fs;
use std::path::{Path, PathBuf};

pub use profile::QUICK_NOTICE;

use crate::PaperError;
use crate::experiments::{ERNST_CAR_GROUP, EXPERIMENTS};
use crate::readings::ABLATIONS_DIR;
use crate::store;
use profile::Profile;

/// What [`write_report`] read and concluded.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    /// The number of run files read.
    pub runs: usize,
    /// The experiments found, in report order.
    pub experiments: Vec<String>,
    /// Every claim's id and verdict (`pass`, `fail`, `not run`; E4 `reported`), E1–E4 only when
    /// an `ernst-car` experiment ran.
    pub claims: Vec<(&'static str, &'static str)>,
    /// The report written.
    pub report: PathBuf,
    /// The ablation report written beside it (`ABLATIONS.md`), with readings present.
    pub ablation_report: Option<PathBuf>,
    /// With readings present (`OUT/ablations/`): each claim's kind over them (`robust`,
    /// `hinges`, `fails`, `passes`, `not run`).
    pub ablations: Option<Vec<(&'static str, &'static str)>>,
    /// The experiments computed with the quick smoke profile.
    pub quick: Vec<String>,
    /// The experiments that are not a paper preset (not judged by the claims).
    pub custom: Vec<String>,
}

/// Reads `out/results/` and writes every summary, figure and `out/REPORT.md`.
///
/// # Errors
/// [`PaperError::Input`] for a missing `results` directory or a malformed result file (the
/// message names the path and field); [`PaperError::Failed`] for a file that cannot be written.
pub fn write_report(out: &Path) -> Result<ReportSummary, PaperError> {
    let results = load::load_results(&out.join("results"))?;
    profile::check_consistent(&results, &out.join("results"), true)?;
    let profiles = profile::profiles(&results);
    let of = |wanted: Profile| -> Vec<String> {
        profiles
            .iter()
            .filter(|(_, p)| *p == wanted)
            .map(|(id, _)| id.clone())
            .collect()
    };
    let (quick, custom) = (of(Profile::Quick), of(Profile::Custom));
    for experiment in results
        .experiments
        .iter()
        .filter(|e| !e.learners.is_empty())
    {
        let learners: Vec<curves::LearnerCurves> = experiment
            .learners
            .iter()
            .map(curves::LearnerCurves::of)
            .collect();
        let dir = out.join(&experiment.id);
        let csv = summary::summary_csv(&learners).map_err(|e| {
            PaperError::failed(format!(
                "cannot format the summary of {}: {e}",
                experiment.id
            ))
        })?;
        write_atomic(&dir.join("summary.csv"), &csv)?;
        for spec in figures::figure_specs(&experiment.id) {
            let svg = figures::render(&spec, &experiment.id, &learners).map_err(|e| {
                PaperError::failed(format!("cannot draw {}/{}: {e}", experiment.id, spec.file))
            })?;
            write_atomic(&dir.join(spec.file), &svg)?;
        }
    }
    // The paper's claims judge the presets only (at paper scale or quick).
    let presets = load::Results {
        experiments: results
            .experiments
            .iter()
            .filter(|e| !custom.contains(&e.id))
            .cloned()
            .collect(),
    };
    let claims = claims::judge_all(&presets);
    // Ernst et al.'s benchmark, when any of its experiments ran: its claims, section and figure.
    let (ernst_claims, ernst_section) = if ernst::present(&presets) {
        let judged = ernst::judge(&presets);
        let svg = ernst::render(&presets)
            .map_err(|e| PaperError::failed(format!("cannot draw the ernst-car figure: {e}")))?;
        write_atomic(&out.join(ERNST_CAR_GROUP).join(ernst::FIGURE), &svg)?;
        let section = ernst::section(&presets, &judged);
        (judged, Some(section))
    } else {
        (Vec::new(), None)
    };
    let readings = if out.join(ABLATIONS_DIR).is_dir() {
        let judged = ablations::judge_readings(out, &results)?;
        let mut drawn = Vec::new();
        let run = |id: &&str| {
            judged.iter().any(|j| {
                j.reading.applies_to(id)
                    && j.results
                        .experiment(id)
                        .is_some_and(|e| !e.learners.is_empty())
            })
        };
        for id in EXPERIMENTS.into_iter().filter(run) {
            let svg = ablations::render(&judged, id).map_err(|e| {
                PaperError::failed(format!("cannot draw {id}/{}: {e}", ablations::FIGURE))
            })?;
            write_atomic(&out.join(id).join(ablations::FIGURE), &svg)?;
            drawn.push(id.to_owned());
        }
        ablations::any_reading_run(&judged).then(|| {
            (
                ablations::report(&judged, &drawn),
                ablations::kinds(&judged),
            )
        })
    } else {
        None
    };
    let (ablation_text, kinds) = readings.unzip();
    let ablation_report = ablation_text
        .map(|text| {
            let path = out.join(ablations::REPORT);
            write_atomic(&path, &text).map(|()| path)
        })
        .transpose()?;
    let report = out.join("REPORT.md");
    write_atomic(
        &report,
        markdown::report_markdown(
            &results,
            &quick,
            &custom,
            &claims,
            ernst_section.as_deref(),
            ablation_report.is_some(),
        ),
    )?;
    Ok(ReportSummary {
        runs: results.n_runs(),
        experiments: results.experiments.iter().map(|e| e.id.clone()).collect(),
        claims: claims
            .iter()
            .chain(&ernst_claims)
            .map(|c| (c.id, c.verdict.label()))
            .collect(),
        report,
        ablation_report,
        ablations: kinds,
        quick,
        custom,
    })
}

/// Copies `out/REPORT.md`, `out/ABLATIONS.md` when it was written, and each experiment's
/// figures and `summary.csv` (`out/<experiment>/*.svg`, `out/<experiment>/summary.csv`) of a
/// report written by [`write_report`] (whose `summary` it takes) into `dest` (`dest/REPORT.md`,
/// `dest/ABLATIONS.md`, `dest/<experiment>/…`). The reports' links are relative, so they hold in
/// the copy too. A report of the default tree alone leaves an ablation report already in `dest`
/// as it is, so the two can be published from separate runs.
pub fn publish(out: &Path, summary: &ReportSummary, dest: &Path) -> Result<(), PaperError> {
    let copy = |from: &Path, to: &Path| -> Result<(), PaperError> {
        let bytes = fs::read(from)
            .map_err(|e| PaperError::failed(format!("cannot read {}: {e}", from.display())))?;
        write_atomic(to, bytes)
    };
    copy(&summary.report, &dest.join("REPORT.md"))?;
    if let Some(ablation_report) = &summary.ablation_report {
        copy(ablation_report, &dest.join(ablations::REPORT))?;
    }
    // Each experiment's figures and summary, and the figures of the `ernst-car` experiments
    // together.
    let group = ERNST_CAR_GROUP.to_owned();
    for experiment in summary.experiments.iter().chain([&group]) {
        let dir = out.join(experiment);
        let Ok(entries) = fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries
            .filter_map(|entry| entry.ok().map(|entry| entry.path()))
            .filter(|path| {
                path.extension().is_some_and(|ext| ext == "svg")
                    || path.file_name().is_some_and(|name| name == "summary.csv")
            })
            .collect();
        files.sort();
        for file in files {
            if let Some(name) = file.file_name() {
                copy(&file, &dest.join(experiment).join(name))?;
            }
        }
    }
    Ok(())
}

/// Writes `bytes` atomically (the reproduction's own writer: temporary file, fsync, rename),
/// creating its directory first.
fn write_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), PaperError> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir)
            .map_err(|e| PaperError::failed(format!("cannot write {}: {e}", dir.display())))?;
    }
    store::write_atomic(path, bytes.as_ref()).map_err(PaperError::Failed)
}
