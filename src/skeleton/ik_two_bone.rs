//! Two-bone IK in the manner of ozz-animation's `IKTwoBoneJob`: local corrections of the
//! start and mid joints of a three-joint chain (shoulder, elbow, wrist; hip, knee, ankle)
//! that bring the end joint to a target. One chain ([`TwoBoneIkJob`]) or many with SIMD
//! lanes across chains ([`CrowdTwoBoneIkJob`]); both run the same generic body, so a chain's
//! result is the same bits either way (deterministic mode) on every backend.
//!
//! The lane helpers here (joint frames, the shortest arc, the plane angle, the weighting)
//! are shared with the aim job.

use crate::dispatch::Kernel;
use crate::kernels::algebra::{cross, quat_mul, rotate};
use crate::lanes::math::{atan2, sin_cos};
use crate::lanes::{Mask, Precision, Simd, Vector};
use crate::soa::{Affines, QuatsMut, Vec3s, expect_len};
use crate::{Error, Kernels};

/// The sine below which a plane defined by two nearly parallel vectors is treated as
/// undefined (the plane rotation is skipped), as in the reference
/// ([`IK_DEGENERATE_SINE`](crate::reference::IK_DEGENERATE_SINE)).
const DEGENERATE_SINE_SQ: f32 = 1e-12;

/// A unit vector for a finite, nonzero `v` (scaled by its largest component first, so any
/// finite magnitude works), or the error naming `what`.
pub(super) fn unit_or(v: [f32; 3], what: &'static str) -> Result<[f32; 3], Error> {
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if !(v.iter().all(|x| x.is_finite()) && m > 0.0) {
        return Err(Error::InvalidArgument { what });
    }
    let s = [v[0] / m, v[1] / m, v[2] / m];
    let l = Vector::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    Ok([s[0] / l, s[1] / l, s[2] / l])
}

/// `Ok(x)` for a finite `x`, else the error naming `what`.
pub(super) fn finite_or(x: f32, what: &'static str) -> Result<f32, Error> {
    if x.is_finite() { Ok(x) } else { Err(Error::InvalidArgument { what }) }
}

#[inline(always)]
pub(super) fn splat3<V: Vector>(z: V, a: [f32; 3]) -> [V; 3] {
    [z.splat_like(a[0]), z.splat_like(a[1]), z.splat_like(a[2])]
}

#[inline(always)]
pub(super) fn dot<V: Vector>(a: [V; 3], b: [V; 3]) -> V {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub(super) fn add<V: Vector>(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
pub(super) fn sub<V: Vector>(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub(super) fn scale<V: Vector>(a: [V; 3], s: V) -> [V; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
pub(super) fn select3<V: Vector>(m: V::Mask, a: [V; 3], b: [V; 3]) -> [V; 3] {
    [V::select(m, a[0], b[0]), V::select(m, a[1], b[1]), V::select(m, a[2], b[2])]
}

#[inline(always)]
pub(super) fn select4<V: Vector>(m: V::Mask, a: [V; 4], b: [V; 4]) -> [V; 4] {
    [
        V::select(m, a[0], b[0]),
        V::select(m, a[1], b[1]),
        V::select(m, a[2], b[2]),
        V::select(m, a[3], b[3]),
    ]
}

#[inline(always)]
pub(super) fn identity<V: Vector>(z: V) -> [V; 4] {
    [z, z, z, z.splat_like(1.0)]
}

/// Lanes where every value of `xs` is finite: `Σ (x − x)` is exactly 0 then, NaN
/// otherwise. `z` is a zero vector.
#[inline(always)]
#[allow(clippy::eq_op)] // `x − x` is the point: 0 or NaN.
pub(super) fn all_finite<V: Vector>(z: V, xs: &[V]) -> V::Mask {
    let mut acc = z;
    for x in xs {
        acc = acc + (*x - *x);
    }
    acc.eq(z)
}

/// `|a × b|² ≤ s² |a|² |b|²` (nearly parallel, or either zero) for the precomputed `c = a × b`.
#[inline(always)]
pub(super) fn nearly_parallel<V: Vector>(a: [V; 3], b: [V; 3], c: [V; 3]) -> V::Mask {
    let s = a[0].splat_like(DEGENERATE_SINE_SQ);
    dot(c, c).le(s * dot(a, a) * dot(b, b))
}

/// The shortest-arc rotation `[x, y, z, w]` taking the direction of `u` onto that of `v`,
/// in the half-angle form that stays accurate up to opposite vectors: with unit `û`, `v̂`,
/// `w = |û + v̂|/2 = cos(θ/2)`, `s = |û − v̂|/2 = sin(θ/2)`, axis the part of `û × v̂`
/// perpendicular to `û`, normalised (for exactly parallel or opposite vectors, a vector
/// perpendicular to `û`). The identity if either vector is zero (or so short that its
/// squared length underflows); NaN if a squared length overflows or is NaN.
#[inline(always)]
pub(super) fn from_vectors<V: Vector>(u: [V; 3], v: [V; 3]) -> [V; 4] {
    let z = u[0].splat_like(0.0);
    let one = z.splat_like(1.0);
    let (uu, vv) = (dot(u, u), dot(v, v));
    let un = scale(u, one / uu.sqrt());
    let vn = scale(v, one / vv.sqrt());
    let c = cross(un, vn);
    let p = sub(c, scale(un, dot(c, un)));
    let tiny = dot(p, p).le(z.splat_like(1e-30));
    let small_z = un[2].abs().lt(z.splat_like(0.9));
    let fallback = [
        V::select(small_z, -un[1], z),
        V::select(small_z, un[0], -un[2]),
        V::select(small_z, z, un[1]),
    ];
    let p = select3(tiny, fallback, p);
    let k = one / dot(p, p).sqrt();
    let sum = add(un, vn);
    let dif = sub(un, vn);
    let w = dot(sum, sum).sqrt();
    let s = dot(dif, dif).sqrt();
    let n = one / (w * w + s * s).sqrt();
    let (w, s) = (w * n, s * n * k);
    let q = [p[0] * s, p[1] * s, p[2] * s, w];
    let inf = z.splat_like(f32::INFINITY);
    let nan = z.splat_like(f32::NAN);
    let q = select4(uu.lt(inf) & vv.lt(inf), q, [nan; 4]);
    select4(uu.eq(z) | vv.eq(z), identity(z), q)
}

/// The signed angle about `axis` (of length `len`) that turns `from`'s part perpendicular
/// to `axis` onto `to`, which must be perpendicular to `axis`:
/// `atan2(axis·(from × to), (from·to)·len)`; both arguments scale alike, so nothing needs
/// normalising. `+0` is added to the second argument so that exact zeros give 0, not ±π.
#[inline(always)]
pub(super) fn plane_angle<V: Vector>(from: [V; 3], to: [V; 3], axis: [V; 3], len: V) -> V {
    let y = dot(cross(from, to), axis);
    let x = dot(from, to) * len;
    atan2(y, x + len.splat_like(0.0))
}

/// The weight limited to `[0, 1]`, anything not > 0 (NaN too) as 0.
#[inline(always)]
pub(super) fn clamp_weight<V: Vector>(w: V) -> V {
    let z = w.splat_like(0.0);
    V::select(z.lt(w), w.min(w.splat_like(1.0)), z)
}

/// `q` flipped to `w ≥ 0`; where `full` is not set, `slerp(1, q, weight)`: the rotation by
/// `weight` times `q`'s angle about its axis, `(sin(k·α)·v/|v|, cos(k·α))` with
/// `α = atan2(|v|, w)` the half angle. (Skipped when every lane is full: the same values.)
#[inline(always)]
pub(super) fn weighted<V: Vector>(q: [V; 4], weight: V, full: V::Mask) -> [V; 4] {
    let z = weight.splat_like(0.0);
    let q = [q[0].flip_sign(q[3]), q[1].flip_sign(q[3]), q[2].flip_sign(q[3]), q[3].abs()];
    if !(!full).any() {
        return q;
    }
    let vl = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
    let half = atan2(vl, q[3]);
    let (s, c) = sin_cos(half * weight);
    let k = V::select(z.lt(vl), s / vl, z);
    select4(full, q, [q[0] * k, q[1] * k, q[2] * k, c])
}

/// A joint's model matrix and the inverse of its linear part (as rows), for moving points
/// and directions between model and joint space.
pub(super) struct Frame<V: Vector> {
    /// Columns of the linear part `A`.
    cols: [[V; 3]; 3],
    /// Rows of `A⁻¹` (cofactors over the determinant).
    rows: [[V; 3]; 3],
    /// The translation: the joint's model-space position.
    pub(super) origin: [V; 3],
    /// Lanes where `0 < |det A| < ∞`.
    pub(super) invertible: V::Mask,
}

impl<V: Vector> Frame<V> {
    /// From a 3×4 affine in the [`Affines`] order.
    #[inline(always)]
    pub(super) fn new(m: [V; 12]) -> Self {
        let [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz] = m;
        let (a0, a1, a2) = ([m00, m10, m20], [m01, m11, m21], [m02, m12, m22]);
        let c0 = cross(a1, a2);
        let c1 = cross(a2, a0);
        let c2 = cross(a0, a1);
        let det = dot(a0, c0);
        let z = m00.splat_like(0.0);
        let inv = z.splat_like(1.0) / det;
        let ad = det.abs();
        let invertible = z.lt(ad) & ad.lt(z.splat_like(f32::INFINITY));
        Frame {
            cols: [a0, a1, a2],
            rows: [scale(c0, inv), scale(c1, inv), scale(c2, inv)],
            origin: [tx, ty, tz],
            invertible,
        }
    }

    /// `A⁻¹ v`: a model-space direction in joint space.
    #[inline(always)]
    pub(super) fn to_joint(&self, v: [V; 3]) -> [V; 3] {
        [dot(self.rows[0], v), dot(self.rows[1], v), dot(self.rows[2], v)]
    }

    /// `A⁻¹ (p − t)`: a model-space point in joint space.
    #[inline(always)]
    pub(super) fn point_to_joint(&self, p: [V; 3]) -> [V; 3] {
        self.to_joint(sub(p, self.origin))
    }

    /// `A v`: a joint-space direction in model space.
    #[inline(always)]
    pub(super) fn to_model(&self, v: [V; 3]) -> [V; 3] {
        let [a0, a1, a2] = self.cols;
        add(add(scale(a0, v[0]), scale(a1, v[1])), scale(a2, v[2]))
    }
}

/// The parameters every chain of a job shares, checked and prepared once.
#[derive(Clone, Copy, Debug)]
struct Shared {
    mid_axis: [f32; 3],
    soften: f32,
    twist_angle: f32,
}

/// One lane-vector's worth of chains: `(start correction, mid correction, reached)`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solve<V: Vector>(
    sh: &Shared,
    target: [V; 3],
    pole: [V; 3],
    start: [V; 12],
    mid: [V; 12],
    end: [V; 3],
    weight: V,
) -> ([V; 4], [V; 4], V::Mask) {
    let z = weight.splat_like(0.0);
    let one = z.splat_like(1.0);
    let half = z.splat_like(0.5);
    let axis = splat3(z, sh.mid_axis);
    let inputs_finite = all_finite(
        z,
        &[target[0], target[1], target[2], pole[0], pole[1], pole[2], end[0], end[1], end[2]],
    ) & all_finite(z, &start)
        & all_finite(z, &mid);
    let s = Frame::new(start);
    let m = Frame::new(mid);

    // The chain in start space (ss) and mid space (ms).
    let start_to_mid = sub(m.origin, s.origin);
    let mid_to_end = sub(end, m.origin);
    let start_mid_ms = m.to_joint(start_to_mid);
    let mid_end_ms = m.to_joint(mid_to_end);
    let start_mid_ss = s.to_joint(start_to_mid);
    let mid_end_ss = s.to_joint(mid_to_end);
    let start_end_ss = s.to_joint(sub(end, s.origin));
    let l1sq = dot(start_mid_ss, start_mid_ss);
    let l2sq = dot(mid_end_ss, mid_end_ss);
    let lesq = dot(start_end_ss, start_end_ss);
    let (l1, l2) = (l1sq.sqrt(), l2sq.sqrt());
    let target0 = s.point_to_joint(target);
    let dsq0 = dot(target0, target0);
    let d0 = dsq0.sqrt();

    // Softening, and reachability from the distance before it.
    let chain = l1 + l2;
    let da = chain * z.splat_like(sh.soften);
    let ds = chain - da;
    let far = da.lt(d0);
    let reached = !far & (l1 - l2).abs().lt(d0);
    let soft = far & z.lt(d0) & z.lt(ds);
    let three = z.splat_like(3.0);
    let r = three / ((d0 - da) / ds + three);
    let r2 = r * r;
    let d_soft = da + ds * (one - r2 * r2);
    let t = select3(soft, scale(target0, d_soft / d0), target0);
    let d = V::select(soft, d_soft, d0);
    let dsq = V::select(soft, d_soft * d_soft, dsq0);

    // The mid joint: the interior angle wanted minus the current one, about the mid axis.
    let two_l1_l2 = l1 * l2 + l1 * l2;
    let sum = l1sq + l2sq;
    let cos_wanted = ((sum - dsq) / two_l1_l2).min(one).max(-one);
    let cos_now = ((sum - lesq) / two_l1_l2).min(one).max(-one);
    // δ = φ_wanted − φ_now by one atan2 of the difference formula (δ may come out 2π
    // smaller: the same rotation), with sin φ = √((1 − cos φ)(1 + cos φ)) ≥ 0, and φ_now
    // negative when the chain bends against the mid axis.
    let backwards = dot(cross(start_mid_ms, axis), mid_end_ms).lt(z);
    let sin_wanted = ((one - cos_wanted) * (one + cos_wanted)).sqrt();
    let sin_now = ((one - cos_now) * (one + cos_now)).sqrt();
    let sin_now = V::select(backwards, -sin_now, sin_now);
    let delta = atan2(
        sin_wanted * cos_now - cos_wanted * sin_now,
        cos_wanted * cos_now + sin_wanted * sin_now,
    );
    let delta = V::select(z.lt(two_l1_l2), delta, z);
    let (sm, cm) = sin_cos(delta * half);
    let q_mid = [axis[0] * sm, axis[1] * sm, axis[2] * sm, cm];

    // The start joint: the shortest arc from the corrected end onto the target, then the
    // rotation about the target axis into the pole's plane, plus the twist.
    let mid_end_final = s.to_joint(m.to_model(rotate(q_mid, mid_end_ms)));
    let arc = from_vectors(add(start_mid_ss, mid_end_final), t);
    let normal = rotate(arc, s.to_joint(m.to_model(axis)));
    let pole_ss = s.to_joint(pole);
    let wanted = cross(t, pole_ss);
    let degenerate =
        nearly_parallel(t, pole_ss, wanted) | nearly_parallel(normal, t, cross(normal, t));
    let angle = V::select(degenerate, z, plane_angle(normal, wanted, t, d));
    let (sp, cp) = sin_cos((angle + z.splat_like(sh.twist_angle)) * half);
    let k = sp / d;
    let q_plane = [t[0] * k, t[1] * k, t[2] * k, cp];
    let q_start = select4(z.lt(dsq), quat_mul(q_plane, arc), identity(z));

    // Weighting, then the guard: anything not finite gives the identity.
    let w = clamp_weight(weight);
    let full = one.le(w);
    let q_start = weighted(q_start, w, full);
    let q_mid = weighted(q_mid, w, full);
    let ok = inputs_finite
        & s.invertible
        & m.invertible
        & all_finite(
            z,
            &[
                q_start[0], q_start[1], q_start[2], q_start[3], q_mid[0], q_mid[1], q_mid[2],
                q_mid[3],
            ],
        );
    (select4(ok, q_start, identity(z)), select4(ok, q_mid, identity(z)), reached & full & ok)
}

fn shared(mid_axis: [f32; 3], soften: f32, twist_angle: f32, weight: f32) -> Result<Shared, Error> {
    let mid_axis = unit_or(mid_axis, "two-bone IK mid_axis must be finite and not zero")?;
    let soften = finite_or(soften, "two-bone IK soften must be finite")?;
    let twist_angle = finite_or(twist_angle, "two-bone IK twist_angle must be finite")?;
    finite_or(weight, "two-bone IK weight must be finite")?;
    Ok(Shared { mid_axis, soften: soften.clamp(0.0, 1.0), twist_angle })
}

/// What a two-bone IK solve returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneIkOutput {
    /// The start joint's correction `[x, y, z, w]`, in its local space: multiply it into
    /// the joint's local rotation on the right, `r' = r · c`.
    pub start_joint_correction: [f32; 4],
    /// The mid joint's correction, likewise.
    pub mid_joint_correction: [f32; 4],
    /// True if the target is reached: weight ≥ 1, and the target no farther from the start
    /// joint than `soften · (l₁ + l₂)` and farther than `|l₁ − l₂|` (bone lengths `lᵢ`).
    pub reached: bool,
}

/// Two-bone IK for one chain: the local corrections of the start and mid joints that bring
/// the end joint to `target`, as ozz-animation's `IKTwoBoneJob` computes them (see
/// [`reference::two_bone_ik`](crate::reference::two_bone_ik) for the steps: softening, the
/// mid angle by the law of cosines, the shortest arc onto the target, the rotation into the
/// pole's plane, the twist, the weight).
///
/// # Conventions
/// Joint matrices are model-space 3×4 affines in the [`Affines`] order
/// (`[m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz]`), as
/// [`LocalToModelJob`](super::LocalToModelJob) writes them. Quaternions are `[x, y, z, w]`.
/// The corrections are in each joint's local space and returned with `w ≥ 0`: set
/// `r_start' = r_start · start_joint_correction` and `r_mid' = r_mid · mid_joint_correction`
/// in the local poses and recompute the models. The three joints need not be direct
/// parent and child (joints between them stay as they are); scale must be uniform (as in
/// ozz). `mid_axis` is the mid joint's bending axis in its local space: a positive rotation
/// about it opens the angle between the bones, so it should be perpendicular to both, e.g.
/// `normalize((start − mid) × (end − mid))` in mid-joint space. The solved chain lies in
/// the plane through the start joint spanned by the start-to-target direction and
/// `pole_vector`, with the mid joint on the pole's side.
///
/// Differences from ozz: `mid_axis` is normalised here (ozz requires it unit);
/// weights below 1 slerp from the identity (ozz nlerps), so weight ½ gives exactly half the
/// angle; the degenerate cases below have defined results.
///
/// # Numbers
/// - Unreachable targets: fully extended towards the target (farther than `l₁ + l₂`) or
///   fully folded (closer than `|l₁ − l₂|`), `reached = false`. With `soften < 1` the
///   target is pulled in smoothly beyond `soften·(l₁ + l₂)` and `reached = false` there.
/// - `weight` is clamped to `[0, 1]`; weight 0 gives the identity (exactly), weight below
///   1 never reports `reached`.
/// - A zero-length bone gives no mid correction; a target at the start joint no start
///   correction; a pole vector (or a corrected mid axis) within 1e-6 rad of the
///   start-to-target axis skips the plane rotation (only the twist is applied) — the
///   chain's plane is then whatever the shortest arc leaves, as ozz warns.
/// - A non-finite target, pole vector or matrix entry, a start or mid matrix with zero or
///   overflowing determinant, a squared length that overflows `f32` (coordinates beyond
///   about 1e19 in a joint's space), or a non-finite result gives the identity corrections
///   and `reached = false`: the result is always a finite unit quaternion.
/// - Error bounds against the f64 reference
///   ([`reference::two_bone_ik`](crate::reference::two_bone_ik) on the same f32 inputs),
///   asserted by `tests/skeleton_ik.rs` over 3 000 random chains (random rotations,
///   translations, uniform scales, bend directions, targets up to 1.4 chain lengths,
///   twists, soften and weight) plus a proptest:
///   - where the end joint lands after the corrections are applied: within 1e-5 of the
///     chain length `l₁ + l₂` of where the reference puts it with weight 1, for every chain
///     whose pole is at least 0.05 rad off the start-to-target axis; with a weight below 1
///     within `1e-5 + 3e-6 / sin θ` of it, `θ` the solved interior angle at the mid joint
///     (near a fold or a straight chain the mid angle's acos is ill conditioned and a
///     partial weight does not let the start correction compensate; measured: the error
///     times `sin θ` ≤ 2.1e-6 over 300 000 random chains); a reachable target is reached within
///     1e-5 of the chain length (measured 8.9e-7; 6.3e-7 on the legs of the glTF
///     characters through the f32 local-to-model job), with the mid joint within 1e-5 of
///     the pole's plane (measured 9.5e-7);
///   - the corrections themselves: ≤ 2e-5 per component, sign-blind (measured 2.9e-6),
///     where they are well conditioned: the solved interior angle at the mid joint at
///     least asin 0.05 from straight and folded (or the target 2% of the chain beyond
///     reach, without softening, and with weight 1), the solved start-to-end distance at
///     least 0.1 of the chain, and for weights below 1 the full correction not within 2e-3
///     rad of a half turn (measured 7.7e-6 over 187 000 such chains of 300 000). Outside those the corrections are ill conditioned in any precision (the mid
///     joint's position near full extension depends on the target distance like a square
///     root), but the end joint still lands on the target as above.
/// - The fast mode computes the same bits (nothing here uses FMA or estimates).
///
/// # Errors (from [`validate`](Self::validate))
/// - [`Error::InvalidArgument`] if `mid_axis` is zero or not finite, or `soften`,
///   `twist_angle` or `weight` is not finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneIkJob {
    /// Where the end joint should go, in model space.
    pub target: [f32; 3],
    /// Model-space direction the mid joint should point towards (default `+y`).
    pub pole_vector: [f32; 3],
    /// The mid joint's bending axis in its local space (default `+z`).
    pub mid_axis: [f32; 3],
    /// Rotation (radians) of the solved chain about the start-to-target axis (default 0).
    pub twist_angle: f32,
    /// Softening ratio in `[0, 1]` (clamped; default 1: no softening).
    pub soften: f32,
    /// Weight of the correction in `[0, 1]` (clamped; default 1).
    pub weight: f32,
    /// Model matrix of the start joint.
    pub start_joint: [f32; 12],
    /// Model matrix of the mid joint.
    pub mid_joint: [f32; 12],
    /// Model matrix of the end joint; only its translation is read.
    pub end_joint: [f32; 12],
}

impl TwoBoneIkJob {
    /// A job with ozz's defaults: pole `+y`, mid axis `+z`, no twist, no softening,
    /// weight 1.
    pub fn new(
        start_joint: [f32; 12],
        mid_joint: [f32; 12],
        end_joint: [f32; 12],
        target: [f32; 3],
    ) -> Self {
        TwoBoneIkJob {
            target,
            pole_vector: [0.0, 1.0, 0.0],
            mid_axis: [0.0, 0.0, 1.0],
            twist_angle: 0.0,
            soften: 1.0,
            weight: 1.0,
            start_joint,
            mid_joint,
            end_joint,
        }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        shared(self.mid_axis, self.soften, self.twist_angle, self.weight).map(|_| ())
    }

    /// Validates, then solves (the scalar body of [`CrowdTwoBoneIkJob`], deterministic:
    /// the same bits as the crowd job gives this chain on any backend).
    pub fn run(&self) -> Result<TwoBoneIkOutput, Error> {
        let sh = shared(self.mid_axis, self.soften, self.twist_angle, self.weight)?;
        let e = self.end_joint;
        let (start, mid, reached) = solve::<f32>(
            &sh,
            self.target,
            self.pole_vector,
            self.start_joint,
            self.mid_joint,
            [e[9], e[10], e[11]],
            self.weight,
        );
        Ok(TwoBoneIkOutput { start_joint_correction: start, mid_joint_correction: mid, reached })
    }
}

/// Two-bone IK for many chains at once, SIMD lanes across chains: element `i` of every
/// per-chain stream is chain `i` (for a crowd, character `i`'s arm or leg; the start, mid
/// and end blocks of a joint-major crowd model array, see
/// [`CrowdLocalToModelJob`](super::CrowdLocalToModelJob)).
///
/// Each chain is solved exactly as [`TwoBoneIkJob`] solves it (same conventions, numbers
/// and bounds; the same bits in the deterministic mode on every backend, and the fast mode
/// computes the same bits too — nothing here uses FMA or estimates). The per-chain weight
/// is `weight · weights[i]` when `weights` is given; the pole vector is `pole_vectors[i]`
/// when given, else `pole_vector` for every chain.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `start_joints`, `mid_joints`, `end_joints`,
///   `pole_vectors`, `weights`, `start_corrections`, `mid_corrections` or `reached` does
///   not have one element per target (named in that order);
/// - [`Error::InvalidArgument`] if `mid_axis` is zero or not finite, or `soften`,
///   `twist_angle` or `weight` is not finite.
#[derive(Debug)]
pub struct CrowdTwoBoneIkJob<'a> {
    /// Model matrices of the start joints, one per chain.
    pub start_joints: Affines<'a>,
    /// Model matrices of the mid joints.
    pub mid_joints: Affines<'a>,
    /// Model matrices of the end joints (only the translations are read).
    pub end_joints: Affines<'a>,
    /// Targets in model space; their number is the number of chains.
    pub targets: Vec3s<'a>,
    /// The pole vector of every chain, unless `pole_vectors` is given (default `+y`).
    pub pole_vector: [f32; 3],
    /// Optional per-chain pole vectors.
    pub pole_vectors: Option<Vec3s<'a>>,
    /// The mid joints' bending axis in their local space (default `+z`).
    pub mid_axis: [f32; 3],
    /// Twist about the start-to-target axis (default 0).
    pub twist_angle: f32,
    /// Softening ratio (clamped to `[0, 1]`; default 1).
    pub soften: f32,
    /// Weight of every chain (default 1), times `weights[i]` if given; clamped to
    /// `[0, 1]`, a product not > 0 (NaN too) counts as 0.
    pub weight: f32,
    /// Optional per-chain weights.
    pub weights: Option<&'a [f32]>,
    /// Output: the start joints' corrections.
    pub start_corrections: QuatsMut<'a>,
    /// Output: the mid joints' corrections.
    pub mid_corrections: QuatsMut<'a>,
    /// Optional output: whether each chain reached its target.
    pub reached: Option<&'a mut [bool]>,
}

impl<'a> CrowdTwoBoneIkJob<'a> {
    /// A job with ozz's defaults (see [`TwoBoneIkJob::new`]).
    pub fn new(
        start_joints: Affines<'a>,
        mid_joints: Affines<'a>,
        end_joints: Affines<'a>,
        targets: Vec3s<'a>,
        start_corrections: QuatsMut<'a>,
        mid_corrections: QuatsMut<'a>,
    ) -> Self {
        CrowdTwoBoneIkJob {
            start_joints,
            mid_joints,
            end_joints,
            targets,
            pole_vector: [0.0, 1.0, 0.0],
            pole_vectors: None,
            mid_axis: [0.0, 0.0, 1.0],
            twist_angle: 0.0,
            soften: 1.0,
            weight: 1.0,
            weights: None,
            start_corrections,
            mid_corrections,
            reached: None,
        }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.targets.len();
        expect_len("start_joints", n, self.start_joints.len())?;
        expect_len("mid_joints", n, self.mid_joints.len())?;
        expect_len("end_joints", n, self.end_joints.len())?;
        if let Some(p) = &self.pole_vectors {
            expect_len("pole_vectors", n, p.len())?;
        }
        if let Some(w) = self.weights {
            expect_len("weights", n, w.len())?;
        }
        expect_len("start_corrections", n, self.start_corrections.len())?;
        expect_len("mid_corrections", n, self.mid_corrections.len())?;
        if let Some(r) = &self.reached {
            expect_len("reached", n, r.len())?;
        }
        shared(self.mid_axis, self.soften, self.twist_angle, self.weight).map(|_| ())
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        let sh = shared(self.mid_axis, self.soften, self.twist_angle, self.weight)?;
        kernels.run(Crowd { sh, job: self });
        Ok(())
    }
}

struct Crowd<'a> {
    sh: Shared,
    job: CrowdTwoBoneIkJob<'a>,
}

/// Lanes `i..end` of a stream (zero-padded in a partial chunk).
#[inline(always)]
pub(super) fn load<S: Simd>(s: S, x: &[f32], i: usize, end: usize) -> S::V {
    let x = x.get(i..end).unwrap_or_default();
    if end - i == S::LANES { s.load(x) } else { s.load_partial(x) }
}

/// Writes lanes `i..end` of a stream.
#[inline(always)]
pub(super) fn store<S: Simd>(s: S, v: S::V, x: &mut [f32], i: usize, end: usize) {
    let x = x.get_mut(i..end).unwrap_or_default();
    if end - i == S::LANES { s.store(v, x) } else { s.store_partial(v, x) }
}

/// Writes the mask's lanes `0..end − i` to `flags[i..end]`, if there are flags.
#[inline(always)]
pub(super) fn store_flags<M: Mask>(m: M, flags: Option<&mut [bool]>, i: usize, end: usize) {
    if let Some(f) = flags {
        let bits = m.to_bits();
        for (k, f) in f.get_mut(i..end).unwrap_or_default().iter_mut().enumerate() {
            *f = bits >> k & 1 != 0;
        }
    }
}

impl Kernel for Crowd<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let Crowd { sh, job } = self;
        let CrowdTwoBoneIkJob {
            start_joints,
            mid_joints,
            end_joints,
            targets,
            pole_vector,
            pole_vectors,
            weight,
            weights,
            mut start_corrections,
            mut mid_corrections,
            mut reached,
            ..
        } = job;
        let n = targets.len();
        let mut i = 0;
        while i < n {
            let end = if n - i > S::LANES { i + S::LANES } else { n };
            let mut start = [s.splat(0.0); 12];
            let mut mid = [s.splat(0.0); 12];
            for (v, x) in start.iter_mut().zip(start_joints.c.iter()) {
                *v = load(s, x, i, end);
            }
            for (v, x) in mid.iter_mut().zip(mid_joints.c.iter()) {
                *v = load(s, x, i, end);
            }
            let [.., ex, ey, ez] = end_joints.c;
            let end_t = [load(s, ex, i, end), load(s, ey, i, end), load(s, ez, i, end)];
            let [tx, ty, tz] = targets.c;
            let target = [load(s, tx, i, end), load(s, ty, i, end), load(s, tz, i, end)];
            let pole = match &pole_vectors {
                Some(p) => {
                    let [px, py, pz] = p.c;
                    [load(s, px, i, end), load(s, py, i, end), load(s, pz, i, end)]
                }
                None => [s.splat(pole_vector[0]), s.splat(pole_vector[1]), s.splat(pole_vector[2])],
            };
            let w = match weights {
                Some(w) => s.splat(weight) * load(s, w, i, end),
                None => s.splat(weight),
            };
            let (qs, qm, r) = solve(&sh, target, pole, start, mid, end_t, w);
            for (o, v) in start_corrections.c.iter_mut().zip(qs) {
                store(s, v, o, i, end);
            }
            for (o, v) in mid_corrections.c.iter_mut().zip(qm) {
                store(s, v, o, i, end);
            }
            store_flags(r, reached.as_deref_mut(), i, end);
            i = end;
        }
    }
}
