//! The one small float trait the reference path is generic over: `f32` and `f64`, with
//! `libm` for everything `core` does not provide.

use core::fmt::{Debug, Display};
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number type for the reference path: implemented for `f32` and `f64`.
///
/// The `f64` instance is the accuracy oracle for every `f32` kernel.
pub trait Float:
    Copy
    + Debug
    + Display
    + Default
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 2.
    const TWO: Self;
    /// 1/2.
    const HALF: Self;
    /// π.
    const PI: Self;
    /// π/2.
    const FRAC_PI_2: Self;
    /// The machine epsilon (distance from 1 to the next value).
    const EPSILON: Self;

    /// The nearest value to `v`.
    fn from_f64(v: f64) -> Self;
    /// The value, widened to `f64` (exact).
    fn to_f64(self) -> f64;
    /// Square root (NaN for negative input).
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// Arc sine, in `[−π/2, π/2]`.
    fn asin(self) -> Self;
    /// Arc cosine, in `[0, π]`.
    fn acos(self) -> Self;
    /// Arc tangent of `self / x`, in `(−π, π]`.
    fn atan2(self, x: Self) -> Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self` with the sign of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// True for NaN.
    fn is_nan(self) -> bool;
    /// True for finite values.
    fn is_finite(self) -> bool;

    /// `(sin, cos)`.
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    /// The smaller of two values; NaN if either is NaN is not promised.
    fn min(self, other: Self) -> Self {
        if other < self { other } else { self }
    }
    /// The larger of two values.
    fn max(self, other: Self) -> Self {
        if other > self { other } else { self }
    }
    /// `self` limited to `[lo, hi]`; NaN stays NaN.
    fn clamp(self, lo: Self, hi: Self) -> Self {
        if self < lo {
            lo
        } else if self > hi {
            hi
        } else {
            self
        }
    }
}

macro_rules! impl_float {
    ($t:ident, $libm_suffix:ident) => {
        impl Float for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const TWO: Self = 2.0;
            const HALF: Self = 0.5;
            const PI: Self = core::$t::consts::PI;
            const FRAC_PI_2: Self = core::$t::consts::FRAC_PI_2;
            const EPSILON: Self = $t::EPSILON;

            #[inline]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn abs(self) -> Self {
                $t::abs(self)
            }
            #[inline]
            fn copysign(self, sign: Self) -> Self {
                $t::copysign(self, sign)
            }
            #[inline]
            fn is_nan(self) -> bool {
                $t::is_nan(self)
            }
            #[inline]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
            impl_float!(@libm $libm_suffix);
        }
    };
    (@libm f32) => {
        fn sqrt(self) -> Self { libm::sqrtf(self) }
        fn sin(self) -> Self { libm::sinf(self) }
        fn cos(self) -> Self { libm::cosf(self) }
        fn tan(self) -> Self { libm::tanf(self) }
        fn asin(self) -> Self { libm::asinf(self) }
        fn acos(self) -> Self { libm::acosf(self) }
        fn atan2(self, x: Self) -> Self { libm::atan2f(self, x) }
        fn exp(self) -> Self { libm::expf(self) }
        fn ln(self) -> Self { libm::logf(self) }
    };
    (@libm f64) => {
        fn sqrt(self) -> Self { libm::sqrt(self) }
        fn sin(self) -> Self { libm::sin(self) }
        fn cos(self) -> Self { libm::cos(self) }
        fn tan(self) -> Self { libm::tan(self) }
        fn asin(self) -> Self { libm::asin(self) }
        fn acos(self) -> Self { libm::acos(self) }
        fn atan2(self, x: Self) -> Self { libm::atan2(self, x) }
        fn exp(self) -> Self { libm::exp(self) }
        fn ln(self) -> Self { libm::log(self) }
    };
}

impl_float!(f32, f32);
impl_float!(f64, f64);
