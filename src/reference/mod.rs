//! The scalar reference path: every formula of the crate written literally, AoS, generic
//! over `f32` and `f64` through [`Float`], with `libm` for trigonometry.
//!
//! It is written to be obviously right, never for speed, and shares no code with the fast
//! batched path, so that one cannot hide the other's mistake. Its `f64` instance is the
//! accuracy oracle for every `f32` kernel.

pub mod axis_angle;
pub mod dual_quat;
pub mod euler;
mod float;
pub mod ik;
pub mod interpolate;
mod matrix;
pub mod orthonormal;
mod quaternion;
mod rotation;
pub mod skeleton;
pub mod skinning;
pub mod transform2d;
pub mod transform3d;
mod vector;

pub use axis_angle::*;
pub use dual_quat::*;
pub use euler::*;
pub use float::Float;
pub use ik::*;
pub use interpolate::*;
pub use matrix::{Mat2, Mat3, Mat4, Matrix};
pub use orthonormal::*;
pub use quaternion::Quat;
pub use rotation::{rotation_about, rotation_x, rotation_y, rotation_z};
pub use skeleton::*;
pub use skinning::*;
pub use transform2d::*;
pub use transform3d::*;
pub use vector::{Vec2, Vec3};
