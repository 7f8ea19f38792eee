//! Quaternion reference: Hamilton product, inverse, exp/ln, rotating vectors, axis-angle and
//! matrix conversions, checked by identities, concrete values and glam.

use crate::common;

use common::{quat_distance, unit_quat, unit_vec3, vec3};
use core::f64::consts::{FRAC_PI_2, PI};
use proptest::prelude::*;
use quatlanes::reference::{Mat3, Quat, Vec3, rotation_x, rotation_y, rotation_z};

// glam's f64 types need its `f64` feature, which the dev-dependency does not enable, so glam's
// f32 types are the oracle: they are compared with our f32 instance (same precision).
type GQ = glam::Quat;

fn g(q: Quat<f32>) -> GQ {
    GQ::from_xyzw(q.x, q.y, q.z, q.w)
}
fn from_g(q: GQ) -> Quat<f32> {
    Quat::new(q.w, q.x, q.y, q.z)
}
fn gv(v: Vec3<f32>) -> glam::Vec3 {
    glam::Vec3::new(v.x, v.y, v.z)
}
fn from_gv(v: glam::Vec3) -> Vec3<f32> {
    Vec3::new(v.x, v.y, v.z)
}
fn gm(m: &Mat3<f32>) -> glam::Mat3 {
    glam::Mat3::from_cols_array_2d(&m.to_cols())
}
fn v32(v: Vec3<f64>) -> Vec3<f32> {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}
fn quat_distance32(a: Quat<f32>, b: Quat<f32>) -> f32 {
    a.max_abs_diff(b).min(a.max_abs_diff(-b))
}

/// General (non-unit) quaternions with components in [-3, 3].
fn any_quat() -> impl Strategy<Value = Quat<f64>> {
    (-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0)
        .prop_map(|(w, x, y, z)| Quat::new(w, x, y, z))
}

fn nonzero_quat() -> impl Strategy<Value = Quat<f64>> {
    any_quat().prop_filter("not too short", |q| q.norm() > 1e-2)
}

const I: Quat<f64> = Quat::new(0.0, 1.0, 0.0, 0.0);
const J: Quat<f64> = Quat::new(0.0, 0.0, 1.0, 0.0);
const K: Quat<f64> = Quat::new(0.0, 0.0, 0.0, 1.0);
const ONE: Quat<f64> = Quat::new(1.0, 0.0, 0.0, 0.0);

#[test]
fn hamilton_basis_products() {
    assert_eq!(I * J, K);
    assert_eq!(J * K, I);
    assert_eq!(K * I, J);
    assert_eq!(J * I, -K);
    assert_eq!(K * J, -I);
    assert_eq!(I * K, -J);
    assert_eq!(I * I, -ONE);
    assert_eq!(J * J, -ONE);
    assert_eq!(K * K, -ONE);
    assert_eq!(I * J * K, -ONE);
    assert_eq!(ONE * I, I);
    assert_eq!(I * ONE, I);
    // A concrete full product: (1 + 2i + 3j + 4k)(5 + 6i + 7j + 8k) = −60 + 12i + 30j + 24k.
    let a = Quat::new(1.0, 2.0, 3.0, 4.0);
    let b = Quat::new(5.0, 6.0, 7.0, 8.0);
    assert_eq!(a * b, Quat::new(-60.0, 12.0, 30.0, 24.0));
    assert_eq!(b * a, Quat::new(-60.0, 20.0, 14.0, 32.0));
}

#[test]
fn rotation_by_90_degrees_concrete() {
    let h = core::f64::consts::FRAC_1_SQRT_2;
    let rz = Quat::from_axis_angle(Vec3::unit_z(), FRAC_PI_2);
    assert!(rz.max_abs_diff(Quat::new(h, 0.0, 0.0, h)) < 1e-15);
    let e = |a: Vec3<f64>, b: Vec3<f64>| assert!(a.max_abs_diff(b) < 1e-15, "{a:?} vs {b:?}");
    e(rz.rotate_vec3(Vec3::unit_x()), Vec3::unit_y());
    e(rz.rotate_vec3(Vec3::unit_y()), -Vec3::unit_x());
    e(rz.rotate_vec3(Vec3::unit_z()), Vec3::unit_z());
    let rx = Quat::from_axis_angle(Vec3::unit_x(), FRAC_PI_2);
    e(rx.rotate_vec3(Vec3::unit_y()), Vec3::unit_z());
    let ry = Quat::from_axis_angle(Vec3::unit_y(), FRAC_PI_2);
    e(ry.rotate_vec3(Vec3::unit_z()), Vec3::unit_x());
    // inverse rotation goes back
    e(rz.inverse_rotate_vec3(Vec3::unit_y()), Vec3::unit_x());
    // Rx then Rz: (rz * rx) takes y to z (rx), z stays (rz).
    e((rz * rx).rotate_vec3(Vec3::unit_y()), Vec3::unit_z());
    // Rz then Rx: (rx * rz) takes x to y (rz), then y to z (rx).
    e((rx * rz).rotate_vec3(Vec3::unit_x()), Vec3::unit_z());
    // and the opposite order takes x to y.
    e((rz * rx).rotate_vec3(Vec3::unit_x()), Vec3::unit_y());
}

#[test]
fn from_axis_angle_matches_elementary_rotations() {
    for &a in &[0.3, -1.2, 2.9, PI] {
        let pairs = [
            (Vec3::unit_x(), rotation_x(a)),
            (Vec3::unit_y(), rotation_y(a)),
            (Vec3::unit_z(), rotation_z(a)),
        ];
        for (axis, m) in pairs {
            let q = Quat::from_axis_angle(axis, a);
            assert!(q.to_mat3().max_abs_diff(&m) < 1e-15);
            // a non-unit axis is normalised
            let q2 = Quat::from_axis_angle(axis * 7.5, a);
            assert!(q2.max_abs_diff(q) < 1e-16);
        }
    }
    // zero axis: identity, whatever the angle
    assert_eq!(Quat::from_axis_angle(Vec3::zero(), 1.0), Quat::identity());
    // tiny and huge axes are normalised without underflow/overflow
    let tiny = Quat::from_axis_angle(Vec3::new(1e-300, 0.0, 0.0), FRAC_PI_2);
    assert!(tiny.max_abs_diff(Quat::from_axis_angle(Vec3::unit_x(), FRAC_PI_2)) < 1e-16);
    let huge = Quat::from_axis_angle(Vec3::new(0.0, 1e300, 1e300), 1.0);
    let expect = Quat::from_axis_angle(Vec3::new(0.0, 1.0, 1.0), 1.0);
    assert!(huge.max_abs_diff(expect) < 1e-16);
    // NaN in, NaN out
    assert!(Quat::from_axis_angle(Vec3::new(0.0, f64::NAN, 0.0), 1.0).x.is_nan());
    assert!(Quat::from_axis_angle(Vec3::unit_x(), f64::NAN).w.is_nan());
}

#[test]
fn inverse_concrete() {
    assert_eq!(Quat::new(2.0, 0.0, 0.0, 0.0).inverse(), Quat::new(0.5, 0.0, 0.0, 0.0));
    assert_eq!(I.inverse(), -I);
    let q = Quat::new(1.0, 1.0, 1.0, 1.0);
    assert_eq!(q.inverse(), Quat::new(0.25, -0.25, -0.25, -0.25));
    assert!(Quat::new(0.0f64, 0.0, 0.0, 0.0).inverse().w.is_nan());
}

#[test]
fn exp_ln_concrete() {
    let e = |a: Quat<f64>, b: Quat<f64>| assert!(a.max_abs_diff(b) < 1e-15, "{a:?} vs {b:?}");
    e(Quat::new(0.0, FRAC_PI_2, 0.0, 0.0).exp(), I);
    e(Quat::new(0.0, 0.0, 0.0, FRAC_PI_2).exp(), K);
    e(Quat::new(0.0, 0.0, PI, 0.0).exp(), -ONE);
    e(Quat::new(1.0, 0.0, 0.0, 0.0).exp(), Quat::new(core::f64::consts::E, 0.0, 0.0, 0.0));
    // e^(1 + π/2 j) = e·j
    e(Quat::new(1.0, 0.0, FRAC_PI_2, 0.0).exp(), J.scale(core::f64::consts::E));
    e(I.ln(), Quat::new(0.0, FRAC_PI_2, 0.0, 0.0));
    e(J.scale(2.0).ln(), Quat::new(2f64.ln(), 0.0, FRAC_PI_2, 0.0));
    e(Quat::new(-1.0, 0.0, 0.0, 0.0).ln(), Quat::new(0.0, PI, 0.0, 0.0));
    e(Quat::new(3.0, 0.0, 0.0, 0.0).ln(), Quat::new(3f64.ln(), 0.0, 0.0, 0.0));
    // (1 + i)/√2 = exp(π/4 i); scalar ln √2
    let q = Quat::new(1.0, 1.0, 0.0, 0.0);
    e(q.ln(), Quat::new(0.5 * 2f64.ln(), PI / 4.0, 0.0, 0.0));
    // the negative-w side: ln(−1 + i) has vector angle 3π/4
    let q = Quat::new(-1.0, 1.0, 0.0, 0.0);
    e(q.ln(), Quat::new(0.5 * 2f64.ln(), 3.0 * PI / 4.0, 0.0, 0.0));
    // zero quaternion: −∞ scalar, no NaN in the vector part
    let z = Quat::new(0.0, 0.0, 0.0, 0.0).ln();
    assert!(z.w == f64::NEG_INFINITY && z.x == 0.0 && z.y == 0.0 && z.z == 0.0);
    // tiny vectors: exp(v) = 1 + v exactly, ln(1 + v) = v exactly
    let v = Quat::new(0.0, 1e-12, -3e-13, 2e-12);
    assert_eq!(v.exp(), ONE + v);
    assert_eq!((ONE + v).ln(), v);
    // NaN
    assert!(Quat::new(f64::NAN, 0.0, 0.0, 0.0).exp().w.is_nan());
    assert!(Quat::new(0.0, f64::NAN, 0.0, 0.0).exp().x.is_nan());
    assert!(Quat::new(1.0, f64::NAN, 0.0, 0.0).ln().x.is_nan());
}

#[test]
fn to_axis_angle_concrete() {
    let (axis, angle) = Quat::<f64>::identity().to_axis_angle();
    assert_eq!((axis, angle), (Vec3::unit_x(), 0.0));
    let (axis, angle) = (-Quat::<f64>::identity()).to_axis_angle();
    assert_eq!(axis, Vec3::unit_x());
    assert!((angle - 2.0 * PI).abs() < 1e-15);
    let q = Quat::from_axis_angle(Vec3::new(0.0, 0.0, -2.0), 0.5f64);
    let (axis, angle) = q.to_axis_angle();
    assert!(axis.max_abs_diff(-Vec3::unit_z()) < 1e-15);
    assert!((angle - 0.5).abs() < 1e-15);
    // −q: opposite axis, angle 2π − θ (the same rotation)
    let (axis, angle) = (-q).to_axis_angle();
    assert!(axis.max_abs_diff(Vec3::unit_z()) < 1e-15);
    assert!((angle - (2.0 * PI - 0.5)).abs() < 1e-14);
    // tiny angle, accurate via atan2
    let q = Quat::from_axis_angle(Vec3::unit_y(), 1e-9f64);
    let (axis, angle) = q.to_axis_angle();
    assert_eq!(axis, Vec3::unit_y());
    assert!((angle - 1e-9).abs() < 1e-24);
    // NaN
    let (axis, angle) = Quat::new(f64::NAN, 0.1, 0.0, 0.0).to_axis_angle();
    assert!(angle.is_nan() && !axis.x.is_nan());
    let (axis, angle) = Quat::new(0.5, f64::NAN, 0.0, 0.0).to_axis_angle();
    assert!(angle.is_nan() && axis.x.is_nan());
}

/// Rotation of angle `a` about unit `u`, as a matrix built from the quaternion.
fn rot(u: Vec3<f64>, a: f64) -> Mat3<f64> {
    Quat::from_axis_angle(u, a).to_mat3()
}

fn check_from_mat3(q: Quat<f64>, tol: f64) {
    let m = q.to_mat3();
    let back = Quat::from_mat3(&m);
    assert!(back.w >= 0.0, "{back:?}");
    assert!((back.norm() - 1.0).abs() < 1e-15);
    assert!(quat_distance(back, q) < tol, "{q:?} -> {back:?}");
    assert!(back.to_mat3().max_abs_diff(&m) < tol);
}

#[test]
fn from_mat3_every_branch() {
    let h = core::f64::consts::FRAC_1_SQRT_2;
    // trace largest
    let m = rot(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.4);
    assert!(m.m[0][0] + m.m[1][1] + m.m[2][2] > m.m[0][0].max(m.m[1][1]).max(m.m[2][2]));
    check_from_mat3(Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0), 0.4), 1e-15);
    assert_eq!(Quat::from_mat3(&Mat3::<f64>::identity()), Quat::identity());
    // m00 largest: rotations by about π about x; exact values at π
    let rx_pi = Mat3::from_rows([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
    assert_eq!(Quat::from_mat3(&rx_pi), I);
    let ry_pi = Mat3::from_rows([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
    assert_eq!(Quat::from_mat3(&ry_pi), J);
    let rz_pi = Mat3::from_rows([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert_eq!(Quat::from_mat3(&rz_pi), K);
    // Rz(90°) exactly: (1 + k)/√2 — checks the sign of the off-diagonal differences.
    let rz90 = Mat3::from_rows([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    assert!(
        Quat::from_mat3(&rz90).max_abs_diff(Quat::new(h, 0.0, 0.0, h)) < 3e-16,
        "{:?}",
        Quat::from_mat3(&rz90)
    );
    let rx90 = Mat3::from_rows([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]);
    assert!(Quat::from_mat3(&rx90).max_abs_diff(Quat::new(h, h, 0.0, 0.0)) < 3e-16);
    let ry90 = Mat3::from_rows([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]);
    assert!(Quat::from_mat3(&ry90).max_abs_diff(Quat::new(h, 0.0, h, 0.0)) < 3e-16);
    for &d in &[0.0, 1e-8, 0.1, 1.0] {
        let a = PI - d;
        for (u, k) in [
            (Vec3::new(1.0, 0.2, -0.1), 0),
            (Vec3::new(0.3, -1.0, 0.2), 1),
            (Vec3::new(-0.1, 0.2, 1.0), 2),
            (Vec3::new(1.0, 1.0, 1.0), 0),
            (Vec3::new(-1.0, 1.0, 0.0), 0),
            (Vec3::new(0.0, 1.0, -1.0), 1),
        ] {
            let q = Quat::from_axis_angle(u, a);
            let m = q.to_mat3();
            let diag = [m.m[0][0], m.m[1][1], m.m[2][2]];
            let trace = diag[0] + diag[1] + diag[2];
            let largest = diag.iter().cloned().fold(f64::MIN, f64::max);
            assert!(largest > trace, "the trace branch would be taken");
            assert!(diag[k] >= largest - 1e-15, "branch {k} expected for {u:?} {a}");
            check_from_mat3(q, 1e-15);
        }
    }
}

#[test]
fn from_mat3_slightly_non_orthogonal() {
    let q = Quat::from_axis_angle(Vec3::new(0.3, -0.5, 0.8), 2.2f64);
    let mut m = q.to_mat3();
    let e = [[1e-6, -2e-6, 0.5e-6], [3e-7, -1e-6, 2e-6], [-1.5e-6, 1e-6, 1e-6]];
    for (row, erow) in m.m.iter_mut().zip(e) {
        for (v, d) in row.iter_mut().zip(erow) {
            *v += d;
        }
    }
    let back = Quat::from_mat3(&m);
    assert!((back.norm() - 1.0).abs() < 1e-15);
    assert!(quat_distance(back, q) < 1e-5);
    // NaN in, NaN out
    let mut m = q.to_mat3();
    m.m[1][2] = f64::NAN;
    assert!(Quat::from_mat3(&m).w.is_nan());
}

#[test]
fn f32_instance_works() {
    let q = Quat::<f32>::from_axis_angle(Vec3::unit_z(), core::f32::consts::FRAC_PI_2);
    let v = q.rotate_vec3(Vec3::unit_x());
    assert!(v.max_abs_diff(Vec3::unit_y()) < 1e-6);
    let back = Quat::from_mat3(&q.to_mat3());
    assert!(back.max_abs_diff(q) < 1e-6);
    assert!(q.ln().exp().max_abs_diff(q) < 1e-6);
    assert!((q * q.inverse()).max_abs_diff(Quat::identity()) < 1e-6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn product_is_associative_and_multiplicative(a in any_quat(), b in any_quat(), c in any_quat()) {
        let l = (a * b) * c;
        let r = a * (b * c);
        prop_assert!(l.max_abs_diff(r) < 1e-12);
        prop_assert!(((a * b).norm() - a.norm() * b.norm()).abs() < 1e-12);
        // conjugate reverses order: (ab)* = b* a*
        prop_assert!((a * b).conjugate().max_abs_diff(b.conjugate() * a.conjugate()) < 1e-13);
    }

    #[test]
    fn product_matches_glam(a in any_quat(), b in any_quat()) {
        let (a, b) = (a.cast::<f32>(), b.cast::<f32>());
        prop_assert!((a * b).max_abs_diff(from_g(g(a) * g(b))) < 1e-5);
    }

    #[test]
    fn product_applies_right_factor_first(a in unit_quat(), b in unit_quat(), v in vec3()) {
        let lhs = (a * b).to_mat3();
        let rhs = a.to_mat3() * b.to_mat3();
        prop_assert!(lhs.max_abs_diff(&rhs) < 1e-14);
        let w1 = (a * b).rotate_vec3(v);
        let w2 = a.rotate_vec3(b.rotate_vec3(v));
        prop_assert!(w1.max_abs_diff(w2) < 1e-13);
        prop_assert!(((a * b).norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn rotate_vec3_matches_matrix_and_glam(q in unit_quat(), v in vec3()) {
        let r = q.rotate_vec3(v);
        prop_assert!(r.max_abs_diff(q.to_mat3().mul_vec3(v)) < 1e-13);
        let (q32, v32) = (q.cast::<f32>(), v32(v));
        prop_assert!(q32.rotate_vec3(v32).max_abs_diff(from_gv(g(q32).mul_vec3(gv(v32)))) < 1e-5);
        // q and −q rotate alike
        prop_assert!(r.max_abs_diff((-q).rotate_vec3(v)) < 1e-13);
        prop_assert!(q.to_mat3().max_abs_diff(&(-q).to_mat3()) == 0.0);
        // length preserved, inverse undoes it
        prop_assert!((r.length() - v.length()).abs() < 1e-13);
        prop_assert!(q.inverse_rotate_vec3(r).max_abs_diff(v) < 1e-13);
        prop_assert!(q.inverse_rotate_vec3(v).max_abs_diff(q.conjugate().rotate_vec3(v)) < 1e-13);
    }

    #[test]
    fn inverse_of_general_quaternions(q in nonzero_quat()) {
        let one = Quat::identity();
        prop_assert!((q * q.inverse()).max_abs_diff(one) < 1e-12);
        prop_assert!((q.inverse() * q).max_abs_diff(one) < 1e-12);
        let u = q.normalize();
        // glam's inverse is the conjugate (it assumes unit input)
        let q32 = u.cast::<f32>();
        prop_assert!(q32.inverse().max_abs_diff(from_g(g(q32).inverse())) < 1e-6);
        prop_assert!(u.inverse().max_abs_diff(u.conjugate()) < 1e-15);
    }

    #[test]
    fn exp_of_ln_is_identity(q in nonzero_quat()) {
        let r = q.ln().exp();
        prop_assert!(r.max_abs_diff(q) < 1e-13 * q.norm().max(1.0), "{:?} -> {:?}", q, r);
    }

    #[test]
    fn ln_of_exp_is_identity(w in -3.0f64..3.0, u in unit_vec3(), a in 0.0f64..(PI - 1e-6)) {
        let v = u * a;
        let q = Quat::new(w, v.x, v.y, v.z);
        let r = q.exp().ln();
        prop_assert!(r.max_abs_diff(q) < 1e-12, "{:?} -> {:?}", q, r);
        // a unit quaternion's logarithm is pure, with the half angle
        let unit = Quat::pure(v).exp();
        prop_assert!((unit.norm() - 1.0).abs() < 1e-15);
        // A few roundings apart (the norm |v|, v/|v|, the sine near π): measured ≤ 1.25e-15
        // over 60 000 cases (1e-15, the earlier bound, failed once in CI).
        prop_assert!(unit.max_abs_diff(Quat::from_axis_angle(u, 2.0 * a)) < 4e-15);
    }

    #[test]
    fn axis_angle_matches_glam(u in unit_vec3(), a in -10.0f64..10.0) {
        let q = Quat::from_axis_angle(u, a);
        let (u32, a32) = (v32(u), a as f32);
        let q32 = Quat::from_axis_angle(u32, a32);
        prop_assert!(q32.max_abs_diff(from_g(GQ::from_axis_angle(gv(u32), a32))) < 1e-6);
        prop_assert!(q32.max_abs_diff(q.cast()) < 1e-5);
        let (axis, angle) = q.to_axis_angle();
        let (ga, gang) = g(q.cast()).to_axis_angle();
        prop_assert!(v32(axis).max_abs_diff(from_gv(ga)) < 1e-4);
        prop_assert!((angle as f32 - gang).abs() < 1e-5);
        prop_assert!((0.0..=2.0 * PI).contains(&angle));
        // round trip
        prop_assert!(Quat::from_axis_angle(axis, angle).max_abs_diff(q) < 1e-14);
    }

    #[test]
    fn from_mat3_round_trip(q in unit_quat()) {
        check_from_mat3(q, 1e-14);
        let back = Quat::from_mat3(&q.to_mat3());
        let m32 = q.to_mat3().cast::<f32>();
        let glam = from_g(GQ::from_mat3(&gm(&m32)));
        prop_assert!(quat_distance32(Quat::from_mat3(&m32), glam) < 1e-6);
        prop_assert!(quat_distance32(back.cast(), glam) < 1e-6);
    }

    #[test]
    fn from_mat3_near_pi(u in unit_vec3(), d in 0.0f64..0.5) {
        let q = Quat::from_axis_angle(u, PI - d);
        check_from_mat3(q, 1e-14);
    }
}
