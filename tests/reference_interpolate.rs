//! Interpolation reference: lerp, nlerp, slerp (endpoints, constant angular velocity,
//! shortest path, nearly equal and opposite inputs, glam) and the squad spline (through the
//! keyframes, C¹ at keyframes).

use crate::common;

use common::{quat_distance, unit_quat, unit_vec3, vec3};
use core::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI};
use proptest::prelude::*;
use quatlanes::reference::{
    Quat, Vec3, lerp, quat_lerp, quat_nlerp, quat_slerp, quat_squad, squad_control_point, vec3_lerp,
};

/// 4D angle between two unit quaternions, robust for tiny angles.
fn angle4(a: Quat<f64>, b: Quat<f64>) -> f64 {
    2.0 * (a - b).norm().atan2((a + b).norm())
}

/// Rotation angle (in [0, π]) of the relative rotation between two unit quaternions.
fn rotation_angle_between(a: Quat<f64>, b: Quat<f64>) -> f64 {
    let d = a.conjugate() * b;
    let d = if d.w < 0.0 { -d } else { d };
    d.to_axis_angle().1
}

#[test]
fn scalar_and_vector_lerp() {
    assert_eq!(lerp(2.0, 6.0, 0.25), 3.0);
    assert_eq!(lerp(2.0, 6.0, 1.5), 8.0);
    assert_eq!(lerp(0.1, 0.7, 0.0), 0.1);
    assert_eq!(lerp(0.1, 0.7, 1.0), 0.7);
    assert!(lerp(0.0, 1.0, f64::NAN).is_nan());
    let a = Vec3::new(1.0, 2.0, 3.0);
    let b = Vec3::new(-1.0, 0.0, 7.0);
    assert_eq!(vec3_lerp(a, b, 0.5), Vec3::new(0.0, 1.0, 5.0));
    assert_eq!(vec3_lerp(a, b, 0.0), a);
    assert_eq!(vec3_lerp(a, b, 1.0), b);
}

#[test]
fn quat_lerp_is_componentwise_without_flip() {
    let a = Quat::new(1.0, 2.0, 3.0, 4.0);
    let b = Quat::new(-3.0, 2.0, 1.0, 0.0);
    assert_eq!(quat_lerp(a, b, 0.25), Quat::new(0.0, 2.0, 2.5, 3.0));
    assert_eq!(quat_lerp(a, -a, 0.5), Quat::new(0.0, 0.0, 0.0, 0.0));
    assert_eq!(quat_lerp(a, b, 0.0), a);
    assert_eq!(quat_lerp(a, b, 1.0), b);
}

#[test]
fn slerp_concrete() {
    let id = Quat::<f64>::identity();
    let rz = |a: f64| Quat::from_axis_angle(Vec3::unit_z(), a);
    let m = quat_slerp(id, rz(FRAC_PI_2), 0.5);
    assert!(m.max_abs_diff(rz(PI / 4.0)) < 1e-15);
    let m = quat_slerp(id, rz(FRAC_PI_2), 0.25);
    assert!(m.max_abs_diff(rz(PI / 8.0)) < 1e-15);
    // rotates x by 22.5°
    let v = m.rotate_vec3(Vec3::unit_x());
    let c = (PI / 8.0).cos();
    let s = (PI / 8.0).sin();
    assert!(v.max_abs_diff(Vec3::new(c, s, 0.0)) < 1e-15);
    // dot exactly 0 (a rotation by π apart): 1 and i
    let i = Quat::new(0.0, 1.0, 0.0, 0.0);
    let m = quat_slerp(id, i, 0.5);
    assert!(m.max_abs_diff(Quat::new(FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0, 0.0)) < 1e-15);
    // shortest path: the 350° rotation is −10°; slerp to it goes through −5°
    let m = quat_slerp(id, rz(350f64.to_radians()), 0.5);
    assert!(quat_distance(m, rz(-5f64.to_radians())) < 1e-15);
    // NaN t gives NaN, also for equal inputs
    assert!(quat_slerp(id, rz(1.0), f64::NAN).w.is_nan());
    assert!(quat_slerp(id, id, f64::NAN).w.is_nan());
    assert!(quat_slerp(id, Quat::new(f64::NAN, 0.0, 0.0, 0.0), 0.5).w.is_nan());
}

#[test]
fn nlerp_concrete() {
    let id = Quat::<f64>::identity();
    let rz = Quat::from_axis_angle(Vec3::unit_z(), FRAC_PI_2);
    // nlerp at 0.5 coincides with slerp (symmetry)
    assert!(quat_nlerp(id, rz, 0.5).max_abs_diff(quat_slerp(id, rz, 0.5)) < 1e-15);
    // …but not at 0.25 (no constant angular velocity)
    assert!(quat_nlerp(id, rz, 0.25).max_abs_diff(quat_slerp(id, rz, 0.25)) > 1e-3);
    // shortest path: flipping b changes nothing
    assert_eq!(quat_nlerp(id, -rz, 0.3), quat_nlerp(id, rz, 0.3));
    assert_eq!(quat_nlerp(id, rz, 0.0), id);
}

#[test]
fn slerp_nearly_equal_and_opposite() {
    let q = Quat::from_axis_angle(Vec3::new(0.3, -0.4, 0.8), 1.1f64);
    for &eps in &[1e-3, 1e-6, 1e-9, 1e-12, 1e-15, 1e-300, 0.0] {
        let d = Quat::from_axis_angle(Vec3::new(-0.2, 0.9, 0.1), eps);
        let b = q * d;
        for &t in &[0.0, 0.1, 0.5, 0.9, 1.0] {
            let m = quat_slerp(q, b, t);
            let expect = q * Quat::from_axis_angle(Vec3::new(-0.2, 0.9, 0.1), t * eps);
            assert!(m.max_abs_diff(expect) < 3e-16, "eps {eps} t {t}: {m:?} vs {expect:?}");
            assert!((m.norm() - 1.0).abs() < 3e-16);
        }
    }
    // opposite inputs: the same rotation, the result is q
    for &t in &[0.0, 0.3, 0.5, 1.0] {
        assert!(quat_slerp(q, -q, t).max_abs_diff(q) < 1e-15);
        assert!(quat_slerp(q, q, t).max_abs_diff(q) < 1e-15);
        assert!(quat_nlerp(q, -q, t).max_abs_diff(q) < 1e-15);
    }
}

#[test]
fn slerp_f32_against_glam() {
    let a = Quat::<f32>::from_axis_angle(Vec3::new(1.0, 2.0, 3.0), 0.8);
    let b = Quat::<f32>::from_axis_angle(Vec3::new(-1.0, 0.5, 0.2), 2.5);
    let ga = glam::Quat::from_xyzw(a.x, a.y, a.z, a.w);
    let gb = glam::Quat::from_xyzw(b.x, b.y, b.z, b.w);
    for &t in &[0.0f32, 0.2, 0.5, 0.77, 1.0] {
        let m = quat_slerp(a, b, t);
        let g = ga.slerp(gb, t);
        assert!(m.max_abs_diff(Quat::new(g.w, g.x, g.y, g.z)) < 2e-6);
        let n = quat_nlerp(a, b, t);
        let g = ga.lerp(gb, t);
        assert!(n.max_abs_diff(Quat::new(g.w, g.x, g.y, g.z)) < 2e-6);
    }
}

/// Keyframes: a random start and random relative rotations of up to `max` radians, so
/// consecutive keyframes have consistent signs.
fn keyframes(n: usize, max: f64) -> impl Strategy<Value = Vec<Quat<f64>>> {
    (unit_quat(), proptest::collection::vec((unit_vec3(), 0.05f64..1.0), n - 1)).prop_map(
        move |(q0, steps)| {
            let mut out = vec![q0];
            for (u, a) in steps {
                let last = *out.last().unwrap();
                out.push(last * Quat::from_axis_angle(u, a * max));
            }
            out
        },
    )
}

/// Control points for every keyframe, duplicating the end keyframes as missing neighbours.
fn controls(q: &[Quat<f64>]) -> Vec<Quat<f64>> {
    (0..q.len())
        .map(|i| {
            let prev = q[i.saturating_sub(1)];
            let next = q[(i + 1).min(q.len() - 1)];
            squad_control_point(prev, q[i], next)
        })
        .collect()
}

/// Second-order one-sided derivatives of `f` at `t = 0` (forward) and `t = 1` (backward).
fn d_at_0(f: impl Fn(f64) -> Quat<f64>, h: f64) -> Quat<f64> {
    (f(0.0).scale(-3.0) + f(h).scale(4.0) - f(2.0 * h)).scale(1.0 / (2.0 * h))
}
fn d_at_1(f: impl Fn(f64) -> Quat<f64>, h: f64) -> Quat<f64> {
    (f(1.0).scale(3.0) - f(1.0 - h).scale(4.0) + f(1.0 - 2.0 * h)).scale(1.0 / (2.0 * h))
}

#[test]
fn squad_concrete() {
    // Uniform steps about one axis: the control points are the keyframes themselves and
    // squad is slerp, i.e. the uniform rotation.
    let rz = |a: f64| Quat::from_axis_angle(Vec3::unit_z(), a);
    let q = [rz(0.0), rz(0.5), rz(1.0), rz(1.5)];
    let s = controls(&q);
    assert!(s[1].max_abs_diff(q[1]) < 1e-15);
    assert!(s[2].max_abs_diff(q[2]) < 1e-15);
    for &t in &[0.0, 0.25, 0.5, 1.0] {
        let m = quat_squad(q[1], s[1], s[2], q[2], t);
        assert!(m.max_abs_diff(rz(0.5 + 0.5 * t)) < 1e-15);
    }
    // with a0 = q0, a1 = q1 squad reduces to slerp
    let a = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 1.0), 0.4);
    let b = Quat::from_axis_angle(Vec3::new(0.0, 1.0, 1.0), 1.4);
    for &t in &[0.1, 0.6] {
        assert!(quat_squad(a, a, b, b, t).max_abs_diff(quat_slerp(a, b, t)) < 1e-15);
    }
    // a concrete non-uniform control point: keyframes Rz(0), Rz(1), Rz(3) about z:
    // s = Rz(1)·exp(−(ln Rz(2) + ln Rz(−1))/4) = Rz(1)·Rz(−(2 − 1)/4) = Rz(0.75).
    let s = squad_control_point(rz(0.0), rz(1.0), rz(3.0));
    assert!(s.max_abs_diff(rz(0.75)) < 1e-15);
    // NaN t
    assert!(quat_squad(a, a, b, b, f64::NAN).w.is_nan());
}

#[test]
fn naive_slerp_chain_is_not_c1() {
    // Sanity check of the C¹ test below: chained slerps have a kink at the keyframe.
    let q = [
        Quat::identity(),
        Quat::from_axis_angle(Vec3::unit_z(), 0.8),
        Quat::from_axis_angle(Vec3::new(1.0, 0.0, 1.0), 1.3),
    ];
    let h = 1e-4;
    let l = d_at_1(|t| quat_slerp(q[0], q[1], t), h);
    let r = d_at_0(|t| quat_slerp(q[1], q[2], t), h);
    assert!(l.max_abs_diff(r) > 0.1);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5000))]

    #[test]
    fn slerp_endpoints_exact(a in unit_quat(), b in unit_quat()) {
        let bb = if a.dot(b) < 0.0 { -b } else { b };
        prop_assert_eq!(quat_slerp(a, b, 0.0), a);
        prop_assert_eq!(quat_slerp(a, b, 1.0), bb);
        prop_assert_eq!(quat_nlerp(a, b, 0.0), a.normalize());
    }

    #[test]
    fn slerp_constant_angular_velocity(a in unit_quat(), b in unit_quat(), t in 0.0f64..1.0) {
        let bb = if a.dot(b) < 0.0 { -b } else { b };
        let theta = angle4(a, bb);
        let m = quat_slerp(a, b, t);
        prop_assert!((m.norm() - 1.0).abs() < 1e-15);
        prop_assert!((angle4(a, m) - t * theta).abs() < 1e-14);
        prop_assert!((angle4(m, bb) - (1.0 - t) * theta).abs() < 1e-14);
        // as rotations: the relative rotation from a grows linearly, up to the shortest angle
        let rot = rotation_angle_between(a, b);
        prop_assert!(rot <= PI + 1e-15);
        prop_assert!((rotation_angle_between(a, m) - t * rot).abs() < 1e-13);
        // on the great arc: a·exp(t·ln(a*b))
        let arc = a * (a.conjugate() * bb).ln().scale(t).exp();
        prop_assert!(m.max_abs_diff(arc) < 1e-14);
    }

    #[test]
    fn slerp_takes_shortest_path(a in unit_quat(), b in unit_quat(), t in -0.5f64..1.5) {
        prop_assert!(quat_slerp(a, b, t).max_abs_diff(quat_slerp(a, -b, t)) < 1e-15);
        prop_assert!(quat_nlerp(a, b, t.clamp(0.0, 1.0))
            .max_abs_diff(quat_nlerp(a, -b, t.clamp(0.0, 1.0))) < 1e-15);
    }

    #[test]
    fn slerp_nearly_equal(a in unit_quat(), axis in unit_vec3(), e in -16.0f64..-4.0, t in 0.0f64..1.0) {
        let eps = 10f64.powf(e);
        let b = a * Quat::from_axis_angle(axis, eps);
        let m = quat_slerp(a, b, t);
        prop_assert!(!m.w.is_nan());
        prop_assert!(m.max_abs_diff(a * Quat::from_axis_angle(axis, t * eps)) < 5e-16);
    }

    #[test]
    fn slerp_matches_glam_f32(a in unit_quat(), b in unit_quat(), t in 0.0f64..1.0) {
        prop_assume!(a.dot(b).abs() < 0.99);
        let (a, b, t) = (a.cast::<f32>(), b.cast::<f32>(), t as f32);
        let g = glam::Quat::from_xyzw(a.x, a.y, a.z, a.w)
            .slerp(glam::Quat::from_xyzw(b.x, b.y, b.z, b.w), t);
        prop_assert!(quat_slerp(a, b, t).max_abs_diff(Quat::new(g.w, g.x, g.y, g.z)) < 1e-5);
    }

    #[test]
    fn nlerp_is_unit_and_between(a in unit_quat(), b in unit_quat(), t in 0.0f64..1.0) {
        let n = quat_nlerp(a, b, t);
        prop_assert!((n.norm() - 1.0).abs() < 1e-15);
        let bb = if a.dot(b) < 0.0 { -b } else { b };
        let theta = angle4(a, bb);
        prop_assert!(angle4(a, n) <= theta + 1e-14);
        prop_assert!(angle4(n, bb) <= theta + 1e-14);
        let v = Vec3::new(1.0, 2.0, 3.0);
        prop_assert!((n.rotate_vec3(v).length() - v.length()).abs() < 1e-13);
    }

    #[test]
    fn squad_passes_through_keyframes(q in keyframes(4, 1.2)) {
        let s = controls(&q);
        for i in 0..3 {
            prop_assert_eq!(quat_squad(q[i], s[i], s[i + 1], q[i + 1], 0.0), q[i]);
            prop_assert_eq!(quat_squad(q[i], s[i], s[i + 1], q[i + 1], 1.0), q[i + 1]);
            let mid = quat_squad(q[i], s[i], s[i + 1], q[i + 1], 0.5);
            prop_assert!((mid.norm() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn squad_is_c1_at_keyframes(q in keyframes(5, 1.2), v in vec3()) {
        let s = controls(&q);
        let (q, s) = (&q[..], &s[..]);
        let seg = move |i: usize| move |t: f64| quat_squad(q[i], s[i], s[i + 1], q[i + 1], t);
        let h = 1e-4;
        for k in 1..4 {
            let left = d_at_1(seg(k - 1), h);
            let right = d_at_0(seg(k), h);
            let scale = left.norm().max(1.0);
            prop_assert!(left.max_abs_diff(right) < 1e-6 * scale,
                "keyframe {}: {:?} vs {:?}", k, left, right);
            // and so the rotated vector moves continuously in velocity too
            let rl = d_at_1(|t| Quat::pure(seg(k - 1)(t).rotate_vec3(v)), h).vector();
            let rr = d_at_0(|t| Quat::pure(seg(k)(t).rotate_vec3(v)), h).vector();
            prop_assert!(rl.max_abs_diff(rr) < 1e-5 * (1.0 + v.length()));
        }
    }
}
