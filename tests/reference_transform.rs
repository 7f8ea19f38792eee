//! 2D and 3D transforms and rotation-matrix checks of the reference path.

use crate::common;

use common::{rotation, unit_quat, vec3};
use core::f64::consts::{FRAC_PI_2, FRAC_PI_6, SQRT_2};
use proptest::prelude::*;
use quatlanes::reference::*;

const EPS: f64 = 1e-12;

fn v2(x: f64, y: f64) -> Vec2<f64> {
    Vec2::new(x, y)
}
fn v3(x: f64, y: f64, z: f64) -> Vec3<f64> {
    Vec3::new(x, y, z)
}
fn close2(a: Vec2<f64>, b: Vec2<f64>, tol: f64) -> bool {
    (a.x - b.x).abs() <= tol && (a.y - b.y).abs() <= tol
}
fn assert_close3(a: Vec3<f64>, b: Vec3<f64>, tol: f64) {
    assert!(a.max_abs_diff(b) <= tol, "{a:?} != {b:?} (tol {tol})");
}
fn assert_close_m<const N: usize>(a: &Matrix<f64, N>, b: &Matrix<f64, N>, tol: f64) {
    assert!(a.max_abs_diff(b) <= tol, "{a:?}\n!=\n{b:?}\n(tol {tol})");
}
fn cast3(v: Vec3<f64>) -> Vec3<f32> {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}
/// The 16 entries of a 4×4 matrix column by column (glam's `to_cols_array` order).
fn cols16(m: &Mat4<f64>) -> [f64; 16] {
    let c = m.to_cols();
    core::array::from_fn(|i| c[i / 4][i % 4])
}

// ---------------------------------------------------------------- 2D, concrete values

#[test]
fn rotation2d_90_takes_x_to_y_and_y_to_minus_x() {
    let r = rotation2d(FRAC_PI_2);
    assert!(close2(r.mul_vec2(v2(1.0, 0.0)), v2(0.0, 1.0), EPS));
    assert!(close2(r.mul_vec2(v2(0.0, 1.0)), v2(-1.0, 0.0), EPS));
    // Negative angle is clockwise.
    assert!(close2(rotation2d(-FRAC_PI_2).mul_vec2(v2(1.0, 0.0)), v2(0.0, -1.0), EPS));
    // 30°: (cos 30°, sin 30°).
    let p = rotation2d(FRAC_PI_6).mul_vec2(v2(2.0, 0.0));
    assert!(close2(p, v2(3f64.sqrt(), 1.0), EPS));
    assert!((rotation2d(0.3f64).determinant() - 1.0).abs() < EPS);
}

#[test]
fn rotation2d_f32_instance() {
    let r = rotation2d(core::f32::consts::FRAC_PI_2);
    let p = r.mul_vec2(Vec2::new(1.0f32, 0.0));
    assert!(p.x.abs() < 1e-6 && (p.y - 1.0).abs() < 1e-6);
}

#[test]
fn scale_stretch_and_shear_2d_values() {
    assert_eq!(scale2d(3.0).mul_vec2(v2(1.0, -2.0)), v2(3.0, -6.0));
    assert_eq!(stretch2d(2.0, 3.0).mul_vec2(v2(1.0, 1.0)), v2(2.0, 3.0));
    assert_eq!(stretch2d(2.0, 3.0).m, [[2.0, 0.0], [0.0, 3.0]]);
    // x' = x + k y
    assert_eq!(shear2d_x(2.0).mul_vec2(v2(1.0, 1.0)), v2(3.0, 1.0));
    assert_eq!(shear2d_x(2.0).mul_vec2(v2(5.0, 0.0)), v2(5.0, 0.0));
    assert_eq!(shear2d_x(2.0).m, [[1.0, 2.0], [0.0, 1.0]]);
    // y' = y + k x
    assert_eq!(shear2d_y(2.0).mul_vec2(v2(1.0, 1.0)), v2(1.0, 3.0));
    assert_eq!(shear2d_y(2.0).mul_vec2(v2(0.0, 5.0)), v2(0.0, 5.0));
    assert_eq!(shear2d_y(2.0).m, [[1.0, 0.0], [2.0, 1.0]]);
    // Shears keep area, stretches scale it.
    assert_eq!(shear2d_x(7.0).determinant(), 1.0);
    assert_eq!(stretch2d(2.0, 3.0).determinant(), 6.0);
}

#[test]
fn homogeneous_2d_layout_and_translation() {
    let a = Mat2::from_rows([[1.0, 2.0], [3.0, 4.0]]);
    assert_eq!(homogeneous2d(a).m, [[1.0, 2.0, 0.0], [3.0, 4.0, 0.0], [0.0, 0.0, 1.0]]);
    let t = translation2d(5.0, -7.0);
    assert_eq!(t.m, [[1.0, 0.0, 5.0], [0.0, 1.0, -7.0], [0.0, 0.0, 1.0]]);
    // Points move, directions do not.
    assert_eq!(transform_point2(&t, v2(1.0, 1.0)), v2(6.0, -6.0));
    assert_eq!(transform_direction2(&t, v2(1.0, 1.0)), v2(1.0, 1.0));
    // The homogeneous forms act like the linear ones.
    let p = v2(0.7, -1.3);
    assert_eq!(transform_point2(&shear2d_x_h(2.0), p), shear2d_x(2.0).mul_vec2(p));
    assert_eq!(transform_point2(&shear2d_y_h(2.0), p), shear2d_y(2.0).mul_vec2(p));
    assert_eq!(transform_point2(&stretch2d_h(2.0, 3.0), p), stretch2d(2.0, 3.0).mul_vec2(p));
    assert_eq!(transform_point2(&scale2d_h(2.0), p), scale2d(2.0).mul_vec2(p));
    assert!(close2(transform_point2(&rotation2d_h(FRAC_PI_2), v2(1.0, 0.0)), v2(0.0, 1.0), EPS));
}

#[test]
fn composition_2d_order_matters_concretely() {
    // Translate by (1, 0), then rotate 90°: the origin goes to (1, 0), then to (0, 1).
    let r = rotation2d_h(FRAC_PI_2);
    let t = translation2d(1.0, 0.0);
    let o = v2(0.0, 0.0);
    assert!(close2(transform_point2(&(r * t), o), v2(0.0, 1.0), EPS));
    // Rotate first (origin stays), then translate: (1, 0).
    assert!(close2(transform_point2(&(t * r), o), v2(1.0, 0.0), EPS));
    // Shear then stretch vs stretch then shear.
    let a = stretch2d(2.0, 3.0) * shear2d_x(1.0);
    let b = shear2d_x(1.0) * stretch2d(2.0, 3.0);
    assert_eq!(a.mul_vec2(v2(0.0, 1.0)), v2(2.0, 3.0));
    assert_eq!(b.mul_vec2(v2(0.0, 1.0)), v2(3.0, 3.0));
}

fn mat3_2d() -> impl Strategy<Value = Mat3<f64>> {
    (-4.0f64..4.0, -2.0f64..2.0, 0.2f64..3.0, 0.2f64..3.0, -2.0f64..2.0, -5.0f64..5.0, -5.0f64..5.0)
        .prop_map(|(th, kx, sx, sy, ky, tx, ty)| {
            translation2d(tx, ty)
                * rotation2d_h(th)
                * shear2d_x_h(kx)
                * stretch2d_h(sx, sy)
                * shear2d_y_h(ky)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn composition_2d_applies_right_to_left(t1 in mat3_2d(), t2 in mat3_2d(),
                                            x in -5.0f64..5.0, y in -5.0f64..5.0) {
        let p = v2(x, y);
        let once = transform_point2(&(t2 * t1), p);
        let twice = transform_point2(&t2, transform_point2(&t1, p));
        prop_assert!(close2(once, twice, 1e-9));
        let d1 = transform_direction2(&(t2 * t1), p);
        let d2 = transform_direction2(&t2, transform_direction2(&t1, p));
        prop_assert!(close2(d1, d2, 1e-9));
    }

    #[test]
    fn rotation2d_keeps_lengths_and_adds_angles(a in -7.0f64..7.0, b in -7.0f64..7.0,
                                                x in -5.0f64..5.0, y in -5.0f64..5.0) {
        let p = v2(x, y);
        let q = rotation2d(a).mul_vec2(p);
        prop_assert!((q.length() - p.length()).abs() < 1e-12);
        prop_assert!((rotation2d(a) * rotation2d(b)).max_abs_diff(&rotation2d(a + b)) < 1e-12);
    }
}

// ---------------------------------------------------------------- 3D linear, concrete values

#[test]
fn scale_stretch_and_shear_3d_values() {
    assert_eq!(scale3d(2.0).mul_vec3(v3(1.0, -2.0, 3.0)), v3(2.0, -4.0, 6.0));
    assert_eq!(stretch3d(2.0, 3.0, 4.0).mul_vec3(v3(1.0, 1.0, 1.0)), v3(2.0, 3.0, 4.0));
    // Each factor `ab` adds `ab` times coordinate b to coordinate a.
    let s = shear3d(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
    assert_eq!(s.m, [[1.0, 1.0, 2.0], [3.0, 1.0, 4.0], [5.0, 6.0, 1.0]]);
    let p = v3(1.0, 10.0, 100.0);
    assert_eq!(s.mul_vec3(p), v3(1.0 + 10.0 + 200.0, 3.0 + 10.0 + 400.0, 5.0 + 60.0 + 100.0));
    // Single-factor shears, one per entry.
    let o = 0.0;
    assert_eq!(shear3d(2.0, o, o, o, o, o).mul_vec3(p), v3(21.0, 10.0, 100.0));
    assert_eq!(shear3d(o, 2.0, o, o, o, o).mul_vec3(p), v3(201.0, 10.0, 100.0));
    assert_eq!(shear3d(o, o, 2.0, o, o, o).mul_vec3(p), v3(1.0, 12.0, 100.0));
    assert_eq!(shear3d(o, o, o, 2.0, o, o).mul_vec3(p), v3(1.0, 210.0, 100.0));
    assert_eq!(shear3d(o, o, o, o, 2.0, o).mul_vec3(p), v3(1.0, 10.0, 102.0));
    assert_eq!(shear3d(o, o, o, o, o, 2.0).mul_vec3(p), v3(1.0, 10.0, 120.0));
    assert_eq!(shear3d(o, 5.0, o, o, o, o).determinant(), 1.0);
}

#[test]
fn affine_layout_and_parts() {
    let a = Mat3::from_rows([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 10.0]]);
    let t = v3(-1.0, -2.0, -3.0);
    let m = affine_from_linear_translation(a, t);
    assert_eq!(
        m.m,
        [
            [1.0, 2.0, 3.0, -1.0],
            [4.0, 5.0, 6.0, -2.0],
            [7.0, 8.0, 10.0, -3.0],
            [0.0, 0.0, 0.0, 1.0]
        ]
    );
    assert_eq!(affine_linear(&m), a);
    assert_eq!(affine_translation(&m), t);
    // The origin goes to t; A p + t for points; A d for directions.
    assert_eq!(transform_point3(&m, v3(0.0, 0.0, 0.0)), t);
    assert_eq!(transform_point3(&m, v3(1.0, 0.0, 0.0)), v3(0.0, 2.0, 4.0));
    assert_eq!(transform_direction3(&m, v3(1.0, 0.0, 0.0)), v3(1.0, 4.0, 7.0));
    assert_eq!(homogeneous3d(a), affine_from_linear_translation(a, Vec3::zero()));
    let tr = translation3d(1.0, 2.0, 3.0);
    assert_eq!(transform_point3(&tr, v3(1.0, 1.0, 1.0)), v3(2.0, 3.0, 4.0));
    assert_eq!(transform_direction3(&tr, v3(1.0, 1.0, 1.0)), v3(1.0, 1.0, 1.0));
    assert_eq!(affine_linear(&tr), Mat3::identity());
}

#[test]
fn composition_3d_order_matters_concretely() {
    let r = homogeneous3d(rotation_z(FRAC_PI_2));
    let t = translation3d(1.0, 0.0, 0.0);
    let o = Vec3::zero();
    // Translate, then rotate about z: (1,0,0) -> (0,1,0).
    assert_close3(transform_point3(&(r * t), o), v3(0.0, 1.0, 0.0), EPS);
    // Rotate (origin fixed), then translate.
    assert_close3(transform_point3(&(t * r), o), v3(1.0, 0.0, 0.0), EPS);
    assert!((r * t).max_abs_diff(&(t * r)) > 0.5);
    // Two rotations about different axes do not commute.
    let rx = rotation_x(FRAC_PI_2);
    let rz = rotation_z(FRAC_PI_2);
    // Rz after Rx: y -> z -> z; Rx after Rz: y -> -x -> -x.
    assert_close3((rz * rx).mul_vec3(Vec3::unit_y()), v3(0.0, 0.0, 1.0), EPS);
    assert_close3((rx * rz).mul_vec3(Vec3::unit_y()), v3(-1.0, 0.0, 0.0), EPS);
}

/// Random invertible affine matrices: T · R · shear · stretch with bounded factors.
fn affine() -> impl Strategy<Value = Mat4<f64>> {
    (
        vec3(),
        rotation(),
        (-0.8f64..0.8, -0.8f64..0.8, -0.8f64..0.8),
        (0.3f64..3.0, 0.3f64..3.0, 0.3f64..3.0),
        any::<bool>(),
    )
        .prop_map(|(t, r, (a, b, c), (sx, sy, sz), flip)| {
            let sz = if flip { -sz } else { sz };
            affine_from_linear_translation(
                r * shear3d(a, 0.0, 0.0, b, c, 0.0) * stretch3d(sx, sy, sz),
                t,
            )
        })
}

fn rigid() -> impl Strategy<Value = Mat4<f64>> {
    (vec3(), rotation()).prop_map(|(t, r)| affine_from_linear_translation(r, t))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn composition_3d_applies_right_to_left(t1 in affine(), t2 in affine(), p in vec3()) {
        let once = transform_point3(&(t2 * t1), p);
        let twice = transform_point3(&t2, transform_point3(&t1, p));
        prop_assert!(once.max_abs_diff(twice) < 1e-9);
        let d1 = transform_direction3(&(t2 * t1), p);
        let d2 = transform_direction3(&t2, transform_direction3(&t1, p));
        prop_assert!(d1.max_abs_diff(d2) < 1e-9);
    }

    #[test]
    fn products_do_not_commute_in_general(t1 in affine(), t2 in affine()) {
        // Generic pairs do not commute; a random pair commuting would be a measure-zero
        // accident, so a tiny threshold is safe.
        prop_assert!((t1 * t2).max_abs_diff(&(t2 * t1)) > 1e-6);
    }

    #[test]
    fn directions_ignore_translation(m in affine(), d in vec3()) {
        let lin = homogeneous3d(affine_linear(&m));
        prop_assert_eq!(transform_direction3(&m, d), transform_direction3(&lin, d));
        // A direction is the difference of two points.
        let p = v3(0.5, -1.0, 2.0);
        let diff = transform_point3(&m, p + d) - transform_point3(&m, p);
        prop_assert!(diff.max_abs_diff(transform_direction3(&m, d)) < 1e-9);
    }

    #[test]
    fn affine_inverse_times_m_is_identity(m in affine(), p in vec3()) {
        let inv = affine_inverse(&m);
        prop_assert!((inv * m).max_abs_diff(&Mat4::identity()) < 1e-9);
        prop_assert!((m * inv).max_abs_diff(&Mat4::identity()) < 1e-9);
        prop_assert!(transform_point3(&inv, transform_point3(&m, p)).max_abs_diff(p) < 1e-9);
        prop_assert_eq!(inv.m[3], [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn rigid_inverse_equals_general_inverse(m in rigid()) {
        prop_assert!(rigid_inverse(&m).max_abs_diff(&affine_inverse(&m)) < 1e-12);
        prop_assert!((rigid_inverse(&m) * m).max_abs_diff(&Mat4::identity()) < 1e-12);
    }

    #[test]
    fn normals_stay_perpendicular_to_tangents(m in affine(), a in vec3(), b in vec3()) {
        // n = a × b is perpendicular to both tangents a and b.
        let n = a.cross(b);
        let nn = transform_normal3(&m, n);
        for t in [a, b] {
            let tt = transform_direction3(&m, t);
            let scale = nn.length() * tt.length() + 1.0;
            prop_assert!(nn.dot(tt).abs() < 1e-9 * scale, "{} {}", nn.dot(tt), scale);
        }
    }

    #[test]
    fn normal_matrix_of_rotation_is_rotation(r in rotation()) {
        prop_assert!(normal_matrix(&r).max_abs_diff(&r) < 1e-12);
    }

    #[test]
    fn trs_is_t_r_s_and_matches_glam(t in vec3(), q in unit_quat(),
                                     s in (0.1f64..4.0, -4.0f64..-0.1, 0.1f64..4.0)) {
        let s = v3(s.0, s.1, s.2);
        let m = trs_to_affine(t, q, s);
        let parts = translation3d(t.x, t.y, t.z)
            * homogeneous3d(q.to_mat3())
            * homogeneous3d(stretch3d(s.x, s.y, s.z));
        prop_assert!(m.max_abs_diff(&parts) < 1e-12);

        // glam's f64 types need its `f64` feature, which the dev-dependency does not enable:
        // compare glam's f32 matrices with our f32 instance (and the f64 one, loosely).
        let (tf, qf, sf) = (cast3(t), q.cast::<f32>(), cast3(s));
        let ours32 = trs_to_affine(tf, qf, sf);
        let gs = glam::Vec3::from_array(sf.to_array());
        let gq = glam::Quat::from_xyzw(qf.x, qf.y, qf.z, qf.w);
        let gt = glam::Vec3::from_array(tf.to_array());
        let g = glam::Mat4::from_scale_rotation_translation(gs, gq, gt).to_cols_array();
        let c32 = ours32.to_cols();
        let c64 = cols16(&m);
        for i in 0..16 {
            let o = c32[i / 4][i % 4];
            prop_assert!((g[i] - o).abs() <= 1e-5 * (1.0 + o.abs()), "entry {}: {} vs {}", i, g[i], o);
            prop_assert!((f64::from(g[i]) - c64[i]).abs() <= 1e-5 * (1.0 + c64[i].abs()));
        }
        let ga = glam::Affine3A::from_scale_rotation_translation(gs, gq, gt).to_cols_array();
        for c in 0..4 {
            for r in 0..3 {
                let o = ours32.m[r][c];
                prop_assert!((ga[c * 3 + r] - o).abs() <= 1e-5 * (1.0 + o.abs()));
            }
        }
    }
}

#[test]
fn inverses_concrete() {
    // M = T(1,2,3)·Rz(90°): the inverse takes (1,2,3) back to the origin and
    // (1,3,3) = M (1,0,0) back to (1,0,0).
    let m = translation3d(1.0, 2.0, 3.0) * homogeneous3d(rotation_z(FRAC_PI_2));
    for inv in [rigid_inverse(&m), affine_inverse(&m)] {
        assert_close3(transform_point3(&inv, v3(1.0, 2.0, 3.0)), Vec3::zero(), EPS);
        assert_close3(transform_point3(&inv, v3(1.0, 3.0, 3.0)), v3(1.0, 0.0, 0.0), EPS);
    }
    // General inverse of a stretch and translation: x' = 2x + 1.
    let m = translation3d(1.0, 0.0, 0.0) * homogeneous3d(stretch3d(2.0, 4.0, 0.5));
    let inv = affine_inverse(&m);
    assert_close3(transform_point3(&inv, v3(5.0, 4.0, 1.0)), v3(2.0, 1.0, 2.0), EPS);
    // The rigid fast path is wrong for scale (documented precondition).
    assert!(rigid_inverse(&m).max_abs_diff(&inv) > 0.1);
    // A singular linear part gives non-finite entries, no panic.
    let sing = homogeneous3d(stretch3d(1.0, 0.0, 1.0));
    assert!(affine_inverse(&sing).m.iter().flatten().any(|v| !v.is_finite()));
}

#[test]
fn normal_under_non_uniform_scale_concrete() {
    // Stretch x by 2: the plane x = y (normal (1,-1,0)/√2, tangent (1,1,0)) becomes the plane
    // through (2,1,0); its normal is proportional to (1/2, -1, 0).
    let m = homogeneous3d(stretch3d(2.0, 1.0, 1.0));
    let n = v3(1.0, -1.0, 0.0) * (1.0 / SQRT_2);
    let nn = transform_normal3(&m, n);
    assert_close3(nn, v3(0.5, -1.0, 0.0) * (1.0 / SQRT_2), EPS);
    let tangent = transform_direction3(&m, v3(1.0, 1.0, 0.0));
    assert!(nn.dot(tangent).abs() < EPS);
    // Transforming the normal like a direction would be wrong here.
    assert!(transform_direction3(&m, n).dot(tangent).abs() > 0.5);
    // Not normalised, and translation is ignored.
    let mt = translation3d(5.0, 6.0, 7.0) * m;
    assert_close3(transform_normal3(&mt, v3(1.0, 0.0, 0.0)), v3(0.5, 0.0, 0.0), EPS);
}

#[test]
fn trs_concrete() {
    // Scale x by 2, rotate 90° about z, translate by (1,2,3): (1,0,0) -> (2,0,0) -> (0,2,0)
    // -> (1,4,3).
    let q = Quat::from_unit_axis_angle(Vec3::unit_z(), FRAC_PI_2);
    let m = trs_to_affine(v3(1.0, 2.0, 3.0), q, v3(2.0, 1.0, 1.0));
    assert_close3(transform_point3(&m, v3(1.0, 0.0, 0.0)), v3(1.0, 4.0, 3.0), EPS);
    // (0,1,0) -> (0,1,0) -> (-1,0,0) -> (0,2,3).
    assert_close3(transform_point3(&m, v3(0.0, 1.0, 0.0)), v3(0.0, 2.0, 3.0), EPS);
}

// ---------------------------------------------------------------- rotation-matrix checks

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn rotations_have_zero_residual_and_det_one(r in rotation()) {
        prop_assert!(orthogonality_residual(&r) < 1e-12);
        prop_assert!((r.determinant() - 1.0).abs() < 1e-12);
        prop_assert!(is_rotation(&r, 1e-9));
    }

    #[test]
    fn orthonormalize_perturbed_rotation(r in rotation(),
                                         e in proptest::array::uniform9(-1e-3f64..1e-3)) {
        let mut p = r;
        for (k, d) in e.iter().enumerate() {
            p.m[k / 3][k % 3] += d;
        }
        let o = orthonormalize(&p);
        prop_assert!(is_rotation(&o, 1e-12));
        prop_assert!(o.max_abs_diff(&r) < 1e-2, "{}", o.max_abs_diff(&r));
        // An exact rotation is left (almost) unchanged.
        prop_assert!(orthonormalize(&r).max_abs_diff(&r) < 1e-12);
    }

    #[test]
    fn orthonormalize_any_full_rank_gives_rotation(m in affine()) {
        let o = orthonormalize(&affine_linear(&m));
        prop_assert!(is_rotation(&o, 1e-9), "{:?}", o);
    }
}

#[test]
fn residual_values_for_non_rotations() {
    // Shear with factor k: RᵀR − I = [[0, k, 0], [k, k², 0], [0, 0, 0]], norm √(2k² + k⁴).
    let o = 0.0;
    let s = shear3d(1.0, o, o, o, o, o);
    assert!((orthogonality_residual(&s) - 3f64.sqrt()).abs() < EPS);
    let s = shear3d(o, o, o, o, o, 0.5);
    assert!((orthogonality_residual(&s) - (0.5f64 + 0.0625).sqrt()).abs() < EPS);
    assert!(!is_rotation(&s, 1e-3));
    // Uniform scale 2: RᵀR − I = 3 I, norm √27.
    assert!((orthogonality_residual(&scale3d(2.0)) - 27f64.sqrt()).abs() < EPS);
    // A reflection is orthogonal but not a rotation.
    let refl = stretch3d(1.0, 1.0, -1.0);
    assert_eq!(orthogonality_residual(&refl), 0.0);
    assert_eq!(refl.determinant(), -1.0);
    assert!(!is_rotation(&refl, 1e-6));
    // NaN is never a rotation.
    let mut n = Mat3::<f64>::identity();
    n.m[1][2] = f64::NAN;
    assert!(orthogonality_residual(&n).is_nan());
    assert!(!is_rotation(&n, 1.0));
    // f32 instance.
    assert!(is_rotation(&rotation_x(0.7f32), 1e-6));
}

#[test]
fn orthonormalize_concrete_and_degenerate() {
    // Column 0 keeps its direction, column 1 loses its column-0 part, column 2 = e0 × e1.
    let m = Mat3::from_rows([[2.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 5.0]]);
    assert_close_m(&orthonormalize(&m), &Mat3::identity(), EPS);
    // The third column is ignored: a reflection comes back with it flipped.
    let refl = stretch3d(1.0, 1.0, -1.0);
    assert_close_m(&orthonormalize(&refl), &Mat3::identity(), EPS);
    // A shear in the first two columns is removed.
    let r = rotation_y(0.4) * rotation_x(-1.1);
    let sheared = r * shear3d(0.3, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert_close_m(&orthonormalize(&sheared), &r, 1e-12);
    // Degenerate input: NaN, no panic.
    let zero = Mat3::from_rows([[0.0; 3]; 3]);
    assert!(orthonormalize(&zero).m.iter().flatten().all(|v| v.is_nan()));
    let parallel = Mat3::from_rows([[1.0, 2.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    assert!(orthonormalize(&parallel).m.iter().flatten().any(|v| v.is_nan()));
}
