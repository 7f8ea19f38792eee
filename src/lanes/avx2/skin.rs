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
const ZERO_JOINTS: [u16; 8] = [0; 8];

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
    let last = last.min(usize::from(u16::MAX)) as u32;
    let base = palette.as_ptr().cast::<u8>();
    // A whole chunk reads its indices and weights in place; only the last, partial chunk
    // stages them (zero-padded) on the stack: staging every chunk cost a 192-byte fill.
    let mut j: [&[u16; 8]; K] = [&ZERO_JOINTS; K];
    let mut w: [&[f32; 8]; K] = [&ZERO_WEIGHTS; K];
    let mut whole = true;
    for ((dj, dw), (sj, sw)) in j.iter_mut().zip(w.iter_mut()).zip(joints.iter().zip(weights)) {
        match (sj.first_chunk::<8>(), sw.first_chunk::<8>()) {
            (Some(sj), Some(sw)) => (*dj, *dw) = (sj, sw),
            _ => whole = false,
        }
    }
    if whole {
        return blend_records::<P, K>(s, base, last, &j, &w);
    }
    let mut staged_j = [[0u16; 8]; K];
    let mut staged_w = [[0.0f32; 8]; K];
    for (d, x) in staged_j.iter_mut().zip(joints) {
        d.iter_mut().zip(x.iter()).for_each(|(d, x)| *d = *x);
    }
    for (d, x) in staged_w.iter_mut().zip(weights) {
        d.iter_mut().zip(x.iter()).for_each(|(d, x)| *d = *x);
    }
    let j = staged_j.each_ref();
    let w = staged_w.each_ref();
    blend_records::<P, K>(s, base, last, &j, &w)
}

/// The blend of eight vertices' records, each vertex written out by its own call so that
/// every index is a constant: as a loop over the vertices, the compiler kept the sixteen
/// accumulators in a stack array and computed all offsets first, in vectors, reloading
/// them one by one from the stack.
#[inline(always)]
fn blend_records<P: Precision, const K: usize>(
    s: Avx2,
    base: *const u8,
    last: u32,
    j: &[&[u16; 8]; K],
    w: &[&[f32; 8]; K],
) -> [F32x8; 12] {
    let v = |v| blend_vertex::<P, K>(s, base, last, j, w, v);
    let (l0, h0) = v(0);
    let (l1, h1) = v(1);
    let (l2, h2) = v(2);
    let (l3, h3) = v(3);
    let (l4, h4) = v(4);
    let (l5, h5) = v(5);
    let (l6, h6) = v(6);
    let (l7, h7) = v(7);
    let mut out = [F32x8(avx!(_mm256_setzero_ps())); 12];
    out[..8].copy_from_slice(&transpose_8x8([l0, l1, l2, l3, l4, l5, l6, l7]));
    // Entries 8..12: vertices v and v + 4 side by side, then in-lane 4×4 transposes.
    let q = avx!(transpose_in_lanes([
        _mm256_permute2f128_ps::<0x20>(h0, h4),
        _mm256_permute2f128_ps::<0x20>(h1, h5),
        _mm256_permute2f128_ps::<0x20>(h2, h6),
        _mm256_permute2f128_ps::<0x20>(h3, h7),
    ]));
    for (o, q) in out[8..].iter_mut().zip(q) {
        *o = F32x8(q);
    }
    out
}

/// Vertex `v`'s blended record: entries 0..8 and 8..16 (the last four spare).
#[inline(always)]
fn blend_vertex<P: Precision, const K: usize>(
    s: Avx2,
    base: *const u8,
    last: u32,
    j: &[&[u16; 8]; K],
    w: &[&[f32; 8]; K],
    v: usize,
) -> (__m256, __m256) {
    let mut lo = F32x8(avx!(_mm256_setzero_ps()));
    let mut hi = lo;
    for (k, (j, w)) in j.iter().zip(w).enumerate() {
        let (Some(j), Some(w)) = (j.get(v), w.get(v)) else { continue };
        // The offset is `64·j` with `j <= last < palette.len()` (the caller's `last`), and
        // a `PaletteMatrix` is 64 bytes on a 64-byte boundary: both aligned loads lie
        // inside record `j` (the second one includes the 4 spare entries, whose lanes the
        // transpose drops).
        let r = avx!(base.add(record_offset::<6>(j, last)).cast::<f32>());
        let (ml, mh) = avx!((F32x8(_mm256_load_ps(r)), F32x8(_mm256_load_ps(r.add(8)))));
        let w = s.splat(*w);
        (lo, hi) =
            if k == 0 { (w * ml, w * mh) } else { (P::mul_add(w, ml, lo), P::mul_add(w, mh, hi)) };
    }
    (lo.0, hi.0)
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
    let last = last.min(usize::from(u16::MAX)) as u32;
    let mut staged = [0u16; 8];
    let j = match joints.first_chunk::<8>() {
        Some(j) => j,
        None => {
            staged.iter_mut().zip(joints).for_each(|(d, s)| *d = *s);
            &staged
        }
    };
    let base = palette.as_ptr().cast::<u8>();
    // Each lane's offset computed at its load (as in `blend_vertex`).
    // SAFETY: the offset is `32·j` with `j <= last < palette.len()`, and a `PaletteDualQuat`
    // is 32 bytes on a 32-byte boundary, so the aligned load reads exactly record `j`.
    let r =
        |v: usize| avx!(_mm256_load_ps(base.add(record_offset::<5>(&j[v], last)).cast::<f32>()));
    transpose_8x8([r(0), r(1), r(2), r(3), r(4), r(5), r(6), r(7)])
}
