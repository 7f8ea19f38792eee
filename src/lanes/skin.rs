//! Skinning palette records and the portable forms of the skinning primitives
//! ([`Simd::blend_matrices`], [`Simd::gather_dual_quats`]): lane by lane (the scalar
//! backend's), and by whole records with a 4×4 register transpose (SSE2, NEON, simd128).
//! AVX2 and AVX-512 have their own record forms.
//!
//! Skinning reads a few palette entries per vertex, chosen by joint index, so it cannot use
//! plain SoA loads. Each palette entry is one aligned AoS record instead: a whole cache line
//! for a matrix, half of one for a dual quaternion. A wide backend loads a vertex's records
//! with whole-vector loads, blends them in registers and transposes the result into lanes.

use super::{MAX_LANES, Precision, Simd};
use core::mem::MaybeUninit;

/// One skinning-palette matrix: a 3×4 affine transform `[A | t]` in one 64-byte aligned
/// record of 16 floats (one cache line, one AVX-512 vector).
///
/// Entries `0..12` are column-major like [`Affines`](crate::Affines): the three columns of
/// the linear part `A` (`m00 m10 m20`, `m01 m11 m21`, `m02 m12 m22`), then the translation
/// `tx ty tz`. Entries `12..16` are spare: the jobs of this crate write them as zero and
/// never read them into a result.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct PaletteMatrix(pub [f32; 16]);

/// One dual-quaternion skinning-palette entry `real + ε dual` in one 32-byte aligned record
/// of 8 floats: the real part `[x, y, z, w]` (the rotation), then the dual part
/// `[x, y, z, w]` (`½·(0, t)·real` for a translation `t`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct PaletteDualQuat(pub [f32; 8]);

const _: () = assert!(size_of::<PaletteMatrix>() == 64 && align_of::<PaletteMatrix>() == 64);
const _: () = assert!(size_of::<PaletteDualQuat>() == 32 && align_of::<PaletteDualQuat>() == 32);

/// `LANES` lane values per component, written lane by lane, then loaded as vectors. The
/// buffer is not zero-initialised (768 bytes per chunk would cost more than the blend on
/// narrow backends); only written lanes are ever read.
struct Lanes<const C: usize> {
    buf: [[MaybeUninit<f32>; MAX_LANES]; C],
}

impl<const C: usize> Lanes<C> {
    #[inline(always)]
    fn new() -> Self {
        Lanes { buf: [[MaybeUninit::uninit(); MAX_LANES]; C] }
    }
    /// Writes lane `l` of every component (`l < MAX_LANES` is the caller's loop bound).
    #[inline(always)]
    fn set(&mut self, l: usize, v: &[f32; C]) {
        for (b, x) in self.buf.iter_mut().zip(v) {
            if let Some(b) = b.get_mut(l) {
                b.write(*x);
            }
        }
    }
    /// The vectors, once lanes `0..S::LANES` have all been [`set`](Self::set).
    #[inline(always)]
    fn load<S: Simd>(&self, s: S) -> [S::V; C] {
        let mut out = [s.splat(0.0); C];
        let lanes = S::LANES.min(MAX_LANES);
        for (o, b) in out.iter_mut().zip(&self.buf) {
            // SAFETY: the callers set lanes `0..S::LANES` of every component before loading
            // (each loops `l` over exactly that range), so the first `lanes` values are
            // initialised; `MaybeUninit<f32>` has the layout of `f32`.
            let b = unsafe { core::slice::from_raw_parts(b.as_ptr().cast::<f32>(), lanes) };
            *o = s.load(b);
        }
        out
    }
}

/// The byte offset `min(j, last) << SHIFT` of the record of joint index `*j`, computed in a
/// scalar register (SHIFT: 6 for a [`PaletteMatrix`], 5 for a [`PaletteDualQuat`]).
///
/// The wide backends address one record per lane. Left to itself the compiler vectorises the
/// sixteen offsets and then extracts them lane by lane (two uops each, on the ports the
/// transposes need); computed in a vector register and stored, their narrow reloads wait on
/// the wide store. A volatile read of each index cannot be merged, so the offset stays a
/// load, a compare and a shift on the integer units.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn record_offset<const SHIFT: u32>(j: &u16, last: u32) -> usize {
    // SAFETY: `j` is a reference, so it is valid, aligned and initialised for this read.
    let j = unsafe { core::ptr::read_volatile(j) };
    (u32::from(j).min(last) << SHIFT) as usize
}

/// The lane-by-lane form of [`Simd::blend_matrices`]: each lane's blend in scalar `f32` in
/// slot order (`acc = w₀·M₀`, then `acc = P::mul_add(w_k, M_k, acc)`), the same operations
/// as a vector backend does per lane, so the same bits in [`Exact`](super::Exact).
#[inline(always)]
pub(super) fn blend_matrices_lanewise<S: Simd, P: Precision, const K: usize>(
    s: S,
    palette: &[PaletteMatrix],
    joints: &[&[u16]; K],
    weights: &[&[f32]; K],
) -> [S::V; 12] {
    let Some(last) = palette.len().checked_sub(1) else {
        return [s.splat(0.0); 12];
    };
    let mut out = Lanes::<12>::new();
    for l in 0..S::LANES.min(MAX_LANES) {
        let mut acc = [0.0f32; 12];
        for (k, (idx, w)) in joints.iter().zip(weights).enumerate() {
            // Lanes without an index read joint 0, lanes without a weight get weight 0.
            let j = idx.get(l).map_or(0, |j| usize::from(*j).min(last));
            let w = w.get(l).copied().unwrap_or(0.0);
            let r = palette.get(j).map_or(&[0.0; 16], |r| &r.0);
            for (a, m) in acc.iter_mut().zip(r) {
                *a = if k == 0 { w * *m } else { P::mul_add(w, *m, *a) };
            }
        }
        out.set(l, &acc);
    }
    out.load(s)
}

/// The lane-by-lane form of [`Simd::gather_dual_quats`].
#[inline(always)]
pub(super) fn gather_dual_quats_lanewise<S: Simd>(
    s: S,
    palette: &[PaletteDualQuat],
    joints: &[u16],
) -> [S::V; 8] {
    let Some(last) = palette.len().checked_sub(1) else {
        return [s.splat(0.0); 8];
    };
    let mut out = Lanes::<8>::new();
    for l in 0..S::LANES.min(MAX_LANES) {
        let j = joints.get(l).map_or(0, |j| usize::from(*j).min(last));
        out.set(l, palette.get(j).map_or(&[0.0; 8], |r| &r.0));
    }
    out.load(s)
}

/// [`Simd::gather_dual_quats`] for each of `K` slots, written in place into the caller's
/// `slots`, which the result borrows: a zero-filled `[[V; 8]; K]` (2 KiB with AVX-512, kept
/// on the stack) compiled to a `memset` call per chunk before the gathers overwrote it, and
/// returning the array by value to a `memmove`.
#[inline(always)]
pub(crate) fn gather_dual_quat_slots<'s, S: Simd, const K: usize>(
    s: S,
    palette: &[PaletteDualQuat],
    joints: &[&[u16]; K],
    slots: &'s mut [MaybeUninit<[S::V; 8]>; K],
) -> &'s [[S::V; 8]; K] {
    for (o, j) in slots.iter_mut().zip(joints) {
        o.write(s.gather_dual_quats(palette, j));
    }
    // SAFETY: the loop wrote all `K` entries (`slots` and `joints` both have `K`);
    // `MaybeUninit<T>` has the layout of `T`, so the arrays have the same layout, and the
    // shared borrow keeps `slots` from being written while it lives.
    unsafe { &*slots.as_ptr().cast::<[[S::V; 8]; K]>() }
}

/// The chunk loop of the skinning jobs over SoA streams, like [`map`](super::map): `f` gets
/// one chunk's joint-index and weight slices (for [`Simd::blend_matrices`] and
/// [`Simd::gather_dual_quats`], at most `LANES` long) and its loaded input vectors, and
/// returns the output vectors. Whole chunks use full loads and stores; the last partial
/// chunk zero-padded loads and a store of just its lanes, so a vertex's result never depends
/// on its position. `n` is the shortest of all the streams, so no access is out of bounds
/// even for uneven lengths (the jobs reject those first).
#[inline(always)]
pub(crate) fn map_skin<S: Simd, const K: usize, const I: usize, const O: usize>(
    s: S,
    joints: &[&[u16]; K],
    weights: &[&[f32]; K],
    inputs: [&[f32]; I],
    mut outputs: [&mut [f32]; O],
    f: impl Fn(&[&[u16]; K], &[&[f32]; K], [S::V; I]) -> [S::V; O],
) {
    let mut n = usize::MAX;
    for x in joints {
        n = n.min(x.len());
    }
    for x in weights.iter().chain(&inputs) {
        n = n.min(x.len());
    }
    for x in &outputs {
        n = n.min(x.len());
    }
    if n == usize::MAX {
        return;
    }
    let lanes = S::LANES;
    let mut j: [&[u16]; K] = [&[]; K];
    let mut w: [&[f32]; K] = [&[]; K];
    let mut i = 0;
    while i < n {
        let end = if n - i >= lanes { i + lanes } else { n };
        let full = end - i == lanes;
        // A fresh array each time, as in `lanes::map`.
        let mut v = [s.splat(0.0); I];
        for (d, x) in j.iter_mut().zip(joints) {
            // SAFETY: `i < end <= n`, and every stream holds at least `n` values.
            *d = unsafe { x.get_unchecked(i..end) };
        }
        for (d, x) in w.iter_mut().zip(weights) {
            // SAFETY: as above.
            *d = unsafe { x.get_unchecked(i..end) };
        }
        for (v, x) in v.iter_mut().zip(&inputs) {
            // SAFETY: as above.
            let x = unsafe { x.get_unchecked(i..end) };
            *v = if full { s.load(x) } else { s.load_partial(x) };
        }
        let r = f(&j, &w, v);
        for (o, r) in outputs.iter_mut().zip(r) {
            // SAFETY: as above, for the output streams.
            let o = unsafe { o.get_unchecked_mut(i..end) };
            if full { s.store(r, o) } else { s.store_partial(r, o) }
        }
        i = end;
    }
}

#[cfg(any(
    target_arch = "x86_64",
    target_arch = "aarch64",
    all(target_arch = "wasm32", target_feature = "simd128")
))]
pub(super) use records4::{Transpose4, blend_matrices_records4, gather_dual_quats_records4};

/// The record forms of the skinning primitives for the four-lane backends (SSE2, NEON,
/// simd128): built only where one of them is.
#[cfg(any(
    target_arch = "x86_64",
    target_arch = "aarch64",
    all(target_arch = "wasm32", target_feature = "simd128")
))]
mod records4 {
    use super::{PaletteDualQuat, PaletteMatrix, Precision, Simd};

    /// A four-lane backend's 4×4 transpose in registers (SSE2, NEON, simd128), for the record
    /// forms of the skinning primitives below.
    pub(in crate::lanes) trait Transpose4: Simd {
        /// Rows `r[i]` (lane `i`'s four values) to columns: lane `i` of output `c` is `r[i]`'s
        /// lane `c`.
        fn transpose4(self, r: [Self::V; 4]) -> [Self::V; 4];
    }

    /// Each slot's first `N` values in place, if every slot holds `N` (a whole chunk).
    #[inline(always)]
    fn whole_chunk<'a, T, const N: usize, const K: usize>(
        src: &[&'a [T]; K],
    ) -> Option<[&'a [T; N]; K]> {
        let first = src.first()?.first_chunk::<N>()?;
        let mut out = [first; K];
        for (o, x) in out.iter_mut().zip(src) {
            *o = x.first_chunk::<N>()?;
        }
        Some(out)
    }

    /// Zero-padded copies of each slot's values, for the last, partial chunk (lanes without an
    /// index read joint 0, lanes without a weight get 0). Only that chunk pays for the fill.
    #[inline(always)]
    fn staged_chunk<T: Copy + Default, const N: usize, const K: usize>(
        src: &[&[T]; K],
    ) -> [[T; N]; K] {
        let mut out = [[T::default(); N]; K];
        for (d, x) in out.iter_mut().zip(src) {
            d.iter_mut().zip(x.iter()).for_each(|(d, x)| *d = *x);
        }
        out
    }

    /// [`Simd::blend_matrices`] on a four-lane backend: each lane's record (entries 0..12)
    /// blended in three vectors in slot order, then three 4×4 transposes. Every operation a
    /// lane sees is the lane-by-lane form's, so the bits are the same. The lane-by-lane form
    /// wrote each lane's floats to a buffer and loaded them back as vectors: narrow stores under
    /// a wide load, which cannot forward, made SSE2 skinning slower than scalar.
    #[inline(always)]
    pub(in crate::lanes) fn blend_matrices_records4<S: Transpose4, P: Precision, const K: usize>(
        s: S,
        palette: &[PaletteMatrix],
        joints: &[&[u16]; K],
        weights: &[&[f32]; K],
    ) -> [S::V; 12] {
        let Some(last) = palette.len().checked_sub(1) else {
            return [s.splat(0.0); 12];
        };
        if let (Some(j), Some(w)) = (whole_chunk(joints), whole_chunk(weights)) {
            return blend_records4::<S, P, K>(s, palette, last, &j, &w);
        }
        let (j, w) = (staged_chunk(joints), staged_chunk(weights));
        blend_records4::<S, P, K>(s, palette, last, &j.each_ref(), &w.each_ref())
    }

    /// The blend of four lanes' records (`last`: the palette's last index).
    #[inline(always)]
    fn blend_records4<S: Transpose4, P: Precision, const K: usize>(
        s: S,
        palette: &[PaletteMatrix],
        last: usize,
        j: &[&[u16; 4]; K],
        w: &[&[f32; 4]; K],
    ) -> [S::V; 12] {
        // Lane `v`'s record, written out per lane so that every index is a constant.
        let lane = |v: usize| {
            let mut acc = [s.splat(0.0); 3];
            for (k, (j, w)) in j.iter().zip(w).enumerate() {
                let (Some(&j), Some(&w)) = (j.get(v), w.get(v)) else { continue };
                let Some(r) = palette.get(usize::from(j).min(last)) else { continue };
                let w = s.splat(w);
                for (a, m) in acc.iter_mut().zip(r.0.chunks_exact(4)) {
                    let m = s.load(m);
                    *a = if k == 0 { w * m } else { P::mul_add(w, m, *a) };
                }
            }
            acc
        };
        let (a, b, c, d) = (lane(0), lane(1), lane(2), lane(3));
        let [c0, c1, c2, c3] = s.transpose4([a[0], b[0], c[0], d[0]]);
        let [c4, c5, c6, c7] = s.transpose4([a[1], b[1], c[1], d[1]]);
        let [c8, c9, c10, c11] = s.transpose4([a[2], b[2], c[2], d[2]]);
        [c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11]
    }

    /// [`Simd::gather_dual_quats`] on a four-lane backend: each lane's record in two vectors,
    /// then two 4×4 transposes.
    #[inline(always)]
    pub(in crate::lanes) fn gather_dual_quats_records4<S: Transpose4>(
        s: S,
        palette: &[PaletteDualQuat],
        joints: &[u16],
    ) -> [S::V; 8] {
        let Some(last) = palette.len().checked_sub(1) else {
            return [s.splat(0.0); 8];
        };
        let staged: [[u16; 4]; 1];
        let j = match joints.first_chunk::<4>() {
            Some(j) => j,
            None => {
                staged = staged_chunk(&[joints]);
                &staged[0]
            }
        };
        let lane = |v: usize| {
            let j = j.get(v).map_or(0, |j| usize::from(*j).min(last));
            let r = palette.get(j).map_or(&[0.0; 8], |r| &r.0);
            let (real, dual) = r.split_at(4);
            (s.load(real), s.load(dual))
        };
        let (a, b, c, d) = (lane(0), lane(1), lane(2), lane(3));
        let [c0, c1, c2, c3] = s.transpose4([a.0, b.0, c.0, d.0]);
        let [c4, c5, c6, c7] = s.transpose4([a.1, b.1, c.1, d.1]);
        [c0, c1, c2, c3, c4, c5, c6, c7]
    }
}
