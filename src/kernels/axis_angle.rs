//! Batched axis-angle and rotation-vector ↔ quaternion conversions.
//!
//! Conventions (DESIGN.md, and the reference path's `Quat::from_axis_angle`,
//! `Quat::to_axis_angle`, `rotvec_to_quat`, `quat_to_rotvec`): the rotation by `θ` about the
//! unit axis `u` is `cos(θ/2) + sin(θ/2)·u`; a quaternion's angle is `2·atan2(|v|, w)` and its
//! axis `v/|v|`, with axis `+x` for the zero rotation; a rotation vector is `θ·u`, and the
//! shortest one has `θ ∈ [0, π]`.
//!
//! Error bounds against the f64 reference, per component, deterministic / fast mode
//! (asserted by `tests/kernels_axis_angle.rs` over 10⁶ inputs per kernel and mode; measured
//! maxima in brackets, the fast ones from the SSE2/AVX2 estimates, AVX-512's being smaller):
//!
//! | operation                       | inputs                  | bound (measured) |
//! |---------------------------------|-------------------------|------------------|
//! | [`Kernels::axis_angle_to_quat`] | non-zero axis, −2·10⁵ ≤ θ ≤ 2·10⁵ | 3e-7 / 4e-7 (2.1e-7 / 3.0e-7) |
//! | [`Kernels::quat_to_axis_angle`] | non-zero `q`, axis      | 3e-7 / 4e-7 (1.5e-7 / 2.5e-7) |
//! | [`Kernels::quat_to_axis_angle`] | non-zero `q`, angle     | 5e-7 (3.8e-7) |
//! | [`Kernels::rotvec_to_quat`]     | ‖v‖ ≤ π                 | 3e-7 (1.8e-7 / 2.7e-7) |
//! | [`Kernels::rotvec_to_quat`]     | ‖v‖ ≤ 4π                | 1e-6 (6.4e-7) |
//! | [`Kernels::rotvec_to_quat`]     | any ‖v‖                 | 3e-7 + 8e-8·‖v‖ (slope 6.2e-8) |
//! | [`Kernels::quat_to_rotvec`]     | non-zero `q`            | 8e-7 / 1.2e-6 (6.0e-7 / 7.8e-7) |
//!
//! The growth of the rotation-vector → quaternion error with ‖v‖ is the rounding of
//! `θ = sqrt(x² + y² + z²)` in `f32` (up to 1.5e-7 relative), which moves `θ/2` by up to
//! 7.5e-8·θ; the reference computes `θ` in f64 from the same inputs. Axis-angle input has no
//! such term (the angle is given).
//!
//! Vectors whose squared length would underflow or overflow `f32` (shorter than about
//! 2⁻⁴⁰ or longer than about 2⁵⁰) are rescaled by a power of two first — a rare slow path
//! taken only by chunks that hold one, and bit-identical to the common path for every other
//! lane — so the axes of tiny and huge vectors are as accurate as those of ordinary ones.

use crate::dispatch::Kernel;
use crate::lanes::{self, Mask, Precision, Simd, Vector, math};
use crate::soa::{Quats, QuatsMut, Vec3s, Vec3sMut, expect_len};
use crate::{Error, Kernels};

/// Squared lengths below this (|v| < 2⁻⁴⁰) take the rescaling path: 2⁻⁸⁰.
const TINY: f32 = f32::from_bits((127 - 80) << 23);
/// Squared lengths above this (|v| > 2⁵⁰/√3) take the rescaling path: 2¹⁰⁰.
const HUGE: f32 = f32::from_bits((127 + 100) << 23);
/// The scale for tiny vectors, 2⁸⁹: the largest component `m` is then in `[2⁻⁶⁰, 2⁴⁹)`
/// (from `m ≥ 2⁻¹⁴⁹`, the smallest subnormal, and `m² ≤ |v|² < 2⁻⁸⁰`).
const SCALE_UP: f32 = f32::from_bits((127 + 89) << 23);
/// The scale for huge vectors, 2⁻⁸⁰: `m` is then in `(2⁻³¹, 2⁴⁸)`.
const SCALE_DOWN: f32 = f32::from_bits((127 - 80) << 23);

/// The lanes whose `|v|²` (`n2`) takes the rescaling path: below [`TINY`] (zero included)
/// and above [`HUGE`] (infinite included). NaN lanes never do.
#[inline(always)]
fn out_of_range<V: Vector>(n2: V) -> (V::Mask, V::Mask) {
    (n2.lt(n2.splat_like(TINY)), n2.splat_like(HUGE).lt(n2))
}

/// The rescaling path, taken only by chunks that hold an [`out_of_range`] lane: every
/// component times 2⁸⁹ where `tiny`, 2⁻⁸⁰ where `huge`, exactly 1 elsewhere, and `|v|²` of
/// the first three recomputed — NaN if one is infinite (still above [`HUGE`]), so that every
/// output that depends on the direction is NaN. Power-of-two scaling is exact: directions
/// and ratios are unchanged, and the other lanes give the same bits as without this path,
/// so no lane depends on its neighbours.
#[inline(always)]
fn rescaled<V: Vector, const N: usize>(c: [V; N], tiny: V::Mask, huge: V::Mask) -> ([V; N], V) {
    let k = |x: f32| c[0].splat_like(x);
    let s = V::select(tiny, k(SCALE_UP), V::select(huge, k(SCALE_DOWN), k(1.0)));
    let mut c = c;
    for e in c.iter_mut() {
        *e = *e * s;
    }
    let n2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    (c, V::select(k(HUGE).lt(n2), k(f32::NAN), n2))
}

/// The unit axis `v/|v|` and the angle `2·atan2(|v|, w)` in `[0, 2π]` of `q`.
///
/// `v = 0` (always on the rescaling path, as `|v|² = 0 < TINY`) becomes `v = (1, 0, 0)` and
/// `w = ±∞`, so that the common code gives the axis `+x` and the angle `2·atan2(1, ±∞)`
/// without a select on the common path. With `FULL_TURN`, `w = −∞` where `w`'s sign bit is
/// set (`−0` included), so that the angle is `2·atan2(0, w)`: 0 or 2π, as the reference's
/// `Quat::to_axis_angle`; without, `w = +∞` and the angle is 0 (for rotation vectors, whose
/// `w` was flipped to `≥ 0`). A NaN `w` is kept.
#[inline(always)]
fn polar<V: Vector, P: Precision, const FULL_TURN: bool>(q: [V; 4]) -> ([V; 3], V) {
    let [x, y, z, _] = q;
    let mut q = q;
    let mut n2 = x * x + y * y + z * z;
    let (tiny, huge) = out_of_range(n2);
    if (tiny | huge).any() {
        (q, n2) = rescaled(q, tiny, huge);
        let k = |x: f32| n2.splat_like(x);
        let zero = n2.eq(k(0.0));
        let w = q[3];
        let inf = if FULL_TURN { k(f32::INFINITY).flip_sign(w) } else { k(f32::INFINITY) };
        q[0] = V::select(zero, k(1.0), q[0]);
        q[3] = V::select(zero & w.eq(w), inf, w);
        n2 = V::select(zero, k(1.0), n2);
    }
    let [x, y, z, w] = q;
    let n = n2.sqrt();
    let inv = P::recip(n);
    let half = math::atan2(n, w);
    ([x * inv, y * inv, z * inv], half + half)
}

struct AxisAngleToQuat<'a> {
    axis: Vec3s<'a>,
    angle: &'a [f32],
    out: QuatsMut<'a>,
}

impl Kernel for AxisAngleToQuat<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [ax, ay, az] = self.axis.c;
        lanes::map(
            s,
            [ax, ay, az, self.angle],
            self.out.c,
            #[inline(always)]
            |[x, y, z, angle]| {
                let c = |v: f32| x.splat_like(v);
                let mut v = [x, y, z];
                let mut d = x * x + y * y + z * z;
                let mut angle = angle;
                let (tiny, huge) = out_of_range(d);
                if (tiny | huge).any() {
                    (v, d) = rescaled(v, tiny, huge);
                    // A zero axis: |v|² = 1 and angle 0, so that the common code below gives
                    // exactly (±0, ±0, ±0, 1), whatever the angle.
                    let zero = d.eq(c(0.0));
                    d = S::V::select(zero, c(1.0), d);
                    angle = S::V::select(zero, c(0.0), angle);
                }
                let (sin, cos) = math::sin_cos(angle * c(0.5));
                let k = sin * P::rsqrt(d);
                let [x, y, z] = v;
                [x * k, y * k, z * k, cos]
            },
        );
    }
}

struct QuatToAxisAngle<'a> {
    q: Quats<'a>,
    axis: Vec3sMut<'a>,
    angle: &'a mut [f32],
}

impl Kernel for QuatToAxisAngle<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [ox, oy, oz] = self.axis.c;
        lanes::map(
            s,
            self.q.c,
            [ox, oy, oz, self.angle],
            #[inline(always)]
            |q| {
                let ([ux, uy, uz], angle) = polar::<S::V, P, true>(q);
                [ux, uy, uz, angle]
            },
        );
    }
}

struct RotvecToQuat<'a> {
    v: Vec3s<'a>,
    out: QuatsMut<'a>,
}

/// Below this angle `sin(θ/2)/θ` comes from its series, `½ − θ²/48 + θ⁴/3840` (truncation
/// below 4e-10 relative), rather than a division.
const SERIES_BELOW: f32 = 0.25;

impl Kernel for RotvecToQuat<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.v.c,
            self.out.c,
            #[inline(always)]
            |[x, y, z]| {
                let c = |v: f32| x.splat_like(v);
                let t2 = x * x + y * y + z * z;
                let t = t2.sqrt();
                let (sin, cos) = math::sin_cos(t * c(0.5));
                let series = c(0.5) + t2 * (c(-1.0 / 48.0) + t2 * c(1.0 / 3840.0));
                // The division's 0/0 at t = 0 is never selected.
                let k = S::V::select(t.lt(c(SERIES_BELOW)), series, sin * P::recip(t));
                [x * k, y * k, z * k, cos]
            },
        );
    }
}

struct QuatToRotvec<'a> {
    q: Quats<'a>,
    out: Vec3sMut<'a>,
}

impl Kernel for QuatToRotvec<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.q.c,
            self.out.c,
            #[inline(always)]
            |q| {
                let o = q[3].splat_like(0.0);
                // The shortest rotation: flip q to w ≥ 0 (w < 0 strictly, as the reference
                // does, so w = −0 keeps its sign and gives the angle π).
                let flip = S::V::select(q[3].lt(o), o.splat_like(-0.0), o);
                let q = [
                    q[0].flip_sign(flip),
                    q[1].flip_sign(flip),
                    q[2].flip_sign(flip),
                    q[3].flip_sign(flip),
                ];
                // The identity (v = 0) gets the axis +x and the angle 0: the zero vector.
                let ([ux, uy, uz], angle) = polar::<S::V, P, false>(q);
                [ux * angle, uy * angle, uz * angle]
            },
        );
    }
}

impl Kernels {
    /// `out[i]` = the rotation by `angle[i]` (radians, right-hand rule) about `axis[i]`:
    /// `cos(θ/2) + sin(θ/2)·axis/|axis|`.
    ///
    /// The axis is normalised here, at any length (tiny and huge axes are rescaled first). A
    /// zero axis (±0 components) gives the identity `(±0, ±0, ±0, 1)` (the zeros keep the
    /// axis's signs), whatever the angle. A NaN
    /// or infinite axis component gives NaN `x, y, z` (and `w = cos(θ/2)`); a NaN or infinite
    /// angle gives NaN components (unless the axis is zero). For `|θ| > 2·10⁵` the angle
    /// loses accuracy as [`Kernels::sin_cos`] documents, but the result stays a unit
    /// quaternion about the given axis.
    ///
    /// Error per component against the f64 reference for every non-zero finite axis and
    /// `|θ| ≤ 2·10⁵`: ≤ 3e-7 deterministic, ≤ 4e-7 fast (measured 2.1e-7 and 3.0e-7).
    ///
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn axis_angle_to_quat(
        &self,
        axis: Vec3s<'_>,
        angle: &[f32],
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        expect_len("angle", axis.len(), angle.len())?;
        expect_len("out", axis.len(), out.len())?;
        self.run(AxisAngleToQuat { axis, angle, out });
        Ok(())
    }

    /// The axis and angle of each quaternion, as DESIGN.md and the reference's
    /// `Quat::to_axis_angle` fix them: `angle = 2·atan2(|v|, w)` in `[0, 2π]` and
    /// `axis = v/|v|`.
    ///
    /// The angle is **not** canonicalised: `q` gives `(u, θ)` and `−q` gives `(−u, 2π − θ)`,
    /// the same rotation (use [`Kernels::quat_to_rotvec`] for the shortest one). The norm of
    /// `q` does not matter (any non-zero length works, tiny and huge included). When `v = 0`
    /// the axis is `+x` and the angle `0` for `w > 0` or `w = +0`, `2π` for `w < 0` or
    /// `w = −0`. A NaN `x`, `y` or `z` gives a NaN axis and angle; a NaN `w` a NaN angle
    /// (the axis is still `v/|v|`); an infinite `x`, `y` or `z` a NaN axis and angle; an
    /// infinite `w` (with finite `v`) the angle 0 or 2π and the axis `v/|v|`.
    ///
    /// Error against the f64 reference for every non-zero finite quaternion: axis ≤ 3e-7 per
    /// component deterministic, ≤ 4e-7 fast (measured 1.5e-7 and 2.5e-7); angle ≤ 5e-7 in
    /// both modes (measured 3.8e-7; half an ulp of 2π is 2.4e-7). Tiny angles are accurate
    /// to a few ulp relative. The axis of a rotation by a tiny angle is as accurate (it is
    /// `v/|v|` of the exact input), but it means little when `q` came from rounded arithmetic.
    ///
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn quat_to_axis_angle(
        &self,
        q: Quats<'_>,
        axis: Vec3sMut<'_>,
        angle: &mut [f32],
    ) -> Result<(), Error> {
        expect_len("axis", q.len(), axis.len())?;
        expect_len("angle", q.len(), angle.len())?;
        self.run(QuatToAxisAngle { q, axis, angle });
        Ok(())
    }

    /// `out[i] = exp((0, v[i]/2))`, the unit quaternion of the rotation vector `v = θ·u`:
    /// `cos(θ/2) + (sin(θ/2)/θ)·v`.
    ///
    /// `sin(θ/2)/θ` comes from its series below `θ = 0.25`, so tiny vectors give
    /// `(v/2, 1)` exactly (subnormal ones included) and the zero vector the identity; no axis
    /// is normalised. `θ > π` gives `w < 0`, as the reference does. NaN gives NaN;
    /// `|v| ≥ 2⁶⁴` (whose `|v|²` overflows) and infinite components give NaN; for
    /// `θ > 2·10⁵` the half-angle is beyond the exact range reduction of
    /// [`Kernels::sin_cos`], but the result stays a unit quaternion about `v`.
    ///
    /// Error per component against the f64 reference, both modes: ≤ 3e-7 for `|v| ≤ π`
    /// (measured 1.8e-7 deterministic, 2.7e-7 fast), ≤ 1e-6 for `|v| ≤ 4π` (measured 6.4e-7),
    /// and ≤ 3e-7 + 8e-8·|v| at any length (measured slope 6.2e-8): `θ = |v|` is computed in
    /// `f32`, rounded by up to 1.5e-7 relative, which moves `θ/2` by up to 7.5e-8·θ.
    ///
    /// Both batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn rotvec_to_quat(&self, v: Vec3s<'_>, out: QuatsMut<'_>) -> Result<(), Error> {
        expect_len("out", v.len(), out.len())?;
        self.run(RotvecToQuat { v, out });
        Ok(())
    }

    /// The shortest rotation vector of each quaternion, as the reference's `quat_to_rotvec`:
    /// `q` is flipped to `w ≥ 0` (when `w < 0`; `w = −0` is kept), then
    /// `θ·u = 2·atan2(|v|, w)·v/|v|`, so `|out| = θ ∈ [0, π]`.
    ///
    /// The norm of `q` does not matter (any non-zero length, tiny and huge included). The
    /// identity (`v = 0`) gives the zero vector. Tiny rotations are exact to a few ulp
    /// relative (`quat_to_rotvec(rotvec_to_quat(v)) = v` within 4 ulp for tiny `v`). NaN gives
    /// NaN; an infinite `x`, `y` or `z` gives NaN.
    ///
    /// Error per component against the f64 reference for every non-zero finite quaternion:
    /// ≤ 8e-7 deterministic, ≤ 1.2e-6 fast (measured 6.0e-7 and 7.8e-7). The components
    /// reach π, where half an ulp is 1.2e-7; the error is that of the angle (≤ 2 ulp of
    /// `atan2`, doubled) plus π times that of the axis. Near `θ = π` (`w ≈ 0`) the result is
    /// as accurate, but there the rotation vector itself is discontinuous: `w = ±ε` give
    /// `≈ ±π·u`, so a quaternion that came out of rounded arithmetic may land on either.
    ///
    /// Both batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn quat_to_rotvec(&self, q: Quats<'_>, out: Vec3sMut<'_>) -> Result<(), Error> {
        expect_len("out", q.len(), out.len())?;
        self.run(QuatToRotvec { q, out });
        Ok(())
    }
}
