//! Sampling clips and blending the samples in one pass ([`SampledBlendingJob`]): what
//! [`SamplingJob`](super::SamplingJob) into one pose per clip and then
//! [`BlendingJob`](super::BlendingJob) compute, with each chunk of joints sampled into
//! registers and blended there, so no intermediate pose is written or read again.

use super::blending::{self, BlendLayer, LayerSource};
use super::clip::Clip;
use super::sampling::{LinearRotation, Segment, Wrap, check_time, linear_rows, sample};
use crate::lanes::{Precision, Rows, Simd};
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

/// Samples clips and blends the samples, in one pass over the joints.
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
        let Some(first) = self.layers.first() else {
            let none: &[BlendLayer<'_>] = &[];
            blending::run(
                kernels,
                none,
                self.additive,
                self.rest_pose,
                self.threshold,
                self.output,
            );
            return Ok(());
        };
        // Each layer's key search, once for the job (slots past the layers are never read).
        let mut sampled = [Sampled::new(first, self.wrap, self.rotation); MAX_CLIP_LAYERS];
        for (s, l) in sampled.iter_mut().zip(self.layers).skip(1) {
            *s = Sampled::new(l, self.wrap, self.rotation);
        }
        let sampled = sampled.get(..self.layers.len()).unwrap_or_default();
        blending::run(kernels, sampled, self.additive, self.rest_pose, self.threshold, self.output);
        Ok(())
    }
}

/// A clip layer with its segment and rows found: a [`LayerSource`] sampled chunk by chunk.
#[derive(Clone, Copy)]
struct Sampled<'l, 'a> {
    layer: &'l ClipLayer<'a>,
    segment: Segment,
    linear: Option<Rows<'a, 20>>,
    rotation: LinearRotation,
}

impl<'l, 'a> Sampled<'l, 'a> {
    fn new(layer: &'l ClipLayer<'a>, wrap: Wrap, rotation: LinearRotation) -> Self {
        let segment = Segment::locate(layer.clip.times(), layer.time, wrap);
        let linear = linear_rows(&layer.clip, &segment);
        Sampled { layer, segment, linear, rotation }
    }
}

impl LayerSource for Sampled<'_, '_> {
    #[inline(always)]
    fn weight(&self) -> f32 {
        self.layer.weight
    }
    #[inline(always)]
    fn joint_weights(&self) -> Option<&[f32]> {
        self.layer.joint_weights
    }
    #[inline(always)]
    fn pose<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 10] {
        let (clip, seg) = (&self.layer.clip, &self.segment);
        sample::<S, P>(s, clip, seg, self.linear.as_ref(), self.rotation, j, len)
    }
}
