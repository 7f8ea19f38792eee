//! Interpolation of rotations: lerp, nlerp, slerp and a C¹ quaternion spline (squad).
//!
//! `t = 0` gives the first input and `t = 1` the second; `t` is not clamped, so values outside
//! `[0, 1]` extrapolate. Quaternions `q` and `−q` are the same rotation: the `nlerp` and
//! `slerp` here take the shortest path by flipping the second input when the 4D dot product
//! is negative; `quat_lerp` does not.

use super::quaternion::sinc;
use super::{Float, Quat, Vec3};

/// Scalar linear interpolation `(1 − t)·a + t·b`: exactly `a` at `t = 0` and exactly `b` at
/// `t = 1` (for finite inputs). NaN in gives NaN.
pub fn lerp<F: Float>(a: F, b: F, t: F) -> F {
    a * (F::ONE - t) + b * t
}

/// Component-wise linear interpolation of vectors `(1 − t)·a + t·b`, exact at both ends.
pub fn vec3_lerp<F: Float>(a: Vec3<F>, b: Vec3<F>, t: F) -> Vec3<F> {
    a * (F::ONE - t) + b * t
}

/// Component-wise linear interpolation of quaternions `(1 − t)·a + t·b`: no normalisation
/// and no sign flip (so `a` and `−b` interpolate through zero). Exact at both ends. See
/// [`quat_nlerp`] for the rotation-aware version.
pub fn quat_lerp<F: Float>(a: Quat<F>, b: Quat<F>, t: F) -> Quat<F> {
    a.scale(F::ONE - t) + b.scale(t)
}

/// Normalised linear interpolation along the shortest path: `b` is replaced by `−b` when
/// `a·b < 0`, then `normalize((1 − t)·a + t·b)`. For unit inputs and `t ∈ [0, 1]` the sum never
/// vanishes (its norm is at least `1/√2`); when it does (extrapolation, zero inputs) the
/// result is NaN. The angular velocity is not constant (see [`quat_slerp`]).
pub fn quat_nlerp<F: Float>(a: Quat<F>, b: Quat<F>, t: F) -> Quat<F> {
    let b = if a.dot(b) < F::ZERO { -b } else { b };
    quat_lerp(a, b, t).normalize()
}

/// Spherical linear interpolation of unit quaternions along the shortest path, at constant
/// angular velocity: with `b` flipped to `−b` when `a·b < 0`, and `θ` the 4D angle between
/// `a` and `b`,
///
/// ```text
/// slerp(a, b, t) = (sin((1 − t)θ)·a + sin(tθ)·b) / sin θ
///                = ((1 − t)·sinc((1 − t)θ)·a + t·sinc(tθ)·b) / sinc θ,   sinc x = sin x / x.
/// ```
///
/// The second form (numerator and denominator divided by `θ`) is what is evaluated. After the
/// flip `θ ∈ [0, π/2]`, so `sinc θ ≥ 2/π`: there is no division by a small number, nearly
/// equal inputs need no special case (the formula tends to lerp), and `a·b = 0` is an ordinary
/// input. `θ = 2·atan2(|a − b|, |a + b|)`, accurate also for tiny angles (unlike `acos`).
/// Opposite inputs `q` and `−q` are the same rotation: after the flip they are equal and the
/// result is `q`. The results are exactly `a` at `t = 0` and exactly `b` (flipped) at `t = 1`.
///
/// The inputs are assumed to be unit quaternions (not checked, the result is not
/// normalised). NaN in `a`, `b` or `t` gives NaN.
pub fn quat_slerp<F: Float>(a: Quat<F>, b: Quat<F>, t: F) -> Quat<F> {
    let b = if a.dot(b) < F::ZERO { -b } else { b };
    let theta = F::TWO * (a - b).norm().atan2((a + b).norm());
    let s = F::ONE - t;
    let denom = sinc(theta);
    let ca = s * sinc(s * theta) / denom;
    let cb = t * sinc(t * theta) / denom;
    a.scale(ca) + b.scale(cb)
}

/// The inner control point of Shoemake's squad spline at keyframe `q` between its neighbours
/// `q_prev` and `q_next`:
///
/// ```text
/// s = q · exp(−(ln(q⁻¹·q_next) + ln(q⁻¹·q_prev)) / 4)
/// ```
///
/// With these control points [`quat_squad`] is C¹ at every keyframe. The neighbours are first
/// flipped to `q`'s hemisphere (`q·q_prev ≥ 0`, `q·q_next ≥ 0`) so that the logarithms measure
/// the short way. At the first or last keyframe, pass `q` itself for the missing neighbour.
/// Unit inputs are assumed.
pub fn squad_control_point<F: Float>(q_prev: Quat<F>, q: Quat<F>, q_next: Quat<F>) -> Quat<F> {
    let q_prev = if q.dot(q_prev) < F::ZERO { -q_prev } else { q_prev };
    let q_next = if q.dot(q_next) < F::ZERO { -q_next } else { q_next };
    let inv = q.inverse();
    let l_next = (inv * q_next).ln();
    let l_prev = (inv * q_prev).ln();
    let quarter = F::HALF * F::HALF;
    // For unit inputs the scalar parts of the logarithms are 0 up to rounding; they are kept,
    // which only rescales s by a factor within rounding of 1.
    q * (l_next + l_prev).scale(-quarter).exp()
}

/// Shoemake's spherical quadrangle interpolation between keyframes `q0` and `q1` with inner
/// control points `a0` (of `q0`) and `a1` (of `q1`) from [`squad_control_point`]:
///
/// ```text
/// squad(q0, a0, a1, q1, t) = slerp(slerp(q0, q1, t), slerp(a0, a1, t), 2t(1 − t))
/// ```
///
/// It passes through `q0` at `t = 0` and `q1` at `t = 1` exactly, and consecutive segments
/// with uniformly spaced keyframes join with a continuous first derivative (C¹).
/// [`quat_slerp`] takes the shortest path, so give the keyframes consistent signs
/// (`q_i·q_{i+1} ≥ 0`) for a smooth curve. Unit inputs are assumed.
pub fn quat_squad<F: Float>(q0: Quat<F>, a0: Quat<F>, a1: Quat<F>, q1: Quat<F>, t: F) -> Quat<F> {
    let h = F::TWO * t * (F::ONE - t);
    quat_slerp(quat_slerp(q0, q1, t), quat_slerp(a0, a1, t), h)
}
