//! The output layout of SPEC §7 and its files: atomic writes and the resume check.
//!
//! `OUT/results/<experiment>/<learner>/run-<k>.json` holds one run's result (pretty JSON, the
//! fields in the result type's order), and with `--save-transitions` its final transition set is
//! `run-<k>.fqt` beside it. Every file is written to a temporary file in the same directory
//! (`.run-<k>.json.<pid>.<n>.tmp`), flushed to disk, renamed over its final name, and then the
//! directory is flushed: a reader sees the old file or the whole new one, never part of one. A
//! killed process may leave a temporary file behind; it is never read (its name is not
//! `run-<k>.json`) and is not deleted either, since another shard writing to the same directory
//! over a shared file system may own it.

use std::fs;
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// What the scheduler needs to know about a result: the fields it checks on resume, and the one
/// it rewrites for each experiment that shares a run.
pub(crate) trait RunRecord: Serialize + DeserializeOwned + Send {
    /// The experiment id recorded in the file.
    fn experiment(&self) -> &str;
    /// Records `id` as the experiment.
    fn set_experiment(&mut self, id: &str);
    /// The learner name recorded in the file.
    fn learner(&self) -> &str;
    /// The run index recorded in the file.
    fn run(&self) -> u32;
    /// The hash of the run configuration recorded in the file.
    fn config_hash(&self) -> &str;
}

/// The paths under an output directory.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    out: PathBuf,
}

impl Layout {
    /// The layout under `out`.
    pub(crate) fn new(out: impl Into<PathBuf>) -> Self {
        Layout { out: out.into() }
    }

    /// `OUT/results`.
    pub(crate) fn results(&self) -> PathBuf {
        self.out.join("results")
    }

    /// `OUT/results/<experiment>/<learner>`.
    pub(crate) fn learner_dir(&self, experiment: &str, learner: &str) -> PathBuf {
        self.results().join(experiment).join(learner)
    }

    /// `OUT/results/<experiment>/<learner>/run-<k>.json`.
    pub(crate) fn result_path(&self, experiment: &str, learner: &str, run: u32) -> PathBuf {
        self.learner_dir(experiment, learner)
            .join(format!("run-{run}.json"))
    }

    /// `OUT/results/<experiment>/<learner>/run-<k>.fqt`.
    pub(crate) fn transitions_path(&self, experiment: &str, learner: &str, run: u32) -> PathBuf {
        self.learner_dir(experiment, learner)
            .join(format!("run-{run}.fqt"))
    }
}

/// The bytes of a result file: pretty JSON and a final newline.
pub(crate) fn to_bytes<R: RunRecord>(record: &R) -> Result<Vec<u8>, String> {
    let mut bytes = serde_json::to_vec_pretty(record).map_err(|e| e.to_string())?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// Reads the result at `path` if it is a complete result of this run: it parses, and its
/// experiment, learner, run and `config_hash` are the expected ones. A missing, partial or
/// corrupt file, or a result of another configuration, gives `None` (and is recomputed).
pub(crate) fn load_complete<R: RunRecord>(
    path: &Path,
    experiment: &str,
    learner: &str,
    run: u32,
    config_hash: &str,
) -> Option<R> {
    let bytes = fs::read(path).ok()?;
    let record: R = serde_json::from_slice(&bytes).ok()?;
    (record.experiment() == experiment
        && record.learner() == learner
        && record.run() == run
        && record.config_hash() == config_hash)
        .then_some(record)
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary path beside `path`, unique within this process and across processes.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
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
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let temp = temp_path(path);
    let result = write_then_rename(&temp, path, bytes);
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result.map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn write_then_rename(temp: &Path, path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(temp)?;
    file.write_all(bytes)?;
    file.sync_all()?;
    drop(file);
    fs::rename(temp, path)?;
    sync_dir(path.parent().unwrap_or(Path::new(".")))
}

/// Flushes a directory's entries (the rename) to disk.
fn sync_dir(dir: &Path) -> io::Result<()> {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    fs::File::open(dir)?.sync_all()
}

/// Creates `dir` (and its parents) and proves that a file can be written in it, so that an
/// unwritable output directory is reported before any computation.
///
/// # Errors
/// A message naming the directory and the I/O error.
pub(crate) fn ensure_writable(dir: &Path) -> Result<(), String> {
    fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create the output directory {}: {e}", dir.display()))?;
    let probe = temp_path(&dir.join("write-probe"));
    let written = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .and_then(|mut f| {
            f.write_all(b"probe")?;
            f.sync_all()
        });
    let _ = fs::remove_file(&probe);
    written.map_err(|e| {
        format!(
            "cannot write in the output directory {}: {e}",
            dir.display()
        )
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use serde::Deserialize;

    /// A stand-in result with the fields the scheduler reads.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(crate) struct Fake {
        pub(crate) experiment: String,
        pub(crate) learner: String,
        pub(crate) run: u32,
        pub(crate) config_hash: String,
        pub(crate) value: f64,
        pub(crate) wall_seconds: f64,
    }

    impl RunRecord for Fake {
        fn experiment(&self) -> &str {
            &self.experiment
        }
        fn set_experiment(&mut self, id: &str) {
            id.clone_into(&mut self.experiment);
        }
        fn learner(&self) -> &str {
            &self.learner
        }
        fn run(&self) -> u32 {
            self.run
        }
        fn config_hash(&self) -> &str {
            &self.config_hash
        }
    }

    pub(crate) fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join(format!("xtask-store-{}", std::process::id()))
            .join(name);
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn fake() -> Fake {
        Fake {
            experiment: "mc-50".into(),
            learner: "cmac".into(),
            run: 3,
            config_hash: "00ff".into(),
            value: 0.1 + 0.2,
            wall_seconds: 1.5,
        }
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
        let path = dir.join("run-3.json");
        write_atomic(&path, &to_bytes(&fake()).unwrap()).unwrap();
        let back: Fake = load_complete(&path, "mc-50", "cmac", 3, "00ff").unwrap();
        assert_eq!(back.value.to_bits(), (0.1f64 + 0.2).to_bits());
        // No temporary file is left behind.
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["run-3.json"]);
    }

    #[track_caller]
    fn check_rejected(bytes: &[u8], key: (&str, &str, u32, &str)) {
        let dir = scratch("rejected");
        let path = dir.join("run-3.json");
        fs::write(&path, bytes).unwrap();
        assert!(load_complete::<Fake>(&path, key.0, key.1, key.2, key.3).is_none());
    }

    #[test]
    fn partial_corrupt_or_foreign_results_are_not_complete() {
        let good = to_bytes(&fake()).unwrap();
        let key = ("mc-50", "cmac", 3, "00ff");
        for cut in [0, 1, good.len() / 2, good.len() - 3] {
            check_rejected(&good[..cut], key);
        }
        let mut flipped = good.clone();
        flipped[good.len() / 3] ^= 0x5a;
        check_rejected(&flipped, key);
        check_rejected(&good, ("mc-50", "cmac", 3, "00fe"));
        check_rejected(&good, ("mc-150", "cmac", 3, "00ff"));
        check_rejected(&good, ("mc-50", "acmac", 3, "00ff"));
        check_rejected(&good, ("mc-50", "cmac", 4, "00ff"));
        let missing = scratch("missing").join("run-0.json");
        assert!(load_complete::<Fake>(&missing, "mc-50", "cmac", 3, "00ff").is_none());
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
