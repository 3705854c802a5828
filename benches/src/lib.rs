//! Criterion benchmarks of antcov live in `benches/`.
//!
//! This library holds what several benches share: [`ThreadCpuTime`], a criterion
//! measurement of the benchmark thread's CPU time (set `ANTCOV_BENCH_CPU_TIME=1`), for a
//! machine whose other jobs make wall-clock figures measure their load.

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

use criterion::Throughput;
use criterion::measurement::{Measurement, ValueFormatter};

/// CPU time of the benchmark thread, in nanoseconds.
pub struct ThreadCpuTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = cpu_time::ThreadTime;
    type Value = u64;

    fn start(&self) -> Self::Intermediate {
        cpu_time::ThreadTime::now()
    }

    fn end(&self, start: Self::Intermediate) -> u64 {
        u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuNanos
    }
}

/// Formats CPU nanoseconds like criterion's wall-clock times, marked as CPU time.
pub struct CpuNanos;

impl ValueFormatter for CpuNanos {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns (cpu)")
        } else if typical < 1e6 {
            (1e-3, "µs (cpu)")
        } else if typical < 1e9 {
            (1e-6, "ms (cpu)")
        } else {
            (1e-9, "s (cpu)")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }

    fn scale_throughputs(
        &self,
        typical: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        let per_iteration = match *throughput {
            Throughput::Elements(n) | Throughput::ElementsAndBytes { elements: n, .. } => n,
            Throughput::Bytes(n) | Throughput::BytesDecimal(n) | Throughput::Bits(n) => n,
        } as f64;
        // Values are CPU nanoseconds per iteration: turn them into elements per second.
        let rate = |ns: f64| per_iteration * 1e9 / ns;
        let (factor, unit) = if rate(typical) >= 1e9 {
            (1e-9, "Gelem/cpu-s")
        } else if rate(typical) >= 1e6 {
            (1e-6, "Melem/cpu-s")
        } else {
            (1e-3, "Kelem/cpu-s")
        };
        values.iter_mut().for_each(|v| *v = rate(*v) * factor);
        unit
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// A criterion group `pub fn $name()` whose benchmarks are all in the generic `fn
/// $all<M: Measurement>(c: &mut Criterion<M>)`: wall-clock time, or the thread's CPU time
/// when `ANTCOV_BENCH_CPU_TIME` is set.
#[macro_export]
macro_rules! group_with_cpu_time_option {
    ($name:ident, $all:ident) => {
        /// Runs this module's benchmarks.
        pub fn $name() {
            if std::env::var_os("ANTCOV_BENCH_CPU_TIME").is_some() {
                let mut c = criterion::Criterion::default()
                    .with_measurement($crate::ThreadCpuTime)
                    .configure_from_args();
                $all(&mut c);
            } else {
                let mut c = criterion::Criterion::default().configure_from_args();
                $all(&mut c);
            }
        }
    };
}
