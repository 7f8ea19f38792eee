//! The SSE2 backend: four `f32` lanes in `__m128`. SSE2 is part of the x86-64 baseline, so
//! this backend is always available there.

use super::skin::{self, Transpose4};
use super::{Mask, PaletteDualQuat, PaletteMatrix, Precision, Simd, Vector, WithSimd};
use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// The SSE2 token. x86-64 guarantees SSE2, so it can always be made.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sse2(());

impl Sse2 {
    /// The token; SSE2 is baseline on x86-64.
    #[inline(always)]
    pub(crate) fn new() -> Option<Self> {
        Some(Sse2(()))
    }
}

/// Four lanes.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct F32x4(__m128);

/// A four-lane mask: all ones or all zeros per lane.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(crate) struct M32x4(__m128);

// SAFETY (every block in this file): SSE2 is enabled on every x86-64 target, so its
// intrinsics may always run; loads and stores go through pointers checked as stated there.
macro_rules! sse {
    ($e:expr) => {
        unsafe { $e }
    };
}

impl Mask for M32x4 {
    #[inline(always)]
    fn any(self) -> bool {
        sse!(_mm_movemask_ps(self.0)) != 0
    }
    #[inline(always)]
    fn to_bits(self) -> u32 {
        sse!(_mm_movemask_ps(self.0)) as u32
    }
}

impl BitAnd for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        M32x4(sse!(_mm_and_ps(self.0, o.0)))
    }
}
impl BitOr for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        M32x4(sse!(_mm_or_ps(self.0, o.0)))
    }
}
impl Not for M32x4 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        M32x4(sse!(_mm_xor_ps(self.0, _mm_castsi128_ps(_mm_set1_epi32(-1)))))
    }
}

macro_rules! binop {
    ($Tr:ident, $f:ident, $intr:ident) => {
        impl $Tr for F32x4 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F32x4(sse!($intr(self.0, o.0)))
            }
        }
    };
}
binop!(Add, add, _mm_add_ps);
binop!(Sub, sub, _mm_sub_ps);
binop!(Mul, mul, _mm_mul_ps);
binop!(Div, div, _mm_div_ps);

impl Neg for F32x4 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        F32x4(sse!(_mm_xor_ps(self.0, _mm_set1_ps(-0.0))))
    }
}

impl Vector for F32x4 {
    type Mask = M32x4;

    #[inline(always)]
    fn splat_like(self, x: f32) -> Self {
        F32x4(sse!(_mm_set1_ps(x)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32x4(sse!(_mm_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32x4(sse!(_mm_andnot_ps(_mm_set1_ps(-0.0), self.0)))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M32x4 {
        M32x4(sse!(_mm_cmplt_ps(self.0, o.0)))
    }
    #[inline(always)]
    fn le(self, o: Self) -> M32x4 {
        M32x4(sse!(_mm_cmple_ps(self.0, o.0)))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M32x4 {
        M32x4(sse!(_mm_cmpeq_ps(self.0, o.0)))
    }
    #[inline(always)]
    fn select(m: M32x4, a: Self, b: Self) -> Self {
        F32x4(sse!(_mm_or_ps(_mm_and_ps(m.0, a.0), _mm_andnot_ps(m.0, b.0))))
    }
    #[inline(always)]
    fn sign_mask(self) -> M32x4 {
        M32x4(sse!(_mm_castsi128_ps(_mm_srai_epi32::<31>(_mm_castps_si128(self.0)))))
    }
    #[inline(always)]
    fn bits_set(self, bits: u32) -> M32x4 {
        sse!({
            let masked = _mm_and_si128(_mm_castps_si128(self.0), _mm_set1_epi32(bits as i32));
            let zero = _mm_cmpeq_epi32(masked, _mm_setzero_si128());
            M32x4(_mm_castsi128_ps(_mm_xor_si128(zero, _mm_set1_epi32(-1))))
        })
    }
    #[inline(always)]
    fn flip_sign(self, sign_of: Self) -> Self {
        F32x4(sse!(_mm_xor_ps(self.0, _mm_and_ps(sign_of.0, _mm_set1_ps(-0.0)))))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        // SSE2 has no FMA.
        self * b + c
    }
    #[inline(always)]
    fn rsqrt_fast(self) -> Self {
        // 12-bit estimate, one Newton step: y·(1.5 − 0.5·x·y²).
        let y = F32x4(sse!(_mm_rsqrt_ps(self.0)));
        let half_x = self * self.splat_like(0.5);
        y * (self.splat_like(1.5) - half_x * y * y)
    }
    #[inline(always)]
    fn recip_fast(self) -> Self {
        // 12-bit estimate, one Newton step: y·(2 − x·y).
        let y = F32x4(sse!(_mm_rcp_ps(self.0)));
        y * (self.splat_like(2.0) - self * y)
    }
}

mod hierarchy;

impl Transpose4 for Sse2 {
    #[inline(always)]
    fn transpose4(self, r: [F32x4; 4]) -> [F32x4; 4] {
        // Destructured, not `array::map`, whose closure calls can stay out of line.
        let [F32x4(a), F32x4(b), F32x4(c), F32x4(d)] = r;
        sse!({
            let (t0, t1) = (_mm_unpacklo_ps(a, b), _mm_unpackhi_ps(a, b));
            let (t2, t3) = (_mm_unpacklo_ps(c, d), _mm_unpackhi_ps(c, d));
            [
                F32x4(_mm_movelh_ps(t0, t2)),
                F32x4(_mm_movehl_ps(t2, t0)),
                F32x4(_mm_movelh_ps(t1, t3)),
                F32x4(_mm_movehl_ps(t3, t1)),
            ]
        })
    }
}

impl Simd for Sse2 {
    const LANES: usize = 4;
    const REGISTERS: usize = 16;
    type V = F32x4;

    #[inline(always)]
    fn splat(self, x: f32) -> F32x4 {
        F32x4(sse!(_mm_set1_ps(x)))
    }
    #[inline(always)]
    fn load(self, src: &[f32]) -> F32x4 {
        if src.len() >= 4 {
            // The slice holds at least four floats; `loadu` has no alignment requirement.
            F32x4(sse!(_mm_loadu_ps(src.as_ptr())))
        } else {
            self.load_partial(src)
        }
    }
    #[inline(always)]
    fn store(self, v: F32x4, dst: &mut [f32]) {
        if dst.len() >= 4 {
            // The slice has room for four floats; `storeu` has no alignment requirement.
            sse!(_mm_storeu_ps(dst.as_mut_ptr(), v.0))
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
    fn transpose_block(self, src: &[f32], dst: &mut [f32]) {
        if src.len() < 16 || dst.len() < 16 {
            // Short slices (the crate passes whole blocks): float by float.
            return super::transpose_block_by_floats(4, src, dst);
        }
        // `src` and `dst` hold at least 16 floats: rows 0..4 of 4 floats are inside.
        let (p, q) = (src.as_ptr(), dst.as_mut_ptr());
        let row = |o: usize| F32x4(sse!(_mm_loadu_ps(p.add(o))));
        let [c0, c1, c2, c3] = self.transpose4([row(0), row(4), row(8), row(12)]);
        sse!({
            _mm_storeu_ps(q, c0.0);
            _mm_storeu_ps(q.add(4), c1.0);
            _mm_storeu_ps(q.add(8), c2.0);
            _mm_storeu_ps(q.add(12), c3.0);
        })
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
        if src.len() < 16 {
            // Short slices (the crate passes whole blocks): through the tile.
            return super::transpose_block_to_through_tile(
                self, src, tile, dst, stride, rows, cols,
            );
        }
        // `src` holds at least 16 floats: rows 0..4 of 4 floats are inside.
        let p = src.as_ptr();
        let row = |o: usize| F32x4(sse!(_mm_loadu_ps(p.add(o))));
        let block = self.transpose4([row(0), row(4), row(8), row(12)]);
        if super::whole_block_fits(dst.len(), stride, rows, cols, 4) {
            let p = dst.as_mut_ptr();
            for (j, v) in block.iter().enumerate() {
                // Row `j < 4` is floats `j·stride..j·stride + 4`, inside `dst` (checked:
                // `3·stride + 4 ≤ dst.len()`); `storeu` has no alignment requirement.
                sse!(_mm_storeu_ps(p.add(j * stride), v.0));
            }
            return;
        }
        for (j, v) in block.into_iter().enumerate().take(rows) {
            let at = j * stride;
            // Lanes `0..cols` of the row, where it fits (`store` writes only what `d` holds).
            if let Some(d) = dst.get_mut(at..at.saturating_add(cols.min(4))) {
                self.store(v, d);
            }
        }
    }
    #[inline(always)]
    fn store_records(
        self,
        m: &[F32x4; 12],
        out: &mut [PaletteMatrix],
        at: usize,
        step: usize,
        len: usize,
        stream: bool,
    ) {
        let z = F32x4(sse!(_mm_setzero_ps()));
        let [a, b, c, d, e, f, g, h, i, j, k, l] = *m;
        // Entries 0..4, 4..8 and 8..12 of each lane's record; 12..16 are zero.
        let (t0, t1, t2) = (
            self.transpose4([a, b, c, d]),
            self.transpose4([e, f, g, h]),
            self.transpose4([i, j, k, l]),
        );
        let lanes = t0.into_iter().zip(t1).zip(t2).take(len);
        for (n, ((x, y), w)) in lanes.enumerate() {
            if let Some(r) = super::record_index(at, step, n).and_then(|x| out.get_mut(x)) {
                let p = r.0.as_mut_ptr();
                let quarters = [x, y, w, z];
                for (q, v) in quarters.into_iter().enumerate() {
                    // `PaletteMatrix` is `align(64)`: each quarter is 16-byte aligned, as the
                    // aligned store and `stream_ps` require; `p` covers 16 floats.
                    if stream {
                        sse!(_mm_stream_ps(p.add(4 * q), v.0))
                    } else {
                        sse!(_mm_store_ps(p.add(4 * q), v.0))
                    }
                }
            }
        }
    }
    #[inline(always)]
    fn store_record_streaming(self, rec: &PaletteMatrix, dst: &mut PaletteMatrix) {
        let (src, out) = (rec.0.as_ptr(), dst.0.as_mut_ptr());
        for i in 0..4 {
            // `PaletteMatrix` is `align(64)`, so each quarter is 16-byte aligned as
            // `stream_ps` requires; each pointer covers 16 floats.
            sse!(_mm_stream_ps(out.add(4 * i), _mm_loadu_ps(src.add(4 * i))));
        }
    }
    #[inline(always)]
    fn stream_fence(self) {
        sse!(_mm_sfence())
    }
    #[inline(always)]
    fn vectorize<W: WithSimd>(self, w: W) -> W::Output {
        #[target_feature(enable = "sse2")]
        fn run<W: WithSimd>(s: Sse2, w: W) -> W::Output {
            w.with_simd(s)
        }
        // SAFETY: the token exists, so SSE2 is available.
        unsafe { run(self, w) }
    }
}
