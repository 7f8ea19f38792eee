//! Vectorised trigonometry written once over [`Vector`]: the crate's own polynomials, never
//! libm or a per-ISA intrinsic, so that every backend gives the same bits.
//!
//! Error bounds (absolute, against the f64 reference, measured by `tests/lanes_math.rs`):
//! - [`sin_cos`]: ≤ 2e-7 on `[−8π, 8π]`, ≤ 1e-6 up to `|x| = 1e4`; NaN or ±∞ in, NaN out.
//! - [`atan2`]: ≤ 2.5e-7 everywhere finite; `atan2(±0, +0) = ±0`, `atan2(±0, −0) = ±π`;
//!   NaN in, NaN out; infinite inputs give NaN.
//! - [`asin`], [`acos`]: ≤ 5e-7 on `[−1, 1]`; NaN outside.

use super::Vector;

/// 1.5·2²³: adding and subtracting it rounds to the nearest integer (ties to even) for
/// `|x| < 2²²`, and leaves that integer in the low mantissa bits.
const ROUND_MAGIC: f32 = 12_582_912.0;

// π/2 in three parts (Cody–Waite): the first two have few enough significant bits that
// `k · part` is exact for |k| < 2¹³ (|x| up to about 1.3e4).
const PIO2_HI: f32 = 1.570_312_5;
const PIO2_MID: f32 = 4.837_513e-4;
const PIO2_LO: f32 = 7.549_79e-8;

/// `(sin x, cos x)`, both at once.
///
/// Cody–Waite reduction by π/2 to `r ∈ [−π/4, π/4]`, minimax polynomials (degree 7 for sine,
/// 8 for cosine), and a branch-free quadrant select.
#[inline(always)]
pub(crate) fn sin_cos<V: Vector>(x: V) -> (V, V) {
    let c = |v: f32| x.splat_like(v);
    let t = x * c(core::f32::consts::FRAC_2_PI) + c(ROUND_MAGIC);
    let k = t - c(ROUND_MAGIC);
    let r = ((x - k * c(PIO2_HI)) - k * c(PIO2_MID)) - k * c(PIO2_LO);
    let r2 = r * r;
    // sin r = r + r³·(s1 + r²·(s2 + r²·s3))
    let sp = (c(-1.951_529_6e-4) * r2 + c(8.332_161e-3)) * r2 + c(-1.666_665_5e-1);
    let sin_r = r + r * r2 * sp;
    // cos r = 1 − r²/2 + r⁴·(c1 + r²·(c2 + r²·c3))
    let cp = (c(2.443_315_7e-5) * r2 + c(-1.388_731_6e-3)) * r2 + c(4.166_664_6e-2);
    let cos_r = (c(1.0) - r2 * c(0.5)) + r2 * r2 * cp;
    // The quadrant k mod 4 sits in the low bits of t's mantissa.
    let odd = t.bits_set(1);
    let (s, co) = (V::select(odd, cos_r, sin_r), V::select(odd, sin_r, cos_r));
    let sin_neg = t.bits_set(2);
    let cos_neg = (odd | sin_neg) & !(odd & sin_neg);
    let neg = c(-0.0);
    let zero = c(0.0);
    (
        s.flip_sign(V::select(sin_neg, neg, zero)),
        co.flip_sign(V::select(cos_neg, neg, zero)),
    )
}

/// Arc tangent of `y / x` in `(−π, π]`, by quadrant: `atan2(y, x)`.
#[inline(always)]
pub(crate) fn atan2<V: Vector>(y: V, x: V) -> V {
    let c = |v: f32| x.splat_like(v);
    let ax = x.abs();
    let ay = y.abs();
    let swap = ax.lt(ay);
    let num = V::select(swap, ax, ay);
    let den = V::select(swap, ay, ax);
    // a = min/max in [0, 1]; 0/0 (both zero) is taken as 0.
    let both_zero = den.eq(c(0.0));
    let a = V::select(both_zero, c(0.0), num / V::select(both_zero, c(1.0), den));
    // Reduce to |a'| ≤ tan(π/8): above it, atan a = π/4 + atan((a − 1)/(a + 1)).
    let big = c(0.414_213_57).lt(a);
    let a2 = V::select(big, (a - c(1.0)) / (a + c(1.0)), a);
    let z = a2 * a2;
    let p = ((c(8.053_744_5e-2) * z - c(1.387_768_5e-1)) * z + c(1.997_771_1e-1)) * z
        - c(3.333_295e-1);
    let r = a2 + a2 * z * p;
    let r = V::select(big, r + c(core::f32::consts::FRAC_PI_4), r);
    // Undo the swap, then the quadrant: x's sign bit (so that −0 counts as negative).
    let r = V::select(swap, c(core::f32::consts::FRAC_PI_2) - r, r);
    let r = V::select(x.sign_mask(), c(core::f32::consts::PI) - r, r);
    // NaN inputs must give NaN: the selects above may have dropped them.
    let nan = !(x.eq(x) & y.eq(y));
    let r = V::select(nan, x + y, r);
    r.copysign(y)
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
