//! Checks on rotation matrices: orthogonality residual, determinant, orthonormalisation.
