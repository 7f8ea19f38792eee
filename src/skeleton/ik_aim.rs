//! Aim IK in the manner of ozz-animation's `IKAimJob`: the local correction that turns a
//! joint so that a forward direction (from an offset point) aims at a target, with an up
//! direction kept towards a pole vector. One joint ([`AimIkJob`]) or many with SIMD lanes
//! across joints ([`CrowdAimIkJob`]), one generic body for both.

use super::ik_two_bone::{
    Frame, add, all_finite, clamp_weight, dot, finite_or, from_vectors, identity, load,
    nearly_parallel, plane_angle, scale, select4, splat3, store, store_flags, unit_or, weighted,
};
use crate::dispatch::Kernel;
use crate::kernels::algebra::{cross, quat_mul, rotate};
use crate::lanes::math::sin_cos;
use crate::lanes::{Precision, Simd, Vector};
use crate::soa::{Affines, QuatsMut, Vec3s, expect_len};
use crate::{Error, Kernels};

/// The parameters every joint of a job shares, checked and prepared once.
#[derive(Clone, Copy, Debug)]
struct Shared {
    forward: [f32; 3],
    offset: [f32; 3],
    up: [f32; 3],
    twist_angle: f32,
    /// `forward · offset`.
    along: f32,
    /// `|offset|² − along²`: the squared distance from the joint to the aim ray.
    across_sq: f32,
}

fn finite3_or(v: [f32; 3], what: &'static str) -> Result<[f32; 3], Error> {
    for x in v {
        finite_or(x, what)?;
    }
    Ok(v)
}

fn shared(
    forward: [f32; 3],
    offset: [f32; 3],
    up: [f32; 3],
    twist_angle: f32,
    weight: f32,
) -> Result<Shared, Error> {
    let forward = unit_or(forward, "aim IK forward must be finite and not zero")?;
    let offset = finite3_or(offset, "aim IK offset must be finite")?;
    let up = finite3_or(up, "aim IK up must be finite")?;
    let twist_angle = finite_or(twist_angle, "aim IK twist_angle must be finite")?;
    finite_or(weight, "aim IK weight must be finite")?;
    let along = forward[0] * offset[0] + forward[1] * offset[1] + forward[2] * offset[2];
    let across_sq =
        offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2] - along * along;
    Ok(Shared { forward, offset, up, twist_angle, along, across_sq })
}

/// One lane-vector's worth of joints: `(correction, reached)`.
#[inline(always)]
fn solve<V: Vector>(
    sh: &Shared,
    target: [V; 3],
    pole: [V; 3],
    joint: [V; 12],
    weight: V,
) -> ([V; 4], V::Mask) {
    let z = weight.splat_like(0.0);
    let one = z.splat_like(1.0);
    let half = z.splat_like(0.5);
    let inputs_finite =
        all_finite(z, &[target[0], target[1], target[2], pole[0], pole[1], pole[2]])
            & all_finite(z, &joint);
    let j = Frame::new(joint);
    let t = j.point_to_joint(target);
    let r2 = dot(t, t);
    let r = r2.sqrt();

    // The point of the aim ray at the target's distance from the joint.
    let across_sq = z.splat_like(sh.across_sq);
    let reachable = !r2.lt(across_sq) & z.lt(r2);
    let s = (r2 - across_sq).sqrt() - z.splat_like(sh.along);
    let forward = splat3(z, sh.forward);
    let offset = splat3(z, sh.offset);
    let aimed = add(offset, scale(forward, s));

    // The shortest arc onto the target, then the rotation about the target axis that puts
    // up into the pole's plane, plus the twist.
    let arc = from_vectors(aimed, t);
    let up = rotate(arc, splat3(z, sh.up));
    let pole_js = j.to_joint(pole);
    let wanted = cross(pole_js, t);
    let now = cross(up, t);
    let degenerate = nearly_parallel(pole_js, t, wanted) | nearly_parallel(up, t, now);
    let angle = V::select(degenerate, z, plane_angle(now, wanted, t, r));
    let (sp, cp) = sin_cos((angle + z.splat_like(sh.twist_angle)) * half);
    let k = sp / r;
    let q_plane = [t[0] * k, t[1] * k, t[2] * k, cp];
    let q = select4(reachable, quat_mul(q_plane, arc), identity(z));

    let w = clamp_weight(weight);
    let q = weighted(q, w, one.le(w));
    let ok = inputs_finite & j.invertible & all_finite(z, &q);
    (select4(ok, q, identity(z)), reachable & ok)
}

/// What an aim IK solve returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AimIkOutput {
    /// The joint's correction `[x, y, z, w]`, in its local space: multiply it into the
    /// joint's local rotation on the right, `r' = r · c`.
    pub joint_correction: [f32; 4],
    /// True if the aim ray can pass through the target: the target is not at the joint
    /// and not closer to it than the aim ray passes (`|offset|² − (forward·offset)²`).
    /// As in ozz, the weight plays no part.
    pub reached: bool,
}

/// Aim IK for one joint: the local correction that turns the joint so that the ray from
/// `offset` along `forward` (both in joint space) passes through `target`, and `up` (joint
/// space) lies in the plane of the joint-to-target direction and `pole_vector`, on the
/// pole's side — as ozz-animation's `IKAimJob` computes it (see
/// [`reference::aim_ik`](crate::reference::aim_ik) for the steps).
///
/// # Conventions
/// As [`TwoBoneIkJob`](super::TwoBoneIkJob): the joint matrix is a model-space 3×4 affine
/// in the [`Affines`] order; the correction is `[x, y, z, w]` with `w ≥ 0`, in the joint's
/// local space (`r' = r · c`); scale must be uniform. With a zero offset the forward axis
/// itself points at the target. `forward` is normalised here (ozz requires it unit); a
/// weight below 1 slerps from the identity (ozz nlerps).
///
/// # Numbers
/// - A target closer to the joint than the aim ray passes, or at the joint: the identity,
///   `reached = false`. A target inside `|offset|` but beyond the ray's closest approach is
///   aimed at by the ray's backward extension (ozz's behaviour).
/// - A pole vector or a turned up vector within 1e-6 rad of the joint-to-target axis skips
///   the plane rotation (only the twist is applied).
/// - `weight` is clamped to `[0, 1]`; weight 0 gives the identity.
/// - A non-finite target, pole vector or matrix entry, a joint matrix with zero or
///   overflowing determinant, a squared length that overflows `f32` (coordinates beyond
///   about 1e19 in the joint's space), or a non-finite result gives the identity and
///   `reached = false`.
/// - Error bounds against the f64 reference ([`reference::aim_ik`](crate::reference::aim_ik)
///   on the same f32 inputs), asserted by `tests/skeleton_ik.rs` over 3 000 random joints
///   (rotations, translations, uniform scales, offsets, up vectors, twists, weights) plus
///   a proptest, for poles at least 0.05 rad off the joint-to-target axis: after the
///   correction the aim ray passes the target within 1e-5 of the target's distance
///   (measured 6.1e-7) and `up` is within 1e-5 (a sine) of the pole's plane (measured
///   1.1e-6); the correction is within 2e-5 per component, sign-blind (measured 8.1e-7),
///   where the turned up vector is at least 0.05 rad off the target axis (and, for weights
///   below 1, the full correction not within 2e-3 rad of a half turn).
///
/// # Errors (from [`validate`](Self::validate))
/// - [`Error::InvalidArgument`] if `forward` is zero or not finite, or `offset`, `up`,
///   `twist_angle` or `weight` is not finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AimIkJob {
    /// The point to aim at, in model space.
    pub target: [f32; 3],
    /// The joint-space direction that should point at the target (default `+x`).
    pub forward: [f32; 3],
    /// The joint-space point the forward ray starts from (default the joint itself).
    pub offset: [f32; 3],
    /// The joint-space direction kept towards the pole vector (default `+y`).
    pub up: [f32; 3],
    /// The model-space direction `up` is turned towards (default `+y`).
    pub pole_vector: [f32; 3],
    /// Rotation (radians) about the joint-to-target axis (default 0).
    pub twist_angle: f32,
    /// Weight of the correction in `[0, 1]` (clamped; default 1).
    pub weight: f32,
    /// Model matrix of the joint.
    pub joint: [f32; 12],
}

impl AimIkJob {
    /// A job with ozz's defaults: forward `+x`, no offset, up `+y`, pole `+y`, no twist,
    /// weight 1.
    pub fn new(joint: [f32; 12], target: [f32; 3]) -> Self {
        AimIkJob {
            target,
            forward: [1.0, 0.0, 0.0],
            offset: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            pole_vector: [0.0, 1.0, 0.0],
            twist_angle: 0.0,
            weight: 1.0,
            joint,
        }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        shared(self.forward, self.offset, self.up, self.twist_angle, self.weight).map(|_| ())
    }

    /// Validates, then solves (the scalar body of [`CrowdAimIkJob`], deterministic: the
    /// same bits as the crowd job gives this joint on any backend).
    pub fn run(&self) -> Result<AimIkOutput, Error> {
        let sh = shared(self.forward, self.offset, self.up, self.twist_angle, self.weight)?;
        let (q, reached) =
            solve::<f32>(&sh, self.target, self.pole_vector, self.joint, self.weight);
        Ok(AimIkOutput { joint_correction: q, reached })
    }
}

/// Aim IK for many joints at once, SIMD lanes across joints: element `i` of every
/// per-joint stream is joint `i` (for a crowd, character `i`'s head).
///
/// Each joint is solved exactly as [`AimIkJob`] solves it (same conventions, numbers and
/// bounds; the same bits on every backend, in both modes). The per-joint weight is
/// `weight · weights[i]` when `weights` is given; the pole vector is `pole_vectors[i]` when
/// given, else `pole_vector`.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `joints`, `pole_vectors`, `weights`, `corrections` or
///   `reached` does not have one element per target (named in that order);
/// - [`Error::InvalidArgument`] if `forward` is zero or not finite, or `offset`, `up`,
///   `twist_angle` or `weight` is not finite.
#[derive(Debug)]
pub struct CrowdAimIkJob<'a> {
    /// Model matrices of the aimed joints, one per target.
    pub joints: Affines<'a>,
    /// Targets in model space; their number is the number of joints.
    pub targets: Vec3s<'a>,
    /// The pole vector of every joint, unless `pole_vectors` is given (default `+y`).
    pub pole_vector: [f32; 3],
    /// Optional per-joint pole vectors.
    pub pole_vectors: Option<Vec3s<'a>>,
    /// Joint-space forward direction (default `+x`).
    pub forward: [f32; 3],
    /// Joint-space offset of the aim ray's origin (default zero).
    pub offset: [f32; 3],
    /// Joint-space up direction (default `+y`).
    pub up: [f32; 3],
    /// Twist about the joint-to-target axis (default 0).
    pub twist_angle: f32,
    /// Weight of every joint (default 1), times `weights[i]` if given; clamped to
    /// `[0, 1]`, a product not > 0 (NaN too) counts as 0.
    pub weight: f32,
    /// Optional per-joint weights.
    pub weights: Option<&'a [f32]>,
    /// Output: the corrections.
    pub corrections: QuatsMut<'a>,
    /// Optional output: whether each target can be aimed at.
    pub reached: Option<&'a mut [bool]>,
}

impl<'a> CrowdAimIkJob<'a> {
    /// A job with ozz's defaults (see [`AimIkJob::new`]).
    pub fn new(joints: Affines<'a>, targets: Vec3s<'a>, corrections: QuatsMut<'a>) -> Self {
        CrowdAimIkJob {
            joints,
            targets,
            pole_vector: [0.0, 1.0, 0.0],
            pole_vectors: None,
            forward: [1.0, 0.0, 0.0],
            offset: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            twist_angle: 0.0,
            weight: 1.0,
            weights: None,
            corrections,
            reached: None,
        }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.targets.len();
        expect_len("joints", n, self.joints.len())?;
        if let Some(p) = &self.pole_vectors {
            expect_len("pole_vectors", n, p.len())?;
        }
        if let Some(w) = self.weights {
            expect_len("weights", n, w.len())?;
        }
        expect_len("corrections", n, self.corrections.len())?;
        if let Some(r) = &self.reached {
            expect_len("reached", n, r.len())?;
        }
        shared(self.forward, self.offset, self.up, self.twist_angle, self.weight).map(|_| ())
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        let sh = shared(self.forward, self.offset, self.up, self.twist_angle, self.weight)?;
        kernels.run(Crowd { sh, job: self });
        Ok(())
    }
}

struct Crowd<'a> {
    sh: Shared,
    job: CrowdAimIkJob<'a>,
}

impl Kernel for Crowd<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let Crowd { sh, job } = self;
        let CrowdAimIkJob {
            joints,
            targets,
            pole_vector,
            pole_vectors,
            weight,
            weights,
            mut corrections,
            mut reached,
            ..
        } = job;
        let n = targets.len();
        let mut i = 0;
        while i < n {
            let end = if n - i > S::LANES { i + S::LANES } else { n };
            let mut joint = [s.splat(0.0); 12];
            for (v, x) in joint.iter_mut().zip(joints.c.iter()) {
                *v = load(s, x, i, end);
            }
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
            let (q, r) = solve(&sh, target, pole, joint, w);
            for (o, v) in corrections.c.iter_mut().zip(q) {
                store(s, v, o, i, end);
            }
            store_flags(r, reached.as_deref_mut(), i, end);
            i = end;
        }
    }
}
