//! The batched trigonometry (`sin_cos`, `atan2`, `asin`, `acos`: the crate's own polynomials)
//! against `f64` on every backend and in both modes: proptest, special values (signed zeros,
//! ±∞, NaN, |x| just above 1, huge arguments), bit identity over every tail length, accuracy
//! over more than 10⁶ inputs per range, and length mismatches. The polynomials use no FMA or
//! estimates, so every backend in either mode must give the bits of the scalar backend.

use crate::common;

use common::soa::{LENGTHS, Rng, canonical_bits, every_backend_and_mode};
use core::f64::consts::PI;
use proptest::prelude::*;
use quatlanes::{Backend, Error, Kernels};

const SIN_COS_BOUND: f64 = 1.0e-7; // |x| ≤ 8π
const SIN_COS_BOUND_1E5: f64 = 1.5e-7; // |x| ≤ 1e5
const ATAN2_BOUND: f64 = 2.0e-7;
const ASIN_BOUND: f64 = 1.4e-7;
const ACOS_BOUND: f64 = 2.0e-7;

fn scalar() -> Kernels {
    Kernels::with_backend(Backend::Scalar).unwrap()
}

fn run_sin_cos(k: Kernels, x: &[f32]) -> (Vec<f32>, Vec<f32>) {
    let mut s = vec![f32::NAN; x.len()];
    let mut c = vec![f32::NAN; x.len()];
    k.sin_cos(x, &mut s, &mut c).unwrap();
    (s, c)
}

fn run_atan2(k: Kernels, y: &[f32], x: &[f32]) -> Vec<f32> {
    let mut out = vec![f32::NAN; x.len()];
    k.atan2(y, x, &mut out).unwrap();
    out
}

fn run_asin(k: Kernels, x: &[f32]) -> Vec<f32> {
    let mut out = vec![f32::NAN; x.len()];
    k.asin(x, &mut out).unwrap();
    out
}

fn run_acos(k: Kernels, x: &[f32]) -> Vec<f32> {
    let mut out = vec![f32::NAN; x.len()];
    k.acos(x, &mut out).unwrap();
    out
}

/// NaN-safe running maximum of `|got − want|`: a NaN error poisons the result.
fn max_err(acc: f64, got: f32, want: f64) -> f64 {
    let e = (f64::from(got) - want).abs();
    if e.is_nan() || acc.is_nan() { f64::NAN } else { acc.max(e) }
}

fn assert_same_bits(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(canonical_bits(*x), canonical_bits(*y), "{what}: element {i}: {x:e} vs {y:e}");
    }
}

/// Exactly the same value, zero signs included (NaN matches NaN).
fn assert_exact(got: f32, want: f32, what: &str) {
    assert!(
        (got.is_nan() && want.is_nan()) || got.to_bits() == want.to_bits(),
        "{what}: got {got:e}, want {want:e}"
    );
}

/// Pairs `(y, x)` spread over every scale: uniform in the unit square, on circles of radius
/// 10^[−40, 38], near the diagonals (ratio ≈ 1) and the axes, and subnormal.
fn atan2_inputs(n: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
    let mut rng = Rng(seed);
    let mut ys = Vec::with_capacity(n);
    let mut xs = Vec::with_capacity(n);
    for i in 0..n {
        let (y, x) = match i % 5 {
            0 => (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)),
            1 => {
                let t = rng.uniform(-PI, PI);
                let m = 10f64.powf(rng.uniform(-40.0, 38.0));
                (t.sin() * m, t.cos() * m)
            }
            2 => {
                let t = rng.uniform(0.9, 1.1) * if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
                let s = if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
                (t, s * rng.uniform(0.5, 2.0))
            }
            3 => {
                let big = rng.uniform(-1e3, 1e3);
                let small = rng.uniform(-1e-3, 1e-3);
                if rng.next_u64() & 1 == 0 { (big, small) } else { (small, big) }
            }
            _ => (rng.uniform(-1e-38, 1e-38), rng.uniform(-1e-38, 1e-38)),
        };
        ys.push(y as f32);
        xs.push(x as f32);
    }
    (ys, xs)
}

/// Inputs of `asin`/`acos`: uniform on [−1, 1], every 4th one within 1e-3 of ±1, every 8th
/// within 1e-6 of 0.
fn unit_interval(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|i| {
            let x = match i % 8 {
                0 | 4 => {
                    let s = if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
                    s * (1.0 - rng.uniform(0.0, 1e-3))
                }
                7 => rng.uniform(-1e-6, 1e-6),
                _ => rng.uniform(-1.0, 1.0),
            };
            x as f32
        })
        .collect()
}

fn uniform_f32(n: usize, lo: f64, hi: f64, seed: u64) -> Vec<f32> {
    let mut rng = Rng(seed);
    (0..n).map(|_| rng.uniform(lo, hi) as f32).collect()
}

// ---------------------------------------------------------------------------------------
// Against f64, every backend and mode, with proptest

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn sin_cos_matches_f64(x in prop::collection::vec(-8.0 * PI..8.0 * PI, 0..50)) {
        let x: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        for k in every_backend_and_mode() {
            let (s, c) = run_sin_cos(k, &x);
            for i in 0..x.len() {
                let xd = f64::from(x[i]);
                prop_assert!((f64::from(s[i]) - xd.sin()).abs() <= SIN_COS_BOUND, "{k:?} sin({})", x[i]);
                prop_assert!((f64::from(c[i]) - xd.cos()).abs() <= SIN_COS_BOUND, "{k:?} cos({})", x[i]);
            }
        }
    }

    #[test]
    fn sin_cos_large_matches_f64(x in prop::collection::vec(-1e5f64..1e5, 0..50)) {
        let x: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        for k in every_backend_and_mode() {
            let (s, c) = run_sin_cos(k, &x);
            for i in 0..x.len() {
                let xd = f64::from(x[i]);
                prop_assert!((f64::from(s[i]) - xd.sin()).abs() <= SIN_COS_BOUND_1E5, "{k:?} sin({})", x[i]);
                prop_assert!((f64::from(c[i]) - xd.cos()).abs() <= SIN_COS_BOUND_1E5, "{k:?} cos({})", x[i]);
            }
        }
    }

    #[test]
    fn atan2_matches_f64(
        p in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -30.0f64..30.0), 0..50),
    ) {
        let y: Vec<f32> = p.iter().map(|&(y, _, e)| (y * 10f64.powf(e)) as f32).collect();
        let x: Vec<f32> = p.iter().map(|&(_, x, e)| (x * 10f64.powf(e)) as f32).collect();
        for k in every_backend_and_mode() {
            let out = run_atan2(k, &y, &x);
            for i in 0..x.len() {
                let want = f64::from(y[i]).atan2(f64::from(x[i]));
                prop_assert!((f64::from(out[i]) - want).abs() <= ATAN2_BOUND, "{k:?} atan2({}, {})", y[i], x[i]);
            }
        }
    }

    #[test]
    fn asin_acos_match_f64(x in prop::collection::vec(-1.0f64..=1.0, 0..50)) {
        let x: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        for k in every_backend_and_mode() {
            let s = run_asin(k, &x);
            let c = run_acos(k, &x);
            for i in 0..x.len() {
                let xd = f64::from(x[i]);
                prop_assert!((f64::from(s[i]) - xd.asin()).abs() <= ASIN_BOUND, "{k:?} asin({})", x[i]);
                prop_assert!((f64::from(c[i]) - xd.acos()).abs() <= ACOS_BOUND, "{k:?} acos({})", x[i]);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Special values

#[test]
fn sin_cos_special_values() {
    let inf = f32::INFINITY;
    let x = [0.0, -0.0, 1e-45, -1e-45, 1e-38, inf, -inf, f32::NAN, -f32::NAN];
    for k in every_backend_and_mode() {
        let (s, c) = run_sin_cos(k, &x);
        assert_exact(s[0], 0.0, "sin(+0)");
        assert_exact(s[1], -0.0, "sin(-0)");
        assert_exact(c[0], 1.0, "cos(+0)");
        assert_exact(c[1], 1.0, "cos(-0)");
        // Tiny arguments: sin x = x exactly, cos x = 1.
        for i in 2..5 {
            assert_exact(s[i], x[i], "sin(tiny)");
            assert_exact(c[i], 1.0, "cos(tiny)");
        }
        for i in 5..9 {
            assert!(
                s[i].is_nan() && c[i].is_nan(),
                "{k:?}: sin_cos({}) = ({}, {})",
                x[i],
                s[i],
                c[i]
            );
        }
    }
}

#[test]
fn sin_cos_multiples_of_half_pi() {
    // k·π/2 in f32 for every quadrant, positive and negative, up to 1e5.
    let x: Vec<f32> = (-70_000i32..=70_000)
        .step_by(7)
        .map(|k| (f64::from(k) * PI / 2.0) as f32)
        .filter(|x| x.abs() <= 1e5)
        .collect();
    for k in every_backend_and_mode() {
        let (s, c) = run_sin_cos(k, &x);
        let (mut es, mut ec) = (0.0f64, 0.0f64);
        for i in 0..x.len() {
            es = max_err(es, s[i], f64::from(x[i]).sin());
            ec = max_err(ec, c[i], f64::from(x[i]).cos());
        }
        assert!(es <= SIN_COS_BOUND_1E5 && ec <= SIN_COS_BOUND_1E5, "{k:?}: {es:e} {ec:e}");
    }
}

#[test]
fn sin_cos_huge_inputs_are_bounded() {
    // Beyond the exact reduction: no NaN, no garbage, a consistent unit pair.
    let mut rng = Rng(11);
    let mut x: Vec<f32> = (0..100_000)
        .map(|i| {
            let m = 10f64.powf(rng.uniform(5.0, 38.5)).min(f64::from(f32::MAX));
            (if i % 2 == 0 { m } else { -m }) as f32
        })
        .collect();
    x.extend([
        f32::MAX,
        f32::MIN,
        1.0e5,
        102_943.0,
        102_944.0,
        6.6e6,
        1.7e7,
        2.0f32.powi(24),
        2.0f32.powi(100),
    ]);
    for k in every_backend_and_mode() {
        let (s, c) = run_sin_cos(k, &x);
        let mut worst = 0.0f64;
        for i in 0..x.len() {
            assert!(
                s[i].abs() <= 1.0 && c[i].abs() <= 1.0,
                "{k:?}: sin_cos({}) = ({}, {})",
                x[i],
                s[i],
                c[i]
            );
            let n = f64::from(s[i]).powi(2) + f64::from(c[i]).powi(2);
            worst = worst.max((n - 1.0).abs());
        }
        assert!(worst <= 3e-7, "{k:?}: |sin² + cos² − 1| up to {worst:e}");
    }
}

#[test]
fn atan2_special_values() {
    let (inf, nan) = (f32::INFINITY, f32::NAN);
    let pi = core::f32::consts::PI;
    let h = core::f32::consts::FRAC_PI_2;
    let q = core::f32::consts::FRAC_PI_4;
    let tq = (3.0 * PI / 4.0) as f32;
    #[rustfmt::skip]
    let cases: &[(f32, f32, f32)] = &[
        (0.0, 0.0, 0.0), (-0.0, 0.0, -0.0), (0.0, -0.0, pi), (-0.0, -0.0, -pi),
        (0.0, 1.0, 0.0), (-0.0, 1.0, -0.0), (0.0, -1.0, pi), (-0.0, -1.0, -pi),
        (0.0, 1e-45, 0.0), (0.0, -1e-45, pi), (-0.0, -3e38, -pi),
        (1.0, 0.0, h), (1.0, -0.0, h), (-1.0, 0.0, -h), (-1.0, -0.0, -h),
        (1e-45, 0.0, h), (-1e-45, -0.0, -h),
        (1.0, inf, 0.0), (-1.0, inf, -0.0), (1.0, -inf, pi), (-1.0, -inf, -pi),
        (inf, 1.0, h), (-inf, 1.0, -h), (inf, -1.0, h), (inf, 0.0, h), (-inf, -0.0, -h),
        (inf, inf, q), (-inf, inf, -q), (inf, -inf, tq), (-inf, -inf, -tq),
        (1.0, 1.0, q), (-1.0, -1.0, -tq), (f32::MAX, f32::MAX, q), (1e-45, 1e-45, q),
        (-f32::MAX, -f32::MAX, -tq),
        (nan, 1.0, nan), (1.0, nan, nan), (nan, nan, nan), (nan, inf, nan), (inf, nan, nan),
        (nan, 0.0, nan), (0.0, nan, nan), (-nan, -1.0, nan),
    ];
    let y: Vec<f32> = cases.iter().map(|c| c.0).collect();
    let x: Vec<f32> = cases.iter().map(|c| c.1).collect();
    for k in every_backend_and_mode() {
        let out = run_atan2(k, &y, &x);
        for (i, &(yy, xx, want)) in cases.iter().enumerate() {
            assert_exact(out[i], want, &format!("{k:?}: atan2({yy:e}, {xx:e})"));
        }
    }
}

#[test]
fn atan2_huge_and_tiny_ratios() {
    // Finite extremes: overflowing or underflowing quotients must not matter.
    #[rustfmt::skip]
    let pairs: &[(f32, f32)] = &[
        (3e38, 2e38), (2e38, 3e38), (-3e38, 2e38), (3e38, -2e38), (f32::MAX, 1e-45),
        (1e-45, f32::MAX), (-1e-45, -f32::MAX), (1e-45, 3e-45), (-3e-45, 1e-45), (1e-40, -7e-41),
        (1e30, 1e-30), (1e-30, -1e30),
    ];
    let y: Vec<f32> = pairs.iter().map(|p| p.0).collect();
    let x: Vec<f32> = pairs.iter().map(|p| p.1).collect();
    for k in every_backend_and_mode() {
        let out = run_atan2(k, &y, &x);
        for (i, &(yy, xx)) in pairs.iter().enumerate() {
            let want = f64::from(yy).atan2(f64::from(xx));
            assert!(
                (f64::from(out[i]) - want).abs() <= ATAN2_BOUND,
                "{k:?}: atan2({yy:e}, {xx:e}) = {}",
                out[i]
            );
        }
    }
}

#[test]
fn asin_acos_special_values() {
    let one_up = f32::from_bits(1.0f32.to_bits() + 1);
    let h = core::f32::consts::FRAC_PI_2;
    let pi = core::f32::consts::PI;
    #[rustfmt::skip]
    let cases: &[(f32, f32, f32)] = &[
        // x, asin, acos
        (0.0, 0.0, h), (-0.0, -0.0, h), (1.0, h, 0.0), (-1.0, -h, pi),
        (1e-45, 1e-45, h), (-1e-38, -1e-38, h),
        (one_up, f32::NAN, f32::NAN), (-one_up, f32::NAN, f32::NAN),
        (1.5, f32::NAN, f32::NAN), (-2.0, f32::NAN, f32::NAN), (f32::MAX, f32::NAN, f32::NAN),
        (f32::INFINITY, f32::NAN, f32::NAN), (f32::NEG_INFINITY, f32::NAN, f32::NAN),
        (f32::NAN, f32::NAN, f32::NAN),
    ];
    let x: Vec<f32> = cases.iter().map(|c| c.0).collect();
    for k in every_backend_and_mode() {
        let s = run_asin(k, &x);
        let c = run_acos(k, &x);
        for (i, &(xx, ws, wc)) in cases.iter().enumerate() {
            assert_exact(s[i], ws, &format!("{k:?}: asin({xx:e})"));
            assert_exact(c[i], wc, &format!("{k:?}: acos({xx:e})"));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bit identity

/// Random values with special ones mixed in.
fn mixed_inputs(n: usize, rng: &mut Rng, lo: f64, hi: f64) -> Vec<f32> {
    // Huge finite values take sin_cos's clamping path.
    const SPECIAL: [f32; 10] =
        [0.0, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1.0, -1.0, 1e-40, 1e30, -3e9];
    (0..n)
        .map(|_| {
            let r = rng.next_u64();
            if r.is_multiple_of(7) {
                SPECIAL[(r >> 8) as usize % SPECIAL.len()]
            } else {
                rng.uniform(lo, hi) as f32
            }
        })
        .collect()
}

#[test]
fn every_backend_and_mode_bit_identical_to_scalar() {
    let mut rng = Rng(3);
    for n in LENGTHS {
        let x = mixed_inputs(n, &mut rng, -1e5, 1e5);
        let y = mixed_inputs(n, &mut rng, -10.0, 10.0);
        let u = mixed_inputs(n, &mut rng, -1.01, 1.01);
        let (s0, c0) = run_sin_cos(scalar(), &x);
        let a0 = run_atan2(scalar(), &y, &x);
        let as0 = run_asin(scalar(), &u);
        let ac0 = run_acos(scalar(), &u);
        for k in every_backend_and_mode() {
            let (s, c) = run_sin_cos(k, &x);
            assert_same_bits(&s, &s0, &format!("{k:?} sin, n = {n}"));
            assert_same_bits(&c, &c0, &format!("{k:?} cos, n = {n}"));
            assert_same_bits(&run_atan2(k, &y, &x), &a0, &format!("{k:?} atan2, n = {n}"));
            assert_same_bits(&run_asin(k, &u), &as0, &format!("{k:?} asin, n = {n}"));
            assert_same_bits(&run_acos(k, &u), &ac0, &format!("{k:?} acos, n = {n}"));
        }
    }
}

#[test]
fn element_results_do_not_depend_on_position() {
    // The same input at every offset of a batch (so in every lane and in the tail).
    let v = 2.345_678f32;
    for k in every_backend_and_mode() {
        let x = vec![v; 37];
        let (s, c) = run_sin_cos(k, &x);
        assert!(s.iter().all(|&e| e.to_bits() == s[0].to_bits()));
        assert!(c.iter().all(|&e| e.to_bits() == c[0].to_bits()));
        // Next to huge inputs (which take the clamping path), the same bits again.
        let mut y = vec![3e9f32; 37];
        y[20] = v;
        let (s2, c2) = run_sin_cos(k, &y);
        assert_eq!((s2[20].to_bits(), c2[20].to_bits()), (s[0].to_bits(), c[0].to_bits()), "{k:?}");
    }
}

// ---------------------------------------------------------------------------------------
// Accuracy over ≥ 10⁶ inputs

/// Inputs per accuracy test: 10⁶ (fewer under emulation: `common::samples`).
fn n() -> usize {
    common::samples(1_000_000)
}

#[test]
fn accuracy_sin_cos() {
    for (lo, hi, bound, seed) in
        [(-8.0 * PI, 8.0 * PI, SIN_COS_BOUND, 21), (-1e5, 1e5, SIN_COS_BOUND_1E5, 22)]
    {
        let x = uniform_f32(n(), lo, hi, seed);
        let want: Vec<(f64, f64)> =
            x.iter().map(|&v| (f64::from(v).sin(), f64::from(v).cos())).collect();
        for k in every_backend_and_mode() {
            let (s, c) = run_sin_cos(k, &x);
            let mut e = 0.0f64;
            for i in 0..n() {
                e = max_err(e, s[i], want[i].0);
                e = max_err(e, c[i], want[i].1);
            }
            eprintln!(
                "sin_cos on [{lo:.4e}, {hi:.4e}], {:?} {:?}: max error {e:.3e} (bound {bound:e})",
                k.backend(),
                k.precision()
            );
            assert!(e <= bound, "{k:?}: sin_cos error {e:e} on [{lo}, {hi}]");
        }
    }
}

#[test]
fn accuracy_atan2() {
    let (y, x) = atan2_inputs(n(), 23);
    let want: Vec<f64> =
        y.iter().zip(&x).map(|(&y, &x)| f64::from(y).atan2(f64::from(x))).collect();
    for k in every_backend_and_mode() {
        let out = run_atan2(k, &y, &x);
        let e = out.iter().zip(&want).fold(0.0, |e, (&g, &w)| max_err(e, g, w));
        eprintln!(
            "atan2, {:?} {:?}: max error {e:.3e} (bound {ATAN2_BOUND:e})",
            k.backend(),
            k.precision()
        );
        assert!(e <= ATAN2_BOUND, "{k:?}: atan2 error {e:e}");
    }
}

#[test]
fn accuracy_asin_acos() {
    let x = unit_interval(n(), 24);
    let ws: Vec<f64> = x.iter().map(|&v| f64::from(v).asin()).collect();
    let wc: Vec<f64> = x.iter().map(|&v| f64::from(v).acos()).collect();
    for k in every_backend_and_mode() {
        let s = run_asin(k, &x);
        let c = run_acos(k, &x);
        let es = s.iter().zip(&ws).fold(0.0, |e, (&g, &w)| max_err(e, g, w));
        let ec = c.iter().zip(&wc).fold(0.0, |e, (&g, &w)| max_err(e, g, w));
        eprintln!(
            "asin / acos, {:?} {:?}: max error {es:.3e} / {ec:.3e} (bounds {ASIN_BOUND:e} / {ACOS_BOUND:e})",
            k.backend(),
            k.precision()
        );
        assert!(es <= ASIN_BOUND, "{k:?}: asin error {es:e}");
        assert!(ec <= ACOS_BOUND, "{k:?}: acos error {ec:e}");
    }
}

/// Every `f32` of `[−8π, 8π]` (sin_cos) and `[−1, 1]` (asin, acos), on the best backend (all
/// give the same bits): the measured maxima quoted in `lanes::math`. A few minutes (the f64
/// reference dominates): `cargo test --test suite kernels_trig:: -- --ignored`.
#[test]
#[ignore]
fn exhaustive_sin_cos_asin_acos() {
    let k = Kernels::new();
    let chunk = 1 << 20;
    let mut buf = Vec::with_capacity(chunk);
    let (mut esc, mut es, mut ec) = (0.0f64, 0.0f64, 0.0f64);
    let limit = (8.0 * PI) as f32;
    let mut bits = 0u32;
    loop {
        buf.clear();
        let first = f32::from_bits(bits);
        while buf.len() < chunk {
            let v = f32::from_bits(bits);
            if v > limit {
                break;
            }
            buf.push(v);
            buf.push(-v);
            bits += 1;
        }
        if buf.is_empty() {
            break;
        }
        let (s, c) = run_sin_cos(k, &buf);
        for i in 0..buf.len() {
            let x = f64::from(buf[i]);
            esc = max_err(esc, s[i], x.sin());
            esc = max_err(esc, c[i], x.cos());
        }
        if first <= 1.0 {
            let sa = run_asin(k, &buf);
            let ca = run_acos(k, &buf);
            for i in 0..buf.len() {
                let x = f64::from(buf[i]);
                if x.abs() <= 1.0 {
                    es = max_err(es, sa[i], x.asin());
                    ec = max_err(ec, ca[i], x.acos());
                }
            }
        }
    }
    eprintln!("every f32: sin_cos on [−8π, 8π] {esc:.3e}, asin {es:.3e}, acos {ec:.3e}");
    assert!(esc <= SIN_COS_BOUND && es <= ASIN_BOUND && ec <= ACOS_BOUND);
}

// ---------------------------------------------------------------------------------------
// Length mismatches

#[test]
fn length_mismatch_is_an_error_and_writes_nothing() {
    let k = Kernels::new();
    let x = [1.0f32; 5];
    let mut a = [7.0f32; 5];
    let mut b = [7.0f32; 4];
    assert_eq!(
        k.sin_cos(&x, &mut a, &mut b),
        Err(Error::LengthMismatch { what: "cos", expected: 5, found: 4 })
    );
    assert!(a.iter().chain(&b).all(|&v| v == 7.0));
    assert_eq!(
        k.sin_cos(&x, &mut b, &mut a),
        Err(Error::LengthMismatch { what: "sin", expected: 5, found: 4 })
    );
    assert!(a.iter().chain(&b).all(|&v| v == 7.0));
    assert_eq!(
        k.atan2(&x[..4], &x, &mut b),
        Err(Error::LengthMismatch { what: "x", expected: 4, found: 5 })
    );
    assert_eq!(
        k.atan2(&x, &x, &mut b),
        Err(Error::LengthMismatch { what: "out", expected: 5, found: 4 })
    );
    assert_eq!(
        k.asin(&x, &mut b),
        Err(Error::LengthMismatch { what: "out", expected: 5, found: 4 })
    );
    assert_eq!(
        k.acos(&x[..3], &mut b),
        Err(Error::LengthMismatch { what: "out", expected: 3, found: 4 })
    );
    assert!(a.iter().chain(&b).all(|&v| v == 7.0));
    // Empty batches are fine.
    assert_eq!(k.sin_cos(&[], &mut [], &mut []), Ok(()));
}
