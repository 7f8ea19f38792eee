//! Sampling a [`Clip`] at a time: the local pose of every joint, for one character
//! ([`SamplingJob`], SIMD over joints) or a crowd of characters at their own times
//! ([`CrowdSamplingJob`], written joint-major for
//! [`CrowdLocalToModelJob`](super::CrowdLocalToModelJob)).
//!
//! A sample is one binary search over the clip's key times (scalar, once per character),
//! then the interpolation formulas of the [clip module](super::clip) over the contiguous rows
//! of the two keys around the time, whole vectors of joints at once: no gathers.

use super::clip::{ChannelKind, Clip, Interpolation, Interpolations};
use super::for_chunks;
use crate::dispatch::Kernel;
use crate::kernels::algebra::quat_normalize;
use crate::kernels::interpolate::{Interpolation as Interpolate, Nlerp, SlerpFast, SlerpUnit};
use crate::lanes::{KeyRows, MAX_LANES, Precision, RowsMut, Simd, Vector};
use crate::soa::{TrsMut, components, components_mut, expect_len};
use crate::{Error, Kernels};

/// How LINEAR rotation keys are interpolated. glTF specifies slerp; the others trade exactness
/// for speed (for keys close together, as in sampled motion, they differ little).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LinearRotation {
    /// Exact slerp along the shortest path ([`Kernels::quat_slerp`]'s formula and bound,
    /// ≤ 2e-6 against the f64 reference): what glTF specifies, and the default.
    #[default]
    Slerp,
    /// The fast polynomial slerp ([`Kernels::quat_slerp_fast`]'s formula, ≤ 5e-6 against the
    /// exact slerp).
    SlerpFast,
    /// Normalised lerp along the shortest path ([`Kernels::quat_nlerp`]'s formula): the same
    /// path as slerp, not at constant speed between keys (up to 0.5e-2 rad off for keys 45°
    /// apart, 1e-4 for 10°).
    Nlerp,
}

/// What happens to a time outside the clip's key range `[start, end]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// Clamped: before the first key gives the first key, after the last the last.
    #[default]
    Clamp,
    /// Looping: the time is wrapped into `[start, end)` (`start + (t − start) mod (end −
    /// start)`, computed in f64), so `end` itself gives the first key. A clip of one key
    /// always gives it.
    Loop,
}

/// Where a time falls on a clip's time axis, and the interpolation weights there (scalars,
/// computed once per sample, the same on every backend).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Segment {
    /// The key at or before the time, and the next one (the same key at or outside the ends
    /// of the key range).
    k0: usize,
    k1: usize,
    /// The key STEP gives (`k0`).
    step: usize,
    /// The fraction `s ∈ [0, 1]` of the way from `k0` to `k1`.
    s: f32,
    /// The key interval `t₁ − t₀` (0 at or outside the ends), for [`hermite`](Self::hermite).
    d: f32,
}

impl Segment {
    /// Locates `time` (not NaN; finite when looping) on `times` (non-empty, increasing).
    #[inline(always)]
    pub(crate) fn locate(times: &[f32], time: f32, wrap: Wrap) -> Segment {
        let n = times.len();
        let first = times.first().copied().unwrap_or(0.0);
        let last = times.last().copied().unwrap_or(0.0);
        let t = match wrap {
            Wrap::Clamp => time,
            Wrap::Loop => wrap_time(time, first, last),
        };
        if n < 2 || t <= first {
            return Segment { k0: 0, k1: 0, step: 0, s: 0.0, d: 0.0 };
        }
        if t >= last {
            // The last key itself (as a segment from it to itself), so that every formula gives
            // it exactly: slerp at the end of a segment would give its shortest-path sign.
            return Segment { k0: n - 1, k1: n - 1, step: n - 1, s: 0.0, d: 0.0 };
        }
        // first < t < last, so 1 ≤ i ≤ n − 1.
        let i = key_after(times, t, first, last);
        let (t0, t1) =
            (times.get(i - 1).copied().unwrap_or(first), times.get(i).copied().unwrap_or(last));
        let d = t1 - t0;
        // In [0, 1]: `t − t0 ≥ 0`, and an overflow to ∞/∞ = NaN is taken to 1 by `min`
        // (sampling relies on it: `SlerpUnit`).
        let s = ((t - t0) / d).min(1.0);
        Segment { k0: i - 1, k1: i, step: i - 1, s, d }
    }

    /// Hermite weights `[2s³ − 3s² + 1, d(s³ − 2s² + s), −2s³ + 3s², d(s³ − s²)]` of `vₖ`,
    /// `bₖ`, `vₖ₊₁`, `aₖ₊₁`: `[1, 0, 0, 0]` at or outside the ends (`s = d = 0`). Computed
    /// where CUBICSPLINE needs them, not by every key search (a crowd frame makes one per
    /// character and layer, nearly always for LINEAR clips).
    #[inline(always)]
    fn hermite(&self) -> [f32; 4] {
        let (s, d) = (self.s, self.d);
        let (s2, s3) = (s * s, s * s * s);
        [2.0 * s3 - 3.0 * s2 + 1.0, d * (s3 - 2.0 * s2 + s), -2.0 * s3 + 3.0 * s2, d * (s3 - s2)]
    }

    /// The fraction `s ∈ [0, 1]` of the way from the earlier key to the next.
    pub(crate) fn fraction(&self) -> f32 {
        self.s
    }
}

/// The first key after `t` (`times.partition_point(|x| *x <= t)`), for `first < t < last`
/// and `times` increasing, `n ≥ 2`: in `1..n`. First a guess from the mean key spacing,
/// taken if the keys around it bracket `t` (so the result is the search's, whatever the
/// spacing): at once for evenly spaced keys, the common case of sampled motion, where the
/// binary search was a tenth of a crowd frame. Otherwise the binary search.
#[inline]
fn key_after(times: &[f32], t: f32, first: f32, last: f32) -> usize {
    let n = times.len();
    let steps = (n - 1) as f32;
    // The segment `guess..guess + 1` if the keys are evenly spaced (a float-to-int cast
    // saturates; NaN gives 0).
    let guess = ((t - first) / (last - first) * steps) as usize;
    let i = guess.saturating_add(1).clamp(1, n - 1);
    // Try the guess's segment, then the ones either side of it.
    for i in [i, i + 1, i - 1] {
        if let (Some(a), Some(b)) = (times.get(i.wrapping_sub(1)), times.get(i))
            && *a <= t
            && t < *b
        {
            return i;
        }
    }
    times.partition_point(|x| *x <= t).clamp(1, n - 1)
}

/// `time` wrapped into `[first, last)`.
fn wrap_time(time: f32, first: f32, last: f32) -> f32 {
    let d = f64::from(last) - f64::from(first);
    // Written so that NaN takes the early return too.
    if d.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
        return first;
    }
    let u = f64::from(time) - f64::from(first);
    let r = u - d * floor(u / d);
    let w = (f64::from(first) + r) as f32;
    let below = w.partial_cmp(&first).is_none_or(|o| o == core::cmp::Ordering::Less);
    if w >= last || below { first } else { w }
}

/// `⌊x⌋`, exactly as `libm::floor` gives it, without its call where `x` converts to `i64`
/// exactly (|x| < 2⁵², every wrapped time but the most extreme): a looping crowd frame
/// searches keys once per character and layer, and the call sat in each search's chain.
#[inline(always)]
fn floor(x: f64) -> f64 {
    const EXACT: f64 = 4_503_599_627_370_496.0; // 2⁵²
    if x.abs() < EXACT {
        // Truncated toward zero, then one lower for a negative non-integer (−0.5 gives −1).
        // −0.0 gives 0.0 where `libm::floor` gives −0.0, which only `u = −0.0` reaches (then
        // `first` is +0.0): the wrapped time is +0.0 either way.
        let i = x as i64 as f64;
        if i > x { i - 1.0 } else { i }
    } else {
        libm::floor(x)
    }
}

/// `Ok` unless `time` cannot be sampled.
pub(super) fn check_time(time: f32, wrap: Wrap) -> Result<(), Error> {
    if time.is_nan() {
        return Err(Error::InvalidArgument { what: "sampling time is NaN" });
    }
    if wrap == Wrap::Loop && !time.is_finite() {
        return Err(Error::InvalidArgument { what: "a looping sampling time must be finite" });
    }
    Ok(())
}

/// Samples every joint of a clip at one time into a local pose.
///
/// See the [clip module](super::clip) for the formulas; [`rotation`](Self::rotation) picks
/// the LINEAR rotation formula and [`wrap`](Self::wrap) what happens outside the key range.
/// Numeric behaviour: keys are used as stored (rotations are not normalised, except after a
/// CUBICSPLINE segment, as glTF specifies); at a key time the result is exactly that key
/// (slerp: up to the sign the shortest path gives it, as a rotation the same); NaN in a key
/// reaches the joints and components that use it.
///
/// Error bound against the f64 reference of the same formulas: translation and scale
/// (lerp, Hermite) ≤ 2 ulp of the largest term; rotation slerp ≤ 2e-6 absolute per
/// component on unit keys, slerp-fast ≤ 5e-6, nlerp ≤ 1e-6, cubic ≤ 1e-6 relative to the
/// Hermite terms.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `output` does not have one element per joint of the clip;
/// - [`Error::InvalidArgument`] if `time` is NaN, or not finite with [`Wrap::Loop`].
#[derive(Debug)]
pub struct SamplingJob<'a> {
    /// The clip.
    pub clip: Clip<'a>,
    /// The time, in the clip's time units (seconds for glTF).
    pub time: f32,
    /// Clamping or looping.
    pub wrap: Wrap,
    /// The LINEAR rotation formula.
    pub rotation: LinearRotation,
    /// The local pose, one element per joint.
    pub output: TrsMut<'a>,
}

impl<'a> SamplingJob<'a> {
    /// A clamped, slerping job.
    pub fn new(clip: Clip<'a>, time: f32, output: TrsMut<'a>) -> Self {
        SamplingJob { clip, time, wrap: Wrap::Clamp, rotation: LinearRotation::Slerp, output }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        expect_len("output", self.clip.joints(), self.output.len())?;
        check_time(self.time, self.wrap)
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        let segment = Segment::locate(self.clip.times(), self.time, self.wrap);
        kernels.run(Single {
            clip: self.clip,
            segment,
            rotation: self.rotation,
            out: self.output.c,
        });
        Ok(())
    }
}

/// Samples a crowd of characters playing one clip, each at its own time, into a joint-major
/// crowd pose: element `j · characters + c` of `output` is joint `j` of character `c`
/// (`characters = times.len()`), the layout
/// [`CrowdLocalToModelJob`](super::CrowdLocalToModelJob) takes.
///
/// Each character's result is bit for bit what [`SamplingJob`] gives for it. Characters are
/// sampled a vector's worth at a time, SIMD over joints, into a small tile in cache (16
/// joints × 16 characters with AVX-512), which is then transposed into the output in
/// registers (SSE2, AVX2, AVX-512) or lane by lane (NEON, simd128).
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `output` does not hold `clip.joints() · times.len()`
///   elements;
/// - [`Error::InvalidArgument`] if a time is NaN, or not finite with [`Wrap::Loop`], or if
///   joints × characters overflows.
#[derive(Debug)]
pub struct CrowdSamplingJob<'a> {
    /// The clip every character plays.
    pub clip: Clip<'a>,
    /// One time per character.
    pub times: &'a [f32],
    /// Clamping or looping.
    pub wrap: Wrap,
    /// The LINEAR rotation formula.
    pub rotation: LinearRotation,
    /// The crowd's local poses, joint-major.
    pub output: TrsMut<'a>,
}

impl<'a> CrowdSamplingJob<'a> {
    /// A clamped, slerping job.
    pub fn new(clip: Clip<'a>, times: &'a [f32], output: TrsMut<'a>) -> Self {
        CrowdSamplingJob { clip, times, wrap: Wrap::Clamp, rotation: LinearRotation::Slerp, output }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self
            .clip
            .joints()
            .checked_mul(self.times.len())
            .ok_or(Error::InvalidArgument { what: "joints × characters overflows" })?;
        expect_len("output", n, self.output.len())?;
        for t in self.times {
            check_time(*t, self.wrap)?;
        }
        Ok(())
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        kernels.run(Crowd {
            clip: self.clip,
            times: self.times,
            wrap: self.wrap,
            rotation: self.rotation,
            out: self.output.c,
        });
        Ok(())
    }
}

struct Single<'a> {
    clip: Clip<'a>,
    segment: Segment,
    rotation: LinearRotation,
    out: [&'a mut [f32]; 10],
}

impl Kernel for Single<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let Single { clip, segment, rotation, out } = self;
        let n = clip.joints();
        // Rotations, then translations and scales, as two loops writing their own rows:
        // one loop over all ten components kept most of them on the stack.
        let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = out;
        let mut out_rotation = RowsMut::new([rx, ry, rz, rw]);
        let mut out_linear = RowsMut::new([tx, ty, tz, sx, sy, sz]);
        let seg = &segment;
        if let Some(rows) = linear_rows(&clip, seg) {
            let rot = &rows.rotation;
            let t = seg.s;
            match rotation {
                LinearRotation::Slerp => {
                    rotations::<S, P, SlerpUnit>(s, n, rot, t, &mut out_rotation)
                }
                LinearRotation::SlerpFast => {
                    rotations::<S, P, SlerpFast>(s, n, rot, t, &mut out_rotation)
                }
                LinearRotation::Nlerp => rotations::<S, P, Nlerp>(s, n, rot, t, &mut out_rotation),
            }
            for_chunks::<S>(n, |j, len| {
                out_linear.store(s, j, len, linear_lerp::<S, P>(s, &rows, t, j, len));
            });
        } else {
            for_chunks::<S>(n, |j, len| {
                let q = sample_rotation::<S, P>(s, &clip, seg, rotation, j, len);
                out_rotation.store(s, j, len, q);
            });
            for_chunks::<S>(n, |j, len| {
                let [tx, ty, tz] =
                    sample_vec3::<S, P>(s, &clip, ChannelKind::Translation, seg, j, len);
                let [sx, sy, sz] = sample_vec3::<S, P>(s, &clip, ChannelKind::Scale, seg, j, len);
                out_linear.store(s, j, len, [tx, ty, tz, sx, sy, sz]);
            });
        }
    }
}

/// Joints `0..n`: the rotations of [`linear_rotation`] by the formula `R`, into `out`.
#[inline(always)]
fn rotations<S: Simd, P: Precision, R: Interpolate>(
    s: S,
    n: usize,
    rows: &KeyRows<'_, 4>,
    t: f32,
    out: &mut RowsMut<'_, 4>,
) {
    let u = R::prepare(t);
    for_chunks::<S>(n, |j, len| {
        out.store(s, j, len, linear_rotation::<S, P, R>(s, rows, &u, j, len));
    });
}

struct Crowd<'a> {
    clip: Clip<'a>,
    times: &'a [f32],
    wrap: Wrap,
    rotation: LinearRotation,
    out: [&'a mut [f32]; 10],
}

/// Floats in a crowd tile (this job's, and the crowd frame's transposed blend): 10
/// components × 16 joints × 16 characters at most.
pub(super) const TILE: usize = 10 * MAX_LANES * MAX_LANES;

impl Kernel for Crowd<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        match self.rotation {
            LinearRotation::Slerp => self.run_with::<S, P, SlerpUnit>(s),
            LinearRotation::SlerpFast => self.run_with::<S, P, SlerpFast>(s),
            LinearRotation::Nlerp => self.run_with::<S, P, Nlerp>(s),
        }
    }
}

impl Crowd<'_> {
    /// The job, `R` the formula of LINEAR rotations (`self.rotation`'s).
    #[inline(always)]
    fn run_with<S: Simd, P: Precision, R: Interpolate>(self, s: S) {
        let Crowd { clip, times, wrap, rotation, out } = self;
        let lanes = S::LANES;
        let (joints, chars) = (clip.joints(), times.len());
        let mut out = RowsMut::new(out);
        // Tile layout: one `lanes × lanes` block per component, row `ch` (a character) holding
        // that component for the tile's joints; its transpose (`columns`) has one row per
        // joint, the characters side by side, as the joint-major output wants them.
        let block = lanes * lanes;
        let mut tile = [0.0f32; TILE];
        let mut columns = [0.0f32; TILE];
        let mut segments = [Segment::default(); MAX_LANES];
        let mut linear = [None; MAX_LANES];
        let mut uniforms = [R::prepare(0.0); MAX_LANES];
        let mut c0 = 0;
        while c0 < chars {
            let nc = if chars - c0 < lanes { chars - c0 } else { lanes };
            let chunk = times.get(c0..c0 + nc).unwrap_or_default();
            let slots = segments.iter_mut().zip(linear.iter_mut()).zip(uniforms.iter_mut());
            for (((seg, rows), u), t) in slots.zip(chunk) {
                *seg = Segment::locate(clip.times(), *t, wrap);
                *rows = linear_rows(&clip, seg);
                *u = R::prepare(seg.s);
            }
            let mut j0 = 0;
            while j0 < joints {
                let nj = if joints - j0 < lanes { joints - j0 } else { lanes };
                let mut rows_of = RowsMut::new(components_mut(&mut tile, block, block));
                let slots = segments.iter().zip(&linear).zip(&uniforms);
                for (ch, ((seg, rows), u)) in slots.enumerate().take(nc) {
                    let r = match rows {
                        Some(rows) => {
                            let rot = &rows.rotation;
                            let [q0, q1, q2, q3] = linear_rotation::<S, P, R>(s, rot, u, j0, nj);
                            let [t0, t1, t2, s0, s1, s2] =
                                linear_lerp::<S, P>(s, rows, seg.s, j0, nj);
                            [t0, t1, t2, q0, q1, q2, q3, s0, s1, s2]
                        }
                        None => sample_chunk::<S, P>(s, &clip, seg, rotation, j0, nj),
                    };
                    rows_of.store(s, ch * lanes, lanes, r);
                }
                // Rows `ch ≥ nc` of a block hold an earlier chunk's characters (or zeros):
                // they land in lanes that are not stored.
                let blocks = components(&tile, block, block);
                store_transposed(s, blocks, &mut columns, &mut out, j0 * chars + c0, chars, nj, nc);
                j0 += nj;
            }
            c0 += nc;
        }
    }
}

/// The crowd jobs' tile turned joint-major: each of the ten `LANES × LANES` blocks (from the
/// start of `blocks[k]`; row `ch` a character, column a joint) transposed, and joint
/// `jj < nj`'s first `nc` characters stored at `at + jj · stride` of `out` (straight from
/// registers on SSE2, AVX2 and AVX-512; through `columns` elsewhere).
/// Block rows past `nc` and columns past `nj` may hold anything: they land in lanes that are
/// not stored.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn store_transposed<S: Simd>(
    s: S,
    blocks: [&[f32]; 10],
    columns: &mut [f32; TILE],
    out: &mut RowsMut<'_, 10>,
    at: usize,
    stride: usize,
    nj: usize,
    nc: usize,
) {
    let block = S::LANES * S::LANES;
    for (k, (rows, tile)) in blocks.iter().zip(columns.chunks_exact_mut(block)).enumerate() {
        if let Some(dst) = out.row_mut(k).and_then(|r| r.get_mut(at..)) {
            s.transpose_block_to(rows, tile, dst, stride, nj, nc);
        }
    }
}

/// The rows of keys `seg.k0` and `seg.k1` when every channel of the clip is LINEAR (the
/// common case, and that of sampled motion), otherwise `None`: per channel, both keys'
/// component rows, read by separate loops (rotations, then translations and scales).
///
/// Found once per sample, they make a chunk's loads cost one range check, not one each.
#[inline(always)]
pub(super) fn linear_rows<'a>(clip: &Clip<'a>, seg: &Segment) -> Option<LinearRows<'a>> {
    let kinds = [ChannelKind::Translation, ChannelKind::Rotation, ChannelKind::Scale];
    if kinds.iter().any(|k| clip.modes(*k) != LINEAR) {
        return None;
    }
    let (n, stride) = (clip.joints(), clip.stride());
    #[inline(always)]
    fn keys<'a, const C: usize>(
        clip: &Clip<'a>,
        kind: ChannelKind,
        seg: &Segment,
        stride: usize,
        n: usize,
    ) -> Option<KeyRows<'a, C>> {
        // Key `k`'s first component row starts `k · C · stride` floats in.
        let start = |k: usize| k.checked_mul(C)?.checked_mul(stride);
        let starts = [start(seg.k0)?, start(seg.k1)?];
        KeyRows::new(clip.channel(kind).values, starts, stride, n)
    }
    Some(LinearRows {
        rotation: keys(clip, ChannelKind::Rotation, seg, stride, n)?,
        translation: keys(clip, ChannelKind::Translation, seg, stride, n)?,
        scale: keys(clip, ChannelKind::Scale, seg, stride, n)?,
    })
}

/// [`linear_rows`]' result.
#[derive(Clone, Copy)]
pub(super) struct LinearRows<'a> {
    pub(super) rotation: KeyRows<'a, 4>,
    translation: KeyRows<'a, 3>,
    scale: KeyRows<'a, 3>,
}

/// The rotations of joints `j..j + len` from [`linear_rows`]' rotation rows, by the formula `R`
/// with the terms `u` of the segment's fraction (`R::prepare`, once per sample).
#[inline(always)]
pub(super) fn linear_rotation<S: Simd, P: Precision, R: Interpolate>(
    s: S,
    rows: &KeyRows<'_, 4>,
    u: &R::Uniform,
    j: usize,
    len: usize,
) -> [S::V; 4] {
    let [a, b] = rows.load(s, j, len);
    R::eval_uniform::<S::V, P>(a, b, u)
}

/// The translations and scales (`tx ty tz sx sy sz`) of joints `j..j + len` from
/// [`linear_rows`]' rows.
#[inline(always)]
pub(super) fn linear_lerp<S: Simd, P: Precision>(
    s: S,
    rows: &LinearRows<'_>,
    t: f32,
    j: usize,
    len: usize,
) -> [S::V; 6] {
    let [[a0, a1, a2], [b0, b1, b2]] = rows.translation.load(s, j, len);
    let [[a3, a4, a5], [b3, b4, b5]] = rows.scale.load(s, j, len);
    let t = s.splat(t);
    let u = s.splat(1.0) - t;
    [
        P::mul_add(a0, u, b0 * t),
        P::mul_add(a1, u, b1 * t),
        P::mul_add(a2, u, b2 * t),
        P::mul_add(a3, u, b3 * t),
        P::mul_add(a4, u, b4 * t),
        P::mul_add(a5, u, b5 * t),
    ]
}

/// Joints `j..j + len` (`len ≤ LANES`) of the clip at `seg`: `[tx, ty, tz, rx, ry, rz, rw,
/// sx, sy, sz]`.
#[inline(always)]
fn sample_chunk<S: Simd, P: Precision>(
    s: S,
    clip: &Clip<'_>,
    seg: &Segment,
    rotation: LinearRotation,
    j: usize,
    len: usize,
) -> [S::V; 10] {
    let [tx, ty, tz] = sample_vec3::<S, P>(s, clip, ChannelKind::Translation, seg, j, len);
    let [rx, ry, rz, rw] = sample_rotation::<S, P>(s, clip, seg, rotation, j, len);
    let [sx, sy, sz] = sample_vec3::<S, P>(s, clip, ChannelKind::Scale, seg, j, len);
    [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz]
}

const STEP: u8 = Interpolation::Step.bit();
const LINEAR: u8 = Interpolation::Linear.bit();
const CUBIC: u8 = Interpolation::CubicSpline.bit();

/// Key `k`'s `C` component rows (`stride` floats apart) for joints `j..j + len`.
#[inline(always)]
fn key<S: Simd, const C: usize>(
    s: S,
    data: &[f32],
    stride: usize,
    k: usize,
    j: usize,
    len: usize,
) -> [S::V; C] {
    let mut v = [s.splat(0.0); C];
    for (c, v) in v.iter_mut().enumerate() {
        let start = (k * C + c) * stride + j;
        let x = data.get(start..start + len).unwrap_or_default();
        *v = if len == S::LANES { s.load(x) } else { s.load_partial(x) };
    }
    v
}

/// Lanes whose joint is STEP, and lanes whose joint is CUBICSPLINE (per-joint modes only).
#[inline(always)]
fn joint_masks<S: Simd>(
    s: S,
    modes: Interpolations<'_>,
    j: usize,
    len: usize,
) -> (<S::V as Vector>::Mask, <S::V as Vector>::Mask) {
    let mut buf = [0.0f32; MAX_LANES];
    match modes {
        Interpolations::All(m) => buf = [f32::from(m as u8); MAX_LANES],
        Interpolations::PerJoint(m) => {
            for (b, m) in buf.iter_mut().zip(m.get(j..j + len).unwrap_or_default()) {
                *b = f32::from(*m as u8);
            }
        }
    }
    let v = s.load(&buf);
    (
        v.eq(s.splat(Interpolation::Step as u8 as f32)),
        v.eq(s.splat(Interpolation::CubicSpline as u8 as f32)),
    )
}

/// The cubic Hermite combination `h₀·v₀ + h₁·b₀ + h₂·v₁ + h₃·a₁` (weights from the segment).
#[inline(always)]
fn hermite<S: Simd, P: Precision, const C: usize>(
    s: S,
    h: [f32; 4],
    v0: [S::V; C],
    b0: [S::V; C],
    v1: [S::V; C],
    a1: [S::V; C],
) -> [S::V; C] {
    let [h0, h1, h2, h3] = [s.splat(h[0]), s.splat(h[1]), s.splat(h[2]), s.splat(h[3])];
    let mut out = v0;
    for ((((o, v0), b0), v1), a1) in out.iter_mut().zip(v0).zip(b0).zip(v1).zip(a1) {
        *o = P::mul_add(h3, a1, P::mul_add(h2, v1, P::mul_add(h1, b0, h0 * v0)));
    }
    out
}

/// The CUBICSPLINE value of a channel for joints `j..j + len`.
#[inline(always)]
fn cubic<S: Simd, P: Precision, const C: usize>(
    s: S,
    clip: &Clip<'_>,
    kind: ChannelKind,
    seg: &Segment,
    j: usize,
    len: usize,
) -> [S::V; C] {
    let ch = clip.channel(kind);
    let stride = clip.stride();
    let v0 = key::<S, C>(s, ch.values, stride, seg.k0, j, len);
    let b0 = key::<S, C>(s, ch.out_tangents, stride, seg.k0, j, len);
    let v1 = key::<S, C>(s, ch.values, stride, seg.k1, j, len);
    let a1 = key::<S, C>(s, ch.in_tangents, stride, seg.k1, j, len);
    hermite::<S, P, C>(s, seg.hermite(), v0, b0, v1, a1)
}

/// Translation or scale for joints `j..j + len`.
#[inline(always)]
pub(super) fn sample_vec3<S: Simd, P: Precision>(
    s: S,
    clip: &Clip<'_>,
    kind: ChannelKind,
    seg: &Segment,
    j: usize,
    len: usize,
) -> [S::V; 3] {
    let ch = clip.channel(kind);
    let modes = clip.modes(kind);
    let stride = clip.stride();
    if modes == STEP {
        return key::<S, 3>(s, ch.values, stride, seg.step, j, len);
    }
    let mut out = [s.splat(0.0); 3];
    if modes & LINEAR != 0 {
        let a = key::<S, 3>(s, ch.values, stride, seg.k0, j, len);
        let b = key::<S, 3>(s, ch.values, stride, seg.k1, j, len);
        let t = s.splat(seg.s);
        let u = s.splat(1.0) - t;
        for ((o, a), b) in out.iter_mut().zip(a).zip(b) {
            *o = P::mul_add(a, u, b * t);
        }
    }
    if modes == LINEAR {
        return out;
    }
    if modes == CUBIC {
        return cubic::<S, P, 3>(s, clip, kind, seg, j, len);
    }
    let (is_step, is_cubic) = joint_masks(s, ch.interpolation, j, len);
    if modes & CUBIC != 0 {
        let h = cubic::<S, P, 3>(s, clip, kind, seg, j, len);
        for (o, h) in out.iter_mut().zip(h) {
            *o = S::V::select(is_cubic, h, *o);
        }
    }
    if modes & STEP != 0 {
        let st = key::<S, 3>(s, ch.values, stride, seg.step, j, len);
        for (o, st) in out.iter_mut().zip(st) {
            *o = S::V::select(is_step, st, *o);
        }
    }
    out
}

/// Rotation for joints `j..j + len`.
#[inline(always)]
pub(super) fn sample_rotation<S: Simd, P: Precision>(
    s: S,
    clip: &Clip<'_>,
    seg: &Segment,
    rotation: LinearRotation,
    j: usize,
    len: usize,
) -> [S::V; 4] {
    let kind = ChannelKind::Rotation;
    let ch = clip.channel(kind);
    let modes = clip.modes(kind);
    let stride = clip.stride();
    if modes == STEP {
        return key::<S, 4>(s, ch.values, stride, seg.step, j, len);
    }
    let mut out = [s.splat(0.0); 4];
    if modes & LINEAR != 0 {
        let a = key::<S, 4>(s, ch.values, stride, seg.k0, j, len);
        let b = key::<S, 4>(s, ch.values, stride, seg.k1, j, len);
        let t = s.splat(seg.s);
        out = match rotation {
            LinearRotation::Slerp => SlerpUnit::eval::<S::V, P>(a, b, t),
            LinearRotation::SlerpFast => SlerpFast::eval::<S::V, P>(a, b, t),
            LinearRotation::Nlerp => Nlerp::eval::<S::V, P>(a, b, t),
        };
    }
    if modes == LINEAR {
        return out;
    }
    if modes == CUBIC {
        return quat_normalize::<S::V, P>(cubic::<S, P, 4>(s, clip, kind, seg, j, len));
    }
    let (is_step, is_cubic) = joint_masks(s, ch.interpolation, j, len);
    if modes & CUBIC != 0 {
        let h = quat_normalize::<S::V, P>(cubic::<S, P, 4>(s, clip, kind, seg, j, len));
        for (o, h) in out.iter_mut().zip(h) {
            *o = S::V::select(is_cubic, h, *o);
        }
    }
    if modes & STEP != 0 {
        let st = key::<S, 4>(s, ch.values, stride, seg.step, j, len);
        for (o, st) in out.iter_mut().zip(st) {
            *o = S::V::select(is_step, st, *o);
        }
    }
    out
}
