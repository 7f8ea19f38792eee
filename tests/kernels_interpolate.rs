//! The batched interpolation kernels (lerp, nlerp, slerp, fast slerp) against the f64
//! reference, on every backend and in both modes.

use crate::common;

use common::soa::{LENGTHS, Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::{Quat, quat_lerp, quat_nlerp, quat_slerp};
use quatlanes::{Backend, Error, Kernels, Mode};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    Lerp,
    Nlerp,
    Slerp,
    SlerpFast,
}

const OPS: [Op; 4] = [Op::Lerp, Op::Nlerp, Op::Slerp, Op::SlerpFast];

impl Op {
    /// The error bound against the f64 reference on unit inputs, `t ∈ [0, 1]`.
    fn bound(self) -> f64 {
        match self {
            Op::Lerp => 2e-7,
            Op::Nlerp => 1e-6,
            Op::Slerp => 2e-6,
            Op::SlerpFast => 5e-6,
        }
    }

    /// The f64 reference: the fast slerp is held to the exact slerp.
    fn reference(self, a: Quat<f64>, b: Quat<f64>, t: f64) -> Quat<f64> {
        match self {
            Op::Lerp => quat_lerp(a, b, t),
            Op::Nlerp => quat_nlerp(a, b, t),
            Op::Slerp | Op::SlerpFast => quat_slerp(a, b, t),
        }
    }
}

/// A batch of interpolation inputs.
#[derive(Clone, Debug)]
struct Inputs {
    a: Soa<4>,
    b: Soa<4>,
    t: Vec<f32>,
}

impl Inputs {
    fn new(rows: &[([f32; 4], [f32; 4], f32)]) -> Inputs {
        let a: Vec<[f32; 4]> = rows.iter().map(|r| r.0).collect();
        let b: Vec<[f32; 4]> = rows.iter().map(|r| r.1).collect();
        Inputs {
            a: Soa::from_rows(&a),
            b: Soa::from_rows(&b),
            t: rows.iter().map(|r| r.2).collect(),
        }
    }

    fn len(&self) -> usize {
        self.t.len()
    }

    /// Element `i` in f64, for the reference.
    fn row64(&self, i: usize) -> (Quat<f64>, Quat<f64>, f64) {
        (quat64(self.a.row(i)), quat64(self.b.row(i)), f64::from(self.t[i]))
    }
}

fn quat64(r: [f32; 4]) -> Quat<f64> {
    Quat::from_xyzw(r.map(f64::from))
}

fn to_f32(q: [f64; 4]) -> [f32; 4] {
    q.map(|c| c as f32)
}

fn normalize(q: [f64; 4]) -> [f64; 4] {
    let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    q.map(|c| c / n)
}

/// A unit quaternion near `a`: `normalize(a + ε·r)` with `ε` log-uniform in `[1e-8, 1]`,
/// and a random sign (so that the shortest-path flip is exercised near parallel too).
fn near(rng: &mut Rng, a: [f64; 4]) -> [f64; 4] {
    let eps = 10f64.powf(rng.uniform(-8.0, 0.0));
    let r = rng.unit_quat();
    let b = normalize([0, 1, 2, 3].map(|k| a[k] + eps * r[k]));
    if rng.next_u64() & 1 == 0 { b } else { b.map(|c| -c) }
}

/// `n` unit pairs: three quarters independent (uniform on the 3-sphere), one quarter near
/// each other or near opposite; `t` uniform in `[lo, hi)`, with the exact values 0, ½ and 1
/// among them when the range holds them.
fn random_inputs(rng: &mut Rng, n: usize, lo: f64, hi: f64) -> Inputs {
    let rows: Vec<_> = (0..n)
        .map(|i| {
            let a = rng.unit_quat();
            let b = if i % 4 == 3 { near(rng, a) } else { rng.unit_quat() };
            let t = match i % 64 {
                5 if lo <= 0.0 => 0.0,
                6 if hi > 1.0 => 1.0,
                7 if lo <= 0.5 && hi > 0.5 => 0.5,
                _ => rng.uniform(lo, hi),
            };
            (to_f32(a), to_f32(b), t as f32)
        })
        .collect();
    Inputs::new(&rows)
}

fn run(k: Kernels, op: Op, x: &Inputs) -> Soa<4> {
    let mut out = Soa::nans(x.len());
    let (a, b, t, o) = (x.a.quats(), x.b.quats(), &x.t[..], out.quats_mut());
    match op {
        Op::Lerp => k.quat_lerp(a, b, t, o),
        Op::Nlerp => k.quat_nlerp(a, b, t, o),
        Op::Slerp => k.quat_slerp(a, b, t, o),
        Op::SlerpFast => k.quat_slerp_fast(a, b, t, o),
    }
    .unwrap();
    out
}

fn run_uniform(k: Kernels, op: Op, x: &Inputs, t: f32) -> Soa<4> {
    let mut out = Soa::nans(x.len());
    let (a, b, o) = (x.a.quats(), x.b.quats(), out.quats_mut());
    match op {
        Op::Lerp => k.quat_lerp_uniform(a, b, t, o),
        Op::Nlerp => k.quat_nlerp_uniform(a, b, t, o),
        Op::Slerp => k.quat_slerp_uniform(a, b, t, o),
        Op::SlerpFast => k.quat_slerp_fast_uniform(a, b, t, o),
    }
    .unwrap();
    out
}

/// The reference results of `op` for every element.
fn references(op: Op, x: &Inputs) -> Vec<Quat<f64>> {
    (0..x.len())
        .map(|i| {
            let (a, b, t) = x.row64(i);
            op.reference(a, b, t)
        })
        .collect()
}

/// The largest component error of `got` against `want`, and where it is.
fn max_error(got: &Soa<4>, want: &[Quat<f64>]) -> (f64, usize) {
    let mut worst = (0.0f64, 0);
    for (i, w) in want.iter().enumerate() {
        let e = quat64(got.row(i)).max_abs_diff(*w);
        // NaN counts as the worst error.
        if e.is_nan() || e > worst.0 {
            worst = (if e.is_nan() { f64::INFINITY } else { e }, i);
        }
    }
    worst
}

fn label(k: Kernels) -> String {
    format!("{}/{:?}", k.backend().name(), k.precision())
}

// ------------------------------------------------------------------------- accuracy

#[test]
fn accuracy_over_a_million_inputs() {
    let mut rng = Rng(0x51e5);
    let x = random_inputs(&mut rng, common::samples(1 << 20), 0.0, 1.0);
    for op in OPS {
        let want = references(op, &x);
        for k in every_backend_and_mode() {
            let (e, i) = max_error(&run(k, op, &x), &want);
            eprintln!("{op:?} {}: max error {e:.3e}", label(k));
            assert!(e <= op.bound(), "{op:?} {}: {e:e} at {i}: {:?}", label(k), x.row64(i));
        }
    }
}

#[test]
fn uniform_t_accuracy() {
    let mut rng = Rng(0xa11);
    let x = random_inputs(&mut rng, 1 << 16, 0.0, 1.0);
    for t in [0.0f32, 1e-6, 0.25, 0.5, 0.7, 0.999_999, 1.0] {
        let x = Inputs { t: vec![t; x.len()], ..x.clone() };
        for op in OPS {
            let want = references(op, &x);
            for k in every_backend_and_mode() {
                let got = run_uniform(k, op, &x, t);
                let (e, i) = max_error(&got, &want);
                assert!(e <= op.bound(), "{op:?} {} t = {t}: {e:e} at {i}", label(k));
                // One t for all gives the same bits as that t given per element.
                assert_bit_identical(&got, &run(k, op, &x), &format!("{op:?} {}", label(k)));
            }
        }
    }
}

#[test]
fn extrapolation() {
    // slerp and nlerp extrapolate like the reference (along the great circle, along the
    // line); the fast slerp continues its polynomial, which is finite and drifts away.
    let mut rng = Rng(0xe7);
    let x = random_inputs(&mut rng, 1 << 16, -1.0, 2.0);
    for (op, bound) in [(Op::Lerp, 5e-7), (Op::Nlerp, 1e-6), (Op::Slerp, 1e-6)] {
        let want = references(op, &x);
        for k in every_backend_and_mode() {
            let (e, i) = max_error(&run(k, op, &x), &want);
            eprintln!("{op:?} {} on t in [-1, 2]: max error {e:.3e}", label(k));
            assert!(e <= bound, "{op:?} {}: {e:e} at {i}: {:?}", label(k), x.row64(i));
        }
    }
    for (lo, hi, bound) in [(-0.1, 1.1, 5e-6), (-0.5, 1.5, 1e-4), (-1.0, 2.0, 1e-2)] {
        let x = random_inputs(&mut rng, 1 << 14, lo, hi);
        let want = references(Op::Slerp, &x);
        for k in every_backend_and_mode() {
            let got = run(k, Op::SlerpFast, &x);
            assert!(got.c.iter().flatten().all(|c| c.is_finite()), "{}", label(k));
            let (e, _) = max_error(&got, &want);
            eprintln!("SlerpFast {} on t in [{lo}, {hi}]: max error {e:.3e}", label(k));
            assert!(e <= bound, "SlerpFast {} on [{lo}, {hi}]: {e:e}", label(k));
        }
    }
}

#[test]
fn nlerp_of_non_unit_inputs_is_normalised() {
    let mut rng = Rng(0x5ca1e);
    let rows: Vec<_> = (0..1 << 16)
        .map(|_| {
            let (sa, sb) = (rng.uniform(0.1, 10.0), rng.uniform(0.1, 10.0));
            let a = rng.unit_quat().map(|c| c * sa);
            let b = rng.unit_quat().map(|c| c * sb);
            (to_f32(a), to_f32(b), rng.uniform(0.0, 1.0) as f32)
        })
        .collect();
    let x = Inputs::new(&rows);
    let want = references(Op::Nlerp, &x);
    for k in every_backend_and_mode() {
        let got = run(k, Op::Nlerp, &x);
        // The sum of two scaled quaternions can nearly cancel: judge relative to how far the
        // sum is from vanishing, |sum| / (|a|(1 − t) + |b|t).
        for (i, want) in want.iter().enumerate() {
            let (a, b, t) = x.row64(i);
            let b = if a.dot(b) < 0.0 { -b } else { b };
            let sum = quat_lerp(a, b, t).norm() / (a.norm() * (1.0 - t) + b.norm() * t);
            let e = quat64(got.row(i)).max_abs_diff(*want) * sum;
            assert!(e <= 1e-6, "{}: {e:e} at {i}", label(k));
        }
    }
}

// ---------------------------------------------------------------- bit identity

#[test]
fn backends_are_bit_identical_for_every_length() {
    let mut rng = Rng(0xb17);
    let scalar = Kernels::with_backend(Backend::Scalar).unwrap();
    for n in LENGTHS {
        let mut x = random_inputs(&mut rng, n, -0.5, 1.5);
        // Some non-unit inputs too: the same bits are promised for any finite input.
        for c in x.a.c.iter_mut() {
            for (i, v) in c.iter_mut().enumerate() {
                if i % 3 == 1 {
                    *v *= 1.75;
                }
            }
        }
        let t = rng.uniform(0.0, 1.0) as f32;
        for op in OPS {
            let want = run(scalar, op, &x);
            let want_u = run_uniform(scalar, op, &x, t);
            for k in every_backend() {
                let at = format!("{op:?} {:?}, n = {n}", k.backend());
                assert_bit_identical(&run(k, op, &x), &want, &at);
                assert_bit_identical(
                    &run_uniform(k, op, &x, t),
                    &want_u,
                    &format!("{at}, uniform"),
                );
            }
        }
    }
}

#[test]
fn deterministic_lerp_is_the_reference_in_f32() {
    let mut rng = Rng(0x1e);
    let rows: Vec<_> = (0..4096)
        .map(|_| {
            let s = rng.uniform(0.1, 10.0);
            let a = rng.unit_quat().map(|c| c * s);
            (to_f32(a), to_f32(rng.unit_quat()), rng.uniform(-1.0, 2.0) as f32)
        })
        .collect();
    let x = Inputs::new(&rows);
    for k in every_backend() {
        let got = run(k, Op::Lerp, &x);
        for (i, (a, b, t)) in rows.iter().enumerate() {
            let want = quat_lerp(Quat::from_xyzw(*a), Quat::from_xyzw(*b), *t).to_xyzw();
            assert_eq!(got.row(i).map(f32::to_bits), want.map(f32::to_bits), "{k:?} at {i}");
        }
    }
}

// ------------------------------------------------------------------ edge cases

const Q: [f32; 4] = [0.5, -0.5, 0.5, 0.5];
const ID: [f32; 4] = [0.0, 0.0, 0.0, 1.0];
const X: [f32; 4] = [1.0, 0.0, 0.0, 0.0];

fn neg(q: [f32; 4]) -> [f32; 4] {
    q.map(|c| -c)
}

/// Runs `op` on the single element `(a, b, t)`.
fn one(k: Kernels, op: Op, a: [f32; 4], b: [f32; 4], t: f32) -> [f32; 4] {
    run(k, op, &Inputs::new(&[(a, b, t)])).row(0)
}

fn dist(a: [f32; 4], b: [f32; 4]) -> f64 {
    quat64(a).max_abs_diff(quat64(b))
}

#[test]
fn endpoints_are_exact() {
    let mut rng = Rng(0xe4d);
    let x = random_inputs(&mut rng, 1000, 0.0, 1.0);
    for k in every_backend_and_mode() {
        for op in [Op::Lerp, Op::Slerp, Op::SlerpFast] {
            for t in [0.0f32, 1.0] {
                let got = run_uniform(k, op, &x, t);
                for i in 0..x.len() {
                    let (a, b) = (x.a.row(i), x.b.row(i));
                    let b =
                        if op != Op::Lerp && quat64(a).dot(quat64(b)) < 0.0 { neg(b) } else { b };
                    let want = if t == 0.0 { a } else { b };
                    // Exact, the sign of zero aside (== treats −0 and +0 alike).
                    assert_eq!(got.row(i), want, "{op:?} {} t = {t} at {i}", label(k));
                }
            }
        }
        // nlerp's ends are the normalised inputs: within rounding of them.
        let got = run_uniform(k, Op::Nlerp, &x, 0.0);
        for i in 0..x.len() {
            assert!(dist(got.row(i), x.a.row(i)) <= 2e-7, "{} at {i}", label(k));
        }
    }
}

#[test]
fn equal_nearly_equal_opposite_and_orthogonal_inputs() {
    let half = core::f32::consts::FRAC_1_SQRT_2;
    // cos φ = 1 − 1e-7: φ = 4.47e-4 (in f32 the dot product lands on 1 − 1.19e-7).
    let phi = (2e-7f64).sqrt();
    let nearly = to_f32([phi.sin(), 0.0, 0.0, phi.cos()]);
    for k in every_backend_and_mode() {
        for op in OPS {
            let at = format!("{op:?} {}", label(k));
            for t in [0.0, 0.1, 0.5, 0.9, 1.0] {
                // Equal inputs: the input itself, within rounding.
                assert!(dist(one(k, op, Q, Q, t), Q) <= 1.2e-7, "{at} equal, t = {t}");
                // Nearly equal: the reference, within the bound.
                let want = op.reference(quat64(ID), quat64(nearly), f64::from(t));
                let got = one(k, op, ID, nearly, t);
                assert!(quat64(got).max_abs_diff(want) <= op.bound(), "{at} nearly, t = {t}");
                if op != Op::Lerp {
                    // Opposite: q and −q are the same rotation, the result is q.
                    assert!(dist(one(k, op, Q, neg(Q), t), Q) <= 1.2e-7, "{at} opposite");
                    // Orthogonal (a·b = 0): an ordinary input.
                    let want = op.reference(quat64(ID), quat64(X), f64::from(t));
                    let got = one(k, op, ID, X, t);
                    assert!(quat64(got).max_abs_diff(want) <= op.bound(), "{at} orthogonal");
                }
            }
            // Halfway between orthogonal inputs.
            if op != Op::Lerp {
                let got = one(k, op, ID, X, 0.5);
                assert!(dist(got, [half, 0.0, 0.0, half]) <= op.bound(), "{at}: {got:?}");
            }
        }
        // lerp does not flip: a and −a meet at zero halfway.
        assert_eq!(one(k, Op::Lerp, Q, neg(Q), 0.5), [0.0; 4], "{}", label(k));
        // a·b = −0 is not negative: no flip (the reference's strict `< 0`).
        let b = [-0.0, -1.0, -0.0, -0.0];
        for op in [Op::Nlerp, Op::Slerp, Op::SlerpFast] {
            let got = one(k, op, X, b, 0.5);
            assert!(dist(got, [half, -half, 0.0, 0.0]) <= op.bound(), "{op:?} {}", label(k));
        }
    }
}

#[test]
fn non_unit_denormal_and_non_finite_inputs() {
    let scaled = Q.map(|c| c * 3.0);
    let tiny = [1e-40, 0.0, 0.0, 1.0];
    for k in every_backend_and_mode() {
        for op in OPS {
            let at = format!("{op:?} {}", label(k));
            // Denormal components are ordinary inputs.
            let want = op.reference(quat64(tiny), quat64(X), 0.3);
            assert!(quat64(one(k, op, tiny, X, 0.3)).max_abs_diff(want) <= op.bound(), "{at}");
            // Non-unit inputs: finite results, exact ends for all but nlerp.
            for t in [0.0, 0.3, 1.0] {
                let got = one(k, op, scaled, X, t);
                assert!(got.iter().all(|c| c.is_finite()), "{at}: {got:?}");
                if op != Op::Nlerp && t == 0.0 {
                    assert_eq!(got, scaled, "{at}");
                }
                if op != Op::Nlerp && t == 1.0 {
                    assert_eq!(got, X, "{at}");
                }
            }
            // NaN t: NaN in every component.
            assert!(one(k, op, Q, X, f32::NAN).iter().all(|c| c.is_nan()), "{at}");
            // NaN in one component: that component for lerp, every one otherwise.
            let nan = [f32::NAN, 0.0, 0.0, 1.0];
            let got = one(k, op, nan, X, 0.5);
            if op == Op::Lerp {
                assert!(got[0].is_nan() && got[1..].iter().all(|c| c.is_finite()), "{at}");
            } else {
                assert!(got.iter().all(|c| c.is_nan()), "{at}: {got:?}");
            }
            // Infinity: no panic, a non-finite result.
            let inf = [f32::INFINITY, 0.0, 0.0, 1.0];
            for b in [X, ID] {
                let got = one(k, op, inf, b, 0.5);
                assert!(got.iter().any(|c| !c.is_finite()), "{at}: {got:?}");
            }
            // Huge t: no panic.
            let _ = one(k, op, Q, X, 1e30);
        }
        // The zero quaternion: nlerp gives NaN (nothing to normalise).
        assert!(one(k, Op::Nlerp, [0.0; 4], [0.0; 4], 0.5).iter().all(|c| c.is_nan()));
    }
}

/// scipy's `Slerp` as a third opinion (the rotations by π, where the shortest path is not
/// unique, are left out).
#[test]
fn slerp_matches_scipy() {
    const SLERP: &str = include_str!("data/scipy_slerp.txt");
    let mut rows = Vec::new();
    let mut wants = Vec::new();
    for line in SLERP.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f[0] == "half" {
            continue;
        }
        let n: Vec<f64> = f[1..].iter().map(|s| s.parse().unwrap()).collect();
        let q = |at: usize| [n[at], n[at + 1], n[at + 2], n[at + 3]];
        rows.push((to_f32(q(0)), to_f32(q(4)), n[8] as f32));
        wants.push(Quat::from_xyzw(q(9)));
    }
    assert!(rows.len() >= 50, "{} records", rows.len());
    let x = Inputs::new(&rows);
    for k in every_backend_and_mode() {
        for op in [Op::Slerp, Op::SlerpFast] {
            // The f32 rounding of the inputs moves the exact answer by up to about 1e-7.
            let (e, i) = max_error(&run(k, op, &x), &wants);
            assert!(e <= op.bound() + 2e-7, "{op:?} {}: {e:e} at {i}", label(k));
        }
    }
}

// -------------------------------------------------------------------- errors

#[test]
fn mismatched_lengths_are_errors_and_write_nothing() {
    let a = Soa::<4>::zeros(5);
    let b4 = Soa::<4>::zeros(4);
    let t5 = vec![0.5f32; 5];
    let t6 = vec![0.5f32; 6];
    for k in every_backend() {
        for op in OPS {
            let call = |b: &Soa<4>, t: &[f32], out: &mut Soa<4>| {
                let (a, b, o) = (a.quats(), b.quats(), out.quats_mut());
                match op {
                    Op::Lerp => k.quat_lerp(a, b, t, o),
                    Op::Nlerp => k.quat_nlerp(a, b, t, o),
                    Op::Slerp => k.quat_slerp(a, b, t, o),
                    Op::SlerpFast => k.quat_slerp_fast(a, b, t, o),
                }
            };
            let call_u = |b: &Soa<4>, out: &mut Soa<4>| {
                let (a, b, o) = (a.quats(), b.quats(), out.quats_mut());
                match op {
                    Op::Lerp => k.quat_lerp_uniform(a, b, 0.5, o),
                    Op::Nlerp => k.quat_nlerp_uniform(a, b, 0.5, o),
                    Op::Slerp => k.quat_slerp_uniform(a, b, 0.5, o),
                    Op::SlerpFast => k.quat_slerp_fast_uniform(a, b, 0.5, o),
                }
            };
            let untouched = |o: &Soa<4>| o.c.iter().flatten().all(|c| c.is_nan());
            let mut out = Soa::<4>::nans(5);
            let e = call(&b4, &t5, &mut out).unwrap_err();
            assert!(matches!(e, Error::LengthMismatch { what: "b", expected: 5, found: 4 }));
            let e = call(&a, &t6, &mut out).unwrap_err();
            assert!(matches!(e, Error::LengthMismatch { what: "t", expected: 5, found: 6 }));
            let e = call_u(&b4, &mut out).unwrap_err();
            assert!(matches!(e, Error::LengthMismatch { what: "b", expected: 5, found: 4 }));
            assert!(untouched(&out), "{op:?}: nothing written");
            let mut short = Soa::<4>::nans(3);
            let e = call(&a, &t5, &mut short).unwrap_err();
            assert!(matches!(e, Error::LengthMismatch { what: "out", expected: 5, found: 3 }));
            let e = call_u(&a, &mut short).unwrap_err();
            assert!(matches!(e, Error::LengthMismatch { what: "out", expected: 5, found: 3 }));
            assert!(untouched(&short), "{op:?}: nothing written");
            // Empty batches are fine.
            let empty = Soa::<4>::zeros(0);
            let mut out = Soa::<4>::zeros(0);
            let (ea, eb, eo) = (empty.quats(), empty.quats(), out.quats_mut());
            assert!(k.quat_slerp(ea, eb, &[], eo).is_ok());
        }
    }
}

// ----------------------------------------------------------------- proptest

fn unit_f32() -> impl Strategy<Value = [f32; 4]> {
    common::unit_quat().prop_map(|q| q.cast::<f32>().to_xyzw())
}

/// A unit quaternion and a second one near it (or near its opposite).
fn near_pair() -> impl Strategy<Value = ([f32; 4], [f32; 4])> {
    (common::unit_quat(), common::unit_quat(), -9.0f64..0.0, any::<bool>()).prop_map(
        |(a, r, log_eps, flip)| {
            let b = (a + r.scale(10f64.powf(log_eps))).normalize();
            let b = if flip { -b } else { b };
            (a.cast::<f32>().to_xyzw(), b.cast::<f32>().to_xyzw())
        },
    )
}

fn check_against_reference(x: &Inputs) -> Result<(), TestCaseError> {
    for op in OPS {
        let want = references(op, x);
        for k in every_backend_and_mode() {
            let (e, i) = max_error(&run(k, op, x), &want);
            prop_assert!(
                e <= op.bound(),
                "{:?} {}: {:e} at {}: {:?}",
                op,
                label(k),
                e,
                i,
                x.row64(i)
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_backend_matches_the_reference(
        rows in prop::collection::vec((unit_f32(), unit_f32(), 0.0f32..=1.0), 0..40)
    ) {
        check_against_reference(&Inputs::new(&rows))?;
    }

    #[test]
    fn every_backend_matches_the_reference_near_parallel(
        rows in prop::collection::vec((near_pair(), 0.0f32..=1.0), 0..40)
    ) {
        let rows: Vec<_> = rows.into_iter().map(|((a, b), t)| (a, b, t)).collect();
        check_against_reference(&Inputs::new(&rows))?;
    }

    #[test]
    fn uniform_t_matches_the_reference(
        rows in prop::collection::vec((unit_f32(), unit_f32()), 0..40),
        t in 0.0f32..=1.0,
    ) {
        let rows: Vec<_> = rows.into_iter().map(|(a, b)| (a, b, t)).collect();
        let x = Inputs::new(&rows);
        for op in OPS {
            let want = references(op, &x);
            for k in every_backend_and_mode() {
                let (e, _) = max_error(&run_uniform(k, op, &x, t), &want);
                prop_assert!(e <= op.bound(), "{:?} {}: {:e}", op, label(k), e);
            }
        }
    }
}

#[test]
fn fast_mode_is_chosen_at_the_call_site() {
    assert_eq!(Kernels::new().precision(), Mode::Deterministic);
}
