//! Joint hierarchies of the reference path: validation, local to model, skinning palette.

use crate::common;

use common::{unit_quat, vec3};
use core::f64::consts::FRAC_PI_2;
use proptest::prelude::*;
use quatlanes::Error;
use quatlanes::reference::*;

const EPS: f64 = 1e-12;

fn v3(x: f64, y: f64, z: f64) -> Vec3<f64> {
    Vec3::new(x, y, z)
}
fn assert_close3(a: Vec3<f64>, b: Vec3<f64>) {
    assert!(a.max_abs_diff(b) <= EPS, "{a:?} != {b:?}");
}
fn origin(m: &Mat4<f64>) -> Vec3<f64> {
    transform_point3(m, Vec3::zero())
}
/// Rotate by 90° about z, then translate by (1, 0, 0).
fn step() -> Mat4<f64> {
    translation3d(1.0, 0.0, 0.0) * homogeneous3d(rotation_z(FRAC_PI_2))
}

// ---------------------------------------------------------------- hand-checked poses

#[test]
fn chain_of_three_by_hand() {
    // Each joint sits at (1,0,0) in its parent and is turned 90° about z. Walking the chain:
    // joint 0 at (1,0,0) facing +y; joint 1 at (1,0,0) + (0,1,0) = (1,1,0) facing −x;
    // joint 2 at (1,1,0) + (−1,0,0) = (0,1,0) facing −y. One more step closes the square at
    // the origin.
    let parents = [NO_PARENT, 0, 1];
    let h = Hierarchy::new(&parents, Roots::One).unwrap();
    let locals = [step(); 3];
    let mut models = [Mat4::identity(); 3];
    local_to_model(&h, &locals, &mut models).unwrap();
    assert_close3(origin(&models[0]), v3(1.0, 0.0, 0.0));
    assert_close3(origin(&models[1]), v3(1.0, 1.0, 0.0));
    assert_close3(origin(&models[2]), v3(0.0, 1.0, 0.0));
    // Each joint's x axis in model space.
    let x = Vec3::unit_x();
    assert_close3(transform_direction3(&models[0], x), v3(0.0, 1.0, 0.0));
    assert_close3(transform_direction3(&models[1], x), v3(-1.0, 0.0, 0.0));
    assert_close3(transform_direction3(&models[2], x), v3(0.0, -1.0, 0.0));
    // (1,0,0) in joint 2's space is the model origin.
    assert_close3(transform_point3(&models[2], x), Vec3::zero());
    // The root's model is its local.
    assert_eq!(models[0], locals[0]);
}

#[test]
fn branch_by_hand() {
    // Root at (0,1,0); child A one unit along the root's x; child B at (0,0,2), turned 90°
    // about x; C is A's child, one unit along A's x.
    let parents = [NO_PARENT, 0, 0, 1];
    let h = Hierarchy::new(&parents, Roots::One).unwrap();
    let locals = [
        translation3d(0.0, 1.0, 0.0),
        translation3d(1.0, 0.0, 0.0),
        translation3d(0.0, 0.0, 2.0) * homogeneous3d(rotation_x(FRAC_PI_2)),
        translation3d(1.0, 0.0, 0.0),
    ];
    let mut models = [Mat4::identity(); 4];
    local_to_model(&h, &locals, &mut models).unwrap();
    assert_close3(origin(&models[0]), v3(0.0, 1.0, 0.0));
    assert_close3(origin(&models[1]), v3(1.0, 1.0, 0.0));
    assert_close3(origin(&models[2]), v3(0.0, 1.0, 2.0));
    assert_close3(origin(&models[3]), v3(2.0, 1.0, 0.0));
    // B's y axis points along model +z: (0,1,0) in B is (0,1,3).
    assert_close3(transform_point3(&models[2], Vec3::unit_y()), v3(0.0, 1.0, 3.0));
}

#[test]
fn order_is_parent_times_local() {
    // With a rotated parent, parent·local and local·parent differ; the child at (1,0,0) in
    // a parent turned 90° about z sits at (0,1,0).
    let parents = [NO_PARENT, 0];
    let h = Hierarchy::new(&parents, Roots::One).unwrap();
    let locals = [homogeneous3d(rotation_z(FRAC_PI_2)), translation3d(1.0, 0.0, 0.0)];
    let mut models = [Mat4::identity(); 2];
    local_to_model(&h, &locals, &mut models).unwrap();
    assert_close3(origin(&models[1]), v3(0.0, 1.0, 0.0));
}

#[test]
fn accessors() {
    let parents = [NO_PARENT, 0, 0, 1, NO_PARENT];
    let h = Hierarchy::new(&parents, Roots::Many).unwrap();
    assert_eq!(h.len(), 5);
    assert!(!h.is_empty());
    assert_eq!(h.parents(), &parents);
    assert_eq!(h.parent(0), None);
    assert_eq!(h.parent(1), Some(0));
    assert_eq!(h.parent(3), Some(1));
    assert_eq!(h.parent(4), None);
    assert_eq!(h.parent(5), None);
    assert_eq!(NO_PARENT, u16::MAX);
    let empty = Hierarchy::new(&[], Roots::One).unwrap();
    assert!(empty.is_empty());
    let mut none: [Mat4<f64>; 0] = [];
    local_to_model(&empty, &[], &mut none).unwrap();
}

// ---------------------------------------------------------------- validation errors

#[test]
fn self_parent_is_rejected() {
    let err = Hierarchy::new(&[NO_PARENT, 1], Roots::One).unwrap_err();
    assert_eq!(err, Error::ParentNotBeforeChild { joint: 1, parent: 1 });
    assert!(err.to_string().contains("joint 1"));
    // A first joint that is its own parent.
    let err = Hierarchy::new(&[0], Roots::Many).unwrap_err();
    assert_eq!(err, Error::ParentNotBeforeChild { joint: 0, parent: 0 });
}

#[test]
fn cycle_is_rejected() {
    // 1 -> 2 -> 1: the first joint of the cycle names a later parent.
    let err = Hierarchy::new(&[NO_PARENT, 2, 1], Roots::One).unwrap_err();
    assert_eq!(err, Error::ParentNotBeforeChild { joint: 1, parent: 2 });
    // A cycle with no root at all.
    let err = Hierarchy::new(&[1, 0], Roots::Many).unwrap_err();
    assert_eq!(err, Error::ParentNotBeforeChild { joint: 0, parent: 1 });
}

#[test]
fn parent_not_before_child_is_rejected() {
    // A valid tree, stored child first: 0 <- 2 <- 1.
    let err = Hierarchy::new(&[NO_PARENT, 2, 0], Roots::One).unwrap_err();
    assert_eq!(err, Error::ParentNotBeforeChild { joint: 1, parent: 2 });
    assert!(err.to_string().contains("joint 1 has parent 2"));
}

#[test]
fn parent_out_of_range_is_rejected() {
    let err = Hierarchy::new(&[NO_PARENT, 0, 5], Roots::One).unwrap_err();
    assert_eq!(err, Error::ParentOutOfRange { joint: 2, parent: 5 });
    assert!(err.to_string().contains("joint 2"));
    // Just past the end, and NO_PARENT − 1.
    let err = Hierarchy::new(&[NO_PARENT, 2], Roots::One).unwrap_err();
    assert_eq!(err, Error::ParentOutOfRange { joint: 1, parent: 2 });
    let err = Hierarchy::new(&[NO_PARENT, u16::MAX - 1], Roots::One).unwrap_err();
    assert_eq!(err, Error::ParentOutOfRange { joint: 1, parent: 65534 });
}

#[test]
fn second_root_rejected_with_one_accepted_with_many() {
    let parents = [NO_PARENT, 0, NO_PARENT, 2];
    let err = Hierarchy::new(&parents, Roots::One).unwrap_err();
    assert_eq!(err, Error::SecondRoot { joint: 2 });
    assert!(err.to_string().contains("joint 2"));
    let h = Hierarchy::new(&parents, Roots::Many).unwrap();
    // Two independent chains, each root's model = its local.
    let locals = [step(); 4];
    let mut models = [Mat4::identity(); 4];
    local_to_model(&h, &locals, &mut models).unwrap();
    assert_eq!(models[0], models[2]);
    assert_eq!(models[1], models[3]);
    assert_close3(origin(&models[3]), v3(1.0, 1.0, 0.0));
}

#[test]
fn too_many_joints_is_rejected() {
    // The largest hierarchy: 65 535 joints (indices 0..=65 534), one chain.
    let mut parents: Vec<u16> = (0..=u16::MAX).map(|i| i.wrapping_sub(1)).collect();
    assert_eq!(parents[0], NO_PARENT);
    assert_eq!(parents.len(), 65_536);
    let err = Hierarchy::new(&parents, Roots::One).unwrap_err();
    assert_eq!(err, Error::TooManyJoints { count: 65_536 });
    parents.pop();
    assert_eq!(Hierarchy::new(&parents, Roots::One).unwrap().len(), MAX_JOINTS);
}

#[test]
fn local_to_model_length_mismatch() {
    let parents = [NO_PARENT, 0, 1];
    let h = Hierarchy::new(&parents, Roots::One).unwrap();
    let sentinel = translation3d(7.0, 7.0, 7.0);
    let mut models = [sentinel; 3];
    let err = local_to_model(&h, &[step(); 2], &mut models).unwrap_err();
    assert_eq!(err, Error::LengthMismatch { what: "locals", expected: 3, found: 2 });
    assert_eq!(models, [sentinel; 3], "nothing written");
    let mut short = [sentinel; 2];
    let err = local_to_model(&h, &[step(); 3], &mut short).unwrap_err();
    assert_eq!(err, Error::LengthMismatch { what: "models", expected: 3, found: 2 });
    assert_eq!(short, [sentinel; 2]);
    // Bad ranges.
    let err = local_to_model_range(&h, &[step(); 3], &mut models, 0, 4).unwrap_err();
    assert!(matches!(err, Error::InvalidArgument { .. }));
    let err = local_to_model_range(&h, &[step(); 3], &mut models, 2, 1).unwrap_err();
    assert!(matches!(err, Error::InvalidArgument { .. }));
    assert_eq!(models, [sentinel; 3]);
    // An empty range is fine and writes nothing.
    local_to_model_range(&h, &[step(); 3], &mut models, 2, 2).unwrap();
    assert_eq!(models, [sentinel; 3]);
}

#[test]
fn palette_length_mismatch() {
    let sentinel = translation3d(7.0, 7.0, 7.0);
    let models = [step(); 3];
    let mut palette = [sentinel; 3];
    let err = skinning_palette(&models, &[Mat4::identity(); 2], &mut palette).unwrap_err();
    assert_eq!(err, Error::LengthMismatch { what: "inverse_binds", expected: 3, found: 2 });
    assert_eq!(palette, [sentinel; 3]);
    let mut long = [sentinel; 4];
    let err = skinning_palette(&models, &[Mat4::identity(); 3], &mut long).unwrap_err();
    assert_eq!(err, Error::LengthMismatch { what: "palette", expected: 3, found: 4 });
    assert_eq!(long, [sentinel; 4]);
}

#[test]
fn nan_local_propagates_to_descendants_only() {
    let parents = [NO_PARENT, 0, 1, 0];
    let h = Hierarchy::new(&parents, Roots::One).unwrap();
    let mut locals = [step(); 4];
    locals[1].m[0][3] = f64::NAN;
    let mut models = [Mat4::identity(); 4];
    local_to_model(&h, &locals, &mut models).unwrap();
    let has_nan = |m: &Mat4<f64>| m.m.iter().flatten().any(|v| v.is_nan());
    assert!(!has_nan(&models[0]));
    assert!(has_nan(&models[1]));
    assert!(has_nan(&models[2]));
    assert!(!has_nan(&models[3]));
}

// ---------------------------------------------------------------- properties

/// Parent arrays of 1..40 joints: each joint's parent is a random earlier joint or a root.
fn parents() -> impl Strategy<Value = Vec<u16>> {
    proptest::collection::vec((any::<u16>(), 0u8..8), 1..40).prop_map(|v| {
        v.iter()
            .enumerate()
            .map(|(i, &(r, root))| if i == 0 || root == 0 { NO_PARENT } else { r % i as u16 })
            .collect()
    })
}

fn local() -> impl Strategy<Value = Mat4<f64>> {
    (vec3(), unit_quat(), (0.5f64..2.0, 0.5f64..2.0, 0.5f64..2.0))
        .prop_map(|(t, q, (a, b, c))| trs_to_affine(t * 0.2, q, v3(a, b, c)))
}

/// A hierarchy, two poses for it (`a` and `b`) and a joint range `from..to`.
type Case = (Vec<u16>, Vec<Mat4<f64>>, Vec<Mat4<f64>>, usize, usize);

fn case() -> impl Strategy<Value = Case> {
    parents().prop_flat_map(|p| {
        let n = p.len();
        (
            Just(p),
            proptest::collection::vec(local(), n),
            proptest::collection::vec(local(), n),
            0..=n,
            0..=n,
        )
            .prop_map(|(p, a, b, x, y)| (p, a, b, x.min(y), x.max(y)))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn sub_range_update_equals_full_update((parents, a, b, from, to) in case()) {
        let n = parents.len();
        let h = Hierarchy::new(&parents, Roots::Many).unwrap();
        // Pose `a` everywhere; then pose `new` differs from `a` only at joints from..to.
        let mut models_a = vec![Mat4::identity(); n];
        local_to_model(&h, &a, &mut models_a).unwrap();
        let mut new = a.clone();
        new[from..to].copy_from_slice(&b[from..to]);
        let mut full = vec![Mat4::identity(); n];
        local_to_model(&h, &new, &mut full).unwrap();

        let mut partial = models_a.clone();
        local_to_model_range(&h, &new, &mut partial, from, to).unwrap();
        for i in 0..n {
            if i < from || i >= to {
                // Not written.
                prop_assert_eq!(partial[i], models_a[i]);
            } else {
                prop_assert!(partial[i].max_abs_diff(&full[i]) < 1e-9, "joint {}", i);
            }
        }
        // Updating the tail from `from` to the end gives the full update everywhere.
        let mut tail = models_a.clone();
        local_to_model_range(&h, &new, &mut tail, from, n).unwrap();
        for i in 0..n {
            prop_assert!(tail[i].max_abs_diff(&full[i]) < 1e-9, "joint {}", i);
        }
    }

    #[test]
    fn model_is_product_along_the_path_to_the_root((parents, a, _b, _f, _t) in case()) {
        let n = parents.len();
        let h = Hierarchy::new(&parents, Roots::Many).unwrap();
        let mut models = vec![Mat4::identity(); n];
        local_to_model(&h, &a, &mut models).unwrap();
        for i in 0..n {
            // Walk up: local[root] · … · local[parent] · local[i].
            let mut m = a[i];
            let mut j = i;
            while let Some(p) = h.parent(j) {
                m = a[p] * m;
                j = p;
            }
            prop_assert!(m.max_abs_diff(&models[i]) < 1e-9);
        }
    }

    #[test]
    fn palette_is_identity_at_bind_pose((parents, a, b, _f, _t) in case()) {
        let n = parents.len();
        let h = Hierarchy::new(&parents, Roots::Many).unwrap();
        let mut bind = vec![Mat4::identity(); n];
        local_to_model(&h, &a, &mut bind).unwrap();
        let inverse_binds: Vec<_> = bind.iter().map(affine_inverse).collect();
        let mut palette = vec![translation3d(9.0, 9.0, 9.0); n];
        skinning_palette(&bind, &inverse_binds, &mut palette).unwrap();
        for m in &palette {
            prop_assert!(m.max_abs_diff(&Mat4::identity()) < 1e-9);
        }
        // Away from the bind pose, palette = model · inverse bind: it takes a bind-pose point
        // of joint i to where the joint carries it now.
        let mut posed = vec![Mat4::identity(); n];
        local_to_model(&h, &b, &mut posed).unwrap();
        skinning_palette(&posed, &inverse_binds, &mut palette).unwrap();
        let p_joint = v3(0.3, -0.2, 0.5);
        for i in 0..n {
            let p_bind = transform_point3(&bind[i], p_joint);
            let expected = transform_point3(&posed[i], p_joint);
            prop_assert!(transform_point3(&palette[i], p_bind).max_abs_diff(expected) < 1e-9);
        }
    }
}

#[test]
fn palette_concrete() {
    // Bind: joint at (1,0,0). Pose: joint at (0,2,0) turned 90° about z. A vertex bound at
    // (2,0,0) (one unit along the joint's x) ends at (0,2,0) + (0,1,0) = (0,3,0).
    let bind = translation3d(1.0, 0.0, 0.0);
    let pose = translation3d(0.0, 2.0, 0.0) * homogeneous3d(rotation_z(FRAC_PI_2));
    let mut palette = [Mat4::identity()];
    skinning_palette(&[pose], &[affine_inverse(&bind)], &mut palette).unwrap();
    assert_close3(transform_point3(&palette[0], v3(2.0, 0.0, 0.0)), v3(0.0, 3.0, 0.0));
}

#[test]
fn f32_instance() {
    let parents = [NO_PARENT, 0];
    let h = Hierarchy::new(&parents, Roots::One).unwrap();
    let l =
        translation3d(1.0f32, 0.0, 0.0) * homogeneous3d(rotation_z(core::f32::consts::FRAC_PI_2));
    let mut models = [Mat4::<f32>::identity(); 2];
    local_to_model(&h, &[l, l], &mut models).unwrap();
    let o = transform_point3(&models[1], Vec3::zero());
    assert!(o.max_abs_diff(Vec3::new(1.0, 1.0, 0.0)) < 1e-6);
}
