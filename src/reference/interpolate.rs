//! Interpolation of rotations: lerp, nlerp, slerp and a C¹ quaternion spline.
