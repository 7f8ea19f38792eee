//! Batched construction of the elementary rotations Rx, Ry, Rz.
