//! Cross-architecture determinism: every kernel, every backend this machine runs, on one
//! fixed corpus (finite values, edge values, non-unit and degenerate inputs), hashed into one
//! digest that must equal the committed one. The same test runs on x86-64, on aarch64 (NEON)
//! under qemu and on wasm32 (with and without simd128) in `.ci/run`, so a lock-step game gets
//! the same bits on every machine. When a kernel's documented result changes, regenerate the
//! file (the test prints it whole before it asserts) and check the other architectures:
//!
//! ```text
//! QUATLANES_PRINT_DIGEST=1 cargo test --test suite determinism_digest::every_backend_gives -- \
//!     --nocapture 2>/dev/null | grep -E '^(#|[0-9a-f]{16} )' > tests/data/determinism_digest.txt
//! ```

use crate::common;

use common::catalogue::{EULER_KERNELS, entries, euler_run};
use common::soa::{canonical_bits, every_backend};
use quatlanes::{Backend, EulerOrder, Kernels};

/// The digest of every kernel's output on the corpus, in the deterministic mode.
const EXPECTED: &str = include_str!("data/determinism_digest.txt");

/// The comment that heads the committed file.
const HEADER: &str = "\
# FNV-1a digests of every kernel output on the fixed corpus of tests/determinism_digest.rs,
# deterministic mode; identical on every backend and architecture (checked in .ci/run on
# x86-64, aarch64 under qemu, wasm32 with and without simd128).
";

/// Elements per stream: a few chunks of every lane width and a tail.
const N: usize = 203;

/// The corpus: streams built from exact arithmetic only (no transcendental functions, whose
/// results could differ between platforms' libm), mixing plain values, unit quaternion
/// components, edge cases (0, −0, ±1, tiny, huge, denormal, ±∞, NaN) and near-degenerate
/// values.
fn corpus(stream: usize, n: usize) -> Vec<f32> {
    let mut state = 0x243f_6a88_85a3_08d3u64 ^ (stream as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    let edge = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        1e-30,
        -1e-30,
        1e30,
        f32::MIN_POSITIVE / 4.0,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        0.999_999_9,
        core::f32::consts::PI,
        -core::f32::consts::FRAC_PI_2,
        1e4,
    ];
    (0..n)
        .map(|i| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let r = (state >> 40) as f32 / (1u64 << 24) as f32; // [0, 1), exact
            match i % 23 {
                0 | 11 => edge[(state as usize >> 3) % edge.len()],
                _ => 2.0 * r - 1.0,
            }
        })
        .collect()
}

/// FNV-1a over the canonical bits of every output value.
fn fnv(hash: &mut u64, values: &[f32]) {
    for v in values {
        for b in canonical_bits(*v).to_le_bytes() {
            *hash ^= u64::from(b);
            *hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// One hash per kernel (and Euler convention) for backend `k`.
fn digests(k: Kernels) -> Vec<(String, u64)> {
    let mut out = Vec::new();
    for e in entries() {
        let inputs: Vec<Vec<f32>> = (0..e.inputs).map(|s| corpus(s, N)).collect();
        let refs: Vec<&[f32]> = inputs.iter().map(|v| v.as_slice()).collect();
        let mut outputs = vec![vec![0.0f32; N]; e.outputs];
        (e.run)(k, &refs, &mut outputs).unwrap();
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for o in &outputs {
            fnv(&mut h, o);
        }
        out.push((e.name.to_string(), h));
    }
    for order in EulerOrder::ALL {
        for (which, (name, i, o)) in EULER_KERNELS.iter().enumerate() {
            let inputs: Vec<Vec<f32>> = (0..*i).map(|s| corpus(s + 40, N)).collect();
            let refs: Vec<&[f32]> = inputs.iter().map(|v| v.as_slice()).collect();
            let mut outputs = vec![vec![0.0f32; N]; *o];
            euler_run(which, order, k, &refs, &mut outputs).unwrap();
            let mut h = 0xcbf2_9ce4_8422_2325u64;
            for o in &outputs {
                fnv(&mut h, o);
            }
            out.push((format!("{name} {}", order.scipy_name()), h));
        }
    }
    out
}

fn render(d: &[(String, u64)]) -> String {
    d.iter().map(|(n, h)| format!("{h:016x} {n}\n")).collect()
}

/// The committed file's digest lines (comments dropped).
fn committed() -> Vec<(&'static str, &'static str)> {
    EXPECTED
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_once(' ').unwrap_or((l, "")))
        .collect()
}

#[test]
fn every_backend_gives_the_committed_digest() {
    let scalar = digests(Kernels::with_backend(Backend::Scalar).unwrap());
    if std::env::var_os("QUATLANES_PRINT_DIGEST").is_some() {
        print!("{HEADER}{}", render(&scalar));
    }
    // Every backend against the scalar one, kernel by kernel.
    let mut differ = Vec::new();
    let backends: Vec<Kernels> = every_backend();
    for &k in &backends {
        let d = digests(k);
        assert_eq!(d.len(), scalar.len());
        for ((name, a), (_, b)) in d.iter().zip(&scalar) {
            if a != b {
                differ.push(format!(
                    "{} differs from the scalar backend on {name}",
                    k.backend().name()
                ));
            }
        }
    }
    assert!(differ.is_empty(), "{}", differ.join("\n"));
    // The scalar backend (so every backend) against the digest committed from x86-64: the same
    // bits on every architecture (this test runs on x86-64, aarch64 and wasm32 in CI).
    let want = committed();
    let names: Vec<&str> = want.iter().map(|(_, n)| *n).collect();
    let got_names: Vec<&str> = scalar.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        got_names, names,
        "the kernel list changed: regenerate tests/data/determinism_digest.txt \
         (QUATLANES_PRINT_DIGEST=1 cargo test --test suite determinism_digest:: -- --nocapture)"
    );
    let wrong: Vec<String> = scalar
        .iter()
        .zip(&want)
        .filter(|((_, h), (w, _))| format!("{h:016x}") != *w)
        .map(|((n, h), (w, _))| format!("{n}: {h:016x}, committed {w}"))
        .collect();
    let names: Vec<&str> = backends.iter().map(|k| k.backend().name()).collect();
    eprintln!(
        "{} kernel digests, backends {names:?} identical to scalar; {} of them differ from \
         tests/data/determinism_digest.txt",
        scalar.len(),
        wrong.len()
    );
    assert!(
        wrong.is_empty(),
        "{} of {} digests differ from tests/data/determinism_digest.txt on {} (a kernel's \
         bits changed, or differ on this architecture):\n{}",
        wrong.len(),
        scalar.len(),
        std::env::consts::ARCH,
        wrong.join("\n")
    );
}

/// The digest test compares every backend the machine has: none is missed because detection
/// failed (the CI scripts also probe `Backend::available()` per target).
#[test]
fn every_backend_of_this_machine_is_compared() {
    let got: Vec<Backend> = every_backend().iter().map(|k| k.backend()).collect();
    let mut want = vec![Backend::Scalar];
    #[cfg(target_arch = "x86_64")]
    {
        want.push(Backend::Sse2);
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            want.push(Backend::Avx2);
        }
        if std::is_x86_feature_detected!("avx512f") {
            want.push(Backend::Avx512);
        }
    }
    #[cfg(target_arch = "aarch64")]
    want.push(Backend::Neon);
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    want.push(Backend::Simd128);
    want.sort_by_key(|b| Backend::ALL.iter().position(|a| a == b));
    assert_eq!(got, want);
}
