//! The wasm simd128 backend: four `f32` lanes in `v128`. wasm has no run-time feature
//! detection, so this backend exists only in builds with `-C target-feature=+simd128`.

use super::skin::{self, Transpose4};
use super::{Mask, PaletteDualQuat, PaletteMatrix, Precision, Simd, Vector, WithSimd};
use core::arch::wasm32::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// The simd128 token; the build enabled simd128, so it can always be made.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Simd128(());

impl Simd128 {
    /// The token; this build enables simd128.
    #[inline(always)]
    pub(crate) fn new() -> Option<Self> {
        Some(Simd128(()))
    }
}

/// Four lanes.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct F32x4(v128);

/// A four-lane mask: all ones or all zeros per lane.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct M32x4(v128);

impl Mask for M32x4 {
    #[inline(always)]
    fn any(self) -> bool {
        v128_any_true(self.0)
    }
    #[inline(always)]
    fn to_bits(self) -> u32 {
        u32::from(i32x4_bitmask(self.0))
    }
}
impl BitAnd for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        M32x4(v128_and(self.0, o.0))
    }
}
impl BitOr for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        M32x4(v128_or(self.0, o.0))
    }
}
impl Not for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        M32x4(v128_not(self.0))
    }
}

macro_rules! binop {
    ($Tr:ident, $f:ident, $intr:ident) => {
        impl $Tr for F32x4 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F32x4($intr(self.0, o.0))
            }
        }
    };
}
binop!(Add, add, f32x4_add);
binop!(Sub, sub, f32x4_sub);
binop!(Mul, mul, f32x4_mul);
binop!(Div, div, f32x4_div);

impl Neg for F32x4 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        F32x4(f32x4_neg(self.0))
    }
}

impl Vector for F32x4 {
    type Mask = M32x4;

    #[inline(always)]
    fn splat_like(self, x: f32) -> Self {
        F32x4(f32x4_splat(x))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32x4(f32x4_sqrt(self.0))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32x4(f32x4_abs(self.0))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M32x4 {
        M32x4(f32x4_lt(self.0, o.0))
    }
    #[inline(always)]
    fn le(self, o: Self) -> M32x4 {
        M32x4(f32x4_le(self.0, o.0))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M32x4 {
        M32x4(f32x4_eq(self.0, o.0))
    }
    #[inline(always)]
    fn select(m: M32x4, a: Self, b: Self) -> Self {
        F32x4(v128_bitselect(a.0, b.0, m.0))
    }
    #[inline(always)]
    fn sign_mask(self) -> M32x4 {
        M32x4(i32x4_shr(self.0, 31))
    }
    #[inline(always)]
    fn bits_set(self, bits: u32) -> M32x4 {
        let masked = v128_and(self.0, u32x4_splat(bits));
        M32x4(v128_not(i32x4_eq(masked, u32x4_splat(0))))
    }
    #[inline(always)]
    fn flip_sign(self, sign_of: Self) -> Self {
        F32x4(v128_xor(self.0, v128_and(sign_of.0, u32x4_splat(0x8000_0000))))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        // simd128 has no FMA (only the relaxed-simd proposal does).
        self * b + c
    }
    #[inline(always)]
    fn rsqrt_fast(self) -> Self {
        // No estimate instruction: the exact form.
        self.splat_like(1.0) / self.sqrt()
    }
    #[inline(always)]
    fn recip_fast(self) -> Self {
        self.splat_like(1.0) / self
    }
}

impl Transpose4 for Simd128 {
    #[inline(always)]
    fn transpose4(self, r: [F32x4; 4]) -> [F32x4; 4] {
        let [F32x4(a), F32x4(b), F32x4(c), F32x4(d)] = r;
        // [a0 b0 a1 b1], [a2 b2 a3 b3], and the same of c, d; then 64-bit halves.
        let (t0, t1) = (i32x4_shuffle::<0, 4, 1, 5>(a, b), i32x4_shuffle::<2, 6, 3, 7>(a, b));
        let (t2, t3) = (i32x4_shuffle::<0, 4, 1, 5>(c, d), i32x4_shuffle::<2, 6, 3, 7>(c, d));
        [
            F32x4(i64x2_shuffle::<0, 2>(t0, t2)),
            F32x4(i64x2_shuffle::<1, 3>(t0, t2)),
            F32x4(i64x2_shuffle::<0, 2>(t1, t3)),
            F32x4(i64x2_shuffle::<1, 3>(t1, t3)),
        ]
    }
}

impl Simd for Simd128 {
    const LANES: usize = 4;
    const REGISTERS: usize = 16;
    type V = F32x4;

    #[inline(always)]
    fn splat(self, x: f32) -> F32x4 {
        F32x4(f32x4_splat(x))
    }
    #[inline(always)]
    fn load(self, src: &[f32]) -> F32x4 {
        if src.len() >= 4 {
            // SAFETY: the slice holds at least four floats; `v128_load` has no alignment
            // requirement.
            F32x4(unsafe { v128_load(src.as_ptr().cast()) })
        } else {
            self.load_partial(src)
        }
    }
    #[inline(always)]
    fn store(self, v: F32x4, dst: &mut [f32]) {
        if dst.len() >= 4 {
            // SAFETY: the slice has room for four floats; `v128_store` has no alignment
            // requirement.
            unsafe { v128_store(dst.as_mut_ptr().cast(), v.0) }
        } else {
            self.store_partial(v, dst)
        }
    }
    #[inline(always)]
    fn blend_matrices<P: Precision, const K: usize>(
        self,
        palette: &[PaletteMatrix],
        joints: &[&[u16]; K],
        weights: &[&[f32]; K],
    ) -> [F32x4; 12] {
        skin::blend_matrices_records4::<Self, P, K>(self, palette, joints, weights)
    }
    #[inline(always)]
    fn gather_dual_quats(self, palette: &[PaletteDualQuat], joints: &[u16]) -> [F32x4; 8] {
        skin::gather_dual_quats_records4(self, palette, joints)
    }
    #[inline(always)]
    fn vectorize<W: WithSimd>(self, w: W) -> W::Output {
        // simd128 is already enabled for the whole build.
        w.with_simd(self)
    }
}
