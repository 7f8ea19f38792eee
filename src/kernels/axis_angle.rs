//! Batched axis-angle and rotation-vector ↔ quaternion conversions.
