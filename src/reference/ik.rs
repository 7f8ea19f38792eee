//! Two-bone and aim inverse kinematics in ozz-animation's manner (`IKTwoBoneJob`,
//! `IKAimJob`), written literally: explicit inverse matrices, `acos` of clamped cosines,
//! the shortest-arc quaternion from its textbook formula, and the corrections composed as
//! quaternion products. The oracle of [`TwoBoneIkJob`](crate::skeleton::TwoBoneIkJob) and
//! [`AimIkJob`](crate::skeleton::AimIkJob), which compute the same functions differently
//! (half-angle shortest arc, `atan2` plane angles, selects instead of branches).
//!
//! # Conventions
//! Joint matrices are model-space affine 4×4 matrices (`p' = M p`, bottom row ignored). A
//! *correction* is a unit quaternion in the joint's own space: it is multiplied into the
//! joint's local rotation on the right, `r' = r · c`, so that the joint's new model matrix
//! is `M · R(c)` for a joint without scale, or with uniform scale (as in ozz, non-uniform
//! scale is not supported). Corrections are returned with `w ≥ 0`.
//!
//! # Results that are not solutions
//! Both functions return the identity corrections and `reached = false` when an input is
//! not finite, when a joint matrix the solver inverts (start and mid, or the aimed joint)
//! has a zero determinant, or when the result would not be finite. The individual
//! degenerate cases are documented on [`two_bone_ik`] and [`aim_ik`].

use super::{Float, Mat4, Quat, Vec3, affine_inverse, transform_direction3, transform_point3};

/// A plane is degenerate when the sine of the angle between the two vectors whose cross
/// product defines it is at most this (`|a × b|² ≤ DEGENERATE² · |a|² · |b|²`).
pub const IK_DEGENERATE_SINE: f64 = 1e-6;

/// The inputs of a two-bone IK problem ([`two_bone_ik`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneIk<F> {
    /// Where the end joint should go, in model space.
    pub target: Vec3<F>,
    /// The direction (model space) towards which the mid joint should point: the solved
    /// chain lies in the plane through the start joint spanned by the start-to-target
    /// direction and this vector, with the mid joint on its side.
    pub pole_vector: Vec3<F>,
    /// The mid joint's bending axis in its own (local) space; a positive rotation about it
    /// opens the angle between the two bones. It should be perpendicular to both bones,
    /// e.g. `normalize((start − mid) × (end − mid))` in mid-joint space. Used as given
    /// (the job normalises it).
    pub mid_axis: Vec3<F>,
    /// A rotation (radians) of the solved chain about the start-to-target axis.
    pub twist_angle: F,
    /// Softening ratio, clamped to `[0, 1]`: beyond `soften × (l₁ + l₂)` the chain lags
    /// behind the target instead of snapping straight. 1 disables softening.
    pub soften: F,
    /// How much of the correction to apply, clamped to `[0, 1]` (NaN counts as 0).
    pub weight: F,
    /// Model matrix of the start joint (the shoulder or hip).
    pub start_joint: Mat4<F>,
    /// Model matrix of the mid joint (the elbow or knee).
    pub mid_joint: Mat4<F>,
    /// Model matrix of the end joint (the wrist or ankle); only its translation is used.
    pub end_joint: Mat4<F>,
}

/// The solution of a [`TwoBoneIk`] problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneIkSolution<F> {
    /// Correction of the start joint, in its local space (`r_start' = r_start · c`).
    pub start_correction: Quat<F>,
    /// Correction of the mid joint, in its local space (`r_mid' = r_mid · c`).
    pub mid_correction: Quat<F>,
    /// True if the target is reached: weight ≥ 1, the target not farther than
    /// `soften · (l₁ + l₂)` and farther than `|l₁ − l₂|` (bone lengths `lᵢ`) from the start.
    pub reached: bool,
}

/// The inputs of an aim IK problem ([`aim_ik`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AimIk<F> {
    /// The point to aim at, in model space.
    pub target: Vec3<F>,
    /// The joint-space direction that should point at the target (used as given; the job
    /// normalises it).
    pub forward: Vec3<F>,
    /// The joint-space point from which `forward` aims (a gun barrel held off the hand).
    pub offset: Vec3<F>,
    /// A joint-space direction kept towards the pole vector: after the correction it lies
    /// in the plane spanned by the joint-to-target direction and `pole_vector`, on the
    /// pole's side.
    pub up: Vec3<F>,
    /// Model-space direction that `up` is turned towards.
    pub pole_vector: Vec3<F>,
    /// A rotation (radians) about the joint-to-target axis, applied last.
    pub twist_angle: F,
    /// How much of the correction to apply, clamped to `[0, 1]` (NaN counts as 0).
    pub weight: F,
    /// Model matrix of the aimed joint.
    pub joint: Mat4<F>,
}

/// The solution of an [`AimIk`] problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AimIkSolution<F> {
    /// Correction of the joint, in its local space (`r' = r · c`).
    pub correction: Quat<F>,
    /// True if the aim ray can pass through the target: the target is not at the joint
    /// and not closer to it than the aim ray passes (ozz's test; the weight plays no part).
    pub reached: bool,
}

fn is_zero<F: Float>(v: Vec3<F>) -> bool {
    v.x == F::ZERO && v.y == F::ZERO && v.z == F::ZERO
}

fn finite3<F: Float>(v: Vec3<F>) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

fn finite_mat<F: Float>(m: &Mat4<F>) -> bool {
    m.m.iter().take(3).all(|r| r.iter().all(|x| x.is_finite()))
}

fn finite_quat<F: Float>(q: Quat<F>) -> bool {
    q.w.is_finite() && q.x.is_finite() && q.y.is_finite() && q.z.is_finite()
}

fn invertible<F: Float>(m: &Mat4<F>) -> bool {
    super::affine_linear(m).determinant() != F::ZERO
}

/// True when `|a × b|` is at most [`IK_DEGENERATE_SINE`] times `|a|·|b|` (including when
/// either is zero).
fn nearly_parallel<F: Float>(a: Vec3<F>, b: Vec3<F>) -> bool {
    let c = a.cross(b);
    let s = F::from_f64(IK_DEGENERATE_SINE);
    c.dot(c) <= s * s * a.dot(a) * b.dot(b)
}

/// The weight limited to `[0, 1]`, NaN as 0.
fn clamp_weight<F: Float>(w: F) -> F {
    if w.is_nan() || w <= F::ZERO {
        F::ZERO
    } else if w >= F::ONE {
        F::ONE
    } else {
        w
    }
}

/// The shortest-arc rotation taking the direction of `u` to the direction of `v`:
/// `normalize(|u||v| + u·v, u × v)` (as `w + xyz`). When `u` and `v` are opposite (within
/// 1e-12 relative), the rotation by π about an axis perpendicular to `u` (`u × e` for the
/// coordinate axis `e` least aligned with `u`). The identity if either is zero.
pub fn quat_from_vectors<F: Float>(u: Vec3<F>, v: Vec3<F>) -> Quat<F> {
    if is_zero(u) || is_zero(v) {
        return Quat::identity();
    }
    let norms = u.length() * v.length();
    let w = norms + u.dot(v);
    if w <= F::from_f64(1e-12) * norms {
        let (ax, ay, az) = (u.x.abs(), u.y.abs(), u.z.abs());
        let e = if ax <= ay && ax <= az {
            Vec3::unit_x()
        } else if ay <= az {
            Vec3::unit_y()
        } else {
            Vec3::unit_z()
        };
        let p = u.cross(e).normalize();
        return Quat::new(F::ZERO, p.x, p.y, p.z);
    }
    let c = u.cross(v);
    Quat::new(w, c.x, c.y, c.z).normalize()
}

/// The signed angle about `axis` that turns the part of `from` perpendicular to `axis`
/// onto the part of `to` perpendicular to it: `acos` of the cosine of the two normalised
/// projections, negative when `axis · (from × to) < 0`. Zero when either projection is
/// degenerate ([`IK_DEGENERATE_SINE`]).
fn plane_angle<F: Float>(from: Vec3<F>, to: Vec3<F>, axis: Vec3<F>) -> F {
    if nearly_parallel(from, axis) || nearly_parallel(to, axis) {
        return F::ZERO;
    }
    let a = axis.normalize();
    let f = (from - a * a.dot(from)).normalize();
    let t = (to - a * a.dot(to)).normalize();
    let angle = f.dot(t).clamp(-F::ONE, F::ONE).acos();
    if a.dot(f.cross(t)) < F::ZERO { -angle } else { angle }
}

/// `c` with `w ≥ 0`, then `slerp(1, c, weight)` for the clamped weight (the rotation by
/// `weight` times the angle of `c`, about its axis); `c` itself at weight 1.
fn weighted<F: Float>(c: Quat<F>, weight: F) -> Quat<F> {
    let c = if c.w < F::ZERO { -c } else { c };
    if weight >= F::ONE { c } else { super::quat_slerp(Quat::identity(), c, weight) }
}

/// Two-bone IK as ozz-animation's `IKTwoBoneJob` defines it: the local corrections of the
/// start and mid joints that bring the end joint to the target.
///
/// With every vector taken into the start joint's space (`_ss`, through the inverse of its
/// model matrix) or the mid joint's (`_ms`):
/// 1. bone lengths `l₁ = |mid − start|`, `l₂ = |end − mid|`, target distance `d`;
/// 2. softening: with `c = l₁ + l₂`, `dₐ = soften·c`, `dₛ = c − dₐ`, if `d > dₐ` (and
///    `d > 0`, `dₛ > 0`) the target is pulled towards the start to the distance
///    `dₐ + dₛ·(1 − 3⁴/(α + 3)⁴)` with `α = (d − dₐ)/dₛ`;
/// 3. mid joint: the interior angle wanted, `acos((l₁² + l₂² − d²)/(2 l₁ l₂))` clamped to
///    `[0, π]` (fully folded or fully extended when out of reach), minus the current one
///    (negative when the chain bends against `mid_axis`), as a rotation about `mid_axis`;
/// 4. start joint: the shortest arc taking the corrected start-to-end vector onto the
///    start-to-target vector, then the rotation about the start-to-target axis that
///    brings the (corrected) `mid_axis` onto `(target × pole)` (the pole's plane), then
///    the twist about the same axis: `c_start = twist · plane · arc`;
/// 5. both corrections flipped to `w ≥ 0` and, for a weight below 1, slerped from the
///    identity.
///
/// Degenerate cases: a zero-length bone gives no mid correction; a target at the start
/// joint gives no start correction (and a fully folded mid joint); a pole vector (or a
/// corrected mid axis) parallel to the start-to-target axis within
/// [`IK_DEGENERATE_SINE`] skips the plane rotation (only the twist is applied). See the
/// module doc for inputs that give the identity.
pub fn two_bone_ik<F: Float>(ik: &TwoBoneIk<F>) -> TwoBoneIkSolution<F> {
    let none = TwoBoneIkSolution {
        start_correction: Quat::identity(),
        mid_correction: Quat::identity(),
        reached: false,
    };
    let finite = finite3(ik.target)
        && finite3(ik.pole_vector)
        && finite3(ik.mid_axis)
        && ik.twist_angle.is_finite()
        && ik.soften.is_finite()
        && !ik.weight.is_nan()
        && finite_mat(&ik.start_joint)
        && finite_mat(&ik.mid_joint)
        && finite3(super::affine_translation(&ik.end_joint));
    if !finite || !invertible(&ik.start_joint) || !invertible(&ik.mid_joint) {
        return none;
    }
    let weight = clamp_weight(ik.weight);
    let soften = ik.soften.clamp(F::ZERO, F::ONE);
    let inv_start = affine_inverse(&ik.start_joint);
    let inv_mid = affine_inverse(&ik.mid_joint);
    let start = super::affine_translation(&ik.start_joint);
    let mid = super::affine_translation(&ik.mid_joint);
    let end = super::affine_translation(&ik.end_joint);

    // Step 1: the chain in start space (ss) and mid space (ms).
    let start_mid_ms = -transform_point3(&inv_mid, start);
    let mid_end_ms = transform_point3(&inv_mid, end);
    let start_mid_ss = transform_point3(&inv_start, mid);
    let start_end_ss = transform_point3(&inv_start, end);
    let mid_end_ss = start_end_ss - start_mid_ss;
    let l1 = start_mid_ss.length();
    let l2 = mid_end_ss.length();
    let target_ss = transform_point3(&inv_start, ik.target);
    let d = target_ss.length();

    // Step 2: softening, and reachability from the distance before it.
    let chain = l1 + l2;
    let da = chain * soften;
    let ds = chain - da;
    // (Every input is finite here, so `d <= da` is the negation of `d > da`.)
    let reached = d <= da && d > (l1 - l2).abs() && weight >= F::ONE;
    let (target_ss, d) = if d > da && d > F::ZERO && ds > F::ZERO {
        let alpha = (d - da) / ds;
        let three = F::from_f64(3.0);
        let r = three / (alpha + three);
        let soft = da + ds * (F::ONE - r * r * r * r);
        (target_ss * (soft / d), soft)
    } else {
        (target_ss, d)
    };

    // Step 3: the mid joint.
    let mid_correction = if l1 * l2 == F::ZERO {
        Quat::identity()
    } else {
        let two_l1_l2 = F::TWO * l1 * l2;
        let cos_wanted = ((l1 * l1 + l2 * l2 - d * d) / two_l1_l2).clamp(-F::ONE, F::ONE);
        let le = start_end_ss.length();
        let cos_now = ((l1 * l1 + l2 * l2 - le * le) / two_l1_l2).clamp(-F::ONE, F::ONE);
        let backwards = start_mid_ms.cross(ik.mid_axis).dot(mid_end_ms) < F::ZERO;
        let now = if backwards { -cos_now.acos() } else { cos_now.acos() };
        Quat::from_unit_axis_angle(ik.mid_axis, cos_wanted.acos() - now)
    };

    // Step 4: the start joint.
    let start_correction = if is_zero(target_ss) {
        Quat::identity()
    } else {
        let mid_end_final_ss = transform_direction3(
            &inv_start,
            transform_direction3(&ik.mid_joint, mid_correction.rotate_vec3(mid_end_ms)),
        );
        let start_end_final_ss = start_mid_ss + mid_end_final_ss;
        let arc = quat_from_vectors(start_end_final_ss, target_ss);
        let pole_ss = transform_direction3(&inv_start, ik.pole_vector);
        let wanted_normal = target_ss.cross(pole_ss);
        let axis_ss =
            transform_direction3(&inv_start, transform_direction3(&ik.mid_joint, ik.mid_axis));
        let normal = arc.rotate_vec3(axis_ss);
        let angle = if nearly_parallel(target_ss, pole_ss) {
            F::ZERO
        } else {
            plane_angle(normal, wanted_normal, target_ss)
        };
        let plane = Quat::from_axis_angle(target_ss, angle);
        let twist = Quat::from_axis_angle(target_ss, ik.twist_angle);
        twist * plane * arc
    };

    let start_correction = weighted(start_correction, weight);
    let mid_correction = weighted(mid_correction, weight);
    if !finite_quat(start_correction) || !finite_quat(mid_correction) {
        return none;
    }
    TwoBoneIkSolution { start_correction, mid_correction, reached }
}

/// Aim IK as ozz-animation's `IKAimJob` defines it: the local correction that turns the
/// joint so that the ray from `offset` along `forward` passes through the target, with
/// `up` turned towards the pole vector.
///
/// In joint space (`_js`): with `t` the target, `a = forward · offset` and
/// `h² = |offset|² − a²` (the squared distance from the joint to the aim ray), the target is
/// reachable if `h² ≤ |t|²`; the point of the ray at the target's distance from the joint is
/// `o' = offset + forward·(√(|t|² − h²) − a)`; the correction is
/// `twist · plane · arc` with `arc` the shortest arc from `o'` to `t`, `plane` the rotation
/// about `t` that turns the plane of `t` and `arc(up)` onto the plane of `t` and the pole
/// vector, `twist` the rotation by `twist_angle` about `t`; flipped to `w ≥ 0` and slerped
/// from the identity for a weight below 1.
///
/// Degenerate cases: an unreachable target or a target at the joint gives the identity
/// and `reached = false`; a pole vector or a corrected up vector parallel to the
/// joint-to-target axis (within [`IK_DEGENERATE_SINE`]) skips the plane rotation. A target
/// closer than `√(|offset|²)` but not closer than the ray is reached by the ray's backward
/// extension (as in ozz).
pub fn aim_ik<F: Float>(ik: &AimIk<F>) -> AimIkSolution<F> {
    let none = AimIkSolution { correction: Quat::identity(), reached: false };
    let finite = finite3(ik.target)
        && finite3(ik.forward)
        && finite3(ik.offset)
        && finite3(ik.up)
        && finite3(ik.pole_vector)
        && ik.twist_angle.is_finite()
        && !ik.weight.is_nan()
        && finite_mat(&ik.joint);
    if !finite || !invertible(&ik.joint) {
        return none;
    }
    let weight = clamp_weight(ik.weight);
    let inv = affine_inverse(&ik.joint);
    let t = transform_point3(&inv, ik.target);
    let r2 = t.dot(t);
    let a = ik.forward.dot(ik.offset);
    let h2 = ik.offset.dot(ik.offset) - a * a;
    if h2 > r2 || r2 == F::ZERO {
        return none;
    }
    let aimed = ik.offset + ik.forward * ((r2 - h2).sqrt() - a);
    let arc = quat_from_vectors(aimed, t);
    let up = arc.rotate_vec3(ik.up);
    let pole = transform_direction3(&inv, ik.pole_vector);
    let angle = if nearly_parallel(pole, t) || nearly_parallel(up, t) {
        F::ZERO
    } else {
        plane_angle(up.cross(t), pole.cross(t), t)
    };
    let plane = Quat::from_axis_angle(t, angle);
    let twist = Quat::from_axis_angle(t, ik.twist_angle);
    let correction = weighted(twist * plane * arc, weight);
    if !finite_quat(correction) {
        return none;
    }
    AimIkSolution { correction, reached: true }
}
