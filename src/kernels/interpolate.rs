//! Batched interpolation of quaternions: lerp, nlerp, exact slerp and fast approximate slerp.
