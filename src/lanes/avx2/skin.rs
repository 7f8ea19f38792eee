//! AVX2 forms of the skinning primitives: whole-record loads, the blend in registers, and
//! an 8×8 transpose into lanes.
//!
//! The partial last chunk goes through exactly the same code on zero-padded copies of its
//! indices and weights, so a vertex's result never depends on its position in the batch.

use super::{Avx2, F32x8};
use crate::lanes::skin::record_offset;
use crate::lanes::{PaletteDualQuat, PaletteMatrix, Precision, Simd};
use core::arch::x86_64::*;

// SAFETY (every block in this file): these functions are only reached through an `Avx2`
// token, which exists only when AVX, AVX2 and FMA were detected; every pointer is checked
// as stated at its use.
macro_rules! avx {
    ($e:expr) => {
        unsafe { $e }
    };
}

const ZERO_WEIGHTS: [f32; 8] = [0.0; 8];

/// The byte offsets `record_size · min(j, last)` of one slot's eight lanes (lanes without
/// an index: joint 0).
#[inline(always)]
fn offsets<const SHIFT: u32>(joints: &[u16], last: usize) -> [usize; 8] {
    let last = last.min(usize::from(u16::MAX)) as u32;
    let mut staged = [0u16; 8];
    let j = match joints.first_chunk::<8>() {
        Some(j) => j,
        None => {
            staged.iter_mut().zip(joints).for_each(|(d, s)| *d = *s);
            &staged
        }
    };
    j.each_ref().map(|j| record_offset::<SHIFT>(j, last))
}

/// [`Simd::blend_matrices`]: each vertex's record blended in two 256-bit registers
/// (broadcast weight times record, slot order), then an 8×8 and an 8×4 transpose.
#[inline(always)]
pub(super) fn blend_matrices<P: Precision, const K: usize>(
    s: Avx2,
    palette: &[PaletteMatrix],
    joints: &[&[u16]; K],
    weights: &[&[f32]; K],
) -> [F32x8; 12] {
    let Some(last) = palette.len().checked_sub(1) else {
        return [s.splat(0.0); 12];
    };
    let mut off = [[0usize; 8]; K];
    let mut staged_w = [[0.0f32; 8]; K];
    let mut wref: [&[f32; 8]; K] = [&ZERO_WEIGHTS; K];
    for (((o, sw), wr), (j, w)) in
        off.iter_mut().zip(staged_w.iter_mut()).zip(wref.iter_mut()).zip(joints.iter().zip(weights))
    {
        *o = offsets::<6>(j, last);
        *wr = match w.first_chunk::<8>() {
            Some(w) => w,
            None => {
                sw.iter_mut().zip(w.iter()).for_each(|(d, s)| *d = *s);
                sw
            }
        };
    }
    let base = palette.as_ptr().cast::<u8>();
    avx!({
        let mut lo = [_mm256_setzero_ps(); 8];
        let mut hi = [_mm256_setzero_ps(); 8];
        for (v, (lo, hi)) in lo.iter_mut().zip(hi.iter_mut()).enumerate() {
            for k in 0..K {
                // The offset is `64·j` with `j <= last < palette.len()`, and a
                // `PaletteMatrix` is 64 bytes on a 64-byte boundary: both aligned loads lie
                // inside record `j` (the second one includes the 4 spare entries, whose
                // lanes are dropped below).
                let r = base.add(off[k][v]).cast::<f32>();
                let (ml, mh) = (F32x8(_mm256_load_ps(r)), F32x8(_mm256_load_ps(r.add(8))));
                let w = s.splat(wref[k][v]);
                if k == 0 {
                    (*lo, *hi) = ((w * ml).0, (w * mh).0);
                } else {
                    (*lo, *hi) = (P::mul_add(w, ml, F32x8(*lo)).0, P::mul_add(w, mh, F32x8(*hi)).0);
                }
            }
        }
        let mut out = [F32x8(_mm256_setzero_ps()); 12];
        let t = transpose_8x8(lo);
        out[..8].copy_from_slice(&t);
        // Entries 8..12: vertices v and v + 4 side by side, then in-lane 4×4 transposes.
        let q = transpose_in_lanes([
            _mm256_permute2f128_ps::<0x20>(hi[0], hi[4]),
            _mm256_permute2f128_ps::<0x20>(hi[1], hi[5]),
            _mm256_permute2f128_ps::<0x20>(hi[2], hi[6]),
            _mm256_permute2f128_ps::<0x20>(hi[3], hi[7]),
        ]);
        for (o, q) in out[8..].iter_mut().zip(q) {
            *o = F32x8(q);
        }
        out
    })
}

/// In each 128-bit lane, the 4×4 transpose of `r[0..4]`: lane `L` of output `c` holds
/// entry `c` (of that lane) of rows 0, 1, 2, 3.
#[inline(always)]
fn transpose_in_lanes(r: [__m256; 4]) -> [__m256; 4] {
    avx!({
        let t0 = _mm256_unpacklo_ps(r[0], r[1]);
        let t1 = _mm256_unpackhi_ps(r[0], r[1]);
        let t2 = _mm256_unpacklo_ps(r[2], r[3]);
        let t3 = _mm256_unpackhi_ps(r[2], r[3]);
        [
            _mm256_shuffle_ps::<0x44>(t0, t2),
            _mm256_shuffle_ps::<0xEE>(t0, t2),
            _mm256_shuffle_ps::<0x44>(t1, t3),
            _mm256_shuffle_ps::<0xEE>(t1, t3),
        ]
    })
}

/// Rows `r[v]` (vertex `v`, 8 entries) to columns (entry `c` of every vertex): 24 shuffles.
#[inline(always)]
pub(super) fn transpose_8x8(r: [__m256; 8]) -> [F32x8; 8] {
    let a = transpose_in_lanes([r[0], r[1], r[2], r[3]]);
    let b = transpose_in_lanes([r[4], r[5], r[6], r[7]]);
    let mut out = [F32x8(avx!(_mm256_setzero_ps())); 8];
    for c in 0..4 {
        // a[c]: lane 0 entry c of vertices 0..4, lane 1 entry c + 4; b[c] for vertices 4..8.
        out[c] = F32x8(avx!(_mm256_permute2f128_ps::<0x20>(a[c], b[c])));
        out[c + 4] = F32x8(avx!(_mm256_permute2f128_ps::<0x31>(a[c], b[c])));
    }
    out
}

/// [`Simd::gather_dual_quats`]: one 8-float record per register, then an 8×8 transpose.
#[inline(always)]
pub(super) fn gather_dual_quats(
    s: Avx2,
    palette: &[PaletteDualQuat],
    joints: &[u16],
) -> [F32x8; 8] {
    let Some(last) = palette.len().checked_sub(1) else {
        return [s.splat(0.0); 8];
    };
    let off = offsets::<5>(joints, last);
    let base = palette.as_ptr().cast::<u8>();
    let mut r = [avx!(_mm256_setzero_ps()); 8];
    for (r, o) in r.iter_mut().zip(off) {
        // The offset is `32·j` with `j <= last < palette.len()`, and a `PaletteDualQuat` is
        // 32 bytes on a 32-byte boundary, so the aligned load reads exactly record `j`.
        *r = avx!(_mm256_load_ps(base.add(o).cast::<f32>()));
    }
    transpose_8x8(r)
}
