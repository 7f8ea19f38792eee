//! Layer 3: each batched operation written once, generic over the lane type and the
//! precision, `#[inline(always)]`; a kernel never knows which backend it runs on. Each file
//! also holds the operation's public entry points on [`Kernels`](crate::Kernels), which check
//! the batch lengths once and hand the kernel to the dispatcher.

// No reachable panic in the public entry points (issue 5): these lints prove it.
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

pub(crate) mod algebra;
pub mod axis_angle;
pub mod axis_rotation;
pub mod euler;
pub mod interpolate;
pub mod orthonormalize;
pub mod quat;
pub mod quat_matrix;
pub mod rotate;
pub mod transform;
pub mod trig;
