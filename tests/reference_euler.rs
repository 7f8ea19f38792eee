//! Euler angles in all 24 conventions (reference path): concrete values that pin signs, order
//! and axes; round trips through matrices and quaternions, exact gimbal lock and its
//! neighbourhood; glam 0.34 as an independent opinion; the f32 instance.

use crate::common;

use common::{quat_distance, rotation, unit_quat};
use core::f64::consts::{FRAC_PI_2, PI};
use proptest::prelude::*;
use quatlanes::reference::{
    EulerAngles, Mat3, Quat, Vec3, euler_to_mat3, euler_to_quat, gimbal_lock_tolerance,
    mat3_to_euler, quat_to_euler, rotation_x, rotation_y, rotation_z,
};
use quatlanes::{EulerOrder, EulerSequence, Frame};

const DEG: f64 = PI / 180.0;

fn ext(s: EulerSequence) -> EulerOrder {
    EulerOrder::new(s, Frame::Extrinsic)
}

fn int(s: EulerSequence) -> EulerOrder {
    EulerOrder::new(s, Frame::Intrinsic)
}

fn v(x: f64, y: f64, z: f64) -> Vec3<f64> {
    Vec3::new(x, y, z)
}

/// `|x − y|` on the circle, in `[0, π]`.
fn ang_diff(x: f64, y: f64) -> f64 {
    let d = (x - y).rem_euclid(2.0 * PI);
    d.min(2.0 * PI - d)
}

/// The middle angles at gimbal lock.
fn lock_angles(order: EulerOrder) -> [f64; 2] {
    if order.is_proper() { [0.0, PI] } else { [FRAC_PI_2, -FRAC_PI_2] }
}

/// Distance of a middle angle from the nearest gimbal lock.
fn dist_to_lock(order: EulerOrder, b: f64) -> f64 {
    lock_angles(order).iter().map(|&l| ang_diff(b, l)).fold(f64::INFINITY, f64::min)
}

/// Asserts the documented ranges: outer angles in (−π, π], middle in [−π/2, π/2] or [0, π].
fn assert_ranges<F: quatlanes::reference::Float>(order: EulerOrder, e: &EulerAngles<F>) {
    let [a, b, c] = e.angles.map(F::to_f64);
    let pi = F::PI.to_f64();
    for x in [a, c] {
        assert!(x > -pi && x <= pi, "{order}: outer angle {x} outside (−π, π]: {e:?}");
    }
    if order.is_proper() {
        assert!((0.0..=pi).contains(&b), "{order}: middle {b} outside [0, π]: {e:?}");
    } else {
        let h = F::FRAC_PI_2.to_f64();
        assert!((-h..=h).contains(&b), "{order}: middle {b} outside [−π/2, π/2]: {e:?}");
    }
}

fn assert_vec_close(got: Vec3<f64>, want: Vec3<f64>, what: &str) {
    assert!(got.max_abs_diff(want) < 1e-12, "{what}: got {got:?}, want {want:?}");
}

fn assert_angles_close(got: [f64; 3], want: [f64; 3], tol: f64, what: &str) {
    for k in 0..3 {
        assert!(ang_diff(got[k], want[k]) < tol, "{what}: got {got:?}, want {want:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Concrete values: signs, order of the factors, axes.
// ---------------------------------------------------------------------------------------------

#[test]
fn extrinsic_xyz_single_angles_are_the_axis_rotations() {
    use EulerSequence::XYZ;
    let m = euler_to_mat3(ext(XYZ), [90.0 * DEG, 0.0, 0.0]);
    assert_vec_close(m.mul_vec3(v(0.0, 1.0, 0.0)), v(0.0, 0.0, 1.0), "Rx(90°)·y = z");
    let m = euler_to_mat3(ext(XYZ), [0.0, 90.0 * DEG, 0.0]);
    assert_vec_close(m.mul_vec3(v(0.0, 0.0, 1.0)), v(1.0, 0.0, 0.0), "Ry(90°)·z = x");
    let m = euler_to_mat3(ext(XYZ), [0.0, 0.0, 90.0 * DEG]);
    assert_vec_close(m.mul_vec3(v(1.0, 0.0, 0.0)), v(0.0, 1.0, 0.0), "Rz(90°)·x = y");
}

#[test]
fn extrinsic_and_intrinsic_apply_in_opposite_orders() {
    use EulerSequence::*;
    let x = v(1.0, 0.0, 0.0);
    let y = v(0.0, 1.0, 0.0);
    let z = v(0.0, 0.0, 1.0);
    // Extrinsic XYZ (90°, 90°, 0) = Ry(90°)·Rx(90°): x stays, then goes to −z; y → z → x.
    let m = euler_to_mat3(ext(XYZ), [90.0 * DEG, 90.0 * DEG, 0.0]);
    assert_vec_close(m.mul_vec3(x), v(0.0, 0.0, -1.0), "ext XYZ x");
    assert_vec_close(m.mul_vec3(y), x, "ext XYZ y");
    // Intrinsic XYZ (90°, 90°, 0) = Rx(90°)·Ry(90°): x → −z → y.
    let m = euler_to_mat3(int(XYZ), [90.0 * DEG, 90.0 * DEG, 0.0]);
    assert_vec_close(m.mul_vec3(x), y, "int XYZ x");
    assert_vec_close(m.mul_vec3(z), x, "int XYZ z");
    // Extrinsic ZYX (90°, 0, 90°) = Rx(90°)·Rz(90°): x → y → z.
    let m = euler_to_mat3(ext(ZYX), [90.0 * DEG, 0.0, 90.0 * DEG]);
    assert_vec_close(m.mul_vec3(x), z, "ext ZYX x");
    // Proper: intrinsic ZXZ (90°, 90°, 0) = Rz(90°)·Rx(90°): x → y, y → z.
    let m = euler_to_mat3(int(ZXZ), [90.0 * DEG, 90.0 * DEG, 0.0]);
    assert_vec_close(m.mul_vec3(x), y, "int ZXZ x");
    assert_vec_close(m.mul_vec3(y), z, "int ZXZ y");
    // Extrinsic ZXZ (90°, 90°, 0) = Rx(90°)·Rz(90°): x → y → z.
    let m = euler_to_mat3(ext(ZXZ), [90.0 * DEG, 90.0 * DEG, 0.0]);
    assert_vec_close(m.mul_vec3(x), z, "ext ZXZ x");
}

#[test]
fn products_of_elementary_rotations() {
    use EulerSequence::*;
    let (a, b, c) = (0.3, -1.1, 2.5);
    let close = |m: Mat3<f64>, n: Mat3<f64>, what: &str| {
        assert!(m.max_abs_diff(&n) < 1e-15, "{what}: {m:?} vs {n:?}");
    };
    close(
        euler_to_mat3(ext(XYZ), [a, b, c]),
        rotation_z(c) * rotation_y(b) * rotation_x(a),
        "ext XYZ",
    );
    close(
        euler_to_mat3(int(XYZ), [a, b, c]),
        rotation_x(a) * rotation_y(b) * rotation_z(c),
        "int XYZ",
    );
    close(
        euler_to_mat3(ext(YZY), [a, b, c]),
        rotation_y(c) * rotation_z(b) * rotation_y(a),
        "ext YZY",
    );
    close(
        euler_to_mat3(int(ZXY), [a, b, c]),
        rotation_z(a) * rotation_x(b) * rotation_y(c),
        "int ZXY",
    );
    // extrinsic XYZ (a, b, c) == intrinsic ZYX (c, b, a), for every sequence via reversed().
    for order in EulerOrder::ALL {
        let r = order.reversed();
        close(euler_to_mat3(order, [a, b, c]), euler_to_mat3(r, [c, b, a]), "reversed");
    }
    // Extrinsic and intrinsic differ for the same angles.
    let d =
        euler_to_mat3(ext(XYZ), [a, b, 0.0]).max_abs_diff(&euler_to_mat3(int(XYZ), [a, b, 0.0]));
    assert!(d > 0.1, "extrinsic and intrinsic XYZ agree: {d}");
}

#[test]
fn intrinsic_zyx_is_the_yaw_pitch_roll_matrix() {
    // The aerospace direction-cosine matrix (body to world), yaw ψ, pitch θ, roll φ.
    let (psi, th, ph) = (0.4f64, -0.7f64, 1.3f64);
    let (sps, cps) = psi.sin_cos();
    let (sth, cth) = th.sin_cos();
    let (sph, cph) = ph.sin_cos();
    let want = Mat3::from_rows([
        [cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps],
        [cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps],
        [-sth, sph * cth, cph * cth],
    ]);
    let order = int(EulerSequence::ZYX);
    let m = euler_to_mat3(order, [psi, th, ph]);
    assert!(m.max_abs_diff(&want) < 1e-15, "{m:?}");
    let e = mat3_to_euler(order, &want);
    assert!(!e.gimbal_locked);
    assert_angles_close(e.angles, [psi, th, ph], 1e-14, "yaw pitch roll");
}

#[test]
fn extraction_of_simple_rotations() {
    use EulerSequence::*;
    let rz = rotation_z(90.0 * DEG);
    // Rz(90°) is the third angle of XYZ in both frames, the first of ZYX, the first of ZYZ.
    assert_angles_close(mat3_to_euler(ext(XYZ), &rz).angles, [0.0, 0.0, FRAC_PI_2], 1e-15, "e");
    assert_angles_close(mat3_to_euler(int(XYZ), &rz).angles, [0.0, 0.0, FRAC_PI_2], 1e-15, "i");
    assert_angles_close(mat3_to_euler(int(ZYX), &rz).angles, [FRAC_PI_2, 0.0, 0.0], 1e-15, "z");
    let e = mat3_to_euler(int(ZYZ), &rz);
    assert!(e.gimbal_locked);
    assert_angles_close(e.angles, [FRAC_PI_2, 0.0, 0.0], 1e-15, "zyz");
    // A negative angle keeps its sign.
    let ry = rotation_y(-0.25);
    assert_angles_close(mat3_to_euler(ext(ZYX), &ry).angles, [0.0, -0.25, 0.0], 1e-15, "ry");
    let rx = rotation_x(-2.0);
    assert_angles_close(mat3_to_euler(int(XZY), &rx).angles, [-2.0, 0.0, 0.0], 1e-15, "rx");
}

#[test]
fn gimbal_lock_concrete_values() {
    use EulerSequence::*;
    // Rz(0.3)·Ry(π/2) = Ry(π/2)·Rx(−0.3): extrinsic XYZ (−0.3, π/2, 0).
    let m = rotation_z(0.3) * rotation_y(FRAC_PI_2);
    let e = mat3_to_euler(ext(XYZ), &m);
    assert!(e.gimbal_locked, "{e:?}");
    assert_angles_close(e.angles, [-0.3, FRAC_PI_2, 0.0], 1e-15, "ext XYZ lock");
    assert_eq!(e.angles[2], 0.0);
    // Rx(α)·Ry(π/2)·Rz(γ) = Rx(α + γ)·Ry(π/2): intrinsic XYZ (0, π/2, 0.3) → (0.3, π/2, 0).
    let e = mat3_to_euler(int(XYZ), &euler_to_mat3(int(XYZ), [0.0, FRAC_PI_2, 0.3]));
    assert!(e.gimbal_locked, "{e:?}");
    assert_angles_close(e.angles, [0.3, FRAC_PI_2, 0.0], 1e-15, "int XYZ lock");
    // Rx(α)·Ry(−π/2)·Rz(γ) = Rx(α − γ)·Ry(−π/2).
    let e = mat3_to_euler(int(XYZ), &euler_to_mat3(int(XYZ), [0.5, -FRAC_PI_2, 0.3]));
    assert!(e.gimbal_locked, "{e:?}");
    assert_angles_close(e.angles, [0.2, -FRAC_PI_2, 0.0], 1e-15, "int XYZ −lock");
    // Proper: Rz(0.2)·Ry(0)·Rz(0.5) = Rz(0.7); Rz(0.2)·Ry(π)·Rz(0.5) = Rz(−0.3)·Ry(π).
    let e = mat3_to_euler(int(ZYZ), &euler_to_mat3(int(ZYZ), [0.2, 0.0, 0.5]));
    assert!(e.gimbal_locked, "{e:?}");
    assert_angles_close(e.angles, [0.7, 0.0, 0.0], 1e-15, "int ZYZ lock 0");
    let e = mat3_to_euler(int(ZYZ), &euler_to_mat3(int(ZYZ), [0.2, PI, 0.5]));
    assert!(e.gimbal_locked, "{e:?}");
    assert_angles_close(e.angles, [-0.3, PI, 0.0], 1e-15, "int ZYZ lock π");
    // Extrinsic ZYZ (0.2, π, 0.5) = Rz(0.5)·Ry(π)·Rz(0.2) = Ry(π)·Rz(−0.3) → (−0.3, π, 0).
    let e = mat3_to_euler(ext(ZYZ), &euler_to_mat3(ext(ZYZ), [0.2, PI, 0.5]));
    assert!(e.gimbal_locked, "{e:?}");
    assert_angles_close(e.angles, [-0.3, PI, 0.0], 1e-15, "ext ZYZ lock π");
}

#[test]
fn outer_angles_never_minus_pi() {
    // Half-turns about the axes with exact entries and negative zeros, so atan2 sees −0.
    let z = -0.0;
    let half_turns = [
        Mat3::from_rows([[1.0, z, z], [z, -1.0, z], [z, z, -1.0]]),
        Mat3::from_rows([[-1.0, z, z], [z, 1.0, z], [z, z, -1.0]]),
        Mat3::from_rows([[-1.0, z, z], [z, -1.0, z], [z, z, 1.0]]),
    ];
    for order in EulerOrder::ALL {
        for m in &half_turns {
            let e = mat3_to_euler(order, m);
            assert_ranges(order, &e);
            let back = euler_to_mat3(order, e.angles);
            assert!(back.max_abs_diff(m) < 1e-15, "{order}: {e:?}");
        }
    }
}

#[test]
fn euler_to_quat_concrete() {
    use EulerSequence::*;
    let h = (0.5f64).sqrt();
    // Extrinsic XYZ (0, 0, 90°) is Rz(90°) = cos 45° + sin 45° k.
    let q = euler_to_quat(ext(XYZ), [0.0, 0.0, 90.0 * DEG]);
    assert!(q.max_abs_diff(Quat::new(h, 0.0, 0.0, h)) < 1e-15, "{q:?}");
    // Extrinsic XYZ (90°, 90°, 0) = q_y(90°)·q_x(90°) = ½(1 + i + j − k).
    let q = euler_to_quat(ext(XYZ), [90.0 * DEG, 90.0 * DEG, 0.0]);
    assert!(q.max_abs_diff(Quat::new(0.5, 0.5, 0.5, -0.5)) < 1e-15, "{q:?}");
    // Intrinsic XYZ (90°, 90°, 0) = q_x(90°)·q_y(90°) = ½(1 + i + j + k).
    let q = euler_to_quat(int(XYZ), [90.0 * DEG, 90.0 * DEG, 0.0]);
    assert!(q.max_abs_diff(Quat::new(0.5, 0.5, 0.5, 0.5)) < 1e-15, "{q:?}");
    // The product's own sign: a full turn about x gives −1.
    let q = euler_to_quat(int(XYX), [PI, 0.0, PI]);
    assert!(q.max_abs_diff(Quat::new(-1.0, 0.0, 0.0, 0.0)) < 1e-15, "{q:?}");
}

#[test]
fn nan_in_nan_out() {
    for order in EulerOrder::ALL {
        let m = euler_to_mat3(order, [f64::NAN, 0.1, 0.2]);
        assert!(m.m.iter().flatten().any(|x| x.is_nan()));
        let mut r = rotation_x(0.3);
        r.m[1][2] = f64::NAN;
        r.m[0][1] = f64::NAN;
        r.m[2][0] = f64::NAN;
        let e = mat3_to_euler(order, &r);
        assert!(e.angles.iter().any(|x| x.is_nan()), "{order}: {e:?}");
        let q = quat_to_euler(order, Quat::new(f64::NAN, 0.0, 0.0, 0.0));
        assert!(q.angles.iter().any(|x| x.is_nan()), "{order}: {q:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Properties for all 24 conventions.
// ---------------------------------------------------------------------------------------------

fn big_angles() -> impl Strategy<Value = [f64; 3]> {
    (common::angle(), common::angle(), common::angle()).prop_map(|(a, b, c)| [a, b, c])
}

fn sign() -> impl Strategy<Value = f64> {
    prop::bool::ANY.prop_map(|s| if s { 1.0 } else { -1.0 })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5000))]

    #[test]
    fn matrices_are_rotations(angles in big_angles()) {
        for order in EulerOrder::ALL {
            let m = euler_to_mat3(order, angles);
            let rtr = m.transpose() * m;
            prop_assert!(rtr.max_abs_diff(&Mat3::identity()) < 1e-14, "{order}");
            prop_assert!((m.determinant() - 1.0).abs() < 1e-14, "{order}");
        }
    }

    #[test]
    fn round_trip_any_angles(angles in big_angles()) {
        for order in EulerOrder::ALL {
            let m = euler_to_mat3(order, angles);
            let e = mat3_to_euler(order, &m);
            assert_ranges(order, &e);
            let back = euler_to_mat3(order, e.angles);
            prop_assert!(back.max_abs_diff(&m) < 1e-12, "{order} {angles:?} → {e:?}");
        }
    }

    #[test]
    fn round_trip_gives_back_canonical_angles(
        a in -PI..PI, c in -PI..PI, t in 0.0f64..1.0,
    ) {
        for order in EulerOrder::ALL {
            // Middle angle in the canonical range, at least 1e-2 from lock.
            let b = if order.is_proper() {
                0.01 + t * (PI - 0.02)
            } else {
                -FRAC_PI_2 + 0.01 + t * (PI - 0.02)
            };
            let m = euler_to_mat3(order, [a, b, c]);
            let e = mat3_to_euler(order, &m);
            prop_assert!(!e.gimbal_locked, "{order}");
            assert_angles_close(e.angles, [a, b, c], 1e-11, &order.to_string());
            prop_assert!((e.angles[1] - b).abs() < 1e-11, "{order}");
        }
    }

    #[test]
    fn exact_gimbal_lock(a in common::angle(), c in common::angle(), which in 0usize..2) {
        for order in EulerOrder::ALL {
            let b = lock_angles(order)[which];
            let m1 = euler_to_mat3(order, [a, b, c]);
            let m2 = euler_to_quat(order, [a, b, c]).to_mat3();
            for m in [m1, m2] {
                let e = mat3_to_euler(order, &m);
                prop_assert!(e.gimbal_locked, "{order} {b}: {e:?}");
                prop_assert_eq!(e.angles[2], 0.0);
                prop_assert!((e.angles[1] - b).abs() < 1e-12, "{order}: {e:?}");
                assert_ranges(order, &e);
                let back = euler_to_mat3(order, e.angles);
                prop_assert!(back.max_abs_diff(&m) < 1e-12, "{order} {b}: {e:?}");
            }
        }
    }

    #[test]
    fn near_gimbal_lock(
        a in common::angle(), c in common::angle(), which in 0usize..2,
        exp in -6.0f64..-3.0, s in sign(),
    ) {
        let delta = s * 10f64.powf(exp);
        for order in EulerOrder::ALL {
            let b = lock_angles(order)[which] + delta;
            let m1 = euler_to_mat3(order, [a, b, c]);
            let m2 = euler_to_quat(order, [a, b, c]).to_mat3();
            for m in [m1, m2] {
                let e = mat3_to_euler(order, &m);
                prop_assert!(!e.gimbal_locked, "{order} {b}: {e:?}");
                assert_ranges(order, &e);
                prop_assert!((dist_to_lock(order, e.angles[1]) - delta.abs()).abs() < 1e-12);
                let back = euler_to_mat3(order, e.angles);
                prop_assert!(back.max_abs_diff(&m) < 1e-12, "{order} {b}: {e:?}");
            }
        }
    }

    #[test]
    fn random_rotations_round_trip(m in rotation()) {
        for order in EulerOrder::ALL {
            let e = mat3_to_euler(order, &m);
            assert_ranges(order, &e);
            let back = euler_to_mat3(order, e.angles);
            prop_assert!(back.max_abs_diff(&m) < 1e-12, "{order}: {e:?}");
        }
    }

    #[test]
    fn quaternion_agrees_with_matrix(angles in big_angles()) {
        for order in EulerOrder::ALL {
            let q = euler_to_quat(order, angles);
            prop_assert!((q.norm() - 1.0).abs() < 1e-14);
            let m = euler_to_mat3(order, angles);
            prop_assert!(q.to_mat3().max_abs_diff(&m) < 1e-14, "{order}");
        }
    }

    #[test]
    fn quaternion_round_trip_up_to_sign(q in unit_quat()) {
        for order in EulerOrder::ALL {
            let e = quat_to_euler(order, q);
            assert_ranges(order, &e);
            prop_assert_eq!(e, quat_to_euler(order, -q));
            let back = euler_to_quat(order, e.angles);
            prop_assert!(quat_distance(back, q) < 1e-12, "{order}: {q:?} → {e:?} → {back:?}");
        }
    }

    #[test]
    fn quaternion_at_gimbal_lock(a in common::angle(), c in common::angle(), which in 0usize..2) {
        for order in EulerOrder::ALL {
            let q = euler_to_quat(order, [a, lock_angles(order)[which], c]);
            let e = quat_to_euler(order, q);
            prop_assert!(e.gimbal_locked, "{order}: {e:?}");
            prop_assert_eq!(e.angles[2], 0.0);
            prop_assert!(quat_distance(euler_to_quat(order, e.angles), q) < 1e-12);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// glam 0.34 (f32: the dev-dependency is built without glam's `f64` feature, so no DQuat).
// ---------------------------------------------------------------------------------------------

/// Our convention as glam's `EulerRot`: glam's plain names are intrinsic
/// (`EulerRot::XYZ` = `Rx·Ry·Rz`), the `…Ex` names extrinsic (`XYZEx` = `Rz·Ry·Rx`),
/// per the doc test in glam 0.34's `euler.rs`.
fn glam_rot(order: EulerOrder) -> glam::EulerRot {
    use EulerSequence as S;
    use Frame::{Extrinsic as E, Intrinsic as I};
    use glam::EulerRot as G;
    match (order.sequence, order.frame) {
        (S::XYZ, I) => G::XYZ,
        (S::XZY, I) => G::XZY,
        (S::YXZ, I) => G::YXZ,
        (S::YZX, I) => G::YZX,
        (S::ZXY, I) => G::ZXY,
        (S::ZYX, I) => G::ZYX,
        (S::XYX, I) => G::XYX,
        (S::XZX, I) => G::XZX,
        (S::YXY, I) => G::YXY,
        (S::YZY, I) => G::YZY,
        (S::ZXZ, I) => G::ZXZ,
        (S::ZYZ, I) => G::ZYZ,
        (S::XYZ, E) => G::XYZEx,
        (S::XZY, E) => G::XZYEx,
        (S::YXZ, E) => G::YXZEx,
        (S::YZX, E) => G::YZXEx,
        (S::ZXY, E) => G::ZXYEx,
        (S::ZYX, E) => G::ZYXEx,
        (S::XYX, E) => G::XYXEx,
        (S::XZX, E) => G::XZXEx,
        (S::YXY, E) => G::YXYEx,
        (S::YZY, E) => G::YZYEx,
        (S::ZXZ, E) => G::ZXZEx,
        (S::ZYZ, E) => G::ZYZEx,
    }
}

fn from_glam(q: glam::Quat) -> Quat<f64> {
    Quat::new(q.w as f64, q.x as f64, q.y as f64, q.z as f64)
}

fn f32_angles(angles: [f64; 3]) -> [f64; 3] {
    angles.map(|x| x as f32 as f64)
}

#[test]
fn glam_agrees_on_a_concrete_rotation() {
    // glam's own example: Mat3::from_euler(XYZEx, i, j, k) = Rz(k)·Ry(j)·Rx(i).
    let (i, j, k) = (0.5f32, -0.4f32, 1.2f32);
    let g = glam::Mat3::from_euler(glam::EulerRot::XYZEx, i, j, k);
    let ours = euler_to_mat3(ext(EulerSequence::XYZ), [i as f64, j as f64, k as f64]);
    let cols = ours.to_cols();
    for (c, col) in cols.iter().enumerate() {
        for (r, x) in col.iter().enumerate() {
            assert!((g.col(c)[r] as f64 - x).abs() < 1e-6, "col {c} row {r}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn glam_from_euler_agrees(angles in big_angles()) {
        let angles = f32_angles(angles);
        let [a, b, c] = angles.map(|x| x as f32);
        for order in EulerOrder::ALL {
            let g = from_glam(glam::Quat::from_euler(glam_rot(order), a, b, c));
            let ours = euler_to_quat(order, angles);
            prop_assert!(quat_distance(g, ours) < 4e-6, "{order}: glam {g:?} ours {ours:?}");
            let gm = glam::Mat3::from_euler(glam_rot(order), a, b, c);
            let om = euler_to_mat3(order, angles).to_cols();
            for (col, want) in om.iter().enumerate() {
                for (row, x) in want.iter().enumerate() {
                    prop_assert!((gm.col(col)[row] as f64 - x).abs() < 4e-6, "{order}");
                }
            }
        }
    }

    #[test]
    fn glam_to_euler_agrees_away_from_lock(q in unit_quat()) {
        let gq = glam::Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32);
        let q = from_glam(gq);
        for order in EulerOrder::ALL {
            let ours = quat_to_euler(order, q);
            let (ga, gb, gc) = gq.to_euler(glam_rot(order));
            let mut g = [ga as f64, gb as f64, gc as f64];
            // glam returns a negative middle angle for some proper sequences: the same
            // rotation as (a + π, −b, c + π).
            if order.is_proper() && g[1] < 0.0 {
                g = [g[0] + PI, -g[1], g[2] + PI];
            }
            if dist_to_lock(order, ours.angles[1]) > 0.05 {
                assert_angles_close(ours.angles, g, 2e-4, &order.to_string());
            }
            // Anywhere, glam's angles rebuild the rotation (at f32 accuracy, which degrades
            // near lock for its formulas, hence only checked 1e-2 away from it).
            if dist_to_lock(order, ours.angles[1]) > 1e-2 {
                let back = euler_to_quat(order, g);
                prop_assert!(quat_distance(back, q) < 1e-4, "{order}: glam {g:?}");
            }
        }
    }

    #[test]
    fn glam_to_euler_at_lock_rebuilds(a in -PI..PI, c in -PI..PI, which in 0usize..2) {
        for order in EulerOrder::ALL {
            let b = lock_angles(order)[which];
            let gq = glam::Quat::from_euler(glam_rot(order), a as f32, b as f32, c as f32);
            let q = from_glam(gq);
            let ours = quat_to_euler(order, q);
            prop_assert!(quat_distance(euler_to_quat(order, ours.angles), q) < 1e-6);
            let (ga, gb, gc) = gq.to_euler(glam_rot(order));
            let back = euler_to_quat(order, [ga as f64, gb as f64, gc as f64]);
            prop_assert!(quat_distance(back, q) < 1e-5, "{order}: glam {:?}", (ga, gb, gc));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The f32 instance.
// ---------------------------------------------------------------------------------------------

fn max_diff32(a: &Mat3<f32>, b: &Mat3<f32>) -> f32 {
    a.max_abs_diff(b)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn f32_round_trip(angles in big_angles()) {
        let angles = angles.map(|x| x as f32);
        for order in EulerOrder::ALL {
            let m = euler_to_mat3::<f32>(order, angles);
            let e = mat3_to_euler(order, &m);
            assert_ranges(order, &e);
            let back = euler_to_mat3(order, e.angles);
            prop_assert!(max_diff32(&back, &m) < 4e-6, "{order} {angles:?} → {e:?}");
            // The f32 angles are close to the f64 ones of the same matrix, away from lock.
            let e64 = mat3_to_euler(order, &m.cast::<f64>());
            if dist_to_lock(order, e64.angles[1]) > 1e-2 {
                let got = e.angles.map(|x| x as f64);
                assert_angles_close(got, e64.angles, 1e-4, &order.to_string());
            }
        }
    }

    #[test]
    fn f32_random_rotations(q in unit_quat()) {
        let m = q.cast::<f32>().to_mat3();
        for order in EulerOrder::ALL {
            let e = quat_to_euler(order, q.cast::<f32>());
            assert_ranges(order, &e);
            let back = euler_to_mat3(order, e.angles);
            prop_assert!(max_diff32(&back, &m) < 4e-6, "{order}: {e:?}");
        }
    }

    #[test]
    fn f32_exact_gimbal_lock(a in -10.0f32..10.0, c in -10.0f32..10.0, which in 0usize..2) {
        for order in EulerOrder::ALL {
            let b = if order.is_proper() {
                [0.0, core::f32::consts::PI][which]
            } else {
                [core::f32::consts::FRAC_PI_2, -core::f32::consts::FRAC_PI_2][which]
            };
            let sources = [
                euler_to_mat3::<f32>(order, [a, b, c]),
                euler_to_quat::<f32>(order, [a, b, c]).to_mat3(),
                euler_to_mat3::<f64>(order, [a as f64, b as f64, c as f64]).cast::<f32>(),
                euler_to_quat::<f64>(order, [a as f64, b as f64, c as f64]).to_mat3().cast(),
            ];
            for m in &sources {
                let e = mat3_to_euler(order, m);
                prop_assert!(e.gimbal_locked, "{order} {b}: {e:?}");
                prop_assert_eq!(e.angles[2], 0.0);
                assert_ranges(order, &e);
                let back = euler_to_mat3(order, e.angles);
                prop_assert!(max_diff32(&back, m) < 4e-6, "{order} {b}: {e:?}");
            }
        }
    }

    #[test]
    fn f32_near_lock_not_flagged(
        a in -PI..PI, c in -PI..PI, which in 0usize..2, exp in -3.0f64..-1.0, s in sign(),
    ) {
        for order in EulerOrder::ALL {
            let b = lock_angles(order)[which] + s * 10f64.powf(exp);
            let m = euler_to_quat(order, [a, b, c]).to_mat3().cast::<f32>();
            let e = mat3_to_euler(order, &m);
            prop_assert!(!e.gimbal_locked, "{order} {b}: {e:?}");
            let back = euler_to_mat3(order, e.angles);
            prop_assert!(max_diff32(&back, &m) < 4e-6, "{order} {b}: {e:?}");
        }
    }
}

#[test]
fn tolerance_is_relative_to_epsilon() {
    assert_eq!(gimbal_lock_tolerance::<f32>(), 16.0 * f32::EPSILON);
    assert_eq!(gimbal_lock_tolerance::<f64>(), 16.0 * f64::EPSILON);
}
