//! Transition files by extension, and their description (model.md §7): what `cargo xtask
//! transitions inspect|convert` do.
//!
//! `.fqt` is the binary format, `.csv` the text form. A file that does not load gives the
//! loader's typed error as a [`PaperError::Input`] naming the file.

use std::fmt::Write as _;
use std::path::Path;

use fqi_transitions::{FORMAT_VERSION, TransitionSet};

use crate::PaperError;

/// The two forms of a transition file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// The binary `.fqt` format.
    Binary,
    /// The CSV text form.
    Csv,
}

impl Form {
    /// The form of `path`, from its extension.
    ///
    /// # Errors
    /// [`PaperError::Input`] for an extension other than `.fqt` and `.csv`.
    pub fn of(path: &Path) -> Result<Form, PaperError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("fqt") => Ok(Form::Binary),
            Some("csv") => Ok(Form::Csv),
            _ => Err(PaperError::input(format!(
                "{}: the extension should be .fqt (binary) or .csv (text)",
                path.display()
            ))),
        }
    }
}

/// Loads the transition file at `path` in the form its extension names.
///
/// # Errors
/// [`PaperError::Input`] for an unknown extension or a file that does not load.
pub fn load(path: &Path) -> Result<(TransitionSet, Form), PaperError> {
    let form = Form::of(path)?;
    let set = match form {
        Form::Binary => TransitionSet::load(path),
        Form::Csv => TransitionSet::load_csv(path),
    };
    set.map(|s| (s, form))
        .map_err(|e| PaperError::input(format!("{}: {e}", path.display())))
}

/// Writes `set` to `path` (atomically) in the form its extension names.
///
/// # Errors
/// [`PaperError::Input`] for an unknown extension, [`PaperError::Failed`] for a write error.
pub fn save(set: &TransitionSet, path: &Path) -> Result<(), PaperError> {
    let saved = match Form::of(path)? {
        Form::Binary => set.save(path),
        Form::Csv => set.save_csv(path),
    };
    saved.map_err(|e| PaperError::failed(format!("{}: {e}", path.display())))
}

/// The description of `set`, read from `path` in `form`: plant and parameters, dimensions,
/// counts by status, episodes, reward range and metadata, one item a line.
pub fn inspect(path: &Path, set: &TransitionSet, form: Form) -> String {
    let s = set.summary();
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(out, "file: {}", path.display());
    let _ = match form {
        Form::Binary => writeln!(out, "format: fqt version {FORMAT_VERSION}"),
        Form::Csv => writeln!(out, "format: csv"),
    };
    let plant = Some(set.plant()).filter(|p| !p.is_empty());
    let _ = writeln!(out, "plant: {}", plant.unwrap_or("(unknown)"));
    for (name, value) in set.plant_params() {
        let _ = writeln!(out, "  {name} = {value}");
    }
    let _ = writeln!(out, "state dimension: {}", set.state_dim());
    let _ = writeln!(out, "actions: {}", set.n_actions());
    let [continuing, goal, failure] = s.transitions_by_status;
    let _ = writeln!(
        out,
        "transitions: {} (continuing {continuing}, goal {goal}, failure {failure})",
        set.len()
    );
    let _ = writeln!(
        out,
        "episodes: {} (goal {}, failure {}, truncated {}, open {})",
        set.episodes().len(),
        s.episodes_goal,
        s.episodes_failure,
        s.episodes_truncated,
        s.episodes_open
    );
    let _ = match s.reward_range {
        Some((lo, hi)) => writeln!(out, "reward range: [{lo}, {hi}]"),
        None => writeln!(out, "reward range: (no transitions)"),
    };
    if !set.metadata().is_empty() {
        let _ = writeln!(out, "metadata:");
        for (key, value) in set.metadata() {
            let _ = writeln!(out, "  {key} = {}", value.escape_debug());
        }
    }
    out
}
