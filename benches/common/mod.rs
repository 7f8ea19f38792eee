//! Shared set-up for the criterion benchmarks: batch sizes, backend variants, random inputs
//! and the copy floor measured beside every kernel.
#![allow(dead_code)]

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion, Throughput};
use quatlanes::{Backend, Kernels, Mode};
use std::hint::black_box;
use std::time::Duration;

/// Batch sizes: L1-resident, L1-filling, L2-resident, past L2.
pub const SIZES: [usize; 4] = [64, 1024, 4096, 65536];

/// A group with short, fixed timings so that the whole suite runs in minutes.
pub fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_millis(300));
    g.measurement_time(Duration::from_millis(1200));
    g.sample_size(20);
    g
}

/// Every backend this CPU runs, then the dispatched handle, each deterministic.
pub fn variants() -> Vec<(String, Kernels)> {
    let mut v: Vec<(String, Kernels)> = Backend::available()
        .map(|b| (b.name().to_string(), Kernels::with_backend(b).unwrap()))
        .collect();
    v.push(("dispatched".to_string(), Kernels::new()));
    v
}

/// The deterministic variants, plus the dispatched handle in fast mode.
pub fn variants_with_fast() -> Vec<(String, Kernels)> {
    let mut v = variants();
    v.push(("dispatched-fast".to_string(), Kernels::new().mode(Mode::Fast)));
    v
}

/// Runs `f` for every variant at batch size `n`, reporting elements per second.
pub fn bench_variants(
    g: &mut BenchmarkGroup<'_, WallTime>,
    n: usize,
    variants: &[(String, Kernels)],
    mut f: impl FnMut(Kernels),
) {
    g.throughput(Throughput::Elements(n as u64));
    for (label, k) in variants {
        g.bench_function(BenchmarkId::new(label.as_str(), n), |b| b.iter(|| f(black_box(*k))));
    }
}

/// A plain copy of `bytes_per_element · n` bytes: the memory floor a kernel with that much
/// traffic cannot beat (half read, half written, like a kernel's inputs and outputs).
pub fn bench_copy_floor(
    g: &mut BenchmarkGroup<'_, WallTime>,
    n: usize,
    read: usize,
    written: usize,
) {
    let src = vec![1.0f32; n * read / 4];
    let mut dst = vec![0.0f32; n * written / 4];
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function(BenchmarkId::new("copy-floor", n), |b| {
        b.iter(|| {
            let s = black_box(&src);
            // Read everything, write everything: the same traffic as the kernel.
            let mut acc = 0.0f32;
            for chunk in s.chunks_exact(16) {
                acc += chunk[0];
            }
            let fill = dst.len().min(s.len());
            dst[..fill].copy_from_slice(&s[..fill]);
            dst[fill..].fill(acc);
            black_box(&mut dst);
        })
    });
}

/// A small deterministic generator (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * ((self.next_u64() >> 40) as f32 / (1u64 << 24) as f32)
    }
    /// A unit quaternion `[x, y, z, w]`.
    pub fn unit_quat(&mut self) -> [f32; 4] {
        loop {
            let q = [0; 4].map(|_| self.uniform(-1.0, 1.0));
            let n2: f32 = q.iter().map(|c| c * c).sum();
            if n2 > 1e-3 && n2 <= 1.0 {
                let n = n2.sqrt();
                return q.map(|c| c / n);
            }
        }
    }
    pub fn unit_quats(&mut self, n: usize) -> Vec<[f32; 4]> {
        (0..n).map(|_| self.unit_quat()).collect()
    }
    pub fn vec3s(&mut self, n: usize, lo: f32, hi: f32) -> Vec<[f32; 3]> {
        (0..n).map(|_| [0; 3].map(|_| self.uniform(lo, hi))).collect()
    }
}
