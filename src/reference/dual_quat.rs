//! Dual quaternions: rigid transforms for dual-quaternion skinning.
