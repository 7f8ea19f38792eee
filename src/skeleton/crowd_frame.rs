//! The whole animation frame of a crowd in one job: sampling → blending → local-to-model →
//! skinning palette, run over chunks of characters small enough that the chunk's
//! intermediate poses stay in the L2 cache.
//!
//! Run stage by stage over a whole crowd (1 000 characters × 64 joints), every intermediate
//! pose (two sampled poses, the blend, the model transforms: about 200 bytes per joint) goes
//! out to memory and comes back for the next stage; per chunk of a few dozen characters they
//! are written and read again while still in cache, and only the palette leaves it.

use super::crowd_poses::{CrowdPoses, MAX_LAYERS, staging_stride};
use super::{Clip, CrowdLocalToModelJob, LinearRotation, PaletteMatrix, Skeleton, Wrap};
use crate::dispatch::Kernel;
use crate::kernels::algebra::affine_mul;
use crate::lanes::{Precision, Rows, Simd};
use crate::soa::{Affines, AffinesMut, Trs, components, components_mut, expect_len};
use crate::{Error, Kernels};

/// One animation layer of a [`CrowdFrameJob`]: a clip every character plays, each at its own
/// time and with its own blend weight.
#[derive(Clone, Copy, Debug)]
pub struct CrowdFrameLayer<'a> {
    /// The clip (one track set for every joint of the skeleton).
    pub clip: Clip<'a>,
    /// One time per character, in the clip's time units.
    pub times: &'a [f32],
    /// One blend weight per character. As for
    /// [`BlendLayer::joint_weights`](super::BlendLayer::joint_weights), a value that is
    /// not > 0 (negative, zero, NaN) counts as 0; the weights need not sum to 1.
    pub weights: &'a [f32],
}

/// One frame of a crowd of characters sharing a skeleton: for each character, every layer's
/// clip sampled at the character's time, the samples blended with the character's weights,
/// local-to-model, and the skinning palette `model · inverse bind` — chunk by chunk of
/// [`chunk`](Self::chunk) characters, through the caller's scratch buffer (no allocation).
///
/// # What it computes
/// Exactly (bit for bit, in either mode, on every backend) what these stages give when run
/// over the whole crowd with the same [`Kernels`]:
/// 1. for each layer, [`CrowdSamplingJob`](super::CrowdSamplingJob) of its clip at its
///    `times`, with this job's [`wrap`](Self::wrap) and [`rotation`](Self::rotation), into a
///    joint-major crowd pose;
/// 2. [`BlendingJob`](super::BlendingJob) of those poses (layer order), each as a
///    [`BlendLayer`](super::BlendLayer) of weight 1 whose joint weights are its per-character
///    weights repeated for every joint (element `j · characters + c` is `weights[c]`), over
///    the rest pose repeated for every character, with this job's
///    [`threshold`](Self::threshold) and no additive layer;
/// 3. [`CrowdLocalToModelJob`] of the blend;
/// 4. [`SkinningPaletteJob`](super::SkinningPaletteJob) of the models with each joint's
///    inverse bind matrix repeated for every character —
///
/// except that the palette is written **character-major**: `palette[c · joints + j]` is joint
/// `j` of character `c`, so each character's palette is the contiguous slice that
/// [`LbsJob`](super::LbsJob) and [`DualQuatPaletteJob`](super::DualQuatPaletteJob) take. The
/// optional [`models`](Self::models) output is joint-major, as
/// [`CrowdLocalToModelJob`] writes it. Each stage's numeric behaviour and error bound apply.
///
/// A palette of 16 384 records (1 MiB) or more is written with non-temporal (streaming)
/// stores on SSE2, AVX2 and AVX-512: it goes to memory without first reading each record's
/// cache line in, as a palette headed for the GPU or for skinning another frame wants, and
/// is not left in the cache.
///
/// # How it runs
/// Stages 1 and 2 go one character at a time, SIMD over its joints: each clip sampled and
/// blended in registers (a character's weights are single numbers, its rest pose the
/// skeleton's), a group of `LANES` characters staged and transposed once into the
/// joint-major blend. Stages 3 and 4 go lanes across characters, as
/// [`CrowdLocalToModelJob`] does.
///
/// # Scratch
/// [`scratch`](Self::scratch) holds one chunk's intermediates: it needs at least
/// [`scratch_len`](Self::scratch_len)`(joints, layers, chunk)` floats: the larger of 12
/// components of `joints · chunk` floats (the models) and 10 components of `256 · ⌈joints /
/// 16⌉` floats (a group's staged samples), then 10 components of `joints · chunk` floats (the
/// blend) — 64 joints, 32 characters: 177 KiB, whatever the number of layers. Each component
/// is rounded up to whole cache lines plus one more where that is a multiple of 1 KiB
/// (components a multiple of 4 KiB apart would share their L1 sets, and each stage reads or
/// writes 20 to 30 of them at once), plus alignment slack. Its contents on entry do not
/// matter and are unspecified afterwards. [`default_chunk`](Self::default_chunk) picks a
/// chunk of about 2 048 joints (about 180 KiB of intermediates: within L2 on current x86 and
/// ARM cores).
///
/// # Errors (from [`validate`](Self::validate), checked in this order, before anything is
/// written)
/// - [`Error::InvalidArgument`] if joints × characters overflows, if there are more than
///   [`MAX_LAYERS`](Self::MAX_LAYERS) layers, or if `chunk` is 0;
/// - [`Error::LengthMismatch`] if a layer's clip does not have one joint per skeleton joint
///   (`"layer clip joints"`), or its `times` or `weights` do not have one element per
///   character (`"layer times"`, `"layer weights"`);
/// - [`Error::InvalidArgument`] if a time is NaN, or not finite with [`Wrap::Loop`] (the
///   sampling job's errors);
/// - [`Error::LengthMismatch`] if `rest_pose` or `inverse_binds` does not have one element per
///   joint, `palette` (or `models`) does not have `joints · characters`;
/// - [`Error::InvalidArgument`] if `threshold` is not finite and > 0 (the blending job's
///   error);
/// - [`Error::LengthMismatch`] naming `"scratch"` if the scratch buffer is shorter than
///   [`scratch_len`](Self::scratch_len) (`expected` is the length needed).
#[derive(Debug)]
pub struct CrowdFrameJob<'a> {
    /// The hierarchy every character shares.
    pub skeleton: &'a Skeleton<'a>,
    /// The number of characters.
    pub characters: usize,
    /// The animation layers, blended in order (at most [`MAX_LAYERS`](Self::MAX_LAYERS); none
    /// gives the rest pose).
    pub layers: &'a [CrowdFrameLayer<'a>],
    /// Clamping or looping, for every layer.
    pub wrap: Wrap,
    /// The LINEAR rotation formula, for every layer.
    pub rotation: LinearRotation,
    /// The rest pose, one element per joint: where the layers' weight falls below
    /// `threshold` it fills in (see [`BlendingJob`](super::BlendingJob)).
    pub rest_pose: Trs<'a>,
    /// The blending threshold (ozz's default: 0.1).
    pub threshold: f32,
    /// Inverse bind matrices, one per joint.
    pub inverse_binds: Affines<'a>,
    /// Output: the skinning palettes, character-major (`c · joints + j`).
    pub palette: &'a mut [PaletteMatrix],
    /// Optional output: the model-space transforms, joint-major (`j · characters + c`).
    pub models: Option<AffinesMut<'a>>,
    /// Characters per chunk (the last chunk may have fewer).
    pub chunk: usize,
    /// Working memory for one chunk, at least [`scratch_len`](Self::scratch_len) floats.
    pub scratch: &'a mut [f32],
}

/// Floats of the first scratch region: the staged samples, then the models (12 components).
const fn region_a(joints: usize, component_stride: usize) -> usize {
    let models = component_stride.saturating_mul(12);
    let staging = staging_stride(joints).saturating_mul(10);
    if staging > models { staging } else { models }
}

/// Floats from one scratch component's start to the next (see the type's docs).
const fn component_stride(joints: usize, chunk: usize) -> usize {
    crate::soa::row_stride(joints.saturating_mul(chunk))
}

impl<'a> CrowdFrameJob<'a> {
    /// The most layers a job blends.
    pub const MAX_LAYERS: usize = MAX_LAYERS;

    /// A job with the defaults: clamped slerping sampling, threshold 0.1,
    /// [`default_chunk`](Self::default_chunk), no `models` output.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        skeleton: &'a Skeleton<'a>,
        characters: usize,
        layers: &'a [CrowdFrameLayer<'a>],
        rest_pose: Trs<'a>,
        inverse_binds: Affines<'a>,
        palette: &'a mut [PaletteMatrix],
        scratch: &'a mut [f32],
    ) -> Self {
        CrowdFrameJob {
            skeleton,
            characters,
            layers,
            wrap: Wrap::Clamp,
            rotation: LinearRotation::Slerp,
            rest_pose,
            threshold: 0.1,
            inverse_binds,
            palette,
            models: None,
            chunk: Self::default_chunk(skeleton.len()),
            scratch,
        }
    }

    /// A chunk of about 2 048 joints: `2048 / joints` characters rounded down to a multiple of
    /// 16 (the widest lane count), at least 16. (Measured for 1 000 × 64 joints with AVX-512:
    /// chunks of 16 or 32 characters beat 64 by about 10%, 128 by 25%, and the whole crowd in
    /// one chunk by 40%.)
    pub const fn default_chunk(joints: usize) -> usize {
        let c = match 2048usize.checked_div(joints) {
            Some(c) => c,
            None => 2048,
        };
        let c = c / 16 * 16;
        if c < 16 { 16 } else { c }
    }

    /// The scratch floats a job over `joints` joints needs with chunks of `chunk` characters
    /// (saturating at `usize::MAX` on overflow, a length no buffer has). The number of
    /// layers no longer changes it (an earlier layout staged every layer's samples); the
    /// argument stays so that callers need not change.
    pub const fn scratch_len(joints: usize, _layers: usize, chunk: usize) -> usize {
        let cs = component_stride(joints, chunk);
        region_a(joints, cs).saturating_add(cs.saturating_mul(10)).saturating_add(15)
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let joints = self.skeleton.len();
        let n = joints
            .checked_mul(self.characters)
            .ok_or(Error::InvalidArgument { what: "joints × characters overflows" })?;
        if self.layers.len() > Self::MAX_LAYERS {
            return Err(Error::InvalidArgument { what: "a crowd frame has at most 16 layers" });
        }
        if self.chunk == 0 {
            return Err(Error::InvalidArgument { what: "crowd frame chunk is 0 characters" });
        }
        for l in self.layers {
            expect_len("layer clip joints", joints, l.clip.joints())?;
            expect_len("layer times", self.characters, l.times.len())?;
            expect_len("layer weights", self.characters, l.weights.len())?;
        }
        for l in self.layers {
            for t in l.times {
                if t.is_nan() {
                    return Err(Error::InvalidArgument { what: "sampling time is NaN" });
                }
                if self.wrap == Wrap::Loop && !t.is_finite() {
                    return Err(Error::InvalidArgument {
                        what: "a looping sampling time must be finite",
                    });
                }
            }
        }
        expect_len("rest_pose", joints, self.rest_pose.len())?;
        expect_len("inverse_binds", joints, self.inverse_binds.len())?;
        expect_len("palette", n, self.palette.len())?;
        if let Some(m) = &self.models {
            expect_len("models", n, m.len())?;
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(Error::InvalidArgument {
                what: "blending threshold must be finite and > 0",
            });
        }
        let need = Self::scratch_len(joints, self.layers.len(), self.chunk.min(self.characters));
        if self.scratch.len() < need {
            return Err(Error::LengthMismatch {
                what: "scratch",
                expected: need,
                found: self.scratch.len(),
            });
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
        let CrowdFrameJob {
            skeleton,
            characters,
            layers,
            wrap,
            rotation,
            rest_pose,
            threshold,
            inverse_binds,
            palette,
            mut models,
            chunk,
            scratch,
        } = self;
        let joints = skeleton.len();
        let chunk = chunk.min(characters);
        if chunk == 0 || joints == 0 {
            return Ok(());
        }
        let cs = component_stride(joints, chunk);
        // Start on a 64-byte boundary (the slack in `scratch_len` allows for it).
        let skip = (scratch.as_ptr() as usize / 4).wrapping_neg() % 16;
        let scratch = scratch.get_mut(skip..).unwrap_or_default();
        let (a, b) = scratch.split_at_mut(region_a(joints, cs).min(scratch.len()));
        let mut c0 = 0;
        while c0 < characters {
            let width = chunk.min(characters - c0);
            let e = joints * width;
            // 1 and 2. Sampling and blending, one character at a time, staged in the models'
            // space and transposed into the blended pose.
            kernels.run(CrowdPoses {
                layers,
                first: c0,
                width,
                wrap,
                rotation,
                rest: rest_pose,
                threshold,
                staging: &mut *a,
                out: components_mut(b, cs, e),
            });
            // 3. Local-to-model, into the sampled poses' space.
            CrowdLocalToModelJob {
                skeleton,
                characters: width,
                locals: Trs { c: components(b, cs, e) },
                models: AffinesMut { c: components_mut(a, cs, e) },
            }
            .run_with(kernels)?;
            let m: [&[f32]; 12] = components(a, cs, e);
            if let Some(out) = models.as_mut() {
                for (dst, src) in out.c.iter_mut().zip(&m) {
                    for (j, row) in src.chunks_exact(width).enumerate() {
                        let at = j * characters + c0;
                        if let Some(d) = dst.get_mut(at..at + width) {
                            d.copy_from_slice(row);
                        }
                    }
                }
            }
            // 4. The palette, character-major.
            kernels.run(PaletteChunk {
                models: m,
                inverse_binds: inverse_binds.c,
                width,
                first: c0,
                palette: &mut *palette,
            });
            c0 += width;
        }
        Ok(())
    }
}

/// Palettes of at least this many records (1 MiB) are written with streaming stores.
const STREAMED_RECORDS: usize = 1 << 14;

/// One chunk's palette: `palette[(first + c) · joints + j] = models[j · width + c] ·
/// inverse_binds[j]`, the product of [`SkinningPaletteJob`](super::SkinningPaletteJob) with
/// the inverse bind broadcast across the chunk's characters.
struct PaletteChunk<'a, 'b> {
    models: [&'a [f32]; 12],
    inverse_binds: [&'a [f32]; 12],
    width: usize,
    first: usize,
    palette: &'b mut [PaletteMatrix],
}

impl Kernel for PaletteChunk<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let PaletteChunk { models, inverse_binds, width, first, palette } = self;
        let joints = inverse_binds[0].len();
        let lanes = S::LANES;
        let models = Rows::new(models);
        // A palette bigger than the L2 cache is written with streaming stores: its records,
        // scattered a character apart, would otherwise each be read in before being
        // overwritten whole.
        let stream = palette.len() >= STREAMED_RECORDS;
        for j in 0..joints {
            let mut ib = [s.splat(0.0); 12];
            for (v, x) in ib.iter_mut().zip(&inverse_binds) {
                *v = s.splat(x.get(j).copied().unwrap_or(0.0));
            }
            let mut c = 0;
            while c < width {
                let len = lanes.min(width - c);
                let at = j * width + c;
                let m = models.load(s, at, len);
                let m = affine_mul::<S::V, P>(m, ib);
                // Lane `l`'s record is `palette[(first + c + l) · joints + j]`.
                s.store_records(&m, palette, (first + c) * joints + j, joints, len, stream);
                c += len;
            }
        }
        if stream {
            s.stream_fence();
        }
    }
}
