//! 3D transforms: 3×3 linear and homogeneous 4×4 affine matrices.
//!
//! Column vectors, `p' = M p`. A point `(x, y, z)` is the homogeneous column `(x, y, z, 1)`
//! and a direction is `(x, y, z, 0)`. An affine matrix has 12 degrees of freedom: a 3×3
//! linear block `A` (rotation, scale, stretch, shear, or any product of them) and a
//! translation column `t`, with the bottom row `(0 0 0 1)`:
//!
//! ```text
//!     | a00 a01 a02 tx |
//! M = | a10 a11 a12 ty |      M p = A p + t   (points),   M d = A d   (directions)
//!     | a20 a21 a22 tz |
//!     |  0   0   0   1 |
//! ```
//!
//! Composition is the plain matrix product: `T2 * T1` applies `T1` first, then `T2`.
//! Functions taking a 4×4 matrix read only its top three rows (the bottom row is assumed to
//! be `(0 0 0 1)` and is not checked). The rotations about the axes are
//! [`rotation_x`](super::rotation_x), [`rotation_y`](super::rotation_y) and
//! [`rotation_z`](super::rotation_z); [`homogeneous3d`] embeds any 3×3 linear map.

use super::{Float, Mat3, Mat4, Quat, Vec3};

/// Uniform scale by `s`: `diag(s, s, s)`.
pub fn scale3d<F: Float>(s: F) -> Mat3<F> {
    stretch3d(s, s, s)
}

/// Non-uniform scale (stretch): `diag(sx, sy, sz)`, i.e. `x' = sx·x`, `y' = sy·y`,
/// `z' = sz·z`.
pub fn stretch3d<F: Float>(sx: F, sy: F, sz: F) -> Mat3<F> {
    let o = F::ZERO;
    Mat3::from_rows([[sx, o, o], [o, sy, o], [o, o, sz]])
}

/// A general shear with ones on the diagonal and the six off-diagonal factors; the factor
/// named `ab` sits in row `a`, column `b` and adds `ab` times coordinate `b` to coordinate
/// `a`:
///
/// ```text
/// | 1   xy  xz |      x' = x + xy·y + xz·z
/// | yx  1   yz |      y' = y + yx·x + yz·z
/// | zx  zy  1  |      z' = z + zx·x + zy·y
/// ```
///
/// With only one factor nonzero this is an elementary shear (determinant 1); with several it
/// is their sum, not their product.
pub fn shear3d<F: Float>(xy: F, xz: F, yx: F, yz: F, zx: F, zy: F) -> Mat3<F> {
    let l = F::ONE;
    Mat3::from_rows([[l, xy, xz], [yx, l, yz], [zx, zy, l]])
}

/// The affine 4×4 matrix `[[A, t], [0, 1]]` with linear part `linear` and translation `t`
/// (applies `linear` first, then adds `t`).
pub fn affine_from_linear_translation<F: Float>(linear: Mat3<F>, t: Vec3<F>) -> Mat4<F> {
    let a = linear.m;
    let (o, l) = (F::ZERO, F::ONE);
    Mat4::from_rows([
        [a[0][0], a[0][1], a[0][2], t.x],
        [a[1][0], a[1][1], a[1][2], t.y],
        [a[2][0], a[2][1], a[2][2], t.z],
        [o, o, o, l],
    ])
}

/// The homogeneous 4×4 matrix of a 3×3 linear map (zero translation): rotation, scale,
/// stretch or shear embedded in the affine group.
pub fn homogeneous3d<F: Float>(linear: Mat3<F>) -> Mat4<F> {
    affine_from_linear_translation(linear, Vec3::zero())
}

/// Translation by `(tx, ty, tz)` as a homogeneous 4×4 matrix (identity linear part).
pub fn translation3d<F: Float>(tx: F, ty: F, tz: F) -> Mat4<F> {
    affine_from_linear_translation(Mat3::identity(), Vec3::new(tx, ty, tz))
}

/// The linear part `A` of an affine matrix: its top-left 3×3 block.
pub fn affine_linear<F: Float>(m: &Mat4<F>) -> Mat3<F> {
    let a = m.m;
    Mat3::from_rows([
        [a[0][0], a[0][1], a[0][2]],
        [a[1][0], a[1][1], a[1][2]],
        [a[2][0], a[2][1], a[2][2]],
    ])
}

/// The translation `t` of an affine matrix: the top three entries of its last column.
pub fn affine_translation<F: Float>(m: &Mat4<F>) -> Vec3<F> {
    Vec3::new(m.m[0][3], m.m[1][3], m.m[2][3])
}

/// The inverse of a general affine matrix `[[A, t], [0, 1]]`: `[[A⁻¹, −A⁻¹ t], [0, 1]]`,
/// with `A⁻¹` by the adjugate ([`Mat3::inverse`]). The bottom row of `m` is ignored. A
/// singular linear part gives infinite or NaN entries.
pub fn affine_inverse<F: Float>(m: &Mat4<F>) -> Mat4<F> {
    let inv = affine_linear(m).inverse();
    let t = -inv.mul_vec3(affine_translation(m));
    affine_from_linear_translation(inv, t)
}

/// The inverse of a rigid transform `[[R, t], [0, 1]]`: `[[Rᵀ, −Rᵀ t], [0, 1]]`.
///
/// Precondition (not checked): the linear part `R` is orthogonal (`RᵀR = I`), i.e. a rotation
/// (or a reflection) without scale or shear. For any other matrix the result is not the
/// inverse; use [`affine_inverse`] then.
pub fn rigid_inverse<F: Float>(m: &Mat4<F>) -> Mat4<F> {
    let rt = affine_linear(m).transpose();
    let t = -rt.mul_vec3(affine_translation(m));
    affine_from_linear_translation(rt, t)
}

/// Transforms the point `p`: `m · (x, y, z, 1)`, i.e. `A p + t`. The fourth component is
/// discarded without a perspective divide (exact for affine matrices).
pub fn transform_point3<F: Float>(m: &Mat4<F>, p: Vec3<F>) -> Vec3<F> {
    let [x, y, z, _w] = m.mul_array([p.x, p.y, p.z, F::ONE]);
    Vec3::new(x, y, z)
}

/// Transforms the direction `d`: `m · (x, y, z, 0)`, i.e. `A d`; translation has no effect.
pub fn transform_direction3<F: Float>(m: &Mat4<F>, d: Vec3<F>) -> Vec3<F> {
    let [x, y, z, _w] = m.mul_array([d.x, d.y, d.z, F::ZERO]);
    Vec3::new(x, y, z)
}

/// The normal matrix of a linear map `A`: its inverse transpose `(A⁻¹)ᵀ`. If `t · n = 0`
/// then `(A t) · ((A⁻¹)ᵀ n) = 0`, so it keeps normals perpendicular to transformed tangents,
/// also under non-uniform scale and shear. For a rotation it equals `A`. A singular `A`
/// gives infinite or NaN entries.
pub fn normal_matrix<F: Float>(linear: &Mat3<F>) -> Mat3<F> {
    linear.inverse().transpose()
}

/// Transforms the surface normal `n` by the affine matrix `m`: `(A⁻¹)ᵀ n` with `A` the
/// linear part ([`normal_matrix`]); translation has no effect. The result is **not
/// normalised**: normalise it if a unit normal is needed.
pub fn transform_normal3<F: Float>(m: &Mat4<F>, n: Vec3<F>) -> Vec3<F> {
    normal_matrix(&affine_linear(m)).mul_vec3(n)
}

/// The affine matrix `T · R · S` of a translation `t`, a rotation `r` and a per-axis scale
/// `s` (the glTF node convention): scale first, then rotate, then translate, so
/// `M p = t + R (s ⊙ p)`. The linear part is `R · diag(s)` with `R` from [`Quat::to_mat3`];
/// `r` should be a unit quaternion (its norm is not checked or corrected).
pub fn trs_to_affine<F: Float>(t: Vec3<F>, r: Quat<F>, s: Vec3<F>) -> Mat4<F> {
    affine_from_linear_translation(r.to_mat3() * stretch3d(s.x, s.y, s.z), t)
}
