//! 2D transforms: 2×2 linear and homogeneous 3×3 matrices.
//!
//! Column vectors, `p' = M p`. A point `(x, y)` is the homogeneous column `(x, y, 1)` and a
//! direction is `(x, y, 0)`, so translation moves points and leaves directions alone.
//! Composition is the plain matrix product: `T2 * T1` applies `T1` first, then `T2`.
//!
//! The linear maps (2×2):
//!
//! ```text
//! rotation2d(θ) = | c  -s |   scale2d(s) = | s  0 |   stretch2d(sx, sy) = | sx  0  |
//!                 | s   c |                | 0  s |                       | 0   sy |
//!
//! shear2d_x(k) = | 1  k |     shear2d_y(k) = | 1  0 |
//!                | 0  1 |                    | k  1 |
//! ```
//!
//! and their homogeneous forms (3×3) by [`homogeneous2d`], which puts the 2×2 block in the
//! top left, a zero translation column and the bottom row `(0 0 1)`:
//!
//! ```text
//! homogeneous2d(A) = | a00  a01  0 |    translation2d(tx, ty) = | 1  0  tx |
//!                    | a10  a11  0 |                            | 0  1  ty |
//!                    | 0    0    1 |                            | 0  0  1  |
//! ```

use super::{Float, Mat2, Mat3, Vec2};

/// Rotation by `theta` radians, counter-clockwise for positive `theta` (turns `+x` towards
/// `+y`): `[[c, −s], [s, c]]` with `c = cos θ`, `s = sin θ`.
pub fn rotation2d<F: Float>(theta: F) -> Mat2<F> {
    let (s, c) = theta.sin_cos();
    Mat2::from_rows([[c, -s], [s, c]])
}

/// Uniform scale by `s`: `[[s, 0], [0, s]]`.
pub fn scale2d<F: Float>(s: F) -> Mat2<F> {
    stretch2d(s, s)
}

/// Non-uniform scale (stretch): `x' = sx·x`, `y' = sy·y`, i.e. `[[sx, 0], [0, sy]]`.
pub fn stretch2d<F: Float>(sx: F, sy: F) -> Mat2<F> {
    Mat2::from_rows([[sx, F::ZERO], [F::ZERO, sy]])
}

/// Shear along x: `x' = x + k·y`, `y' = y`, i.e. `[[1, k], [0, 1]]`.
pub fn shear2d_x<F: Float>(k: F) -> Mat2<F> {
    Mat2::from_rows([[F::ONE, k], [F::ZERO, F::ONE]])
}

/// Shear along y: `x' = x`, `y' = y + k·x`, i.e. `[[1, 0], [k, 1]]`.
pub fn shear2d_y<F: Float>(k: F) -> Mat2<F> {
    Mat2::from_rows([[F::ONE, F::ZERO], [k, F::ONE]])
}

/// The homogeneous 3×3 matrix of a 2×2 linear map: `linear` in the top-left block, zero
/// translation, bottom row `(0 0 1)`.
pub fn homogeneous2d<F: Float>(linear: Mat2<F>) -> Mat3<F> {
    let a = linear.m;
    let (o, l) = (F::ZERO, F::ONE);
    Mat3::from_rows([[a[0][0], a[0][1], o], [a[1][0], a[1][1], o], [o, o, l]])
}

/// Translation by `(tx, ty)` as a homogeneous 3×3 matrix: `[[1, 0, tx], [0, 1, ty], [0, 0, 1]]`.
/// It moves points (`w = 1`) and leaves directions (`w = 0`) unchanged.
pub fn translation2d<F: Float>(tx: F, ty: F) -> Mat3<F> {
    let (o, l) = (F::ZERO, F::ONE);
    Mat3::from_rows([[l, o, tx], [o, l, ty], [o, o, l]])
}

/// [`rotation2d`] as a homogeneous 3×3 matrix (rotation about the origin).
pub fn rotation2d_h<F: Float>(theta: F) -> Mat3<F> {
    homogeneous2d(rotation2d(theta))
}

/// [`scale2d`] as a homogeneous 3×3 matrix (scale about the origin).
pub fn scale2d_h<F: Float>(s: F) -> Mat3<F> {
    homogeneous2d(scale2d(s))
}

/// [`stretch2d`] as a homogeneous 3×3 matrix.
pub fn stretch2d_h<F: Float>(sx: F, sy: F) -> Mat3<F> {
    homogeneous2d(stretch2d(sx, sy))
}

/// [`shear2d_x`] as a homogeneous 3×3 matrix.
pub fn shear2d_x_h<F: Float>(k: F) -> Mat3<F> {
    homogeneous2d(shear2d_x(k))
}

/// [`shear2d_y`] as a homogeneous 3×3 matrix.
pub fn shear2d_y_h<F: Float>(k: F) -> Mat3<F> {
    homogeneous2d(shear2d_y(k))
}

/// Transforms the point `p` by the homogeneous matrix `m`: `m · (x, y, 1)`, returning the
/// first two components. The third component is discarded without a perspective divide,
/// which is exact for affine matrices (bottom row `(0 0 1)`).
pub fn transform_point2<F: Float>(m: &Mat3<F>, p: Vec2<F>) -> Vec2<F> {
    let [x, y, _w] = m.mul_array([p.x, p.y, F::ONE]);
    Vec2::new(x, y)
}

/// Transforms the direction `d` by the homogeneous matrix `m`: `m · (x, y, 0)`, returning the
/// first two components; the translation column has no effect.
pub fn transform_direction2<F: Float>(m: &Mat3<F>, d: Vec2<F>) -> Vec2<F> {
    let [x, y, _w] = m.mul_array([d.x, d.y, F::ZERO]);
    Vec2::new(x, y)
}
