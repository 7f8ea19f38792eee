//! The scalar reference path: every formula of the crate written literally, AoS, generic
//! over `f32` and `f64` through [`Float`], with `libm` for trigonometry.
//!
//! It is written to be obviously right, never for speed, and shares no code with the fast
//! batched path, so that one cannot hide the other's mistake. Its `f64` instance is the
//! accuracy oracle for every `f32` kernel.

mod float;
mod matrix;
mod quaternion;
mod rotation;
mod vector;

pub use float::Float;
pub use matrix::{Mat2, Mat3, Mat4, Matrix};
pub use quaternion::Quat;
pub use rotation::{rotation_about, rotation_x, rotation_y, rotation_z};
pub use vector::{Vec2, Vec3};
