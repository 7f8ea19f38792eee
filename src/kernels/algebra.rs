//! Quaternion and vector algebra on lane vectors, shared by the kernels. Quaternions are
//! `[x, y, z, w]`, vectors `[x, y, z]`; every formula keeps one operation order so that all
//! backends agree bit for bit.

use crate::lanes::{Precision, Vector};

/// Hamilton product `a b` (applies `b` first).
#[inline(always)]
pub(crate) fn quat_mul<V: Vector>(a: [V; 4], b: [V; 4]) -> [V; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Four-dimensional dot product.
#[inline(always)]
pub(crate) fn quat_dot<V: Vector>(a: [V; 4], b: [V; 4]) -> V {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// `q · s` for a scalar lane vector `s`.
#[inline(always)]
pub(crate) fn quat_scale<V: Vector>(q: [V; 4], s: V) -> [V; 4] {
    [q[0] * s, q[1] * s, q[2] * s, q[3] * s]
}

/// `q / |q|`; the zero quaternion gives NaN.
#[inline(always)]
pub(crate) fn quat_normalize<V: Vector, P: Precision>(q: [V; 4]) -> [V; 4] {
    quat_scale(q, P::rsqrt(quat_dot(q, q)))
}

/// Cross product `a × b`.
#[inline(always)]
pub(crate) fn cross<V: Vector>(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Rotates `v` by the unit quaternion `q`: `v + 2w (u × v) + 2 u × (u × v)` with `u` the
/// vector part — the expansion of `q v q*` with 15 fewer products.
#[inline(always)]
pub(crate) fn rotate<V: Vector>(q: [V; 4], v: [V; 3]) -> [V; 3] {
    let u = [q[0], q[1], q[2]];
    let w = q[3];
    let c = cross(u, v);
    let t = [c[0] + c[0], c[1] + c[1], c[2] + c[2]];
    let ut = cross(u, t);
    [v[0] + w * t[0] + ut[0], v[1] + w * t[1] + ut[1], v[2] + w * t[2] + ut[2]]
}

/// The rotation matrix of a unit quaternion, column-major `[m00, m10, m20, m01, …, m22]`.
#[inline(always)]
pub(crate) fn quat_to_mat3<V: Vector>(q: [V; 4]) -> [V; 9] {
    let [x, y, z, w] = q;
    let one = x.splat_like(1.0);
    let (x2, y2, z2) = (x + x, y + y, z + z);
    let (xx, yy, zz) = (x * x2, y * y2, z * z2);
    let (xy, xz, yz) = (x * y2, x * z2, y * z2);
    let (wx, wy, wz) = (w * x2, w * y2, w * z2);
    [
        one - (yy + zz),
        xy + wz,
        xz - wy,
        xy - wz,
        one - (xx + zz),
        yz + wx,
        xz + wy,
        yz - wx,
        one - (xx + yy),
    ]
}

/// `T·R·S` as a 3×4 affine, column-major entries then translation: the rotation's columns
/// scaled by `s`, the translation copied.
#[inline(always)]
pub(crate) fn trs_to_affine<V: Vector>(t: [V; 3], r: [V; 4], s: [V; 3]) -> [V; 12] {
    let [m00, m10, m20, m01, m11, m21, m02, m12, m22] = quat_to_mat3(r);
    let [sx, sy, sz] = s;
    [
        m00 * sx,
        m10 * sx,
        m20 * sx,
        m01 * sy,
        m11 * sy,
        m21 * sy,
        m02 * sz,
        m12 * sz,
        m22 * sz,
        t[0],
        t[1],
        t[2],
    ]
}

/// The affine product `a b` (applies `b` first), both 3×4 column-major with translation
/// last: `A_a A_b` and `A_a t_b + t_a`, each sum taken left to right. Written out without
/// closures: a closure body would be compiled without the backend's target features.
#[inline(always)]
pub(crate) fn affine_mul<V: Vector, P: Precision>(a: [V; 12], b: [V; 12]) -> [V; 12] {
    let [a00, a10, a20, a01, a11, a21, a02, a12, a22, atx, aty, atz] = a;
    let [b00, b10, b20, b01, b11, b21, b02, b12, b22, btx, bty, btz] = b;
    [
        P::mul_add(a02, b20, P::mul_add(a01, b10, a00 * b00)),
        P::mul_add(a12, b20, P::mul_add(a11, b10, a10 * b00)),
        P::mul_add(a22, b20, P::mul_add(a21, b10, a20 * b00)),
        P::mul_add(a02, b21, P::mul_add(a01, b11, a00 * b01)),
        P::mul_add(a12, b21, P::mul_add(a11, b11, a10 * b01)),
        P::mul_add(a22, b21, P::mul_add(a21, b11, a20 * b01)),
        P::mul_add(a02, b22, P::mul_add(a01, b12, a00 * b02)),
        P::mul_add(a12, b22, P::mul_add(a11, b12, a10 * b02)),
        P::mul_add(a22, b22, P::mul_add(a21, b12, a20 * b02)),
        P::mul_add(a02, btz, P::mul_add(a01, bty, a00 * btx)) + atx,
        P::mul_add(a12, btz, P::mul_add(a11, bty, a10 * btx)) + aty,
        P::mul_add(a22, btz, P::mul_add(a21, bty, a20 * btx)) + atz,
    ]
}
