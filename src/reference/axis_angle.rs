//! Axis-angle and rotation vectors: the Rodrigues matrix and its inverse.
//!
//! A rotation by `θ` (radians, right-hand rule) about the unit axis `u` is
//!
//! ```text
//! R = I + sin θ·K + (1 − cos θ)·K²,        |  0   −u_z   u_y |
//!                                      K = |  u_z   0   −u_x |   (K v = u × v)
//!                                          | −u_y  u_x    0  |
//! ```
//!
//! A rotation vector is `θ·u`: its direction is the axis and its length the angle.
//! The shortest representation has `θ ∈ [0, π]`; the zero rotation has axis `+x` by
//! convention (DESIGN.md).

use super::quaternion::{direction_and_length, sinc};
use super::{Float, Mat3, Quat, Vec3};

/// The cross-product matrix `[v]×` of `v`, with `[v]× w = v × w`:
///
/// ```text
/// |  0   −v_z   v_y |
/// |  v_z   0   −v_x |
/// | −v_y  v_x    0  |
/// ```
pub fn cross_matrix<F: Float>(v: Vec3<F>) -> Mat3<F> {
    let o = F::ZERO;
    Mat3::from_rows([[o, -v.z, v.y], [v.z, o, -v.x], [-v.y, v.x, o]])
}

/// `I + a·K + b·K²`, entry by entry.
fn rodrigues<F: Float>(k: Mat3<F>, a: F, b: F) -> Mat3<F> {
    let k2 = k * k;
    let id = Mat3::<F>::identity();
    let mut m = [[F::ZERO; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = id.m[r][c] + a * k.m[r][c] + b * k2.m[r][c];
        }
    }
    Mat3::from_rows(m)
}

/// The Rodrigues matrix `R = I + sin θ·K + (1 − cos θ)·K²` of the rotation by `angle`
/// (radians, right-hand rule) about `axis`, with `K` the cross-product matrix of the unit
/// axis (see [`cross_matrix`]).
///
/// The axis is normalised here; a zero axis gives the identity. `1 − cos θ` is evaluated as
/// `2·sin²(θ/2)` (the same number, without cancellation for small `θ`). NaN in the axis or
/// the angle gives NaN entries.
pub fn axis_angle_to_mat3<F: Float>(axis: Vec3<F>, angle: F) -> Mat3<F> {
    if axis.x == F::ZERO && axis.y == F::ZERO && axis.z == F::ZERO {
        return Mat3::identity();
    }
    let (u, _) = direction_and_length(axis);
    let k = cross_matrix(u);
    let s = angle.sin();
    let h = (angle * F::HALF).sin();
    let one_minus_cos = F::TWO * h * h;
    rodrigues(k, s, one_minus_cos)
}

/// Axis and angle of a rotation matrix, with the angle in `[0, π]`.
///
/// - The angle is `atan2(|a|, (tr R − 1)/2)` where `a` is the axial vector of the skew part
///   `(R − Rᵀ)/2` (`a = sin θ·u`): accurate at every angle, near `0` and near `π` included.
/// - For `cos θ ≥ 0` the axis is `a/|a|`: accurate near `0`, where the skew part is all there
///   is. The zero rotation gives axis `+x` and angle `0`.
/// - For `cos θ < 0` the axis comes from the symmetric part: `(R + Rᵀ)/2 − cos θ·I =
///   (1 − cos θ)·u uᵀ`; the column with the largest diagonal entry, normalised, is `±u`, and
///   the sign is chosen so that `u·a ≥ 0`. At exactly `π` (`a = 0`) both signs are the same
///   rotation; the returned axis has its largest-magnitude component positive.
///
/// The input is assumed to be a rotation (orthonormal, det 1); for a slightly non-orthogonal
/// matrix the result is the axis-angle of a nearby rotation. NaN entries give a NaN angle.
pub fn mat3_to_axis_angle<F: Float>(r: &Mat3<F>) -> (Vec3<F>, F) {
    let m = &r.m;
    let half = F::HALF;
    // Axial vector of the skew part (R − Rᵀ)/2: sin θ · u.
    let a = Vec3::new(
        (m[2][1] - m[1][2]) * half,
        (m[0][2] - m[2][0]) * half,
        (m[1][0] - m[0][1]) * half,
    );
    let c = (m[0][0] + m[1][1] + m[2][2] - F::ONE) * half;
    let a_zero = a.x == F::ZERO && a.y == F::ZERO && a.z == F::ZERO;
    let sin_theta = if a_zero { F::ZERO } else { direction_and_length(a).1 };
    let angle = sin_theta.atan2(c);
    if c < F::ZERO {
        // (1 − cos θ)·u uᵀ from the symmetric part.
        let mut b = [[F::ZERO; 3]; 3];
        for (i, row) in b.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (m[i][j] + m[j][i]) * half;
            }
            row[i] -= c;
        }
        let k = if b[0][0] >= b[1][1] && b[0][0] >= b[2][2] {
            0
        } else if b[1][1] >= b[2][2] {
            1
        } else {
            2
        };
        let col = Vec3::new(b[0][k], b[1][k], b[2][k]);
        let (u, _) = direction_and_length(col);
        let u = if u.dot(a) < F::ZERO { -u } else { u };
        (u, angle)
    } else if a_zero {
        (Vec3::unit_x(), angle)
    } else {
        (direction_and_length(a).0, angle)
    }
}

/// The unit quaternion of the rotation vector `v = θ·u`: `exp((0, v/2)) =
/// cos(θ/2) + sin(θ/2)·u`, computed as `cos(θ/2) + (sin(θ/2)/θ)·v` with a series near `0`,
/// so tiny vectors give `(1, v/2)` exactly and the zero vector the identity. NaN gives NaN.
pub fn rotvec_to_quat<F: Float>(v: Vec3<F>) -> Quat<F> {
    Quat::pure(v * F::HALF).exp()
}

/// The shortest rotation vector of a quaternion: `q` is first flipped to `w ≥ 0`, then
/// `2·ln(q)`'s vector part, `v·2·atan2(|v|, w)/|v|`, with a series near `0` (so
/// `quat_to_rotvec(rotvec_to_quat(v)) = v` exactly for tiny `v`). The angle `|result|` is in
/// `[0, π]`. The norm of `q` does not matter (only the direction of `q` is used); the
/// identity gives the zero vector. NaN gives NaN.
pub fn quat_to_rotvec<F: Float>(q: Quat<F>) -> Vec3<F> {
    let q = if q.w < F::ZERO { -q } else { q };
    q.ln().vector() * F::TWO
}

/// The rotation matrix of the rotation vector `v = θ·u`, by Rodrigues in rotation-vector
/// form: `R = I + (sin θ/θ)·[v]× + ((1 − cos θ)/θ²)·[v]×²`, with `(1 − cos θ)/θ² =
/// ½·(sin(θ/2)/(θ/2))²` and a series near `0` (so no axis is normalised and tiny vectors are
/// accurate). The zero vector gives the identity. NaN gives NaN.
pub fn rotvec_to_mat3<F: Float>(v: Vec3<F>) -> Mat3<F> {
    let theta = v.length();
    let a = sinc(theta);
    let h = sinc(theta * F::HALF);
    let b = F::HALF * h * h;
    rodrigues(cross_matrix(v), a, b)
}

/// The shortest rotation vector `θ·u` (`θ ∈ [0, π]`) of a rotation matrix, from
/// [`mat3_to_axis_angle`]; the identity gives the zero vector. At exactly `π` the sign of the
/// axis is as [`mat3_to_axis_angle`] documents.
pub fn mat3_to_rotvec<F: Float>(r: &Mat3<F>) -> Vec3<F> {
    let (u, angle) = mat3_to_axis_angle(r);
    u * angle
}
