//! Batched quaternion ↔ rotation matrix and quaternion → 3×4 affine conversions.
