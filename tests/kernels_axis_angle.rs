//! The batched axis-angle and rotation-vector ↔ quaternion kernels against the f64
//! reference, on every backend and in both modes: proptest, zero / tiny / huge axes, angles
//! near 0 (1e-8..1e-3), π and 2π, antipodal quaternions, non-unit quaternions, NaN and ±∞,
//! round trips, bit identity over every tail length (including chunks that take the
//! rescaling path), accuracy over 10⁶ inputs per kernel, and length mismatches.

use crate::common;

use common::soa::{
    LENGTHS, Rng, Soa, assert_bit_identical, canonical_bits, every_backend, every_backend_and_mode,
};
use core::f64::consts::PI;
use proptest::prelude::*;
use quatlanes::reference::{self as r, Quat, Vec3};
use quatlanes::{Backend, Error, Kernels, Mode};

/// An error bound for each mode (the fast mode's estimates add a little).
#[derive(Clone, Copy)]
struct Bound {
    det: f64,
    fast: f64,
}

impl Bound {
    fn of(self, k: Kernels) -> f64 {
        match k.precision() {
            Mode::Deterministic => self.det,
            Mode::Fast => self.fast,
        }
    }
}

/// Axis-angle → quaternion, per component.
const TO_QUAT_BOUND: Bound = Bound { det: 3e-7, fast: 4e-7 };
/// Quaternion → axis, per component.
const AXIS_BOUND: Bound = Bound { det: 3e-7, fast: 4e-7 };
/// Quaternion → angle (in [0, 2π]).
const ANGLE_BOUND: f64 = 5e-7;
/// Rotation vector → quaternion, per component, for |v| ≤ π (both modes).
const ROTVEC_TO_QUAT_BOUND: f64 = 3e-7;
/// The same for |v| ≤ 4π.
const ROTVEC_TO_QUAT_BOUND_4PI: f64 = 1e-6;
/// Beyond, the error grows with |v| (|v| is computed in f32): ≤ BOUND + SLOPE·|v|.
const ROTVEC_TO_QUAT_SLOPE: f64 = 8e-8;
/// Quaternion → rotation vector, per component (components up to π).
const QUAT_TO_ROTVEC_BOUND: Bound = Bound { det: 8e-7, fast: 1.2e-6 };

/// The rotation-vector → quaternion bound at `|v| = t`.
fn rotvec_to_quat_bound(t: f64) -> f64 {
    if t <= PI {
        ROTVEC_TO_QUAT_BOUND
    } else if t <= 4.0 * PI {
        ROTVEC_TO_QUAT_BOUND_4PI
    } else {
        ROTVEC_TO_QUAT_BOUND + ROTVEC_TO_QUAT_SLOPE * t
    }
}

fn scalar() -> Kernels {
    Kernels::with_backend(Backend::Scalar).unwrap()
}

fn v64(row: [f32; 3]) -> Vec3<f64> {
    Vec3::from_array(row.map(f64::from))
}

fn q64(row: [f32; 4]) -> Quat<f64> {
    Quat::from_xyzw(row.map(f64::from))
}

fn f32s<const K: usize>(a: [f64; K]) -> [f32; K] {
    a.map(|c| c as f32)
}

// ---------------------------------------------------------------------------------------
// Running the kernels

fn to_quat(k: Kernels, axis: &Soa<3>, angle: &[f32]) -> Soa<4> {
    let mut out = Soa::nans(angle.len());
    k.axis_angle_to_quat(axis.vec3s(), angle, out.quats_mut()).unwrap();
    out
}

fn to_axis_angle(k: Kernels, q: &Soa<4>) -> (Soa<3>, Vec<f32>) {
    let mut axis = Soa::nans(q.len());
    let mut angle = vec![f32::NAN; q.len()];
    k.quat_to_axis_angle(q.quats(), axis.vec3s_mut(), &mut angle).unwrap();
    (axis, angle)
}

fn rotvec_to_quat(k: Kernels, v: &Soa<3>) -> Soa<4> {
    let mut out = Soa::nans(v.len());
    k.rotvec_to_quat(v.vec3s(), out.quats_mut()).unwrap();
    out
}

fn quat_to_rotvec(k: Kernels, q: &Soa<4>) -> Soa<3> {
    let mut out = Soa::nans(q.len());
    k.quat_to_rotvec(q.quats(), out.vec3s_mut()).unwrap();
    out
}

// ---------------------------------------------------------------------------------------
// Comparing with the reference

/// NaN-safe running maximum.
fn fmax(acc: f64, e: f64) -> f64 {
    if e.is_nan() || acc.is_nan() { f64::NAN } else { acc.max(e) }
}

fn to_quat_error(k: Kernels, axis: &Soa<3>, angle: &[f32]) -> f64 {
    let q = to_quat(k, axis, angle);
    (0..angle.len()).fold(0.0, |e, i| {
        let want = Quat::from_axis_angle(v64(axis.row(i)), f64::from(angle[i]));
        fmax(e, q64(q.row(i)).max_abs_diff(want))
    })
}

fn to_axis_angle_errors(k: Kernels, q: &Soa<4>) -> (f64, f64) {
    let (axis, angle) = to_axis_angle(k, q);
    (0..q.len()).fold((0.0, 0.0), |(ea, et), i| {
        let (wa, wt) = q64(q.row(i)).to_axis_angle();
        (fmax(ea, v64(axis.row(i)).max_abs_diff(wa)), fmax(et, (f64::from(angle[i]) - wt).abs()))
    })
}

fn quat_to_rotvec_error(k: Kernels, q: &Soa<4>) -> f64 {
    let v = quat_to_rotvec(k, q);
    (0..q.len())
        .fold(0.0, |e, i| fmax(e, v64(v.row(i)).max_abs_diff(r::quat_to_rotvec(q64(q.row(i))))))
}

/// `|got − want| ≤ ulps · ulp(want)` per component: relative accuracy for tiny values.
fn assert_close_ulps(got: f32, want: f64, ulps: f64, what: &str) {
    let ulp = f64::from(f32::EPSILON)
        * want.abs().max(f64::from(f32::MIN_POSITIVE) / f64::from(f32::EPSILON));
    assert!((f64::from(got) - want).abs() <= ulps * ulp, "{what}: got {got:e}, want {want:e}");
}

// ---------------------------------------------------------------------------------------
// Against the reference, every backend and mode, with proptest

fn unit_quat_rows() -> impl Strategy<Value = Vec<[f32; 4]>> {
    prop::collection::vec(common::unit_quat().prop_map(|q| f32s(q.to_xyzw())), 0..50)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn axis_angle_to_quat_matches_reference(
        rows in prop::collection::vec((common::vec3(), common::angle()), 0..50),
    ) {
        let axis = Soa::from_rows(&rows.iter().map(|(a, _)| f32s(a.to_array())).collect::<Vec<_>>());
        let angle: Vec<f32> = rows.iter().map(|(_, t)| *t as f32).collect();
        for k in every_backend_and_mode() {
            let e = to_quat_error(k, &axis, &angle);
            prop_assert!(e <= TO_QUAT_BOUND.of(k), "{k:?}: {e:e}");
        }
    }

    #[test]
    fn quat_to_axis_angle_matches_reference(rows in unit_quat_rows(), scale in -20.0f64..20.0) {
        // Any norm: the angle and the axis do not depend on it.
        let s = 10f64.powf(scale) as f32;
        let q = Soa::from_rows(&rows.iter().map(|q| q.map(|c| c * s)).collect::<Vec<_>>());
        for k in every_backend_and_mode() {
            let (ea, et) = to_axis_angle_errors(k, &q);
            prop_assert!(ea <= AXIS_BOUND.of(k) && et <= ANGLE_BOUND, "{k:?}: axis {ea:e}, angle {et:e}");
        }
    }

    #[test]
    fn rotvec_to_quat_matches_reference(
        rows in prop::collection::vec((common::unit_vec3(), 0.0..4.0 * PI), 0..50),
    ) {
        let v = Soa::from_rows(&rows.iter().map(|(u, t)| f32s((*u * *t).to_array())).collect::<Vec<_>>());
        for k in every_backend_and_mode() {
            for (e, t) in rotvec_to_quat_errors(k, &v) {
                prop_assert!(e <= rotvec_to_quat_bound(t), "{k:?}: {e:e} at |v| = {t}");
            }
        }
    }

    #[test]
    fn quat_to_rotvec_matches_reference(rows in unit_quat_rows()) {
        let q = Soa::from_rows(&rows);
        for k in every_backend_and_mode() {
            let e = quat_to_rotvec_error(k, &q);
            prop_assert!(e <= QUAT_TO_ROTVEC_BOUND.of(k), "{k:?}: {e:e}");
        }
    }

    #[test]
    fn rotvec_round_trip(rows in prop::collection::vec((common::unit_vec3(), 0.0..PI * 0.999), 0..50)) {
        let v = Soa::from_rows(&rows.iter().map(|(u, t)| f32s((*u * *t).to_array())).collect::<Vec<_>>());
        for k in every_backend_and_mode() {
            let back = quat_to_rotvec(k, &rotvec_to_quat(k, &v));
            for i in 0..v.len() {
                let d = v64(back.row(i)).max_abs_diff(v64(v.row(i)));
                prop_assert!(d <= 1.5e-6, "{k:?}: {:?} → {:?}", v.row(i), back.row(i));
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Edge cases: axis-angle → quaternion

#[test]
fn zero_axis_gives_identity_whatever_the_angle() {
    let z = -0.0f32;
    let axis = Soa::from_rows(&[
        [0.0, 0.0, 0.0],
        [z, z, z],
        [0.0, z, 0.0],
        [0.0; 3],
        [0.0; 3],
        [0.0; 3],
        [z, 0.0, z],
    ]);
    let angle = [1.0, -2.0, 0.0, f32::NAN, f32::INFINITY, 1e30, 3.0];
    for k in every_backend_and_mode() {
        let q = to_quat(k, &axis, &angle);
        for i in 0..angle.len() {
            assert_eq!(q.row(i), [0.0, 0.0, 0.0, 1.0], "{k:?}: element {i}");
        }
    }
}

#[test]
fn tiny_and_huge_axes_are_normalised() {
    let rows: Vec<[f32; 3]> = vec![
        [1e-30, 2e-30, -2e-30],
        [1e-40, 0.0, 0.0],
        [0.0, -1e-45, 0.0],
        [3e-45, 4e-45, 0.0],
        [1e-20, 1e-25, 0.0],
        [1e-19, 0.0, 1e-19],
        [1e30, -1e30, 2e30],
        [f32::MAX, f32::MAX, 0.0],
        [0.0, 0.0, -f32::MAX],
        [1e25, 1e-25, 1.0],
        [1.0, 2.0, 3.0],
    ];
    let axis = Soa::from_rows(&rows);
    let angle: Vec<f32> = (0..rows.len()).map(|i| 0.3 + i as f32).collect();
    for k in every_backend_and_mode() {
        let e = to_quat_error(k, &axis, &angle);
        assert!(e <= TO_QUAT_BOUND.of(k), "{k:?}: {e:e}");
    }
}

#[test]
fn small_and_large_angles() {
    let mut angles = vec![0.0f32, -0.0, 1e-38, 1e-20];
    for e in -8..=-3 {
        for m in [1.0, 2.5, 7.0] {
            angles.push((m * 10f64.powi(e)) as f32);
            angles.push((-m * 10f64.powi(e)) as f32);
        }
    }
    for base in [PI, 2.0 * PI, 4.0 * PI, 1e3, 1e4, 1e5, 2e5] {
        for d in [-1e-3, -1e-6, 0.0, 1e-6, 1e-3] {
            angles.push((base + d) as f32);
            angles.push((-base + d) as f32);
        }
    }
    let axis = Soa::from_rows(&vec![[0.3f32, -0.5, 0.8]; angles.len()]);
    for k in every_backend_and_mode() {
        let e = to_quat_error(k, &axis, &angles);
        assert!(e <= TO_QUAT_BOUND.of(k), "{k:?}: {e:e}");
        // Tiny angles: x, y, z are relatively accurate, w = 1.
        let q = to_quat(k, &axis, &angles);
        for (i, &t) in angles.iter().enumerate().take(4) {
            let want = Quat::from_axis_angle(v64(axis.row(i)), f64::from(t));
            for (c, w) in q.row(i).into_iter().zip(want.to_xyzw()) {
                assert_close_ulps(c, w, 4.0, &format!("{k:?}: angle {t}"));
            }
        }
    }
}

#[test]
fn axis_angle_bad_input() {
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let axis = Soa::from_rows(&[
        [nan, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [inf, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, nan, nan],
    ]);
    let angle = [1.0, nan, 1.0, -inf, 2.0];
    for k in every_backend_and_mode() {
        let q = to_quat(k, &axis, &angle);
        let [x0, y0, z0, w0] = q.row(0);
        assert!(
            x0.is_nan() && y0.is_nan() && z0.is_nan() && w0 == 0.5f32.cos_ref(),
            "{k:?}: {:?}",
            q.row(0)
        );
        assert!(q.row(1).iter().all(|c| c.is_nan()), "{k:?}: {:?}", q.row(1));
        assert!(q.row(2)[..3].iter().all(|c| c.is_nan()), "{k:?}: {:?}", q.row(2));
        assert!(q.row(3).iter().all(|c| c.is_nan()), "{k:?}: {:?}", q.row(3));
        assert!(q.row(4)[..3].iter().all(|c| c.is_nan()), "{k:?}: {:?}", q.row(4));
    }
}

/// `cos` of an `f32` through the crate's own kernel (the value the NaN-axis lane keeps).
trait CosRef {
    fn cos_ref(self) -> f32;
}

impl CosRef for f32 {
    fn cos_ref(self) -> f32 {
        let (mut s, mut c) = ([0.0f32], [0.0f32]);
        scalar().sin_cos(&[self], &mut s, &mut c).unwrap();
        c[0]
    }
}

// ---------------------------------------------------------------------------------------
// Edge cases: quaternion → axis-angle

#[test]
fn quat_to_axis_angle_special_rotations() {
    let z = -0.0f32;
    let h = core::f32::consts::FRAC_1_SQRT_2;
    #[rustfmt::skip]
    let cases: &[([f32; 4], [f32; 3], f32)] = &[
        // q (x, y, z, w), axis, angle
        ([0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 0.0),
        ([z, z, z, 1.0], [1.0, 0.0, 0.0], 0.0),
        ([0.0, 0.0, 0.0, -1.0], [1.0, 0.0, 0.0], 2.0 * core::f32::consts::PI),
        ([0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.0),
        ([0.0, 0.0, 0.0, z], [1.0, 0.0, 0.0], 2.0 * core::f32::consts::PI),
        ([0.0, 0.0, 0.0, 5.0], [1.0, 0.0, 0.0], 0.0),
        ([1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0], core::f32::consts::PI),
        ([0.0, -1.0, 0.0, z], [0.0, -1.0, 0.0], core::f32::consts::PI),
        ([0.0, 0.0, h, h], [0.0, 0.0, 1.0], core::f32::consts::FRAC_PI_2),
        ([0.0, 0.0, -h, -h], [0.0, 0.0, -1.0], 3.0 * core::f32::consts::FRAC_PI_2),
    ];
    let q = Soa::from_rows(&cases.iter().map(|c| c.0).collect::<Vec<_>>());
    for k in every_backend_and_mode() {
        let (axis, angle) = to_axis_angle(k, &q);
        for (i, (qq, wa, wt)) in cases.iter().enumerate() {
            let a = axis.row(i);
            assert!(
                a.iter().zip(wa).all(|(g, w)| (g - w).abs() <= 1e-7)
                    && (angle[i] - wt).abs() <= 4e-7,
                "{k:?}: {qq:?} → {a:?}, {}",
                angle[i]
            );
        }
        let (ea, et) = to_axis_angle_errors(k, &q);
        assert!(ea <= AXIS_BOUND.of(k) && et <= ANGLE_BOUND, "{k:?}: {ea:e} {et:e}");
    }
}

#[test]
fn quat_to_axis_angle_tiny_angles_and_vectors() {
    let u = Vec3::new(2.0, -3.0, 6.0).normalize(); // (2, −3, 6)/7
    let mut rows = Vec::new();
    for e in -8..=-3 {
        for m in [1.0, 3.0] {
            let t = m * 10f64.powi(e);
            rows.push(f32s(Quat::from_unit_axis_angle(u, t).to_xyzw()));
        }
    }
    // Vector parts far below any angle f32 can add to w = 1, down to subnormals.
    for s in [1e-20f32, 1e-25, 1e-30, 1e-38, 1e-41, 1e-44] {
        rows.push([2.0 * s, -3.0 * s, 6.0 * s, 1.0]);
    }
    let q = Soa::from_rows(&rows);
    for k in every_backend_and_mode() {
        let (axis, angle) = to_axis_angle(k, &q);
        for i in 0..rows.len() {
            let (wa, wt) = q64(q.row(i)).to_axis_angle();
            // Relative accuracy: the angle to a few ulp, the axis to the bound.
            assert_close_ulps(angle[i], wt, 4.0, &format!("{k:?}: angle of {:?}", rows[i]));
            if q.row(i)[0].abs() >= 1e-37 {
                assert!(
                    v64(axis.row(i)).max_abs_diff(wa) <= AXIS_BOUND.of(k),
                    "{k:?}: axis of {:?}: {:?}",
                    rows[i],
                    axis.row(i)
                );
            } else {
                // Subnormal components carry few bits; the axis is as good as they are.
                assert!(
                    v64(axis.row(i)).max_abs_diff(wa) <= 0.1,
                    "{k:?}: axis of {:?}: {:?}",
                    rows[i],
                    axis.row(i)
                );
            }
        }
    }
}

#[test]
fn antipodal_quaternions() {
    let mut rng = Rng(9);
    let rows: Vec<[f32; 4]> = (0..1000).map(|_| f32s(rng.unit_quat())).collect();
    let neg: Vec<[f32; 4]> = rows.iter().map(|q| q.map(|c| -c)).collect();
    let (q, nq) = (Soa::from_rows(&rows), Soa::from_rows(&neg));
    for k in every_backend_and_mode() {
        let (a, t) = to_axis_angle(k, &q);
        let (na, nt) = to_axis_angle(k, &nq);
        let (v, nv) = (quat_to_rotvec(k, &q), quat_to_rotvec(k, &nq));
        for i in 0..rows.len() {
            // −q gives (−u, 2π − θ): the same rotation.
            assert!(v64(a.row(i)).max_abs_diff(-v64(na.row(i))) == 0.0, "{k:?}: {:?}", rows[i]);
            assert!(
                (f64::from(t[i]) + f64::from(nt[i]) - 2.0 * PI).abs() <= 1e-6,
                "{k:?}: {} {}",
                t[i],
                nt[i]
            );
            // The shortest rotation vector is the same for both (w ≠ 0 here).
            assert_eq!(v.row(i), nv.row(i), "{k:?}: {:?}", rows[i]);
            assert!(v64(v.row(i)).length() <= PI + 1e-6);
        }
    }
}

#[test]
fn quat_to_axis_angle_bad_input() {
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let q = Soa::from_rows(&[
        [nan, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, nan],
        [inf, 0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0, inf],
    ]);
    for k in every_backend_and_mode() {
        let (axis, angle) = to_axis_angle(k, &q);
        assert!(axis.row(0).iter().all(|c| c.is_nan()) && angle[0].is_nan(), "{k:?}");
        assert!(
            v64(axis.row(1)).max_abs_diff(Vec3::unit_y()) <= 1e-7 && angle[1].is_nan(),
            "{k:?}: {:?}",
            axis.row(1)
        );
        assert!(axis.row(2).iter().all(|c| c.is_nan()) && angle[2].is_nan(), "{k:?}");
        assert!(angle[3] == 0.0, "{k:?}: angle {}", angle[3]);
        let v = quat_to_rotvec(k, &q);
        assert!(
            v.row(0).iter().all(|c| c.is_nan()) && v.row(1).iter().all(|c| c.is_nan()),
            "{k:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Edge cases: rotation vectors

#[test]
fn rotvec_to_quat_zero_tiny_and_near_pi() {
    let z = -0.0f32;
    for k in every_backend_and_mode() {
        // Zero and tiny vectors: (v/2, 1) exactly.
        let rows = [
            [0.0, 0.0, 0.0],
            [z, z, z],
            [1e-8, -2e-8, 3e-8],
            [1e-20, 0.0, 0.0],
            [1e-40, -1e-44, 0.0],
            [3e-5, 0.0, 4e-5],
        ];
        let q = rotvec_to_quat(k, &Soa::from_rows(&rows));
        for (i, v) in rows.iter().enumerate() {
            let want = r::rotvec_to_quat(v64(*v));
            for (c, w) in q.row(i).into_iter().zip(want.to_xyzw()) {
                assert_close_ulps(c, w, 2.0, &format!("{k:?}: rotvec {v:?}"));
            }
        }
        assert_eq!(q.row(0), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(q.row(3), [5e-21, 0.0, 0.0, 1.0]);
        // Near π, 2π, and a few turns: w ≈ 0, −1, ….
        let u = Vec3::new(1.0, 2.0, -2.0).normalize();
        let mut rows = Vec::new();
        for base in [PI, 2.0 * PI, 3.0 * PI, 4.0 * PI, 1e3, 1e5] {
            for d in [-1e-3, -1e-6, 0.0, 1e-6, 1e-3] {
                rows.push(f32s((u * (base + d)).to_array()));
            }
        }
        let v = Soa::from_rows(&rows);
        for (e, t) in rotvec_to_quat_errors(k, &v) {
            assert!(e <= rotvec_to_quat_bound(t), "{k:?}: {e:e} at |v| = {t}");
        }
    }
}

#[test]
fn rotvec_bad_input() {
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let v =
        Soa::from_rows(&[[nan, 0.0, 0.0], [0.0, inf, 0.0], [1e20, 0.0, 0.0], [-inf, -inf, -inf]]);
    for k in every_backend_and_mode() {
        let q = rotvec_to_quat(k, &v);
        for i in 0..4 {
            assert!(q.row(i).iter().all(|c| c.is_nan()), "{k:?}: {:?} → {:?}", v.row(i), q.row(i));
        }
    }
}

#[test]
fn quat_to_rotvec_identity_pi_and_signs() {
    let z = -0.0f32;
    let q = Soa::from_rows(&[
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, -1.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.6, 0.8, 0.0],
        [0.0, 0.6, 0.8, z],
        [0.0, 0.6, 0.8, -1e-30],
        [0.0, 0.6, 0.8, 1e-30],
        [0.0, 0.6, 0.8, -1e-7],
    ]);
    let p = core::f32::consts::PI;
    for k in every_backend_and_mode() {
        let v = quat_to_rotvec(k, &q);
        assert_eq!(v.row(0), [0.0; 3], "{k:?}");
        assert_eq!(v.row(1), [0.0; 3], "{k:?}");
        assert_eq!(v.row(2), [0.0; 3], "{k:?}");
        // w = ±0 is not flipped (as in the reference): +π·u for both.
        for i in [3, 4, 6] {
            let row = v.row(i);
            assert!(
                (row[1] - 0.6 * p).abs() <= 3e-7 && (row[2] - 0.8 * p).abs() <= 3e-7,
                "{k:?}: {row:?}"
            );
        }
        // w < 0: flipped, −π·u.
        for i in [5, 7] {
            let row = v.row(i);
            assert!(
                (row[1] + 0.6 * p).abs() <= 5e-7 && (row[2] + 0.8 * p).abs() <= 5e-7,
                "{k:?}: {row:?}"
            );
        }
        let e = quat_to_rotvec_error(k, &q);
        assert!(e <= QUAT_TO_ROTVEC_BOUND.of(k), "{k:?}: {e:e}");
    }
}

#[test]
fn rotvec_round_trips_near_zero_are_exact_to_ulps() {
    let mut rows = Vec::new();
    let u = Vec3::new(-3.0, 4.0, 12.0).normalize();
    for e in -30..=-3 {
        for m in [1.0, 4.0] {
            rows.push(f32s((u * (m * 10f64.powi(e))).to_array()));
        }
    }
    let v = Soa::from_rows(&rows);
    for k in every_backend_and_mode() {
        let back = quat_to_rotvec(k, &rotvec_to_quat(k, &v));
        for (i, row) in rows.iter().enumerate() {
            for (c, w) in back.row(i).into_iter().zip(*row) {
                assert_close_ulps(c, f64::from(w), 4.0, &format!("{k:?}: round trip of {:?}", row));
            }
        }
        // Straight from the quaternion of a tiny rotation: relative accuracy too.
        let q: Vec<[f32; 4]> =
            rows.iter().map(|v| f32s(r::rotvec_to_quat(v64(*v)).to_xyzw())).collect();
        let q = Soa::from_rows(&q);
        let got = quat_to_rotvec(k, &q);
        for i in 0..rows.len() {
            let want = r::quat_to_rotvec(q64(q.row(i)));
            for (c, w) in got.row(i).into_iter().zip(want.to_array()) {
                assert_close_ulps(c, w, 4.0, &format!("{k:?}: rotvec of {:?}", q.row(i)));
            }
        }
    }
}

#[test]
fn conversions_agree_with_each_other() {
    // axis_angle_to_quat(u, θ) = rotvec_to_quat(θ·u) and quat_to_rotvec = axis·angle after
    // flipping to w ≥ 0.
    let mut rng = Rng(17);
    let n = 2000;
    let mut axes = Vec::new();
    let mut angles = Vec::new();
    let mut rotvecs = Vec::new();
    for _ in 0..n {
        let q = rng.unit_quat();
        let u = Vec3::new(q[0], q[1], q[2]).normalize();
        let t = rng.uniform(0.0, PI);
        axes.push(f32s(u.to_array()));
        angles.push(t as f32);
        rotvecs.push(f32s((u * t).to_array()));
    }
    let (axes, rotvecs) = (Soa::from_rows(&axes), Soa::from_rows(&rotvecs));
    for k in every_backend_and_mode() {
        let a = to_quat(k, &axes, &angles);
        let b = rotvec_to_quat(k, &rotvecs);
        let v = quat_to_rotvec(k, &a);
        let (axis, angle) = to_axis_angle(k, &a);
        for (i, &t) in angle.iter().enumerate() {
            assert!(q64(a.row(i)).max_abs_diff(q64(b.row(i))) <= 1e-6, "{k:?}");
            let av = v64(axis.row(i)) * f64::from(t);
            assert!(av.max_abs_diff(v64(v.row(i))) <= 1e-6, "{k:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bit identity

/// Random vectors with zero, tiny, huge, subnormal and non-finite ones mixed in (so some
/// chunks take the rescaling path and others do not).
fn mixed_vec3(n: usize, rng: &mut Rng, len: f64) -> Vec<[f32; 3]> {
    const SPECIAL: [[f32; 3]; 8] = [
        [0.0, 0.0, 0.0],
        [1e-30, -2e-30, 5e-31],
        [1e-42, 0.0, 3e-44],
        [1e30, 2e30, -1e29],
        [f32::NAN, 1.0, 0.0],
        [f32::INFINITY, 0.0, 0.0],
        [-0.0, -0.0, 0.0],
        [1e-20, 1e-20, 1e-20],
    ];
    (0..n)
        .map(|_| {
            let r = rng.next_u64();
            if r.is_multiple_of(6) {
                SPECIAL[(r >> 8) as usize % SPECIAL.len()]
            } else {
                [0; 3].map(|_| rng.uniform(-len, len) as f32)
            }
        })
        .collect()
}

#[test]
fn deterministic_backends_bit_identical_to_scalar() {
    let mut rng = Rng(5);
    for n in LENGTHS {
        let axis = Soa::from_rows(&mixed_vec3(n, &mut rng, 2.0));
        let angle: Vec<f32> = (0..n)
            .map(|i| if i % 11 == 3 { f32::NAN } else { rng.uniform(-20.0, 20.0) as f32 })
            .collect();
        let rv = Soa::from_rows(&mixed_vec3(n, &mut rng, 5.0));
        let q = Soa::from_rows(
            &mixed_vec3(n, &mut rng, 1.0)
                .into_iter()
                .map(|[x, y, z]| [x, y, z, rng.uniform(-1.0, 1.0) as f32])
                .collect::<Vec<_>>(),
        );
        let s = scalar();
        let (q0, (a0, t0), r0, v0) = (
            to_quat(s, &axis, &angle),
            to_axis_angle(s, &q),
            rotvec_to_quat(s, &rv),
            quat_to_rotvec(s, &q),
        );
        for k in every_backend() {
            assert_bit_identical(
                &to_quat(k, &axis, &angle),
                &q0,
                &format!("{k:?} axis_angle_to_quat, n = {n}"),
            );
            let (a, t) = to_axis_angle(k, &q);
            assert_bit_identical(&a, &a0, &format!("{k:?} quat_to_axis_angle axis, n = {n}"));
            assert_bit_identical(
                &Soa { c: [t] },
                &Soa { c: [t0.clone()] },
                &format!("{k:?} quat_to_axis_angle angle, n = {n}"),
            );
            assert_bit_identical(
                &rotvec_to_quat(k, &rv),
                &r0,
                &format!("{k:?} rotvec_to_quat, n = {n}"),
            );
            assert_bit_identical(
                &quat_to_rotvec(k, &q),
                &v0,
                &format!("{k:?} quat_to_rotvec, n = {n}"),
            );
        }
    }
}

#[test]
fn a_lane_does_not_depend_on_its_neighbours() {
    // An ordinary element alone, and in a batch full of elements that take the rescaling
    // path (and the other way round): the same bits, on every backend, in both modes.
    let plain = [[0.3f32, -0.4, 0.5], [1e-30, 2e-30, 0.0], [1e30, 0.0, -2e30], [0.0, 0.0, 0.0]];
    for k in every_backend_and_mode() {
        for (p, other) in [(0, 1), (0, 2), (0, 3), (1, 0), (2, 0), (3, 0)] {
            let mut rows = vec![plain[other]; 40];
            rows[17] = plain[p];
            let batch = Soa::from_rows(&rows);
            let alone = Soa::from_rows(&[plain[p]]);
            let angle = vec![0.7f32; 40];
            let qb = to_quat(k, &batch, &angle);
            let qa = to_quat(k, &alone, &angle[..1]);
            assert_eq!(qb.row(17).map(canonical_bits), qa.row(0).map(canonical_bits), "{k:?}");
            let w: Vec<[f32; 4]> = rows.iter().map(|[x, y, z]| [*x, *y, *z, 0.5]).collect();
            let (ab, tb) = to_axis_angle(k, &Soa::from_rows(&w));
            let (aa, ta) = to_axis_angle(k, &Soa::from_rows(&w[17..18]));
            assert_eq!(ab.row(17).map(canonical_bits), aa.row(0).map(canonical_bits), "{k:?}");
            assert_eq!(canonical_bits(tb[17]), canonical_bits(ta[0]), "{k:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Accuracy over 10⁶ inputs

/// Inputs per accuracy test: 10⁶ (fewer under emulation: `common::samples`).
fn n() -> usize {
    common::samples(1_000_000)
}

/// Random unit axes times a length in 10^[−3, 3] (the kernel normalises them).
fn random_axes(n: usize, rng: &mut Rng) -> Soa<3> {
    Soa::from_rows(
        &(0..n)
            .map(|_| {
                let q = rng.unit_quat();
                let m = 10f64.powf(rng.uniform(-3.0, 3.0));
                f32s([q[0] * m, q[1] * m, q[2] * m])
            })
            .collect::<Vec<_>>(),
    )
}

#[test]
fn accuracy_axis_angle_to_quat() {
    let mut rng = Rng(31);
    for (range, seed) in [(4.0 * PI, 32), (2e5, 33)] {
        let axis = random_axes(n(), &mut rng);
        let mut a = Rng(seed);
        let angle: Vec<f32> = (0..n()).map(|_| a.uniform(-range, range) as f32).collect();
        for k in every_backend_and_mode() {
            let e = to_quat_error(k, &axis, &angle);
            eprintln!(
                "axis_angle_to_quat |θ| ≤ {range:.3e}, {:?} {:?}: max error {e:.3e} (bound {:e})",
                k.backend(),
                k.precision(),
                TO_QUAT_BOUND.of(k)
            );
            assert!(e <= TO_QUAT_BOUND.of(k), "{k:?}: {e:e}");
        }
    }
}

#[test]
fn accuracy_quat_to_axis_angle() {
    let mut rng = Rng(41);
    let q = Soa::from_rows(&(0..n()).map(|_| f32s(rng.unit_quat())).collect::<Vec<_>>());
    for k in every_backend_and_mode() {
        let (ea, et) = to_axis_angle_errors(k, &q);
        eprintln!(
            "quat_to_axis_angle, {:?} {:?}: max error axis {ea:.3e}, angle {et:.3e} (bounds {:e}, {ANGLE_BOUND:e})",
            k.backend(),
            k.precision(),
            AXIS_BOUND.of(k)
        );
        assert!(ea <= AXIS_BOUND.of(k) && et <= ANGLE_BOUND, "{k:?}: {ea:e} {et:e}");
    }
}

/// Rotation vectors `θ·u` for random unit `u`, `θ` uniform in `[0, max]`, every
/// `tiny_every`-th one (if not 0) with `θ` in 10^[−8, −1].
fn random_rotvecs(n: usize, rng: &mut Rng, max: f64, tiny_every: usize) -> Soa<3> {
    Soa::from_rows(
        &(0..n)
            .map(|i| {
                let q = rng.unit_quat();
                let u = Vec3::new(q[0], q[1], q[2]).normalize();
                let t = if tiny_every != 0 && i % tiny_every == 0 {
                    10f64.powf(rng.uniform(-8.0, -1.0))
                } else {
                    rng.uniform(0.0, max)
                };
                f32s((u * t).to_array())
            })
            .collect::<Vec<_>>(),
    )
}

/// Per element: the error, and `|v|` of the f32 input.
fn rotvec_to_quat_errors(k: Kernels, v: &Soa<3>) -> Vec<(f64, f64)> {
    let q = rotvec_to_quat(k, v);
    (0..v.len())
        .map(|i| {
            let vi = v64(v.row(i));
            let e = q64(q.row(i)).max_abs_diff(r::rotvec_to_quat(vi));
            (if e.is_nan() { f64::INFINITY } else { e }, vi.length())
        })
        .collect()
}

#[test]
fn accuracy_rotvec_to_quat() {
    let mut rng = Rng(51);
    let v = random_rotvecs(n(), &mut rng, 4.0 * PI, 8);
    let big = random_rotvecs(n(), &mut rng, 2e5, 0);
    for k in every_backend_and_mode() {
        let errs = rotvec_to_quat_errors(k, &v);
        let within =
            |m: f64| errs.iter().filter(|(_, t)| *t <= m).fold(0.0f64, |a, (e, _)| a.max(*e));
        let (e_pi, e_4pi) = (within(PI), within(4.0 * PI));
        let slope = rotvec_to_quat_errors(k, &big)
            .iter()
            .chain(&errs)
            .fold(0.0f64, |a, (e, t)| a.max((e - ROTVEC_TO_QUAT_BOUND).max(0.0) / t.max(1e-30)));
        eprintln!(
            "rotvec_to_quat, {:?} {:?}: max error {e_pi:.3e} for |v| ≤ π, {e_4pi:.3e} for |v| ≤ 4π; max (error − {ROTVEC_TO_QUAT_BOUND:e})/|v| {slope:.3e} for |v| ≤ 2e5",
            k.backend(),
            k.precision()
        );
        assert!(e_pi <= ROTVEC_TO_QUAT_BOUND, "{k:?}: {e_pi:e}");
        assert!(e_4pi <= ROTVEC_TO_QUAT_BOUND_4PI, "{k:?}: {e_4pi:e}");
        assert!(slope <= ROTVEC_TO_QUAT_SLOPE, "{k:?}: {slope:e}");
    }
}

#[test]
fn accuracy_quat_to_rotvec() {
    let mut rng = Rng(61);
    let q = Soa::from_rows(
        &(0..n())
            .map(|i| {
                // Every fourth one near π (|w| < 1e-3), every eighth near 0.
                let mut q = rng.unit_quat();
                match i % 8 {
                    0 => q[3] = rng.uniform(-1e-3, 1e-3),
                    4 => q[..3].iter_mut().for_each(|c| *c *= 1e-4),
                    _ => {}
                }
                f32s(q)
            })
            .collect::<Vec<_>>(),
    );
    for k in every_backend_and_mode() {
        let e = quat_to_rotvec_error(k, &q);
        eprintln!(
            "quat_to_rotvec, {:?} {:?}: max error {e:.3e} (bound {:e})",
            k.backend(),
            k.precision(),
            QUAT_TO_ROTVEC_BOUND.of(k)
        );
        assert!(e <= QUAT_TO_ROTVEC_BOUND.of(k), "{k:?}: {e:e}");
    }
}

// ---------------------------------------------------------------------------------------
// Length mismatches

#[test]
fn length_mismatch_is_an_error_and_writes_nothing() {
    let k = Kernels::new();
    let v3 = Soa::<3>::zeros(5);
    let q4 = Soa::<4>::zeros(5);
    let mut q_short = Soa::<4> { c: core::array::from_fn(|_| vec![7.0; 4]) };
    let mut v_short = Soa::<3> { c: core::array::from_fn(|_| vec![7.0; 4]) };
    let mut a_short = vec![7.0f32; 4];
    let angle5 = [0.5f32; 5];
    assert_eq!(
        k.axis_angle_to_quat(v3.vec3s(), &angle5[..4], q_short.quats_mut()),
        Err(Error::LengthMismatch { what: "angle", expected: 5, found: 4 })
    );
    assert_eq!(
        k.axis_angle_to_quat(v3.vec3s(), &angle5, q_short.quats_mut()),
        Err(Error::LengthMismatch { what: "out", expected: 5, found: 4 })
    );
    assert_eq!(
        k.quat_to_axis_angle(q4.quats(), v_short.vec3s_mut(), &mut [0.0; 5]),
        Err(Error::LengthMismatch { what: "axis", expected: 5, found: 4 })
    );
    let mut v5 = Soa::<3>::nans(5);
    assert_eq!(
        k.quat_to_axis_angle(q4.quats(), v5.vec3s_mut(), &mut a_short),
        Err(Error::LengthMismatch { what: "angle", expected: 5, found: 4 })
    );
    assert_eq!(
        k.rotvec_to_quat(v3.vec3s(), q_short.quats_mut()),
        Err(Error::LengthMismatch { what: "out", expected: 5, found: 4 })
    );
    assert_eq!(
        k.quat_to_rotvec(q4.quats(), v_short.vec3s_mut()),
        Err(Error::LengthMismatch { what: "out", expected: 5, found: 4 })
    );
    assert!(
        q_short
            .c
            .iter()
            .flatten()
            .chain(v_short.c.iter().flatten())
            .chain(&a_short)
            .all(|&x| x == 7.0)
    );
    assert!(v5.c.iter().flatten().all(|x| x.is_nan()));
}
