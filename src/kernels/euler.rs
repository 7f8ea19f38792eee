//! Batched Euler angles ↔ quaternions and matrices, all 24 conventions, with the gimbal flag.
//!
//! Conventions as in [`EulerOrder`] and [`crate::reference::euler`]: angles `(a, b, c)` in the
//! order the convention names its axes `(p, q, r)`; intrinsic is `R_p(a)·R_q(b)·R_r(c)`,
//! extrinsic `R_r(c)·R_q(b)·R_p(a)`. Extraction returns `a` and `c` in `(−π, π]` and `b` in
//! `[−π/2, π/2]` (Tait–Bryan) or `[0, π]` (proper Euler); at gimbal lock (see
//! [`GIMBAL_LOCK_TOLERANCE`]) `c = 0`, `a` carries the whole rotation about the aligned outer
//! axes, and the flag is set.
//!
//! # How one body serves 24 conventions
//!
//! The convention is uniform over a call, so it is resolved once, outside the hot loop, by
//! *permuting the component slices* handed to the chunk driver (free: no per-element cost)
//! plus at most a uniform sign flip (one XOR per affected value). Every kernel therefore has
//! just two bodies, Tait–Bryan and proper Euler, written for the product
//! `Rx(A)·Ry(B)·Rz(C)` resp. `Rx(A)·Ry(B)·Rx(C)` (`A` the left factor):
//!
//! - the factors of an intrinsic convention read left to right are `(p, q, r)` with angles
//!   `(a, b, c)`; an extrinsic one is the product `R_r(c)·R_q(b)·R_p(a)`, i.e. factors
//!   `(r, q, p)` with angles `(c, b, a)`: the angle slices are swapped;
//! - with `i, j` the first two factor axes and `l` the remaining one, the axes are relabelled
//!   `i → x`, `j → y`, `l → e·z`, where `e = ±1` is the parity of `(i, j, l)`. That is a
//!   proper rotation of the coordinates (an automorphism of the quaternions), so products map
//!   to products exactly; only the components along `l` change sign when `e = −1` (and, for
//!   Tait–Bryan, the third factor becomes `Rz(e·C)`).
//!
//! Monomorphising over the 24 conventions (const generics) would give the same speed for 12
//! times the code and compile time (per backend and mode); permuting lane data at run time
//! would cost shuffles per element.
//!
//! # Extraction
//!
//! *From a quaternion* ([`Kernels::quat_to_euler`]): the direct method of Bernardes and
//! Viollet (PLoS ONE 17(11), 2022; what scipy uses). In the relabelled frame the quaternion
//! of `Rx(A)·Ry(B)·Rx(C)` is `(cos(B/2)·e^{i(A+C)/2}, sin(B/2)·e^{i(A−C)/2})` as two complex
//! numbers `a + ib = (w, x)` and `c + id = (y, z)`; a Tait–Bryan product is first turned into
//! a proper one by `q·(1 + j)` (`Rz(C)·Ry(π/2) = Ry(π/2)·Rx(−C)`), which shifts the middle
//! angle by `π/2`. Then the middle angle is `atan2(2|a+ib||c+id|, |a+ib|² − |c+id|²)`, and the
//! outer ones are the arguments of `(a+ib)(c+id)` and `(a+ib)·conj(c+id)`: three `atan2`, one
//! `sqrt`, no `sin_cos`, no range wrapping. Every formula is homogeneous, so `q` need not be
//! unit, and `q` and `−q` give bit-identical angles (all products are even in `q`).
//!
//! *From a matrix* ([`Kernels::mat3_to_euler`]): as in the reference, the middle angle from
//! `atan2` of its sine and the root mean square of the four entries carrying its cosine, the
//! first angle from the `atan2` of its two entries `(y, x)`, and the third from the matrix with
//! the first rotation undone (`Rx(A)ᵀ·m`). The undoing uses `(y, x)/|(y, x)|` rather than
//! `sin_cos(A)`: the same direction, available without waiting for the `atan2` (the kernel's
//! critical path shrinks by a `sin_cos`), and since it comes from the same two entries, their
//! error (large relative to their size near lock) is absorbed by the third angle, so the
//! rebuilt matrix stays accurate.
//!
//! The cost is dominated by the crate's polynomials: three `sin_cos` for Euler → quaternion
//! and → matrix, three `atan2` for the extractions; the rest is a few dozen operations.
//!
//! Error bounds against the f64 reference (see the README's table and `tests/kernels_euler.rs`,
//! both modes): Euler → quaternion and Euler → matrix ≤ 1e-6 absolute per component for
//! `|angle| ≤ 8π` (≤ 4e-6 up to `|angle| = 1e4`); quaternion / matrix → Euler ≤ 2e-6 rad while
//! the middle angle is at least 0.1 rad from lock, and the rotation rebuilt from the angles
//! within 2e-6 (max abs matrix entry) of the input everywhere.

use crate::dispatch::Kernel;
use crate::lanes::math::{atan2, sin_cos};
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{Mat3s, Mat3sMut, Quats, QuatsMut, Vec3s, Vec3sMut, expect_len};
use crate::{Error, EulerOrder, Frame, Kernels};
use core::f32::consts::{FRAC_PI_2, PI};

/// The gimbal-lock threshold of the extraction kernels: `2⁻²¹ ≈ 4.77e-7` on `|cos b|`
/// (Tait–Bryan) or `|sin b|` (proper Euler) of the middle angle `b`.
///
/// The kernels estimate that sine or cosine from the input with a relative error of a few
/// `f32::EPSILON` (the quaternion kernel as `2|a+ib||c+id| / (|a+ib|² + |c+id|²)`, the matrix
/// kernel as the root mean square of the four entries carrying it), and set the flag when it
/// is at most this value. Why this value: at lock the third angle is dropped, which moves the
/// rebuilt rotation by at most about `2·|cos b|` (max abs matrix entry), and that, with the
/// other rounding errors, must stay below the 2e-6 bound; on the other side, `f32` inputs made
/// at an exact lock angle (`b = ±π/2` or `0`, `π` rounded to `f32`, then through an `f32`
/// quaternion or matrix) carry a residual `|cos b|` of up to about 2.1e-7 (measured over all
/// 24 conventions), which this catches. Measured: the rebuilt rotation of flagged inputs is
/// within 9.5e-7 of the input.
///
/// The reference uses `16·ε` of its own float type (`3.6e-15` in `f64`), so on `f32` inputs
/// with a residual between that and this threshold the flag legitimately differs from the
/// reference's; the rebuilt rotation is within the bound either way.
pub const GIMBAL_LOCK_TOLERANCE: f32 = 4.768_371_6e-7;

/// `GIMBAL_LOCK_TOLERANCE²` (exact: a power of two).
const TOL_SQ: f32 = GIMBAL_LOCK_TOLERANCE * GIMBAL_LOCK_TOLERANCE;
/// `GIMBAL_LOCK_TOLERANCE² / 4` (exact).
const TOL_SQ_QUARTER: f32 = TOL_SQ * 0.25;

/// How a convention maps onto the relabelled product (see the module docs).
#[derive(Clone, Copy, Debug)]
struct Layout {
    /// First axis repeated last.
    proper: bool,
    /// `(i, j, l)` is an odd permutation of `(x, y, z)`: `e = −1`.
    odd: bool,
    /// The third angle is the right factor (at lock the right factor is zeroed); else the
    /// left one.
    intrinsic: bool,
    /// Component index (0 x, 1 y, 2 z) of the relabelled axes `x, y, z`: `[i, j, l]`.
    axis: [usize; 3],
    /// For the factor angles `A, B, C` (left to right), the index of the convention's angle.
    angle: [usize; 3],
}

impl Layout {
    fn of(order: EulerOrder) -> Layout {
        let [p, q, r] = order.axes();
        let intrinsic = order.frame == Frame::Intrinsic;
        let first = if intrinsic { p } else { r };
        let (i, j) = (first.index(), q.index());
        // Neighbouring axes always differ, so `l` is the third axis, in 0..3.
        let l = 3 - i - j;
        Layout {
            proper: order.is_proper(),
            odd: j != (i + 1) % 3,
            intrinsic,
            axis: [i, j, l],
            angle: if intrinsic { [0, 1, 2] } else { [2, 1, 0] },
        }
    }

    /// The column-major slot (`col·3 + row`) of each relabelled entry, listed in relabelled
    /// column-major order `(0,0), (1,0), (2,0), (0,1), …`.
    fn mat_slots(self) -> [usize; 9] {
        let [i, j, l] = self.axis;
        [
            3 * i + i,
            3 * i + j,
            3 * i + l,
            3 * j + i,
            3 * j + j,
            3 * j + l,
            3 * l + i,
            3 * l + j,
            3 * l + l,
        ]
    }
}

/// `src` reordered: element `k` of the result is `src[idx[k]]`. The indices come from a
/// [`Layout`] and are always in range; an out-of-range one would give an empty slice (and
/// so an empty batch), never a panic.
fn pick<const N: usize, const M: usize>(src: [&[f32]; N], idx: [usize; M]) -> [&[f32]; M] {
    idx.map(|k| src.get(k).copied().unwrap_or(&[]))
}

/// [`pick`] for output slices; every index must be used at most once (a repeated one would
/// give an empty slice the second time).
fn pick_mut<const N: usize, const M: usize>(
    src: [&mut [f32]; N],
    idx: [usize; M],
) -> [&mut [f32]; M] {
    let mut src = src.map(Some);
    idx.map(|k| src.get_mut(k).and_then(Option::take).unwrap_or(&mut []))
}

/// `(sin(x/2), cos(x/2))`.
#[inline(always)]
fn half_sin_cos<V: Vector>(x: V) -> (V, V) {
    sin_cos(x * x.splat_like(0.5))
}

/// `(−π, π]`: `atan2` gives `−π` for a `−0` ordinate (and when `π − r` rounds to `π`).
#[inline(always)]
fn half_open<V: Vector>(x: V) -> V {
    let pi = x.splat_like(PI);
    V::select(x.le(-pi), pi, x)
}

/// `(y, x) / |(y, x)|`, the sine and cosine of `atan2(y, x)` without waiting for it; `(0, 0)`
/// for `(0, 0)`.
#[inline(always)]
fn unit<V: Vector, P: Precision>(y: V, x: V) -> (V, V) {
    let d = y * y + x * x;
    let r = P::rsqrt(V::select(d.eq(d.splat_like(0.0)), d.splat_like(1.0), d));
    (y * r, x * r)
}

/// 0 where `x` is finite, NaN where it is NaN or infinite.
#[inline(always)]
#[allow(clippy::eq_op)] // `x − x` is the point: 0 or NaN.
fn nan_if_nonfinite<V: Vector>(x: V) -> V {
    x - x
}

// ---------------------------------------------------------------------------------------
// Euler → quaternion

/// The quaternion `[x, y, z, w]` of `Rx(A)·Ry(B)·Rz(e·C)` in the relabelled frame, with the
/// `z` component (along `l`) turned back by `e` (`flip` holds `−0.0` for `e = −1`).
#[inline(always)]
fn tait_bryan_to_quat<V: Vector, P: Precision>([a, b, c]: [V; 3], flip: V) -> [V; 4] {
    let (sa, ca) = half_sin_cos(a);
    let (sb, cb) = half_sin_cos(b);
    let (sc, cc) = half_sin_cos(c);
    let sc = sc.flip_sign(flip);
    let (cbcc, sbsc, sbcc, cbsc) = (cb * cc, sb * sc, sb * cc, cb * sc);
    let w = P::mul_add(ca, cbcc, -(sa * sbsc));
    let x = P::mul_add(sa, cbcc, ca * sbsc);
    let y = P::mul_add(ca, sbcc, -(sa * cbsc));
    let z = P::mul_add(ca, cbsc, sa * sbcc);
    [x, y, z.flip_sign(flip), w]
}

/// The quaternion of `Rx(A)·Ry(B)·Rx(C)` in the relabelled frame, `z` turned back by `e`.
#[inline(always)]
fn proper_to_quat<V: Vector, P: Precision>([a, b, c]: [V; 3], flip: V) -> [V; 4] {
    let (sa, ca) = half_sin_cos(a);
    let (sb, cb) = half_sin_cos(b);
    let (sc, cc) = half_sin_cos(c);
    let (sasc, casc) = (sa * sc, ca * sc);
    let cos_sum = P::mul_add(ca, cc, -sasc); // cos((A + C)/2)
    let sin_sum = P::mul_add(sa, cc, casc); // sin((A + C)/2)
    let cos_diff = P::mul_add(ca, cc, sasc); // cos((A − C)/2)
    let sin_diff = P::mul_add(sa, cc, -casc); // sin((A − C)/2)
    [cb * sin_sum, sb * cos_diff, (sb * sin_diff).flip_sign(flip), cb * cos_sum]
}

struct EulerToQuat<'a> {
    /// Factor angles `A, B, C`.
    angles: [&'a [f32]; 3],
    /// Components along relabelled `x, y, z`, then `w`.
    out: [&'a mut [f32]; 4],
    proper: bool,
    odd: bool,
}

impl Kernel for EulerToQuat<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let flip = s.splat(if self.odd { -0.0 } else { 0.0 });
        if self.proper {
            lanes::map(
                s,
                self.angles,
                self.out,
                #[inline(always)]
                move |a| proper_to_quat::<S::V, P>(a, flip),
            );
        } else {
            lanes::map(
                s,
                self.angles,
                self.out,
                #[inline(always)]
                move |a| tait_bryan_to_quat::<S::V, P>(a, flip),
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Euler → matrix

/// `Rx(A)·Ry(B)·Rz(e·C)` in the relabelled frame, column-major, with the entries in row or
/// column `l` (exactly one of the two) turned back by `e`.
#[inline(always)]
fn tait_bryan_to_mat3<V: Vector, P: Precision>([a, b, c]: [V; 3], flip: V) -> [V; 9] {
    let (sa, ca) = sin_cos(a);
    let (sb, cb) = sin_cos(b);
    let (sc, cc) = sin_cos(c);
    let sc = sc.flip_sign(flip);
    let (sasb, casb) = (sa * sb, ca * sb);
    // | cβcγ            −cβsγ            sβ   |
    // | cαsγ + sαsβcγ    cαcγ − sαsβsγ  −sαcβ |
    // | sαsγ − cαsβcγ    sαcγ + cαsβsγ   cαcβ |
    let m00 = cb * cc;
    let m10 = P::mul_add(sasb, cc, ca * sc);
    let m20 = P::mul_add(-casb, cc, sa * sc);
    let m01 = -(cb * sc);
    let m11 = P::mul_add(-sasb, sc, ca * cc);
    let m21 = P::mul_add(casb, sc, sa * cc);
    let m02 = sb;
    let m12 = -(sa * cb);
    let m22 = ca * cb;
    [
        m00,
        m10,
        m20.flip_sign(flip),
        m01,
        m11,
        m21.flip_sign(flip),
        m02.flip_sign(flip),
        m12.flip_sign(flip),
        m22,
    ]
}

/// `Rx(A)·Ry(B)·Rx(C)` in the relabelled frame, column-major, entries in row or column `l`
/// turned back by `e`.
#[inline(always)]
fn proper_to_mat3<V: Vector, P: Precision>([a, b, c]: [V; 3], flip: V) -> [V; 9] {
    let (sa, ca) = sin_cos(a);
    let (sb, cb) = sin_cos(b);
    let (sc, cc) = sin_cos(c);
    let (sacb, cacb) = (sa * cb, ca * cb);
    // | cβ       sβsγ             sβcγ           |
    // | sαsβ     cαcγ − sαcβsγ   −cαsγ − sαcβcγ  |
    // | −cαsβ    sαcγ + cαcβsγ   −sαsγ + cαcβcγ  |
    let m00 = cb;
    let m10 = sa * sb;
    let m20 = -(ca * sb);
    let m01 = sb * sc;
    let m11 = P::mul_add(-sacb, sc, ca * cc);
    let m21 = P::mul_add(cacb, sc, sa * cc);
    let m02 = sb * cc;
    let m12 = P::mul_add(-sacb, cc, -(ca * sc));
    let m22 = P::mul_add(cacb, cc, -(sa * sc));
    [
        m00,
        m10,
        m20.flip_sign(flip),
        m01,
        m11,
        m21.flip_sign(flip),
        m02.flip_sign(flip),
        m12.flip_sign(flip),
        m22,
    ]
}

struct EulerToMat3<'a> {
    angles: [&'a [f32]; 3],
    /// Entry slices in relabelled column-major order.
    out: [&'a mut [f32]; 9],
    proper: bool,
    odd: bool,
}

impl Kernel for EulerToMat3<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let flip = s.splat(if self.odd { -0.0 } else { 0.0 });
        if self.proper {
            lanes::map(
                s,
                self.angles,
                self.out,
                #[inline(always)]
                move |a| proper_to_mat3::<S::V, P>(a, flip),
            );
        } else {
            lanes::map(
                s,
                self.angles,
                self.out,
                #[inline(always)]
                move |a| tait_bryan_to_mat3::<S::V, P>(a, flip),
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Quaternion → Euler

/// Uniform per-call values of the extraction kernels, as lane vectors and masks.
#[derive(Clone, Copy)]
struct Uniform<V: Vector> {
    /// `−0.0` for `e = −1`: turns the relabelled components along `l` back.
    flip: V,
    /// `−0.0` where the third factor angle is the negated `atan2` (see the kernels).
    third_flip: V,
    /// All lanes set for an intrinsic convention.
    intrinsic: V::Mask,
}

impl<V: Vector> Uniform<V> {
    #[inline(always)]
    fn new(zero: V, l: Layout, tait_bryan_negates_third: bool) -> Self {
        let neg = |b: bool| zero.splat_like(if b { -0.0 } else { 0.0 });
        Uniform {
            flip: neg(l.odd),
            third_flip: neg(!l.proper && (tait_bryan_negates_third != l.odd)),
            intrinsic: zero.lt(zero.splat_like(if l.intrinsic { 1.0 } else { 0.0 })),
        }
    }
}

/// Angles `[A, B, C]` of the relabelled quaternion `[x, y, z, w]` and the lock mask.
#[inline(always)]
fn quat_to_angles<V: Vector, P: Precision, const PROPER: bool>(
    [x, y, z, w]: [V; 4],
    u: Uniform<V>,
) -> ([V; 3], V::Mask) {
    let c0 = |v: f32| w.splat_like(v);
    let z = z.flip_sign(u.flip);
    // The proper-Euler form (a + ib, c + id) = (cos(B/2) e^{i(A+C)/2}, sin(B/2) e^{i(A−C)/2}).
    // Tait–Bryan: q·(1 + j) = √2·q_x(A)·q_y(B + π/2)·q_x(−e·C).
    let (a, b, c, d) = if PROPER { (w, x, y, z) } else { (w - y, x - z, y + w, z + x) };
    let (aa, bb, cc, dd) = (a * a, b * b, c * c, d * d);
    let (ab2, cd2) = (aa + bb, cc + dd);
    let norm = ab2 + cd2;
    // Infinite or NaN exactly when a component is (or |q|² overflows, |q| > 1.8e19).
    let bad = nan_if_nonfinite(norm);
    // n·sin(mid) and n·cos(mid), n = |q|² (proper) or 2|q|² (Tait–Bryan).
    let prod = ab2 * cd2;
    let sm = {
        let r = prod.sqrt();
        r + r
    };
    let cm = ab2 - cd2;
    let mid = atan2(sm, cm);
    let beta = if PROPER { mid } else { mid - c0(FRAC_PI_2) };
    // sin(mid) ≤ tol, i.e. sm ≤ tol·n, compared squared so that the outer angles' `atan2`
    // need not wait for the square root.
    let locked = prod.le(c0(TOL_SQ_QUARTER) * norm * norm) & bad.eq(bad);
    // At lock only A + C (mid ≈ 0) or A − C (mid ≈ π) is determined:
    // 2·arg(a + ib) resp. 2·arg(c + id), the arguments of (a + ib)² resp. (c + id)².
    let near_zero = cd2.lt(ab2);
    let (ab, cd) = (a * b, c * d);
    let sq_x = V::select(near_zero, aa - bb, cc - dd);
    let sq_y = V::select(near_zero, ab + ab, cd + cd);
    // A = arg((a + ib)(c + id)), C = arg((a + ib)·conj(c + id)).
    let a_y = P::mul_add(a, d, b * c);
    let a_x = P::mul_add(a, c, -(b * d));
    let c_y = P::mul_add(b, c, -(a * d));
    let c_x = P::mul_add(a, c, b * d);
    // Intrinsic lock: C = 0, A = A ± C. Extrinsic lock: A = 0, C = A + C resp. C − A.
    let (zero, one) = (c0(0.0), c0(1.0));
    let lock_a_y = V::select(u.intrinsic, sq_y, zero);
    let lock_a_x = V::select(u.intrinsic, sq_x, one);
    let lock_c_y = V::select(near_zero, sq_y, -sq_y).flip_sign(u.third_flip);
    let lock_c_y = V::select(u.intrinsic, zero, lock_c_y);
    let lock_c_x = V::select(u.intrinsic, one, sq_x);
    let first = atan2(V::select(locked, lock_a_y, a_y), V::select(locked, lock_a_x, a_x));
    let third = atan2(
        V::select(locked, lock_c_y, c_y.flip_sign(u.third_flip)),
        V::select(locked, lock_c_x, c_x),
    );
    ([half_open(first) + bad, beta + bad, half_open(third) + bad], locked)
}

struct QuatToEuler<'a> {
    /// Components along relabelled `x, y, z` (before the `e` flip), then `w`.
    q: [&'a [f32]; 4],
    /// Factor angles `A, B, C`.
    out: [&'a mut [f32]; 3],
    gimbal: &'a mut [bool],
    layout: Layout,
}

impl Kernel for QuatToEuler<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        // Tait–Bryan: C = −e·arg((a + ib)·conj(c + id)).
        let u = Uniform::new(s.splat(0.0), self.layout, true);
        if self.layout.proper {
            lanes::map_flagged(
                s,
                self.q,
                self.out,
                self.gimbal,
                #[inline(always)]
                move |q| quat_to_angles::<S::V, P, true>(q, u),
            );
        } else {
            lanes::map_flagged(
                s,
                self.q,
                self.out,
                self.gimbal,
                #[inline(always)]
                move |q| quat_to_angles::<S::V, P, false>(q, u),
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Matrix → Euler

/// Angles `[A, B, C]` of the relabelled matrix (column-major) and the lock mask.
#[inline(always)]
fn mat3_to_angles<V: Vector, P: Precision, const PROPER: bool>(
    m: [V; 9],
    u: Uniform<V>,
) -> ([V; 3], V::Mask) {
    let c0 = |v: f32| m[0].splat_like(v);
    // NaN when an entry is NaN or infinite (or their sum overflows: entries above 3.7e37).
    let bad = nan_if_nonfinite(m[0] + m[1] + m[2] + m[3] + m[4] + m[5] + m[6] + m[7] + m[8]);
    let f = u.flip;
    let [p00, p10, p20, p01, p11, p21, p02, p12, p22] = m;
    let (p20, p21, p02, p12) =
        (p20.flip_sign(f), p21.flip_sign(f), p02.flip_sign(f), p12.flip_sign(f));
    let half = c0(0.5);
    let (zero, one) = (c0(0.0), c0(1.0));
    if PROPER {
        // p = Rx(A)·Ry(B)·Rx(C):
        // | cβ       sβsγ             sβcγ           |
        // | sαsβ     cαcγ − sαcβsγ   −cαsγ − sαcβcγ  |
        // | −cαsβ    sαcγ + cαcβsγ   −sαsγ + cαcβcγ  |
        let sb2 = (p01 * p01 + p02 * p02 + p10 * p10 + p20 * p20) * half;
        let beta = atan2(sb2.sqrt(), p00);
        let locked = sb2.le(c0(TOL_SQ)) & bad.eq(bad);
        // At lock: intrinsic p = Rx(A)·Ry(B), column y is (0, cα, sα); extrinsic A = 0.
        let ay = V::select(locked, V::select(u.intrinsic, p21, zero), p10);
        let ax = V::select(locked, V::select(u.intrinsic, p11, one), -p20);
        let alpha = atan2(ay, ax);
        let (sa, ca) = unit::<V, P>(ay, ax);
        // Row y of Rx(A)ᵀ·p = Ry(B)·Rx(C) is (0, cγ, −sγ).
        let n11 = P::mul_add(ca, p11, sa * p21);
        let n12 = P::mul_add(ca, p12, sa * p22);
        let gamma = atan2(-n12, n11);
        let gamma = V::select(locked & u.intrinsic, zero, half_open(gamma));
        ([half_open(alpha) + bad, beta + bad, gamma + bad], locked)
    } else {
        // p = Rx(A)·Ry(B)·Rz(e·C):
        // | cβcγ            −cβsγ            sβ   |
        // | cαsγ + sαsβcγ    cαcγ − sαsβsγ  −sαcβ |
        // | sαsγ − cαsβcγ    sαcγ + cαsβsγ   cαcβ |
        let cb2 = (p00 * p00 + p01 * p01 + p12 * p12 + p22 * p22) * half;
        let beta = atan2(p02, cb2.sqrt());
        let locked = cb2.le(c0(TOL_SQ)) & bad.eq(bad);
        let ay = V::select(locked, V::select(u.intrinsic, p21, zero), -p12);
        let ax = V::select(locked, V::select(u.intrinsic, p11, one), p22);
        let alpha = atan2(ay, ax);
        let (sa, ca) = unit::<V, P>(ay, ax);
        // Row y of Rx(A)ᵀ·p = Ry(B)·Rz(eC) is (s(eγ), c(eγ), 0).
        let n10 = P::mul_add(ca, p10, sa * p20);
        let n11 = P::mul_add(ca, p11, sa * p21);
        let gamma = atan2(n10.flip_sign(u.third_flip), n11);
        let gamma = V::select(locked & u.intrinsic, zero, half_open(gamma));
        ([half_open(alpha) + bad, beta + bad, gamma + bad], locked)
    }
}

struct Mat3ToEuler<'a> {
    /// Entry slices in relabelled column-major order.
    m: [&'a [f32]; 9],
    out: [&'a mut [f32]; 3],
    gimbal: &'a mut [bool],
    layout: Layout,
}

impl Kernel for Mat3ToEuler<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        // Tait–Bryan: C = e·atan2(...).
        let u = Uniform::new(s.splat(0.0), self.layout, false);
        if self.layout.proper {
            lanes::map_flagged(
                s,
                self.m,
                self.out,
                self.gimbal,
                #[inline(always)]
                move |m| mat3_to_angles::<S::V, P, true>(m, u),
            );
        } else {
            lanes::map_flagged(
                s,
                self.m,
                self.out,
                self.gimbal,
                #[inline(always)]
                move |m| mat3_to_angles::<S::V, P, false>(m, u),
            );
        }
    }
}

impl Kernels {
    /// `out[i]` = the unit quaternion of Euler angles `angles[i] = (a, b, c)` in convention
    /// `order`: the Hamilton product of the three elementary quaternions
    /// `cos(θ/2) + sin(θ/2)·axis`, extrinsic `q_r(c)·q_q(b)·q_p(a)`, intrinsic
    /// `q_p(a)·q_q(b)·q_r(c)`, with the sign that product gives (no hemisphere is chosen),
    /// exactly like [`reference::euler_to_quat`](crate::reference::euler_to_quat).
    ///
    /// Error ≤ 1e-6 absolute per component against the f64 reference for `|angle| ≤ 8π`
    /// (both modes), ≤ 4e-6 up to `|angle| = 1e4`. A NaN or infinite angle gives NaN in
    /// every component. `out` must have the length of `angles`
    /// ([`Error::LengthMismatch`] otherwise, before anything is written).
    pub fn euler_to_quat(
        &self,
        order: EulerOrder,
        angles: Vec3s<'_>,
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        expect_len("out", angles.len(), out.len())?;
        let l = Layout::of(order);
        let [i, j, k] = l.axis;
        let angles = pick(angles.c, l.angle);
        let out = pick_mut(out.c, [i, j, k, 3]);
        self.run(EulerToQuat { angles, out, proper: l.proper, odd: l.odd });
        Ok(())
    }

    /// `out[i]` = the rotation matrix of Euler angles `angles[i] = (a, b, c)` in convention
    /// `order`: extrinsic `R_r(c)·R_q(b)·R_p(a)`, intrinsic `R_p(a)·R_q(b)·R_r(c)`, as
    /// [`reference::euler_to_mat3`](crate::reference::euler_to_mat3); column-major.
    ///
    /// Error ≤ 1e-6 absolute per entry against the f64 reference for `|angle| ≤ 8π` (both
    /// modes), ≤ 4e-6 up to `|angle| = 1e4`. A NaN or infinite angle gives NaN in every
    /// entry that depends on it. `out` must have the length of `angles`
    /// ([`Error::LengthMismatch`] otherwise, before anything is written).
    pub fn euler_to_mat3(
        &self,
        order: EulerOrder,
        angles: Vec3s<'_>,
        out: Mat3sMut<'_>,
    ) -> Result<(), Error> {
        expect_len("out", angles.len(), out.len())?;
        let l = Layout::of(order);
        let angles = pick(angles.c, l.angle);
        let out = pick_mut(out.c, l.mat_slots());
        self.run(EulerToMat3 { angles, out, proper: l.proper, odd: l.odd });
        Ok(())
    }

    /// `angles[i]` = the Euler angles `(a, b, c)` of quaternion `q[i]` in convention `order`,
    /// and `gimbal[i]` = whether the middle angle is at gimbal lock; the inverse of
    /// [`Kernels::euler_to_quat`], with the ranges and lock rule of
    /// [`reference::quat_to_euler`](crate::reference::quat_to_euler): `a` and `c` in
    /// `(−π, π]`, `b` in `[−π/2, π/2]` (Tait–Bryan) or `[0, π]` (proper Euler); at lock
    /// (`|cos b|` resp. `|sin b|` at most [`GIMBAL_LOCK_TOLERANCE`]) `c = 0` and `a` carries
    /// the whole rotation.
    ///
    /// The formulas are homogeneous: a non-unit `q` gives the angles of `q / |q|` (for
    /// `1e-6 ≤ |q| ≤ 1e9`, where the fourth powers they use neither underflow nor overflow);
    /// `q` and `−q` give the same bits. The zero quaternion gives `(0, b₀, 0)` with `b₀` the lock angle `−π/2`
    /// resp. `0`, flagged. Any NaN or infinite component gives NaN angles and no flag.
    ///
    /// Error against the f64 reference (on `q / |q|`), both modes: ≤ 2e-6 rad per angle
    /// while `b` is at least 0.1 rad from lock; everywhere, the rotation rebuilt from the
    /// angles is within 2e-6 of `q`'s (max abs matrix entry). `angles` and `gimbal` must have
    /// the length of `q` ([`Error::LengthMismatch`] otherwise, before anything is written).
    pub fn quat_to_euler(
        &self,
        order: EulerOrder,
        q: Quats<'_>,
        angles: Vec3sMut<'_>,
        gimbal: &mut [bool],
    ) -> Result<(), Error> {
        expect_len("angles", q.len(), angles.len())?;
        expect_len("gimbal", q.len(), gimbal.len())?;
        let layout = Layout::of(order);
        let [i, j, k] = layout.axis;
        let q = pick(q.c, [i, j, k, 3]);
        let out = pick_mut(angles.c, layout.angle);
        self.run(QuatToEuler { q, out, gimbal, layout });
        Ok(())
    }

    /// `angles[i]` = the Euler angles `(a, b, c)` of rotation matrix `m[i]` in convention
    /// `order`, and `gimbal[i]` = whether the middle angle is at gimbal lock; the inverse of
    /// [`Kernels::euler_to_mat3`], with the ranges and lock rule of
    /// [`reference::mat3_to_euler`](crate::reference::mat3_to_euler) (see
    /// [`Kernels::quat_to_euler`]; the lock test is the root mean square of the four entries
    /// carrying `|cos b|` resp. `|sin b|` against [`GIMBAL_LOCK_TOLERANCE`]).
    ///
    /// `m` should be a rotation matrix (rounding errors are fine); the entries of other
    /// matrices are read as if they were one. Any NaN or infinite entry (or entries so large
    /// that their sum overflows, above about 3e37) gives NaN angles and no flag.
    ///
    /// Error against the f64 reference on the same entries, both modes: ≤ 2e-6 rad per angle
    /// while `b` is at least 0.1 rad from lock; everywhere, the matrix rebuilt from the
    /// angles is within 2e-6 of `m` (max abs entry) for a rotation `m`. For any other `m`,
    /// with `d` the max abs entry of `m − R`, `R` the rotation nearest to `m` (Frobenius; the
    /// polar factor when `det m > 0`): within `2e-6 + 4.5·d` while `d ≤ 0.01`, and within
    /// `2e-6 + 6·d` for any `d`. Measured: about `3·d` for perturbed rotations and random
    /// matrices, `d` for a uniformly scaled rotation; the factor tends to 4 as `d → 0` at
    /// worst (perturbations found by a search near gimbal lock), about 5 near `d = 0.5`.
    /// `angles` and `gimbal` must have the length of `m` ([`Error::LengthMismatch`]
    /// otherwise, before anything is written).
    pub fn mat3_to_euler(
        &self,
        order: EulerOrder,
        m: Mat3s<'_>,
        angles: Vec3sMut<'_>,
        gimbal: &mut [bool],
    ) -> Result<(), Error> {
        expect_len("angles", m.len(), angles.len())?;
        expect_len("gimbal", m.len(), gimbal.len())?;
        let layout = Layout::of(order);
        let m = pick(m.c, layout.mat_slots());
        let out = pick_mut(angles.c, layout.angle);
        self.run(Mat3ToEuler { m, out, gimbal, layout });
        Ok(())
    }
}
