//! # quatlanes
//!
//! Batched rotation math for skeletal animation: 2D and 3D transforms, rotations about the
//! axes, Euler angles in all 24 conventions, axis-angle, unit quaternions, rotation matrices,
//! interpolation, dual quaternions, joint hierarchies and skinning.
//!
//! The crate is `no_std` and needs no allocator. Its [`reference`](mod@reference) module is the plain
//! scalar path: the textbook formulas written literally, generic over `f32` and `f64`, which checks
//! every fast path.
//!
//! ## Conventions
//! - Right-handed axes; a positive angle turns by the right-hand screw rule; column vectors,
//!   `p' = M p`; `M = T3 T2 T1` applies `T1` first. Angles in radians.
//! - Quaternion `q = w + x i + y j + z k`, Hamilton product; `a * b` applies `b` first.
//!   AoS interop order is `[x, y, z, w]`.
//! - Euler angles: see [`EulerOrder`]. Extrinsic `XYZ` with angles `(a, b, c)` is
//!   `Rz(c)·Ry(b)·Rx(a)`; intrinsic `XYZ` is `Rx(a)·Ry(b)·Rz(c)`.
//! - Matrices exchanged as flat arrays are column-major, like glam's.
#![no_std]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

mod dispatch;
mod error;
mod euler_order;
pub mod kernels;
mod lanes;
pub mod reference;
pub mod skeleton;
pub mod soa;

pub use dispatch::{Backend, Kernels, Mode};
pub use error::Error;
pub use euler_order::{Axis, EulerOrder, EulerSequence, Frame};
#[cfg(feature = "alloc")]
pub use soa::{AffineBuf, Mat3Buf, Mat4Buf, QuatBuf, TrsBuf, Vec2Buf, Vec3Buf};
pub use soa::{
    Affines, AffinesMut, Mat3s, Mat3sMut, Mat4s, Mat4sMut, Quats, QuatsMut, Trs, TrsMut, Vec2s,
    Vec2sMut, Vec3s, Vec3sMut,
};
