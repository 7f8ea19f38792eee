//! Layer 6: skeleton-based animation jobs built on the batched kernels.
//!
//! Each job is a plain struct of input and output slices with `validate()`, which lists and
//! checks every failure condition once, and `run()`, which validates and then does the work
//! on the best backend (or `run_with` on a chosen [`Kernels`](crate::Kernels) handle). A job
//! never panics and never reads or writes out of bounds; a failed validation writes nothing.

// No reachable panic in the public entry points (issue 5): these lints prove it.
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

mod blending;
pub mod clip;
mod crowd_frame;
mod crowd_poses;
mod hierarchy;
mod ik_aim;
mod ik_two_bone;
mod local_to_model;
mod palette;
mod sampled_blending;
mod sampling;
mod skinning_dqs;
mod skinning_lbs;
mod skinning_streams;

pub use blending::{BlendLayer, BlendingJob};
pub use clip::{ChannelKeys, ChannelKind, Clip, Interpolation, Interpolations};
#[cfg(feature = "alloc")]
pub use clip::{ClipBuf, ClipBuilder, Track};
pub use crowd_frame::{CrowdFrameJob, CrowdFrameLayer};
pub use hierarchy::{MAX_JOINTS, NO_PARENT, Skeleton};
pub use ik_aim::{AimIkJob, AimIkOutput, CrowdAimIkJob};
pub use ik_two_bone::{CrowdTwoBoneIkJob, TwoBoneIkJob, TwoBoneIkOutput};
pub use local_to_model::{CrowdLocalToModelJob, LocalToModelJob};
pub use palette::{PaletteDualQuat, PaletteMatrix, SkinningPaletteJob};
pub use sampled_blending::{ClipLayer, MAX_CLIP_LAYERS, SampledBlendingJob};
pub use sampling::{CrowdSamplingJob, LinearRotation, SamplingJob, Wrap};
pub use skinning_dqs::{DqsJob, DualQuatPaletteJob};
pub use skinning_lbs::LbsJob;
pub use skinning_streams::{Strided, StridedMut, Vec3Stream, Vec3StreamMut};

/// `f(j, len)` for each chunk of `n` joints, `len` the lanes of `S` or fewer in the last.
#[inline(always)]
fn for_chunks<S: crate::lanes::Simd>(n: usize, mut f: impl FnMut(usize, usize)) {
    let mut j = 0;
    while j < n {
        let len = if n - j < S::LANES { n - j } else { S::LANES };
        f(j, len);
        j += len;
    }
}
