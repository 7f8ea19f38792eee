//! AVX-512 forms of the skinning primitives: whole-record loads, the blend in registers, and
//! a transpose into lanes.
//!
//! The partial last chunk goes through exactly the same code on zero-padded copies of its
//! indices and weights, so a vertex's result never depends on its position in the batch.

use super::{Avx512, F32x16};
use crate::lanes::skin::record_offset;
use crate::lanes::{PaletteDualQuat, PaletteMatrix, Precision, Simd};
use core::arch::x86_64::*;

// SAFETY (every block in this file): these functions are only reached through an `Avx512`
// token, which exists only when AVX-512F was detected (AVX2, AVX and SSE are implied by it);
// every pointer is checked as stated at its use.
macro_rules! avx512 {
    ($e:expr) => {
        unsafe { $e }
    };
}

/// [`Simd::blend_matrices`] with each vertex's blend done on whole 16-float records (one
/// broadcast weight times one record per slot), then the 16 blended records transposed.
#[inline(always)]
pub(super) fn blend_matrices<P: Precision, const K: usize>(
    s: Avx512,
    palette: &[PaletteMatrix],
    joints: &[&[u16]; K],
    weights: &[&[f32]; K],
) -> [F32x16; 12] {
    let Some(last) = palette.len().checked_sub(1) else {
        return [s.splat(0.0); 12];
    };
    let mut jr: [&[u16; 16]; K] = [&[0; 16]; K];
    let mut wr: [&[f32; 16]; K] = [&[0.0; 16]; K];
    let mut full = true;
    for ((jr, wr), (j, w)) in jr.iter_mut().zip(wr.iter_mut()).zip(joints.iter().zip(weights)) {
        match (j.first_chunk::<16>(), w.first_chunk::<16>()) {
            (Some(j), Some(w)) => (*jr, *wr) = (j, w),
            _ => full = false,
        }
    }
    if full {
        return blend_chunk::<P, K>(s, palette, last, &jr, &wr);
    }
    // The last, partial chunk: zero-padded copies (lanes without an index read joint 0 with
    // weight 0), then exactly the same code.
    let mut sj = [[0u16; 16]; K];
    let mut sw = [[0.0f32; 16]; K];
    for ((sj, sw), (j, w)) in sj.iter_mut().zip(sw.iter_mut()).zip(joints.iter().zip(weights)) {
        sj.iter_mut().zip(j.iter()).for_each(|(d, s)| *d = *s);
        sw.iter_mut().zip(w.iter()).for_each(|(d, s)| *d = *s);
    }
    for ((jr, wr), (sj, sw)) in jr.iter_mut().zip(wr.iter_mut()).zip(sj.iter().zip(&sw)) {
        (*jr, *wr) = (sj, sw);
    }
    blend_chunk::<P, K>(s, palette, last, &jr, &wr)
}

/// One full chunk of [`blend_matrices`] (`palette` not empty, `last = palette.len() − 1`),
/// each vertex written out by its own call so that every index is a constant and the
/// sixteen records stay in registers: as a loop over the vertices, the compiler stored each
/// blended record to a stack array and reloaded it for the transpose.
#[inline(always)]
fn blend_chunk<P: Precision, const K: usize>(
    s: Avx512,
    palette: &[PaletteMatrix],
    last: usize,
    joints: &[&[u16; 16]; K],
    weights: &[&[f32; 16]; K],
) -> [F32x16; 12] {
    // Indices are u16, so clamping to 65 535 as well changes nothing.
    let last = last.min(usize::from(u16::MAX)) as u32;
    let base = palette.as_ptr().cast::<u8>();
    let v = |v| blend_vertex::<P, K>(s, base, last, joints, weights, v);
    transpose_16x12([
        v(0),
        v(1),
        v(2),
        v(3),
        v(4),
        v(5),
        v(6),
        v(7),
        v(8),
        v(9),
        v(10),
        v(11),
        v(12),
        v(13),
        v(14),
        v(15),
    ])
}

/// Vertex `v`'s blended record (entries 0..16, the last four spare).
#[inline(always)]
fn blend_vertex<P: Precision, const K: usize>(
    s: Avx512,
    base: *const u8,
    last: u32,
    joints: &[&[u16; 16]; K],
    weights: &[&[f32; 16]; K],
    v: usize,
) -> __m512 {
    let mut sum = s.splat(0.0);
    for (k, (j, w)) in joints.iter().zip(weights).enumerate() {
        let (Some(j), Some(w)) = (j.get(v), w.get(v)) else { continue };
        // The offset is `64·j` with `j <= last < palette.len()` (the caller's `last`), and a
        // `PaletteMatrix` is 64 bytes on a 64-byte boundary, so the aligned load reads
        // exactly record `j`.
        let m =
            avx512!(F32x16(_mm512_load_ps(base.add(record_offset::<6>(j, last)).cast::<f32>())));
        let w = s.splat(*w);
        sum = if k == 0 { w * m } else { P::mul_add(w, m, sum) };
    }
    sum.0
}

/// Rows `a[v]` (vertex `v`, entries `0..16`) to columns: entry `c` of every vertex in lane
/// order, for `c < 12` (the first 12 of [`transpose_16x16`]'s outputs).
#[inline(always)]
fn transpose_16x12(a: [__m512; 16]) -> [F32x16; 12] {
    let mut out = [F32x16(a[0]); 12];
    for (o, t) in out.iter_mut().zip(transpose_16x16(a)) {
        *o = F32x16(t);
    }
    out
}

/// The transpose of 16 rows of 16 floats: in-lane 4×4 transposes per group of four rows, then
/// 128-bit block shuffles across groups (64 shuffles).
#[inline(always)]
pub(super) fn transpose_16x16(a: [__m512; 16]) -> [__m512; 16] {
    avx512!({
        let z = _mm512_setzero_ps();
        // q[g][c], 128-bit block L: entry 4L + c of rows 4g..4g+4.
        let mut q = [[z; 4]; 4];
        for (g, q) in q.iter_mut().enumerate() {
            let (r0, r1, r2, r3) = (a[4 * g], a[4 * g + 1], a[4 * g + 2], a[4 * g + 3]);
            let t0 = _mm512_unpacklo_ps(r0, r1);
            let t1 = _mm512_unpackhi_ps(r0, r1);
            let t2 = _mm512_unpacklo_ps(r2, r3);
            let t3 = _mm512_unpackhi_ps(r2, r3);
            q[0] = _mm512_shuffle_ps::<0x44>(t0, t2);
            q[1] = _mm512_shuffle_ps::<0xEE>(t0, t2);
            q[2] = _mm512_shuffle_ps::<0x44>(t1, t3);
            q[3] = _mm512_shuffle_ps::<0xEE>(t1, t3);
        }
        let mut out = [z; 16];
        for c in 0..4 {
            // Blocks 0 and 1 of groups 0, 1 and of groups 2, 3; then blocks 2 and 3.
            let x01 = _mm512_shuffle_f32x4::<0x44>(q[0][c], q[1][c]);
            let x23 = _mm512_shuffle_f32x4::<0x44>(q[2][c], q[3][c]);
            let y01 = _mm512_shuffle_f32x4::<0xEE>(q[0][c], q[1][c]);
            let y23 = _mm512_shuffle_f32x4::<0xEE>(q[2][c], q[3][c]);
            out[c] = _mm512_shuffle_f32x4::<0x88>(x01, x23);
            out[4 + c] = _mm512_shuffle_f32x4::<0xDD>(x01, x23);
            out[8 + c] = _mm512_shuffle_f32x4::<0x88>(y01, y23);
            out[12 + c] = _mm512_shuffle_f32x4::<0xDD>(y01, y23);
        }
        out
    })
}

/// [`Simd::gather_dual_quats`]: two 8-float records per register (vertices `v` and `v + 4`
/// in each group of eight), then a 16×8 transpose in 24 shuffles.
#[inline(always)]
pub(super) fn gather_dual_quats(
    s: Avx512,
    palette: &[PaletteDualQuat],
    joints: &[u16],
) -> [F32x16; 8] {
    let Some(last) = palette.len().checked_sub(1) else {
        return [s.splat(0.0); 8];
    };
    let last = last.min(usize::from(u16::MAX)) as u32;
    let mut staged = [0u16; 16];
    let j = match joints.first_chunk::<16>() {
        Some(j) => j,
        None => {
            staged.iter_mut().zip(joints).for_each(|(d, s)| *d = *s);
            &staged
        }
    };
    let base = palette.as_ptr().cast::<u8>();
    avx512!({
        let z = _mm512_setzero_ps();
        let mut r = [z; 8];
        for (i, r) in r.iter_mut().enumerate() {
            let lo = if i < 4 { i } else { i + 4 };
            // Each offset is `32·j` with `j <= last < palette.len()`, and a `PaletteDualQuat`
            // is 32 bytes on a 32-byte boundary, so each aligned load reads one record.
            let a = _mm256_load_pd(base.add(record_offset::<5>(&j[lo], last)).cast::<f64>());
            let b = _mm256_load_pd(base.add(record_offset::<5>(&j[lo + 4], last)).cast::<f64>());
            // A masked broadcast into the upper half (a load plus a blend) rather than an
            // insert (a load plus a shuffle): shuffles are the bottleneck here.
            *r = _mm512_castpd_ps(_mm512_mask_broadcast_f64x4(_mm512_castpd256_pd512(a), 0xF0, b));
        }
        // q[h][c], block 0: entry c of vertices 8h..8h+4; block 1: entry c + 4 of those;
        // blocks 2 and 3: the same for vertices 8h+4..8h+8.
        let mut q = [[z; 4]; 2];
        for (h, q) in q.iter_mut().enumerate() {
            let (r0, r1, r2, r3) = (r[4 * h], r[4 * h + 1], r[4 * h + 2], r[4 * h + 3]);
            let t0 = _mm512_unpacklo_ps(r0, r1);
            let t1 = _mm512_unpackhi_ps(r0, r1);
            let t2 = _mm512_unpacklo_ps(r2, r3);
            let t3 = _mm512_unpackhi_ps(r2, r3);
            q[0] = _mm512_shuffle_ps::<0x44>(t0, t2);
            q[1] = _mm512_shuffle_ps::<0xEE>(t0, t2);
            q[2] = _mm512_shuffle_ps::<0x44>(t1, t3);
            q[3] = _mm512_shuffle_ps::<0xEE>(t1, t3);
        }
        let mut out = [F32x16(z); 8];
        for c in 0..4 {
            out[c] = F32x16(_mm512_shuffle_f32x4::<0x88>(q[0][c], q[1][c]));
            out[4 + c] = F32x16(_mm512_shuffle_f32x4::<0xDD>(q[0][c], q[1][c]));
        }
        out
    })
}
