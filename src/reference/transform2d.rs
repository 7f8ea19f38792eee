//! 2D transforms: 2×2 linear and homogeneous 3×3 matrices.
