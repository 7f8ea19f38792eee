//! Batched rotation of vectors by quaternions, and its inverse.
//!
//! Error bound against the f64 reference (see the README's table): ≤ 1e-6 absolute per
//! component for unit quaternions and vectors with `|v| ≤ 1` (the error scales with `|v|`),
//! deterministic and fast mode.

use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{Quats, Vec3s, Vec3sMut, expect_len};
use crate::{Error, Kernels};

/// `q (0, v) q*` for any quaternion `q`: `|q|² v + w t + u × t` with `u` the vector part and
/// `t = 2 (u × v)`. For a unit `q` it is the rotation of `v`; otherwise the rotation scaled by
/// `|q|²`, exactly as the reference's sandwich product.
#[inline(always)]
fn sandwich<V: Vector, P: Precision>(q: [V; 4], v: [V; 3]) -> [V; 3] {
    let [x, y, z, w] = q;
    let n2 = P::mul_add(w, w, P::mul_add(z, z, P::mul_add(y, y, x * x)));
    let c = [y * v[2] - z * v[1], z * v[0] - x * v[2], x * v[1] - y * v[0]];
    let t = [c[0] + c[0], c[1] + c[1], c[2] + c[2]];
    let ut = [y * t[2] - z * t[1], z * t[0] - x * t[2], x * t[1] - y * t[0]];
    [
        P::mul_add(w, t[0], P::mul_add(n2, v[0], ut[0])),
        P::mul_add(w, t[1], P::mul_add(n2, v[1], ut[1])),
        P::mul_add(w, t[2], P::mul_add(n2, v[2], ut[2])),
    ]
}

struct Rotate<'a, const INVERSE: bool> {
    q: Quats<'a>,
    v: Vec3s<'a>,
    out: Vec3sMut<'a>,
}

impl<const INVERSE: bool> Kernel for Rotate<'_, INVERSE> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [qx, qy, qz, qw] = self.q.c;
        let [vx, vy, vz] = self.v.c;
        lanes::map(
            s,
            [qx, qy, qz, qw, vx, vy, vz],
            self.out.c,
            #[inline(always)]
            |[x, y, z, w, vx, vy, vz]| {
                let q = if INVERSE { [-x, -y, -z, w] } else { [x, y, z, w] };
                sandwich::<S::V, P>(q, [vx, vy, vz])
            },
        );
    }
}

impl Kernels {
    /// `out[i] = q[i] v[i] q[i]*`: rotates each vector by its unit quaternion (right-hand rule,
    /// the same rotation as [`quat_to_mat3`](Kernels::quat_to_mat3)'s matrix). `q` and `−q`
    /// give the same result.
    ///
    /// The norm of `q` is not checked: a non-unit `q` also scales the result by `|q|²`, like
    /// the reference's sandwich product `q (0, v) q*`. NaN or ±∞ in any input component gives
    /// NaN or ±∞ in the affected outputs, never a panic.
    ///
    /// Error bound: ≤ 1e-6 · max(1, |v|) absolute per component for unit `q`.
    ///
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn rotate_vec3(&self, q: Quats<'_>, v: Vec3s<'_>, out: Vec3sMut<'_>) -> Result<(), Error> {
        expect_len("v", q.len(), v.len())?;
        expect_len("out", q.len(), out.len())?;
        self.run(Rotate::<false> { q, v, out });
        Ok(())
    }

    /// `out[i] = q[i]* v[i] q[i]`: rotates each vector by the inverse of its unit quaternion,
    /// so that it undoes [`rotate_vec3`](Kernels::rotate_vec3). Same conventions, non-unit
    /// and non-finite behaviour and error bound as `rotate_vec3`.
    pub fn inverse_rotate_vec3(
        &self,
        q: Quats<'_>,
        v: Vec3s<'_>,
        out: Vec3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("v", q.len(), v.len())?;
        expect_len("out", q.len(), out.len())?;
        self.run(Rotate::<true> { q, v, out });
        Ok(())
    }
}
