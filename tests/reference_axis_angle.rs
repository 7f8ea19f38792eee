//! Axis-angle and rotation vectors: the Rodrigues matrix, its inverse near 0 and near π,
//! rotation vectors both ways, against the quaternion path, concrete values and glam (f32).

use crate::common;

use common::{angle, unit_quat, unit_vec3, vec3};
use core::f64::consts::{FRAC_PI_2, PI};
use proptest::prelude::*;
use quatlanes::reference::{
    Mat3, Quat, Vec3, axis_angle_to_mat3, cross_matrix, mat3_to_axis_angle, mat3_to_rotvec,
    quat_to_rotvec, rotation_x, rotation_y, rotation_z, rotvec_to_mat3, rotvec_to_quat,
};

fn assert_mat(a: &Mat3<f64>, b: &Mat3<f64>, tol: f64) {
    assert!(a.max_abs_diff(b) < tol, "{a:?}\nvs\n{b:?}");
}

fn assert_vec(a: Vec3<f64>, b: Vec3<f64>, tol: f64) {
    assert!(a.max_abs_diff(b) < tol, "{a:?} vs {b:?}");
}

#[test]
fn cross_matrix_is_the_cross_product() {
    let v = Vec3::new(1.0, -2.0, 3.0);
    let w = Vec3::new(0.5, 4.0, -1.0);
    assert_eq!(cross_matrix(v).mul_vec3(w), v.cross(w));
    assert_eq!(cross_matrix(Vec3::<f64>::unit_z()).mul_vec3(Vec3::unit_x()), Vec3::unit_y());
}

#[test]
fn rodrigues_concrete() {
    let rz90 = Mat3::from_rows([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    assert_mat(&axis_angle_to_mat3(Vec3::unit_z(), FRAC_PI_2), &rz90, 1e-15);
    let rx90 = Mat3::from_rows([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]);
    assert_mat(&axis_angle_to_mat3(Vec3::unit_x(), FRAC_PI_2), &rx90, 1e-15);
    let ry90 = Mat3::from_rows([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]);
    assert_mat(&axis_angle_to_mat3(Vec3::unit_y(), FRAC_PI_2), &ry90, 1e-15);
    for &a in &[0.7, -2.5, 3.0] {
        assert_mat(&axis_angle_to_mat3(Vec3::unit_x(), a), &rotation_x(a), 1e-15);
        assert_mat(&axis_angle_to_mat3(Vec3::unit_y(), a), &rotation_y(a), 1e-15);
        assert_mat(&axis_angle_to_mat3(Vec3::unit_z() * 3.0, a), &rotation_z(a), 1e-15);
    }
    // 120° about (1, 1, 1) permutes the axes cyclically: x → y → z → x.
    let r = axis_angle_to_mat3(Vec3::new(1.0, 1.0, 1.0), 2.0 * PI / 3.0);
    let perm = Mat3::from_rows([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert_mat(&r, &perm, 1e-15);
    // zero axis → identity; NaN → NaN
    assert_eq!(axis_angle_to_mat3(Vec3::zero(), 1.0), Mat3::identity());
    assert!(axis_angle_to_mat3(Vec3::unit_x(), f64::NAN).m[1][1].is_nan());
    assert!(axis_angle_to_mat3(Vec3::new(f64::NAN, 0.0, 0.0), 1.0).m[1][1].is_nan());
    // tiny angle: the (1 − cos θ) term is not lost
    let r = axis_angle_to_mat3(Vec3::unit_z(), 1e-5);
    assert_eq!(r.m[0][0], 1.0 - 0.5e-10);
}

#[test]
fn mat3_to_axis_angle_concrete() {
    let (u, a) = mat3_to_axis_angle(&Mat3::<f64>::identity());
    assert_eq!((u, a), (Vec3::unit_x(), 0.0));
    let (u, a) = mat3_to_axis_angle(&rotation_z(FRAC_PI_2));
    assert_vec(u, Vec3::unit_z(), 1e-16);
    assert!((a - FRAC_PI_2).abs() < 1e-15);
    // negative angle → positive angle about the opposite axis
    let (u, a) = mat3_to_axis_angle(&rotation_y(-0.3));
    assert_vec(u, -Vec3::unit_y(), 1e-16);
    assert!((a - 0.3).abs() < 1e-15);
    // angle > π → 2π − angle about the opposite axis
    let (u, a) = mat3_to_axis_angle(&rotation_x(1.5 * PI));
    assert_vec(u, -Vec3::unit_x(), 1e-15);
    assert!((a - FRAC_PI_2).abs() < 1e-15);
    // exactly π about x, y, z: the axis with its largest component positive
    let rx = Mat3::from_rows([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
    assert_eq!(mat3_to_axis_angle(&rx), (Vec3::unit_x(), PI));
    let ry = Mat3::from_rows([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
    assert_eq!(mat3_to_axis_angle(&ry), (Vec3::unit_y(), PI));
    let rz = Mat3::from_rows([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert_eq!(mat3_to_axis_angle(&rz), (Vec3::unit_z(), PI));
    // cyclic permutation: 120° about (1,1,1)/√3
    let perm = Mat3::from_rows([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let (u, a) = mat3_to_axis_angle(&perm);
    assert_vec(u, Vec3::new(1.0, 1.0, 1.0).normalize(), 1e-15);
    assert!((a - 2.0 * PI / 3.0).abs() < 1e-15);
    // NaN
    let mut m = rotation_z(0.5);
    m.m[0][0] = f64::NAN;
    assert!(mat3_to_axis_angle(&m).1.is_nan());
}

/// Checks that `mat3_to_axis_angle` of the rotation by `a ∈ [0, π]` about `u` recovers `u`
/// (up to sign only when `allow_flip`) and `a`, to the given tolerances.
fn check_round_trip(u: Vec3<f64>, a: f64, axis_tol: f64, angle_tol: f64, allow_flip: bool) {
    for m in [axis_angle_to_mat3(u, a), Quat::from_axis_angle(u, a).to_mat3()] {
        let (v, b) = mat3_to_axis_angle(&m);
        assert!((b - a).abs() <= angle_tol, "angle {b} vs {a} (axis {u:?})");
        assert!((0.0..=PI).contains(&b));
        assert!((v.length() - 1.0).abs() < 1e-15);
        let d = v.max_abs_diff(u);
        let d = if allow_flip { d.min(v.max_abs_diff(-u)) } else { d };
        assert!(d <= axis_tol, "axis {v:?} vs {u:?} at angle {a}: {d}");
    }
}

#[test]
fn round_trip_near_zero_and_pi_fixed_axes() {
    let axes = [
        Vec3::unit_x(),
        Vec3::unit_y(),
        Vec3::unit_z(),
        Vec3::new(1.0, 1.0, 1.0).normalize(),
        Vec3::new(0.2, -0.9, 0.4).normalize(),
        Vec3::new(-0.6, 0.0, -0.8),
    ];
    for u in axes {
        for &a in &[1e-12, 1e-8, 1e-5, 1e-3] {
            check_round_trip(u, a, 1e-12, 1e-15 * a, false);
        }
        for &d in &[1e-3, 1e-5, 1e-8] {
            check_round_trip(u, PI - d, 1e-14, 1e-15, false);
        }
        check_round_trip(u, PI, 1e-14, 1e-15, true);
    }
}

#[test]
fn rotvec_concrete() {
    // rotation vector (0, 0, π/2): Rz(90°)
    let v = Vec3::new(0.0, 0.0, FRAC_PI_2);
    assert_mat(&rotvec_to_mat3(v), &rotation_z(FRAC_PI_2), 1e-15);
    let h = core::f64::consts::FRAC_1_SQRT_2;
    assert!(rotvec_to_quat(v).max_abs_diff(Quat::new(h, 0.0, 0.0, h)) < 3e-16);
    assert_vec(rotvec_to_quat(v).rotate_vec3(Vec3::unit_x()), Vec3::unit_y(), 1e-15);
    assert_vec(mat3_to_rotvec(&rotation_y(-1.0)), Vec3::new(0.0, -1.0, 0.0), 1e-15);
    // zero and tiny vectors are exact
    assert_eq!(rotvec_to_quat(Vec3::<f64>::zero()), Quat::identity());
    assert_eq!(quat_to_rotvec(Quat::<f64>::identity()), Vec3::zero());
    assert_eq!(rotvec_to_mat3(Vec3::<f64>::zero()), Mat3::identity());
    assert_eq!(mat3_to_rotvec(&Mat3::<f64>::identity()), Vec3::zero());
    let tiny = Vec3::new(3e-10, -1e-10, 2e-10);
    let q = rotvec_to_quat(tiny);
    assert_eq!(q, Quat::new(1.0, 1.5e-10, -0.5e-10, 1e-10));
    assert_eq!(quat_to_rotvec(q), tiny);
    assert_vec(mat3_to_rotvec(&rotvec_to_mat3(tiny)), tiny, 1e-25);
    let sub = Vec3::new(1e-300, 0.0, -2e-300);
    assert_eq!(quat_to_rotvec(rotvec_to_quat(sub)), sub);
    // shortest: a quaternion with w < 0 (270° about +x) is 90° about −x
    let q = Quat::from_axis_angle(Vec3::unit_x(), 1.5 * PI);
    assert!(q.w < 0.0);
    assert_vec(quat_to_rotvec(q), Vec3::new(-FRAC_PI_2, 0.0, 0.0), 1e-15);
    // the norm does not matter
    assert_vec(quat_to_rotvec(q.scale(3.0)), Vec3::new(-FRAC_PI_2, 0.0, 0.0), 1e-15);
    // NaN
    assert!(rotvec_to_quat(Vec3::new(f64::NAN, 0.0, 0.0)).w.is_nan());
    assert!(quat_to_rotvec(Quat::new(1.0, f64::NAN, 0.0, 0.0)).x.is_nan());
    assert!(rotvec_to_mat3(Vec3::new(0.0, f64::NAN, 0.0)).m[0][0].is_nan());
}

#[test]
fn f32_instance_and_glam() {
    let v = Vec3::new(0.3f32, -1.1, 0.7);
    let q = rotvec_to_quat(v);
    let gq = glam::Quat::from_scaled_axis(glam::Vec3::new(v.x, v.y, v.z));
    assert!(q.max_abs_diff(Quat::new(gq.w, gq.x, gq.y, gq.z)) < 1e-6);
    let back = quat_to_rotvec(q);
    let gb = gq.to_scaled_axis();
    assert!(back.max_abs_diff(Vec3::new(gb.x, gb.y, gb.z)) < 1e-5);
    assert!(back.max_abs_diff(v) < 1e-5);
    assert!(mat3_to_rotvec(&rotvec_to_mat3(v)).max_abs_diff(v) < 1e-5);
    let r = axis_angle_to_mat3(Vec3::unit_z(), core::f32::consts::FRAC_PI_2);
    assert!(r.mul_vec3(Vec3::unit_x()).max_abs_diff(Vec3::unit_y()) < 1e-6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn rodrigues_equals_quaternion_matrix(axis in vec3(), a in angle()) {
        prop_assume!(axis.length() > 1e-3);
        let r = axis_angle_to_mat3(axis, a);
        let q = Quat::from_axis_angle(axis, a);
        prop_assert!(r.max_abs_diff(&q.to_mat3()) < 1e-14);
        // R v = v cos θ + (u × v) sin θ + u (u·v)(1 − cos θ), the vector form
        let u = axis.normalize();
        let v = Vec3::new(0.3, -0.7, 1.1);
        let expect = v * a.cos() + u.cross(v) * a.sin() + u * (u.dot(v) * (1.0 - a.cos()));
        prop_assert!(r.mul_vec3(v).max_abs_diff(expect) < 1e-14);
        prop_assert!((r.determinant() - 1.0).abs() < 1e-14);
        prop_assert!((r.transpose() * r).max_abs_diff(&Mat3::identity()) < 1e-14);
    }

    #[test]
    fn axis_angle_round_trip(u in unit_vec3(), a in 0.0f64..PI) {
        check_round_trip(u, a, 1e-11, 1e-14, false);
    }

    #[test]
    fn round_trip_near_zero(u in unit_vec3(), e in -12.0f64..-3.0) {
        let a = 10f64.powf(e);
        check_round_trip(u, a, 1e-12, 1e-15 * a, false);
    }

    #[test]
    fn round_trip_near_pi(u in unit_vec3(), e in -12.0f64..-2.0) {
        check_round_trip(u, PI - 10f64.powf(e), 1e-13, 2e-15, false);
        check_round_trip(u, PI, 1e-14, 2e-15, true);
    }

    #[test]
    fn mat3_to_axis_angle_any_rotation(q in unit_quat()) {
        let m = q.to_mat3();
        let (u, a) = mat3_to_axis_angle(&m);
        prop_assert!((0.0..=PI).contains(&a));
        prop_assert!(axis_angle_to_mat3(u, a).max_abs_diff(&m) < 1e-14);
    }

    #[test]
    fn rotvec_round_trips(u in unit_vec3(), a in 0.0f64..(PI - 1e-3)) {
        let v = u * a;
        let q = rotvec_to_quat(v);
        prop_assert!(q.max_abs_diff(Quat::from_axis_angle(u, a)) < 1e-15);
        prop_assert!(rotvec_to_mat3(v).max_abs_diff(&axis_angle_to_mat3(u, a)) < 1e-14);
        prop_assert!(rotvec_to_mat3(v).max_abs_diff(&q.to_mat3()) < 1e-14);
        prop_assert!(quat_to_rotvec(q).max_abs_diff(v) < 1e-14);
        prop_assert!(quat_to_rotvec(-q).max_abs_diff(v) < 1e-14);
        prop_assert!(mat3_to_rotvec(&rotvec_to_mat3(v)).max_abs_diff(v) < 1e-13);
    }

    #[test]
    fn rotvec_is_shortest(q in unit_quat()) {
        let v = quat_to_rotvec(q);
        prop_assert!(v.length() <= PI + 1e-15);
        let back = rotvec_to_quat(v);
        prop_assert!(back.to_mat3().max_abs_diff(&q.to_mat3()) < 1e-14);
        let w = mat3_to_rotvec(&q.to_mat3());
        prop_assert!(w.length() <= PI + 1e-15);
        prop_assert!(rotvec_to_mat3(w).max_abs_diff(&q.to_mat3()) < 1e-14);
    }

    #[test]
    fn rotvec_near_pi(u in unit_vec3(), e in -10.0f64..-2.0) {
        let v = u * (PI - 10f64.powf(e));
        prop_assert!(quat_to_rotvec(rotvec_to_quat(v)).max_abs_diff(v) < 1e-14);
        prop_assert!(mat3_to_rotvec(&rotvec_to_mat3(v)).max_abs_diff(v) < 1e-13);
    }
}
