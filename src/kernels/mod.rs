//! Layer 3: each batched operation written once, generic over the lane type and the
//! precision, `#[inline(always)]`; a kernel never knows which backend it runs on. Each file
//! also holds the operation's public entry point on [`Kernels`](crate::Kernels), which checks
//! the batch lengths once and hands the kernel to the dispatcher.

pub(crate) mod algebra;
pub mod quat;
