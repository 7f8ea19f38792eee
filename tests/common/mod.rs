//! Shared strategies and comparisons for the integration tests.
//! Each test file uses only part of this module.
#![allow(dead_code)]

use proptest::prelude::*;
use quatlanes::reference::{Mat3, Quat, Vec3};

/// Angles in `[-4π, 4π]`.
pub fn angle() -> impl Strategy<Value = f64> {
    -4.0 * core::f64::consts::PI..4.0 * core::f64::consts::PI
}

/// Unit vectors, uniform on the sphere (normalised Gaussian-like cube samples).
pub fn unit_vec3() -> impl Strategy<Value = Vec3<f64>> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("not too short", |(x, y, z)| x * x + y * y + z * z > 1e-4)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
}

/// Vectors with components in `[-10, 10]`.
pub fn vec3() -> impl Strategy<Value = Vec3<f64>> {
    (-10.0f64..10.0, -10.0f64..10.0, -10.0f64..10.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Unit quaternions, with both signs of `w`.
pub fn unit_quat() -> impl Strategy<Value = Quat<f64>> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("not too short", |(w, x, y, z)| w * w + x * x + y * y + z * z > 1e-4)
        .prop_map(|(w, x, y, z)| Quat::new(w, x, y, z).normalize())
}

/// Rotation matrices of random unit quaternions.
pub fn rotation() -> impl Strategy<Value = Mat3<f64>> {
    unit_quat().prop_map(Quat::to_mat3)
}

/// Distance between two rotations given as quaternions, blind to the sign: `min(|a−b|, |a+b|)`.
pub fn quat_distance(a: Quat<f64>, b: Quat<f64>) -> f64 {
    a.max_abs_diff(b).min(a.max_abs_diff(-b))
}

/// How many random inputs an accuracy test whose full size is `full` draws: `full`, unless the
/// environment variable `QUATLANES_SAMPLES` is a smaller whole number, then that many. Only
/// for emulated targets (`.ci/cross` sets it under qemu and Node.js's WASI, where the 10⁶-input
/// loops would take many minutes); native runs, and the README's measured maxima, use the
/// full size.
pub fn samples(full: usize) -> usize {
    std::env::var("QUATLANES_SAMPLES")
        .ok()
        .and_then(|s| s.trim().parse::<usize>().ok())
        .map_or(full, |cap| full.min(cap.max(1)))
}

pub mod catalogue;
pub mod soa;
