//! Linear blend and dual-quaternion skinning of the reference path.

use crate::common;

use common::{unit_quat, unit_vec3, vec3};
use core::f64::consts::{FRAC_PI_2, PI};
use proptest::prelude::*;
use quatlanes::Error;
use quatlanes::reference::*;

const EPS: f64 = 1e-12;

fn v3(x: f64, y: f64, z: f64) -> Vec3<f64> {
    Vec3::new(x, y, z)
}
fn assert_close3(a: Vec3<f64>, b: Vec3<f64>, tol: f64) {
    assert!(a.max_abs_diff(b) <= tol, "{a:?} != {b:?} (tol {tol})");
}
fn rigid_m(q: Quat<f64>, t: Vec3<f64>) -> Mat4<f64> {
    affine_from_linear_translation(q.to_mat3(), t)
}

/// Runs LBS on one vertex.
fn lbs1(palette: &[Mat4<f64>], p: Vec3<f64>, n: Vec3<f64>, inf: Influences<f64>) -> [Vec3<f64>; 2] {
    let (mut op, mut on) = ([Vec3::zero()], [Vec3::zero()]);
    skin_lbs(palette, &[p], &[n], &[inf], &mut op, &mut on).unwrap();
    [op[0], on[0]]
}

/// Runs DQS on one vertex.
fn dqs1(
    palette: &[DualQuat<f64>],
    p: Vec3<f64>,
    n: Vec3<f64>,
    inf: Influences<f64>,
) -> [Vec3<f64>; 2] {
    let (mut op, mut on) = ([Vec3::zero()], [Vec3::zero()]);
    skin_dqs(palette, &[p], &[n], &[inf], &mut op, &mut on).unwrap();
    [op[0], on[0]]
}

fn dq_palette(m: &[Mat4<f64>]) -> Vec<DualQuat<f64>> {
    let mut out = vec![DualQuat::identity(); m.len()];
    dual_quat_palette(m, &mut out).unwrap();
    out
}

// ---------------------------------------------------------------- strategies

fn rigid() -> impl Strategy<Value = Mat4<f64>> {
    (unit_quat(), vec3()).prop_map(|(q, t)| rigid_m(q, t))
}

/// Affine palette matrices with non-uniform (positive or mirrored) scale.
fn affine() -> impl Strategy<Value = Mat4<f64>> {
    (unit_quat(), vec3(), (0.3f64..3.0, 0.3f64..3.0, -3.0f64..-0.3))
        .prop_map(|(q, t, (a, b, c))| trs_to_affine(t, q, v3(a, b, c)))
}

/// Four joint indices below `n` and positive weights summing to 1.
fn influences(n: usize) -> impl Strategy<Value = Influences<f64>> {
    (proptest::array::uniform4(0..n as u16), proptest::array::uniform4(0.01f64..1.0)).prop_map(
        |(j, w)| {
            let s: f64 = w.iter().sum();
            Influences::new(j, w.map(|x| x / s))
        },
    )
}

// ---------------------------------------------------------------- LBS

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn one_influence_lbs_is_the_matrix(pal in proptest::collection::vec(affine(), 3),
                                       j in 0u16..3, p in vec3(), n in unit_vec3()) {
        let [sp, sn] = lbs1(&pal, p, n, Influences::single(j));
        let m = &pal[usize::from(j)];
        prop_assert!(sp.max_abs_diff(transform_point3(m, p)) < 1e-12);
        prop_assert!(sn.max_abs_diff(transform_normal3(m, n)) < 1e-12);
    }

    #[test]
    fn one_influence_dqs_is_the_rigid_matrix(pal in proptest::collection::vec(rigid(), 3),
                                             j in 0u16..3, p in vec3(), n in unit_vec3()) {
        let dq = dq_palette(&pal);
        let [sp, sn] = dqs1(&dq, p, n, Influences::single(j));
        let m = &pal[usize::from(j)];
        prop_assert!(sp.max_abs_diff(transform_point3(m, p)) < 1e-9);
        prop_assert!(sn.max_abs_diff(transform_direction3(m, n)) < 1e-12);
    }

    #[test]
    fn lbs_normal_is_perpendicular_to_skinned_tangent(pal in proptest::collection::vec(affine(), 2),
                                                      j in 0u16..2, a in unit_vec3(), b in unit_vec3()) {
        // One influence: the surface is transformed by one affine map, so the skinned normal
        // stays perpendicular to the skinned tangents, also under non-uniform scale.
        let n = a.cross(b);
        let [_, sn] = lbs1(&pal, Vec3::zero(), n, Influences::single(j));
        let m = &pal[usize::from(j)];
        for t in [a, b] {
            let tt = transform_direction3(m, t);
            prop_assert!(sn.dot(tt).abs() < 1e-9 * (1.0 + sn.length() * tt.length()));
        }
    }

    #[test]
    fn lbs_is_the_weighted_sum(pal in proptest::collection::vec(affine(), 4),
                               inf in influences(4), p in vec3(), n in unit_vec3()) {
        let [sp, sn] = lbs1(&pal, p, n, inf);
        let mut ep = Vec3::zero();
        let mut en = Vec3::zero();
        for k in 0..4 {
            let m = &pal[usize::from(inf.joints[k])];
            ep = ep + transform_point3(m, p) * inf.weights[k];
            en = en + transform_normal3(m, n) * inf.weights[k];
        }
        prop_assert!(sp.max_abs_diff(ep) < 1e-12);
        prop_assert!(sn.max_abs_diff(en) < 1e-12);
        // Blending the matrices first gives the same point up to rounding.
        let mut blended = Mat4::from_rows([[0.0; 4]; 4]);
        for k in 0..4 {
            let m = pal[usize::from(inf.joints[k])].scale(inf.weights[k]);
            for r in 0..4 {
                for c in 0..4 {
                    blended.m[r][c] += m.m[r][c];
                }
            }
        }
        prop_assert!(sp.max_abs_diff(transform_point3(&blended, p)) < 1e-9);
    }
}

#[test]
fn half_half_between_two_translations_is_the_midpoint() {
    let pal = [translation3d(2.0, 0.0, 0.0), translation3d(0.0, 4.0, 0.0)];
    let inf = Influences::new([0, 1, 0, 0], [0.5, 0.5, 0.0, 0.0]);
    let p = v3(1.0, 1.0, 1.0);
    let n = v3(0.0, 0.0, 1.0);
    let [sp, sn] = lbs1(&pal, p, n, inf);
    assert_close3(sp, v3(2.0, 3.0, 1.0), EPS);
    assert_close3(sn, n, EPS);
    let [dp, dn] = dqs1(&dq_palette(&pal), p, n, inf);
    assert_close3(dp, v3(2.0, 3.0, 1.0), EPS);
    assert_close3(dn, n, EPS);
}

#[test]
fn lbs_normal_uses_inverse_transpose_and_is_not_normalised() {
    // Stretch x by 2: the normal (1,0,0) becomes (1/2, 0, 0).
    let pal = [homogeneous3d(stretch3d(2.0, 1.0, 1.0))];
    let [sp, sn] = lbs1(&pal, v3(1.0, 1.0, 1.0), v3(1.0, 0.0, 0.0), Influences::single(0));
    assert_close3(sp, v3(2.0, 1.0, 1.0), EPS);
    assert_close3(sn, v3(0.5, 0.0, 0.0), EPS);
    // The plane x = y: normal (1,-1,0), tangent (1,1,0) -> (2,1,0); skinned normal (1/2,-1,0).
    let [_, sn] = lbs1(&pal, Vec3::zero(), v3(1.0, -1.0, 0.0), Influences::single(0));
    assert_close3(sn, v3(0.5, -1.0, 0.0), EPS);
    assert!(sn.dot(v3(2.0, 1.0, 0.0)).abs() < EPS);
}

#[test]
fn weights_are_not_renormalised() {
    let pal = [translation3d(1.0, 0.0, 0.0)];
    let inf = Influences::new([0, 0, 0, 0], [2.0, 0.0, 0.0, 0.0]);
    let p = v3(1.0, 2.0, 3.0);
    // LBS: 2 · (p + (1,0,0)).
    let [sp, _] = lbs1(&pal, p, Vec3::unit_z(), inf);
    assert_close3(sp, v3(4.0, 4.0, 6.0), EPS);
    // DQS: a common factor of the weights cancels in the normalisation.
    let [dp, _] = dqs1(&dq_palette(&pal), p, Vec3::unit_z(), inf);
    assert_close3(dp, v3(2.0, 2.0, 3.0), EPS);
}

// ---------------------------------------------------------------- LBS vs DQS

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn lbs_and_dqs_agree_for_identical_influences(m in rigid(), other in rigid(),
                                                  w in proptest::array::uniform4(0.01f64..1.0),
                                                  p in vec3(), n in unit_vec3()) {
        // Every slot names a joint whose matrix is `m` (joints 0 and 2), so the blend is `m`
        // itself; joint 1 is some other transform with no influence.
        let pal = [m, other, m];
        let s: f64 = w.iter().sum();
        let inf = Influences::new([0, 2, 2, 0], w.map(|x| x / s));
        let [lp, ln] = lbs1(&pal, p, n, inf);
        let [dp, dn] = dqs1(&dq_palette(&pal), p, n, inf);
        prop_assert!(lp.max_abs_diff(dp) < 1e-9);
        prop_assert!(ln.max_abs_diff(dn) < 1e-9);
        prop_assert!(lp.max_abs_diff(transform_point3(&m, p)) < 1e-9);
    }

    #[test]
    fn dqs_is_rigid(pal in proptest::collection::vec(rigid(), 4), inf in influences(4),
                    p in vec3(), q in vec3(), n in unit_vec3()) {
        // Two points with the same influences move by the same rigid transform: distances
        // and normal lengths are preserved.
        let dq = dq_palette(&pal);
        let (mut op, mut on) = ([Vec3::zero(); 2], [Vec3::zero(); 2]);
        skin_dqs(&dq, &[p, q], &[n, n], &[inf, inf], &mut op, &mut on).unwrap();
        prop_assert!(((op[0] - op[1]).length() - (p - q).length()).abs() < 1e-9);
        prop_assert!((on[0].length() - 1.0).abs() < 1e-12);
        prop_assert!(on[0].max_abs_diff(on[1]) < 1e-12);
    }

    #[test]
    fn antipodal_palette_entries_give_the_same_result(pal in proptest::collection::vec(rigid(), 4),
                                                      flips in proptest::array::uniform4(any::<bool>()),
                                                      inf in influences(4),
                                                      p in vec3(), n in unit_vec3()) {
        let dq = dq_palette(&pal);
        let flipped: Vec<_> = dq.iter().zip(flips).map(|(&d, f)| if f { -d } else { d }).collect();
        let [ap, an] = dqs1(&dq, p, n, inf);
        let [bp, bn] = dqs1(&flipped, p, n, inf);
        prop_assert!(ap.max_abs_diff(bp) < 1e-9);
        prop_assert!(an.max_abs_diff(bn) < 1e-12);
    }
}

#[test]
fn candy_wrapper_lbs_collapses_dqs_does_not() {
    // Two joints on the x axis: the second twisted by 180° about x. A vertex at radius 1 from
    // the axis, weighted half and half.
    let twist = Quat::from_unit_axis_angle(Vec3::unit_x(), PI);
    let pal = [Mat4::identity(), rigid_m(twist, Vec3::zero())];
    let inf = Influences::new([0, 1, 0, 0], [0.5, 0.5, 0.0, 0.0]);
    let p = v3(0.25, 1.0, 0.0);
    let n = v3(0.0, 1.0, 0.0);
    let radius = |v: Vec3<f64>| (v.y * v.y + v.z * v.z).sqrt();
    let [lp, ln] = lbs1(&pal, p, n, inf);
    // LBS: (0,1,0) and (0,−1,0) average to the axis: volume collapses.
    assert!(radius(lp) < 1e-9, "{lp:?}");
    assert!(ln.length() < 1e-9);
    // DQS: the halfway rotation, 90° about x: (0,1,0) -> (0,0,1), radius kept.
    let [dp, dn] = dqs1(&dq_palette(&pal), p, n, inf);
    assert!((radius(dp) - 1.0).abs() < 1e-12);
    assert_close3(dp, v3(0.25, 0.0, 1.0), 1e-12);
    assert_close3(dn, v3(0.0, 0.0, 1.0), 1e-12);
    // At a 120° twist LBS keeps only cos 60° = 1/2 of the radius.
    let pal = [
        Mat4::identity(),
        rigid_m(Quat::from_unit_axis_angle(Vec3::unit_x(), 2.0 * PI / 3.0), Vec3::zero()),
    ];
    let [lp, _] = lbs1(&pal, p, n, inf);
    assert!((radius(lp) - 0.5).abs() < 1e-12);
    let [dp, _] = dqs1(&dq_palette(&pal), p, n, inf);
    assert!((radius(dp) - 1.0).abs() < 1e-12);
}

#[test]
fn antipodal_pair_is_aligned_not_cancelled() {
    // σ and −σ are the same transform: blending them half and half must give σ, not the
    // zero dual quaternion a sign-blind blend would produce.
    let s = DualQuat::from_rotation_translation(
        Quat::from_unit_axis_angle(Vec3::unit_z(), FRAC_PI_2),
        v3(1.0, 2.0, 3.0),
    );
    let inf = Influences::new([0, 1, 0, 0], [0.5, 0.5, 0.0, 0.0]);
    let [dp, dn] = dqs1(&[s, -s], v3(1.0, 0.0, 0.0), v3(1.0, 0.0, 0.0), inf);
    assert_close3(dp, v3(1.0, 3.0, 3.0), 1e-12);
    assert_close3(dn, v3(0.0, 1.0, 0.0), 1e-12);
}

#[test]
fn signs_align_to_the_strongest_influence() {
    // Slots 1 and 2 (weights 0.45 each) are rotations by ±170° about z, only 20° apart
    // through 180°, yet their quaternions (both with w > 0) have a negative dot product.
    // Slot 0 (weight 0.1) is the identity. Aligned to the strongest slot (slot 1, the first
    // of the tie), slot 2 is flipped and the blend is close to a half turn; aligned to slot 0
    // nothing would be flipped and the two would cancel to nearly the identity.
    let a = 170f64.to_radians();
    let q0 = DualQuat::identity();
    let q1 = DualQuat::from_rotation(Quat::from_unit_axis_angle(Vec3::unit_z(), a));
    let q2 = DualQuat::from_rotation(Quat::from_unit_axis_angle(Vec3::unit_z(), -a));
    assert!(q1.dot_real(q2) < 0.0 && q1.dot_real(q0) > 0.0 && q2.dot_real(q0) > 0.0);
    let inf = Influences::new([0, 1, 2, 0], [0.1, 0.45, 0.45, 0.0]);
    let [dp, _] = dqs1(&[q0, q1, q2], Vec3::unit_x(), Vec3::unit_z(), inf);
    // b = 0.1·1 + 0.45·q1 − 0.45·q2 = 0.1 + 0.9 sin 85° k: angle 2·atan2(0.9 sin 85°, 0.1).
    let angle = 2.0 * (0.9 * (a / 2.0).sin()).atan2(0.1);
    assert_close3(dp, v3(angle.cos(), angle.sin(), 0.0), 1e-12);
    assert!(dp.x < -0.9);
}

#[test]
fn dual_quat_from_rigid_concrete() {
    // T(1,2,3)·Rz(90°): (1,0,0) -> (0,1,0) -> (1,3,3).
    let m = translation3d(1.0, 2.0, 3.0) * homogeneous3d(rotation_z(FRAC_PI_2));
    let d = dual_quat_from_rigid(&m);
    assert_close3(d.transform_point(v3(1.0, 0.0, 0.0)), v3(1.0, 3.0, 3.0), 1e-12);
    assert_close3(d.translation(), v3(1.0, 2.0, 3.0), 1e-12);
    let mut out = [DualQuat::identity(); 2];
    let err = dual_quat_palette(&[m], &mut out).unwrap_err();
    assert_eq!(err, Error::LengthMismatch { what: "out", expected: 1, found: 2 });
    assert_eq!(out, [DualQuat::identity(); 2]);
}

// ---------------------------------------------------------------- errors and bad input

#[test]
fn joint_index_out_of_range_names_vertex_and_slot() {
    let pal = [Mat4::<f64>::identity(); 3];
    let dq = [DualQuat::<f64>::identity(); 3];
    let ok = Influences::new([0, 1, 2, 0], [0.25; 4]);
    // Vertex 2, slot 3 names joint 3; its weight is 0, which does not excuse it.
    let bad = Influences::new([0, 1, 2, 3], [0.5, 0.5, 0.0, 0.0]);
    let pos = [v3(1.0, 2.0, 3.0); 4];
    let nor = [Vec3::unit_z(); 4];
    let infl = [ok, ok, bad, Influences::new([9, 9, 9, 9], [0.25; 4])];
    let sentinel = v3(7.0, 7.0, 7.0);
    let expected = Error::JointIndexOutOfRange { vertex: 2, influence: 3, joint: 3 };
    let (mut op, mut on) = ([sentinel; 4], [sentinel; 4]);
    assert_eq!(skin_lbs(&pal, &pos, &nor, &infl, &mut op, &mut on), Err(expected));
    assert_eq!((op, on), ([sentinel; 4], [sentinel; 4]), "nothing written");
    assert_eq!(skin_dqs(&dq, &pos, &nor, &infl, &mut op, &mut on), Err(expected));
    assert_eq!((op, on), ([sentinel; 4], [sentinel; 4]), "nothing written");
    let msg = expected.to_string();
    assert!(msg.contains("vertex 2") && msg.contains("influence 3"), "{msg}");
    // An empty palette rejects every vertex.
    let err = skin_lbs(&[], &pos[..1], &nor[..1], &infl[..1], &mut op[..1], &mut on[..1]);
    assert_eq!(err, Err(Error::JointIndexOutOfRange { vertex: 0, influence: 0, joint: 0 }));
}

#[test]
fn length_mismatches_are_reported_per_argument() {
    let pal = [Mat4::<f64>::identity(); 2];
    let dq = [DualQuat::<f64>::identity(); 2];
    let inf = [Influences::single(1); 3];
    let pos = [v3(1.0, 2.0, 3.0); 3];
    let nor = [Vec3::unit_z(); 3];
    let sentinel = v3(7.0, 7.0, 7.0);
    let mm = |what, found| Err(Error::LengthMismatch { what, expected: 3, found });
    let (mut op, mut on) = ([sentinel; 3], [sentinel; 3]);
    let (mut op2, mut on2) = ([sentinel; 2], [sentinel; 2]);
    assert_eq!(skin_lbs(&pal, &pos, &nor[..2], &inf, &mut op, &mut on), mm("normals", 2));
    assert_eq!(skin_lbs(&pal, &pos, &nor, &inf[..1], &mut op, &mut on), mm("influences", 1));
    assert_eq!(skin_lbs(&pal, &pos, &nor, &inf, &mut op2, &mut on), mm("out_positions", 2));
    assert_eq!(skin_lbs(&pal, &pos, &nor, &inf, &mut op, &mut on2), mm("out_normals", 2));
    assert_eq!(skin_dqs(&dq, &pos, &nor[..2], &inf, &mut op, &mut on), mm("normals", 2));
    assert_eq!(skin_dqs(&dq, &pos, &nor, &inf[..1], &mut op, &mut on), mm("influences", 1));
    assert_eq!(skin_dqs(&dq, &pos, &nor, &inf, &mut op2, &mut on), mm("out_positions", 2));
    assert_eq!(skin_dqs(&dq, &pos, &nor, &inf, &mut op, &mut on2), mm("out_normals", 2));
    assert_eq!((op, on, op2, on2), ([sentinel; 3], [sentinel; 3], [sentinel; 2], [sentinel; 2]));
    // Lengths are checked before joint indices.
    let bad = [Influences::single(5); 3];
    assert_eq!(skin_lbs(&pal, &pos, &nor[..1], &bad, &mut op, &mut on), mm("normals", 1));
    // Empty input is fine.
    skin_lbs(&pal, &[], &[], &[], &mut [], &mut []).unwrap();
    skin_dqs(&dq, &[], &[], &[], &mut [], &mut []).unwrap();
}

#[test]
fn nan_weights_give_nan_without_panicking() {
    let pal = [translation3d(1.0, 0.0, 0.0), homogeneous3d(rotation_z(1.0))];
    let dq = dq_palette(&pal);
    let inf = Influences::new([0, 1, 0, 0], [f64::NAN, 0.5, 0.0, 0.0]);
    let all_nan = |v: Vec3<f64>| v.x.is_nan() && v.y.is_nan() && v.z.is_nan();
    let [lp, ln] = lbs1(&pal, v3(1.0, 2.0, 3.0), Vec3::unit_z(), inf);
    assert!(all_nan(lp) && all_nan(ln), "{lp:?} {ln:?}");
    let [dp, dn] = dqs1(&dq, v3(1.0, 2.0, 3.0), Vec3::unit_z(), inf);
    assert!(all_nan(dp) && all_nan(dn), "{dp:?} {dn:?}");
    // Every weight NaN (the pivot falls back to slot 0).
    let inf = Influences::new([1, 1, 0, 1], [f64::NAN; 4]);
    let [dp, dn] = dqs1(&dq, v3(1.0, 2.0, 3.0), Vec3::unit_z(), inf);
    assert!(all_nan(dp) && all_nan(dn));
    // All weights zero: DQS has nothing to normalise and gives NaN; LBS gives zero.
    let inf = Influences::new([0, 1, 0, 0], [0.0; 4]);
    let [dp, _] = dqs1(&dq, v3(1.0, 2.0, 3.0), Vec3::unit_z(), inf);
    assert!(all_nan(dp));
    let [lp, _] = lbs1(&pal, v3(1.0, 2.0, 3.0), Vec3::unit_z(), inf);
    assert_eq!(lp, Vec3::zero());
}

#[test]
fn f32_instance() {
    let pal = [translation3d(2.0f32, 0.0, 0.0), translation3d(0.0, 4.0, 0.0)];
    let mut dq = [DualQuat::<f32>::identity(); 2];
    dual_quat_palette(&pal, &mut dq).unwrap();
    let inf = [Influences::new([0, 1, 0, 0], [0.5f32, 0.5, 0.0, 0.0])];
    let p = [Vec3::new(1.0f32, 1.0, 1.0)];
    let n = [Vec3::new(0.0f32, 0.0, 1.0)];
    let (mut op, mut on) = ([Vec3::zero()], [Vec3::zero()]);
    skin_lbs(&pal, &p, &n, &inf, &mut op, &mut on).unwrap();
    assert!(op[0].max_abs_diff(Vec3::new(2.0, 3.0, 1.0)) < 1e-6);
    skin_dqs(&dq, &p, &n, &inf, &mut op, &mut on).unwrap();
    assert!(op[0].max_abs_diff(Vec3::new(2.0, 3.0, 1.0)) < 1e-6);
}
