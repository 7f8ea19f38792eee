//! Batched rotation of vectors by quaternions, and its inverse.
//!
//! Error bound against the f64 reference (see the README's table): ≤ 1e-6 absolute per
//! component for unit quaternions, relative to `max(1, |v|)`, deterministic and fast mode.

use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{Quats, Vec3s, Vec3sMut, expect_len};
use crate::{Error, Kernels};

/// `a × b` with each component as one product and one multiply-add (fused in the fast mode;
/// in the deterministic mode exactly `a1 b2 − a2 b1`, like `algebra::cross`).
#[inline(always)]
fn cross<V: Vector, P: Precision>(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [
        P::mul_add(a[1], b[2], -(a[2] * b[1])),
        P::mul_add(a[2], b[0], -(a[0] * b[2])),
        P::mul_add(a[0], b[1], -(a[1] * b[0])),
    ]
}

/// `v + w t + u × t` with `t = 2 (u × v)` and `u` the vector part of `q`: the rotation of `v`
/// for a unit `q`, and for any `q` (in exact arithmetic) the product of `quat_to_mat3`'s matrix with `v`
/// (`q v q* + (1 − |q|²) v`). In the deterministic mode these are the bits of
/// `algebra::rotate`.
#[inline(always)]
fn rotate<V: Vector, P: Precision>(q: [V; 4], v: [V; 3]) -> [V; 3] {
    let u = [q[0], q[1], q[2]];
    let w = q[3];
    let c = cross::<V, P>(u, v);
    let t = [c[0] + c[0], c[1] + c[1], c[2] + c[2]];
    let ut = cross::<V, P>(u, t);
    [
        P::mul_add(w, t[0], v[0]) + ut[0],
        P::mul_add(w, t[1], v[1]) + ut[1],
        P::mul_add(w, t[2], v[2]) + ut[2],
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
                // The inverse uses −q* = (u, −w), the same rotation as q*: one negation instead
                // of three, and exactly the result of rotating by q* (up to the sign of zero).
                let q = if INVERSE { [x, y, z, -w] } else { [x, y, z, w] };
                rotate::<S::V, P>(q, [vx, vy, vz])
            },
        );
    }
}

impl Kernels {
    /// `out[i] = q[i] v[i] q[i]*`: rotates each vector by its unit quaternion (right-hand rule,
    /// the same rotation as [`quat_to_mat3`](Kernels::quat_to_mat3)'s matrix). `q` and `−q`
    /// give the same result.
    ///
    /// Computed as `v + w t + u × t` with `t = 2 (u × v)` (`u` the vector part), which in exact
    /// arithmetic is `quat_to_mat3(q) · v` for every `q`. The norm of `q` is not checked: for a
    /// non-unit `q` that is `q v q* + (1 − |q|²) v`, neither a rotation nor a scaled one
    /// (the reference's sandwich product `q (0, v) q*` instead scales the rotation by `|q|²`);
    /// normalise first if the quaternions may have drifted. NaN or ±∞ in any input component
    /// gives NaN or ±∞ in the affected outputs, never a panic.
    ///
    /// Error bound: ≤ 1e-6 · max(1, |v|) absolute per component for unit `q` (against
    /// `quat_to_mat3(q) · v`: ≤ 1e-6 · max(1, |q|²) · max(1, |v|) for any `q`).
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
