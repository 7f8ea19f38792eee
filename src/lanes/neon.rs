//! The NEON backend: four `f32` lanes in `float32x4_t`. NEON is part of the aarch64
//! baseline, so this backend is always available there.

use super::skin::{self, Transpose4};
use super::{Mask, PaletteDualQuat, PaletteMatrix, Precision, Simd, Vector, WithSimd};
use core::arch::aarch64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// The NEON token. aarch64 guarantees NEON, so it can always be made.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Neon(());

impl Neon {
    /// The token; NEON is baseline on aarch64.
    #[inline(always)]
    pub(crate) fn new() -> Option<Self> {
        Some(Neon(()))
    }
}

/// Four lanes.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct F32x4(float32x4_t);

/// A four-lane mask: all ones or all zeros per lane.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct M32x4(uint32x4_t);

// SAFETY (every block in this file): NEON is enabled on every aarch64 target, so its
// intrinsics may always run; loads and stores go through pointers checked as stated there.
macro_rules! neon {
    ($e:expr) => {
        unsafe { $e }
    };
}

impl Mask for M32x4 {
    #[inline(always)]
    fn any(self) -> bool {
        neon!(vmaxvq_u32(self.0)) != 0
    }
    #[inline(always)]
    fn to_bits(self) -> u32 {
        const WEIGHTS: [u32; 4] = [1, 2, 4, 8];
        // The weights array holds four u32s, as `vld1q_u32` reads.
        neon!(vaddvq_u32(vandq_u32(self.0, vld1q_u32(WEIGHTS.as_ptr()))))
    }
}
impl BitAnd for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        M32x4(neon!(vandq_u32(self.0, o.0)))
    }
}
impl BitOr for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        M32x4(neon!(vorrq_u32(self.0, o.0)))
    }
}
impl Not for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        M32x4(neon!(vmvnq_u32(self.0)))
    }
}

macro_rules! binop {
    ($Tr:ident, $f:ident, $intr:ident) => {
        impl $Tr for F32x4 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F32x4(neon!($intr(self.0, o.0)))
            }
        }
    };
}
binop!(Add, add, vaddq_f32);
binop!(Sub, sub, vsubq_f32);
binop!(Mul, mul, vmulq_f32);
binop!(Div, div, vdivq_f32);

impl Neg for F32x4 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        F32x4(neon!(vnegq_f32(self.0)))
    }
}

impl Vector for F32x4 {
    type Mask = M32x4;

    #[inline(always)]
    fn splat_like(self, x: f32) -> Self {
        F32x4(neon!(vdupq_n_f32(x)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32x4(neon!(vsqrtq_f32(self.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32x4(neon!(vabsq_f32(self.0)))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M32x4 {
        M32x4(neon!(vcltq_f32(self.0, o.0)))
    }
    #[inline(always)]
    fn le(self, o: Self) -> M32x4 {
        M32x4(neon!(vcleq_f32(self.0, o.0)))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M32x4 {
        M32x4(neon!(vceqq_f32(self.0, o.0)))
    }
    #[inline(always)]
    fn select(m: M32x4, a: Self, b: Self) -> Self {
        F32x4(neon!(vbslq_f32(m.0, a.0, b.0)))
    }
    #[inline(always)]
    fn sign_mask(self) -> M32x4 {
        self.bits_set(0x8000_0000)
    }
    #[inline(always)]
    fn bits_set(self, bits: u32) -> M32x4 {
        M32x4(neon!(vtstq_u32(vreinterpretq_u32_f32(self.0), vdupq_n_u32(bits))))
    }
    #[inline(always)]
    fn flip_sign(self, sign_of: Self) -> Self {
        neon!({
            let sign = vandq_u32(vreinterpretq_u32_f32(sign_of.0), vdupq_n_u32(0x8000_0000));
            F32x4(vreinterpretq_f32_u32(veorq_u32(vreinterpretq_u32_f32(self.0), sign)))
        })
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        F32x4(neon!(vfmaq_f32(c.0, self.0, b.0)))
    }
    #[inline(always)]
    fn rsqrt_fast(self) -> Self {
        // 8-bit estimate, two Newton steps (vrsqrts computes (3 − a·b)/2).
        neon!({
            let mut y = vrsqrteq_f32(self.0);
            y = vmulq_f32(y, vrsqrtsq_f32(vmulq_f32(self.0, y), y));
            y = vmulq_f32(y, vrsqrtsq_f32(vmulq_f32(self.0, y), y));
            F32x4(y)
        })
    }
    #[inline(always)]
    fn recip_fast(self) -> Self {
        // 8-bit estimate, two Newton steps (vrecps computes 2 − a·b).
        neon!({
            let mut y = vrecpeq_f32(self.0);
            y = vmulq_f32(y, vrecpsq_f32(self.0, y));
            y = vmulq_f32(y, vrecpsq_f32(self.0, y));
            F32x4(y)
        })
    }
}

impl Transpose4 for Neon {
    #[inline(always)]
    fn transpose4(self, r: [F32x4; 4]) -> [F32x4; 4] {
        let [F32x4(a), F32x4(b), F32x4(c), F32x4(d)] = r;
        neon!({
            // [a0 b0 a2 b2], [a1 b1 a3 b3], and the same of c, d; then 64-bit halves.
            let (t0, t1) =
                (vreinterpretq_f64_f32(vtrn1q_f32(a, b)), vreinterpretq_f64_f32(vtrn2q_f32(a, b)));
            let (t2, t3) =
                (vreinterpretq_f64_f32(vtrn1q_f32(c, d)), vreinterpretq_f64_f32(vtrn2q_f32(c, d)));
            [
                F32x4(vreinterpretq_f32_f64(vtrn1q_f64(t0, t2))),
                F32x4(vreinterpretq_f32_f64(vtrn1q_f64(t1, t3))),
                F32x4(vreinterpretq_f32_f64(vtrn2q_f64(t0, t2))),
                F32x4(vreinterpretq_f32_f64(vtrn2q_f64(t1, t3))),
            ]
        })
    }
}

impl Simd for Neon {
    const LANES: usize = 4;
    const REGISTERS: usize = 32;
    type V = F32x4;

    #[inline(always)]
    fn splat(self, x: f32) -> F32x4 {
        F32x4(neon!(vdupq_n_f32(x)))
    }
    #[inline(always)]
    fn load(self, src: &[f32]) -> F32x4 {
        if src.len() >= 4 {
            // The slice holds at least four floats; `vld1q` needs only f32 alignment.
            F32x4(neon!(vld1q_f32(src.as_ptr())))
        } else {
            self.load_partial(src)
        }
    }
    #[inline(always)]
    fn store(self, v: F32x4, dst: &mut [f32]) {
        if dst.len() >= 4 {
            // The slice has room for four floats; `vst1q` needs only f32 alignment.
            neon!(vst1q_f32(dst.as_mut_ptr(), v.0))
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
        // NEON is already enabled for the whole aarch64 target.
        w.with_simd(self)
    }
}
