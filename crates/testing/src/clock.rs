//! A criterion measurement on the benchmark thread's own CPU time.

use criterion::Throughput;
use criterion::measurement::{Measurement, ValueFormatter};

/// CPU time of the calling thread in ns (`/proc/thread-self/schedstat`), or wall time since the
/// measurement was made where that file is missing.
///
/// A benchmark machine often runs other work at the same time; wall time would count the time
/// the thread waits for a core. Times print in ms, throughputs as ns per element.
#[derive(Debug)]
pub struct ThreadCpuTime {
    schedstat: bool,
    origin: std::time::Instant,
}

impl ThreadCpuTime {
    /// The measurement, on schedstat if this system has it.
    pub fn new() -> Self {
        ThreadCpuTime {
            schedstat: read_schedstat().is_some(),
            origin: std::time::Instant::now(),
        }
    }

    fn now(&self) -> u64 {
        if self.schedstat {
            read_schedstat().unwrap_or(0)
        } else {
            self.origin.elapsed().as_nanos() as u64
        }
    }
}

impl Default for ThreadCpuTime {
    fn default() -> Self {
        Self::new()
    }
}

fn read_schedstat() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        self.now()
    }
    fn end(&self, start: u64) -> u64 {
        self.now().saturating_sub(start)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

/// Times in ms; throughputs as ns per element.
struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, _typical: f64, values: &mut [f64]) -> &'static str {
        values.iter_mut().for_each(|v| *v /= 1e6);
        "ms (cpu)"
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        let n = match *throughput {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => {
                n as f64
            }
        };
        // `values` are times per iteration in ns; one iteration handles n elements.
        values.iter_mut().for_each(|v| *v /= n);
        "ns/elem"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}
