//! The AVX2+FMA backend: eight `f32` lanes in `__m256`, detected at run time.

use super::{Mask, PaletteDualQuat, PaletteMatrix, Precision, Simd, Vector, WithSimd};
use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// The AVX2+FMA token: only made when the CPU (and OS) support AVX2 and FMA.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2(());

cpufeatures::new!(avx2_fma, "avx", "avx2", "fma");

impl Avx2 {
    /// The token, if this CPU runs AVX2 and FMA.
    #[inline]
    pub(crate) fn new() -> Option<Self> {
        if avx2_fma::get() { Some(Avx2(())) } else { None }
    }
}

/// Eight lanes.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct F32x8(__m256);

/// An eight-lane mask: all ones or all zeros per lane.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct M32x8(__m256);

// SAFETY (every block in this file): values of these types are only made through an `Avx2`
// token, which exists only when AVX, AVX2 and FMA were detected; loads and stores go
// through pointers checked as stated there.
macro_rules! avx {
    ($e:expr) => {
        unsafe { $e }
    };
}

impl Mask for M32x8 {
    #[inline(always)]
    fn any(self) -> bool {
        avx!(_mm256_movemask_ps(self.0)) != 0
    }
    #[inline(always)]
    fn to_bits(self) -> u32 {
        avx!(_mm256_movemask_ps(self.0)) as u32
    }
}

impl BitAnd for M32x8 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        M32x8(avx!(_mm256_and_ps(self.0, o.0)))
    }
}
impl BitOr for M32x8 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        M32x8(avx!(_mm256_or_ps(self.0, o.0)))
    }
}
impl Not for M32x8 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        M32x8(avx!(_mm256_xor_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))))
    }
}

macro_rules! binop {
    ($Tr:ident, $f:ident, $intr:ident) => {
        impl $Tr for F32x8 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F32x8(avx!($intr(self.0, o.0)))
            }
        }
    };
}
binop!(Add, add, _mm256_add_ps);
binop!(Sub, sub, _mm256_sub_ps);
binop!(Mul, mul, _mm256_mul_ps);
binop!(Div, div, _mm256_div_ps);

impl Neg for F32x8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        F32x8(avx!(_mm256_xor_ps(self.0, _mm256_set1_ps(-0.0))))
    }
}

impl Vector for F32x8 {
    type Mask = M32x8;

    #[inline(always)]
    fn splat_like(self, x: f32) -> Self {
        F32x8(avx!(_mm256_set1_ps(x)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32x8(avx!(_mm256_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32x8(avx!(_mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0)))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M32x8 {
        M32x8(avx!(_mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn le(self, o: Self) -> M32x8 {
        M32x8(avx!(_mm256_cmp_ps::<_CMP_LE_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M32x8 {
        M32x8(avx!(_mm256_cmp_ps::<_CMP_EQ_OQ>(self.0, o.0)))
    }
    #[inline(always)]
    fn select(m: M32x8, a: Self, b: Self) -> Self {
        F32x8(avx!(_mm256_blendv_ps(b.0, a.0, m.0)))
    }
    #[inline(always)]
    fn sign_mask(self) -> M32x8 {
        M32x8(avx!(_mm256_castsi256_ps(_mm256_srai_epi32::<31>(_mm256_castps_si256(self.0)))))
    }
    #[inline(always)]
    fn bits_set(self, bits: u32) -> M32x8 {
        avx!({
            let v = _mm256_castps_si256(self.0);
            let masked = _mm256_and_si256(v, _mm256_set1_epi32(bits as i32));
            let zero = _mm256_cmpeq_epi32(masked, _mm256_setzero_si256());
            M32x8(_mm256_castsi256_ps(_mm256_xor_si256(zero, _mm256_set1_epi32(-1))))
        })
    }
    #[inline(always)]
    fn flip_sign(self, sign_of: Self) -> Self {
        F32x8(avx!(_mm256_xor_ps(self.0, _mm256_and_ps(sign_of.0, _mm256_set1_ps(-0.0)))))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        F32x8(avx!(_mm256_fmadd_ps(self.0, b.0, c.0)))
    }
    #[inline(always)]
    fn rsqrt_fast(self) -> Self {
        // 12-bit estimate, one Newton step: y·(1.5 − 0.5·x·y²).
        let y = F32x8(avx!(_mm256_rsqrt_ps(self.0)));
        let half_x = self * self.splat_like(0.5);
        y * (self.splat_like(1.5) - half_x * y * y)
    }
    #[inline(always)]
    fn recip_fast(self) -> Self {
        let y = F32x8(avx!(_mm256_rcp_ps(self.0)));
        y * (self.splat_like(2.0) - self * y)
    }
}

mod hierarchy;
mod skin;

impl Simd for Avx2 {
    const LANES: usize = 8;
    const REGISTERS: usize = 16;
    type V = F32x8;

    #[inline(always)]
    fn splat(self, x: f32) -> F32x8 {
        F32x8(avx!(_mm256_set1_ps(x)))
    }
    #[inline(always)]
    fn load(self, src: &[f32]) -> F32x8 {
        if src.len() >= 8 {
            // The slice holds at least eight floats; `loadu` has no alignment requirement.
            F32x8(avx!(_mm256_loadu_ps(src.as_ptr())))
        } else {
            self.load_partial(src)
        }
    }
    #[inline(always)]
    fn store(self, v: F32x8, dst: &mut [f32]) {
        if dst.len() >= 8 {
            // The slice has room for eight floats; `storeu` has no alignment requirement.
            avx!(_mm256_storeu_ps(dst.as_mut_ptr(), v.0))
        } else {
            self.store_partial(v, dst)
        }
    }
    #[inline(always)]
    fn gather(self, base: &[f32], idx: &[u32]) -> F32x8 {
        match base.len().checked_sub(1) {
            Some(last) if idx.len() >= 8 && last <= i32::MAX as usize => avx!({
                // `idx` holds at least eight u32s for the unaligned load; every index is
                // clamped to `last`, so each gathered read lies inside `base`.
                let i = _mm256_loadu_si256(idx.as_ptr().cast());
                let i = _mm256_min_epu32(i, _mm256_set1_epi32(last as i32));
                F32x8(_mm256_i32gather_ps::<4>(base.as_ptr(), i))
            }),
            _ => {
                let mut buf = [0.0f32; 16];
                if let Some(last) = base.len().checked_sub(1) {
                    for (b, i) in buf.iter_mut().zip(idx).take(8) {
                        *b = base.get((*i as usize).min(last)).copied().unwrap_or(0.0);
                    }
                    if idx.len() < 8 {
                        let first = base.first().copied().unwrap_or(0.0);
                        buf.iter_mut().take(8).skip(idx.len()).for_each(|b| *b = first);
                    }
                }
                self.load(&buf)
            }
        }
    }
    #[inline(always)]
    fn blend_matrices<P: Precision, const K: usize>(
        self,
        palette: &[PaletteMatrix],
        joints: &[&[u16]; K],
        weights: &[&[f32]; K],
    ) -> [F32x8; 12] {
        skin::blend_matrices::<P, K>(self, palette, joints, weights)
    }
    #[inline(always)]
    fn gather_dual_quats(self, palette: &[PaletteDualQuat], joints: &[u16]) -> [F32x8; 8] {
        skin::gather_dual_quats(self, palette, joints)
    }
    #[inline(always)]
    fn transpose_block(self, src: &[f32], dst: &mut [f32]) {
        if src.len() < 64 || dst.len() < 64 {
            // Short slices (the crate passes whole blocks): float by float.
            return super::transpose_block_by_floats(8, src, dst);
        }
        let mut r = [avx!(_mm256_setzero_ps()); 8];
        for (i, r) in r.iter_mut().enumerate() {
            // `src` holds at least 64 floats, so row `i < 8` (floats 8i..8i + 8) is inside it.
            *r = avx!(_mm256_loadu_ps(src.as_ptr().add(8 * i)));
        }
        for (j, v) in skin::transpose_8x8(r).into_iter().enumerate() {
            // `dst` holds at least 64 floats, so row `j < 8` is inside it.
            avx!(_mm256_storeu_ps(dst.as_mut_ptr().add(8 * j), v.0));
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
        if src.len() < 64 {
            // Short slices (the crate passes whole blocks): through the tile.
            return super::transpose_block_to_through_tile(
                self, src, tile, dst, stride, rows, cols,
            );
        }
        let mut r = [avx!(_mm256_setzero_ps()); 8];
        for (i, r) in r.iter_mut().enumerate() {
            // `src` holds at least 64 floats, so row `i < 8` (floats 8i..8i + 8) is inside it.
            *r = avx!(_mm256_loadu_ps(src.as_ptr().add(8 * i)));
        }
        let block = skin::transpose_8x8(r);
        if super::whole_block_fits(dst.len(), stride, rows, cols, 8) {
            let p = dst.as_mut_ptr();
            for (j, v) in block.iter().enumerate() {
                // Row `j < 8` is floats `j·stride..j·stride + 8`, inside `dst` (checked:
                // `7·stride + 8 ≤ dst.len()`); `storeu` has no alignment requirement.
                avx!(_mm256_storeu_ps(p.add(j * stride), v.0));
            }
            return;
        }
        for (j, v) in block.into_iter().enumerate().take(rows) {
            let at = j * stride;
            // Lanes `0..cols` of the row, where it fits (`store` writes only what `d` holds).
            if let Some(d) = dst.get_mut(at..at.saturating_add(cols.min(8))) {
                self.store(v, d);
            }
        }
    }
    #[inline(always)]
    fn store_records(
        self,
        m: &[F32x8; 12],
        out: &mut [PaletteMatrix],
        at: usize,
        step: usize,
        len: usize,
        stream: bool,
    ) {
        let z = avx!(_mm256_setzero_ps());
        // Destructured, not `array::map`, whose closure calls can stay out of line.
        let [a, b, c, d, e, f, g, h, i, j, k, l] = *m;
        let [a, b, c, d, e, f, g, h, i, j, k, l] =
            [a.0, b.0, c.0, d.0, e.0, f.0, g.0, h.0, i.0, j.0, k.0, l.0];
        // Entries 0..8 and 8..16 of each lane's record.
        let lo = skin::transpose_8x8([a, b, c, d, e, f, g, h]);
        let hi = skin::transpose_8x8([i, j, k, l, z, z, z, z]);
        for (n, (x, y)) in lo.iter().zip(&hi).enumerate().take(len) {
            if let Some(r) = super::record_index(at, step, n).and_then(|i| out.get_mut(i)) {
                let p = r.0.as_mut_ptr();
                // `PaletteMatrix` is `align(64)`: both halves are 32-byte aligned, as the
                // aligned store and `stream_ps` require; `p` covers 16 floats.
                if stream {
                    avx!(_mm256_stream_ps(p, x.0));
                    avx!(_mm256_stream_ps(p.add(8), y.0));
                } else {
                    avx!(_mm256_store_ps(p, x.0));
                    avx!(_mm256_store_ps(p.add(8), y.0));
                }
            }
        }
    }
    #[inline(always)]
    fn store_record_streaming(self, rec: &PaletteMatrix, dst: &mut PaletteMatrix) {
        let (src, out) = (rec.0.as_ptr(), dst.0.as_mut_ptr());
        // `PaletteMatrix` is `align(64)`, so both halves are 32-byte aligned as `stream_ps`
        // requires; each pointer covers 16 floats.
        avx!(_mm256_stream_ps(out, _mm256_loadu_ps(src)));
        avx!(_mm256_stream_ps(out.add(8), _mm256_loadu_ps(src.add(8))));
    }
    #[inline(always)]
    fn stream_fence(self) {
        avx!(_mm_sfence())
    }
    /// One record per joint (`avx2/hierarchy.rs`): the default's scalar hierarchy pass
    /// spends a load and a store per component per joint.
    #[inline(always)]
    fn local_to_model<P: Precision>(
        self,
        locals: [&[f32]; 10],
        models: &mut [&mut [f32]; 12],
        parents: &[u16],
        range: (usize, usize),
        level_order: bool,
    ) {
        let _ = level_order;
        hierarchy::local_to_model::<P>(self, locals, models, parents, range)
    }
    #[inline(always)]
    fn vectorize<W: WithSimd>(self, w: W) -> W::Output {
        #[target_feature(enable = "avx,avx2,fma")]
        fn run<W: WithSimd>(s: Avx2, w: W) -> W::Output {
            w.with_simd(s)
        }
        // SAFETY: the token exists only when AVX, AVX2 and FMA were detected.
        unsafe { run(self, w) }
    }
}
