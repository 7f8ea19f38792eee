//! Euler angles in all 24 conventions: to and from rotation matrices and quaternions.
//!
//! A convention is an [`EulerOrder`]: three axes and a frame. Angles `(a, b, c)` belong to the
//! axes in the order named. Extrinsic `XYZ` (about the fixed axes, first X, then Y, then Z) is
//! `Rz(c)·Ry(b)·Rx(a)`; intrinsic `XYZ` (about the moving axes) is `Rx(a)·Ry(b)·Rz(c)`; the
//! other eleven sequences likewise. So extrinsic `XYZ` with `(a, b, c)` equals intrinsic `ZYX`
//! with `(c, b, a)` ([`EulerOrder::reversed`]). This is what scipy's `"xyz"` / `"XYZ"` and
//! glam's `EulerRot::XYZEx` / `EulerRot::XYZ` mean.
//!
//! Extraction ([`mat3_to_euler`], [`quat_to_euler`]) returns the first and third angles in
//! `(−π, π]` and the middle one in `[−π/2, π/2]` (Tait–Bryan) or `[0, π]` (proper Euler). At
//! gimbal lock the third angle is 0, the first carries the whole rotation about the (then
//! aligned) outer axes, and [`EulerAngles::gimbal_locked`] is set.

use super::{Float, Mat3, Quat, Vec3, rotation_about};
use crate::{Axis, EulerOrder, Frame};

/// Angles extracted from a rotation, with the gimbal-lock flag.
///
/// `angles[0]`, `angles[1]`, `angles[2]` belong to the axes of the [`EulerOrder`] in the order
/// named (so `euler_to_mat3(order, e.angles)` rebuilds the rotation). The first and third are
/// in `(−π, π]`; the middle one is in `[−π/2, π/2]` for a Tait–Bryan sequence and in `[0, π]`
/// for a proper Euler sequence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerAngles<F> {
    /// The three angles in radians, in the order the convention names its axes.
    pub angles: [F; 3],
    /// True when the middle angle is at gimbal lock (within the tolerance documented at
    /// [`gimbal_lock_tolerance`]): `±π/2` for Tait–Bryan, `0` or `π` for proper Euler. Then the
    /// first and third axes coincide, only their combined angle is determined, and by
    /// convention `angles[2] == 0` while `angles[0]` carries the whole rotation about them.
    pub gimbal_locked: bool,
}

/// The gimbal-lock tolerance used by [`mat3_to_euler`]: `16·F::EPSILON`
/// (about `1.9e-6` for `f32`, `3.6e-15` for `f64`).
///
/// The lock test compares `|cos b|` (Tait–Bryan) or `|sin b|` (proper Euler) of the middle
/// angle `b`, as estimated from the four matrix entries that carry it (the root mean square of
/// the two 2-vectors `cos b·(cos, sin)` of the outer angles), against this value. A rotation
/// matrix built in `F` at an exact lock angle has that estimate at a few `F::EPSILON`
/// (`cos(π/2)` and `sin(π)` round to about `0.4 ε` and `0.7 ε`, and products and the quaternion
/// to matrix map add a few `ε`), so `16 ε` detects exact lock in both `f32` and `f64`. A
/// matrix flagged as locked is rebuilt from the returned angles with an error below this
/// tolerance; just outside it the general formulas stay accurate (see [`mat3_to_euler`]).
pub fn gimbal_lock_tolerance<F: Float>() -> F {
    F::from_f64(16.0) * F::EPSILON
}

/// The unit vector along an axis.
fn unit_axis<F: Float>(axis: Axis) -> Vec3<F> {
    match axis {
        Axis::X => Vec3::unit_x(),
        Axis::Y => Vec3::unit_y(),
        Axis::Z => Vec3::unit_z(),
    }
}

/// The rotation matrix of Euler angles `(a, b, c)` in convention `order`, literally as the
/// product of the elementary rotations [`rotation_about`] (`Rx`, `Ry`, `Rz`).
///
/// With axes `(p, q, r)`: extrinsic is `R_r(c)·R_q(b)·R_p(a)` (first `a` about the fixed
/// `p`, then `b` about the fixed `q`, then `c` about the fixed `r`); intrinsic is
/// `R_p(a)·R_q(b)·R_r(c)`. E.g. extrinsic `XYZ` is `Rz(c)·Ry(b)·Rx(a)`. Any angle is accepted;
/// NaN in gives NaN entries.
pub fn euler_to_mat3<F: Float>(order: EulerOrder, angles: [F; 3]) -> Mat3<F> {
    let [p, q, r] = order.axes();
    let [a, b, c] = angles;
    match order.frame {
        Frame::Extrinsic => rotation_about(r, c) * rotation_about(q, b) * rotation_about(p, a),
        Frame::Intrinsic => rotation_about(p, a) * rotation_about(q, b) * rotation_about(r, c),
    }
}

/// The unit quaternion of Euler angles `(a, b, c)` in convention `order`, literally as the
/// Hamilton product of the three elementary quaternions
/// `Quat::from_unit_axis_angle(axis, angle)` in the same order as [`euler_to_mat3`]:
/// extrinsic `q_r(c)·q_q(b)·q_p(a)`, intrinsic `q_p(a)·q_q(b)·q_r(c)`.
///
/// The sign is the one this product gives (no hemisphere is chosen; e.g. angles adding up to
/// more than `π` about one axis can give `w < 0`). `q.to_mat3()` equals
/// `euler_to_mat3(order, angles)`. NaN in gives NaN components.
pub fn euler_to_quat<F: Float>(order: EulerOrder, angles: [F; 3]) -> Quat<F> {
    let [p, q, r] = order.axes();
    let [a, b, c] = angles;
    let e = |axis: Axis, angle: F| Quat::from_unit_axis_angle(unit_axis(axis), angle);
    match order.frame {
        Frame::Extrinsic => e(r, c) * e(q, b) * e(p, a),
        Frame::Intrinsic => e(p, a) * e(q, b) * e(r, c),
    }
}

/// `(−π, π]`: maps `−π` (which `atan2` returns for a `−0` ordinate) to `π`.
fn half_open<F: Float>(x: F) -> F {
    if x <= -F::PI { F::PI } else { x }
}

/// Extracts `(α, β, γ)` from `m = R_i(α)·R_j(β)·R_k(γ)` where `axes = [i, j, k]` are the axes
/// in the order the factors are written (left to right). At gimbal lock `γ = 0` when
/// `zero_right`, else `α = 0`.
///
/// Method: relabel the axes so that the product reads as `Rx·Ry·Rz` (Tait–Bryan) or
/// `Rx·Ry·Rx` (proper Euler): `p(u, v) = m[idx[u]][idx[v]]` with `idx = [i, j, l]`, `l` the
/// axis not among `i, j`. If `(i, j, l)` is an odd permutation of `(x, y, z)`, the relabelling
/// is a reflection and turns every angle round: `p = Rx(−α)·Ry(−β)·R(−γ)`. So the angles
/// `α̃ = eα` etc. with `e = ±1` (the parity) are extracted from `p` with the `x y z` formulas.
///
/// Away from lock the first angle comes from its `atan2`, the third from the matrix with the
/// first rotation undone (`Rx(α̃)ᵀ·p`), so an error in the first (large near lock, where its
/// entries are small) is absorbed by the third and the product stays accurate.
fn extract<F: Float>(axes: [Axis; 3], m: &Mat3<F>, zero_right: bool) -> ([F; 3], bool) {
    let (i, j) = (axes[0].index(), axes[1].index());
    let l = 3 - i - j;
    let proper = axes[2] == axes[0];
    let even = j == (i + 1) % 3;
    let e = if even { F::ONE } else { -F::ONE };
    let idx = [i, j, l];
    let p = |u: usize, v: usize| m.m[idx[u]][idx[v]];
    let tol = gimbal_lock_tolerance::<F>();

    // Rows/columns carrying the middle angle; `rms` of two 2-vectors of length |cos b|
    // (Tait–Bryan) or |sin b| (proper).
    let rms = |a: F, b: F, c: F, d: F| ((a * a + b * b + c * c + d * d) * F::HALF).sqrt();

    if !proper {
        // p = Rx(α̃)·Ry(β̃)·Rz(γ̃):
        // | cβcγ            −cβsγ            sβ   |
        // | cαsγ + sαsβcγ    cαcγ − sαsβsγ  −sαcβ |
        // | sαsγ − cαsβcγ    sαcγ + cαsβsγ   cαcβ |
        let cb = rms(p(0, 0), p(0, 1), p(1, 2), p(2, 2));
        let beta = p(0, 2).atan2(cb);
        let locked = cb <= tol;
        let (alpha, gamma) = if locked {
            if zero_right {
                // p = Rx(α̃)·Ry(β̃): column y is Rx(α̃)·y = (0, cα, sα).
                (p(2, 1).atan2(p(1, 1)), F::ZERO)
            } else {
                // p = Ry(β̃)·Rz(γ̃): row y is row y of Rz(γ̃) = (sγ, cγ, 0).
                (F::ZERO, p(1, 0).atan2(p(1, 1)))
            }
        } else {
            let alpha = (-p(1, 2)).atan2(p(2, 2));
            let (sa, ca) = alpha.sin_cos();
            // Row y of Rx(α̃)ᵀ·p = Ry(β̃)·Rz(γ̃) is (sγ, cγ, 0); row y of Rx(α̃)ᵀ is (0, cα, sα).
            let n10 = ca * p(1, 0) + sa * p(2, 0);
            let n11 = ca * p(1, 1) + sa * p(2, 1);
            (alpha, n10.atan2(n11))
        };
        ([half_open(e * alpha), e * beta, half_open(e * gamma)], locked)
    } else {
        // p = Rx(α̃)·Ry(β̃)·Rx(γ̃), with sβ̃ = e·sβ (β ∈ [0, π], so sβ ≥ 0):
        // | cβ       sβsγ             sβcγ           |
        // | sαsβ     cαcγ − sαcβsγ   −cαsγ − sαcβcγ  |
        // | −cαsβ    sαcγ + cαcβsγ   −sαsγ + cαcβcγ  |
        let sb = rms(p(0, 1), p(0, 2), p(1, 0), p(2, 0));
        let beta = sb.atan2(p(0, 0));
        let locked = sb <= tol;
        let (alpha, gamma) = if locked {
            if zero_right {
                // p = Rx(α̃)·Ry(β̃): column y is (0, cα, sα).
                (p(2, 1).atan2(p(1, 1)), F::ZERO)
            } else {
                // p = Ry(β̃)·Rx(γ̃): row y is row y of Rx(γ̃) = (0, cγ, −sγ).
                (F::ZERO, (-p(1, 2)).atan2(p(1, 1)))
            }
        } else {
            // Column x is (cβ, sα̃·sβ̃, −cα̃·sβ̃); sβ̃ has the sign e.
            let alpha = (e * p(1, 0)).atan2(-e * p(2, 0));
            let (sa, ca) = alpha.sin_cos();
            // Row y of Rx(α̃)ᵀ·p = Ry(β̃)·Rx(γ̃) is (0, cγ, −sγ).
            let n11 = ca * p(1, 1) + sa * p(2, 1);
            let n12 = ca * p(1, 2) + sa * p(2, 2);
            (alpha, (-n12).atan2(n11))
        };
        ([half_open(e * alpha), beta, half_open(e * gamma)], locked)
    }
}

/// The Euler angles of rotation matrix `m` in convention `order`, the inverse of
/// [`euler_to_mat3`].
///
/// Ranges: first and third angle in `(−π, π]`, middle in `[−π/2, π/2]` (Tait–Bryan) or
/// `[0, π]` (proper Euler); inside those ranges and away from gimbal lock the angles are
/// unique and returned exactly as given to [`euler_to_mat3`] (up to rounding). At gimbal lock
/// (`|cos b|` resp. `|sin b|` at most [`gimbal_lock_tolerance`]) the third angle is 0, the
/// first carries the whole rotation and `gimbal_locked` is true.
///
/// Every angle comes from `atan2` (the middle one as `atan2(sin, cos)` with both estimated from
/// the matrix, so no `asin`/`acos` argument can leave `[−1, 1]`). One general Tait–Bryan and
/// one general proper-Euler extraction serve all sequences, through the axis indices and the
/// parity of the axis permutation (Shoemake's approach); an intrinsic sequence `p q r` is read
/// as the product `R_p·R_q·R_r`, an extrinsic one as `R_r·R_q·R_p`, i.e. the intrinsic
/// extraction of [`EulerOrder::reversed`] with the first and third angles swapped. Near lock the
/// third angle is computed after undoing the first rotation, so the rebuilt matrix stays
/// accurate even where the individual outer angles are ill-conditioned.
///
/// `m` should be a rotation matrix (rounding errors are fine); the entries of other matrices
/// are read as if they were one. NaN entries give NaN angles (and `gimbal_locked` false).
pub fn mat3_to_euler<F: Float>(order: EulerOrder, m: &Mat3<F>) -> EulerAngles<F> {
    let [p, q, r] = order.axes();
    match order.frame {
        Frame::Intrinsic => {
            // m = R_p(a)·R_q(b)·R_r(c); the third angle is the right factor.
            let (angles, gimbal_locked) = extract([p, q, r], m, true);
            EulerAngles { angles, gimbal_locked }
        }
        Frame::Extrinsic => {
            // m = R_r(c)·R_q(b)·R_p(a); the third angle is the left factor.
            let ([c, b, a], gimbal_locked) = extract([r, q, p], m, false);
            EulerAngles { angles: [a, b, c], gimbal_locked }
        }
    }
}

/// The Euler angles of unit quaternion `q` in convention `order`: literally
/// `mat3_to_euler(order, &q.to_mat3())`, so ranges and gimbal lock are as documented at
/// [`mat3_to_euler`], and `q` and `−q` give the same angles.
///
/// The norm is not checked; normalise `q` first (a non-unit `q` does not give a rotation
/// matrix). NaN components give NaN angles.
pub fn quat_to_euler<F: Float>(order: EulerOrder, q: Quat<F>) -> EulerAngles<F> {
    mat3_to_euler(order, &q.to_mat3())
}
