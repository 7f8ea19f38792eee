//! Batched quaternion algebra: product, conjugate, inverse, normalize, dot, length.
//!
//! Error bounds against the f64 reference on unit inputs (see the README's table):
//! product ≤ 1e-6 absolute per component, normalize ≤ 1e-6 (deterministic and fast).

use super::algebra;
use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{Quats, QuatsMut, expect_len};
use crate::{Error, Kernels};

struct Mul<'a> {
    a: Quats<'a>,
    b: Quats<'a>,
    out: QuatsMut<'a>,
}

impl Kernel for Mul<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [ax, ay, az, aw] = self.a.c;
        let [bx, by, bz, bw] = self.b.c;
        lanes::map(
            s,
            [ax, ay, az, aw, bx, by, bz, bw],
            self.out.c,
            #[inline(always)]
            |[ax, ay, az, aw, bx, by, bz, bw]| {
                algebra::quat_mul([ax, ay, az, aw], [bx, by, bz, bw])
            },
        );
    }
}

struct Conjugate<'a> {
    q: Quats<'a>,
    out: QuatsMut<'a>,
}

impl Kernel for Conjugate<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.q.c,
            self.out.c,
            #[inline(always)]
            |[x, y, z, w]| [-x, -y, -z, w],
        );
    }
}

struct Inverse<'a> {
    q: Quats<'a>,
    out: QuatsMut<'a>,
}

impl Kernel for Inverse<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.q.c,
            self.out.c,
            #[inline(always)]
            |q| {
                let r = P::recip(algebra::quat_dot(q, q));
                let [x, y, z, w] = q;
                [-x * r, -y * r, -z * r, w * r]
            },
        );
    }
}

struct Normalize<'a> {
    q: Quats<'a>,
    out: QuatsMut<'a>,
}

impl Kernel for Normalize<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.q.c,
            self.out.c,
            #[inline(always)]
            |q| algebra::quat_normalize::<_, P>(q),
        );
    }
}

struct Dot<'a> {
    a: Quats<'a>,
    b: Quats<'a>,
    out: &'a mut [f32],
}

impl Kernel for Dot<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [ax, ay, az, aw] = self.a.c;
        let [bx, by, bz, bw] = self.b.c;
        lanes::map(
            s,
            [ax, ay, az, aw, bx, by, bz, bw],
            [self.out],
            #[inline(always)]
            |[ax, ay, az, aw, bx, by, bz, bw]| {
                [algebra::quat_dot([ax, ay, az, aw], [bx, by, bz, bw])]
            },
        );
    }
}

struct Length<'a> {
    q: Quats<'a>,
    out: &'a mut [f32],
}

impl Kernel for Length<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.q.c,
            [self.out],
            #[inline(always)]
            |q| [algebra::quat_dot(q, q).sqrt()],
        );
    }
}

impl Kernels {
    /// `out[i] = a[i] * b[i]`, the Hamilton product: rotates by `b[i]` first, then `a[i]`.
    ///
    /// All three batches must have the same length ([`Error::LengthMismatch`] otherwise,
    /// before anything is written). Non-unit inputs are multiplied as they are. `out` may
    /// not alias the inputs (the borrow checker sees to that).
    pub fn quat_mul(&self, a: Quats<'_>, b: Quats<'_>, out: QuatsMut<'_>) -> Result<(), Error> {
        expect_len("b", a.len(), b.len())?;
        expect_len("out", a.len(), out.len())?;
        self.run(Mul { a, b, out });
        Ok(())
    }

    /// `out[i] = q[i]*`, the conjugate `w − x i − y j − z k` (the inverse rotation of a unit
    /// quaternion).
    pub fn quat_conjugate(&self, q: Quats<'_>, out: QuatsMut<'_>) -> Result<(), Error> {
        expect_len("out", q.len(), out.len())?;
        self.run(Conjugate { q, out });
        Ok(())
    }

    /// `out[i] = q[i]* / |q[i]|²`, the multiplicative inverse of any non-zero quaternion.
    /// The zero quaternion gives non-finite components.
    ///
    /// Range: `|q|²` is computed in f32, so the result is accurate for `1e-18 ≤ |q| ≤ 1e18`.
    /// Beyond about 1.8e19 `|q|²` overflows to +∞ and the deterministic mode gives zero
    /// components; below about 1e-19 it is subnormal or zero and the result loses precision
    /// or is non-finite. The fast mode's reciprocal estimate treats a subnormal as zero, so
    /// there those inputs give non-finite components. Never a panic.
    pub fn quat_inverse(&self, q: Quats<'_>, out: QuatsMut<'_>) -> Result<(), Error> {
        expect_len("out", q.len(), out.len())?;
        self.run(Inverse { q, out });
        Ok(())
    }

    /// `out[i] = q[i] / |q[i]|`. The zero quaternion gives NaN; NaN in gives NaN out.
    ///
    /// Range: `|q|²` is computed in f32 without rescaling (rescaling would cost a quarter of
    /// the kernel's time for inputs no caller has), so the result is accurate (≤ 1e-6) for
    /// `1e-18 ≤ |q| ≤ 1e18`. Beyond about 1.8e19 `|q|²` overflows to +∞ and the result is
    /// zero (deterministic mode) or NaN (fast mode); below about 1e-19 `|q|²` is subnormal:
    /// the deterministic mode loses precision (still finite, not unit), and the fast mode's
    /// `1/√x` estimate treats the subnormal as zero and gives non-finite components. Never a
    /// panic; `tests/kernels_quat.rs` checks these results.
    pub fn quat_normalize(&self, q: Quats<'_>, out: QuatsMut<'_>) -> Result<(), Error> {
        expect_len("out", q.len(), out.len())?;
        self.run(Normalize { q, out });
        Ok(())
    }

    /// `out[i] = a[i] · b[i]`, the four-dimensional dot product.
    pub fn quat_dot(&self, a: Quats<'_>, b: Quats<'_>, out: &mut [f32]) -> Result<(), Error> {
        expect_len("b", a.len(), b.len())?;
        expect_len("out", a.len(), out.len())?;
        self.run(Dot { a, b, out });
        Ok(())
    }

    /// `out[i] = |q[i]|`, the norm.
    pub fn quat_length(&self, q: Quats<'_>, out: &mut [f32]) -> Result<(), Error> {
        expect_len("out", q.len(), out.len())?;
        self.run(Length { q, out });
        Ok(())
    }
}
