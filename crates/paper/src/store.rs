//! The output layout of model.md §7 and its files: atomic writes (a temporary file beside the
//! target, fsync, rename, fsync of the directory; a leftover temporary file is never read nor
//! deleted) and the resume check.

use std::fs;
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use fqi::RunResult;

/// The paths under an output directory.
#[derive(Debug, Clone)]
pub struct Layout {
    out: PathBuf,
}

impl Layout {
    /// The layout under `out`.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Layout { out: out.into() }
    }

    /// The layout of the reproduction tree `tree` (a path relative to `OUT/`; empty: `OUT/`
    /// itself), such as `OUT/ablations/order-shuffled`.
    pub fn tree(&self, tree: &str) -> Layout {
        // `join("")` only adds a trailing separator, which no path below it shows.
        Layout::new(self.out.join(tree))
    }

    /// `OUT/results`.
    pub fn results(&self) -> PathBuf {
        self.out.join("results")
    }

    /// `OUT/results/<experiment>/<learner>`.
    pub fn learner_dir(&self, experiment: &str, learner: &str) -> PathBuf {
        self.results().join(experiment).join(learner)
    }

    /// `OUT/results/<experiment>/<learner>/run-<k>.json`.
    pub fn result_path(&self, experiment: &str, learner: &str, run: u32) -> PathBuf {
        self.learner_dir(experiment, learner)
            .join(format!("run-{run}.json"))
    }

    /// `OUT/results/<experiment>/<learner>/run-<k>.fqt`.
    pub fn transitions_path(&self, experiment: &str, learner: &str, run: u32) -> PathBuf {
        self.learner_dir(experiment, learner)
            .join(format!("run-{run}.fqt"))
    }
}

/// The bytes of a result file: pretty JSON and a final newline.
pub fn to_bytes(record: &RunResult) -> Result<Vec<u8>, String> {
    let mut bytes = serde_json::to_vec_pretty(record).map_err(|e| e.to_string())?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// The result at `path` if it parses and is run `run` of `learner` in `experiment`, of any
/// configuration; `None` for a missing, partial or corrupt file.
pub fn load_run(path: &Path, experiment: &str, learner: &str, run: u32) -> Option<RunResult> {
    let record: RunResult = serde_json::from_slice(&fs::read(path).ok()?).ok()?;
    (record.experiment == experiment && record.learner == learner && record.run == run)
        .then_some(record)
}

/// The result at `path` if it is a complete result of this run: [`load_run`] with the expected
/// `config_hash`. Anything else gives `None` (and is recomputed).
pub fn load_complete(
    path: &Path,
    experiment: &str,
    learner: &str,
    run: u32,
    config_hash: &str,
) -> Option<RunResult> {
    load_run(path, experiment, learner, run).filter(|r| r.config_hash == config_hash)
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary path beside `path`, unique within this process and across processes.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Writes `bytes` to `path` atomically: temporary file in the same directory, `fsync`, rename,
/// `fsync` of the directory. On failure the temporary file is removed and `path` is untouched.
///
/// # Errors
/// The I/O error of the step that failed, with the path in the message.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let temp = temp_path(path);
    let result = write_then_rename(&temp, path, bytes);
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result.map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn write_then_rename(temp: &Path, path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_new(temp, bytes)?;
    fs::rename(temp, path)?;
    // The directory's entries (the rename) flushed to disk.
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    fs::File::open(dir.unwrap_or(Path::new(".")))?.sync_all()
}

/// Writes `bytes` to the new file `path` (an existing one is an error) and flushes it to disk.
fn write_new(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

/// Creates `dir` (and its parents) and proves that a file can be written in it, so that an
/// unwritable output directory is reported before any computation.
///
/// # Errors
/// A message naming the directory and the I/O error.
pub fn ensure_writable(dir: &Path) -> Result<(), String> {
    fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create the output directory {}: {e}", dir.display()))?;
    let probe = temp_path(&dir.join("write-probe"));
    let written = write_new(&probe, b"probe");
    let _ = fs::remove_file(&probe);
    written.map_err(|e| {
        format!(
            "cannot write in the output directory {}: {e}",
            dir.display()
        )
    })
}

/// The test helpers that the scheduler's tests share.
#[cfg(test)]
pub(crate) use tests::{scratch, shared_jobs};

#[cfg(test)]
mod tests {
    use fqi::{
        Experiment, ExperimentConfig, LearnerConfig, LearnerKind, RunResult, ValidRunConfig,
    };

    use super::*;
    use crate::reproduce::jobs as experiments;
    use crate::reproduce::plan::{Job, plan};

    pub(crate) fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join(format!("xtask-store-{}", std::process::id()))
            .join(name);
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A small `mc-50` experiment with id `id`, seed key `key` and `learners`: 3 runs of 3 random
    /// episodes, 3 iterations, 5 test episodes (milliseconds per run).
    pub(crate) fn small(id: &str, key: &str, learners: &[LearnerConfig]) -> Experiment {
        let mut e = ExperimentConfig::mc_50();
        id.clone_into(&mut e.id);
        key.clone_into(&mut e.seed.key);
        e.runs = 3;
        e.fqi.episodes_per_round = 3;
        e.fqi.iterations_per_round = 3;
        e.fqi.eval_every = 2;
        e.fqi.n_eval_episodes = 5;
        e.learners = learners.to_vec();
        e.check().unwrap()
    }

    /// The jobs of two small experiments `a` (CMAC, A-CMAC) and `b` (CMAC with weight reset,
    /// A-CMAC) with the same seed key, so that they share the A-CMAC's 3 runs.
    pub(crate) fn shared_jobs() -> Vec<Job<fqi::ValidRunConfig>> {
        let mut reset = LearnerConfig::paper(LearnerKind::Cmac);
        reset.weight_reset = true;
        let acmac = LearnerConfig::paper(LearnerKind::ACmac);
        let a = small(
            "a",
            "a",
            &[LearnerConfig::paper(LearnerKind::Cmac), acmac.clone()],
        );
        let b = small("b", "a", &[reset, acmac]);
        plan(&experiments::planned(&[a, b]), ValidRunConfig::config_hash)
    }

    /// The result of a real run: `a`'s CMAC run 1.
    fn result() -> RunResult {
        let jobs = shared_jobs();
        let job = jobs.iter().find(|j| j.name() == "a cmac run 1").unwrap();
        experiments::compute(job).unwrap().result
    }

    fn key(r: &RunResult) -> (String, String, u32, String) {
        (
            r.experiment.clone(),
            r.learner.clone(),
            r.run,
            r.config_hash.clone(),
        )
    }

    #[test]
    fn layout_is_spec_7() {
        let layout = Layout::new("/o");
        assert_eq!(
            layout.result_path("mc-50", "aecmac-exact", 12),
            Path::new("/o/results/mc-50/aecmac-exact/run-12.json")
        );
        assert_eq!(
            layout.transitions_path("acrobot", "cmac", 0),
            Path::new("/o/results/acrobot/cmac/run-0.fqt")
        );
    }

    #[test]
    fn atomic_write_then_load_round_trips_floats() {
        let dir = scratch("round-trip");
        let path = dir.join("run-1.json");
        let r = result();
        write_atomic(&path, &to_bytes(&r).unwrap()).unwrap();
        let (e, l, k, h) = key(&r);
        let back: RunResult = load_complete(&path, &e, &l, k, &h).unwrap();
        // Every float comes back bit for bit (non-finite ones as NaN, written null).
        let bits = |r: &RunResult| -> Vec<u64> {
            let mut v: Vec<u64> = r
                .iterations
                .iter()
                .map(|i| i.bellman_residual.to_bits())
                .collect();
            for e in &r.evaluations {
                v.extend(
                    [e.success_rate, e.mean_steps_success, e.mean_steps_capped].map(|x| {
                        if x.is_nan() {
                            f64::NAN.to_bits()
                        } else {
                            x.to_bits()
                        }
                    }),
                );
            }
            v.push(r.wall_seconds.to_bits());
            v
        };
        assert_eq!(bits(&back), bits(&r));
        assert_eq!(back.iterations.len(), 3);
        assert_eq!(to_bytes(&back).unwrap(), to_bytes(&r).unwrap());
        // No temporary file is left behind.
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["run-1.json"]);
    }

    #[track_caller]
    fn check_rejected(bytes: &[u8], key: (&str, &str, u32, &str)) {
        let dir = scratch("rejected");
        let path = dir.join("run-1.json");
        fs::write(&path, bytes).unwrap();
        assert!(load_complete(&path, key.0, key.1, key.2, key.3).is_none());
    }

    #[test]
    fn partial_corrupt_or_foreign_results_are_not_complete() {
        let r = result();
        let good = to_bytes(&r).unwrap();
        let (e, l, k, h) = key(&r);
        let key = (e.as_str(), l.as_str(), k, h.as_str());
        for cut in [0, 1, good.len() / 2, good.len() - 3] {
            check_rejected(&good[..cut], key);
        }
        let mut flipped = good.clone();
        flipped[good.len() / 3] ^= 0x5a;
        check_rejected(&flipped, key);
        check_rejected(&good, (key.0, key.1, key.2, "0000000000000000"));
        check_rejected(&good, ("mc-150", key.1, key.2, key.3));
        check_rejected(&good, (key.0, "acmac", key.2, key.3));
        check_rejected(&good, (key.0, key.1, 4, key.3));
        let missing = scratch("missing").join("run-0.json");
        assert!(load_complete(&missing, key.0, key.1, key.2, key.3).is_none());
    }

    #[test]
    fn unwritable_directories_are_reported_and_leave_files_intact() {
        let dir = scratch("unwritable");
        let file = dir.join("regular");
        fs::write(&file, b"keep").unwrap();
        let err = ensure_writable(&file.join("out")).unwrap_err();
        assert!(err.contains("cannot create the output directory"), "{err}");
        let err = write_atomic(&file.join("run-0.json"), b"x").unwrap_err();
        assert!(err.contains("cannot write"), "{err}");
        assert_eq!(fs::read(&file).unwrap(), b"keep");
        ensure_writable(&dir.join("fresh/deep")).unwrap();
        assert_eq!(fs::read_dir(dir.join("fresh/deep")).unwrap().count(), 0);
    }
}
