//! 2- and 3-component vectors for the reference path.

use super::Float;
use core::ops::{Add, Mul, Neg, Sub};

/// A 2D vector (or point) `(x, y)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2<F> {
    /// x component.
    pub x: F,
    /// y component.
    pub y: F,
}

/// A 3D vector (or point) `(x, y, z)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3<F> {
    /// x component.
    pub x: F,
    /// y component.
    pub y: F,
    /// z component.
    pub z: F,
}

impl<F: Float> Vec2<F> {
    /// The vector `(x, y)`.
    pub const fn new(x: F, y: F) -> Self {
        Vec2 { x, y }
    }
    /// The zero vector.
    pub const fn zero() -> Self {
        Vec2 { x: F::ZERO, y: F::ZERO }
    }
    /// `x·x' + y·y'`.
    pub fn dot(self, o: Self) -> F {
        self.x * o.x + self.y * o.y
    }
    /// Euclidean length.
    pub fn length(self) -> F {
        self.dot(self).sqrt()
    }
    /// Components as an array `[x, y]`.
    pub const fn to_array(self) -> [F; 2] {
        [self.x, self.y]
    }
}

impl<F: Float> Vec3<F> {
    /// The vector `(x, y, z)`.
    pub const fn new(x: F, y: F, z: F) -> Self {
        Vec3 { x, y, z }
    }
    /// The zero vector.
    pub const fn zero() -> Self {
        Vec3 { x: F::ZERO, y: F::ZERO, z: F::ZERO }
    }
    /// The unit vector along `+x`.
    pub const fn unit_x() -> Self {
        Vec3 { x: F::ONE, y: F::ZERO, z: F::ZERO }
    }
    /// The unit vector along `+y`.
    pub const fn unit_y() -> Self {
        Vec3 { x: F::ZERO, y: F::ONE, z: F::ZERO }
    }
    /// The unit vector along `+z`.
    pub const fn unit_z() -> Self {
        Vec3 { x: F::ZERO, y: F::ZERO, z: F::ONE }
    }
    /// From `[x, y, z]`.
    pub const fn from_array(a: [F; 3]) -> Self {
        Vec3 { x: a[0], y: a[1], z: a[2] }
    }
    /// Components as an array `[x, y, z]`.
    pub const fn to_array(self) -> [F; 3] {
        [self.x, self.y, self.z]
    }
    /// Dot product.
    pub fn dot(self, o: Self) -> F {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product `self × o` (right-handed: `x × y = z`).
    pub fn cross(self, o: Self) -> Self {
        Vec3 {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
    /// Euclidean length.
    pub fn length(self) -> F {
        self.dot(self).sqrt()
    }
    /// `self / |self|`; the zero vector gives NaN components.
    pub fn normalize(self) -> Self {
        self * (F::ONE / self.length())
    }
    /// Component-wise product.
    pub fn mul_elementwise(self, o: Self) -> Self {
        Vec3 { x: self.x * o.x, y: self.y * o.y, z: self.z * o.z }
    }
    /// Largest absolute difference of the components.
    pub fn max_abs_diff(self, o: Self) -> F {
        (self.x - o.x).abs().max((self.y - o.y).abs()).max((self.z - o.z).abs())
    }
}

macro_rules! impl_vec_ops {
    ($V:ident { $($c:ident),+ }) => {
        impl<F: Float> Add for $V<F> {
            type Output = Self;
            fn add(self, o: Self) -> Self { $V { $($c: self.$c + o.$c),+ } }
        }
        impl<F: Float> Sub for $V<F> {
            type Output = Self;
            fn sub(self, o: Self) -> Self { $V { $($c: self.$c - o.$c),+ } }
        }
        impl<F: Float> Neg for $V<F> {
            type Output = Self;
            fn neg(self) -> Self { $V { $($c: -self.$c),+ } }
        }
        impl<F: Float> Mul<F> for $V<F> {
            type Output = Self;
            fn mul(self, s: F) -> Self { $V { $($c: self.$c * s),+ } }
        }
    };
}
impl_vec_ops!(Vec2 { x, y });
impl_vec_ops!(Vec3 { x, y, z });
