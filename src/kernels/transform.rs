//! Batched TRS → affine, and transforming points and directions by 3×4, 4×4 and 2D homogeneous matrices.
//!
//! Error bounds against the f64 reference (see the README's table), deterministic and fast
//! mode:
//! - TRS → affine: ≤ 1e-6 · |s_j| absolute on the entries of column `j` for unit rotations;
//!   the translation is copied exactly.
//! - Transforms: ≤ 1e-6 · (Σ_j |m_ij x_j| + |t_i|) absolute on component `i`, i.e. relative
//!   to the sum of the magnitudes of the terms (the only bound that survives cancellation);
//!   with the perspective divide, ≤ 1e-6 · (S_i + |out_i| · S_w) / |w'| where `S_i`, `S_w` are
//!   those sums for the row `i` and the `w` row.

use super::algebra;
use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{
    Affines, AffinesMut, Mat3s, Mat4s, Quats, Vec2s, Vec2sMut, Vec3s, Vec3sMut, expect_len,
};
use crate::{Error, Kernels};

/// `a0·x + a1·y + a2·z`, summed left to right (the reference's order).
#[inline(always)]
fn dot3<V: Vector, P: Precision>(a: [V; 3], v: [V; 3]) -> V {
    P::mul_add(a[2], v[2], P::mul_add(a[1], v[1], a[0] * v[0]))
}

/// `A v (+ t)` for the 3×4 affine with column-major entries `m` (the translation is added
/// last, as the reference's `m · (x, y, z, 1)` does).
#[inline(always)]
fn affine_apply<V: Vector, P: Precision, const POINT: bool>(m: [V; 12], v: [V; 3]) -> [V; 3] {
    let [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz] = m;
    let x = dot3::<V, P>([m00, m01, m02], v);
    let y = dot3::<V, P>([m10, m11, m12], v);
    let z = dot3::<V, P>([m20, m21, m22], v);
    if POINT { [x + tx, y + ty, z + tz] } else { [x, y, z] }
}

struct Trs<'a> {
    t: Vec3s<'a>,
    r: Quats<'a>,
    s: Vec3s<'a>,
    out: AffinesMut<'a>,
}

impl Kernel for Trs<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [tx, ty, tz] = self.t.c;
        let [qx, qy, qz, qw] = self.r.c;
        let [sx, sy, sz] = self.s.c;
        lanes::map(
            s,
            [tx, ty, tz, qx, qy, qz, qw, sx, sy, sz],
            self.out.c,
            #[inline(always)]
            |[tx, ty, tz, qx, qy, qz, qw, sx, sy, sz]| {
                algebra::trs_to_affine([tx, ty, tz], [qx, qy, qz, qw], [sx, sy, sz])
            },
        );
    }
}

struct AffineApply<'a, const POINT: bool> {
    m: Affines<'a>,
    p: Vec3s<'a>,
    out: Vec3sMut<'a>,
}

impl<const POINT: bool> Kernel for AffineApply<'_, POINT> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz] = self.m.c;
        let [x, y, z] = self.p.c;
        lanes::map(
            s,
            [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz, x, y, z],
            self.out.c,
            #[inline(always)]
            |[m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz, x, y, z]| {
                affine_apply::<S::V, P, POINT>(
                    [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz],
                    [x, y, z],
                )
            },
        );
    }
}

struct BroadcastApply<'a, const POINT: bool> {
    m: [f32; 12],
    p: Vec3s<'a>,
    out: Vec3sMut<'a>,
}

impl<const POINT: bool> Kernel for BroadcastApply<'_, POINT> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz] = self.m;
        let m = [
            s.splat(m00),
            s.splat(m10),
            s.splat(m20),
            s.splat(m01),
            s.splat(m11),
            s.splat(m21),
            s.splat(m02),
            s.splat(m12),
            s.splat(m22),
            s.splat(tx),
            s.splat(ty),
            s.splat(tz),
        ];
        lanes::map(
            s,
            self.p.c,
            self.out.c,
            #[inline(always)]
            |p| affine_apply::<S::V, P, POINT>(m, p),
        );
    }
}

struct Mat4Apply<'a, const POINT: bool> {
    m: Mat4s<'a>,
    p: Vec3s<'a>,
    out: Vec3sMut<'a>,
}

impl<const POINT: bool> Kernel for Mat4Apply<'_, POINT> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [m00, m10, m20, m30, m01, m11, m21, m31, m02, m12, m22, m32, m03, m13, m23, m33] =
            self.m.c;
        let [x, y, z] = self.p.c;
        if !POINT {
            // A direction ignores the translation column and the bottom row.
            lanes::map(
                s,
                [m00, m10, m20, m01, m11, m21, m02, m12, m22, x, y, z],
                self.out.c,
                #[inline(always)]
                |[m00, m10, m20, m01, m11, m21, m02, m12, m22, x, y, z]| {
                    let v = [x, y, z];
                    [
                        dot3::<S::V, P>([m00, m01, m02], v),
                        dot3::<S::V, P>([m10, m11, m12], v),
                        dot3::<S::V, P>([m20, m21, m22], v),
                    ]
                },
            );
            return;
        }
        lanes::map(
            s,
            [
                m00, m10, m20, m30, m01, m11, m21, m31, m02, m12, m22, m32, m03, m13, m23, m33, x,
                y, z,
            ],
            self.out.c,
            #[inline(always)]
            |[
                m00,
                m10,
                m20,
                m30,
                m01,
                m11,
                m21,
                m31,
                m02,
                m12,
                m22,
                m32,
                m03,
                m13,
                m23,
                m33,
                x,
                y,
                z,
            ]| {
                let v = [x, y, z];
                let px = dot3::<S::V, P>([m00, m01, m02], v) + m03;
                let py = dot3::<S::V, P>([m10, m11, m12], v) + m13;
                let pz = dot3::<S::V, P>([m20, m21, m22], v) + m23;
                let pw = dot3::<S::V, P>([m30, m31, m32], v) + m33;
                let r = P::recip(pw);
                [px * r, py * r, pz * r]
            },
        );
    }
}

struct Apply2d<'a, const POINT: bool> {
    m: Mat3s<'a>,
    p: Vec2s<'a>,
    out: Vec2sMut<'a>,
}

impl<const POINT: bool> Kernel for Apply2d<'_, POINT> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        // The bottom row (m20, m21, m22) is not read: no perspective divide.
        let [m00, m10, _, m01, m11, _, m02, m12, _] = self.m.c;
        let [x, y] = self.p.c;
        lanes::map(
            s,
            [m00, m10, m01, m11, m02, m12, x, y],
            self.out.c,
            #[inline(always)]
            |[m00, m10, m01, m11, m02, m12, x, y]| {
                let ox = P::mul_add(m01, y, m00 * x);
                let oy = P::mul_add(m11, y, m10 * x);
                if POINT { [ox + m02, oy + m12] } else { [ox, oy] }
            },
        );
    }
}

impl Kernels {
    /// `out[i]` = the 3×4 affine `T · R · S` of the translation `t[i]`, the unit quaternion
    /// `r[i]` and the per-axis scale `s[i]` (the glTF node convention): scale first, then
    /// rotate, then translate, so `out[i] · p = t + R (s ⊙ p)`. The linear part is
    /// `R · diag(s)` with `R` as in [`quat_to_mat3`](Kernels::quat_to_mat3); the translation
    /// is copied exactly.
    ///
    /// The norm of `r` is not checked or corrected (a non-unit `r` gives `quat_to_mat3`'s
    /// non-rotation). Negative and zero scales are taken as they are. NaN or ±∞ in an input
    /// gives NaN or ±∞ in the entries it reaches, never a panic.
    ///
    /// Error bound: ≤ 1e-6 · |s_j| absolute on the entries of column `j`, for unit `r`.
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn trs_to_affine(
        &self,
        t: Vec3s<'_>,
        r: Quats<'_>,
        s: Vec3s<'_>,
        out: AffinesMut<'_>,
    ) -> Result<(), Error> {
        expect_len("r", t.len(), r.len())?;
        expect_len("s", t.len(), s.len())?;
        expect_len("out", t.len(), out.len())?;
        self.run(Trs { t, r, s, out });
        Ok(())
    }

    /// `out[i] = A[i] p[i] + t[i]`: the point `p[i]` transformed by the 3×4 affine `m[i]`,
    /// i.e. `m · (x, y, z, 1)` (the reference's `transform_point3`).
    ///
    /// Non-finite entries propagate as IEEE arithmetic does (NaN, or ±∞, or NaN from
    /// `∞ − ∞` or `0 · ∞`), never a panic. Error bound: ≤ 1e-6 · (Σ_j |m_ij p_j| + |t_i|)
    /// absolute on component `i`. All batches must have the same length
    /// ([`Error::LengthMismatch`] otherwise, before anything is written).
    pub fn transform_points(
        &self,
        m: Affines<'_>,
        p: Vec3s<'_>,
        out: Vec3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("p", m.len(), p.len())?;
        expect_len("out", m.len(), out.len())?;
        self.run(AffineApply::<true> { m, p, out });
        Ok(())
    }

    /// `out[i] = A[i] d[i]`: the direction `d[i]` transformed by the linear part of the 3×4
    /// affine `m[i]`, i.e. `m · (x, y, z, 0)`; the translation has no effect (the reference's
    /// `transform_direction3`). Not suitable for surface normals under non-uniform scale or
    /// shear (those need the inverse transpose). Same non-finite behaviour, bound (without
    /// the `|t_i|` term) and errors as [`transform_points`](Kernels::transform_points).
    pub fn transform_directions(
        &self,
        m: Affines<'_>,
        d: Vec3s<'_>,
        out: Vec3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("d", m.len(), d.len())?;
        expect_len("out", m.len(), out.len())?;
        self.run(AffineApply::<false> { m, p: d, out });
        Ok(())
    }

    /// `out[i] = A p[i] + t`: every point transformed by the one 3×4 affine `m`, given as
    /// its 12 column-major entries `[m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz]`
    /// (glam's `Affine3A::to_cols_array`). The same bits as
    /// [`transform_points`](Kernels::transform_points) with `m` repeated; same bound.
    pub fn transform_points_broadcast(
        &self,
        m: &[f32; 12],
        p: Vec3s<'_>,
        out: Vec3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("out", p.len(), out.len())?;
        self.run(BroadcastApply::<true> { m: *m, p, out });
        Ok(())
    }

    /// `out[i] = A d[i]`: every direction transformed by the linear part of the one 3×4
    /// affine `m` (12 column-major entries, as in
    /// [`transform_points_broadcast`](Kernels::transform_points_broadcast)). The same bits
    /// as [`transform_directions`](Kernels::transform_directions) with `m` repeated.
    pub fn transform_directions_broadcast(
        &self,
        m: &[f32; 12],
        d: Vec3s<'_>,
        out: Vec3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("out", d.len(), out.len())?;
        self.run(BroadcastApply::<false> { m: *m, p: d, out });
        Ok(())
    }

    /// `out[i] = (x', y', z') / w'` with `(x', y', z', w') = m[i] · (p, 1)`: the point `p[i]`
    /// transformed by the full 4×4 matrix `m[i]` (column-major) followed by the perspective
    /// divide, computed as one reciprocal `1 / w'` and three products.
    ///
    /// For an affine matrix (bottom row `0 0 0 1`) `w' = 1` and, in the deterministic mode,
    /// the divide is exact: the result is then the bits of
    /// [`transform_points`](Kernels::transform_points) and the reference's
    /// `transform_point3`, which drops `w'` (the fast mode's refined reciprocal may be an
    /// ulp off). `w' = 0` (a point on the
    /// camera plane) gives ±∞ or NaN; non-finite entries propagate; never a panic.
    ///
    /// Error bound: ≤ 1e-6 · (S_i + |out_i| · S_w) / |w'| absolute on component `i`, where
    /// `S_i = Σ_j |m_ij p_j| + |m_i3|` and `S_w` the same for the bottom row.
    pub fn transform_points_mat4(
        &self,
        m: Mat4s<'_>,
        p: Vec3s<'_>,
        out: Vec3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("p", m.len(), p.len())?;
        expect_len("out", m.len(), out.len())?;
        self.run(Mat4Apply::<true> { m, p, out });
        Ok(())
    }

    /// `out[i]` = the first three components of `m[i] · (d, 0)`: the direction `d[i]`
    /// transformed by the upper-left 3×3 block of the 4×4 matrix `m[i]`, without any divide
    /// (the reference's `transform_direction3`); the translation column and the bottom row
    /// are not read. Same bound as [`transform_directions`](Kernels::transform_directions).
    pub fn transform_directions_mat4(
        &self,
        m: Mat4s<'_>,
        d: Vec3s<'_>,
        out: Vec3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("d", m.len(), d.len())?;
        expect_len("out", m.len(), out.len())?;
        self.run(Mat4Apply::<false> { m, p: d, out });
        Ok(())
    }

    /// `out[i]` = the first two components of `m[i] · (x, y, 1)`: the 2D point `p[i]`
    /// transformed by the homogeneous 3×3 matrix `m[i]` (column-major; the translation is
    /// the third column `m02, m12`). Like the reference's `transform_point2`, the third
    /// component is dropped without a perspective divide, which is exact for affine matrices
    /// (bottom row `0 0 1`); the bottom row is not read.
    ///
    /// Non-finite entries propagate; never a panic. Error bound: ≤ 1e-6 · (Σ_j |m_ij p_j| +
    /// |m_i2|) absolute on component `i`. All batches must have the same length
    /// ([`Error::LengthMismatch`] otherwise, before anything is written).
    pub fn transform_points_2d(
        &self,
        m: Mat3s<'_>,
        p: Vec2s<'_>,
        out: Vec2sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("p", m.len(), p.len())?;
        expect_len("out", m.len(), out.len())?;
        self.run(Apply2d::<true> { m, p, out });
        Ok(())
    }

    /// `out[i]` = the first two components of `m[i] · (x, y, 0)`: the 2D direction `d[i]`
    /// transformed by the linear part of the homogeneous 3×3 matrix `m[i]`; the translation
    /// has no effect (the reference's `transform_direction2`). Same conventions and bound as
    /// [`transform_points_2d`](Kernels::transform_points_2d), without the translation term.
    pub fn transform_directions_2d(
        &self,
        m: Mat3s<'_>,
        d: Vec2s<'_>,
        out: Vec2sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("d", m.len(), d.len())?;
        expect_len("out", m.len(), out.len())?;
        self.run(Apply2d::<false> { m, p: d, out });
        Ok(())
    }
}
