//! 3D transforms: 3×3 linear and homogeneous 4×4 affine matrices.
