//! Progress of a reproduction on standard error: a bar with an ETA on a terminal (indicatif),
//! one plain line per finished run otherwise (logs, CI, batch schedulers):
//!
//! ```text
//! [12/200] mc-50 cmac run 3 done in 0.8 s
//! ```

use std::io::IsTerminal as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// Where progress goes.
#[derive(Debug)]
pub(crate) enum Progress {
    /// A bar with counts, elapsed time and ETA.
    Bar(ProgressBar),
    /// Plain lines, counted.
    Lines {
        /// Runs to compute.
        total: usize,
        /// Runs finished so far.
        done: AtomicUsize,
    },
}

impl Progress {
    /// A bar if standard error is a terminal, plain lines otherwise.
    pub(crate) fn new(total: usize) -> Self {
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total as u64);
            let style = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta} {msg}",
            )
            .map(|s| s.progress_chars("=> "))
            .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.enable_steady_tick(Duration::from_millis(500));
            Progress::Bar(bar)
        } else {
            Progress::Lines {
                total,
                done: AtomicUsize::new(0),
            }
        }
    }

    /// A note above the bar, or a plain line.
    pub(crate) fn note(&self, text: &str) {
        match self {
            Progress::Bar(bar) => bar.println(text),
            Progress::Lines { .. } => super::note(text),
        }
    }

    /// Records one finished run.
    pub(crate) fn finished(&self, name: &str, seconds: f64) {
        match self {
            Progress::Bar(bar) => {
                bar.set_message(format!("last: {name}"));
                bar.inc(1);
            }
            Progress::Lines { total, done } => {
                let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                super::note(&format!("[{k}/{total}] {name} done in {seconds:.1} s"));
            }
        }
    }

    /// Ends the bar (plain lines need nothing).
    pub(crate) fn finish(&self) {
        if let Progress::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }
}
