//! Criterion's measurement of the bench thread's CPU time, shared by the kernels and
//! skeleton benches (`QUATLANES_BENCH_CPU_TIME=1` selects it in both), and the `main` that
//! chooses it.

use criterion::Throughput;
use criterion::measurement::{Measurement, ValueFormatter};

/// Criterion's measurement of this thread's CPU time instead of wall time (set
/// `QUATLANES_BENCH_CPU_TIME=1`): on a machine shared with other jobs, the time this thread
/// was scheduled out is not counted. Read from `/proc/thread-self/schedstat` (Linux), which
/// the kernel updates at every scheduler tick (a few ms), so it needs samples of tens of ms
/// or more (the default timings give that); caches still suffer from the other jobs.
pub struct CpuTime;

fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        cpu_ns().saturating_sub(start)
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
        &CpuFormatter
    }
}

struct CpuFormatter;

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = match ns {
            x if x < 1e3 => (1.0, "ns cpu"),
            x if x < 1e6 => (1e-3, "µs cpu"),
            x if x < 1e9 => (1e-6, "ms cpu"),
            _ => (1e-9, "s cpu"),
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }
    fn scale_throughputs(&self, ns: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match *t {
            Throughput::Elements(e) | Throughput::ElementsAndBytes { elements: e, .. } => e,
            Throughput::Bytes(b) | Throughput::BytesDecimal(b) => b,
            Throughput::Bits(b) => b,
        } as f64;
        let _ = ns;
        // Nanoseconds of CPU per element: the unit the targets use.
        values.iter_mut().for_each(|v| *v /= n);
        "ns cpu/elem"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// The bench's `main` over `targets`, each a function of `&mut Criterion<M>` for any
/// measurement `M`: wall time, or this thread's CPU time ([`CpuTime`], in scope where this is
/// called) with `QUATLANES_BENCH_CPU_TIME=1`, each configured by `config(measurement)`.
macro_rules! wall_or_cpu_time_main {
    ($config:path; $($target:path),+ $(,)?) => {
        criterion::criterion_group! {
            name = wall;
            config = $config(criterion::measurement::WallTime);
            targets = $($target),+
        }
        criterion::criterion_group! {
            name = cpu;
            config = $config(CpuTime);
            targets = $($target),+
        }
        fn main() {
            if std::env::var_os("QUATLANES_BENCH_CPU_TIME").is_some() {
                cpu();
            } else {
                wall();
            }
            criterion::Criterion::default().configure_from_args().final_summary();
        }
    };
}
