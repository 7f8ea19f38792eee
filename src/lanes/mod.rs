//! Layer 1, the SIMD abstraction: a vector type per backend behind one small trait, and the
//! chunk loop that runs a kernel over whole chunks and one partial chunk at the end.
//!
//! This module (and its children) hold every `unsafe` block and every `core::arch` use of
//! the crate. Soundness rests on one rule: a backend's vector values can only be made through
//! its token ([`Simd`]), and a token can only be made once its CPU features are known to be
//! present ([`Sse2::new`] and friends return `None` otherwise). So any code holding a vector
//! value may run that backend's instructions.
//!
//! Determinism: every operation here except [`Vector::mul_add`], [`Vector::rsqrt_fast`] and
//! [`Vector::recip_fast`] is an IEEE-754 basic operation (correctly rounded), a comparison, a
//! select or a bit operation, so the same generic kernel body gives the same bits on every
//! backend. `min`/`max` are written as compare-and-select because x86 and ARM disagree on
//! NaN operands.
#![allow(unsafe_code)]

#[cfg(feature = "alloc")]
pub(crate) mod aligned;
mod hierarchy;
pub(crate) use hierarchy::crowd_local_to_model;
pub(crate) mod math;
mod precision;
mod scalar;
mod skin;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
#[cfg(target_arch = "aarch64")]
mod neon;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod simd128;
#[cfg(target_arch = "x86_64")]
mod sse2;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::Avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512::Avx512;
#[cfg(target_arch = "aarch64")]
pub(crate) use neon::Neon;
pub(crate) use precision::{Exact, Fast, Precision};
pub(crate) use scalar::Scalar;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub(crate) use simd128::Simd128;
pub use skin::{PaletteDualQuat, PaletteMatrix};
pub(crate) use skin::{gather_dual_quat_slots, map_skin};
#[cfg(target_arch = "x86_64")]
pub(crate) use sse2::Sse2;

use core::mem::MaybeUninit;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// The widest lane count of any backend; partial chunks are staged in buffers this long.
pub(crate) const MAX_LANES: usize = 16;

/// A lane mask: the result of a comparison, one boolean per lane.
pub(crate) trait Mask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// True if any lane is set.
    fn any(self) -> bool;
    /// Lane `i`'s flag in bit `i`.
    fn to_bits(self) -> u32;
}

/// A vector of `f32` lanes. Arithmetic is IEEE-754 per lane.
pub(crate) trait Vector:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The mask type comparisons give.
    type Mask: Mask;

    /// The same value in every lane (the token is implied by `self`).
    fn splat_like(self, x: f32) -> Self;
    /// Correctly rounded square root; NaN for negative lanes.
    fn sqrt(self) -> Self;
    /// Absolute value (clears the sign bit).
    fn abs(self) -> Self;
    /// `self < o`, false if either is NaN.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o`, false if either is NaN.
    fn le(self, o: Self) -> Self::Mask;
    /// `self == o`, false if either is NaN.
    fn eq(self, o: Self) -> Self::Mask;
    /// Lanes of `a` where `m` is set, of `b` elsewhere.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Lanes whose sign bit is set (including −0.0 and negative NaNs).
    fn sign_mask(self) -> Self::Mask;
    /// Lanes where `self`'s bit pattern ANDed with `bits` is not zero.
    fn bits_set(self, bits: u32) -> Self::Mask;
    /// `self` with its sign bit flipped where `sign_of`'s sign bit is set.
    fn flip_sign(self, sign_of: Self) -> Self;
    /// `self * b + c`: fused where the backend has FMA (fast mode only; not deterministic).
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// `1 / sqrt(self)` from the hardware estimate refined by Newton steps to about 1 ulp
    /// (fast mode only; the estimate differs between ISAs).
    fn rsqrt_fast(self) -> Self;
    /// `1 / self` from the hardware estimate refined by Newton steps (fast mode only).
    fn recip_fast(self) -> Self;

    /// `self >= o`.
    #[inline(always)]
    fn ge(self, o: Self) -> Self::Mask {
        o.le(self)
    }
    /// The smaller lane; `self` where either is NaN... written as compare-and-select so
    /// that every backend agrees: `select(o < self, o, self)`.
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Self::select(o.lt(self), o, self)
    }
    /// The larger lane: `select(self < o, o, self)`.
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.lt(o), o, self)
    }
}

/// A backend token: proof that its CPU features are present, and the maker of its vectors.
pub(crate) trait Simd: Copy {
    /// Lanes per vector.
    const LANES: usize;
    /// Vector registers the ISA has (what a loop may keep live without spilling).
    const REGISTERS: usize;
    /// The vector type.
    type V: Vector;

    /// The same value in every lane.
    fn splat(self, x: f32) -> Self::V;
    /// The first `LANES` values of `src`; if `src` is shorter, its values then zeros.
    fn load(self, src: &[f32]) -> Self::V;
    /// Writes the lanes to the first `LANES` places of `dst`, or as many as it has.
    fn store(self, v: Self::V, dst: &mut [f32]);
    /// Runs `w` with this backend's target features enabled for everything inlined into it.
    fn vectorize<W: WithSimd>(self, w: W) -> W::Output;

    /// `base[idx[k]]` in lane `k`, for the first `LANES` indices (lanes without an index read
    /// `base[0]`). Indices past the end are clamped to the last element, so no read is ever
    /// out of bounds; an empty `base` gives zeros. Callers validate indices beforehand.
    #[inline(always)]
    fn gather(self, base: &[f32], idx: &[u32]) -> Self::V {
        let mut buf = [0.0f32; MAX_LANES];
        if let Some(last) = base.len().checked_sub(1) {
            let first = base.first().copied().unwrap_or(0.0);
            for (k, b) in buf.iter_mut().enumerate().take(Self::LANES) {
                let i = idx.get(k).map_or(0, |i| (*i as usize).min(last));
                *b = base.get(i).copied().unwrap_or(first);
            }
        }
        self.load(&buf)
    }

    /// Linear blend of skinning matrices for the `LANES` vertices of one chunk: lane `l`
    /// gets `Σₖ weights[k][l] · palette[joints[k][l]]` for the 12 used entries of the
    /// records (column-major linear part, then translation), in SoA form.
    ///
    /// Operation order, the same on every backend: `acc = w₀·M₀`, then for each further slot
    /// `acc = P::mul_add(w_k, M_k, acc)` (so `w_k·M_k + acc`, unfused in [`Exact`]).
    ///
    /// Slices may be shorter than `LANES` (the last chunk): lanes without a joint index read
    /// joint 0, lanes without a weight get weight 0. Joint indices past the end are clamped
    /// to the last record, so no read is ever out of bounds (callers validate indices
    /// beforehand); an empty palette gives zeros.
    #[inline(always)]
    fn blend_matrices<P: Precision, const K: usize>(
        self,
        palette: &[PaletteMatrix],
        joints: &[&[u16]; K],
        weights: &[&[f32]; K],
    ) -> [Self::V; 12] {
        skin::blend_matrices_lanewise::<Self, P, K>(self, palette, joints, weights)
    }

    /// The dual-quaternion records `palette[joints[l]]` of one chunk's `LANES` vertices,
    /// transposed into SoA form (`[rx, ry, rz, rw, dx, dy, dz, dw]`). Lanes without an index
    /// read record 0; indices past the end are clamped to the last record; an empty palette
    /// gives zeros.
    #[inline(always)]
    fn gather_dual_quats(self, palette: &[PaletteDualQuat], joints: &[u16]) -> [Self::V; 8] {
        skin::gather_dual_quats_lanewise(self, palette, joints)
    }

    /// The transpose of a `LANES × LANES` block of floats, row-major:
    /// `dst[j · LANES + i] = src[i · LANES + j]` for `i, j < LANES` (the crate passes whole
    /// blocks; a short `src` or `dst` is read and written only within its length). SSE2,
    /// AVX2 and AVX-512 shuffle in registers; this default gathers each output row with a
    /// stride of `LANES` ([`Simd::gather`], lane by lane).
    #[inline(always)]
    fn transpose_block(self, src: &[f32], dst: &mut [f32]) {
        let l = Self::LANES;
        let mut idx = [0u32; MAX_LANES];
        for (i, x) in idx.iter_mut().enumerate().take(l) {
            *x = (i * l) as u32;
        }
        let idx = idx.get(..l).unwrap_or_default();
        for (j, row) in dst.chunks_mut(l).take(l).enumerate() {
            self.store(self.gather(src.get(j..).unwrap_or_default(), idx), row);
        }
    }

    /// [`Simd::transpose_block`] of `src`, its rows `j < rows` stored straight to `dst`:
    /// lanes `0..cols` of transposed row `j` at `dst[j · stride..]` (rows that do not fit in
    /// `dst` are skipped; `rows, cols ≤ LANES`). SSE2, AVX2 and AVX-512 transpose in
    /// registers and store from there; this default transposes into `tile` (`LANES × LANES`
    /// floats) and copies its rows.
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
        transpose_block_to_through_tile(self, src, tile, dst, stride, rows, cols);
    }

    /// One character's local-to-model for joints `from..to`: each local TRS (`locals`) to a
    /// 3×4 affine, then `models[j] = models[parents[j]] · local[j]` in joint order, as the
    /// default ([`hierarchy::local_affines`], then [`hierarchy::chain_affines`]) does it;
    /// every backend computes the same products in the same operation order. `level_order`
    /// says the parents are in level order ([`crate::skeleton::Skeleton::levels`]); AVX-512
    /// then runs sixteen joints side by side, else it multiplies whole records in registers
    /// one joint at a time, as SSE2 and AVX2 do in any order.
    #[inline(always)]
    fn local_to_model<P: Precision>(
        self,
        locals: [&[f32]; 10],
        models: &mut [&mut [f32]; 12],
        parents: &[u16],
        (from, to): (usize, usize),
        level_order: bool,
    ) {
        let _ = level_order;
        hierarchy::local_affines(self, locals, models, from, to);
        hierarchy::chain_affines::<P>(models, parents, from, to)
    }

    /// Lane `l < len` (`len ≤ LANES`) of the twelve entries `m` as a palette record (entry
    /// `c` of the record is lane `l` of `m[c]`, the spare entries 12..16 zero), written to
    /// `out[at + l · step]`; records outside `out` are skipped. With `stream`, through
    /// [`store_record_streaming`](Simd::store_record_streaming) (the caller fences). SSE2,
    /// AVX2 and AVX-512 transpose in registers and store the records from there; this
    /// default stages the entries and transposes them through memory.
    #[inline(always)]
    fn store_records(
        self,
        m: &[Self::V; 12],
        out: &mut [PaletteMatrix],
        at: usize,
        step: usize,
        len: usize,
        stream: bool,
    ) {
        let records = staged_records(self, m);
        for l in 0..len.min(Self::LANES) {
            let rec = records.get(l);
            if let Some(r) = record_index(at, step, l).and_then(|i| out.get_mut(i)) {
                if stream { self.store_record_streaming(&rec, r) } else { *r = rec }
            }
        }
    }

    /// Writes `rec` to `dst`: on SSE2, AVX2 and AVX-512 with non-temporal stores, which
    /// write the whole 64-byte line without reading it first, for large outputs written
    /// once and read later (a crowd's palette, megabytes scattered a record at a time); a
    /// plain copy elsewhere. A job that uses it calls [`Simd::stream_fence`] before it
    /// returns.
    #[inline(always)]
    fn store_record_streaming(self, rec: &PaletteMatrix, dst: &mut PaletteMatrix) {
        *dst = *rec;
    }
    /// Orders this job's streaming stores before every later store (`sfence` on x86).
    #[inline(always)]
    fn stream_fence(self) {}

    /// Loads up to `LANES` values, padding with zeros (the last, partial chunk).
    #[inline(always)]
    fn load_partial(self, src: &[f32]) -> Self::V {
        let mut buf = [0.0f32; MAX_LANES];
        for (b, s) in buf.iter_mut().zip(src).take(Self::LANES) {
            *b = *s;
        }
        self.load(&buf)
    }
    /// Stores the first `dst.len()` lanes (at most `LANES`): the masked store of the last
    /// chunk.
    #[inline(always)]
    fn store_partial(self, v: Self::V, dst: &mut [f32]) {
        let mut buf = [0.0f32; MAX_LANES];
        self.store(v, &mut buf);
        for (d, b) in dst.iter_mut().zip(&buf).take(Self::LANES) {
            *d = *b;
        }
    }
}

/// [`Simd::transpose_block`] for an `l × l` block, one float at a time (entries past the end
/// of `src` read as 0): the specialised backends' path for short slices.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn transpose_block_by_floats(l: usize, src: &[f32], dst: &mut [f32]) {
    for (j, row) in dst.chunks_mut(l).take(l).enumerate() {
        for (i, d) in row.iter_mut().enumerate() {
            *d = src.get(i * l + j).copied().unwrap_or(0.0);
        }
    }
}

/// [`Simd::transpose_block_to`] by [`Simd::transpose_block`] into `tile`, then its rows
/// copied: the default, and the register backends' path for short slices.
#[inline(always)]
fn transpose_block_to_through_tile<S: Simd>(
    s: S,
    src: &[f32],
    tile: &mut [f32],
    dst: &mut [f32],
    stride: usize,
    rows: usize,
    cols: usize,
) {
    s.transpose_block(src, tile);
    let rows_of_tile = tile.chunks(S::LANES).map(
        #[inline(always)]
        |row| s.load(row),
    );
    store_block_rows(s, rows_of_tile, dst, stride, rows, cols);
}

/// `at + l · step`, the index of lane `l`'s record ([`Simd::store_records`]), if it does not
/// overflow.
#[inline(always)]
fn record_index(at: usize, step: usize, l: usize) -> Option<usize> {
    step.checked_mul(l)?.checked_add(at)
}

/// A chunk's records staged for [`Simd::store_records`]' default: the entries as rows of a
/// `16 × LANES` block (entry `c` of every lane in row `c`), whose `LANES × LANES` sub-blocks
/// [`Simd::transpose_block`] turns into runs of record entries (copying lane by lane would
/// compile to gathers that wait for the stores just made).
struct StagedRecords {
    /// Sub-block `b` (entries `b·l..b·l + l`, `l` lanes) transposed: lane `i`'s run of them
    /// at `b·l² + i·l`.
    runs: [f32; 16 * MAX_LANES],
    lanes: usize,
}

#[inline(always)]
fn staged_records<S: Simd>(s: S, m: &[S::V; 12]) -> StagedRecords {
    let l = S::LANES;
    let block = l * l;
    let mut rows = [0.0f32; 16 * MAX_LANES];
    for (c, v) in m.iter().enumerate() {
        s.store(*v, rows.get_mut(c * l..).unwrap_or_default());
    }
    let mut runs = [0.0f32; 16 * MAX_LANES];
    for b in 0..16 / l {
        let src = rows.get(b * block..(b + 1) * block).unwrap_or_default();
        s.transpose_block(src, runs.get_mut(b * block..).unwrap_or_default());
    }
    StagedRecords { runs, lanes: l }
}

impl StagedRecords {
    /// Lane `i`'s record (`i < LANES`).
    #[inline(always)]
    fn get(&self, i: usize) -> PaletteMatrix {
        let l = self.lanes.max(1);
        let mut rec = [0.0f32; 16];
        // Whole runs copied at once: vector moves, not a float at a time.
        for (b, d) in rec.chunks_exact_mut(l).enumerate() {
            let at = b * l * l + i * l;
            if let Some(x) = self.runs.get(at..at + l) {
                d.copy_from_slice(x);
            }
        }
        PaletteMatrix(rec)
    }
}

/// Whether a whole `lanes × lanes` block stored at `dst[0..]` with rows `stride` apart fits
/// in `dst.len()` floats: every row of it stored, each in full (the register backends then
/// store the rows without a check per row).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn whole_block_fits(len: usize, stride: usize, rows: usize, cols: usize, lanes: usize) -> bool {
    rows == lanes
        && cols == lanes
        && stride
            .checked_mul(lanes - 1)
            .and_then(|o| o.checked_add(lanes))
            .is_some_and(|end| end <= len)
}

/// Rows `j < rows` of a transposed block (`block`, one vector per row) stored to `dst`: lanes
/// `0..cols` of row `j` at `dst[j · stride..]`, where they fit ([`Simd::transpose_block_to`]).
#[inline(always)]
fn store_block_rows<S: Simd>(
    s: S,
    block: impl IntoIterator<Item = S::V>,
    dst: &mut [f32],
    stride: usize,
    rows: usize,
    cols: usize,
) {
    for (j, v) in block.into_iter().enumerate().take(rows.min(S::LANES)) {
        let at = j * stride;
        // `store` writes only what `d` holds: `cols` lanes, or fewer at the end of `dst`.
        if let Some(d) = dst.get_mut(at..at.saturating_add(cols.min(S::LANES))) {
            s.store(v, d);
        }
    }
}

/// A computation generic over the backend, run by [`Simd::vectorize`].
pub(crate) trait WithSimd {
    /// What it returns.
    type Output;
    /// Runs on backend `s`. Implementations are `#[inline(always)]` so that the kernel body
    /// is compiled inside the backend's `#[target_feature]` function.
    fn with_simd<S: Simd>(self, s: S) -> Self::Output;
}

/// Runs `f` over `n` elements: the inputs are `I` component streams, the outputs `O`. Whole
/// chunks of `LANES` go through full loads and stores; the last partial chunk through a
/// zero-padded load and a store of just its lanes, so an element's result never depends on
/// its position. `n` is the shortest of all the streams, so no access is out of bounds even
/// if the caller passes uneven lengths (public entry points reject those first).
#[inline(always)]
pub(crate) fn map<S: Simd, const I: usize, const O: usize>(
    s: S,
    inputs: [&[f32]; I],
    mut outputs: [&mut [f32]; O],
    f: impl Fn([S::V; I]) -> [S::V; O],
) {
    let n = shortest(&inputs, &outputs);
    let lanes = S::LANES;
    let mut i = 0;
    // Plain loops rather than closures: a closure body is compiled without the backend's
    // target features, and its intrinsics would then not be inlined.
    while i + lanes <= n {
        // A fresh array each time: one kept across the loop and the tail stayed in memory,
        // every load stored to the stack (SSE2 `transform_points_mat4`: 19 stores per chunk).
        let mut v = [s.splat(0.0); I];
        for (v, x) in v.iter_mut().zip(inputs.iter()) {
            // SAFETY: `i + lanes <= n` and every stream holds at least `n` values.
            *v = s.load(unsafe { x.get_unchecked(i..i + lanes) });
        }
        let r = f(v);
        for (o, r) in outputs.iter_mut().zip(r) {
            // SAFETY: as above, for the output streams.
            s.store(r, unsafe { o.get_unchecked_mut(i..i + lanes) });
        }
        i += lanes;
    }
    if i < n {
        let mut v = [s.splat(0.0); I];
        for (v, x) in v.iter_mut().zip(inputs.iter()) {
            // SAFETY: `i < n`, and every stream holds at least `n` values.
            *v = s.load_partial(unsafe { x.get_unchecked(i..n) });
        }
        let r = f(v);
        for (o, r) in outputs.iter_mut().zip(r) {
            // SAFETY: as above, for the output streams.
            s.store_partial(r, unsafe { o.get_unchecked_mut(i..n) });
        }
    }
}

/// Like [`map`], with one more output per element: a flag from the kernel's mask (for
/// example "at gimbal lock"), written to `flags`.
#[inline(always)]
pub(crate) fn map_flagged<S: Simd, const I: usize, const O: usize>(
    s: S,
    inputs: [&[f32]; I],
    mut outputs: [&mut [f32]; O],
    flags: &mut [bool],
    f: impl Fn([S::V; I]) -> ([S::V; O], <S::V as Vector>::Mask),
) {
    let n = shortest(&inputs, &outputs).min(flags.len());
    let lanes = S::LANES;
    let mut i = 0;
    while i < n {
        let end = if i + lanes <= n { i + lanes } else { n };
        // A fresh array each time, as in `map`.
        let mut v = [s.splat(0.0); I];
        for (v, x) in v.iter_mut().zip(inputs.iter()) {
            // SAFETY: `i < end <= n`, and every stream holds at least `n` values.
            let x = unsafe { x.get_unchecked(i..end) };
            *v = if end - i == lanes { s.load(x) } else { s.load_partial(x) };
        }
        let (r, m) = f(v);
        for (o, r) in outputs.iter_mut().zip(r) {
            // SAFETY: as above, for the output streams.
            let o = unsafe { o.get_unchecked_mut(i..end) };
            if end - i == lanes { s.store(r, o) } else { s.store_partial(r, o) }
        }
        let bits = m.to_bits();
        // SAFETY: `flags` holds at least `n` values.
        for (k, f) in unsafe { flags.get_unchecked_mut(i..end) }.iter_mut().enumerate() {
            *f = bits >> k & 1 != 0;
        }
        i = end;
    }
}

/// `I` equally long rows of `f32` read a chunk at a time: their common length is found once,
/// so a chunk costs one comparison instead of a range check per row.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rows<'a, const I: usize> {
    rows: [&'a [f32]; I],
    len: usize,
}

impl<'a, const I: usize> Rows<'a, I> {
    /// The rows, read up to the shortest one's length.
    #[inline(always)]
    pub(crate) fn new(rows: [&'a [f32]; I]) -> Self {
        let len = rows.iter().map(|r| r.len()).min().unwrap_or(0);
        Rows { rows, len }
    }

    /// Values `j..j + len` of every row (`len ≤ LANES`: whole vectors, or zero-padded
    /// partial loads when shorter), or zeros where the range is not inside the rows.
    ///
    /// The vectors are not zero-filled first: with 20 rows that compiled to a `memset` of the
    /// whole array (640 bytes with AVX2) per chunk before the loads overwrote it.
    #[inline(always)]
    pub(crate) fn load<S: Simd>(&self, s: S, j: usize, len: usize) -> [S::V; I] {
        let len = len.min(S::LANES);
        if j > self.len || self.len - j < len {
            return [s.splat(0.0); I];
        }
        let mut v = [const { MaybeUninit::<S::V>::uninit() }; I];
        for (v, x) in v.iter_mut().zip(&self.rows) {
            // SAFETY: `j + len <= self.len`, and every row holds at least `self.len` values.
            let x = unsafe { x.get_unchecked(j..j + len) };
            v.write(if len == S::LANES { s.load(x) } else { s.load_partial(x) });
        }
        // SAFETY: the loop wrote all `I` entries (`v` and `self.rows` both have `I`), and
        // `MaybeUninit<T>` has the layout of `T`.
        unsafe { core::mem::transmute_copy(&v) }
    }
}

/// Two keys' rows of one clip channel of `C` components: key `k`'s component `i` is the row
/// of `len` floats at `keys[k][i · stride..]`. Each key's block is sliced once when built, so
/// a chunk's loads cost one comparison, and the value is small (two slices and two numbers,
/// where `C` slices per key made a sampled layer a few hundred bytes to build and copy).
#[derive(Clone, Copy, Debug)]
pub(crate) struct KeyRows<'a, const C: usize> {
    keys: [&'a [f32]; 2],
    stride: usize,
    len: usize,
}

impl<'a, const C: usize> KeyRows<'a, C> {
    /// The rows of the keys whose first component starts at `starts[0]` and `starts[1]` of
    /// `values`, `stride` floats from one component to the next, `len` values each; `None`
    /// if any of them is not inside `values`.
    #[inline(always)]
    pub(crate) fn new(
        values: &'a [f32],
        starts: [usize; 2],
        stride: usize,
        len: usize,
    ) -> Option<Self> {
        let span = (C.checked_sub(1)?).checked_mul(stride)?.checked_add(len)?;
        let key = |start: usize| values.get(start..start.checked_add(span)?);
        Some(KeyRows { keys: [key(starts[0])?, key(starts[1])?], stride, len })
    }

    /// Values `j..j + len` of every row of both keys (`len ≤ LANES`: whole vectors, or
    /// zero-padded partial loads when shorter), or zeros where the range is not inside the rows.
    #[inline(always)]
    pub(crate) fn load<S: Simd>(&self, s: S, j: usize, len: usize) -> [[S::V; C]; 2] {
        let len = len.min(S::LANES);
        if j > self.len || self.len - j < len {
            return [[s.splat(0.0); C]; 2];
        }
        let mut v = [const { [const { MaybeUninit::<S::V>::uninit() }; C] }; 2];
        for (v, key) in v.iter_mut().zip(&self.keys) {
            for (i, v) in v.iter_mut().enumerate() {
                let at = i * self.stride + j;
                // SAFETY: `i ≤ C − 1` and `j + len ≤ self.len`, so `at + len ≤ (C − 1) · stride
                // + self.len`, the length of each key's block (`new` sliced it so).
                let x = unsafe { key.get_unchecked(at..at + len) };
                v.write(if len == S::LANES { s.load(x) } else { s.load_partial(x) });
            }
        }
        // SAFETY: the loops wrote all `2 × C` entries, and `MaybeUninit<T>` has the layout
        // of `T`.
        unsafe { core::mem::transmute_copy(&v) }
    }
}

/// `I` equally long output rows of `f32` written a chunk at a time, [`Rows`]' counterpart:
/// one comparison per chunk instead of a range check (and its branches) per row.
#[derive(Debug)]
pub(crate) struct RowsMut<'a, const I: usize> {
    rows: [&'a mut [f32]; I],
    len: usize,
}

impl<'a, const I: usize> RowsMut<'a, I> {
    /// The rows, written up to the shortest one's length.
    #[inline(always)]
    pub(crate) fn new(rows: [&'a mut [f32]; I]) -> Self {
        let len = rows.iter().map(|r| r.len()).min().unwrap_or(0);
        RowsMut { rows, len }
    }

    /// Row `k`, up to the rows' common length.
    #[inline(always)]
    pub(crate) fn row_mut(&mut self, k: usize) -> Option<&mut [f32]> {
        let len = self.len;
        self.rows.get_mut(k).and_then(|r| r.get_mut(..len))
    }

    /// Writes `v` to values `j..j + len` of every row (`len ≤ LANES`: whole vectors, or
    /// the first `len` lanes when shorter); nothing where the range is not inside the rows.
    #[inline(always)]
    pub(crate) fn store<S: Simd>(&mut self, s: S, j: usize, len: usize, v: [S::V; I]) {
        let len = len.min(S::LANES);
        if j > self.len || self.len - j < len {
            return;
        }
        for (v, x) in v.into_iter().zip(self.rows.iter_mut()) {
            // SAFETY: `j + len <= self.len`, and every row holds at least `self.len` values.
            let x = unsafe { x.get_unchecked_mut(j..j + len) };
            if len == S::LANES { s.store(v, x) } else { s.store_partial(v, x) }
        }
    }
}

/// The length of the shortest stream (0 for no streams).
#[inline(always)]
fn shortest<const I: usize, const O: usize>(
    inputs: &[&[f32]; I],
    outputs: &[&mut [f32]; O],
) -> usize {
    let a = inputs.iter().map(|x| x.len()).min();
    let b = outputs.iter().map(|x| x.len()).min();
    match (a, b) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) => a,
        (None, Some(b)) => b,
        (None, None) => 0,
    }
}
