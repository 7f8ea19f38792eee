//! The AVX2 form of the one-character hierarchy pass, in any joint order: each joint's model
//! is one 16-float record (a column-major 4×4 with the 3×4 in its first three rows) in two
//! registers, columns 0–1 and 2–3, multiplied by its parent's record. The records of the
//! last [`RING`] joints stay on the stack, so a child reads its parent with two loads that
//! match the two stores that wrote it (so they can forward), and a child right after its
//! parent in the same block takes the parent's record from registers (depth-first chains:
//! 10.9 → 9.5 ns per joint on Zen 3, against 11.4 reading the ring). The SoA output is read and written eight joints at a time through
//! two 8×8 register transposes; only a parent more than [`RING`] joints back (or before the
//! updated range) is read from the SoA output, float by float.
//!
//! The AVX-512 backend's record pass (`avx512/hierarchy.rs`) in half-width registers: the
//! same products in the same order, so the same bits as the default two-pass form in
//! [`crate::lanes::Exact`].

use super::skin::transpose_8x8;
use super::{Avx2, F32x8};
use crate::lanes::hierarchy::local_affines;
use crate::lanes::{Precision, Simd};
use core::arch::x86_64::*;
use core::mem::MaybeUninit;

// SAFETY (every block in this file): these functions are only reached through an `Avx2`
// token, which exists only when AVX, AVX2 and FMA were detected; every pointer is checked
// as stated at its use.
macro_rules! avx {
    ($e:expr) => {
        unsafe { $e }
    };
}

/// How many joints' records stay on the stack (a power of two; 16 KiB of records).
const RING: usize = 256;

/// Where the twelve SoA components go in a record: component `c` at `SLOT[c]` (column
/// `SLOT[c] / 4`, row `SLOT[c] % 4`); rows 3, 7, 11 and 15 are padding, never stored.
const SLOT: [usize; 12] = [0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14];

/// One joint's record: columns 0 and 1 in `.0`, columns 2 and 3 (the translation) in `.1`.
#[derive(Clone, Copy)]
struct Record(__m256, __m256);

/// [`crate::lanes::Simd::local_to_model`]: the local affines with SIMD across the joints,
/// then the records pass.
#[inline(always)]
pub(super) fn local_to_model<P: Precision>(
    s: Avx2,
    locals: [&[f32]; 10],
    models: &mut [&mut [f32]; 12],
    parents: &[u16],
    (from, to): (usize, usize),
) {
    let n = models.iter().map(|m| m.len()).min().unwrap_or(0).min(parents.len()).min(to);
    local_affines(s, locals, models, from, to);
    let ptr = models.each_mut().map(|m| m.as_mut_ptr());
    // SAFETY: `n` is at most every model slice's length and `parents.len()`; the slices are
    // borrowed mutably for the call.
    unsafe { chain_records::<P>(s, ptr, parents, from, n) }
}

/// Any order, one record per joint (see the module notes).
///
/// # Safety
/// `n ≤ parents.len()`; every pointer is valid for reads and writes of `n` floats that
/// nothing else accesses meanwhile.
#[inline(always)]
unsafe fn chain_records<P: Precision>(
    s: Avx2,
    ptr: [*mut f32; 12],
    parents: &[u16],
    from: usize,
    n: usize,
) {
    // Slot `k % RING` holds joint `k`'s record: 64 bytes, 32-byte aligned.
    let mut ring = [const { MaybeUninit::<[__m256; 2]>::uninit() }; RING];
    let ring = ring.as_mut_ptr().cast::<f32>();
    let z = avx!(_mm256_setzero_ps());
    let mut j = from;
    while j < n {
        let len = (n - j).min(8);
        // Record positions 0..8 (columns 0 and 1) and 8..16 (columns 2 and 3), SoA.
        // `j + len ≤ n` and every pointer is valid for `n` floats.
        // Whole blocks load directly: through `Simd::load` (which checks the length per
        // component) the pass took twice as long.
        let c: [__m256; 12] = if len == 8 {
            avx!(ptr.map(|m| _mm256_loadu_ps(m.add(j))))
        } else {
            avx!(ptr.map(|m| s.load(core::slice::from_raw_parts(m.add(j), len)).0))
        };
        let rows = [
            [c[0], c[1], c[2], z, c[3], c[4], c[5], z],
            [c[6], c[7], c[8], z, c[9], c[10], c[11], z],
        ];
        let [lo, hi] = [transpose_8x8(rows[0]), transpose_8x8(rows[1])];
        let mut out_lo = [z; 8];
        let mut out_hi = [z; 8];
        let mut prev = Record(z, z);
        for l in 0..len {
            let k = j + l;
            let local = Record(lo[l].0, hi[l].0);
            // `k < n ≤ parents.len()`.
            let p = usize::from(avx!(*parents.get_unchecked(k)));
            let record = if p < k {
                let parent = if p + 1 == k && k > j {
                    // The joint before, in this block: still in registers.
                    prev
                } else if p >= from && k - p < RING {
                    // Joint `p` was computed in this call (`p ≥ from`) fewer than `RING`
                    // joints ago, so its slot holds its record and has not been reused.
                    // The slot is 16 floats on a 32-byte boundary, each half read as the one
                    // store that wrote it.
                    let slot = avx!(ring.add(16 * (p % RING)));
                    avx!(Record(_mm256_load_ps(slot), _mm256_load_ps(slot.add(8))))
                } else {
                    // An older model, already in the SoA output (`p < k < n`).
                    let mut r = [0.0f32; 16];
                    for (c, m) in ptr.iter().enumerate() {
                        r[SLOT[c]] = avx!(*m.add(p));
                    }
                    // `r` holds 16 floats.
                    avx!(Record(_mm256_loadu_ps(r.as_ptr()), _mm256_loadu_ps(r.as_ptr().add(8))))
                };
                product::<P>(parent, local)
            } else {
                // A root (or a parent not before the joint): the model is the local.
                local
            };
            prev = record;
            // Slot `k % RING < RING` lies inside `ring`, on a 32-byte boundary.
            avx!(_mm256_store_ps(ring.add(16 * (k % RING)), record.0));
            avx!(_mm256_store_ps(ring.add(16 * (k % RING) + 8), record.1));
            // `l < len ≤ 8`.
            (out_lo[l], out_hi[l]) = (record.0, record.1);
        }
        let [a, b] = [transpose_8x8(out_lo), transpose_8x8(out_hi)];
        let c = [a[0], a[1], a[2], a[4], a[5], a[6], b[0], b[1], b[2], b[4], b[5], b[6]];
        for (v, m) in c.into_iter().zip(ptr) {
            // As for the loads: only the block's `len` floats are written.
            if len == 8 {
                avx!(_mm256_storeu_ps(m.add(j), v.0));
            } else {
                s.store(v, avx!(core::slice::from_raw_parts_mut(m.add(j), len)));
            }
        }
        j += len;
    }
}

/// `parent · local` for two records: column `k` of the product is `P₀·L₀ₖ + P₁·L₁ₖ + P₂·L₂ₖ`
/// (plus `P₃` for the translation), with `Pᵢ` the parent's column `i` copied to both 128-bit
/// halves and `Lᵢₖ` the local's row `i` spread across each half, summed in `affine_mul`'s
/// order.
#[inline(always)]
fn product<P: Precision>(parent: Record, local: Record) -> Record {
    let Record(p01, p23) = parent;
    let c = avx!([
        _mm256_permute2f128_ps::<0x00>(p01, p01),
        _mm256_permute2f128_ps::<0x11>(p01, p01),
        _mm256_permute2f128_ps::<0x00>(p23, p23),
        _mm256_permute2f128_ps::<0x11>(p23, p23),
    ]);
    let (linear01, linear23) = (columns::<P>(c, local.0), columns::<P>(c, local.1));
    // Only the translation column (the upper half of the second register) adds the parent's
    // translation, so the linear part keeps the bits of its sums (an added +0 would turn −0
    // into +0).
    let moved = avx!(_mm256_blend_ps::<0xf0>(linear23, _mm256_add_ps(linear23, c[3])));
    Record(linear01, moved)
}

/// The linear part of two product columns: `P₀·L₀ₖ + P₁·L₁ₖ + P₂·L₂ₖ` in each half, `Pᵢ` in
/// `c[i]` (both halves) and the local's two columns `k` in `l`.
#[inline(always)]
fn columns<P: Precision>(c: [__m256; 4], l: __m256) -> __m256 {
    let [c0, c1, c2] = [F32x8(c[0]), F32x8(c[1]), F32x8(c[2])];
    let a0 = F32x8(avx!(_mm256_permute_ps::<0x00>(l)));
    let a1 = F32x8(avx!(_mm256_permute_ps::<0x55>(l)));
    let a2 = F32x8(avx!(_mm256_permute_ps::<0xaa>(l)));
    P::mul_add(c2, a2, P::mul_add(c1, a1, c0 * a0)).0
}
