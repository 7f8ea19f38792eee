//! Batched sine/cosine, arc tangent, arc sine and arc cosine through the crate's own
//! polynomials (`lanes::math`): one generic body, the same bits on every backend.
//!
//! The polynomials use only correctly rounded basic operations, never FMA or estimates, so
//! these entry points give bit-identical results on every backend in **both** modes (the
//! fast mode has nothing to speed up here). Error bounds, absolute, against the `f64`
//! functions of the same `f32` input (asserted by `tests/kernels_trig.rs`; measured maxima
//! in brackets):
//!
//! | operation            | inputs           | bound  | measured |
//! |----------------------|------------------|--------|----------|
//! | [`Kernels::sin_cos`] | `[−8π, 8π]`      | 1.0e-7 | 9.3e-8   |
//! | [`Kernels::sin_cos`] | `[−1e5, 1e5]`    | 1.5e-7 | 9.7e-8   |
//! | [`Kernels::atan2`]   | any finite       | 2.0e-7 | 1.8e-7   |
//! | [`Kernels::asin`]    | `[−1, 1]`        | 1.4e-7 | 1.3e-7   |
//! | [`Kernels::acos`]    | `[−1, 1]`        | 2.0e-7 | 2.0e-7   |

use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, math};
use crate::soa::expect_len;
use crate::{Error, Kernels};

struct SinCos<'a> {
    x: &'a [f32],
    sin: &'a mut [f32],
    cos: &'a mut [f32],
}

impl Kernel for SinCos<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            [self.x],
            [self.sin, self.cos],
            #[inline(always)]
            |[x]| {
                let (sin, cos) = math::sin_cos(x);
                [sin, cos]
            },
        );
    }
}

struct Atan2<'a> {
    y: &'a [f32],
    x: &'a [f32],
    out: &'a mut [f32],
}

impl Kernel for Atan2<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            [self.y, self.x],
            [self.out],
            #[inline(always)]
            |[y, x]| [math::atan2(y, x)],
        );
    }
}

struct Asin<'a> {
    x: &'a [f32],
    out: &'a mut [f32],
}

impl Kernel for Asin<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            [self.x],
            [self.out],
            #[inline(always)]
            |[x]| [math::asin(x)],
        );
    }
}

struct Acos<'a> {
    x: &'a [f32],
    out: &'a mut [f32],
}

impl Kernel for Acos<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            [self.x],
            [self.out],
            #[inline(always)]
            |[x]| [math::acos(x)],
        );
    }
}

impl Kernels {
    /// `sin[i] = sin(x[i])`, `cos[i] = cos(x[i])`, both from one range reduction.
    ///
    /// Error ≤ 1.0e-7 absolute on `[−8π, 8π]` and ≤ 1.5e-7 on `[−1e5, 1e5]` (the range
    /// reduction by π/2 is exact for `|x| < 102 943`). Beyond that the error grows with `|x|`
    /// (about 0.06 at `|x| = 10⁶`, where the input's own ulp is 0.06), but every finite input
    /// still gives a bounded, consistent pair: `(sin θ, cos θ)` of some `θ`, both in
    /// `[−1, 1]`, `sin² + cos² = 1` within 3e-7. NaN and ±∞ give NaN for both;
    /// `sin(±0) = ±0`, `cos(±0) = 1`.
    ///
    /// All three slices must have the same length ([`Error::LengthMismatch`] otherwise,
    /// before anything is written).
    pub fn sin_cos(&self, x: &[f32], sin: &mut [f32], cos: &mut [f32]) -> Result<(), Error> {
        expect_len("sin", x.len(), sin.len())?;
        expect_len("cos", x.len(), cos.len())?;
        self.run(SinCos { x, sin, cos });
        Ok(())
    }

    /// `out[i] = atan2(y[i], x[i])`, the angle of the point `(x, y)`, in `[−π, π]`.
    ///
    /// Error ≤ 2.0e-7 absolute for every pair of finite inputs (tiny and huge ones
    /// included: the result only depends on the ratio). The special cases are C99's:
    /// `atan2(±0, +0) = ±0`, `atan2(±0, −0) = ±π`, `atan2(±0, x < 0) = ±π`,
    /// `atan2(y ≠ 0, ±0) = ±π/2`, `atan2(±y, +∞) = ±0`, `atan2(±y, −∞) = ±π`,
    /// `atan2(±∞, finite) = ±π/2`, `atan2(±∞, +∞) = ±π/4`, `atan2(±∞, −∞) = ±3π/4`; NaN in
    /// either gives NaN.
    ///
    /// All three slices must have the same length ([`Error::LengthMismatch`] otherwise,
    /// before anything is written).
    pub fn atan2(&self, y: &[f32], x: &[f32], out: &mut [f32]) -> Result<(), Error> {
        expect_len("x", y.len(), x.len())?;
        expect_len("out", y.len(), out.len())?;
        self.run(Atan2 { y, x, out });
        Ok(())
    }

    /// `out[i] = asin(x[i])` in `[−π/2, π/2]`, as `atan2(x, sqrt((1 − x)(1 + x)))`.
    ///
    /// Error ≤ 1.4e-7 absolute on `[−1, 1]`; `asin(±1) = ±π/2`, `asin(±0) = ±0`; NaN for
    /// `|x| > 1` (the next `f32` after 1 included), ±∞ and NaN.
    ///
    /// Both slices must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn asin(&self, x: &[f32], out: &mut [f32]) -> Result<(), Error> {
        expect_len("out", x.len(), out.len())?;
        self.run(Asin { x, out });
        Ok(())
    }

    /// `out[i] = acos(x[i])` in `[0, π]`, as `atan2(sqrt((1 − x)(1 + x)), x)`.
    ///
    /// Error ≤ 2.0e-7 absolute on `[−1, 1]`; `acos(1) = 0`, `acos(−1) = π` (the nearest
    /// `f32`); NaN for `|x| > 1` (the next `f32` after 1 included), ±∞ and NaN.
    ///
    /// Both slices must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn acos(&self, x: &[f32], out: &mut [f32]) -> Result<(), Error> {
        expect_len("out", x.len(), out.len())?;
        self.run(Acos { x, out });
        Ok(())
    }
}
