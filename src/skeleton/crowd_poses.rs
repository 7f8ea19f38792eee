//! The first two stages of a [`CrowdFrameJob`](super::CrowdFrameJob) for one chunk of
//! characters: each character's clips sampled and blended in registers, SIMD over its
//! joints, then transposed once into the joint-major pose that local-to-model takes.
//!
//! Sampling each clip straight into joint-major poses and blending those (what the stages
//! compute) transposes every clip's samples and writes and reads every intermediate pose,
//! with per-element weight rows and a rest pose broadcast to every character; here a
//! character's weights are single values, the rest pose is read as it is, and only the blend
//! is transposed.

use super::blending::{self, BlendChunk, LayerSource};
use super::clip::{ChannelKind, Clip};
use super::crowd_frame::CrowdFrameLayer;
use super::sampling::{
    LinearRotation, LinearRows, Segment, TILE, Wrap, linear_lerp, linear_rotation, linear_rows,
    sample_rotation, sample_vec3, store_transposed,
};
use crate::dispatch::Kernel;
use crate::kernels::interpolate::{Interpolation, Nlerp, SlerpFast, SlerpUnit};
use crate::lanes::{MAX_LANES, Precision, RowsMut, Simd};
use crate::soa::{Trs, components_mut, row_stride};

/// The most layers a crowd frame blends.
pub(super) const MAX_LAYERS: usize = 16;

/// Floats from one staging component to the next for `joints` joints: one `LANES × LANES`
/// block per chunk of joints (row `ch` holding character `ch` of the group), enough for
/// every backend.
pub(super) const fn staging_stride(joints: usize) -> usize {
    row_stride(joints.div_ceil(MAX_LANES).saturating_mul(MAX_LANES * MAX_LANES))
}

/// Sampling and blending for characters `first..first + width`: `out[k][j · width + c]` is
/// component `k` of joint `j` of character `first + c`, as
/// [`CrowdSamplingJob`](super::CrowdSamplingJob) then [`BlendingJob`](super::BlendingJob)
/// give it (see [`CrowdFrameJob`](super::CrowdFrameJob)). `staging` holds ten components of
/// [`staging_stride`] floats.
pub(super) struct CrowdPoses<'a> {
    pub(super) layers: &'a [CrowdFrameLayer<'a>],
    pub(super) first: usize,
    pub(super) width: usize,
    pub(super) wrap: Wrap,
    pub(super) rotation: LinearRotation,
    pub(super) rest: Trs<'a>,
    pub(super) threshold: f32,
    pub(super) staging: &'a mut [f32],
    pub(super) out: [&'a mut [f32]; 10],
}

impl Kernel for CrowdPoses<'_> {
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

impl CrowdPoses<'_> {
    /// The job, `R` the formula of LINEAR rotations (`self.rotation`'s).
    #[inline(always)]
    fn run_with<S: Simd, P: Precision, R: Interpolation>(self, s: S) {
        let CrowdPoses { layers, first, width, wrap, rotation, rest, threshold, staging, out } =
            self;
        let lanes = S::LANES;
        let joints = rest.len();
        let Some(filler) = layers.first() else {
            // No layer: the rest pose for every character, as the blend gives it.
            for (o, r) in out.into_iter().zip(rest.c) {
                for (row, x) in o.chunks_exact_mut(width.max(1)).zip(r) {
                    row.fill(*x);
                }
            }
            return;
        };
        let stride = staging_stride(joints);
        let mut stage: [&mut [f32]; 10] = components_mut(staging, stride, stride);
        let (rest_rotation, rest_linear) =
            (blending::rotation_rows(&rest), blending::linear_rows(&rest));
        let mut out = RowsMut::new(out);
        let mut columns = [0.0f32; TILE];
        let filler = CrowdLayer::<'_, '_, R>::new(filler, first, Segment::default(), rotation);
        let mut sources = [filler; MAX_LAYERS];
        let mut segments = [[Segment::default(); MAX_LANES]; MAX_LAYERS];
        let mut g = 0;
        while g < width {
            let nc = if width - g < lanes { width - g } else { lanes };
            // The group's key searches first: independent of each other, their chains of
            // divisions overlap, where one search per character between its chunks waited
            // each out.
            for (segments, l) in segments.iter_mut().zip(layers) {
                let times = l.times.get(first + g..).unwrap_or_default();
                for (seg, time) in segments.iter_mut().zip(times).take(nc) {
                    *seg = Segment::locate(l.clip.times(), *time, wrap);
                }
            }
            for ch in 0..nc {
                let c = first + g + ch;
                for ((source, l), segments) in sources.iter_mut().zip(layers).zip(&segments) {
                    let seg = segments.get(ch).copied().unwrap_or_default();
                    *source = CrowdLayer::new(l, c, seg, rotation);
                }
                // The rest pose takes part where the character's weights, summed as the
                // blend's lanes sum them (a weight not > 0 counts as 0), stay below the
                // threshold: the same for all its joints.
                let layers_of = sources.get(..layers.len()).unwrap_or_default();
                let total = layers_of.iter().map(|l| if l.weight > 0.0 { l.weight } else { 0.0 });
                let reached = total.reduce(|t, w| t + w).is_some_and(|t| t >= threshold);
                let blend = BlendChunk {
                    layers: layers_of,
                    additive: &[],
                    threshold,
                    rest_needed: !reached,
                };
                // The character's weights are the same at all its joints: their total and
                // reciprocal once, not once per chunk.
                let weights = blend.weights::<S, P>(s, 0, lanes);
                // Row `ch` of joint chunk `j`'s block: floats `(j + ch) · LANES` on.
                let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = &mut stage;
                let mut rotations = RowsMut::new([&mut **rx, &mut **ry, &mut **rz, &mut **rw]);
                let mut linear = RowsMut::new([
                    &mut **tx, &mut **ty, &mut **tz, &mut **sx, &mut **sy, &mut **sz,
                ]);
                // One loop, each chunk's translations and scales between its rotations' sum
                // and their normalisation: independent work beside the sum's long chain.
                // With the weights once per character, against per-chunk weights and a
                // rotation loop then a linear one (1 000 × 64, side by side): 2 % faster with
                // AVX-512, 6 % with AVX2, 7 % with SSE2. Finishing each chunk's rotations a
                // chunk later instead (as `BlendingJob` does) was 7 % slower with AVX-512.
                let mut j = 0;
                while j < joints {
                    let len = if joints - j < lanes { joints - j } else { lanes };
                    let sum = blend.rotation_sum_with::<S, P>(s, &rest_rotation, j, len, weights);
                    let p = blend.linear_with::<S, P>(s, &rest_linear, j, len, weights);
                    linear.store(s, (j + ch) * lanes, len, p);
                    let q = blend.rotation_finish::<S, P>(s, sum, j, len);
                    rotations.store(s, (j + ch) * lanes, len, q);
                    j += len;
                }
            }
            // The group's blocks transposed: one row per joint, its characters side by side.
            // Rows `ch ≥ nc` of a block (and columns past the last joint) hold stale values:
            // they land in lanes that are not stored.
            let mut j0 = 0;
            while j0 < joints {
                let nj = if joints - j0 < lanes { joints - j0 } else { lanes };
                let mut blocks: [&[f32]; 10] = [&[]; 10];
                for (b, rows) in blocks.iter_mut().zip(&stage) {
                    *b = rows.get(j0 * lanes..).unwrap_or_default();
                }
                store_transposed(s, blocks, &mut columns, &mut out, j0 * width + g, width, nj, nc);
                j0 += nj;
            }
            g += nc;
        }
    }
}

/// One layer of one character: its clip's key search at the character's time and its weight.
struct CrowdLayer<'l, 'a, R: Interpolation> {
    clip: &'l Clip<'a>,
    segment: Segment,
    /// The key rows when every channel is LINEAR, and the rotation formula's terms of the
    /// segment's fraction.
    rows: Option<LinearRows<'a>>,
    uniform: R::Uniform,
    /// The character's weight for the layer (its element weight in the stage-by-stage form).
    weight: f32,
    rotation: LinearRotation,
}

impl<R: Interpolation> Clone for CrowdLayer<'_, '_, R> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<R: Interpolation> Copy for CrowdLayer<'_, '_, R> {}

impl<'l, 'a, R: Interpolation> CrowdLayer<'l, 'a, R> {
    /// Character `c` of `layer`, its key search `segment`.
    #[inline(always)]
    fn new(
        layer: &'l CrowdFrameLayer<'a>,
        c: usize,
        segment: Segment,
        rotation: LinearRotation,
    ) -> Self {
        let rows = linear_rows(&layer.clip, &segment);
        let weight = layer.weights.get(c).copied().unwrap_or(0.0);
        let uniform = R::prepare(segment.fraction());
        CrowdLayer { clip: &layer.clip, segment, rows, uniform, weight, rotation }
    }
}

impl<R: Interpolation> LayerSource for CrowdLayer<'_, '_, R> {
    /// 1, as the stage-by-stage blend's layers have it: the weight is per element there.
    #[inline(always)]
    fn weight(&self) -> f32 {
        1.0
    }
    #[inline(always)]
    fn partial(&self) -> bool {
        true
    }
    #[inline(always)]
    fn joint_weight<S: Simd>(&self, s: S, _j: usize, _len: usize) -> Option<S::V> {
        Some(s.splat(self.weight))
    }
    #[inline(always)]
    fn rotation<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 4] {
        match &self.rows {
            Some(rows) => linear_rotation::<S, P, R>(s, &rows.rotation, &self.uniform, j, len),
            None => sample_rotation::<S, P>(s, self.clip, &self.segment, self.rotation, j, len),
        }
    }
    #[inline(always)]
    fn linear<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 6] {
        match &self.rows {
            Some(rows) => linear_lerp::<S, P>(s, rows, self.segment.fraction(), j, len),
            None => {
                let (clip, seg) = (self.clip, &self.segment);
                let [tx, ty, tz] =
                    sample_vec3::<S, P>(s, clip, ChannelKind::Translation, seg, j, len);
                let [sx, sy, sz] = sample_vec3::<S, P>(s, clip, ChannelKind::Scale, seg, j, len);
                [tx, ty, tz, sx, sy, sz]
            }
        }
    }
}
