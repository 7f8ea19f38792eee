//! Batched quaternion ↔ rotation matrix and quaternion → 3×4 affine conversions.
//!
//! Error bounds against the f64 reference (see the README's table), deterministic and fast
//! mode: quaternion → matrix and → affine ≤ 1e-6 absolute per entry on unit quaternions;
//! matrix → quaternion ≤ 1e-6 absolute per component on rotation matrices.

use super::algebra;
use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{AffinesMut, Mat3s, Mat3sMut, Quats, QuatsMut, expect_len};
use crate::{Error, Kernels};

struct ToMat3<'a> {
    q: Quats<'a>,
    out: Mat3sMut<'a>,
}

impl Kernel for ToMat3<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        // A closure marked `#[inline(always)]`, not the function item itself: that would be
        // called through a shim that is not inlined into the backend's target features.
        lanes::map(
            s,
            self.q.c,
            self.out.c,
            #[inline(always)]
            |[x, y, z, w]| algebra::quat_to_mat3([x, y, z, w]),
        );
    }
}

struct ToAffine<'a> {
    q: Quats<'a>,
    out: AffinesMut<'a>,
}

impl Kernel for ToAffine<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.q.c,
            self.out.c,
            #[inline(always)]
            |q| {
                let [m00, m10, m20, m01, m11, m21, m02, m12, m22] = algebra::quat_to_mat3(q);
                let o = q[0].splat_like(0.0);
                [m00, m10, m20, m01, m11, m21, m02, m12, m22, o, o, o]
            },
        );
    }
}

/// The unit quaternion `[x, y, z, w]` of a rotation matrix (column-major entries), branch
/// free: Shepperd's choice among `tr R`, `m00`, `m11`, `m22` made by compare and select, in
/// the same order and with the same ties as the reference's `Quat::from_mat3`.
///
/// The selected row of the symmetric matrix
/// ```text
/// | 1+tr   m21−m12        m02−m20        m10−m01       |
/// | ·      1+m00−m11−m22  m01+m10        m02+m20       |
/// | ·      ·              1−m00+m11−m22  m12+m21       |
/// | ·      ·              ·              1−m00−m11+m22 |
/// ```
/// is `4c·(w, x, y, z)` with `c` the component taken from the diagonal (`4c² ≥ 1` for a
/// rotation), so one normalisation — one square root and one division — gives the
/// quaternion, and the sign is flipped to `w ≥ 0`.
#[inline(always)]
pub(crate) fn mat3_to_quat<V: Vector, P: Precision>(m: [V; 9]) -> [V; 4] {
    let [m00, m10, m20, m01, m11, m21, m02, m12, m22] = m;
    let one = m00.splat_like(1.0);
    let tr = m00 + m11 + m22;
    let pick_w = tr.ge(m00) & tr.ge(m11) & tr.ge(m22);
    let pick_x = m00.ge(m11) & m00.ge(m22);
    let pick_y = m11.ge(m22);
    let (one_plus, one_minus) = (one + m00, one - m00);
    let dw = one + tr;
    let dx = one_plus - m11 - m22;
    let dy = one_minus + m11 - m22;
    let dz = one_minus - m11 + m22;
    let (a, b, c) = (m21 - m12, m02 - m20, m10 - m01);
    let (p, q, r) = (m01 + m10, m02 + m20, m12 + m21);
    let picks = [pick_w, pick_x, pick_y];
    let w = pick(picks, [dw, a, b, c]);
    let x = pick(picks, [a, dx, p, q]);
    let y = pick(picks, [b, p, dy, r]);
    let z = pick(picks, [c, q, r, dz]);
    let n2 = P::mul_add(w, w, P::mul_add(z, z, P::mul_add(y, y, x * x)));
    let s = P::rsqrt(n2);
    let s = V::select(w.lt(m00.splat_like(0.0)), -s, s);
    [x * s, y * s, z * s, w * s]
}

/// The first of `v`'s entries whose mask is set (the last if none is): `v[0]` where
/// `m[0]`, else `v[1]` where `m[1]`, else `v[2]` where `m[2]`, else `v[3]`.
#[inline(always)]
fn pick<V: Vector>(m: [V::Mask; 3], v: [V; 4]) -> V {
    V::select(m[0], v[0], V::select(m[1], v[1], V::select(m[2], v[2], v[3])))
}

struct FromMat3<'a> {
    m: Mat3s<'a>,
    out: QuatsMut<'a>,
}

impl Kernel for FromMat3<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            self.m.c,
            self.out.c,
            #[inline(always)]
            |[m00, m10, m20, m01, m11, m21, m02, m12, m22]| {
                mat3_to_quat::<S::V, P>([m00, m10, m20, m01, m11, m21, m02, m12, m22])
            },
        );
    }
}

impl Kernels {
    /// `out[i]` = the rotation matrix of the unit quaternion `q[i]` (column-major):
    ///
    /// ```text
    /// | 1−2(y²+z²)  2(xy−wz)    2(xz+wy)  |
    /// | 2(xy+wz)    1−2(x²+z²)  2(yz−wx)  |
    /// | 2(xz−wy)    2(yz+wx)    1−2(x²+y²)|
    /// ```
    ///
    /// so that `out[i] · v` equals [`rotate_vec3`](Kernels::rotate_vec3) for unit `q`. The
    /// norm is not checked: a non-unit `q` gives this formula's matrix, which is not a
    /// rotation (the reference's `Quat::to_mat3` does the same). NaN or ±∞ components give
    /// NaN or ±∞ entries, never a panic.
    ///
    /// Error bound: ≤ 1e-6 absolute per entry on unit quaternions.
    pub fn quat_to_mat3(&self, q: Quats<'_>, out: Mat3sMut<'_>) -> Result<(), Error> {
        expect_len("out", q.len(), out.len())?;
        self.run(ToMat3 { q, out });
        Ok(())
    }

    /// `out[i]` = the 3×4 affine `[R | 0]` with `R` the rotation matrix of `q[i]` as in
    /// [`quat_to_mat3`](Kernels::quat_to_mat3) and a zero translation. Same conventions and
    /// error bound.
    pub fn quat_to_affine(&self, q: Quats<'_>, out: AffinesMut<'_>) -> Result<(), Error> {
        expect_len("out", q.len(), out.len())?;
        self.run(ToAffine { q, out });
        Ok(())
    }

    /// `out[i]` = the unit quaternion of the rotation matrix `m[i]` (column-major), by a
    /// branch-free form of Shepperd's method: whichever of `tr R`, `m00`, `m11`, `m22` is the
    /// largest (ties and order as in the reference's `Quat::from_mat3`) selects which of
    /// `4w²`, `4x²`, `4y²`, `4z²` is taken from the diagonal, so it is accurate for every sign
    /// of the trace, including rotations by π.
    ///
    /// Sign: `w ≥ 0`, like the reference; at `w = 0` exactly (a rotation by π) the component
    /// taken from the diagonal is positive.
    ///
    /// The result is normalised, so a slightly non-orthogonal matrix `R + E` gives a unit
    /// quaternion within `O(‖E‖)` of `R`'s — the reference's `from_mat3` up to rounding,
    /// except where two of `tr R`, `m00`, `m11`, `m22` are within rounding of each other and
    /// f32 may pick the other candidate (also within `O(‖E‖)`) — not the nearest rotation's;
    /// orthonormalise first if that matters. NaN
    /// entries give NaN; entries beyond about 1e18 in magnitude overflow the normalisation
    /// and give zero or NaN components.
    ///
    /// Error bound: ≤ 1e-6 absolute per component on rotation matrices.
    pub fn mat3_to_quat(&self, m: Mat3s<'_>, out: QuatsMut<'_>) -> Result<(), Error> {
        expect_len("out", m.len(), out.len())?;
        self.run(FromMat3 { m, out });
        Ok(())
    }
}
