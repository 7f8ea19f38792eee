//! Batched orthonormalisation of nearly-rotation 3×3 matrices.
//!
//! Error bound against the f64 reference (see the README's table), deterministic and fast
//! mode: ≤ 1e-6 absolute per entry for matrices within 0.1 per entry of a rotation. In the
//! deterministic mode the result is also bit for bit the f32 reference's.

use super::algebra;
use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{Mat3s, Mat3sMut, expect_len};
use crate::{Error, Kernels};

/// `v / |v|` as the reference computes it: `v · (1 / sqrt(v · v))`.
#[inline(always)]
fn normalize<V: Vector, P: Precision>(v: [V; 3]) -> [V; 3] {
    let r = P::rsqrt(P::mul_add(v[2], v[2], P::mul_add(v[1], v[1], v[0] * v[0])));
    [v[0] * r, v[1] * r, v[2] * r]
}

/// Gram–Schmidt on the first two columns, the third their cross product (column-major
/// entries in and out), in the reference's operation order.
#[inline(always)]
fn gram_schmidt<V: Vector, P: Precision>(m: [V; 9]) -> [V; 9] {
    let [m00, m10, m20, m01, m11, m21, ..] = m;
    let e0 = normalize::<V, P>([m00, m10, m20]);
    let d = P::mul_add(m21, e0[2], P::mul_add(m11, e0[1], m01 * e0[0]));
    let u = [m01 - e0[0] * d, m11 - e0[1] * d, m21 - e0[2] * d];
    let e1 = normalize::<V, P>(u);
    let e2 = algebra::cross(e0, e1);
    [e0[0], e0[1], e0[2], e1[0], e1[1], e1[2], e2[0], e2[1], e2[2]]
}

struct Orthonormalize<'a> {
    m: Mat3s<'a>,
    out: Mat3sMut<'a>,
}

impl Kernel for Orthonormalize<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        // A closure marked `#[inline(always)]`, not the function item itself: that would be
        // called through a shim that is not inlined into the backend's target features.
        lanes::map(
            s,
            self.m.c,
            self.out.c,
            #[inline(always)]
            |[m00, m10, m20, m01, m11, m21, m02, m12, m22]| {
                gram_schmidt::<S::V, P>([m00, m10, m20, m01, m11, m21, m02, m12, m22])
            },
        );
    }
}

impl Kernels {
    /// `out[i]` = a rotation near `m[i]`, by Gram–Schmidt on the columns `c0, c1, c2` (the
    /// reference's `orthonormalize`, with the same operation order):
    ///
    /// ```text
    /// e0 = c0 / |c0|
    /// e1 = u / |u|,   u = c1 − (c1 · e0) e0
    /// e2 = e0 × e1
    /// ```
    ///
    /// The result has columns `e0, e1, e2`: orthonormal with `det = +1` by construction. The
    /// first column keeps its direction, the second stays in the plane of the first two, and
    /// the third column of `m` is not read at all (a reflection comes back with its third
    /// column flipped). Not the closest rotation in the Frobenius sense, but a slightly
    /// perturbed rotation moves by about the size of the perturbation.
    ///
    /// Degenerate input never panics: a zero first column, or a second column parallel to
    /// the first such that `u` comes out exactly zero, gives NaN entries (in the fast mode
    /// the refined reciprocal square root may leave rounding noise in `u` instead, and the
    /// result is then meaningless). Columns are not rescaled. One longer than about 1.84e19
    /// (`√f32::MAX`: `|c|²` overflows) gives ±0 in all nine entries where `1/√|c|²` is exact
    /// (the deterministic mode on every backend, as in the f32 reference, and the scalar and
    /// simd128 fast modes) and NaN in all nine where it is an estimate refined by a Newton
    /// step (`∞·0`: the SSE2, AVX2, AVX-512 and NEON fast modes). One shorter than about
    /// 1.08e-19 (`√f32::MIN_POSITIVE`: `|c|²` subnormal) gives non-finite entries in the SSE2
    /// and AVX2 fast modes, whose estimate takes a subnormal as 0; elsewhere the accuracy
    /// degrades gradually (measured on rotations: ≤ 1e-6 down to about 4e-20, 5.3e-20 for
    /// AVX-512 fast; about 1e-3 at 1e-21; up to 0.6 near 5e-23, 3 for AVX-512 fast, not
    /// orthonormal) until the squares underflow to 0, which gives NaN entries (for some
    /// columns below about 4.5e-23, every column below about 2.6e-23). NaN in the first
    /// column gives NaN in all nine entries, NaN in the second the last six; an infinite
    /// component of the first column gives NaN in that entry of `e0` (its finite entries
    /// become ±0, a finite number over an infinite length, in the deterministic mode and the
    /// scalar and simd128 fast modes; NaN in the SSE2, AVX2, AVX-512 and NEON fast modes,
    /// whose refined `1/√∞` estimate is `0·∞`) and in all of `e1` and `e2`; an infinite
    /// second column gives non-finite or meaningless entries. Never a panic. Error bound:
    /// ≤ 1e-6 absolute per entry for matrices within 0.1 per entry of a rotation (the error
    /// grows like `1e-7 / sin α` as the angle `α` between the first two columns shrinks). In
    /// the deterministic mode the bits are those of the f32 reference.
    pub fn orthonormalize(&self, m: Mat3s<'_>, out: Mat3sMut<'_>) -> Result<(), Error> {
        expect_len("out", m.len(), out.len())?;
        self.run(Orthonormalize { m, out });
        Ok(())
    }
}
