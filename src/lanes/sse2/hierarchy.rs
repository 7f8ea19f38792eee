//! The SSE2 form of the one-character hierarchy pass, in any joint order: the AVX2 record
//! pass (`avx2/hierarchy.rs`) with each joint's record, a column-major 4×4 with the 3×4 in
//! its first three rows, in four registers, one per column. The records of the last
//! [`RING`] joints stay on the stack, so a child reads its parent with four loads that match
//! the four stores that wrote it; a child right after its parent in the same block of four
//! takes the parent's record from registers. The SoA output is read and written four joints
//! at a time through 4×4 register transposes; only a parent more than [`RING`] joints back
//! (or before the updated range) is read from the SoA output, float by float.
//!
//! The default form multiplies the parent's model, read float by float from the SoA output,
//! in scalar `f32`. The same products in the same order here, so the same bits in
//! [`crate::lanes::Exact`].

use super::{F32x4, Sse2};
use crate::lanes::hierarchy::local_affines;
use crate::lanes::skin::Transpose4;
use crate::lanes::{Precision, Simd};
use core::arch::x86_64::*;
use core::mem::MaybeUninit;

// SAFETY (every block in this file): SSE2 is enabled on every x86-64 target, so its
// intrinsics may always run; every pointer is checked as stated at its use.
macro_rules! sse {
    ($e:expr) => {
        unsafe { $e }
    };
}

/// How many joints' records stay on the stack (a power of two; 16 KiB of records).
const RING: usize = 256;

/// Where the twelve SoA components go in a record: component `c` at `SLOT[c]` (column
/// `SLOT[c] / 4`, row `SLOT[c] % 4`); rows 3, 7, 11 and 15 are padding, never stored.
const SLOT: [usize; 12] = [0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14];

/// One joint's record: its four columns (the last the translation).
type Record = [F32x4; 4];

/// [`crate::lanes::Simd::local_to_model`]: the local affines with SIMD across the joints,
/// then the records pass.
#[inline(always)]
pub(super) fn local_to_model<P: Precision>(
    s: Sse2,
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
    s: Sse2,
    ptr: [*mut f32; 12],
    parents: &[u16],
    from: usize,
    n: usize,
) {
    // Slot `k % RING` holds joint `k`'s record: 64 bytes, 16-byte aligned.
    let mut ring = [const { MaybeUninit::<[__m128; 4]>::uninit() }; RING];
    let ring = ring.as_mut_ptr().cast::<f32>();
    let z = s.splat(0.0);
    let mut j = from;
    while j < n {
        let len = (n - j).min(4);
        // `j + len ≤ n` and every pointer is valid for `n` floats; whole blocks load
        // directly (as in the AVX2 pass).
        // Loops and array literals here, not `array::map`: its closure calls stayed out of
        // line (a tenth of the pass's time).
        let mut c = [z; 12];
        for (c, m) in c.iter_mut().zip(ptr) {
            *c = if len == 4 {
                F32x4(sse!(_mm_loadu_ps(m.add(j))))
            } else {
                s.load(sse!(core::slice::from_raw_parts(m.add(j), len)))
            };
        }
        // cols[k][l]: column k of joint j + l.
        let cols = [
            s.transpose4([c[0], c[1], c[2], z]),
            s.transpose4([c[3], c[4], c[5], z]),
            s.transpose4([c[6], c[7], c[8], z]),
            s.transpose4([c[9], c[10], c[11], z]),
        ];
        let mut out: [Record; 4] = [[z; 4]; 4];
        let mut prev: Record = [z; 4];
        for (l, out) in out.iter_mut().enumerate().take(len) {
            let k = j + l;
            let local: Record = [cols[0][l], cols[1][l], cols[2][l], cols[3][l]];
            // `k < n ≤ parents.len()`.
            let p = usize::from(sse!(*parents.get_unchecked(k)));
            let record = if p < k {
                let parent = if p + 1 == k && k > j {
                    // The joint before, in this block: still in registers.
                    prev
                } else if p >= from && k - p < RING {
                    // Joint `p` was computed in this call (`p ≥ from`) fewer than `RING`
                    // joints ago, so its slot holds its record and has not been reused.
                    // The slot is 16 floats on a 16-byte boundary, each column read as the
                    // one store that wrote it.
                    let slot = sse!(ring.add(16 * (p % RING)));
                    sse!(load_record(slot))
                } else {
                    // An older model, already in the SoA output (`p < k < n`).
                    let mut r = [0.0f32; 16];
                    for (c, m) in ptr.iter().enumerate() {
                        r[SLOT[c]] = sse!(*m.add(p));
                    }
                    // `r` holds 16 floats.
                    let r = r.as_ptr();
                    let col = |o: usize| F32x4(sse!(_mm_loadu_ps(r.add(o))));
                    [col(0), col(4), col(8), col(12)]
                };
                product::<P>(&parent, &local)
            } else {
                // A root (or a parent not before the joint): the model is the local.
                local
            };
            prev = record;
            // Slot `k % RING < RING` lies inside `ring`, on a 16-byte boundary.
            let slot = sse!(ring.add(16 * (k % RING)));
            for (o, v) in [0, 4, 8, 12].into_iter().zip(record) {
                sse!(_mm_store_ps(slot.add(o), v.0));
            }
            *out = record;
        }
        // rows[k]: components 3k, 3k + 1, 3k + 2 (and the padding row) of the block.
        let row = |k: usize| s.transpose4([out[0][k], out[1][k], out[2][k], out[3][k]]);
        let rows = [row(0), row(1), row(2), row(3)];
        let c = [
            rows[0][0], rows[0][1], rows[0][2], rows[1][0], rows[1][1], rows[1][2], rows[2][0],
            rows[2][1], rows[2][2], rows[3][0], rows[3][1], rows[3][2],
        ];
        for (v, m) in c.into_iter().zip(ptr) {
            // As for the loads: only the block's `len` floats are written.
            if len == 4 {
                sse!(_mm_storeu_ps(m.add(j), v.0));
            } else {
                s.store(v, sse!(core::slice::from_raw_parts_mut(m.add(j), len)));
            }
        }
        j += len;
    }
}

/// The record at `slot`.
///
/// # Safety
/// `slot` is valid for reads of 16 floats and 16-byte aligned.
#[inline(always)]
unsafe fn load_record(slot: *const f32) -> Record {
    sse!([
        F32x4(_mm_load_ps(slot)),
        F32x4(_mm_load_ps(slot.add(4))),
        F32x4(_mm_load_ps(slot.add(8))),
        F32x4(_mm_load_ps(slot.add(12))),
    ])
}

/// `parent · local` for two records: column `k` of the product is `P₀·L₀ₖ + P₁·L₁ₖ + P₂·L₂ₖ`
/// (plus `P₃` for the translation), `Pᵢ` the parent's column `i` and `Lᵢₖ` entry `i` of
/// the local's column `k` in every lane, summed in `affine_mul`'s order.
#[inline(always)]
fn product<P: Precision>(parent: &Record, local: &Record) -> Record {
    let [p0, p1, p2, p3] = *parent;
    let column = |l: F32x4| {
        let a0 = F32x4(sse!(_mm_shuffle_ps::<0x00>(l.0, l.0)));
        let a1 = F32x4(sse!(_mm_shuffle_ps::<0x55>(l.0, l.0)));
        let a2 = F32x4(sse!(_mm_shuffle_ps::<0xaa>(l.0, l.0)));
        P::mul_add(p2, a2, P::mul_add(p1, a1, p0 * a0))
    };
    [column(local[0]), column(local[1]), column(local[2]), column(local[3]) + p3]
}
