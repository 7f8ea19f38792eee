//! Batched Euler angles ↔ quaternions and matrices, all 24 conventions, with the gimbal flag.
