//! Dual-quaternion reference: construction, transforming points and vectors, composition
//! order, normalisation, translation recovery, conjugates and inverse.

use crate::common;

use common::{unit_quat, vec3};
use core::f64::consts::FRAC_PI_2;
use proptest::prelude::*;
use quatlanes::reference::{DualQuat, Quat, Vec3};

fn rz90() -> Quat<f64> {
    Quat::from_axis_angle(Vec3::unit_z(), FRAC_PI_2)
}

fn assert_vec(a: Vec3<f64>, b: Vec3<f64>, tol: f64) {
    assert!(a.max_abs_diff(b) < tol, "{a:?} vs {b:?}");
}

#[test]
fn concrete_transforms() {
    let t = Vec3::new(1.0, 2.0, 3.0);
    let d = DualQuat::from_rotation_translation(rz90(), t);
    // rotate first (x → y), then translate
    assert_vec(d.transform_point(Vec3::unit_x()), Vec3::new(1.0, 3.0, 3.0), 1e-15);
    assert_vec(d.transform_point(Vec3::zero()), t, 1e-15);
    // directions are only rotated
    assert_vec(d.transform_vector(Vec3::unit_x()), Vec3::unit_y(), 1e-15);
    assert_vec(d.translation(), t, 1e-15);
    assert_eq!(d.rotation(), rz90());
    // the dual part is ½(0, t)·q, literally: for q = 1 it is (0, t/2)
    let p = DualQuat::from_translation(t);
    assert_eq!(p.real, Quat::identity());
    assert_eq!(p.dual, Quat::new(0.0, 0.5, 1.0, 1.5));
    assert_eq!(p.transform_point(Vec3::new(1.0, 1.0, 1.0)), Vec3::new(2.0, 3.0, 4.0));
    assert_eq!(p.transform_vector(Vec3::new(1.0, 1.0, 1.0)), Vec3::new(1.0, 1.0, 1.0));
    // identity
    let id = DualQuat::<f64>::identity();
    assert_eq!(id.transform_point(t), t);
    assert_eq!(id.translation(), Vec3::zero());
    // a * b applies b first: translate then rotate vs rotate then translate
    let r = DualQuat::from_rotation(rz90());
    let tr_after_rot = p * r; // rotate, then translate
    let rot_after_tr = r * p; // translate, then rotate
    assert_vec(tr_after_rot.transform_point(Vec3::unit_x()), Vec3::new(1.0, 3.0, 3.0), 1e-15);
    assert_vec(rot_after_tr.transform_point(Vec3::unit_x()), Vec3::new(-2.0, 2.0, 3.0), 1e-15);
    assert!(tr_after_rot.max_abs_diff(d) < 1e-16);
    assert_vec(rot_after_tr.translation(), Vec3::new(-2.0, 1.0, 3.0), 1e-15);
}

#[test]
fn conjugates_concrete() {
    let d = DualQuat::new(Quat::new(1.0, 2.0, 3.0, 4.0), Quat::new(5.0, 6.0, 7.0, 8.0));
    assert_eq!(
        d.conjugate(),
        DualQuat::new(Quat::new(1.0, -2.0, -3.0, -4.0), Quat::new(5.0, -6.0, -7.0, -8.0))
    );
    assert_eq!(
        d.dual_conjugate(),
        DualQuat::new(Quat::new(1.0, 2.0, 3.0, 4.0), Quat::new(-5.0, -6.0, -7.0, -8.0))
    );
    assert_eq!(
        d.combined_conjugate(),
        DualQuat::new(Quat::new(1.0, -2.0, -3.0, -4.0), Quat::new(-5.0, 6.0, 7.0, 8.0))
    );
    // product, literally: real = a_r b_r, dual = a_r b_d + a_d b_r
    let e = DualQuat::new(Quat::new(0.0, 1.0, 0.0, 0.0), Quat::new(0.0, 0.0, 1.0, 0.0));
    let p = d * e;
    assert_eq!(p.real, d.real * e.real);
    assert_eq!(p.dual, d.real * e.dual + d.dual * e.real);
    assert_eq!(d + e, DualQuat::new(d.real + e.real, d.dual + e.dual));
    assert_eq!(d.scale(2.0), DualQuat::new(d.real.scale(2.0), d.dual.scale(2.0)));
    assert_eq!(d.dot_real(e), 2.0);
}

#[test]
fn normalize_concrete_and_nan() {
    // a translation by (2, 0, 0) scaled by 3, with a spurious dual component along real
    let d = DualQuat::new(Quat::new(3.0, 0.0, 0.0, 0.0), Quat::new(0.6, 3.0, 0.0, 0.0));
    let n = d.normalize();
    assert_eq!(n.real, Quat::identity());
    assert_eq!(n.dual, Quat::new(0.0, 1.0, 0.0, 0.0));
    assert_eq!(n.translation(), Vec3::new(2.0, 0.0, 0.0));
    let z = DualQuat::new(Quat::new(0.0f64, 0.0, 0.0, 0.0), Quat::identity());
    assert!(z.normalize().real.w.is_nan());
    let nan = DualQuat::from_rotation_translation(rz90(), Vec3::new(f64::NAN, 0.0, 0.0));
    assert!(nan.transform_point(Vec3::zero()).x.is_nan());
}

#[test]
fn f32_against_glam() {
    let q = Quat::<f32>::from_axis_angle(Vec3::new(0.3, 0.5, -0.2), 1.7);
    let t = Vec3::new(0.5f32, -2.0, 4.0);
    let p = Vec3::new(1.5f32, 0.25, -3.0);
    let d = DualQuat::from_rotation_translation(q, t);
    let g = glam::Quat::from_xyzw(q.x, q.y, q.z, q.w).mul_vec3(glam::Vec3::new(p.x, p.y, p.z))
        + glam::Vec3::new(t.x, t.y, t.z);
    assert!(d.transform_point(p).max_abs_diff(Vec3::new(g.x, g.y, g.z)) < 1e-5);
    let back = d.cast::<f64>().cast::<f32>();
    assert_eq!(back, d);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn transform_point_is_rotate_then_translate(q in unit_quat(), t in vec3(), p in vec3()) {
        let d = DualQuat::from_rotation_translation(q, t);
        let expect = q.to_mat3().mul_vec3(p) + t;
        prop_assert!(d.transform_point(p).max_abs_diff(expect) < 1e-13);
        prop_assert!(d.transform_vector(p).max_abs_diff(q.to_mat3().mul_vec3(p)) < 1e-13);
        prop_assert!(d.translation().max_abs_diff(t) < 1e-14);
        prop_assert_eq!(d.rotation(), q);
        // a unit dual quaternion: |real| = 1, real·dual = 0
        prop_assert!((d.real.norm() - 1.0).abs() < 1e-15);
        prop_assert!(d.real.dot(d.dual).abs() < 1e-14);
        // −σ is the same transform
        prop_assert!((-d).transform_point(p).max_abs_diff(expect) < 1e-13);
        // the translation then the rotation as separate factors
        let f = DualQuat::from_translation(t) * DualQuat::from_rotation(q);
        prop_assert!(f.max_abs_diff(d) < 1e-15);
    }

    #[test]
    fn product_composes_right_first(qa in unit_quat(), ta in vec3(), qb in unit_quat(), tb in vec3(), p in vec3()) {
        let a = DualQuat::from_rotation_translation(qa, ta);
        let b = DualQuat::from_rotation_translation(qb, tb);
        let ab = a * b;
        prop_assert!(ab.transform_point(p).max_abs_diff(a.transform_point(b.transform_point(p))) < 1e-12);
        // rotation qa·qb, translation Ra·tb + ta
        prop_assert!(ab.rotation().max_abs_diff(qa * qb) < 1e-15);
        let t = qa.to_mat3().mul_vec3(tb) + ta;
        prop_assert!(ab.translation().max_abs_diff(t) < 1e-13);
        // stays unit
        prop_assert!((ab.real.norm() - 1.0).abs() < 1e-14);
        prop_assert!(ab.real.dot(ab.dual).abs() < 1e-13);
    }

    #[test]
    fn inverse_undoes(q in unit_quat(), t in vec3(), p in vec3()) {
        let d = DualQuat::from_rotation_translation(q, t);
        prop_assert!((d * d.inverse()).max_abs_diff(DualQuat::identity()) < 1e-14);
        prop_assert!((d.inverse() * d).max_abs_diff(DualQuat::identity()) < 1e-14);
        prop_assert!(d.inverse().transform_point(d.transform_point(p)).max_abs_diff(p) < 1e-13);
    }

    #[test]
    fn normalize_gives_unit_dual_quaternion(
        q in unit_quat(), t in vec3(), s in 0.1f64..10.0, junk in -1.0f64..1.0, p in vec3()
    ) {
        // scaled, plus a dual component along real that normalisation must remove
        let d = DualQuat::from_rotation_translation(q, t);
        let messy = DualQuat::new(d.real.scale(s), d.dual.scale(s) + d.real.scale(junk));
        let n = messy.normalize();
        prop_assert!((n.real.norm() - 1.0).abs() < 1e-15);
        prop_assert!(n.real.dot(n.dual).abs() < 1e-14);
        prop_assert!(n.translation().max_abs_diff(t) < 1e-13);
        prop_assert!(n.real.max_abs_diff(q) < 1e-15);
        prop_assert!(n.transform_point(p).max_abs_diff(d.transform_point(p)) < 1e-12);
    }

    #[test]
    fn blend_then_normalize(qa in unit_quat(), ta in vec3(), qb in unit_quat(), tb in vec3(), w in 0.0f64..1.0) {
        let a = DualQuat::from_rotation_translation(qa, ta);
        let mut b = DualQuat::from_rotation_translation(qb, tb);
        if a.dot_real(b) < 0.0 {
            b = -b;
        }
        let n = (a.scale(1.0 - w) + b.scale(w)).normalize();
        prop_assert!((n.real.norm() - 1.0).abs() < 1e-15);
        prop_assert!(n.real.dot(n.dual).abs() < 1e-13);
        // the blended transform is rigid: it preserves distances
        let (p1, p2) = (Vec3::new(1.0, 2.0, 3.0), Vec3::new(-2.0, 0.5, 1.0));
        let d0 = (p1 - p2).length();
        let d1 = (n.transform_point(p1) - n.transform_point(p2)).length();
        prop_assert!((d0 - d1).abs() < 1e-12);
        // endpoints of the blend are the inputs
        prop_assert!((a.scale(1.0) + b.scale(0.0)).normalize().max_abs_diff(a) < 1e-14);
    }
}
