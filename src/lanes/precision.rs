//! The two precision modes a kernel is compiled for.
//!
//! `Exact` is the deterministic default: separate multiply and add, correctly rounded square
//! root and division, so every backend gives the same bits. `Fast` may fuse multiply-adds
//! and use refined hardware estimates; it is held to the reference within stated bounds
//! instead, and its bits may differ between ISAs.

use super::Vector;

/// How a kernel computes the few operations where speed and reproducibility disagree.
pub(crate) trait Precision: Copy {
    /// `a * b + c`.
    fn mul_add<V: Vector>(a: V, b: V, c: V) -> V;
    /// `1 / sqrt(x)`.
    fn rsqrt<V: Vector>(x: V) -> V;
    /// `1 / x`.
    fn recip<V: Vector>(x: V) -> V;
}

/// The deterministic mode: bit-identical on every backend.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Exact;

/// The fast mode: FMA and refined estimates where the backend has them.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Fast;

impl Precision for Exact {
    #[inline(always)]
    fn mul_add<V: Vector>(a: V, b: V, c: V) -> V {
        a * b + c
    }
    #[inline(always)]
    fn rsqrt<V: Vector>(x: V) -> V {
        x.splat_like(1.0) / x.sqrt()
    }
    #[inline(always)]
    fn recip<V: Vector>(x: V) -> V {
        x.splat_like(1.0) / x
    }
}

impl Precision for Fast {
    #[inline(always)]
    fn mul_add<V: Vector>(a: V, b: V, c: V) -> V {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn rsqrt<V: Vector>(x: V) -> V {
        x.rsqrt_fast()
    }
    #[inline(always)]
    fn recip<V: Vector>(x: V) -> V {
        x.recip_fast()
    }
}
