//! Euler angles in all 24 conventions: to and from rotation matrices and quaternions.
