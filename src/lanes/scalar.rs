//! The scalar backend: one `f32` lane, plain Rust arithmetic, available everywhere. It is the
//! model every SIMD backend must match bit for bit in the deterministic mode.

use super::{Mask, Simd, Vector, WithSimd};

/// The one-lane backend token; always available.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Scalar;

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn to_bits(self) -> u32 {
        u32::from(self)
    }
}

impl Vector for f32 {
    type Mask = bool;

    #[inline(always)]
    fn splat_like(self, x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // libm's sqrtf is correctly rounded, as IEEE-754 requires and the SIMD backends give.
        libm::sqrtf(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::from_bits(self.to_bits() & 0x7fff_ffff)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
    #[inline(always)]
    fn sign_mask(self) -> bool {
        self.to_bits() >> 31 != 0
    }
    #[inline(always)]
    fn bits_set(self, bits: u32) -> bool {
        self.to_bits() & bits != 0
    }
    #[inline(always)]
    fn flip_sign(self, sign_of: Self) -> Self {
        f32::from_bits(self.to_bits() ^ (sign_of.to_bits() & 0x8000_0000))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn rsqrt_fast(self) -> Self {
        1.0 / libm::sqrtf(self)
    }
    #[inline(always)]
    fn recip_fast(self) -> Self {
        1.0 / self
    }
}

impl Simd for Scalar {
    const LANES: usize = 1;
    const REGISTERS: usize = 16;
    type V = f32;

    #[inline(always)]
    fn splat(self, x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn load(self, src: &[f32]) -> f32 {
        src.first().copied().unwrap_or(0.0)
    }
    #[inline(always)]
    fn store(self, v: f32, dst: &mut [f32]) {
        if let Some(d) = dst.first_mut() {
            *d = v;
        }
    }
    #[inline(always)]
    fn vectorize<W: WithSimd>(self, w: W) -> W::Output {
        w.with_simd(self)
    }
}
