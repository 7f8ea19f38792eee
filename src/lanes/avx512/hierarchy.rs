//! AVX-512 forms of the one-character hierarchy pass.
//!
//! Level order ([`chain_levels`]): sixteen joints side by side in SoA, their parents' models
//! picked out of the two, four or eight earlier blocks of sixteen that hold them with
//! two-source permutes, and parents inside the block taken from the block's own results in
//! registers, round by round. Every load of an earlier block reads exactly what one full store wrote, so
//! the store can forward to it.
//!
//! Any other order ([`chain_records`]): each joint's model is one 16-float record (a
//! column-major 4×4 with the 3×4 in its first three rows), multiplied by its parent's record
//! in one register, with the records of the last [`RING`] joints kept on the stack so that a
//! child reads its parent with plain loads the store can forward to. The SoA output is read
//! and written sixteen joints at a time through the 16×16 register transpose; only a parent
//! more than [`RING`] joints back (or before the updated range) is read from the SoA output,
//! float by float.

use super::{Avx512, F32x16, lane_mask};
use crate::kernels::algebra::{affine_mul, trs_to_affine};
use crate::lanes::Precision;
use crate::lanes::hierarchy::local_affines;
use core::arch::x86_64::*;
use core::mem::MaybeUninit;

// SAFETY (every block in this file): these functions are only reached through an `Avx512`
// token, which exists only when AVX-512F was detected; every pointer is checked as stated at
// its use.
macro_rules! avx512 {
    ($e:expr) => {
        unsafe { $e }
    };
}

/// How many joints' records stay on the stack (a power of two; 16 KiB of records).
const RING: usize = 256;

/// Where the twelve SoA components go in a record: component `c` at `SLOT[c]` (column
/// `SLOT[c] / 4`, row `SLOT[c] % 4`); rows 3, 7, 11 and 15 are padding, never stored.
const SLOT: [usize; 12] = [0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14];

/// [`crate::lanes::Simd::local_to_model`]: the same products in the same operation order as
/// the default (`trs_to_affine`'s, then `affine_mul`'s), so the same bits in
/// [`crate::lanes::Exact`].
#[inline(always)]
pub(super) fn local_to_model<P: Precision>(
    s: Avx512,
    locals: [&[f32]; 10],
    models: &mut [&mut [f32]; 12],
    parents: &[u16],
    (from, to): (usize, usize),
    level_order: bool,
) {
    let n = models.iter().map(|m| m.len()).min().unwrap_or(0).min(parents.len()).min(to);
    if level_order {
        let n = locals.iter().map(|l| l.len()).fold(n, usize::min);
        let ptr = models.each_mut().map(|m| m.as_mut_ptr());
        // SAFETY: `n` is at most every slice's length and `parents.len()`; the model slices
        // are borrowed mutably for the call, the locals shared.
        unsafe { chain_levels::<P>(locals.map(|l| l.as_ptr()), ptr, parents, from, n) }
    } else {
        local_affines(s, locals, models, from, to);
        let ptr = models.each_mut().map(|m| m.as_mut_ptr());
        // SAFETY: as above, for the models.
        unsafe { chain_records::<P>(ptr, parents, from, n) }
    }
}

/// Level order, sixteen joints at a time (see the module notes), each block's local affines
/// made from `locals` in registers. A block whose outside parents lie before `from` or
/// spread over more than eight blocks reads them lane by lane instead (the same products,
/// so the same bits in both modes).
///
/// # Safety
/// `n ≤ parents.len()`; every pointer is valid for `n` floats, the model pointers for writes
/// that nothing else sees meanwhile.
#[inline(always)]
unsafe fn chain_levels<P: Precision>(
    locals: [*const f32; 10],
    ptr: [*mut f32; 12],
    parents: &[u16],
    from: usize,
    n: usize,
) {
    let z = F32x16(avx512!(_mm512_setzero_ps()));
    let iota = avx512!(_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
    let mut j = from;
    while j < n {
        let len = (n - j).min(16);
        let valid = lane_mask(len);
        // The block's parents, widened to 32 bits; lanes past the end read as roots.
        let mut padded = [u16::MAX; 16];
        let idx: &[u16] = if len == 16 {
            // `j + 16 ≤ n ≤ parents.len()`.
            avx512!(parents.get_unchecked(j..j + 16))
        } else {
            for (d, p) in padded.iter_mut().zip(parents.get(j..n).unwrap_or_default()) {
                *d = *p;
            }
            &padded
        };
        // `idx` holds sixteen u16 values (32 bytes).
        let pv = avx512!(_mm512_cvtepu16_epi32(_mm256_loadu_si256(idx.as_ptr().cast())));
        let jv = avx512!(_mm512_set1_epi32(j as i32));
        let kv = avx512!(_mm512_add_epi32(jv, iota));
        // Roots (and parents not before their joint) keep their local.
        let root = avx512!(_mm512_cmpge_epu32_mask(pv, kv)) | !valid;
        let outside = avx512!(_mm512_mask_cmplt_epu32_mask(!root, pv, jv));
        let inside = !root & !outside;
        let mut trs = [z; 10];
        for (t, l) in trs.iter_mut().zip(locals) {
            // `j + len ≤ n`; the masked load reads only the block's `len` lanes.
            *t = F32x16(avx512!(_mm512_maskz_loadu_ps(valid, l.add(j))));
        }
        let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = trs;
        let mut r = trs_to_affine([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz]);
        if outside != 0 {
            // The window starts at the block holding the first joint's parent (the lowest
            // outside parent in breadth-first order; read as a scalar, so that the window's
            // loads need not wait for the vector compares) and spans two blocks; else at the
            // block holding the lowest parent and spans 2, 4 or 8, as many as the last needs.
            // `j < n ≤ parents.len()`.
            let p0 = usize::from(avx512!(*parents.get_unchecked(j)));
            let w0 = from + (p0.clamp(from, j) - from) / 16 * 16;
            // SAFETY of the window calls: `all_in` has checked that every outside parent lies
            // in the window; they are at or after `from` and before `j`, so the window starts
            // at a block before `j` (`w + 16 ≤ j`: blocks start at `from + 16 m`), all written.
            let parent = if p0 >= from && all_in(outside, pv, w0, w0 + 32) {
                avx512!(window_parents::<2>(ptr, pv, w0, j))
            } else {
                let lo = avx512!(_mm512_mask_reduce_min_epu32(outside, pv)) as usize;
                let w = from + (lo.max(from) - from) / 16 * 16;
                if lo >= from && all_in(outside, pv, w, w + 64) {
                    avx512!(window_parents::<4>(ptr, pv, w, j))
                } else if lo >= from && all_in(outside, pv, w, w + 128) {
                    avx512!(window_parents::<8>(ptr, pv, w, j))
                } else {
                    // Parents before the updated range or spread wider: lane by lane.
                    let mut cols = [[0.0f32; 16]; 12];
                    for l in 0..len {
                        if outside & (1 << l) != 0 {
                            // `j + l < n ≤ parents.len()`, and an outside parent is before `j`.
                            let p = usize::from(avx512!(*parents.get_unchecked(j + l)));
                            for (col, m) in cols.iter_mut().zip(ptr) {
                                // `l < 16`; `p < j ≤ n`.
                                avx512!(*col.get_unchecked_mut(l) = *m.add(p));
                            }
                        }
                    }
                    // Each column holds sixteen floats.
                    cols.map(|c| F32x16(avx512!(_mm512_loadu_ps(c.as_ptr()))))
                }
            };
            let model = affine_mul::<F32x16, P>(parent, r);
            for (r, m) in r.iter_mut().zip(model) {
                *r = F32x16(avx512!(_mm512_mask_blend_ps(outside, r.0, m.0)));
            }
        }
        // Parents inside the block, a round per generation: a lane is ready once its
        // parent's lane is done (the first pending lane always is, so this ends).
        let mut pending = inside;
        let lane = avx512!(_mm512_sub_epi32(pv, jv));
        while pending != 0 {
            let waiting =
                avx512!(_mm512_permutexvar_epi32(lane, _mm512_maskz_set1_epi32(pending, -1)));
            let ready = pending & !avx512!(_mm512_test_epi32_mask(waiting, waiting));
            let mut parent = [z; 12];
            for (p, r) in parent.iter_mut().zip(r) {
                *p = F32x16(avx512!(_mm512_permutexvar_ps(lane, r.0)));
            }
            let model = affine_mul::<F32x16, P>(parent, r);
            for (r, m) in r.iter_mut().zip(model) {
                *r = F32x16(avx512!(_mm512_mask_blend_ps(ready, r.0, m.0)));
            }
            pending &= !ready;
        }
        for (r, m) in r.iter().zip(ptr) {
            if len == 16 {
                // `j + 16 ≤ n`. A full store, so that a later block's load of it forwards.
                avx512!(_mm512_storeu_ps(m.add(j), r.0));
            } else {
                // Only the block's `len` lanes are written.
                avx512!(_mm512_mask_storeu_ps(m.add(j), valid, r.0));
            }
        }
        j += len;
    }
}

/// The parents' models of a level-order block starting at `j`, each lane's parent (`pv`)
/// in the `B` blocks of sixteen from `w` (2, 4 or 8; `w` is a block start before `j`).
/// Lanes whose parent is elsewhere get some other model of the window.
///
/// # Safety
/// `w` is a block start at or after `from` with `w + 16 ≤ j ≤ n`, the pointers valid for
/// `n` floats, blocks before `j` written.
#[inline(always)]
unsafe fn window_parents<const B: usize>(
    ptr: [*mut f32; 12],
    pv: __m512i,
    w: usize,
    j: usize,
) -> [F32x16; 12] {
    // Blocks start at `from + 16 m`, so those before `j` are finished, each written by one
    // full store, and read back exactly so. A window block at or past `j` holds no parent;
    // block `w` (which ends at or before `j`) is read in its place.
    let mut start = [w; 8];
    for (i, s) in start.iter_mut().enumerate().take(B) {
        if w + 16 * i + 16 <= j {
            *s = w + 16 * i;
        }
    }
    let at = avx512!(_mm512_sub_epi32(pv, _mm512_set1_epi32(w as i32)));
    let bit5 = avx512!(_mm512_test_epi32_mask(at, _mm512_set1_epi32(32)));
    let bit6 = avx512!(_mm512_test_epi32_mask(at, _mm512_set1_epi32(64)));
    let mut parent = [F32x16(avx512!(_mm512_setzero_ps())); 12];
    for (p, m) in parent.iter_mut().zip(ptr) {
        // Every block start is a block before `j ≤ n`.
        let v = avx512!(pair(m.add(start[0]), m.add(start[1]), at));
        *p = F32x16(if B == 2 {
            v
        } else {
            let v =
                avx512!(_mm512_mask_blend_ps(bit5, v, pair(m.add(start[2]), m.add(start[3]), at)));
            if B == 4 {
                v
            } else {
                let u = avx512!(_mm512_mask_blend_ps(
                    bit5,
                    pair(m.add(start[4]), m.add(start[5]), at),
                    pair(m.add(start[6]), m.add(start[7]), at)
                ));
                avx512!(_mm512_mask_blend_ps(bit6, v, u))
            }
        });
    }
    parent
}

/// True if every lane of `pv` in `lanes` is in `start..end` (`end` at most 65 535 + 128).
#[inline(always)]
fn all_in(lanes: __mmask16, pv: __m512i, start: usize, end: usize) -> bool {
    let (start, end) = (start as i32, end as i32);
    let below = avx512!(_mm512_mask_cmplt_epu32_mask(lanes, pv, _mm512_set1_epi32(start)));
    let above = avx512!(_mm512_mask_cmpge_epu32_mask(lanes, pv, _mm512_set1_epi32(end)));
    below | above == 0
}

/// Lane `l` of the 32 floats at `a` (index bit 4 clear) and `b` (set), `l = at[l] mod 32`.
///
/// # Safety
/// `a` and `b` are valid for reads of sixteen floats; AVX-512F is present.
#[inline(always)]
unsafe fn pair(a: *const f32, b: *const f32, at: __m512i) -> __m512 {
    avx512!(_mm512_permutex2var_ps(_mm512_loadu_ps(a), at, _mm512_loadu_ps(b)))
}

/// Any order, one record per joint (see the module notes).
///
/// # Safety
/// As for [`chain_levels`].
#[inline(always)]
unsafe fn chain_records<P: Precision>(ptr: [*mut f32; 12], parents: &[u16], from: usize, n: usize) {
    // Slots `0..RING` hold joint `k`'s record at `k % RING`; slot `RING` is scratch for a
    // far parent's record.
    let mut ring = [const { MaybeUninit::<__m512>::uninit() }; RING + 1];
    let ring = ring.as_mut_ptr().cast::<f32>();
    let z = avx512!(_mm512_setzero_ps());
    let mut j = from;
    while j < n {
        let len = (n - j).min(16);
        let mask = lane_mask(len);
        let mut rows = [z; 16];
        for (c, m) in ptr.iter().enumerate() {
            // `j + len ≤ n` and every slice holds at least `n` floats; the masked load reads
            // only the block's `len` lanes.
            rows[SLOT[c]] = avx512!(_mm512_maskz_loadu_ps(mask, m.add(j)));
        }
        let locals = super::skin::transpose_16x16(rows);
        let mut out = [z; 16];
        for (l, (o, local)) in out.iter_mut().zip(locals).enumerate() {
            if l >= len {
                break;
            }
            let k = j + l;
            // `k < n ≤ parents.len()`.
            let p = usize::from(avx512!(*parents.get_unchecked(k)));
            let record = if p < k {
                let parent = if p >= from && k - p < RING {
                    // Joint `p` was computed in this call (`p ≥ from`) fewer than `RING`
                    // joints ago, so its slot holds its record and has not been reused.
                    avx512!(ring.add(16 * (p % RING)))
                } else {
                    // An older model, already in the SoA output (`p < k < n`).
                    let mut r = [0.0f32; 16];
                    for (c, m) in ptr.iter().enumerate() {
                        r[SLOT[c]] = avx512!(*m.add(p));
                    }
                    let scratch = avx512!(ring.add(16 * RING));
                    avx512!(_mm512_store_ps(scratch, _mm512_loadu_ps(r.as_ptr())));
                    scratch
                };
                // SAFETY: `parent` is a ring slot: 16 floats on a 64-byte boundary.
                avx512!(product::<P>(parent, local))
            } else {
                // A root (or a parent not before the joint): the model is the local.
                local
            };
            // Slot `k % RING < RING` lies inside `ring`, on a 64-byte boundary.
            avx512!(_mm512_store_ps(ring.add(16 * (k % RING)), record));
            *o = record;
        }
        let soa = super::skin::transpose_16x16(out);
        for (c, m) in ptr.iter().enumerate() {
            // As for the loads: only the block's `len` lanes are written.
            avx512!(_mm512_mask_storeu_ps(m.add(j), mask, soa[SLOT[c]]));
        }
        j += len;
    }
}

/// `parent · local` for two records, `parent` in memory (16 floats on a 64-byte boundary):
/// column `k` of the product is `P₀·L₀ₖ + P₁·L₁ₖ + P₂·L₂ₖ` (plus `P₃` for the translation),
/// with `Pᵢ` the parent's column `i` broadcast to every 128-bit block and `Lᵢₖ` the local's
/// row `i` spread across the blocks, summed in `affine_mul`'s order.
///
/// # Safety
/// `parent` is valid for reads of 16 floats and 64-byte aligned.
#[inline(always)]
unsafe fn product<P: Precision>(parent: *const f32, local: __m512) -> __m512 {
    // SAFETY of the loads: `parent` points at 16 floats on a 64-byte boundary (the callers'
    // ring slots), so each 128-bit column load is inside it and aligned.
    let c0 = F32x16(avx512!(_mm512_broadcast_f32x4(_mm_load_ps(parent))));
    let c1 = F32x16(avx512!(_mm512_broadcast_f32x4(_mm_load_ps(parent.add(4)))));
    let c2 = F32x16(avx512!(_mm512_broadcast_f32x4(_mm_load_ps(parent.add(8)))));
    let c3 = avx512!(_mm512_broadcast_f32x4(_mm_load_ps(parent.add(12))));
    let a0 = F32x16(avx512!(_mm512_permute_ps::<0x00>(local)));
    let a1 = F32x16(avx512!(_mm512_permute_ps::<0x55>(local)));
    let a2 = F32x16(avx512!(_mm512_permute_ps::<0xaa>(local)));
    let linear = P::mul_add(c2, a2, P::mul_add(c1, a1, c0 * a0));
    // Only the translation column (lanes 12..16) adds the parent's translation, so the
    // linear part keeps the bits of its sums (an added +0 would turn −0 into +0).
    avx512!(_mm512_mask_add_ps(linear.0, 0xf000, linear.0, c3))
}
