//! Running jobs: complete results are skipped, shared ones copied, the rest computed on a rayon pool
//! of `--jobs` threads, each result written atomically as it finishes. Results do not depend on the
//! thread count or the order of completion. After the first error no new job starts, running jobs
//! finish and write, and no file written is removed.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use fqi::{RunData, RunResult};

use super::Options;
use super::plan::Job;
use super::progress::Progress;
use super::store::{self, Layout};
use crate::PaperError;

/// What [`execute`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Outcome {
    /// Jobs computed.
    pub(crate) computed: usize,
    /// Jobs whose results were all present and complete.
    pub(crate) reused: usize,
    /// Jobs shared by several experiments whose result was present for one of them and copied
    /// to the others without computing.
    pub(crate) copied: usize,
}

/// The state of one job before running.
enum Status {
    /// Complete for every experiment.
    Complete,
    /// Complete for the experiment `from` and missing for others.
    Copy { from: usize, record: Box<RunResult> },
    /// To compute.
    Compute,
}

fn status_of<C>(job: &Job<C>, layout: &Layout, options: &Options) -> Status {
    if options.fresh {
        return Status::Compute;
    }
    let mut found: Option<(usize, RunResult)> = None;
    let mut all = true;
    for (i, target) in job.experiments.iter().enumerate() {
        let (tree, experiment) = (layout.tree(&target.tree), &target.experiment);
        let path = tree.result_path(experiment, &job.learner, job.run);
        let record =
            store::load_complete(&path, experiment, &job.learner, job.run, &job.config_hash);
        let transitions_ok = !options.save_transitions
            || tree
                .transitions_path(experiment, &job.learner, job.run)
                .is_file();
        match record {
            Some(record) if transitions_ok => {
                if found.is_none() {
                    found = Some((i, record));
                }
            }
            _ => all = false,
        }
    }
    match (all, found) {
        (true, _) => Status::Complete,
        (false, Some((from, record))) => Status::Copy {
            from,
            record: Box::new(record),
        },
        (false, None) => Status::Compute,
    }
}

/// Writes `record` (and its transitions) for every experiment of `job` except `skip`.
fn write_all<C>(
    job: &Job<C>,
    layout: &Layout,
    mut record: RunResult,
    transitions: Option<&[u8]>,
    skip: Option<usize>,
) -> Result<(), String> {
    for (i, target) in job.experiments.iter().enumerate() {
        if Some(i) == skip {
            continue;
        }
        let (tree, experiment) = (layout.tree(&target.tree), &target.experiment);
        if let Some(bytes) = transitions {
            store::write_atomic(
                &tree.transitions_path(experiment, &job.learner, job.run),
                bytes,
            )?;
        }
        record.experiment.clone_from(experiment);
        let bytes = store::to_bytes(&record)
            .map_err(|e| format!("cannot encode the result of {}: {e}", job.name()))?;
        store::write_atomic(&tree.result_path(experiment, &job.learner, job.run), &bytes)?;
    }
    Ok(())
}

/// Refuses, unless `--fresh`, to replace a complete result of another configuration: a result
/// tree holds one configuration per run, so that a quick or otherwise changed run never mixes
/// silently with (or overwrites) the results of another one.
fn refuse_foreign<C>(
    jobs: &[Job<C>],
    layout: &Layout,
    options: &Options,
) -> Result<(), PaperError> {
    if options.fresh {
        return Ok(());
    }
    let mut foreign = Vec::new();
    for job in jobs {
        for target in &job.experiments {
            let (tree, experiment) = (layout.tree(&target.tree), &target.experiment);
            let path = tree.result_path(experiment, &job.learner, job.run);
            if let Some(r) = store::load_run(&path, experiment, &job.learner, job.run)
                .filter(|r| r.config_hash != job.config_hash)
            {
                foreign.push((path, r.config_hash, &job.config_hash));
            }
        }
    }
    let Some((path, theirs, ours)) = foreign.first() else {
        return Ok(());
    };
    Err(PaperError::input(format!(
        "{} complete result{} in {} {} computed with another configuration (e.g. {}: config_hash \
         {theirs}, this run's {ours}); nothing was changed. Pass --fresh to replace {}, or --out \
         DIR to write elsewhere",
        foreign.len(),
        if foreign.len() == 1 { "" } else { "s" },
        layout.results().display(),
        if foreign.len() == 1 { "was" } else { "were" },
        path.display(),
        if foreign.len() == 1 { "it" } else { "them" },
    )))
}

/// Runs `jobs` with `options` (its `out` and `shard` are the caller's): skips complete ones,
/// copies shared ones, computes the rest with `compute` (the result's experiment is rewritten for
/// each experiment of the job; its final transition set is stored with `--save-transitions`).
///
/// # Errors
/// [`PaperError::Input`] (before anything is written) when a complete result of another configuration
/// is in the way and `--fresh` is not given; [`PaperError::Failed`] when the output directory cannot be
/// written (before anything is computed), a result cannot be written, or `compute` fails or
/// panics; the message names the path or run.
pub(crate) fn execute<C, F>(
    jobs: &[Job<C>],
    layout: &Layout,
    options: &Options,
    compute: F,
) -> Result<Outcome, PaperError>
where
    C: Sync,
    F: Fn(&Job<C>) -> Result<RunData, String> + Sync,
{
    let fail = |message: String| PaperError::Failed(message);
    refuse_foreign(jobs, layout, options)?;
    // An unwritable output directory is found before any run is computed.
    store::ensure_writable(&layout.results()).map_err(fail)?;
    for job in jobs {
        for target in &job.experiments {
            store::ensure_writable(
                &layout
                    .tree(&target.tree)
                    .learner_dir(&target.experiment, &job.learner),
            )
            .map_err(fail)?;
        }
    }

    let mut outcome = Outcome::default();
    let mut todo: Vec<&Job<C>> = Vec::new();
    for job in jobs {
        match status_of(job, layout, options) {
            Status::Complete => outcome.reused += 1,
            Status::Copy { from, record } => {
                let target = &job.experiments[from];
                let path = layout.tree(&target.tree).transitions_path(
                    &target.experiment,
                    &job.learner,
                    job.run,
                );
                let transitions = options
                    .save_transitions
                    .then(|| std::fs::read(&path))
                    .transpose()
                    .map_err(|e| fail(format!("cannot read {}: {e}", path.display())))?;
                write_all(job, layout, *record, transitions.as_deref(), Some(from))
                    .map_err(fail)?;
                outcome.copied += 1;
            }
            Status::Compute => todo.push(job),
        }
    }

    let progress = Progress::new(todo.len());
    if outcome.reused + outcome.copied > 0 {
        progress.note(&format!(
            "{} of {} runs already complete ({} copied from an experiment that shares them); {} to compute",
            outcome.reused + outcome.copied,
            jobs.len(),
            outcome.copied,
            todo.len()
        ));
    }

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads)
        .build()
        .map_err(|e| fail(format!("cannot start {} threads: {e}", options.threads)))?;
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let computed = AtomicUsize::new(0);
    let first_error: Mutex<Option<String>> = Mutex::new(None);
    let worker = || {
        while !stop.load(Ordering::SeqCst) {
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some(&job) = todo.get(i) else { break };
            let started = Instant::now();
            let result = catch_unwind(AssertUnwindSafe(|| compute(job)))
                .unwrap_or_else(|_| Err(format!("the run {} panicked", job.name())))
                .and_then(|out| {
                    let transitions = options
                        .save_transitions
                        .then(|| out.transitions.to_bytes())
                        .transpose()
                        .map_err(|e| {
                            format!("cannot encode the transitions of {}: {e}", job.name())
                        })?;
                    write_all(job, layout, out.result, transitions.as_deref(), None)
                });
            match result {
                Ok(()) => {
                    computed.fetch_add(1, Ordering::SeqCst);
                    progress.finished(&job.name(), started.elapsed().as_secs_f64());
                }
                Err(message) => {
                    stop.store(true, Ordering::SeqCst);
                    let mut first = first_error.lock().unwrap_or_else(|p| p.into_inner());
                    first.get_or_insert(message);
                }
            }
        }
    };
    pool.scope(|s| {
        for _ in 0..options.threads.min(todo.len()) {
            s.spawn(|_| worker());
        }
    });
    progress.finish();
    outcome.computed = computed.into_inner();
    if let Some(message) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(fail(format!(
            "{message} ({} runs finished and kept; run again to resume)",
            outcome.computed
        )));
    }
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use std::fs;
    use std::path::{Path, PathBuf};

    use fqi::ValidRunConfig;
    use serde_json::Value;

    use super::super::jobs;
    use super::*;
    use crate::store::{scratch, shared_jobs};

    /// A real run of the job, through `fqi`.
    fn run(job: &Job<ValidRunConfig>) -> Result<RunData, String> {
        jobs::compute(job)
    }

    fn options(threads: usize) -> Options {
        Options {
            out: PathBuf::new(),
            threads,
            shard: None,
            fresh: false,
            save_transitions: false,
        }
    }

    /// Every result file under `dir`, by path, parsed, with `wall_seconds` set to 0 (model.md §9:
    /// identical but for the wall time).
    fn files(dir: &Path) -> Vec<(String, Value)> {
        let mut out = Vec::new();
        for e in ["a", "b"] {
            for l in ["cmac", "acmac", "cmac-reset"] {
                let Ok(entries) = fs::read_dir(dir.join("results").join(e).join(l)) else {
                    continue;
                };
                for entry in entries {
                    let path = entry.unwrap().path();
                    let mut v: Value = serde_json::from_slice(&fs::read(&path).unwrap()).unwrap();
                    v["wall_seconds"] = Value::from(0.0);
                    out.push((
                        format!("{e}/{l}/{}", path.file_name().unwrap().to_string_lossy()),
                        v,
                    ));
                }
            }
        }
        out.sort_by(|a, b| a.0.cmp(&b.0));
        out
    }

    #[test]
    fn shared_runs_are_computed_once_and_written_for_both() {
        let dir = scratch("shared");
        let count = AtomicUsize::new(0);
        let outcome = execute(&shared_jobs(), &Layout::new(&dir), &options(2), |job| {
            count.fetch_add(1, Ordering::SeqCst);
            run(job)
        })
        .unwrap();
        assert_eq!(count.into_inner(), 9);
        assert_eq!(
            outcome,
            Outcome {
                computed: 9,
                reused: 0,
                copied: 0
            }
        );
        let files = files(&dir);
        assert_eq!(files.len(), 12);
        let get = |name: &str| files.iter().find(|f| f.0 == name).unwrap().1.clone();
        let (mut a, mut b) = (get("a/acmac/run-1.json"), get("b/acmac/run-1.json"));
        assert_eq!(
            (&a["experiment"], &b["experiment"]),
            (&"a".into(), &"b".into())
        );
        a["experiment"] = Value::Null;
        b["experiment"] = Value::Null;
        assert_eq!(a, b);
        assert_ne!(get("a/cmac/run-1.json")["config_hash"], a["config_hash"]);
    }

    #[test]
    fn rerun_skips_complete_copies_shared_and_recomputes_damaged() {
        let dir = scratch("resume");
        let layout = Layout::new(&dir);
        execute(&shared_jobs(), &layout, &options(1), run).unwrap();
        let before = files(&dir);
        // A damaged file, a missing file, a result of another configuration, and one missing
        // and one damaged copy of a shared run (the other copy is intact).
        let damaged = layout.result_path("a", "cmac", 0);
        let bytes = fs::read(&damaged).unwrap();
        fs::write(&damaged, &bytes[..bytes.len() / 2]).unwrap();
        fs::remove_file(layout.result_path("b", "cmac-reset", 2)).unwrap();
        let foreign = layout.result_path("a", "cmac", 1);
        let text = fs::read_to_string(&foreign).unwrap();
        let hash = serde_json::from_str::<Value>(&text).unwrap()["config_hash"]
            .as_str()
            .unwrap()
            .to_owned();
        fs::write(&foreign, text.replace(&hash, "0123456789abcdef")).unwrap();
        fs::remove_file(layout.result_path("b", "acmac", 1)).unwrap();
        fs::write(layout.result_path("a", "acmac", 2), b"{").unwrap();
        // The result of another configuration is not replaced without --fresh: nothing is
        // computed or written, and the message names the file.
        let raw = |dir: &Path| -> Vec<(PathBuf, Vec<u8>)> {
            let mut out = Vec::new();
            for e in ["a", "b"] {
                for l in ["cmac", "acmac", "cmac-reset"] {
                    for k in 0..3 {
                        let p = Layout::new(dir).result_path(e, l, k);
                        if let Ok(bytes) = fs::read(&p) {
                            out.push((p, bytes));
                        }
                    }
                }
            }
            out
        };
        let damaged_tree = raw(&dir);
        let refused = execute(&shared_jobs(), &layout, &options(2), |job| {
            let computed: Result<RunData, String> = Err(format!("{} computed", job.name()));
            computed
        })
        .unwrap_err();
        assert!(matches!(refused, PaperError::Input(_)));
        assert!(
            refused.to_string().contains("1 complete result")
                && refused.to_string().contains(&foreign.display().to_string())
                && refused
                    .to_string()
                    .contains("config_hash 0123456789abcdef, this run's"),
            "{}",
            refused.to_string()
        );
        assert_eq!(raw(&dir), damaged_tree);
        // Moved away, it is missing like any other.
        fs::remove_file(&foreign).unwrap();
        let recomputed = Mutex::new(Vec::new());
        let outcome = execute(&shared_jobs(), &layout, &options(2), |job| {
            recomputed.lock().unwrap().push(job.name());
            run(job)
        })
        .unwrap();
        let mut recomputed = recomputed.into_inner().unwrap();
        recomputed.sort();
        assert_eq!(
            recomputed,
            ["a cmac run 0", "a cmac run 1", "b cmac-reset run 2"]
        );
        assert_eq!(
            outcome,
            Outcome {
                computed: 3,
                reused: 4,
                copied: 2
            }
        );
        assert_eq!(files(&dir), before);
    }

    #[test]
    fn fresh_recomputes_everything() {
        let dir = scratch("fresh");
        let layout = Layout::new(&dir);
        execute(&shared_jobs(), &layout, &options(2), run).unwrap();
        let mut o = options(2);
        o.fresh = true;
        let outcome = execute(&shared_jobs(), &layout, &o, run).unwrap();
        assert_eq!(outcome.computed, 9);
    }

    #[test]
    fn thread_count_changes_no_result() {
        let one = scratch("threads-1");
        let three = scratch("threads-3");
        execute(&shared_jobs(), &Layout::new(&one), &options(1), run).unwrap();
        execute(&shared_jobs(), &Layout::new(&three), &options(3), run).unwrap();
        assert_eq!(files(&one), files(&three));
    }

    #[test]
    fn a_failing_run_stops_the_queue_and_keeps_finished_results() {
        // Real runs, with an error and then a panic injected into one run.
        let dir = scratch("failing");
        let layout = Layout::new(&dir);
        let err = execute(&shared_jobs(), &layout, &options(1), |job| {
            if job.learner == "acmac" && job.run == 0 {
                Err("an injected failure".to_owned())
            } else {
                run(job)
            }
        })
        .unwrap_err();
        assert!(matches!(err, PaperError::Failed(_)));
        assert!(
            err.to_string().contains("an injected failure"),
            "{}",
            err.to_string()
        );
        assert!(
            err.to_string().contains("3 runs finished"),
            "{}",
            err.to_string()
        );
        assert_eq!(files(&dir).len(), 3);
        let err = execute(&shared_jobs(), &layout, &options(1), |job| {
            assert!(
                !(job.learner == "acmac" && job.run == 1),
                "an injected panic"
            );
            run(job)
        })
        .unwrap_err();
        assert!(
            err.to_string().contains("a acmac run 1 (also b) panicked"),
            "{}",
            err.to_string()
        );
    }

    #[test]
    fn an_unwritable_output_computes_nothing() {
        let dir = scratch("unwritable");
        fs::write(dir.join("file"), b"x").unwrap();
        let count = AtomicUsize::new(0);
        let err = execute(
            &shared_jobs(),
            &Layout::new(dir.join("file")),
            &options(2),
            |job| {
                count.fetch_add(1, Ordering::SeqCst);
                run(job)
            },
        )
        .unwrap_err();
        assert_eq!(count.into_inner(), 0);
        assert!(
            err.to_string()
                .contains("cannot create the output directory"),
            "{}",
            err.to_string()
        );
    }
}
