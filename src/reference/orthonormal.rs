//! Checks on rotation matrices: orthogonality residual, determinant, orthonormalisation.
//!
//! A rotation matrix `R` satisfies `RᵀR = I` (its columns are orthonormal) and `det R = +1`
//! (it keeps handedness). The determinant itself is [`Mat3::determinant`].

use super::{Float, Mat3, Vec3};

/// The orthogonality residual `‖RᵀR − I‖_F`: the Frobenius norm (square root of the sum of
/// the squared entries) of `RᵀR − I`. Zero exactly when the columns of `r` are orthonormal
/// (a rotation or a reflection); NaN input gives NaN.
pub fn orthogonality_residual<F: Float>(r: &Mat3<F>) -> F {
    let rtr = r.transpose() * *r;
    let i = Mat3::<F>::identity();
    let mut sum = F::ZERO;
    for row in 0..3 {
        for col in 0..3 {
            let d = rtr.m[row][col] - i.m[row][col];
            sum += d * d;
        }
    }
    sum.sqrt()
}

/// True when `r` is a rotation within `tol`: [`orthogonality_residual`]` ≤ tol` and
/// `|det r − 1| ≤ tol`. A reflection (`det = −1`) is not a rotation. NaN entries give `false`.
pub fn is_rotation<F: Float>(r: &Mat3<F>, tol: F) -> bool {
    orthogonality_residual(r) <= tol && (r.determinant() - F::ONE).abs() <= tol
}

/// A rotation near `m`, by Gram–Schmidt on the columns `c0, c1, c2` of `m`:
///
/// ```text
/// e0 = c0 / |c0|
/// e1 = u / |u|,   u = c1 − (c1 · e0) e0
/// e2 = e0 × e1
/// ```
///
/// The result has columns `e0, e1, e2`, so it is orthonormal with `det = +1` by
/// construction. The first column keeps its direction exactly, the second stays in the plane
/// of the first two, and the third column of `m` is not used at all (a reflection therefore
/// comes back with its third column flipped). The method is not symmetric in the columns and
/// is not the closest rotation in the Frobenius sense, but for a slightly perturbed rotation
/// it moves each column by about the size of the perturbation.
///
/// Degenerate input does not panic: if `c0` is the zero vector, or `c1` is exactly parallel
/// to `c0` (so `u = 0`), the result has NaN entries; NaN input gives NaN output.
pub fn orthonormalize<F: Float>(m: &Mat3<F>) -> Mat3<F> {
    let [c0, c1, _c2] = m.cols_vec3();
    let e0 = c0.normalize();
    let u: Vec3<F> = c1 - e0 * c1.dot(e0);
    let e1 = u.normalize();
    let e2 = e0.cross(e1);
    Mat3::from_cols_vec3([e0, e1, e2])
}
