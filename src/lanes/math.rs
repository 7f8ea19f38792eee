//! Vectorised trigonometry written once over [`Vector`]: the crate's own polynomials, never
//! libm or a per-ISA intrinsic, so that every backend gives the same bits.
//!
//! Only IEEE-754 basic operations (no FMA, no estimates), compares, selects and sign-bit
//! operations are used, in one fixed order, so the results are bit-identical on every
//! backend and in both precision modes. Error bounds (absolute, against the `f64` functions
//! of the same `f32` input), asserted by `tests/kernels_trig.rs` through the batched entry
//! points over ≥ 10⁶ inputs per range; "every `f32`" marks a maximum measured over every
//! input in the range (for one backend, which is every backend):
//!
//! | function      | inputs                  | bound  | measured maximum               |
//! |---------------|-------------------------|--------|--------------------------------|
//! | [`sin_cos`]   | `[−8π, 8π]`             | 1.0e-7 | 9.30e-8 (every `f32`)          |
//! | [`sin_cos`]   | `[−1e5, 1e5]`           | 1.5e-7 | 9.72e-8 (10⁷ random)           |
//! | [`atan2`]     | every finite pair       | 2.0e-7 | 1.78e-7 (2·10⁷ random)         |
//! | [`asin`]      | `[−1, 1]`               | 1.4e-7 | 1.33e-7 (every `f32`)          |
//! | [`acos`]      | `[−1, 1]`               | 2.0e-7 | 1.98e-7 (every `f32`)          |
//!
//! Half an ulp of the result is already 6e-8 near 1 and 1.2e-7 near π, so these are within
//! about 1.5 ulp of correctly rounded.
//!
//! Special values:
//! - [`sin_cos`]: NaN or ±∞ in gives NaN for both. `sin(±0) = ±0`, `cos(±0) = 1`. The range
//!   reduction is exact for `|x| < 2¹⁶·π/2 ≈ 102 943`; beyond that its error grows (about
//!   0.06 rad at `|x| = 10⁶`, where one `f32` ulp of the input is itself 0.06) and above
//!   about `2²²·π/2` the quadrant is meaningless. For every finite input the result is
//!   still a bounded, consistent pair: `(sin θ, cos θ)` of *some* `θ`, both in `[−1, 1]`
//!   with `sin² + cos² = 1` within 3e-7, never garbage or NaN.
//! - [`atan2`]: the IEEE-754 / C99 special cases: `atan2(±0, +0) = ±0`,
//!   `atan2(±0, −0) = ±π`, `atan2(±0, x < 0) = ±π`, `atan2(y ≠ 0, ±0) = ±π/2`,
//!   `atan2(±y, +∞) = ±0`, `atan2(±y, −∞) = ±π`, `atan2(±∞, x finite) = ±π/2`,
//!   `atan2(±∞, +∞) = ±π/4`, `atan2(±∞, −∞) = ±3π/4`; NaN in either gives NaN. The result is
//!   in `[−π, π]` (`−π` only for `y = −0` or a negative `y` too small to matter, with `x < 0`).
//! - [`asin`], [`acos`]: NaN for `|x| > 1` (including `1 + ε`), ±∞ and NaN;
//!   `asin(±1) = ±π/2`, `acos(1) = 0`, `acos(−1) = π` (the `f32` nearest to each), `asin(±0) = ±0`.

use super::{Mask, Vector};

/// 1.5·2²³: adding and subtracting it rounds to the nearest integer (ties to even) for
/// `|x| < 2²²`, and leaves that integer, offset by a multiple of 4, in the low mantissa bits.
const ROUND_MAGIC: f32 = 12_582_912.0;

// π/2 in three parts (Cody–Waite): the first two have 8 significant bits each, so `k · part`
// is exact for |k| < 2¹⁶ (|x| up to about 1.03e5); their sum with the third is π/2 within
// 5.2e-14. Each part is truncated, not rounded, so all three are positive and `x = −0`
// keeps its sign through the subtractions.
const PIO2_HI: f32 = 1.570_312_5;
const PIO2_MID: f32 = 4.825_592e-4;
const PIO2_LO: f32 = 1.267_590_8e-6;

/// The reduced argument is clamped to `[−R_MAX, R_MAX]`. For `|x| ≤ 1e5` it never exceeds
/// `π/4 + 0.01`, so this only bounds the polynomials for huge inputs.
const R_MAX: f32 = 0.875;

/// `(sin x, cos x)`, both at once.
///
/// Cody–Waite reduction by π/2 to `r ∈ [−π/4, π/4]` (the quadrant `k = round(x·2/π)` from
/// the magic-number round, identical on every backend since it is one multiply and one
/// add), the cephes minimax polynomials (degree 7 for sine, 8 for cosine), and a
/// branch-free quadrant select from the low bits of the rounded value. See the module doc
/// for the error bounds and special values.
#[inline(always)]
pub(crate) fn sin_cos<V: Vector>(x: V) -> (V, V) {
    let c = |v: f32| x.splat_like(v);
    let t = x * c(core::f32::consts::FRAC_2_PI) + c(ROUND_MAGIC);
    let k = t - c(ROUND_MAGIC);
    let r = ((x - k * c(PIO2_HI)) - k * c(PIO2_MID)) - k * c(PIO2_LO);
    // Bounded polynomials for huge inputs: a rare path, and the identity for every lane
    // with |r| ≤ R_MAX (so no lane depends on its neighbours). NaN stays NaN.
    let mut r = r;
    if c(R_MAX).lt(r.abs()).any() {
        r = r.max(c(-R_MAX)).min(c(R_MAX));
    }
    let r2 = r * r;
    // sin r = r·(1 + r²·(s1 + r²·(s2 + r²·s3))): the product form keeps sin(−0) = −0.
    let sp = (c(-1.951_529_6e-4) * r2 + c(8.332_161e-3)) * r2 + c(-1.666_665_5e-1);
    let sin_r = r * (c(1.0) + r2 * sp);
    // cos r = 1 − r²/2 + r⁴·(c1 + r²·(c2 + r²·c3))
    let cp = (c(2.443_315_7e-5) * r2 + c(-1.388_731_6e-3)) * r2 + c(4.166_664_6e-2);
    let cos_r = (c(1.0) - r2 * c(0.5)) + r2 * r2 * cp;
    // The quadrant k mod 4 sits in the low bits of t's mantissa (ROUND_MAGIC ≡ 0 mod 4):
    // k = 0, 1, 2, 3 give sin x = sin r, cos r, −sin r, −cos r and cos x = cos r, −sin r,
    // −cos r, sin r; that is, select by bit 0 (with −sin r for the cosine), then negate
    // both by bit 1.
    let odd = t.bits_set(1);
    let s = V::select(odd, cos_r, sin_r);
    let co = V::select(odd, -sin_r, cos_r);
    let neg = V::select(t.bits_set(2), c(-0.0), c(0.0));
    (s.flip_sign(neg), co.flip_sign(neg))
}

/// Arc tangent of `y / x` by quadrant, `atan2(y, x)`, in `[−π, π]`.
///
/// `a = min(|x|, |y|) / max(|x|, |y|) ∈ [0, 1]` (the one division), `atan a` by a minimax
/// polynomial of degree 8 in `a²` (relative error 1.7e-8 before rounding), then the
/// quadrant: `π/2 − atan a` if `|y| > |x|`, `π − …` if `x` is negative (its sign bit, so
/// `−0` counts), with π/2 and π in two parts and `a` added to them exactly (Fast2Sum), so
/// that only the last addition rounds at the result's magnitude.
/// See the module doc for the special values.
#[inline(always)]
pub(crate) fn atan2<V: Vector>(y: V, x: V) -> V {
    let c = |v: f32| x.splat_like(v);
    let ax = x.abs();
    let ay = y.abs();
    let swap = ax.lt(ay);
    let num = V::select(swap, ax, ay);
    let den = V::select(swap, ay, ax);
    // 0/0 (both zero) is taken as 0, ∞/∞ (both infinite) as 1; NaN stays NaN (a NaN
    // operand makes `swap` false and lands in `num` or `den`, both comparisons false).
    let den = V::select(den.eq(c(0.0)), c(1.0), den);
    let a = V::select(num.eq(den), c(1.0), num / den);
    let z = a * a;
    let u = c(2.920_700_2e-3);
    let u = u * z + c(-1.636_795_9e-2);
    let u = u * z + c(4.321_190_7e-2);
    let u = u * z + c(-7.552_218e-2);
    let u = u * z + c(1.066_600_6e-1);
    let u = u * z + c(-1.421_105_6e-1);
    let u = u * z + c(1.999_377_3e-1);
    let u = u * z + c(-3.333_315_3e-1);
    // atan a = a + corr, kept apart so that a is added to the offset exactly.
    let corr = a * (z * u);
    // result = off + sign·atan a with off ∈ {0, π/2, π} (in two parts) and sign − when
    // exactly one of `swap` and `x < 0` holds, which is the sign bit of select(swap, −x, x).
    let xneg = x.sign_mask();
    let sign = V::select(swap, -x, x);
    let zero = c(0.0);
    let off_hi = V::select(
        swap,
        c(core::f32::consts::FRAC_PI_2),
        V::select(xneg, c(core::f32::consts::PI), zero),
    );
    let off_lo = V::select(swap, c(-4.371_139e-8), V::select(xneg, c(-8.742_278e-8), zero));
    let b = a.flip_sign(sign);
    let lo = corr.flip_sign(sign) + off_lo;
    // Fast2Sum (|off_hi| ≥ |b|): s + e = off_hi + b exactly, so only the last addition
    // rounds at the result's magnitude.
    let s = off_hi + b;
    let e = b - (s - off_hi);
    // Non-negative (or NaN), so flipping by y's sign bit is copysign.
    (s + (e + lo)).flip_sign(y)
}

/// Arc sine in `[−π/2, π/2]`: `atan2(x, sqrt((1 − x)(1 + x)))`; NaN for `|x| > 1`.
#[inline(always)]
pub(crate) fn asin<V: Vector>(x: V) -> V {
    let one = x.splat_like(1.0);
    atan2(x, ((one - x) * (one + x)).sqrt())
}

/// Arc cosine in `[0, π]`: `atan2(sqrt((1 − x)(1 + x)), x)`; NaN for `|x| > 1`.
#[inline(always)]
pub(crate) fn acos<V: Vector>(x: V) -> V {
    let one = x.splat_like(1.0);
    atan2(((one - x) * (one + x)).sqrt(), x)
}
