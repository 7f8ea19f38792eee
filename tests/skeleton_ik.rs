//! Two-bone and aim IK: concrete values that catch wrong signs, the geometry after applying
//! the corrections (effector on the target, mid joint in the pole's plane, forward ray
//! through the target, up in the pole's plane), every degenerate case, every validation
//! error, the f64 reference (proptest over random chains), and the crowd jobs on every
//! backend and mode (the same bits as the one-chain jobs).

use crate::common;

use common::quat_distance;
use common::soa::{Rng, Soa, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::{self, AimIk, Mat4, Quat, TwoBoneIk, Vec3};
use quatlanes::skeleton::{
    AimIkJob, AimIkOutput, CrowdAimIkJob, CrowdLocalToModelJob, CrowdTwoBoneIkJob, LocalToModelJob,
    Skeleton, TwoBoneIkJob, TwoBoneIkOutput,
};
use quatlanes::{AffineBuf, Affines, Backend, Error, Kernels, TrsBuf};
use quatlanes_assets::gltf_skin;

type V = Vec3<f64>;
type Q = Quat<f64>;

const H: f32 = core::f32::consts::FRAC_1_SQRT_2;

// ---------------------------------------------------------------------------------------
// Conversions and a small forward-kinematics model of the chain, in f64.

fn to_affine(m: &Mat4<f64>) -> [f32; 12] {
    let c = m.to_cols();
    [
        c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0], c[2][1], c[2][2], c[3][0],
        c[3][1], c[3][2],
    ]
    .map(|x| x as f32)
}

fn from_affine(a: &[f32; 12]) -> Mat4<f64> {
    let a = a.map(f64::from);
    Mat4::from_rows([
        [a[0], a[3], a[6], a[9]],
        [a[1], a[4], a[7], a[10]],
        [a[2], a[5], a[8], a[11]],
        [0.0, 0.0, 0.0, 1.0],
    ])
}

fn v32(v: V) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn v64(a: [f32; 3]) -> V {
    V::new(a[0].into(), a[1].into(), a[2].into())
}

fn q64(a: [f32; 4]) -> Q {
    Q::from_xyzw(a.map(f64::from))
}

fn pos(m: &Mat4<f64>) -> V {
    reference::affine_translation(m)
}

fn dir(m: &Mat4<f64>, v: V) -> V {
    reference::transform_direction3(m, v)
}

/// A three-joint chain: local translation, rotation and uniform scale per joint; joint 0
/// is the root (its local is its model).
#[derive(Clone, Copy, Debug)]
struct Chain {
    t: [V; 3],
    r: [Q; 3],
    s: [f64; 3],
}

impl Chain {
    /// Along `+x` from the origin, bones of length 1, no rotations.
    fn straight_x() -> Chain {
        Chain { t: [V::zero(), V::unit_x(), V::unit_x()], r: [Q::identity(); 3], s: [1.0; 3] }
    }

    /// The model matrices with the local rotations of the start and mid joints corrected
    /// (`r' = r · c`).
    fn models(&self, c: [Q; 2]) -> [Mat4<f64>; 3] {
        let local = |i: usize, c: Q| {
            let s = self.s[i];
            reference::trs_to_affine(self.t[i], self.r[i] * c, V::new(s, s, s))
        };
        let m0 = local(0, c[0]);
        let m1 = m0 * local(1, c[1]);
        let m2 = m1 * local(2, Q::identity());
        [m0, m1, m2]
    }

    fn rest(&self) -> [Mat4<f64>; 3] {
        self.models([Q::identity(); 2])
    }

    /// Model-space bone lengths.
    fn lengths(&self) -> (f64, f64) {
        let m = self.rest();
        ((pos(&m[1]) - pos(&m[0])).length(), (pos(&m[2]) - pos(&m[1])).length())
    }
}

/// A two-bone problem, its inputs kept in f64 and rounded to f32 for the job.
#[derive(Clone, Copy, Debug)]
struct Problem {
    chain: Chain,
    mid_axis: V,
    target: V,
    pole: V,
    twist: f64,
    soften: f64,
    weight: f64,
}

impl Problem {
    fn new(chain: Chain, mid_axis: V, target: V, pole: V) -> Problem {
        Problem { chain, mid_axis, target, pole, twist: 0.0, soften: 1.0, weight: 1.0 }
    }

    fn job(&self) -> TwoBoneIkJob {
        let m = self.chain.rest();
        TwoBoneIkJob {
            pole_vector: v32(self.pole),
            mid_axis: v32(self.mid_axis),
            twist_angle: self.twist as f32,
            soften: self.soften as f32,
            weight: self.weight as f32,
            ..TwoBoneIkJob::new(
                to_affine(&m[0]),
                to_affine(&m[1]),
                to_affine(&m[2]),
                v32(self.target),
            )
        }
    }

    fn run(&self) -> TwoBoneIkOutput {
        self.job().run().unwrap()
    }

    /// The f64 reference on exactly the job's (f32) inputs; the mid axis normalised as the
    /// job normalises it.
    fn reference(&self) -> reference::TwoBoneIkSolution<f64> {
        let j = self.job();
        reference::two_bone_ik(&TwoBoneIk {
            target: v64(j.target),
            pole_vector: v64(j.pole_vector),
            mid_axis: v64(j.mid_axis).normalize(),
            twist_angle: j.twist_angle.into(),
            soften: j.soften.into(),
            weight: j.weight.into(),
            start_joint: from_affine(&j.start_joint),
            mid_joint: from_affine(&j.mid_joint),
            end_joint: from_affine(&j.end_joint),
        })
    }

    fn solved(&self, out: &TwoBoneIkOutput) -> [Mat4<f64>; 3] {
        self.chain.models([q64(out.start_joint_correction), q64(out.mid_joint_correction)])
    }
}

fn random_unit(rng: &mut Rng) -> V {
    loop {
        let v = V::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let l = v.length();
        if l > 0.1 && l <= 1.0 {
            return v * (1.0 / l);
        }
    }
}

fn random_quat(rng: &mut Rng) -> Q {
    Q::from_xyzw(rng.unit_quat())
}

fn sine(a: V, b: V) -> f64 {
    a.cross(b).length() / (a.length() * b.length())
}

/// A random chain whose bones are perpendicular to `axis` in mid-joint space and bend the
/// valid way about it (or, if `backwards`, the other way), with interior angle at least
/// 0.15 rad from straight and folded; random rotations, translations and uniform scales.
fn random_chain(rng: &mut Rng, axis: V, backwards: bool) -> Chain {
    let u = axis.cross(random_unit(rng)).normalize();
    let v = axis.cross(u);
    let alpha = rng.uniform(0.0, 2.0 * core::f64::consts::PI);
    let bend = rng.uniform(0.15, core::f64::consts::PI - 0.15);
    let beta = if backwards { alpha - bend } else { alpha + bend };
    let a = (u * alpha.cos() + v * alpha.sin()) * rng.uniform(0.3, 2.0);
    let b = (u * beta.cos() + v * beta.sin()) * rng.uniform(0.3, 2.0);
    let (r1, s1) = (random_quat(rng), rng.uniform(0.5, 2.0));
    // The start joint at `a` in mid space: 0 = t1 + s1·R1·a.
    let t1 = -(r1.rotate_vec3(a) * s1);
    let t0 = V::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
    Chain {
        t: [t0, t1, b],
        r: [random_quat(rng), r1, random_quat(rng)],
        s: [rng.uniform(0.5, 2.0), s1, 1.0],
    }
}

/// A random problem: target at a distance in `[lo, hi]` times the chain length, pole at
/// least 0.05 rad from the start-to-target direction.
fn random_problem(rng: &mut Rng, axis: V, lo: f64, hi: f64) -> Problem {
    let backwards = rng.next_u64().is_multiple_of(3);
    let chain = random_chain(rng, axis, backwards);
    let (l1, l2) = chain.lengths();
    let start = pos(&chain.rest()[0]);
    let to_target = random_unit(rng);
    let target = start + to_target * (rng.uniform(lo, hi) * (l1 + l2));
    let pole = loop {
        let p = random_unit(rng);
        if sine(p, to_target) > 0.05 {
            break p * rng.uniform(0.1, 3.0);
        }
    };
    Problem::new(chain, axis, target, pole)
}

/// The unit normal of the pole's plane, `(target − start) × pole`, normalised.
fn pole_plane_normal(p: &Problem) -> V {
    let start = pos(&p.chain.rest()[0]);
    (p.target - start).cross(p.pole).normalize()
}

fn assert_quat(got: [f32; 4], want: [f32; 4], tol: f32, what: &str) {
    let d = quat_distance(q64(got), q64(want));
    assert!(d <= f64::from(tol), "{what}: {got:?} vs {want:?} ({d:e})");
}

fn assert_identity(q: [f32; 4], what: &str) {
    assert_eq!(q.map(|c| if c == 0.0 { 0.0 } else { c }), [0.0, 0.0, 0.0, 1.0], "{what}");
}

fn is_unit(q: [f32; 4]) -> bool {
    let n: f32 = q.iter().map(|c| c * c).sum();
    q.iter().all(|c| c.is_finite()) && (n - 1.0).abs() < 1e-5
}

// ---------------------------------------------------------------------------------------
// Two-bone IK: concrete values.

#[test]
fn an_arm_along_x_bends_about_z_towards_the_pole() {
    // Bones (0,0,0)→(1,0,0)→(2,0,0), mid axis +z, target (1,1,0), pole +y: the elbow
    // goes to (0,1,0). The mid joint turns by −90° about z (the bones' angle closes from
    // 180° to 90°), the start joint by +90° about z.
    let p = Problem::new(Chain::straight_x(), V::unit_z(), V::new(1.0, 1.0, 0.0), V::unit_y());
    let out = p.run();
    assert_quat(out.start_joint_correction, [0.0, 0.0, H, H], 1e-6, "start");
    assert_quat(out.mid_joint_correction, [0.0, 0.0, -H, H], 1e-6, "mid");
    assert!(out.start_joint_correction[3] >= 0.0 && out.mid_joint_correction[3] >= 0.0);
    assert!(out.reached);
    let m = p.solved(&out);
    assert!(pos(&m[1]).max_abs_diff(V::new(0.0, 1.0, 0.0)) < 1e-6, "{:?}", pos(&m[1]));
    assert!(pos(&m[2]).max_abs_diff(V::new(1.0, 1.0, 0.0)) < 1e-6, "{:?}", pos(&m[2]));

    // Pole −y: the elbow stays at (1,0,0), the wrist goes up: the start joint turns by π
    // about x (so the mid axis points along −z = target × pole).
    let p = Problem { pole: -V::unit_y(), ..p };
    let out = p.run();
    assert_quat(out.start_joint_correction, [1.0, 0.0, 0.0, 0.0], 1e-6, "start, pole −y");
    assert_quat(out.mid_joint_correction, [0.0, 0.0, -H, H], 1e-6, "mid, pole −y");
    let m = p.solved(&out);
    assert!(pos(&m[1]).max_abs_diff(V::new(1.0, 0.0, 0.0)) < 1e-6, "{:?}", pos(&m[1]));
    assert!(pos(&m[2]).max_abs_diff(V::new(1.0, 1.0, 0.0)) < 1e-6, "{:?}", pos(&m[2]));
}

#[test]
fn a_chain_bent_against_its_mid_axis_is_unbent_through_straight() {
    // Elbow bent backwards: (0,0,0)→(1,0,0)→(1,1,0) with mid axis +z, whose valid bend is
    // towards −y. Target (1,−1,0), pole +y (the elbow stays at (1,0,0)): the bones' signed
    // angle goes from −90° through 180° to +90°, a mid correction of π about z.
    let mut chain = Chain::straight_x();
    chain.t[2] = V::unit_y();
    let p = Problem::new(chain, V::unit_z(), V::new(1.0, -1.0, 0.0), V::unit_y());
    let out = p.run();
    let m = p.solved(&out);
    assert!(pos(&m[2]).max_abs_diff(p.target) < 1e-6, "{:?}", pos(&m[2]));
    assert!(pos(&m[1]).max_abs_diff(V::new(1.0, 0.0, 0.0)) < 1e-6, "{:?}", pos(&m[1]));
    // The mid correction takes the wrist from +y to −y about z: a rotation by π.
    assert_quat(out.mid_joint_correction, [0.0, 0.0, 1.0, 0.0], 1e-6, "mid");
    assert_quat(out.start_joint_correction, [0.0, 0.0, 0.0, 1.0], 1e-6, "start");
}

// ---------------------------------------------------------------------------------------
// Two-bone IK: geometry after applying the corrections.

#[test]
fn reachable_targets_are_reached_with_the_mid_joint_in_the_pole_plane() {
    let mut rng = Rng(11);
    let (mut worst_end, mut worst_plane) = (0.0f64, 0.0f64);
    for case in 0..2000 {
        let axis = random_unit(&mut rng);
        let p = random_problem(&mut rng, axis, 0.0, 1.0);
        let (l1, l2) = p.chain.lengths();
        let c = l1 + l2;
        let d = (p.target - pos(&p.chain.rest()[0])).length();
        // Strictly inside the reachable shell.
        if d < (l1 - l2).abs() + 0.02 * c || d > 0.98 * c {
            continue;
        }
        let out = p.run();
        assert!(out.reached, "case {case}: {p:?}");
        let m = p.solved(&out);
        let end_err = (pos(&m[2]) - p.target).length() / c;
        worst_end = worst_end.max(end_err);
        assert!(end_err < 1e-5, "case {case}: end misses by {end_err:e} of the chain: {p:?}");
        // The mid joint in the plane through the start spanned by target and pole, on the
        // pole's side.
        let start = pos(&m[0]);
        let to_mid = pos(&m[1]) - start;
        let plane_err = to_mid.dot(pole_plane_normal(&p)).abs() / c;
        worst_plane = worst_plane.max(plane_err);
        assert!(plane_err < 1e-5, "case {case}: mid off the pole plane by {plane_err:e}");
        let axis_t = (p.target - start).normalize();
        let pole_perp = p.pole - axis_t * axis_t.dot(p.pole);
        assert!(to_mid.dot(pole_perp) > 0.0, "case {case}: mid on the wrong side");
        // The bend stays on the valid side of the mid axis: (start − mid) × (end − mid)
        // along the corrected mid axis.
        let n = (start - pos(&m[1])).cross(pos(&m[2]) - pos(&m[1]));
        assert!(n.dot(dir(&m[1], p.mid_axis)) > 0.0, "case {case}: bent backwards");
    }
    println!(
        "two-bone: end error {worst_end:.2e}, plane error {worst_plane:.2e} (of chain length)"
    );
}

#[test]
fn unreachable_targets_give_a_fully_extended_or_folded_chain() {
    let mut rng = Rng(12);
    for case in 0..500 {
        let axis = random_unit(&mut rng);
        let p = random_problem(&mut rng, axis, 1.05, 3.0);
        let (l1, l2) = p.chain.lengths();
        let out = p.run();
        assert!(!out.reached, "case {case}");
        let m = p.solved(&out);
        let start = pos(&m[0]);
        let dir_t = (p.target - start).normalize();
        // Fully extended towards the target: both joints on the ray, at l₁ and l₁ + l₂.
        let err_mid = (pos(&m[1]) - (start + dir_t * l1)).length();
        let err_end = (pos(&m[2]) - (start + dir_t * (l1 + l2))).length();
        assert!(err_mid < 1e-5 * (l1 + l2), "case {case}: mid {err_mid:e}");
        assert!(err_end < 1e-5 * (l1 + l2), "case {case}: end {err_end:e}");
    }
    // Too close: folded, the end at |l₁ − l₂| from the start, towards the target.
    let mut chain = Chain::straight_x();
    chain.t[2] = V::new(0.0, -0.5, 0.0);
    let p = Problem::new(chain, V::unit_z(), V::new(0.2, 0.1, 0.0), V::unit_y());
    let out = p.run();
    assert!(!out.reached);
    let m = p.solved(&out);
    let to_end = pos(&m[2]) - pos(&m[0]);
    assert!((to_end.length() - 0.5).abs() < 1e-6, "{to_end:?}");
    assert!(sine(to_end, p.target) < 1e-6, "{to_end:?}");
}

#[test]
fn weight_zero_is_the_identity_and_half_is_half_the_angle() {
    let mut rng = Rng(13);
    for case in 0..300 {
        let axis = random_unit(&mut rng);
        let p = random_problem(&mut rng, axis, 0.2, 1.2);
        let full = p.run();
        let zero = Problem { weight: 0.0, ..p }.run();
        assert_identity(zero.start_joint_correction, "start at weight 0");
        assert_identity(zero.mid_joint_correction, "mid at weight 0");
        assert!(!zero.reached);
        let neg = Problem { weight: -3.0, ..p }.run();
        assert_eq!(neg, zero, "negative weights clamp to 0");
        let over = Problem { weight: 7.0, ..p }.run();
        assert_eq!(over, full, "weights above 1 clamp to 1");
        let half = Problem { weight: 0.5, ..p }.run();
        assert!(!half.reached, "a partial weight never reaches");
        for (h, f) in [
            (half.start_joint_correction, full.start_joint_correction),
            (half.mid_joint_correction, full.mid_joint_correction),
        ] {
            // slerp(1, f, ½) is the square root of f: h·h = f, same axis, half the angle.
            let (h, f) = (q64(h), q64(f));
            assert!(quat_distance(h * h, f) < 2e-6, "case {case}: {h:?}² vs {f:?}");
            assert!(h.w >= 0.0 && f.w >= 0.0);
        }
    }
}

#[test]
fn softening_pulls_the_target_in_smoothly() {
    // Straight bones of length 1 + 1; soften 0.5: beyond d = 1 the chain lags behind.
    let chain = Chain::straight_x();
    for d in [0.5f64, 0.9, 1.0, 1.2, 1.6, 1.99, 2.0, 2.5, 10.0] {
        let target = V::new(0.0, d, 0.0);
        let p = Problem { soften: 0.5, ..Problem::new(chain, V::unit_z(), target, V::unit_x()) };
        let out = p.run();
        let m = p.solved(&out);
        let reach = (pos(&m[2]) - pos(&m[0])).length();
        let (da, ds) = (1.0f64, 1.0f64);
        let want = if d > da {
            let alpha = (d - da) / ds;
            da + ds * (1.0 - (3.0 / (alpha + 3.0)).powi(4))
        } else {
            d
        };
        assert!((reach - want).abs() < 1e-5, "d={d}: reach {reach} want {want}");
        assert!(reach < 2.0, "softened chain never fully extends (d={d})");
        assert!(sine(pos(&m[2]) - pos(&m[0]), target) < 1e-5, "d={d}: towards the target");
        assert_eq!(out.reached, d <= 1.0, "d={d}");
    }
    // Soften values outside [0, 1] are clamped: 1.5 is 1, −1 is 0 (the target always
    // pulled in, never reached).
    let p = Problem::new(chain, V::unit_z(), V::new(1.0, 1.0, 0.0), V::unit_y());
    assert_eq!(Problem { soften: 1.5, ..p }.run(), p.run());
    let zero = Problem { soften: -1.0, ..p }.run();
    assert_eq!(zero, Problem { soften: 0.0, ..p }.run());
    assert!(!zero.reached);
}

#[test]
fn twist_turns_the_chain_about_the_start_to_target_axis() {
    let mut rng = Rng(14);
    for case in 0..200 {
        let axis = random_unit(&mut rng);
        let p = random_problem(&mut rng, axis, 0.3, 0.9);
        let twist = rng.uniform(-3.0, 3.0);
        if !p.run().reached {
            continue;
        }
        let m0 = p.solved(&p.run());
        let m1 = p.solved(&Problem { twist, ..p }.run());
        let start = pos(&m0[0]);
        let axis_t = p.target - start;
        let turned = Q::from_axis_angle(axis_t, twist).rotate_vec3(pos(&m0[1]) - start);
        let err = (pos(&m1[1]) - start - turned).length();
        assert!(err < 1e-5, "case {case}: {err:e}");
        assert!((pos(&m1[2]) - p.target).length() < 1e-5, "case {case}: end");
    }
}

// ---------------------------------------------------------------------------------------
// Two-bone IK: degenerate and invalid inputs.

#[test]
fn a_target_at_the_start_joint_folds_the_chain_without_turning_the_start() {
    let mut chain = Chain::straight_x();
    chain.t[2] = V::new(0.0, -0.5, 0.0);
    let p = Problem::new(chain, V::unit_z(), V::zero(), V::unit_y());
    let out = p.run();
    assert!(!out.reached);
    assert_identity(out.start_joint_correction, "start");
    let m = p.solved(&out);
    // Fully folded: the end at |l₁ − l₂| = 1 − 0.5 from the start.
    assert!(((pos(&m[2]) - pos(&m[0])).length() - 0.5).abs() < 1e-6);
}

#[test]
fn zero_length_bones_keep_the_mid_joint_and_aim_what_is_left() {
    // End joint at the mid joint: the start joint alone aims the (one-bone) chain.
    let mut chain = Chain::straight_x();
    chain.t[2] = V::zero();
    let p = Problem::new(chain, V::unit_z(), V::new(0.0, 3.0, 0.0), V::unit_x());
    let out = p.run();
    assert_identity(out.mid_joint_correction, "mid, l₂ = 0");
    assert!(!out.reached);
    let m = p.solved(&out);
    assert!(pos(&m[1]).max_abs_diff(V::unit_y()) < 1e-6, "{:?}", pos(&m[1]));
    // Mid joint at the start: the start joint aims the second bone.
    let mut chain = Chain::straight_x();
    chain.t[1] = V::zero();
    let p = Problem::new(chain, V::unit_z(), V::new(0.0, 0.0, 0.5), V::unit_x());
    let out = p.run();
    assert_identity(out.mid_joint_correction, "mid, l₁ = 0");
    let m = p.solved(&out);
    assert!(pos(&m[2]).max_abs_diff(V::unit_z()) < 1e-6, "{:?}", pos(&m[2]));
    // All three joints at one point: no mid correction; the start joint only turns about
    // the target axis (into the pole's plane), so the chain stays where it is.
    let mut chain = Chain::straight_x();
    chain.t = [V::new(1.0, 2.0, 3.0), V::zero(), V::zero()];
    let p = Problem::new(chain, V::unit_z(), V::zero(), V::unit_y());
    let out = p.run();
    assert_identity(out.mid_joint_correction, "mid, no bones");
    assert!(is_unit(out.start_joint_correction));
    assert!(quat_distance(q64(out.start_joint_correction), p.reference().start_correction) < 1e-6);
    let m = p.solved(&out);
    assert!(pos(&m[2]).max_abs_diff(V::new(1.0, 2.0, 3.0)) < 1e-6);
}

#[test]
fn a_pole_along_the_target_axis_skips_the_plane_rotation() {
    // Target along +y, pole along +y (and a zero pole): the plane is undefined; the chain
    // is swung by the shortest arc only, staying in its current plane (z = 0).
    for pole in [V::unit_y(), V::new(0.0, 1e-9, 0.0), V::zero(), V::new(0.0, -2.0, 0.0)] {
        let p = Problem::new(Chain::straight_x(), V::unit_z(), V::new(0.0, 1.5, 0.0), pole);
        let out = p.run();
        assert!(out.reached, "{pole:?}");
        let m = p.solved(&out);
        assert!((pos(&m[2]) - p.target).length() < 1e-6, "{pole:?}");
        assert!(pos(&m[1]).z.abs() < 1e-6, "{pole:?}: {:?}", pos(&m[1]));
        let q = q64(out.start_joint_correction);
        assert!(q.x.abs() < 1e-6 && q.y.abs() < 1e-6, "{pole:?}: about z only: {q:?}");
    }
}

#[test]
fn non_finite_or_singular_inputs_give_the_identity() {
    let good = Problem::new(Chain::straight_x(), V::unit_z(), V::new(1.0, 1.0, 0.0), V::unit_y());
    let mut jobs = Vec::new();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for k in 0..3 {
            let mut j = good.job();
            j.target[k] = bad;
            jobs.push(j);
            let mut j = good.job();
            j.pole_vector[k] = bad;
            jobs.push(j);
        }
        for k in 0..12 {
            for which in 0..3 {
                let mut j = good.job();
                [&mut j.start_joint, &mut j.mid_joint, &mut j.end_joint][which][k] = bad;
                // Only the end joint's translation is read.
                if which < 2 || k >= 9 {
                    jobs.push(j);
                }
            }
        }
    }
    // Singular start and mid matrices (zero linear part, a flattened axis).
    for which in 0..2 {
        for flat in [[0usize, 1, 2, 3, 4, 5, 6, 7, 8].as_slice(), &[2, 5, 8]] {
            let mut j = good.job();
            let m = if which == 0 { &mut j.start_joint } else { &mut j.mid_joint };
            for &k in flat {
                m[k] = 0.0;
            }
            jobs.push(j);
        }
    }
    for j in jobs {
        let out = j.run().unwrap();
        assert_identity(out.start_joint_correction, &format!("{j:?}"));
        assert_identity(out.mid_joint_correction, &format!("{j:?}"));
        assert!(!out.reached, "{j:?}");
    }
    // Huge but finite inputs never give NaN: a finite unit quaternion or the identity.
    for s in [1e18f32, 1e30, f32::MAX, 1e-30, 1e-40] {
        let mut j = good.job();
        j.target = j.target.map(|x| x * s);
        for m in [&mut j.start_joint, &mut j.mid_joint, &mut j.end_joint] {
            for x in m.iter_mut() {
                *x *= s;
            }
        }
        let out = j.run().unwrap();
        assert!(is_unit(out.start_joint_correction) && is_unit(out.mid_joint_correction), "{s}");
    }
}

#[test]
fn a_mid_axis_off_the_bones_normal_still_gives_unit_corrections() {
    let mut rng = Rng(15);
    for _ in 0..500 {
        let axis = random_unit(&mut rng);
        let p = random_problem(&mut rng, axis, 0.0, 1.5);
        let p = Problem { mid_axis: random_unit(&mut rng), ..p };
        let out = p.run();
        assert!(is_unit(out.start_joint_correction) && is_unit(out.mid_joint_correction));
        let r = p.reference();
        assert!(quat_distance(q64(out.mid_joint_correction), r.mid_correction) < 1e-3);
    }
}

#[test]
fn two_bone_validation_errors() {
    let good = Problem::new(Chain::straight_x(), V::unit_z(), V::new(1.0, 1.0, 0.0), V::unit_y());
    assert_eq!(good.job().validate(), Ok(()));
    // mid_axis need not be unit: it is normalised.
    let scaled = TwoBoneIkJob { mid_axis: [0.0, 0.0, 1e-20], ..good.job() };
    assert_eq!(scaled.run().unwrap(), good.run());
    let cases: [(TwoBoneIkJob, &str); 6] = [
        (TwoBoneIkJob { mid_axis: [0.0; 3], ..good.job() }, "mid_axis"),
        (TwoBoneIkJob { mid_axis: [0.0, f32::NAN, 1.0], ..good.job() }, "mid_axis"),
        (TwoBoneIkJob { mid_axis: [0.0, f32::INFINITY, 1.0], ..good.job() }, "mid_axis"),
        (TwoBoneIkJob { soften: f32::NAN, ..good.job() }, "soften"),
        (TwoBoneIkJob { twist_angle: f32::INFINITY, ..good.job() }, "twist_angle"),
        (TwoBoneIkJob { weight: f32::NAN, ..good.job() }, "weight"),
    ];
    for (job, name) in cases {
        match job.validate() {
            Err(Error::InvalidArgument { what }) => assert!(what.contains(name), "{what}"),
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(job.run().err(), job.validate().err());
    }
}

// ---------------------------------------------------------------------------------------
// Two-bone IK against the f64 reference.

/// Compares one problem with the reference. Returns the correction error when the problem
/// is well conditioned (start and wanted interior angles away from straight and folded, or
/// the target clearly out of reach), else `None`; the end effector is checked always.
fn check_two_bone(p: &Problem) -> Option<f64> {
    let out = p.run();
    let r = p.reference();
    let (l1, l2) = p.chain.lengths();
    let c = l1 + l2;
    let start = pos(&p.chain.rest()[0]);
    let d = (p.target - start).length();
    let got = p.solved(&out);
    let want = p.chain.models([r.start_correction, r.mid_correction]);
    let end_err = (pos(&got[2]) - pos(&want[2])).length() / c;
    let interior = sine(pos(&want[0]) - pos(&want[1]), pos(&want[2]) - pos(&want[1]));
    // With weight 1 the start correction aims the end at the target whatever the mid angle's
    // rounding, so the end lands within 1e-5. With a weight below 1 nothing compensates: the
    // mid angle comes from an acos, whose input's f32 rounding δ moves it by δ/sin θ, θ the
    // solved interior angle (at most about √(2δ) as θ → 0), and the end by that times the
    // chain: bound 1e-5 + 3e-6/sin θ. (Found by the proptest, 2026-12-18: a nearly folded
    // solution, sin θ = 0.0195, weight 0.57, end 1.26e-5 of the chain off; over 300 000
    // random chains the end error times sin θ stayed below 2.1e-6.)
    let cos_solved = ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let sin_theta = (1.0 - cos_solved * cos_solved).sqrt().min(interior);
    let bound = if p.weight >= 1.0 { 1e-5 } else { 1e-5 + (3e-6 / sin_theta).min(3e-3) };
    assert!(end_err < bound, "end effector {end_err:e} (bound {bound:e}): {p:?}");
    let borderline = (d - c * p.soften.clamp(0.0, 1.0)).abs() < 1e-4 * c
        || (d - (l1 - l2).abs()).abs() < 1e-4 * c;
    if !borderline {
        assert_eq!(out.reached, r.reached, "{p:?}");
    }
    // A short start-to-end vector makes its direction, and so the start correction, ill
    // conditioned (relative error ~ ε·c/|end − start|).
    if (pos(&want[2]) - pos(&want[0])).length() < 0.1 * c {
        return None;
    }
    let clearly_out = p.soften >= 1.0 && (d > 1.02 * c || d < (l1 - l2).abs() - 0.02 * c);
    let near_pi = r.start_correction.w < 1e-3 || r.mid_correction.w < 1e-3;
    if (sin_theta < 0.05 && (!clearly_out || p.weight < 1.0)) || (near_pi && p.weight < 1.0) {
        return None;
    }
    let e = quat_distance(q64(out.start_joint_correction), r.start_correction)
        .max(quat_distance(q64(out.mid_joint_correction), r.mid_correction));
    Some(e)
}

#[test]
fn two_bone_matches_the_reference() {
    let mut rng = Rng(16);
    let (mut worst, mut compared) = (0.0f64, 0);
    for case in 0..3000 {
        let axis = random_unit(&mut rng);
        let mut p = random_problem(&mut rng, axis, 0.0, 1.4);
        p.twist = if case % 3 == 0 { 0.0 } else { rng.uniform(-3.2, 3.2) };
        p.soften = if case % 2 == 0 { 1.0 } else { rng.uniform(0.3, 0.9) };
        p.weight = if case % 4 < 2 { 1.0 } else { rng.uniform(0.0, 1.0) };
        if let Some(e) = check_two_bone(&p) {
            compared += 1;
            worst = worst.max(e);
            assert!(e < 2e-5, "case {case}: {e:e}: {p:?}");
        }
    }
    assert!(compared > 1700, "{compared}"); // about 62% of the chains are well conditioned
    println!("two-bone vs f64 reference: max correction error {worst:.2e} over {compared}");
}

fn problem_strategy() -> impl Strategy<Value = Problem> {
    (
        common::unit_vec3(),
        any::<u64>(),
        0.0f64..1.4,
        (
            -3.2f64..3.2,
            prop_oneof![Just(1.0f64), 0.3f64..0.9],
            prop_oneof![Just(1.0f64), 0.0f64..1.0],
        ),
    )
        .prop_map(|(axis, seed, d, (twist, soften, weight))| {
            let mut rng = Rng(seed);
            let p = random_problem(&mut rng, axis, d, d);
            Problem { twist, soften, weight, ..p }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn two_bone_matches_the_reference_proptest(p in problem_strategy()) {
        if let Some(e) = check_two_bone(&p) {
            prop_assert!(e < 2e-5, "{e:e}");
        }
    }

    #[test]
    fn aim_matches_the_reference_proptest(seed in any::<u64>(), offset in any::<bool>()) {
        let p = random_aim(&mut Rng(seed), offset);
        if let Some(e) = check_aim(&p) {
            prop_assert!(e < 2e-5, "{e:e}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Aim IK.

#[derive(Clone, Copy, Debug)]
struct Aim {
    t: V,
    r: Q,
    s: f64,
    target: V,
    forward: V,
    offset: V,
    up: V,
    pole: V,
    twist: f64,
    weight: f64,
}

impl Aim {
    fn model(&self, c: Q) -> Mat4<f64> {
        reference::trs_to_affine(self.t, self.r * c, V::new(self.s, self.s, self.s))
    }

    fn job(&self) -> AimIkJob {
        AimIkJob {
            forward: v32(self.forward),
            offset: v32(self.offset),
            up: v32(self.up),
            pole_vector: v32(self.pole),
            twist_angle: self.twist as f32,
            weight: self.weight as f32,
            ..AimIkJob::new(to_affine(&self.model(Q::identity())), v32(self.target))
        }
    }

    fn run(&self) -> AimIkOutput {
        self.job().run().unwrap()
    }

    fn reference(&self) -> reference::AimIkSolution<f64> {
        let j = self.job();
        reference::aim_ik(&AimIk {
            target: v64(j.target),
            forward: v64(j.forward).normalize(),
            offset: v64(j.offset),
            up: v64(j.up),
            pole_vector: v64(j.pole_vector),
            twist_angle: j.twist_angle.into(),
            weight: j.weight.into(),
            joint: from_affine(&j.joint),
        })
    }
}

fn random_aim(rng: &mut Rng, offset: bool) -> Aim {
    let t = V::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
    let forward = random_unit(rng);
    let up = loop {
        let u = random_unit(rng);
        if sine(u, forward) > 0.1 {
            break u * rng.uniform(0.2, 2.0);
        }
    };
    let offset = if offset { random_unit(rng) * rng.uniform(0.0, 0.5) } else { V::zero() };
    let to_target = random_unit(rng);
    let s = rng.uniform(0.5, 2.0);
    let target = t + to_target * rng.uniform(1.0, 5.0) * s;
    let pole = loop {
        let p = random_unit(rng);
        if sine(p, to_target) > 0.05 {
            break p * rng.uniform(0.1, 3.0);
        }
    };
    Aim {
        t,
        r: random_quat(rng),
        s,
        target,
        forward,
        offset,
        up,
        pole,
        twist: if rng.next_u64().is_multiple_of(2) { 0.0 } else { rng.uniform(-3.2, 3.2) },
        weight: if rng.next_u64().is_multiple_of(2) { 1.0 } else { rng.uniform(0.0, 1.0) },
    }
}

/// Geometry of the corrected joint: how far (relative to the target distance) the aim ray
/// passes from the target, and how far the up vector is off the pole's plane (a sine).
fn aim_geometry(a: &Aim, c: Q) -> (f64, f64) {
    let m = a.model(c);
    let origin = reference::transform_point3(&m, a.offset);
    let f = dir(&m, a.forward).normalize();
    let to_target = a.target - origin;
    let miss = to_target.cross(f).length() / to_target.length();
    assert!(to_target.dot(f) > 0.0, "the ray points away from the target");
    // Without twist, up in the pole's plane; with it, turned out of the plane by the twist
    // about the joint-to-target axis: undo the twist first.
    let joint_to_target = (a.target - pos(&m)).normalize();
    let normal = joint_to_target.cross(a.pole).normalize();
    let up = Q::from_axis_angle(joint_to_target, -a.twist).rotate_vec3(dir(&m, a.up).normalize());
    let off_plane = up.dot(normal).abs();
    let pole_perp = a.pole - joint_to_target * joint_to_target.dot(a.pole);
    assert!(up.dot(pole_perp) > 0.0, "up on the wrong side of the pole's plane");
    (miss, off_plane)
}

/// As [`check_two_bone`]: the correction error when well conditioned.
fn check_aim(a: &Aim) -> Option<f64> {
    let out = a.run();
    let r = a.reference();
    assert_eq!(out.reached, r.reached, "{a:?}");
    if a.weight >= 1.0 {
        let (miss, off) = aim_geometry(a, q64(out.joint_correction));
        assert!(miss < 1e-5 && off < 1e-5, "{miss:e} {off:e}: {a:?}");
    }
    if r.correction.w < 1e-3 && a.weight < 1.0 {
        return None;
    }
    // The up vector after the shortest arc must stay away from the target axis.
    let j = a.job();
    let inv = reference::affine_inverse(&from_affine(&j.joint));
    let t = reference::transform_point3(&inv, a.target);
    let aimed = {
        let f = a.forward;
        let (al, h2) = (f.dot(a.offset), a.offset.dot(a.offset) - f.dot(a.offset).powi(2));
        a.offset + f * ((t.dot(t) - h2).sqrt() - al)
    };
    if sine(a.up, aimed) < 0.05 {
        return None;
    }
    Some(quat_distance(q64(out.joint_correction), r.correction))
}

#[test]
fn aim_concrete_values() {
    // Joint at the origin, forward +x, up +y, target along +y, pole +z: forward turns to
    // +y, up to +z, so x→y, y→z, z→x: the rotation by 120° about (1,1,1).
    let base = Aim {
        t: V::zero(),
        r: Q::identity(),
        s: 1.0,
        target: V::new(0.0, 2.0, 0.0),
        forward: V::unit_x(),
        offset: V::zero(),
        up: V::unit_y(),
        pole: V::unit_z(),
        twist: 0.0,
        weight: 1.0,
    };
    let out = base.run();
    assert!(out.reached);
    assert_quat(out.joint_correction, [0.5, 0.5, 0.5, 0.5], 1e-6, "cyclic");
    // Pole −z: up goes to −z instead: x→y, y→−z, z→−x: R_y(−90°)·R_z(90°).
    let out = Aim { pole: -V::unit_z(), ..base }.run();
    assert_quat(out.joint_correction, [-0.5, -0.5, 0.5, 0.5], 1e-6, "pole −z");
    // Twist by +90° about the target axis (+y) from the first: up from +z to +x.
    let out = Aim { twist: core::f64::consts::FRAC_PI_2, ..base }.run();
    let m = base.model(q64(out.joint_correction));
    assert!(dir(&m, V::unit_y()).max_abs_diff(V::unit_x()) < 1e-6, "twisted up");
    assert!(dir(&m, V::unit_x()).max_abs_diff(V::unit_y()) < 1e-6, "twisted forward");
    // An offset of (0, 0, 1) with forward +x, target (3, 0, 1) is already aimed at:
    // the identity.
    let out =
        Aim { offset: V::unit_z(), target: V::new(3.0, 0.0, 1.0), pole: V::unit_y(), ..base }.run();
    assert!(out.reached);
    assert_quat(out.joint_correction, [0.0, 0.0, 0.0, 1.0], 1e-6, "already aimed");
}

#[test]
fn the_forward_ray_passes_through_the_target_with_up_in_the_pole_plane() {
    let mut rng = Rng(21);
    let (mut worst_miss, mut worst_off) = (0.0f64, 0.0f64);
    for case in 0..2000 {
        let mut a = random_aim(&mut rng, case % 2 == 0);
        a.weight = 1.0;
        a.twist = 0.0;
        let out = a.run();
        assert!(out.reached, "case {case}");
        let (miss, off) = aim_geometry(&a, q64(out.joint_correction));
        worst_miss = worst_miss.max(miss);
        worst_off = worst_off.max(off);
        assert!(miss < 1e-5, "case {case}: ray misses by {miss:e}");
        assert!(off < 1e-5, "case {case}: up off the plane by {off:e}");
    }
    println!("aim: ray miss {worst_miss:.2e}, up off-plane {worst_off:.2e}");
}

#[test]
fn aim_matches_the_reference() {
    let mut rng = Rng(22);
    let (mut worst, mut compared) = (0.0f64, 0);
    for case in 0..3000 {
        let a = random_aim(&mut rng, case % 2 == 0);
        if let Some(e) = check_aim(&a) {
            compared += 1;
            worst = worst.max(e);
            assert!(e < 2e-5, "case {case}: {e:e}");
        }
    }
    assert!(compared > 2000, "{compared}");
    println!("aim vs f64 reference: max correction error {worst:.2e} over {compared}");
}

#[test]
fn aim_weight_and_unreachable_targets() {
    let mut rng = Rng(23);
    for _ in 0..300 {
        let a = random_aim(&mut rng, true);
        let full = Aim { weight: 1.0, ..a }.run();
        let zero = Aim { weight: 0.0, ..a }.run();
        assert_identity(zero.joint_correction, "weight 0");
        assert!(zero.reached, "as in ozz, the weight does not affect reached");
        let half = Aim { weight: 0.5, ..a }.run();
        let (h, f) = (q64(half.joint_correction), q64(full.joint_correction));
        assert!(quat_distance(h * h, f) < 2e-6, "{h:?}² vs {f:?}");
    }
    // The target closer to the joint than the aim ray passes: unreachable.
    let a = Aim {
        t: V::zero(),
        r: Q::identity(),
        s: 1.0,
        target: V::new(0.3, 0.2, 0.0),
        forward: V::unit_x(),
        offset: V::new(0.0, 0.0, 1.0),
        up: V::unit_y(),
        pole: V::unit_y(),
        twist: 0.0,
        weight: 1.0,
    };
    let out = a.run();
    assert!(!out.reached);
    assert_identity(out.joint_correction, "unreachable");
    assert!(!a.reference().reached);
    // At the joint: no direction.
    let out = Aim { target: V::zero(), offset: V::zero(), ..a }.run();
    assert!(!out.reached);
    assert_identity(out.joint_correction, "target at the joint");
    // Inside |offset| but beyond the ray's closest approach: aimed by the backward ray.
    let b = Aim { target: V::new(0.0, 0.6, 0.0), offset: V::new(0.5, 0.0, 0.0), ..a };
    let out = b.run();
    assert!(out.reached);
    let m = b.model(q64(out.joint_correction));
    let o = reference::transform_point3(&m, b.offset);
    assert!(sine(b.target - o, dir(&m, b.forward)) < 1e-6);
}

#[test]
fn aim_degenerate_and_invalid_inputs() {
    let base = Aim {
        t: V::new(1.0, 2.0, 3.0),
        r: Q::identity(),
        s: 1.0,
        target: V::new(1.0, 5.0, 3.0),
        forward: V::unit_x(),
        offset: V::zero(),
        up: V::unit_y(),
        pole: V::unit_y(),
        twist: 0.0,
        weight: 1.0,
    };
    // Pole along the target axis, or up along the aimed direction: only the arc.
    for a in
        [base, Aim { pole: V::zero(), ..base }, Aim { up: V::unit_x(), pole: V::unit_z(), ..base }]
    {
        let out = a.run();
        assert!(out.reached);
        assert_quat(out.joint_correction, [0.0, 0.0, H, H], 1e-6, &format!("{a:?}"));
    }
    // Target straight behind: a half turn, any axis perpendicular to forward, then the
    // pole plane (+z up, for pole +z).
    let a = Aim { target: V::new(-5.0, 2.0, 3.0), pole: V::unit_z(), ..base };
    let out = a.run();
    let (miss, off) = aim_geometry(&a, q64(out.joint_correction));
    assert!(miss < 1e-6 && off < 1e-6);
    // Non-finite and singular.
    let mut jobs = Vec::new();
    for bad in [f32::NAN, f32::INFINITY] {
        for k in 0..3 {
            let mut j = base.job();
            j.target[k] = bad;
            jobs.push(j);
            let mut j = base.job();
            j.pole_vector[k] = bad;
            jobs.push(j);
        }
        for k in 0..12 {
            let mut j = base.job();
            j.joint[k] = bad;
            jobs.push(j);
        }
    }
    let mut j = base.job();
    j.joint[..9].fill(0.0);
    jobs.push(j);
    for j in jobs {
        let out = j.run().unwrap();
        assert_identity(out.joint_correction, &format!("{j:?}"));
        assert!(!out.reached, "{j:?}");
    }
    // Validation errors.
    let cases: [(AimIkJob, &str); 6] = [
        (AimIkJob { forward: [0.0; 3], ..base.job() }, "forward"),
        (AimIkJob { forward: [f32::NAN, 0.0, 0.0], ..base.job() }, "forward"),
        (AimIkJob { offset: [0.0, f32::INFINITY, 0.0], ..base.job() }, "offset"),
        (AimIkJob { up: [0.0, 0.0, f32::NAN], ..base.job() }, "up"),
        (AimIkJob { twist_angle: f32::NAN, ..base.job() }, "twist_angle"),
        (AimIkJob { weight: f32::INFINITY, ..base.job() }, "weight"),
    ];
    for (job, name) in cases {
        match job.validate() {
            Err(Error::InvalidArgument { what }) => assert!(what.contains(name), "{what}"),
            other => panic!("{name}: {other:?}"),
        }
        assert!(job.run().is_err());
    }
    // forward need not be unit.
    let scaled = AimIkJob { forward: [3.0, 0.0, 0.0], ..base.job() };
    assert_eq!(scaled.run().unwrap(), base.run());
}

// ---------------------------------------------------------------------------------------
// Crowd jobs: every backend and mode, every tail length, the same bits as the one-chain
// jobs; per-chain weights and poles; validation.

struct TwoBoneCrowd {
    jobs: Vec<TwoBoneIkJob>,
    start: Soa<12>,
    mid: Soa<12>,
    end: Soa<12>,
    targets: Soa<3>,
    poles: Soa<3>,
    weights: Vec<f32>,
}

fn two_bone_crowd(rng: &mut Rng, n: usize) -> TwoBoneCrowd {
    let mut jobs = Vec::new();
    for i in 0..n {
        let mut p = random_problem(rng, V::unit_z(), 0.0, 1.5);
        p.twist = 0.4;
        p.soften = 0.8;
        p.weight = [1.0, 0.3, 0.0, -1.0, 2.0][i % 5];
        let mut j = p.job();
        if i % 7 == 3 {
            j.target[1] = f32::NAN;
        }
        jobs.push(j);
    }
    TwoBoneCrowd {
        start: Soa::from_rows(&jobs.iter().map(|j| j.start_joint).collect::<Vec<_>>()),
        mid: Soa::from_rows(&jobs.iter().map(|j| j.mid_joint).collect::<Vec<_>>()),
        end: Soa::from_rows(&jobs.iter().map(|j| j.end_joint).collect::<Vec<_>>()),
        targets: Soa::from_rows(&jobs.iter().map(|j| j.target).collect::<Vec<_>>()),
        poles: Soa::from_rows(&jobs.iter().map(|j| j.pole_vector).collect::<Vec<_>>()),
        weights: jobs.iter().map(|j| j.weight).collect(),
        jobs,
    }
}

fn bits(q: [f32; 4]) -> [u32; 4] {
    q.map(f32::to_bits)
}

#[test]
fn crowd_two_bone_gives_the_single_jobs_bits_on_every_backend() {
    let mut rng = Rng(31);
    for n in (0..=49).chain([100, 257]) {
        let c = two_bone_crowd(&mut rng, n);
        for k in every_backend_and_mode() {
            let mut qs = Soa::<4>::nans(n);
            let mut qm = Soa::<4>::nans(n);
            let mut reached = vec![true; n];
            let mut job = CrowdTwoBoneIkJob::new(
                c.start.affines(),
                c.mid.affines(),
                c.end.affines(),
                c.targets.vec3s(),
                qs.quats_mut(),
                qm.quats_mut(),
            );
            job.pole_vectors = Some(c.poles.vec3s());
            job.weights = Some(&c.weights);
            job.twist_angle = 0.4;
            job.soften = 0.8;
            job.reached = Some(&mut reached);
            job.run_with(k).unwrap();
            for (i, j) in c.jobs.iter().enumerate() {
                let want = j.run().unwrap();
                assert_eq!(bits(qs.row(i)), bits(want.start_joint_correction), "{k:?} n={n} i={i}");
                assert_eq!(bits(qm.row(i)), bits(want.mid_joint_correction), "{k:?} n={n} i={i}");
                assert_eq!(reached[i], want.reached, "{k:?} n={n} i={i}");
            }
        }
    }
}

#[test]
fn crowd_two_bone_uniform_pole_and_weight() {
    let mut rng = Rng(32);
    let n = 37;
    let c = two_bone_crowd(&mut rng, n);
    let k = Kernels::new();
    let mut qs = Soa::<4>::nans(n);
    let mut qm = Soa::<4>::nans(n);
    let mut job = CrowdTwoBoneIkJob::new(
        c.start.affines(),
        c.mid.affines(),
        c.end.affines(),
        c.targets.vec3s(),
        qs.quats_mut(),
        qm.quats_mut(),
    );
    job.pole_vector = [0.0, 0.0, 2.0];
    job.weight = 0.7;
    job.run_with(k).unwrap();
    for (i, j) in c.jobs.iter().enumerate() {
        let single = TwoBoneIkJob {
            pole_vector: [0.0, 0.0, 2.0],
            weight: 0.7,
            twist_angle: 0.0,
            soften: 1.0,
            ..*j
        };
        let want = single.run().unwrap();
        assert_eq!(bits(qs.row(i)), bits(want.start_joint_correction), "i={i}");
        assert_eq!(bits(qm.row(i)), bits(want.mid_joint_correction), "i={i}");
    }
}

fn two_bone_base<'a>(
    c: &'a TwoBoneCrowd,
    a: &'a mut Soa<4>,
    b: &'a mut Soa<4>,
) -> CrowdTwoBoneIkJob<'a> {
    CrowdTwoBoneIkJob::new(
        c.start.affines(),
        c.mid.affines(),
        c.end.affines(),
        c.targets.vec3s(),
        a.quats_mut(),
        b.quats_mut(),
    )
}

fn expect_error(r: Result<(), Error>, what: &str) {
    match r {
        Err(Error::LengthMismatch { what: w, expected: 5, found: 4 }) => assert_eq!(w, what),
        Err(Error::InvalidArgument { what: w }) => assert!(w.contains(what), "{w}"),
        other => panic!("{what}: {other:?}"),
    }
}

#[test]
fn crowd_two_bone_validation_errors() {
    let mut rng = Rng(33);
    let c = two_bone_crowd(&mut rng, 5);
    let short = two_bone_crowd(&mut rng, 4);
    let short_w = vec![1.0f32; 4];
    let (mut a, mut b, mut s) = (Soa::<4>::nans(5), Soa::<4>::nans(5), Soa::<4>::nans(4));
    let mut reached = vec![false; 4];
    let check = |job: CrowdTwoBoneIkJob<'_>, what: &str| {
        expect_error(job.validate(), what);
        expect_error(job.run(), what);
    };
    let (a, b) = (&mut a, &mut b);
    check(
        CrowdTwoBoneIkJob { start_joints: short.start.affines(), ..two_bone_base(&c, a, b) },
        "start_joints",
    );
    check(
        CrowdTwoBoneIkJob { mid_joints: short.mid.affines(), ..two_bone_base(&c, a, b) },
        "mid_joints",
    );
    check(
        CrowdTwoBoneIkJob { end_joints: short.end.affines(), ..two_bone_base(&c, a, b) },
        "end_joints",
    );
    check(
        CrowdTwoBoneIkJob { pole_vectors: Some(short.poles.vec3s()), ..two_bone_base(&c, a, b) },
        "pole_vectors",
    );
    check(CrowdTwoBoneIkJob { weights: Some(&short_w), ..two_bone_base(&c, a, b) }, "weights");
    check(
        CrowdTwoBoneIkJob { start_corrections: s.quats_mut(), ..two_bone_base(&c, a, b) },
        "start_corrections",
    );
    check(
        CrowdTwoBoneIkJob { mid_corrections: s.quats_mut(), ..two_bone_base(&c, a, b) },
        "mid_corrections",
    );
    check(CrowdTwoBoneIkJob { reached: Some(&mut reached), ..two_bone_base(&c, a, b) }, "reached");
    check(CrowdTwoBoneIkJob { mid_axis: [0.0; 3], ..two_bone_base(&c, a, b) }, "mid_axis");
    check(CrowdTwoBoneIkJob { soften: f32::NAN, ..two_bone_base(&c, a, b) }, "soften");
    check(CrowdTwoBoneIkJob { twist_angle: f32::NAN, ..two_bone_base(&c, a, b) }, "twist_angle");
    check(CrowdTwoBoneIkJob { weight: f32::NAN, ..two_bone_base(&c, a, b) }, "weight");
    // Nothing was written by the failed jobs.
    assert!(a.c.iter().chain(b.c.iter()).flatten().all(|x| x.is_nan()));
    assert!(Kernels::with_backend(Backend::Scalar).is_ok());
}

struct AimCrowd {
    jobs: Vec<AimIkJob>,
    joints: Soa<12>,
    targets: Soa<3>,
    poles: Soa<3>,
    weights: Vec<f32>,
}

fn aim_crowd(rng: &mut Rng, n: usize) -> AimCrowd {
    let shared = random_aim(rng, true);
    let mut jobs = Vec::new();
    for i in 0..n {
        let a = random_aim(rng, false);
        let a = Aim {
            forward: shared.forward,
            offset: shared.offset,
            up: shared.up,
            twist: 0.3,
            weight: [1.0, 0.6, 0.0, f64::NAN][i % 4],
            ..a
        };
        let mut j = a.job();
        if i % 9 == 4 {
            j.joint[3] = f32::INFINITY;
        }
        jobs.push(j);
    }
    AimCrowd {
        joints: Soa::from_rows(&jobs.iter().map(|j| j.joint).collect::<Vec<_>>()),
        targets: Soa::from_rows(&jobs.iter().map(|j| j.target).collect::<Vec<_>>()),
        poles: Soa::from_rows(&jobs.iter().map(|j| j.pole_vector).collect::<Vec<_>>()),
        weights: jobs.iter().map(|j| j.weight).collect(),
        jobs,
    }
}

#[test]
fn crowd_aim_gives_the_single_jobs_bits_on_every_backend() {
    let mut rng = Rng(34);
    for n in (0..=49).chain([100, 257]) {
        let c = aim_crowd(&mut rng, n);
        let first = c.jobs.first().copied().unwrap_or(AimIkJob::new([0.0; 12], [0.0; 3]));
        for k in every_backend_and_mode() {
            let mut q = Soa::<4>::nans(n);
            let mut reached = vec![false; n];
            let mut job = CrowdAimIkJob::new(c.joints.affines(), c.targets.vec3s(), q.quats_mut());
            job.pole_vectors = Some(c.poles.vec3s());
            job.forward = first.forward;
            job.offset = first.offset;
            job.up = first.up;
            job.twist_angle = 0.3;
            job.weights = Some(&c.weights);
            job.reached = Some(&mut reached);
            job.run_with(k).unwrap();
            for (i, j) in c.jobs.iter().enumerate() {
                // A NaN per-joint weight counts as 0 in the crowd job; the single job would
                // reject it, so compare with weight 0 there.
                let j = AimIkJob { weight: if j.weight.is_nan() { 0.0 } else { j.weight }, ..*j };
                let want = j.run().unwrap();
                assert_eq!(bits(q.row(i)), bits(want.joint_correction), "{k:?} n={n} i={i}");
                assert_eq!(reached[i], want.reached, "{k:?} n={n} i={i}");
            }
        }
    }
}

fn aim_base<'a>(c: &'a AimCrowd, q: &'a mut Soa<4>) -> CrowdAimIkJob<'a> {
    CrowdAimIkJob::new(c.joints.affines(), c.targets.vec3s(), q.quats_mut())
}

#[test]
fn crowd_aim_validation_errors() {
    let mut rng = Rng(35);
    let c = aim_crowd(&mut rng, 5);
    let short = aim_crowd(&mut rng, 4);
    let short_w = vec![1.0f32; 4];
    let mut q = Soa::<4>::nans(5);
    let mut q_short = Soa::<4>::nans(4);
    let mut reached = vec![false; 4];
    let check = |job: CrowdAimIkJob<'_>, what: &str| {
        expect_error(job.validate(), what);
        expect_error(job.run(), what);
    };
    let q = &mut q;
    check(CrowdAimIkJob { joints: short.joints.affines(), ..aim_base(&c, q) }, "joints");
    check(
        CrowdAimIkJob { pole_vectors: Some(short.poles.vec3s()), ..aim_base(&c, q) },
        "pole_vectors",
    );
    check(CrowdAimIkJob { weights: Some(&short_w), ..aim_base(&c, q) }, "weights");
    check(CrowdAimIkJob { corrections: q_short.quats_mut(), ..aim_base(&c, q) }, "corrections");
    check(CrowdAimIkJob { reached: Some(&mut reached), ..aim_base(&c, q) }, "reached");
    check(CrowdAimIkJob { forward: [0.0; 3], ..aim_base(&c, q) }, "forward");
    check(CrowdAimIkJob { offset: [f32::NAN; 3], ..aim_base(&c, q) }, "offset");
    check(CrowdAimIkJob { up: [f32::NAN; 3], ..aim_base(&c, q) }, "up");
    check(CrowdAimIkJob { twist_angle: f32::INFINITY, ..aim_base(&c, q) }, "twist_angle");
    check(CrowdAimIkJob { weight: f32::NAN, ..aim_base(&c, q) }, "weight");
    assert!(q.c.iter().flatten().all(|x| x.is_nan()));
}

// ---------------------------------------------------------------------------------------
// Real characters: a leg of CesiumMan and of Fox, solved from the crate's own f32
// local-to-model output, the corrections multiplied into the local rotations (f32), the
// models recomputed by the crate's local-to-model jobs. The end joint is one joint below
// the ankle, so a joint between mid and end stays fixed.

fn rest_rows(sk: &gltf_skin::Skeleton) -> Vec<[f32; 10]> {
    (0..sk.len())
        .map(|j| {
            let (t, r, s) = (sk.translations[j], sk.rotations[j], sk.scales[j]);
            [t[0], t[1], t[2], r[0], r[1], r[2], r[3], s[0], s[1], s[2]]
        })
        .collect()
}

fn local_to_model(parents: &[u16], rows: &[[f32; 10]]) -> Vec<[f32; 12]> {
    let skel = Skeleton::new(parents).unwrap();
    let trs = TrsBuf::from_rows(rows);
    let mut out = AffineBuf::zeros(rows.len());
    LocalToModelJob::new(&skel, trs.view(), out.view_mut()).run().unwrap();
    (0..rows.len()).map(|i| out.row(i).unwrap()).collect()
}

/// `r' = r · c` on the rotation of a TRS row, in f32.
fn correct(row: &mut [f32; 10], c: [f32; 4]) {
    let r = Quat::<f32>::from_xyzw([row[3], row[4], row[5], row[6]]);
    let q = (r * Quat::from_xyzw(c)).to_xyzw();
    row[3..7].copy_from_slice(&q);
}

/// The mid joint's bending axis in its own space: perpendicular to both bones, or for a
/// straight limb to the lower bone.
fn bend_axis(start: &[f32; 12], mid: &[f32; 12], end: &[f32; 12]) -> V {
    let inv = reference::affine_inverse(&from_affine(mid));
    let a = reference::transform_point3(&inv, pos(&from_affine(start)));
    let b = reference::transform_point3(&inv, pos(&from_affine(end)));
    if sine(a, b) > 0.05 {
        return a.cross(b).normalize();
    }
    let e = if b.x.abs() <= b.y.abs() && b.x.abs() <= b.z.abs() {
        V::unit_x()
    } else if b.y.abs() <= b.z.abs() {
        V::unit_y()
    } else {
        V::unit_z()
    };
    b.cross(e).normalize()
}

/// Random reachable targets for a chain: directions from the start joint, distances
/// between the folded and the extended reach.
fn leg_targets(rng: &mut Rng, m: [&[f32; 12]; 3], n: usize) -> Vec<(V, V)> {
    let p = m.map(|x| pos(&from_affine(x)));
    let (l1, l2) = ((p[1] - p[0]).length(), (p[2] - p[1]).length());
    (0..n)
        .map(|_| {
            let to = random_unit(rng);
            let d = rng.uniform((l1 - l2).abs() + 0.05 * (l1 + l2), 0.95 * (l1 + l2));
            let pole = loop {
                let q = random_unit(rng);
                if sine(q, to) > 0.2 {
                    break q;
                }
            };
            (p[0] + to * d, pole)
        })
        .collect()
}

fn check_leg(bytes: &[u8], names: [&str; 3]) {
    let ch = gltf_skin::load_glb(bytes).unwrap();
    let sk = &ch.skeleton;
    let [s, m, e] = names.map(|n| sk.find(n).unwrap_or_else(|| panic!("no joint {n}")));
    assert!(sk.parents[e] as usize != m, "{names:?}: the end joint is not the mid's child");
    let rest = rest_rows(sk);
    let models = local_to_model(&sk.parents, &rest);
    let axis = bend_axis(&models[s], &models[m], &models[e]);
    let p = [s, m, e].map(|j| pos(&from_affine(&models[j])));
    let c = (p[1] - p[0]).length() + (p[2] - p[1]).length();
    let mut rng = Rng(41);
    let mut worst = 0.0f64;
    for (target, pole) in leg_targets(&mut rng, [&models[s], &models[m], &models[e]], 50) {
        let job = TwoBoneIkJob {
            mid_axis: v32(axis),
            pole_vector: v32(pole),
            ..TwoBoneIkJob::new(models[s], models[m], models[e], v32(target))
        };
        let out = job.run().unwrap();
        assert!(out.reached, "{names:?}");
        let mut rows = rest.clone();
        correct(&mut rows[s], out.start_joint_correction);
        correct(&mut rows[m], out.mid_joint_correction);
        let solved = local_to_model(&sk.parents, &rows);
        let q = [s, m, e].map(|j| pos(&from_affine(&solved[j])));
        let err = (q[2] - v64(v32(target))).length() / c;
        worst = worst.max(err);
        assert!(err < 1e-4, "{names:?}: end misses by {err:e} of the leg");
        let normal = (target - q[0]).cross(pole).normalize();
        assert!((q[1] - q[0]).dot(normal).abs() < 1e-4 * c, "{names:?}: knee off the plane");
    }
    println!("{names:?}: f32 pipeline end error {worst:.2e} of the leg length");
}

#[test]
fn legs_of_real_characters_reach_their_targets() {
    check_leg(
        include_bytes!("../assets/data/CesiumMan.glb"),
        ["leg_joint_L_1", "leg_joint_L_2", "leg_joint_L_5"],
    );
    check_leg(
        include_bytes!("../assets/data/Fox.glb"),
        ["b_LeftLeg01_015", "b_LeftLeg02_016", "b_LeftFoot02_018"],
    );
}

/// Joint `j`'s block of a joint-major crowd array of `characters` characters.
fn block(a: &AffineBuf, j: usize, characters: usize) -> Affines<'_> {
    let v = a.view();
    let c = v.components();
    let r = j * characters..(j + 1) * characters;
    let [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz] =
        core::array::from_fn(|k| &c[k][r.clone()]);
    Affines::new(m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz).unwrap()
}

#[test]
fn a_crowd_of_foxes_reaches_its_targets_through_the_crowd_jobs() {
    let ch = gltf_skin::load_glb(include_bytes!("../assets/data/Fox.glb")).unwrap();
    let sk = &ch.skeleton;
    let names = ["b_RightLeg01_019", "b_RightLeg02_020", "b_RightFoot01_021"];
    let [s, m, e] = names.map(|n| sk.find(n).unwrap());
    let skel = Skeleton::new(&sk.parents).unwrap();
    let rest = rest_rows(sk);
    let characters = 37;
    let mut rng = Rng(42);
    // Joint-major local poses: every character at the rest pose, its root turned and moved.
    let mut rows = vec![[0.0f32; 10]; rest.len() * characters];
    for (j, r) in rest.iter().enumerate() {
        for c in 0..characters {
            let mut row = *r;
            if sk.parents[j] == quatlanes::skeleton::NO_PARENT {
                let q = Q::from_axis_angle(random_unit(&mut rng), rng.uniform(-3.0, 3.0));
                let q = Quat::<f32>::from_xyzw(q.to_xyzw().map(|x| x as f32));
                correct(&mut row, q.to_xyzw());
                row[0] += rng.uniform(-50.0, 50.0) as f32;
            }
            rows[j * characters + c] = row;
        }
    }
    let crowd_models = |rows: &[[f32; 10]]| {
        let trs = TrsBuf::from_rows(rows);
        let mut out = AffineBuf::zeros(rows.len());
        CrowdLocalToModelJob {
            skeleton: &skel,
            characters,
            locals: trs.view(),
            models: out.view_mut(),
        }
        .run()
        .unwrap();
        out
    };
    let models = crowd_models(&rows);
    let row = |j: usize, c: usize| models.row(j * characters + c).unwrap();
    let axis = bend_axis(&row(s, 0), &row(m, 0), &row(e, 0));
    let mut targets = Vec::new();
    let mut poles = Vec::new();
    for c in 0..characters {
        let (t, p) = leg_targets(&mut rng, [&row(s, c), &row(m, c), &row(e, c)], 1)[0];
        targets.push(v32(t));
        poles.push(v32(p));
    }
    let targets = Soa::from_rows(&targets);
    let poles = Soa::from_rows(&poles);
    let mut qs = Soa::<4>::nans(characters);
    let mut qm = Soa::<4>::nans(characters);
    let mut reached = vec![false; characters];
    CrowdTwoBoneIkJob {
        mid_axis: v32(axis),
        pole_vectors: Some(poles.vec3s()),
        reached: Some(&mut reached),
        ..CrowdTwoBoneIkJob::new(
            block(&models, s, characters),
            block(&models, m, characters),
            block(&models, e, characters),
            targets.vec3s(),
            qs.quats_mut(),
            qm.quats_mut(),
        )
    }
    .run()
    .unwrap();
    assert!(reached.iter().all(|r| *r));
    for c in 0..characters {
        correct(&mut rows[s * characters + c], qs.row(c));
        correct(&mut rows[m * characters + c], qm.row(c));
    }
    let solved = crowd_models(&rows);
    for c in 0..characters {
        let start = pos(&from_affine(&solved.row(s * characters + c).unwrap()));
        let mid = pos(&from_affine(&solved.row(m * characters + c).unwrap()));
        let end = pos(&from_affine(&solved.row(e * characters + c).unwrap()));
        let c_len = (mid - start).length() + (end - mid).length();
        let t = v64(targets.row(c));
        assert!((end - t).length() < 1e-4 * c_len, "character {c}: {:e}", (end - t).length());
        // The same bits as the one-chain job on that character's matrices.
        let single = TwoBoneIkJob {
            mid_axis: v32(axis),
            pole_vector: poles.row(c),
            ..TwoBoneIkJob::new(row(s, c), row(m, c), row(e, c), targets.row(c))
        }
        .run()
        .unwrap();
        assert_eq!(bits(qs.row(c)), bits(single.start_joint_correction), "character {c}");
        assert_eq!(bits(qm.row(c)), bits(single.mid_joint_correction), "character {c}");
    }
}

/// Throughput of the crowd jobs and of the one-chain job, run on request (best of 30 runs,
/// the machine being shared): `cargo test --release --test suite skeleton_ik::timing --
/// --ignored --nocapture`.
#[test]
#[ignore]
fn timing() {
    fn best(mut f: impl FnMut()) -> f64 {
        (0..30)
            .map(|_| {
                let t0 = std::time::Instant::now();
                f();
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    }
    let mut rng = Rng(51);
    let n = 4096;
    let c = two_bone_crowd(&mut rng, n);
    let a = aim_crowd(&mut rng, n);
    let weights = vec![1.0f32; n];
    for k in common::soa::every_backend() {
        let mut qs = Soa::<4>::nans(n);
        let mut qm = Soa::<4>::nans(n);
        let mut q = Soa::<4>::nans(n);
        let two_bone = best(|| {
            CrowdTwoBoneIkJob {
                pole_vectors: Some(c.poles.vec3s()),
                ..two_bone_base(&c, &mut qs, &mut qm)
            }
            .run_with(k)
            .unwrap()
        }) * 1e9
            / n as f64;
        let aim = best(|| {
            CrowdAimIkJob { weights: Some(&weights), ..aim_base(&a, &mut q) }.run_with(k).unwrap()
        }) * 1e9
            / n as f64;
        println!("{:?}: two-bone {two_bone:.1} ns/chain, aim {aim:.1} ns/joint", k.backend());
    }
    let j = c.jobs[0];
    let mut acc = 0.0f32;
    let single = best(|| {
        for _ in 0..1000 {
            acc += std::hint::black_box(j).run().unwrap().start_joint_correction[3];
        }
    }) * 1e9
        / 1000.0;
    let aj = a.jobs[0];
    let single_aim = best(|| {
        for _ in 0..1000 {
            acc += std::hint::black_box(aj).run().unwrap().joint_correction[3];
        }
    }) * 1e9
        / 1000.0;
    println!("TwoBoneIkJob::run {single:.1} ns, AimIkJob::run {single_aim:.1} ns ({acc})");
}

/// A case the proptest found (2026-12-18): the target just outside the inner reach
/// (d = 0.265, |l1 − l2| = 0.259), so the wanted chain is nearly folded (sin θ = 0.0195) and
/// the f32 acos rounding shows in the end effector (1.26e-5 of the chain length): within
/// `check_two_bone`'s conditioned bound.
#[test]
fn two_bone_end_effector_near_a_fold() {
    let v = |x, y, z| V::new(x, y, z);
    let q = |w, x, y, z| Q::new(w, x, y, z);
    let p = Problem {
        chain: Chain {
            t: [
                v(0.1776595302860593, 0.7420477526401128, -0.9455732605598453),
                v(-1.1871787052583167, -0.2652552001897719, -0.6983905649660389),
                v(0.5514860753532949, 0.5436756334129444, 0.5311633748522319),
            ],
            r: [
                q(
                    -0.13783217095712844,
                    0.8700728738092333,
                    0.42160680950727597,
                    0.2149957792322499,
                ),
                q(0.3489321597413902, 0.2284636558080074, -0.8457714727063175, 0.33274813572616174),
                q(
                    -0.36957342294215545,
                    -0.016558598120747565,
                    0.17024378033098084,
                    0.9133226993465733,
                ),
            ],
            s: [1.6976113805760018, 1.6559991410648527, 1.0],
        },
        mid_axis: v(-0.2627890712696992, 0.7973543867748423, -0.5432935540866688),
        target: v(0.3278618656142866, 0.9311210709515376, -1.054913143030351),
        pole: v(-0.23674469666042072, -0.23290130125818612, -1.4572837489349686),
        twist: -0.583082000164779,
        soften: 1.0,
        weight: 0.5651579130674365,
    };
    check_two_bone(&p);
}
