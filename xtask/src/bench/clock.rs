//! The clock of `cargo xtask bench`: the calling thread's CPU time (`sum_exec_runtime` of
//! `/proc/thread-self/schedstat`, ns; wall time where that does not count), and the repetition
//! scheme. The kernel updates that counter at scheduler ticks and context switches, so
//! [`Clock::time`] starts and ends on a tick (it spins until the counter moves) and subtracts the
//! final spin: a measurement's error is a few µs, not a tick.

use std::time::{Duration, Instant};

/// Where the time comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Source {
    /// The thread's CPU time (`/proc/thread-self/schedstat`, where it reads and counts).
    ThreadCpu,
    /// Wall time (`schedstat` is missing or does not count: not Linux, or a kernel without
    /// schedstats).
    Wall,
}

impl Source {
    /// The name written in the JSON and the table.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::ThreadCpu => "thread-cpu-time (/proc/thread-self/schedstat)",
            Self::Wall => "wall-time (schedstat missing or not counting)",
        }
    }
}

/// The thread's CPU time, tick-synchronised (see the module docs).
#[derive(Debug)]
pub(crate) struct Clock {
    source: Source,
}

/// How long [`Clock::time`] waits for a tick before it takes the counter as it is (a kernel
/// without periodic ticks on a busy core would otherwise spin forever).
const MAX_SPIN: Duration = Duration::from_millis(25);

/// The most CPU time the final spin of [`Clock::time`] can take: one tick (HZ ≥ 100); a preempted
/// spin takes more wall time than that, which must not be subtracted from `f`'s time.
const MAX_TICK_NS: f64 = 10e6;

impl Clock {
    /// The thread CPU clock where `/proc/thread-self/schedstat` reads and counts (a kernel
    /// without schedstats writes zeros), else wall time.
    pub(crate) fn new() -> Self {
        let counts = read_schedstat().is_some_and(|first| {
            let start = Instant::now();
            while start.elapsed() < MAX_SPIN {
                if read_schedstat().is_some_and(|now| now != first) {
                    return true;
                }
            }
            false
        });
        let source = if counts {
            Source::ThreadCpu
        } else {
            Source::Wall
        };
        Self { source }
    }

    /// Where the time comes from.
    pub(crate) fn source(&self) -> Source {
        self.source
    }

    /// Runs `f` once and returns the ns it took.
    pub(crate) fn time(&self, f: impl FnOnce()) -> f64 {
        match self.source {
            Source::Wall => {
                let start = Instant::now();
                f();
                start.elapsed().as_nanos() as f64
            }
            Source::ThreadCpu => {
                let (cpu0, _) = next_tick();
                f();
                let done = Instant::now();
                let (cpu1, ticked) = next_tick();
                let spun = ticked.duration_since(done).as_nanos() as f64;
                without_spin(cpu1.saturating_sub(cpu0) as f64, spun)
            }
        }
    }
}

/// The CPU time of the timed call: the counter's `total` (the call and the final spin) less the
/// spin's CPU time, which is its wall time `spun` but at most one tick (a preempted spin took
/// more wall than CPU time); never below 0.
fn without_spin(total: f64, spun: f64) -> f64 {
    let spun = spun.min(MAX_TICK_NS);
    if spun < total { total - spun } else { total }
}

/// The thread's `sum_exec_runtime` in ns, if the file reads.
fn read_schedstat() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Spins until the counter moves (a tick or a context switch brought it up to date), and returns
/// the new value and the instant it was seen.
fn next_tick() -> (u64, Instant) {
    let start = Instant::now();
    let first = read_schedstat().unwrap_or(0);
    loop {
        let now = read_schedstat().unwrap_or(0);
        let at = Instant::now();
        if now != first || at.duration_since(start) > MAX_SPIN {
            return (now, at);
        }
    }
}

/// How many repetitions, and how long each at least.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plan {
    /// Repetitions of each measurement; the figure is their median.
    pub(crate) repetitions: usize,
    /// The least CPU time of one repetition: a measured operation is run as many times in a row
    /// as it takes to fill it.
    pub(crate) min_repetition: Duration,
}

/// One operation to measure: `f` does `units` units of work (patterns, transitions, steps).
pub(crate) struct Job<'a> {
    /// Units of work per call of `f`.
    pub(crate) units: f64,
    /// The operation.
    pub(crate) f: Box<dyn FnMut() + 'a>,
}

impl<'a> Job<'a> {
    /// A job of `units` units per call.
    pub(crate) fn new(units: usize, f: impl FnMut() + 'a) -> Self {
        Self {
            units: units as f64,
            f: Box::new(f),
        }
    }
}

/// Measures the jobs together and returns each one's median ns per unit: each is called once
/// untimed, once timed to choose how many calls fill a repetition, then the repetitions go
/// round-robin over the jobs, so that a change of load falls on all of them alike.
pub(crate) fn measure(clock: &Clock, plan: Plan, jobs: &mut [Job<'_>]) -> Vec<f64> {
    let min_ns = plan.min_repetition.as_nanos() as f64;
    let calls: Vec<usize> = jobs
        .iter_mut()
        .map(|job| {
            (job.f)();
            let once = clock.time(|| (job.f)()).max(1.0);
            ((min_ns / once).ceil() as usize).max(1)
        })
        .collect();
    let mut samples = vec![Vec::with_capacity(plan.repetitions); jobs.len()];
    for _ in 0..plan.repetitions.max(1) {
        for ((job, &n), s) in jobs.iter_mut().zip(&calls).zip(&mut samples) {
            let ns = clock.time(|| {
                for _ in 0..n {
                    (job.f)();
                }
            });
            s.push(ns / (n as f64 * job.units));
        }
    }
    samples.into_iter().map(median).collect()
}

/// The median (the mean of the two middle values for an even count).
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_preempted_final_spin_takes_away_at_most_one_tick() {
        // A quiet spin: its wall time is its CPU time.
        assert_eq!(without_spin(100e6, 2e6), 98e6);
        // Preempted for 97 ms while it spun: the call's 100 ms must not shrink to 3 ms.
        assert_eq!(without_spin(100e6, 97e6), 90e6);
        // A spin longer than the counter's total leaves the total.
        assert_eq!(without_spin(3e6, 40e6), 3e6);
    }
}
