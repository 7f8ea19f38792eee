//! Batched TRS → affine, and transforming points and directions by 3×4, 4×4 and 2D homogeneous matrices.
