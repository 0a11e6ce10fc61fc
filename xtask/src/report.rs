//! `cargo xtask report`: the arguments, then `fqi_paper::report::write_report` (model.md §7),
//! and one line per claim on standard output.

use std::path::PathBuf;

use fqi_paper::PaperError;
use fqi_paper::report::{QUICK_NOTICE, ReportSummary, publish, write_report};

/// Arguments of `cargo xtask report`.
#[derive(Debug, clap::Args)]
pub(crate) struct ReportArgs {
    /// The output directory of a reproduction: reads DIR/results/, writes DIR/REPORT.md,
    /// DIR/EXPERIMENT/summary.csv and the figures (default: target/reproduce in the workspace,
    /// as for `reproduce`, from any directory).
    #[arg(long, value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Also copy REPORT.md, ABLATIONS.md, every figure and each experiment's summary.csv into
    /// DIR/figures/ (for `docs/`: `--publish docs`), so that a recorded reproduction in the
    /// documentation is the report's own output.
    #[arg(long, value_name = "DIR")]
    pub(crate) publish: Option<PathBuf>,
}

/// Runs `cargo xtask report`: writes the report and prints one line per claim.
///
/// # Errors
/// As `fqi_paper::report::write_report`.
pub(crate) fn run(args: &ReportArgs) -> Result<(), PaperError> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::reproduce::default_out("reproduce"));
    let summary = write_report(&out)?;
    if let Some(docs) = &args.publish {
        publish(&out, &summary, &docs.join("figures"))?;
    }
    print_summary(&summary);
    Ok(())
}

/// Prints what the report read and concluded: the profile notes, the files, every claim's
/// verdict and, with readings, each claim's kind over them.
#[allow(clippy::print_stdout)]
pub(crate) fn print_summary(summary: &ReportSummary) {
    let verdicts: Vec<String> = summary
        .claims
        .iter()
        .map(|(id, verdict)| format!("{id} {verdict}"))
        .collect();
    if !summary.quick.is_empty() {
        println!("{QUICK_NOTICE} ({})", summary.quick.join(", "));
    }
    if !summary.custom.is_empty() {
        println!(
            "not a paper preset, so no claim judges it: {}",
            summary.custom.join(", ")
        );
    }
    println!(
        "read {} run files ({}); wrote {}\nclaims: {}",
        summary.runs,
        if summary.experiments.is_empty() {
            "no experiments".to_owned()
        } else {
            summary.experiments.join(", ")
        },
        summary.report.display(),
        verdicts.join(", ")
    );
    if let Some(path) = &summary.ablation_report {
        println!("the readings' report: {}", path.display());
    }
    if let Some(kinds) = &summary.ablations {
        let kinds: Vec<String> = kinds.iter().map(|(id, k)| format!("{id} {k}")).collect();
        println!("over the readings (ablations): {}", kinds.join(", "));
    }
}
