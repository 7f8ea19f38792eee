//! The AVX-512F backend: sixteen `f32` lanes in `__m512`, `__mmask16` masks, detected at run
//! time. The last partial chunk uses the native masked load and store.

use super::{Mask, PaletteDualQuat, PaletteMatrix, Precision, Simd, Vector, WithSimd};
use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// The AVX-512F token: only made when the CPU (and OS) support AVX-512F.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512(());

cpufeatures::new!(avx512f, "avx512f");

impl Avx512 {
    /// The token, if this CPU runs AVX-512F.
    #[inline]
    pub(crate) fn new() -> Option<Self> {
        if avx512f::get() { Some(Avx512(())) } else { None }
    }
}

/// Sixteen lanes.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct F32x16(__m512);

/// A sixteen-lane mask, one bit per lane.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct M16(__mmask16);

// SAFETY (every block in this file): values of `F32x16` are only made through an `Avx512`
// token, which exists only when AVX-512F was detected; loads and stores go through pointers
// checked as stated there.
macro_rules! avx512 {
    ($e:expr) => {
        unsafe { $e }
    };
}

impl Mask for M16 {
    #[inline(always)]
    fn any(self) -> bool {
        self.0 != 0
    }
    #[inline(always)]
    fn to_bits(self) -> u32 {
        u32::from(self.0)
    }
}
impl BitAnd for M16 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        M16(self.0 & o.0)
    }
}
impl BitOr for M16 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        M16(self.0 | o.0)
    }
}
impl Not for M16 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        M16(!self.0)
    }
}

macro_rules! binop {
    ($Tr:ident, $f:ident, $intr:ident) => {
        impl $Tr for F32x16 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F32x16(avx512!($intr(self.0, o.0)))
            }
        }
    };
}
binop!(Add, add, _mm512_add_ps);
binop!(Sub, sub, _mm512_sub_ps);
binop!(Mul, mul, _mm512_mul_ps);
binop!(Div, div, _mm512_div_ps);

impl Neg for F32x16 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.flip_sign(self.splat_like(-0.0))
    }
}

impl F32x16 {
    #[inline(always)]
    fn bits(self) -> __m512i {
        avx512!(_mm512_castps_si512(self.0))
    }
    #[inline(always)]
    fn from_bits(v: __m512i) -> Self {
        F32x16(avx512!(_mm512_castsi512_ps(v)))
    }
}

impl Vector for F32x16 {
    type Mask = M16;

    #[inline(always)]
    fn splat_like(self, x: f32) -> Self {
        F32x16(avx512!(_mm512_set1_ps(x)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32x16(avx512!(_mm512_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32x16(avx512!(_mm512_abs_ps(self.0)))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M16 {
        M16(avx512!(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn le(self, o: Self) -> M16 {
        M16(avx512!(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M16 {
        M16(avx512!(_mm512_cmp_ps_mask::<_CMP_EQ_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn select(m: M16, a: Self, b: Self) -> Self {
        F32x16(avx512!(_mm512_mask_blend_ps(m.0, b.0, a.0)))
    }
    #[inline(always)]
    fn sign_mask(self) -> M16 {
        self.bits_set(0x8000_0000)
    }
    #[inline(always)]
    fn bits_set(self, bits: u32) -> M16 {
        M16(avx512!(_mm512_test_epi32_mask(self.bits(), _mm512_set1_epi32(bits as i32))))
    }
    #[inline(always)]
    fn flip_sign(self, sign_of: Self) -> Self {
        let sign = avx512!(_mm512_and_si512(sign_of.bits(), _mm512_set1_epi32(i32::MIN)));
        Self::from_bits(avx512!(_mm512_xor_si512(self.bits(), sign)))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        F32x16(avx512!(_mm512_fmadd_ps(self.0, b.0, c.0)))
    }
    #[inline(always)]
    fn rsqrt_fast(self) -> Self {
        // 14-bit estimate, one Newton step: y·(1.5 − 0.5·x·y²).
        let y = F32x16(avx512!(_mm512_rsqrt14_ps(self.0)));
        let half_x = self * self.splat_like(0.5);
        y * (self.splat_like(1.5) - half_x * y * y)
    }
    #[inline(always)]
    fn recip_fast(self) -> Self {
        let y = F32x16(avx512!(_mm512_rcp14_ps(self.0)));
        y * (self.splat_like(2.0) - self * y)
    }
}

mod hierarchy;
mod skin;

impl Simd for Avx512 {
    const LANES: usize = 16;
    const REGISTERS: usize = 32;
    type V = F32x16;

    #[inline(always)]
    fn splat(self, x: f32) -> F32x16 {
        F32x16(avx512!(_mm512_set1_ps(x)))
    }
    #[inline(always)]
    fn load(self, src: &[f32]) -> F32x16 {
        if src.len() >= 16 {
            // The slice holds at least sixteen floats; `loadu` has no alignment requirement.
            F32x16(avx512!(_mm512_loadu_ps(src.as_ptr())))
        } else {
            self.load_partial(src)
        }
    }
    #[inline(always)]
    fn store(self, v: F32x16, dst: &mut [f32]) {
        if dst.len() >= 16 {
            // The slice has room for sixteen floats; `storeu` has no alignment requirement.
            avx512!(_mm512_storeu_ps(dst.as_mut_ptr(), v.0))
        } else {
            self.store_partial(v, dst)
        }
    }
    #[inline(always)]
    fn load_partial(self, src: &[f32]) -> F32x16 {
        let mask = lane_mask(src.len());
        // The mask enables only the first `min(len, 16)` lanes, all inside the slice; masked
        // lanes are neither read nor faulted on, and come back as zero.
        F32x16(avx512!(_mm512_maskz_loadu_ps(mask, src.as_ptr())))
    }
    #[inline(always)]
    fn store_partial(self, v: F32x16, dst: &mut [f32]) {
        let mask = lane_mask(dst.len());
        // The mask enables only the first `min(len, 16)` lanes, all inside the slice.
        avx512!(_mm512_mask_storeu_ps(dst.as_mut_ptr(), mask, v.0))
    }
    #[inline(always)]
    fn gather(self, base: &[f32], idx: &[u32]) -> F32x16 {
        let Some(last) = base.len().checked_sub(1) else {
            return self.splat(0.0);
        };
        if last > i32::MAX as usize {
            return self.splat(0.0);
        }
        // Lanes without an index read index 0 (the masked load leaves them zero).
        let mask = lane_mask(idx.len());
        avx512!({
            // The mask enables only lanes inside `idx`; every index is clamped to `last`, so
            // each gathered read lies inside `base`.
            let i = _mm512_maskz_loadu_epi32(mask, idx.as_ptr().cast());
            let i = _mm512_min_epu32(i, _mm512_set1_epi32(last as i32));
            F32x16(_mm512_i32gather_ps::<4>(i, base.as_ptr().cast()))
        })
    }
    #[inline(always)]
    fn blend_matrices<P: Precision, const K: usize>(
        self,
        palette: &[PaletteMatrix],
        joints: &[&[u16]; K],
        weights: &[&[f32]; K],
    ) -> [F32x16; 12] {
        skin::blend_matrices::<P, K>(self, palette, joints, weights)
    }
    #[inline(always)]
    fn gather_dual_quats(self, palette: &[PaletteDualQuat], joints: &[u16]) -> [F32x16; 8] {
        skin::gather_dual_quats(self, palette, joints)
    }
    #[inline(always)]
    fn local_to_model<P: Precision>(
        self,
        locals: [&[f32]; 10],
        models: &mut [&mut [f32]; 12],
        parents: &[u16],
        range: (usize, usize),
        level_order: bool,
    ) {
        hierarchy::local_to_model::<P>(self, locals, models, parents, range, level_order)
    }
    /// In registers: the default's hardware gathers would read the block straight after the
    /// caller's stores to it, and a gather waits for them to reach the cache.
    #[inline(always)]
    fn transpose_block(self, src: &[f32], dst: &mut [f32]) {
        if src.len() < 256 || dst.len() < 256 {
            // Short slices (the crate passes whole blocks): float by float.
            return super::transpose_block_by_floats(16, src, dst);
        }
        let mut r = [avx512!(_mm512_setzero_ps()); 16];
        for (i, r) in r.iter_mut().enumerate() {
            // `src` holds at least 256 floats, so row `i < 16` (floats 16i..16i + 16) is in it.
            *r = avx512!(_mm512_loadu_ps(src.as_ptr().add(16 * i)));
        }
        for (j, v) in skin::transpose_16x16(r).into_iter().enumerate() {
            // `dst` holds at least 256 floats, so row `j < 16` is inside it.
            avx512!(_mm512_storeu_ps(dst.as_mut_ptr().add(16 * j), v));
        }
    }
    #[inline(always)]
    fn transpose_block_to(
        self,
        src: &[f32],
        tile: &mut [f32],
        dst: &mut [f32],
        stride: usize,
        rows: usize,
        cols: usize,
    ) {
        if src.len() < 256 {
            // Short slices (the crate passes whole blocks): through the tile.
            return super::transpose_block_to_through_tile(
                self, src, tile, dst, stride, rows, cols,
            );
        }
        let mut r = [avx512!(_mm512_setzero_ps()); 16];
        for (i, r) in r.iter_mut().enumerate() {
            // `src` holds at least 256 floats, so row `i < 16` (floats 16i..16i + 16) is in it.
            *r = avx512!(_mm512_loadu_ps(src.as_ptr().add(16 * i)));
        }
        let block = skin::transpose_16x16(r);
        if super::whole_block_fits(dst.len(), stride, rows, cols, 16) {
            let p = dst.as_mut_ptr();
            for (j, v) in block.iter().enumerate() {
                // Row `j < 16` is floats `j·stride..j·stride + 16`, inside `dst` (checked:
                // `15·stride + 16 ≤ dst.len()`); `storeu` has no alignment requirement.
                avx512!(_mm512_storeu_ps(p.add(j * stride), *v));
            }
            return;
        }
        for (j, v) in block.into_iter().enumerate().take(rows) {
            let at = j * stride;
            // Lanes `0..cols` of the row, where it fits (`store` writes only what `d` holds).
            if let Some(d) = dst.get_mut(at..at.saturating_add(cols.min(16))) {
                self.store(F32x16(v), d);
            }
        }
    }
    #[inline(always)]
    fn store_records(
        self,
        m: &[F32x16; 12],
        out: &mut [PaletteMatrix],
        at: usize,
        step: usize,
        len: usize,
        stream: bool,
    ) {
        let z = avx512!(_mm512_setzero_ps());
        // Destructured, not `array::map`, whose closure calls can stay out of line.
        let [a, b, c, d, e, f, g, h, i, j, k, l] = *m;
        let [a, b, c, d, e, f, g, h, i, j, k, l] =
            [a.0, b.0, c.0, d.0, e.0, f.0, g.0, h.0, i.0, j.0, k.0, l.0];
        let records = skin::transpose_16x16([a, b, c, d, e, f, g, h, i, j, k, l, z, z, z, z]);
        for (n, v) in records.iter().enumerate().take(len) {
            if let Some(r) = super::record_index(at, step, n).and_then(|x| out.get_mut(x)) {
                let p = r.0.as_mut_ptr();
                // `PaletteMatrix` is `align(64)` and 16 floats: the aligned store's and
                // `stream_ps`' requirement.
                if stream {
                    avx512!(_mm512_stream_ps(p, *v))
                } else {
                    avx512!(_mm512_store_ps(p, *v))
                }
            }
        }
    }
    #[inline(always)]
    fn store_record_streaming(self, rec: &PaletteMatrix, dst: &mut PaletteMatrix) {
        // `PaletteMatrix` is `align(64)`, the alignment `stream_ps` requires.
        avx512!(_mm512_stream_ps(dst.0.as_mut_ptr(), _mm512_loadu_ps(rec.0.as_ptr())))
    }
    #[inline(always)]
    fn stream_fence(self) {
        avx512!(_mm_sfence())
    }
    #[inline(always)]
    fn vectorize<W: WithSimd>(self, w: W) -> W::Output {
        #[target_feature(enable = "avx512f")]
        fn run<W: WithSimd>(s: Avx512, w: W) -> W::Output {
            w.with_simd(s)
        }
        // SAFETY: the token exists only when AVX-512F was detected.
        unsafe { run(self, w) }
    }
}

/// The mask of the first `min(n, 16)` lanes.
#[inline(always)]
fn lane_mask(n: usize) -> __mmask16 {
    if n >= 16 { 0xffff } else { ((1u32 << n) - 1) as __mmask16 }
}
