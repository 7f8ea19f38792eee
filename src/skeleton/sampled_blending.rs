//! Sampling clips and blending the samples in one pass ([`SampledBlendingJob`]): what
//! [`SamplingJob`](super::SamplingJob) into one pose per clip and then
//! [`BlendingJob`](super::BlendingJob) compute, with each chunk of joints sampled into
//! registers and blended there, so no intermediate pose is written or read again.

use super::blending::{self, BlendLayer, LayerSource};
use super::clip::ChannelKind;
use super::clip::Clip;
use super::sampling::{
    LinearRotation, LinearRows, Segment, Wrap, check_time, linear_lerp, linear_rotation,
    linear_rows, sample_rotation, sample_vec3,
};
use crate::dispatch::Kernel;
use crate::kernels::interpolate::{Interpolation, Nlerp, SlerpFast, SlerpUnit};
use crate::lanes::{Precision, RowsMut, Simd, Vector};
use crate::soa::{Trs, TrsMut, expect_len};
use crate::{Error, Kernels};

/// The most clip layers one [`SampledBlendingJob`] takes.
pub const MAX_CLIP_LAYERS: usize = 8;

/// One clip of a [`SampledBlendingJob`], the time it is sampled at and its weights.
#[derive(Clone, Copy, Debug)]
pub struct ClipLayer<'a> {
    /// The clip, of as many joints as the job's rest pose.
    pub clip: Clip<'a>,
    /// The time, in the clip's time units.
    pub time: f32,
    /// The layer's weight: finite and ≥ 0. A layer of weight 0 is skipped (its clip is not
    /// sampled).
    pub weight: f32,
    /// Optional per-joint weights (partial blending), multiplied with `weight`, as a
    /// [`BlendLayer`]'s: a value that is not > 0 counts as 0.
    pub joint_weights: Option<&'a [f32]>,
}

impl<'a> ClipLayer<'a> {
    /// A layer over every joint.
    pub fn new(clip: Clip<'a>, time: f32, weight: f32) -> Self {
        ClipLayer { clip, time, weight, joint_weights: None }
    }
}

/// Samples clips and blends the samples without intermediate poses (one loop over the joints
/// for the rotations, one for the translations and scales, each reading only its own rows).
///
/// The result is bit for bit what sampling each layer's clip at its time (with the job's
/// [`wrap`](Self::wrap) and [`rotation`](Self::rotation)) with
/// [`SamplingJob`](super::SamplingJob), then blending those poses with
/// [`BlendingJob`](super::BlendingJob) (the same weights, joint weights, additive layers,
/// rest pose and threshold) gives, on the same backend and mode; see those jobs for the
/// formulas, the numeric behaviour and the error bounds. The difference is the memory
/// traffic: each chunk of joints is sampled into registers and blended there, so no
/// intermediate pose is written and read back.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `output`, a layer's clip (its joint count), a layer's
///   `joint_weights`, or an additive layer's pose or joint weights does not have one element
///   per joint of `rest_pose`;
/// - [`Error::InvalidArgument`] if there are more than [`MAX_CLIP_LAYERS`] layers, if a
///   layer's weight is negative, NaN or infinite, if a layer's time is NaN (or not finite
///   with [`Wrap::Loop`]), or if `threshold` is not finite and > 0.
#[derive(Debug)]
pub struct SampledBlendingJob<'a> {
    /// The clip layers blended, in order.
    pub layers: &'a [ClipLayer<'a>],
    /// Clamping or looping, for every layer.
    pub wrap: Wrap,
    /// The LINEAR rotation formula, for every layer.
    pub rotation: LinearRotation,
    /// The additive layers applied afterwards, in order.
    pub additive: &'a [BlendLayer<'a>],
    /// The rest pose; its length is the joint count.
    pub rest_pose: Trs<'a>,
    /// Below this total weight the rest pose fills in (ozz's default: 0.1).
    pub threshold: f32,
    /// The blended pose.
    pub output: TrsMut<'a>,
}

impl<'a> SampledBlendingJob<'a> {
    /// A clamped, slerping job without additive layers, threshold 0.1.
    pub fn new(layers: &'a [ClipLayer<'a>], rest_pose: Trs<'a>, output: TrsMut<'a>) -> Self {
        SampledBlendingJob {
            layers,
            wrap: Wrap::Clamp,
            rotation: LinearRotation::Slerp,
            additive: &[],
            rest_pose,
            threshold: 0.1,
            output,
        }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.rest_pose.len();
        blending::check_frame(n, self.output.len(), self.threshold)?;
        if self.layers.len() > MAX_CLIP_LAYERS {
            return Err(Error::InvalidArgument { what: "more than MAX_CLIP_LAYERS clip layers" });
        }
        for l in self.layers {
            expect_len("layer clip joints", n, l.clip.joints())?;
            blending::check_weights(n, l.weight, l.joint_weights, "layer joint weights")?;
            check_time(l.time, self.wrap)?;
        }
        blending::check_layers(
            self.additive,
            n,
            "additive layer pose",
            "additive layer joint weights",
        )
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        let SampledBlendingJob { layers, wrap, rotation, additive, rest_pose, threshold, output } =
            self;
        let frame = Frame { additive, rest: rest_pose, threshold, output };
        // Slots for two layers (a cross-fade, the common case) or for the most: the
        // per-layer arrays are built and copied whole, used or not.
        if layers.len() <= 2 {
            frame.sample::<2>(kernels, layers, wrap, rotation);
        } else {
            frame.sample::<MAX_CLIP_LAYERS>(kernels, layers, wrap, rotation);
        }
        Ok(())
    }
}

/// What the blend takes besides the layers.
struct Frame<'a> {
    additive: &'a [BlendLayer<'a>],
    rest: Trs<'a>,
    threshold: f32,
    output: TrsMut<'a>,
}

impl Frame<'_> {
    fn blend<L: LayerSource>(self, kernels: Kernels, layers: &[L]) {
        blending::run(kernels, layers, self.additive, self.rest, self.threshold, self.output);
    }

    /// The job for `layers` (at most `N`): each layer's key search, once, built in place, so
    /// that only small values are copied from here on (arrays of rows by value were a fifth
    /// of a 64-joint job in `memmove`); then the loops for every clip LINEAR, or the general
    /// blend.
    fn sample<const N: usize>(
        self,
        kernels: Kernels,
        layers: &[ClipLayer<'_>],
        wrap: Wrap,
        rotation: LinearRotation,
    ) {
        let mut sampled = [const { None::<Sampled<'_, '_>> }; N];
        for (slot, l) in sampled.iter_mut().zip(layers) {
            *slot = Some(Sampled::new(l, wrap));
        }
        let Some(first) = sampled.first().and_then(Option::as_ref) else {
            let none: &[BlendLayer<'_>] = &[];
            self.blend(kernels, none);
            return;
        };
        let n = layers.len().min(N);
        let all_linear = sampled.iter().flatten().all(|l| l.rows.is_some());
        let Some(first_rows) = first.rows.as_ref().filter(|_| all_linear) else {
            let pick = |i: usize| sampled.get(i).and_then(Option::as_ref).unwrap_or(first);
            let general: [General<'_, '_>; N] =
                core::array::from_fn(|i| General { sampled: pick(i), rotation });
            self.blend(kernels, general.get(..n).unwrap_or_default());
            return;
        };
        // Every clip LINEAR (sampled motion, the common case): loops with the formula fixed.
        // (Slots past the layers repeat the first; they are never read.)
        let pick = |i: usize| match sampled.get(i).and_then(Option::as_ref) {
            Some(Sampled { layer, segment, rows: Some(rows) }) => {
                (*layer, rows, segment.fraction())
            }
            _ => (first.layer, first_rows, first.segment.fraction()),
        };
        match rotation {
            LinearRotation::Slerp => self.linear::<SlerpUnit, N>(kernels, pick, n),
            LinearRotation::SlerpFast => self.linear::<SlerpFast, N>(kernels, pick, n),
            LinearRotation::Nlerp => self.linear::<Nlerp, N>(kernels, pick, n),
        }
    }

    /// The blend of `n ≤ N` LINEAR layers (`pick(i)` the i-th) with the rotation formula `R`:
    /// [`LinearBlend`] when there are no joint weights and no additive layers, else the
    /// general blend.
    fn linear<'s, 'a: 's, R: Interpolation, const N: usize>(
        self,
        kernels: Kernels,
        pick: impl Fn(usize) -> (&'s ClipLayer<'a>, &'s LinearRows<'a>, f32),
        n: usize,
    ) {
        let layer = |i: usize| {
            let (layer, rows, t) = pick(i);
            LinearLayer { layer, rows, t, uniform: R::prepare(t) }
        };
        // The formula's terms once per layer used; the slots past `n` repeat the first.
        let mut layers: [LinearLayer<'s, 'a, R>; N] = [layer(0); N];
        for (i, slot) in layers.iter_mut().enumerate().take(n).skip(1) {
            *slot = layer(i);
        }
        let layers = layers.get(..n).unwrap_or_default();
        let plain =
            self.additive.is_empty() && layers.iter().all(|l| l.layer.joint_weights.is_none());
        let mut used = layers.iter().filter(|l| l.layer.weight != 0.0);
        match used.next() {
            Some(&first) if plain => {
                // The layers of non-zero weight, in order.
                let mut kept = [first; N];
                let mut count = 1;
                for (slot, l) in kept.iter_mut().skip(1).zip(used) {
                    *slot = *l;
                    count += 1;
                }
                let Frame { rest, threshold, mut output, .. } = self;
                let layers = kept.get(..count).unwrap_or_default();
                kernels.run(LinearBlend { layers, rest: &rest, threshold, out: &mut output });
            }
            // Also no layer of non-zero weight: the rest pose, as the general blend gives it.
            _ => self.blend(kernels, layers),
        }
    }
}

/// A clip layer with its segment found, and its rows when all its channels are LINEAR
/// ([`linear_rows`], split into rotation and linear rows).
struct Sampled<'l, 'a> {
    layer: &'l ClipLayer<'a>,
    segment: Segment,
    rows: Option<LinearRows<'a>>,
}

impl<'l, 'a> Sampled<'l, 'a> {
    fn new(layer: &'l ClipLayer<'a>, wrap: Wrap) -> Self {
        let segment = Segment::locate(layer.clip.times(), layer.time, wrap);
        let rows = linear_rows(&layer.clip, &segment);
        Sampled { layer, segment, rows }
    }
}

/// A clip layer of any interpolation modes: a [`LayerSource`] by the general formulas.
#[derive(Clone, Copy)]
struct General<'s, 'a> {
    sampled: &'s Sampled<'s, 'a>,
    rotation: LinearRotation,
}

impl LayerSource for General<'_, '_> {
    #[inline(always)]
    fn weight(&self) -> f32 {
        self.sampled.layer.weight
    }
    #[inline(always)]
    fn partial(&self) -> bool {
        self.sampled.layer.joint_weights.is_some()
    }
    #[inline(always)]
    fn joint_weight<S: Simd>(&self, s: S, j: usize, len: usize) -> Option<S::V> {
        blending::load_joint_weights(s, self.sampled.layer.joint_weights, j, len)
    }
    #[inline(always)]
    fn rotation<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 4] {
        let Sampled { layer, segment, .. } = self.sampled;
        sample_rotation::<S, P>(s, &layer.clip, segment, self.rotation, j, len)
    }
    #[inline(always)]
    fn linear<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 6] {
        let Sampled { layer, segment, .. } = self.sampled;
        let clip = &layer.clip;
        let [tx, ty, tz] = sample_vec3::<S, P>(s, clip, ChannelKind::Translation, segment, j, len);
        let [sx, sy, sz] = sample_vec3::<S, P>(s, clip, ChannelKind::Scale, segment, j, len);
        [tx, ty, tz, sx, sy, sz]
    }
}

/// A clip layer whose channels are all LINEAR, with the rotation formula `R`: a
/// [`LayerSource`] from its rows, with no per-chunk choice of formulas.
struct LinearLayer<'s, 'a, R: Interpolation> {
    layer: &'s ClipLayer<'a>,
    rows: &'s LinearRows<'a>,
    /// The segment's fraction, and the rotation formula's terms of it.
    t: f32,
    uniform: R::Uniform,
}

impl<R: Interpolation> Clone for LinearLayer<'_, '_, R> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<R: Interpolation> Copy for LinearLayer<'_, '_, R> {}

impl<R: Interpolation> LayerSource for LinearLayer<'_, '_, R> {
    #[inline(always)]
    fn weight(&self) -> f32 {
        self.layer.weight
    }
    #[inline(always)]
    fn partial(&self) -> bool {
        self.layer.joint_weights.is_some()
    }
    #[inline(always)]
    fn joint_weight<S: Simd>(&self, s: S, j: usize, len: usize) -> Option<S::V> {
        blending::load_joint_weights(s, self.layer.joint_weights, j, len)
    }
    #[inline(always)]
    fn rotation<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 4] {
        linear_rotation::<S, P, R>(s, &self.rows.rotation, &self.uniform, j, len)
    }
    #[inline(always)]
    fn linear<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 6] {
        linear_lerp::<S, P>(s, self.rows, self.t, j, len)
    }
}

/// The common case as its own loops: every layer LINEAR, no joint weights, no additive
/// layers, at least one layer of non-zero weight. The layer weights, their total and its
/// reciprocal are then the same for every chunk and are computed once, as vectors, before
/// the loops (the same operations in the same order as [`blending::run`]'s per chunk, so the
/// same bits). The total is > 0 (a sum of weights > 0), so the general blend's fallback to
/// the rest pose where it is 0 never applies.
struct LinearBlend<'s, 'a, R: Interpolation> {
    /// The layers of non-zero weight, in order (at least one).
    layers: &'s [LinearLayer<'s, 'a, R>],
    rest: &'s Trs<'a>,
    threshold: f32,
    /// Borrowed, as `layers` and `rest` are: the job's value is copied into the dispatch.
    out: &'s mut TrsMut<'a>,
}

impl<R: Interpolation> Kernel for LinearBlend<'_, '_, R> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let LinearBlend { layers, rest, threshold, out } = self;
        let n = rest.len();
        let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = &mut out.c;
        let (rest_rotation, rest_linear) =
            (blending::rotation_rows(rest), blending::linear_rows(rest));
        let mut out_rotation = RowsMut::new([&mut **rx, &mut **ry, &mut **rz, &mut **rw]);
        let mut out_linear =
            RowsMut::new([&mut **tx, &mut **ty, &mut **tz, &mut **sx, &mut **sy, &mut **sz]);
        let Some((first, others)) = layers.split_first() else {
            return;
        };
        // The total weight, summed in order, as `blending::run` sums it (in lanes, and as a
        // scalar for its choice of the rest pose).
        let mut total = s.splat(first.layer.weight);
        let mut scalar_total = first.layer.weight;
        for l in others {
            total = total + s.splat(l.layer.weight);
            scalar_total += l.layer.weight;
        }
        // Never NaN: the weights are finite and ≥ 0.
        let rest_needed = scalar_total < threshold;
        let denom = total.max(s.splat(threshold));
        let inv = P::recip(denom);
        let rest_weight = (denom - total) * inv;
        let mut weights = [s.splat(0.0); MAX_CLIP_LAYERS];
        for (w, l) in weights.iter_mut().zip(layers) {
            *w = s.splat(l.layer.weight) * inv;
        }
        let [w0, w_others @ ..] = weights;

        // Rotations: each layer's interpolation, its sign aligned to the running sum, the
        // weighted sum normalised.
        // `while` loops, not `for_chunks` closures: those were not inlined here, and the
        // job ran 25× slower with AVX2.
        // Software-pipelined: each chunk's sum is normalised and stored in the next
        // iteration, after the next chunk's sum, so that the normalisation's square root and
        // division (the end of a long chain) run beside the next chunk's sampling instead of
        // holding up the out-of-order window.
        let mut pending: Option<([S::V; 4], usize, usize)> = None;
        if let ([second], false) = (others, rest_needed) {
            // Two layers (a cross-fade): the samples a chunk ahead too.
            let w1 = w_others[0];
            let len0 = if n < S::LANES { n } else { S::LANES };
            let mut next = if n > 0 {
                Some((first.rotation::<S, P>(s, 0, len0), second.rotation::<S, P>(s, 0, len0)))
            } else {
                None
            };
            let mut j = 0;
            while let Some((q0, q1)) = next {
                let len = if n - j < S::LANES { n - j } else { S::LANES };
                let mut acc = [q0[0] * w0, q0[1] * w0, q0[2] * w0, q0[3] * w0];
                blending::accumulate_rotation::<S::V, P>(&mut acc, q1, w1);
                let k = j + len;
                next = if k < n {
                    let len = if n - k < S::LANES { n - k } else { S::LANES };
                    Some((first.rotation::<S, P>(s, k, len), second.rotation::<S, P>(s, k, len)))
                } else {
                    None
                };
                if let Some((acc, j, len)) = pending {
                    blending::store_normalised::<S, P>(s, &mut out_rotation, acc, j, len);
                }
                pending = Some((acc, j, len));
                j = k;
            }
        } else {
            let mut j = 0;
            while j < n {
                let len = if n - j < S::LANES { n - j } else { S::LANES };
                let q = first.rotation::<S, P>(s, j, len);
                let mut acc = [q[0] * w0, q[1] * w0, q[2] * w0, q[3] * w0];
                // By reference: iterating the array by value copied it every chunk.
                for (l, w) in others.iter().zip(&w_others) {
                    let q = l.rotation::<S, P>(s, j, len);
                    blending::accumulate_rotation::<S::V, P>(&mut acc, q, *w);
                }
                if rest_needed {
                    let r = rest_rotation.load(s, j, len);
                    blending::accumulate_rotation::<S::V, P>(&mut acc, r, rest_weight);
                }
                if let Some((acc, j, len)) = pending {
                    blending::store_normalised::<S, P>(s, &mut out_rotation, acc, j, len);
                }
                pending = Some((acc, j, len));
                j += len;
            }
        }
        if let Some((acc, j, len)) = pending {
            blending::store_normalised::<S, P>(s, &mut out_rotation, acc, j, len);
        }

        // Translations and scales: lerps, weighted sums.
        let mut j = 0;
        while j < n {
            let len = if n - j < S::LANES { n - j } else { S::LANES };
            let mut acc = first.linear::<S, P>(s, j, len);
            for a in acc.iter_mut() {
                *a = *a * w0;
            }
            for (l, w) in others.iter().zip(&w_others) {
                let x = l.linear::<S, P>(s, j, len);
                for (a, x) in acc.iter_mut().zip(x) {
                    *a = P::mul_add(x, *w, *a);
                }
            }
            if rest_needed {
                let r = rest_linear.load(s, j, len);
                for (a, r) in acc.iter_mut().zip(r) {
                    *a = P::mul_add(r, rest_weight, *a);
                }
            }
            out_linear.store(s, j, len, acc);
            j += len;
        }
    }
}
