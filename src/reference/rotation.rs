//! The elementary rotations about the coordinate axes, and checks on rotation matrices.
//!
//! Right-handed axes; a positive angle turns by the right-hand screw rule (counter-clockwise
//! looking down the axis towards the origin):
//!
//! ```text
//!         | 1   0    0  |          |  c  0  s |          | c  -s  0 |
//! Rx(θ) = | 0   c   -s  |  Ry(θ) = |  0  1  0 |  Rz(θ) = | s   c  0 |
//!         | 0   s    c  |          | -s  0  c |          | 0   0  1 |
//! ```
//!
//! with `c = cos θ`, `s = sin θ`. Note `Ry`'s sign pattern: `z × x = y`, so its `−s` sits in
//! the bottom row.

use super::{Float, Mat3};
use crate::Axis;

/// `Rx(θ)`: rotation by `θ` about `+x`; turns `+y` towards `+z`.
pub fn rotation_x<F: Float>(theta: F) -> Mat3<F> {
    let (s, c) = theta.sin_cos();
    let (o, l) = (F::ZERO, F::ONE);
    Mat3::from_rows([[l, o, o], [o, c, -s], [o, s, c]])
}

/// `Ry(θ)`: rotation by `θ` about `+y`; turns `+z` towards `+x`.
pub fn rotation_y<F: Float>(theta: F) -> Mat3<F> {
    let (s, c) = theta.sin_cos();
    let (o, l) = (F::ZERO, F::ONE);
    Mat3::from_rows([[c, o, s], [o, l, o], [-s, o, c]])
}

/// `Rz(θ)`: rotation by `θ` about `+z`; turns `+x` towards `+y`.
pub fn rotation_z<F: Float>(theta: F) -> Mat3<F> {
    let (s, c) = theta.sin_cos();
    let (o, l) = (F::ZERO, F::ONE);
    Mat3::from_rows([[c, -s, o], [s, c, o], [o, o, l]])
}

/// The elementary rotation about `axis`.
pub fn rotation_about<F: Float>(axis: Axis, theta: F) -> Mat3<F> {
    match axis {
        Axis::X => rotation_x(theta),
        Axis::Y => rotation_y(theta),
        Axis::Z => rotation_z(theta),
    }
}
