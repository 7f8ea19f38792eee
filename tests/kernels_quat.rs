//! The batched quaternion algebra kernels against the f64 reference, on every backend.

use crate::common;

use common::soa::{LENGTHS, Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::Quat;
use quatlanes::{Backend, Error, Kernels, Mode};

fn quat64(r: [f32; 4]) -> Quat<f64> {
    Quat::from_xyzw(r.map(f64::from))
}

fn random_quats(rng: &mut Rng, n: usize, unit: bool) -> Soa<4> {
    let rows: Vec<[f32; 4]> = (0..n)
        .map(|_| {
            let q = rng.unit_quat();
            let s = if unit { 1.0 } else { rng.uniform(0.1, 10.0) };
            q.map(|c| (c * s) as f32)
        })
        .collect();
    Soa::from_rows(&rows)
}

/// Runs every quaternion kernel with `k` and returns the outputs.
fn run_all(k: Kernels, a: &Soa<4>, b: &Soa<4>) -> [Soa<4>; 4] {
    let n = a.len();
    let mut mul = Soa::nans(n);
    let mut conj = Soa::nans(n);
    let mut inv = Soa::nans(n);
    let mut norm = Soa::nans(n);
    k.quat_mul(a.quats(), b.quats(), mul.quats_mut()).unwrap();
    k.quat_conjugate(a.quats(), conj.quats_mut()).unwrap();
    k.quat_inverse(a.quats(), inv.quats_mut()).unwrap();
    k.quat_normalize(a.quats(), norm.quats_mut()).unwrap();
    [mul, conj, inv, norm]
}

fn run_scalars(k: Kernels, a: &Soa<4>, b: &Soa<4>) -> Soa<2> {
    let mut out = Soa::<2>::nans(a.len());
    let [dot, len] = &mut out.c;
    k.quat_dot(a.quats(), b.quats(), dot).unwrap();
    k.quat_length(a.quats(), len).unwrap();
    out
}

/// Largest component error of each kernel over the batch, against the f64 reference.
fn errors(k: Kernels, a: &Soa<4>, b: &Soa<4>) -> [f64; 6] {
    let [mul, conj, inv, norm] = run_all(k, a, b);
    let s = run_scalars(k, a, b);
    let mut e = [0.0f64; 6];
    for i in 0..a.len() {
        let (qa, qb) = (quat64(a.row(i)), quat64(b.row(i)));
        let d = |got: [f32; 4], want: Quat<f64>| quat64(got).max_abs_diff(want);
        e[0] = e[0].max(d(mul.row(i), qa * qb));
        e[1] = e[1].max(d(conj.row(i), qa.conjugate()));
        // Inverse and normalize are judged relative to the size of the exact result.
        let want = qa.inverse();
        e[2] = e[2].max(d(inv.row(i), want) / want.norm());
        e[3] = e[3].max(d(norm.row(i), qa.normalize()));
        e[4] = e[4].max((f64::from(s.c[0][i]) - qa.dot(qb)).abs());
        e[5] = e[5].max((f64::from(s.c[1][i]) - qa.norm()).abs() / qa.norm());
    }
    e
}

#[test]
fn concrete_products() {
    // i·j = k, j·i = −k, i² = −1 on every backend.
    let i = [1.0, 0.0, 0.0, 0.0];
    let j = [0.0, 1.0, 0.0, 0.0];
    let a = Soa::from_rows(&[i, j, i]);
    let b = Soa::from_rows(&[j, i, i]);
    for k in every_backend_and_mode() {
        let [mul, ..] = run_all(k, &a, &b);
        assert_eq!(mul.row(0), [0.0, 0.0, 1.0, 0.0], "{k:?}");
        assert_eq!(mul.row(1), [0.0, 0.0, -1.0, 0.0], "{k:?}");
        assert_eq!(mul.row(2), [0.0, 0.0, 0.0, -1.0], "{k:?}");
    }
}

#[test]
fn accuracy_over_a_million_inputs() {
    const BOUND_UNIT: f64 = 1e-6;
    let mut rng = Rng(7);
    let n = common::samples(1 << 20);
    let a = random_quats(&mut rng, n, true);
    let b = random_quats(&mut rng, n, true);
    for k in every_backend_and_mode() {
        let e = errors(k, &a, &b);
        eprintln!(
            "{:?} {:?}: mul {:.2e} conj {:.2e} inv {:.2e} normalize {:.2e} dot {:.2e} length {:.2e}",
            k.backend(),
            k.precision(),
            e[0],
            e[1],
            e[2],
            e[3],
            e[4],
            e[5]
        );
        assert!(e[0] <= BOUND_UNIT, "product {e:?}");
        assert_eq!(e[1], 0.0, "conjugate is exact");
        assert!(e[2] <= BOUND_UNIT, "inverse {e:?}");
        assert!(e[3] <= BOUND_UNIT, "normalize {e:?}");
        assert!(e[4] <= BOUND_UNIT, "dot {e:?}");
        assert!(e[5] <= BOUND_UNIT, "length {e:?}");
    }
    // Non-unit inputs: normalize and inverse stay within the bound relative to the result.
    let a = random_quats(&mut rng, n / 4, false);
    let b = random_quats(&mut rng, n / 4, false);
    for k in every_backend_and_mode() {
        let e = errors(k, &a, &b);
        assert!(e[2] <= BOUND_UNIT && e[3] <= BOUND_UNIT && e[5] <= BOUND_UNIT, "{k:?}: {e:?}");
    }
}

#[test]
fn backends_are_bit_identical_for_every_length() {
    let mut rng = Rng(11);
    let scalar = Kernels::with_backend(quatlanes::Backend::Scalar).unwrap();
    for n in LENGTHS {
        let a = random_quats(&mut rng, n, false);
        let b = random_quats(&mut rng, n, false);
        let want = run_all(scalar, &a, &b);
        let want_s = run_scalars(scalar, &a, &b);
        for k in every_backend() {
            let got = run_all(k, &a, &b);
            for (g, w) in got.iter().zip(&want) {
                assert_bit_identical(g, w, &format!("{:?}, n = {n}", k.backend()));
            }
            assert_bit_identical(&run_scalars(k, &a, &b), &want_s, &format!("{k:?}, n = {n}"));
        }
    }
}

#[test]
fn edge_cases_give_the_documented_results() {
    let rows = [
        [0.0, 0.0, 0.0, 0.0],
        [f32::NAN, 0.0, 0.0, 1.0],
        [f32::INFINITY, 0.0, 0.0, 1.0],
        [1e-40, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, -1.0],
        [-0.5, 0.5, -0.5, 0.5],
    ];
    let a = Soa::from_rows(&rows);
    for k in every_backend_and_mode() {
        let [mul, conj, inv, norm] = run_all(k, &a, &a);
        // Zero quaternion: normalize is NaN, inverse non-finite.
        assert!(norm.row(0).iter().all(|c| c.is_nan()), "{k:?}");
        assert!(inv.row(0).iter().any(|c| !c.is_finite()), "{k:?}");
        // NaN in, NaN out.
        assert!(mul.row(1).iter().any(|c| c.is_nan()));
        assert!(norm.row(1).iter().all(|c| c.is_nan()));
        // Infinity: normalize gives NaN (∞/∞), never a panic.
        assert!(norm.row(2).iter().any(|c| c.is_nan()));
        // −1 is a unit quaternion: normalize keeps it, its conjugate is itself.
        if k.precision() == Mode::Deterministic {
            assert_eq!(norm.row(4), [0.0, 0.0, 0.0, -1.0]);
        }
        assert_eq!(conj.row(4), [-0.0, -0.0, -0.0, -1.0]);
        // A unit quaternion's inverse is its conjugate.
        let d = quat64(inv.row(5)).max_abs_diff(quat64(conj.row(5)));
        assert!(d < 1e-7, "{k:?}: {d}");
    }
}

/// The range documented on `quat_normalize` and `quat_inverse`: accurate for
/// 1e-18 ≤ |q| ≤ 1e18; beyond, the documented results (never a panic).
#[test]
fn normalize_and_inverse_range_is_as_documented() {
    let h = core::f32::consts::FRAC_1_SQRT_2;
    let rows = [
        [1e18 * h, 0.0, 0.0, 1e18 * h],
        [1e-18 * h, 0.0, 0.0, 1e-18 * h],
        [0.0, 0.0, 0.0, 1e20],
        [3e-23, 0.0, 0.0, 3e-23],
    ];
    let a = Soa::from_rows(&rows);
    for k in every_backend_and_mode() {
        let [_, _, inv, norm] = run_all(k, &a, &a);
        // Inside the range: unit to 1e-6, and the inverse times q is 1.
        for (r, q) in rows.iter().enumerate().take(2) {
            let n = norm.row(r);
            assert!((n[0] - h).abs() < 1e-6 && (n[3] - h).abs() < 1e-6, "{k:?}: {n:?}");
            let i = inv.row(r);
            let w = q[0] * -i[0] + q[3] * i[3]; // (q · q⁻¹).w for q = (x, 0, 0, w)
            assert!((w - 1.0).abs() < 1e-6, "{k:?}: {w}");
        }
        if k.precision() == Mode::Deterministic {
            // |q|² overflows: zero components.
            assert_eq!(norm.row(2), [0.0; 4], "{k:?}");
            assert_eq!(inv.row(2).map(f32::abs), [0.0; 4], "{k:?}");
            // |q|² subnormal: finite, not unit.
            assert!(norm.row(3).iter().all(|c| c.is_finite()), "{k:?}");
        } else {
            // The estimate instructions: NaN or non-finite, or (scalar fast mode) as above.
            let n2 = norm.row(2);
            assert!(n2.iter().all(|c| c.is_nan()) || n2 == [0.0; 4], "{k:?}: {n2:?}");
        }
    }
}

#[test]
fn mismatched_lengths_are_errors_and_write_nothing() {
    let a = Soa::<4>::zeros(5);
    let b = Soa::<4>::zeros(4);
    for k in every_backend() {
        let mut out = Soa::<4>::nans(5);
        let err = k.quat_mul(a.quats(), b.quats(), out.quats_mut()).unwrap_err();
        assert!(matches!(err, Error::LengthMismatch { what: "b", expected: 5, found: 4 }));
        assert!(out.c.iter().flatten().all(|c| c.is_nan()), "nothing written");
        let mut short = Soa::<4>::nans(3);
        assert!(k.quat_normalize(a.quats(), short.quats_mut()).is_err());
        assert!(short.c.iter().flatten().all(|c| c.is_nan()));
        let mut dots = vec![f32::NAN; 2];
        assert!(k.quat_dot(a.quats(), a.quats(), &mut dots).is_err());
        assert!(k.quat_length(a.quats(), &mut dots).is_err());
        assert!(dots.iter().all(|c| c.is_nan()));
    }
}

#[test]
fn views_reject_uneven_components() {
    let (x, y, z, w) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 2], vec![0.0; 3]);
    let err = quatlanes::Quats::new(&x, &y, &z, &w).unwrap_err();
    assert!(matches!(err, Error::LengthMismatch { expected: 3, found: 2, .. }));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_backend_matches_the_reference(
        rows in prop::collection::vec((common::unit_quat(), common::unit_quat(), 0.1f64..10.0), 0..40)
    ) {
        let a = Soa::from_rows(&rows.iter().map(|(q, _, s)| q.scale(*s).cast::<f32>().to_xyzw()).collect::<Vec<_>>());
        let b = Soa::from_rows(&rows.iter().map(|(_, q, _)| q.cast::<f32>().to_xyzw()).collect::<Vec<_>>());
        for k in every_backend_and_mode() {
            let e = errors(k, &a, &b);
            // Products of a scaled quaternion: the bound scales with the magnitude.
            prop_assert!(e[0] <= 1e-5, "{:?} {:?}", k, e);
            prop_assert!(e[2] <= 1e-6 && e[3] <= 1e-6 && e[5] <= 1e-6, "{:?} {:?}", k, e);
        }
    }
}

#[test]
fn fast_mode_is_selected_at_the_call_site() {
    let k = Kernels::new();
    assert_eq!(k.precision(), Mode::Deterministic);
    assert_eq!(k.mode(Mode::Fast).precision(), Mode::Fast);
}

/// The Denormals row's measured value: `(3e-23, 0, 0, 3e-23)` has `|q|² = 2·9e-46`, and each
/// square rounds to the subnormal 2⁻¹⁴⁹ (≈ 1.4e-45), so the deterministic mode divides by
/// `√(2·2⁻¹⁴⁹)` and gives 0.566684 instead of 0.707107, the same bits on every backend.
#[test]
fn normalize_of_a_subnormal_squared_length_gives_the_measured_value() {
    let a = Soa::from_rows(&[[3e-23, 0.0, 0.0, 3e-23], [0.0, 3e-23, 0.0, -3e-23]]);
    let want = 3e-23f32 / (2.0 * f32::from_bits(1)).sqrt();
    assert!((want - 0.566_684).abs() < 5e-7, "{want}");
    for k in every_backend() {
        let [.., norm] = run_all(k, &a, &a);
        assert_eq!(
            norm.row(0).map(f32::to_bits),
            [want, 0.0, 0.0, want].map(f32::to_bits),
            "{k:?}"
        );
        assert_eq!(
            norm.row(1).map(f32::to_bits),
            [0.0, want, 0.0, -want].map(f32::to_bits),
            "{k:?}"
        );
    }
}

/// The fast mode's reciprocal square root on SSE2 and AVX2 is the hardware estimate, which
/// takes a subnormal argument as 0 (an infinite estimate, then the refinement's ∞·0): the
/// same input gives −∞ and NaN there. The scalar backend's fast mode has no estimate
/// instruction and gives the deterministic bits.
#[test]
fn fast_mode_estimates_take_a_subnormal_squared_length_as_zero() {
    let a = Soa::from_rows(&[[3e-23, 0.0, 0.0, 3e-23]]);
    let exact = run_all(Kernels::with_backend(Backend::Scalar).unwrap(), &a, &a)[3].row(0);
    for k in every_backend() {
        let got = run_all(k.mode(Mode::Fast), &a, &a)[3].row(0);
        match k.backend() {
            Backend::Scalar => assert_eq!(got.map(f32::to_bits), exact.map(f32::to_bits)),
            Backend::Sse2 | Backend::Avx2 => {
                assert!(got.iter().all(|c| !c.is_finite()), "{k:?}: {got:?}");
                assert_eq!([got[0], got[3]], [f32::NEG_INFINITY; 2], "{k:?}: {got:?}");
                assert!(got[1].is_nan() && got[2].is_nan(), "{k:?}: {got:?}");
            }
            // AVX-512's `rsqrt14` takes subnormals as they are (measured: the deterministic
            // value); NEON and simd128 are not documented here.
            _ => {}
        }
    }
}
