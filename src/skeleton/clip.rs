//! Animation clips: keys on one time axis shared by every joint, stored as SoA rows so that
//! sampling is one binary search for the clip and then contiguous SIMD over the joints of two
//! keys. [`Clip`] is a validated borrowed view (no allocation); [`ClipBuf`] owns the data and
//! [`ClipBuilder`] makes one from independent glTF-style tracks (both under `alloc`).
//!
//! # Layout
//! A clip has `J` joints and `K ≥ 1` key times `times[0] < times[1] < … < times[K − 1]`. Each
//! channel kind (translation `x y z`, rotation `x y z w`, scale `x y z`; `C` = 3, 4, 3
//! components) holds its key values key-major, then component, then joint:
//!
//! ```text
//! values[(k · C + c) · R + j]  =  component c of joint j at key k
//! ```
//!
//! so for key `k` every joint's value of one component is a contiguous row, rows `R ≥ J`
//! floats apart (the row stride: `J` for [`Clip::new`], any `R ≥ J` for
//! [`Clip::with_stride`]; the `R − J` floats after each row are never read). [`ClipBuf`]
//! starts every row on a 64-byte boundary and, where rows would be a multiple of 1 KiB apart,
//! pads each by one cache line: the rows a sample reads (20 for a LINEAR clip) would
//! otherwise all fall into a few sets of the L1 cache and evict each other (measured with
//! 1 024 joints: sampling twice as slow). CUBICSPLINE
//! tangents (`in_tangents`, `out_tangents`) use the same layout; they are glTF's tangents,
//! derivatives with respect to time (units per second), not yet scaled by the key interval.
//!
//! # Interpolation (glTF 2.0, Appendix C)
//! Between keys `k` and `k + 1` with `s = (t − tₖ)/(tₖ₊₁ − tₖ)` and `d = tₖ₊₁ − tₖ`:
//! - [`Interpolation::Step`]: `vₖ` (the earlier key; at `t = tₖ₊₁` the next segment starts);
//! - [`Interpolation::Linear`]: translation and scale `(1 − s)·vₖ + s·vₖ₊₁`; rotation slerp
//!   along the shortest path (see [`LinearRotation`](super::LinearRotation) for the faster
//!   alternatives a sampling job may choose);
//! - [`Interpolation::CubicSpline`]: the cubic Hermite spline
//!   `(2s³ − 3s² + 1)·vₖ + d(s³ − 2s² + s)·bₖ + (−2s³ + 3s²)·vₖ₊₁ + d(s³ − s²)·aₖ₊₁` with `bₖ`
//!   the out-tangent of key `k` and `aₖ₊₁` the in-tangent of key `k + 1`; rotations are
//!   normalised after it.
//!
//! Times before the first key give the first key, after the last the last.
//!
//! A channel kind has one interpolation for all joints ([`Interpolations::All`]), or one per
//! joint ([`Interpolations::PerJoint`], what the builder makes when tracks of one kind mix
//! modes; sampling then evaluates each mode present and selects per joint, so it costs more).

use crate::Error;
use crate::soa::expect_len;

/// How a channel is interpolated between keys, as glTF defines it (see the [module](self)
/// docs for the formulas).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Interpolation {
    /// The earlier key's value, held until the next key.
    Step = 0,
    /// Lerp for translation and scale, slerp for rotation.
    Linear = 1,
    /// Cubic Hermite spline with an in- and an out-tangent per key.
    CubicSpline = 2,
}

impl Interpolation {
    /// The bit of this mode in a set of modes.
    pub(crate) const fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// The part of a joint's local transform a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ChannelKind {
    /// Translation `x y z`.
    Translation,
    /// Rotation quaternion `x y z w`.
    Rotation,
    /// Scale `x y z`.
    Scale,
}

impl ChannelKind {
    /// The three kinds, in the order of a TRS pose's components.
    pub const ALL: [ChannelKind; 3] =
        [ChannelKind::Translation, ChannelKind::Rotation, ChannelKind::Scale];

    /// Components per value: 3, or 4 for rotations.
    pub const fn components(self) -> usize {
        match self {
            ChannelKind::Rotation => 4,
            ChannelKind::Translation | ChannelKind::Scale => 3,
        }
    }

    /// The index of the kind's first component in a TRS pose (`tx ty tz rx ry rz rw sx sy sz`).
    pub const fn first_component(self) -> usize {
        match self {
            ChannelKind::Translation => 0,
            ChannelKind::Rotation => 3,
            ChannelKind::Scale => 7,
        }
    }

    #[cfg(feature = "alloc")]
    const fn index(self) -> usize {
        match self {
            ChannelKind::Translation => 0,
            ChannelKind::Rotation => 1,
            ChannelKind::Scale => 2,
        }
    }

    /// The kind's entry of a per-kind array (element [`index`](Self::index)), without a
    /// bounds check that could panic.
    #[inline(always)]
    fn pick<T: Copy>(self, a: &[T; 3]) -> T {
        let [t, r, s] = *a;
        match self {
            ChannelKind::Translation => t,
            ChannelKind::Rotation => r,
            ChannelKind::Scale => s,
        }
    }

    const fn name(self) -> [&'static str; 4] {
        match self {
            ChannelKind::Translation => [
                "translation values",
                "translation in-tangents",
                "translation out-tangents",
                "translation interpolation",
            ],
            ChannelKind::Rotation => [
                "rotation values",
                "rotation in-tangents",
                "rotation out-tangents",
                "rotation interpolation",
            ],
            ChannelKind::Scale => {
                ["scale values", "scale in-tangents", "scale out-tangents", "scale interpolation"]
            }
        }
    }
}

/// The interpolation of one channel kind across the joints of a clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolations<'a> {
    /// Every joint uses this mode.
    All(Interpolation),
    /// Joint `j` uses element `j`.
    PerJoint(&'a [Interpolation]),
}

/// The keys of one channel kind for every joint of a clip, laid out as the [module](self)
/// docs say.
#[derive(Clone, Copy, Debug)]
pub struct ChannelKeys<'a> {
    /// The interpolation mode(s).
    pub interpolation: Interpolations<'a>,
    /// `K · C · R` values (`R` the clip's row stride).
    pub values: &'a [f32],
    /// `K · C · R` in-tangents if any joint is [`Interpolation::CubicSpline`], else empty.
    /// Joints of other modes have theirs ignored.
    pub in_tangents: &'a [f32],
    /// `K · C · R` out-tangents, like `in_tangents`.
    pub out_tangents: &'a [f32],
}

impl<'a> ChannelKeys<'a> {
    /// Keys without tangents, every joint in one mode (STEP or LINEAR).
    pub fn new(interpolation: Interpolation, values: &'a [f32]) -> Self {
        ChannelKeys {
            interpolation: Interpolations::All(interpolation),
            values,
            in_tangents: &[],
            out_tangents: &[],
        }
    }

    /// The set of modes used, as bits ([`Interpolation::bit`]).
    fn modes(&self) -> u8 {
        match self.interpolation {
            Interpolations::All(m) => m.bit(),
            Interpolations::PerJoint(m) => m.iter().fold(0, |acc, m| acc | m.bit()),
        }
    }
}

/// A validated animation clip over borrowed data: key times shared by all joints and the key
/// values of each channel kind (see the [module](self) docs for layout and formulas).
#[derive(Clone, Copy, Debug)]
pub struct Clip<'a> {
    joints: usize,
    /// Floats from one row of values to the next (≥ `joints`).
    stride: usize,
    times: &'a [f32],
    channels: [ChannelKeys<'a>; 3],
    /// Per channel kind, the set of modes used.
    modes: [u8; 3],
}

impl<'a> Clip<'a> {
    /// A clip of `joints` joints with key `times`, rows packed (`R = joints`), checked once.
    ///
    /// # Errors
    /// As [`with_stride`](Self::with_stride) with `stride = joints`.
    pub fn new(
        joints: usize,
        times: &'a [f32],
        translation: ChannelKeys<'a>,
        rotation: ChannelKeys<'a>,
        scale: ChannelKeys<'a>,
    ) -> Result<Self, Error> {
        Clip::with_stride(joints, joints, times, translation, rotation, scale)
    }

    /// A clip of `joints` joints with key `times` whose value rows are `stride` floats apart
    /// (see the [module](self) docs), checked once.
    ///
    /// # Errors
    /// - [`Error::InvalidArgument`] if `times` is empty, holds a value that is not finite
    ///   (NaN or ±∞), or is not strictly increasing, if `stride < joints`, or if
    ///   `K · 4 · stride` overflows;
    /// - [`Error::LengthMismatch`] if a channel's `values` does not hold `K · C · stride`
    ///   floats, its tangents do not hold that many when a joint of the channel is
    ///   CUBICSPLINE (or are not empty when none is), or a per-joint interpolation list does
    ///   not have `joints` entries.
    pub fn with_stride(
        joints: usize,
        stride: usize,
        times: &'a [f32],
        translation: ChannelKeys<'a>,
        rotation: ChannelKeys<'a>,
        scale: ChannelKeys<'a>,
    ) -> Result<Self, Error> {
        check_times(times)?;
        if stride < joints {
            return Err(Error::InvalidArgument {
                what: "a clip's row stride is less than its joint count",
            });
        }
        stride
            .checked_mul(4)
            .and_then(|x| x.checked_mul(times.len()))
            .ok_or(Error::InvalidArgument { what: "keys × components × stride overflows" })?;
        let channels = [translation, rotation, scale];
        for kind in ChannelKind::ALL {
            let ch = kind.pick(&channels);
            let [values, ins, outs, modes] = kind.name();
            if let Interpolations::PerJoint(m) = ch.interpolation {
                expect_len(modes, joints, m.len())?;
            }
            let n = times.len() * kind.components() * stride;
            expect_len(values, n, ch.values.len())?;
            let cubic = ch.modes() & Interpolation::CubicSpline.bit() != 0;
            let tangents = if cubic { n } else { 0 };
            expect_len(ins, tangents, ch.in_tangents.len())?;
            expect_len(outs, tangents, ch.out_tangents.len())?;
        }
        Ok(Clip::trusted(joints, stride, times, channels))
    }

    /// A clip from parts already known to be valid.
    pub(crate) fn trusted(
        joints: usize,
        stride: usize,
        times: &'a [f32],
        channels: [ChannelKeys<'a>; 3],
    ) -> Self {
        let modes = channels.map(|c| c.modes());
        Clip { joints, stride, times, channels, modes }
    }

    /// The number of joints.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// Floats from one row of values (or tangents) to the next: `R` in the [module](self)
    /// docs' layout.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// The number of keys (at least 1).
    pub fn keys(&self) -> usize {
        self.times.len()
    }

    /// The key times.
    pub fn times(&self) -> &'a [f32] {
        self.times
    }

    /// The first key's time.
    pub fn start(&self) -> f32 {
        self.times.first().copied().unwrap_or(0.0)
    }

    /// The last key's time.
    pub fn end(&self) -> f32 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The keys of one channel kind.
    pub fn channel(&self, kind: ChannelKind) -> ChannelKeys<'a> {
        kind.pick(&self.channels)
    }

    /// The set of interpolation modes a channel kind uses, as bits.
    pub(crate) fn modes(&self, kind: ChannelKind) -> u8 {
        kind.pick(&self.modes)
    }
}

/// `Ok` if `times` is non-empty, finite and strictly increasing.
fn check_times(times: &[f32]) -> Result<(), Error> {
    if times.is_empty() {
        return Err(Error::InvalidArgument { what: "a clip needs at least one key time" });
    }
    if times.iter().any(|t| !t.is_finite()) {
        return Err(Error::InvalidArgument {
            what: "clip key times must be finite (no NaN or infinity)",
        });
    }
    let less = Some(core::cmp::Ordering::Less);
    if times.iter().zip(times.iter().skip(1)).any(|(a, b)| a.partial_cmp(b) != less) {
        return Err(Error::InvalidArgument { what: "clip key times must be strictly increasing" });
    }
    Ok(())
}

#[cfg(feature = "alloc")]
pub use owned::{ClipBuf, ClipBuilder, Track};

#[cfg(feature = "alloc")]
mod owned {
    use super::{ChannelKeys, ChannelKind, Clip, Interpolation, Interpolations};
    use crate::Error;
    use crate::lanes::aligned::{Chunk, floats, floats_mut};
    use crate::reference::{Quat, quat_slerp};
    use crate::soa::Trs;
    use alloc::vec;
    use alloc::vec::Vec;

    /// The owned keys of one channel kind.
    #[derive(Clone, Debug, PartialEq)]
    struct OwnedChannel {
        /// `None`: every joint in `uniform`.
        per_joint: Option<Vec<Interpolation>>,
        uniform: Interpolation,
        /// Rows of the clip's stride, 64-byte aligned (as are the tangents').
        values: Vec<Chunk>,
        in_tangents: Vec<Chunk>,
        out_tangents: Vec<Chunk>,
    }

    impl OwnedChannel {
        fn view(&self) -> ChannelKeys<'_> {
            ChannelKeys {
                interpolation: match &self.per_joint {
                    Some(m) => Interpolations::PerJoint(m),
                    None => Interpolations::All(self.uniform),
                },
                values: floats(&self.values),
                in_tangents: floats(&self.in_tangents),
                out_tangents: floats(&self.out_tangents),
            }
        }
    }

    /// Zeroed storage for `rows` rows of `stride` floats (a multiple of 16).
    fn zeroed_rows(rows: usize, stride: usize) -> Vec<Chunk> {
        vec![Chunk::default(); rows * (stride / 16)]
    }

    /// An owned clip (feature `alloc`), made by [`ClipBuilder`] or [`ClipBuf::from_poses`];
    /// [`ClipBuf::view`] gives the [`Clip`] that sampling jobs take.
    #[derive(Clone, Debug, PartialEq)]
    pub struct ClipBuf {
        joints: usize,
        stride: usize,
        times: Vec<f32>,
        channels: [OwnedChannel; 3],
    }

    impl ClipBuf {
        /// The view sampling jobs take.
        pub fn view(&self) -> Clip<'_> {
            let channels = self.channels.each_ref().map(|c| c.view());
            Clip::trusted(self.joints, self.stride, &self.times, channels)
        }

        /// A clip from whole poses at shared key times, every channel in one mode (STEP or
        /// LINEAR): `poses[k]` is the pose at `times[k]`.
        ///
        /// # Errors
        /// [`Error::InvalidArgument`] for CUBICSPLINE (which needs tangents: use
        /// [`ClipBuilder`]), for `times` that [`Clip::new`] rejects, or if `poses` and `times`
        /// differ in length; [`Error::LengthMismatch`] if the poses differ in length.
        pub fn from_poses(
            times: &[f32],
            poses: &[Trs<'_>],
            interpolation: Interpolation,
        ) -> Result<Self, Error> {
            if interpolation == Interpolation::CubicSpline {
                return Err(Error::InvalidArgument {
                    what: "from_poses takes STEP or LINEAR; use ClipBuilder for CUBICSPLINE",
                });
            }
            if times.len() != poses.len() {
                return Err(Error::InvalidArgument {
                    what: "from_poses needs one pose per key time",
                });
            }
            super::check_times(times)?;
            let joints = poses.first().map_or(0, |p| p.len());
            for p in poses {
                crate::soa::expect_len("pose", joints, p.len())?;
            }
            let stride = crate::soa::row_stride(joints);
            let channels = ChannelKind::ALL.map(|kind| {
                let (first, comps) = (kind.first_component(), kind.components());
                let mut values = zeroed_rows(times.len() * comps, stride);
                let rows = floats_mut(&mut values).chunks_exact_mut(stride.max(1));
                let sources = poses
                    .iter()
                    .flat_map(|p| (0..comps).map(move |c| p.components().get(first + c).copied()));
                for (row, source) in rows.zip(sources) {
                    let source = source.unwrap_or_default();
                    if let Some(row) = row.get_mut(..source.len()) {
                        row.copy_from_slice(source);
                    }
                }
                OwnedChannel {
                    per_joint: None,
                    uniform: interpolation,
                    values,
                    in_tangents: Vec::new(),
                    out_tangents: Vec::new(),
                }
            });
            Ok(ClipBuf { joints, stride, times: times.to_vec(), channels })
        }
    }

    /// One animated property of one joint, as a glTF animation channel stores it.
    #[derive(Clone, Copy, Debug)]
    pub struct Track<'a> {
        /// The joint.
        pub joint: usize,
        /// The property.
        pub kind: ChannelKind,
        /// How to interpolate between the track's keys.
        pub interpolation: Interpolation,
        /// Key times: finite, strictly increasing, at least one.
        pub times: &'a [f32],
        /// Key values flattened, [`ChannelKind::components`] floats per value: one value per
        /// key, or for CUBICSPLINE three (in-tangent, value, out-tangent) per key, in glTF's
        /// order.
        pub values: &'a [f32],
    }

    /// Builds a [`ClipBuf`] from independent tracks, each with its own key times and
    /// interpolation (feature `alloc`).
    ///
    /// The clip's time axis is the union of all tracks' key times; each track is evaluated at
    /// every one of them (in f64, rounded once to f32), which reproduces its curve exactly:
    /// - STEP: the value holds until the track's next key;
    /// - LINEAR translation and scale: a point inserted on a line segment splits it into two
    ///   segments of the same line, at the same speed;
    /// - LINEAR rotation (slerp along the shortest path): slerp between two points of one
    ///   great-circle arc traces the same arc at the same angular speed; inserted keys keep the
    ///   sign the original segment's shortest path gives them, so the result has the same sign
    ///   too. (Exact for unit quaternions, which slerp assumes.)
    /// - CUBICSPLINE: a Hermite segment split at `t` is two Hermite segments with, at `t`, the
    ///   curve's value and its time derivative as both tangents (glTF tangents are time
    ///   derivatives); rotations are split as the raw 4-vector curve (stored unnormalised) and
    ///   normalised at sampling, as glTF specifies.
    ///
    /// Outside a track's key range its value is clamped to its first or last key, so the
    /// inserted keys there hold that value (CUBICSPLINE: with zero tangents; the first key's
    /// in-tangent and the last key's out-tangent, which glTF never uses, become zero when the
    /// clip extends past them).
    ///
    /// Joints without a track of a kind take the rest pose's value for it, as a constant in
    /// the kind's mode. If every track of a kind uses one mode, the clip uses it for every
    /// joint; a kind without tracks is STEP (the rest value, copied exactly). If tracks of one
    /// kind mix modes, nothing is converted: the kind keeps one mode per joint
    /// ([`Interpolations::PerJoint`]; joints without a track are STEP), which is exact for
    /// every combination (a STEP jump needs no doubled keys, and slerp never has to be
    /// approximated by a cubic), at the price of evaluating each mode present when sampling.
    /// A clip without any track has one key, at time 0, holding the rest pose.
    #[derive(Clone, Debug)]
    pub struct ClipBuilder<'a> {
        rest: Trs<'a>,
        tracks: Vec<Track<'a>>,
    }

    impl<'a> ClipBuilder<'a> {
        /// A builder for a skeleton whose rest pose (one element per joint) is `rest_pose`.
        pub fn new(rest_pose: Trs<'a>) -> Self {
            ClipBuilder { rest: rest_pose, tracks: Vec::new() }
        }

        /// Adds a track (checked by [`build`](Self::build)).
        pub fn track(&mut self, track: Track<'a>) -> &mut Self {
            self.tracks.push(track);
            self
        }

        /// The tracks added so far.
        pub fn tracks(&self) -> &[Track<'a>] {
            &self.tracks
        }

        /// Builds the clip.
        ///
        /// # Errors
        /// [`Error::InvalidTrack`] naming the first bad track (by the order tracks were added)
        /// if its joint is not a joint of the rest pose, its times are empty, not finite (NaN
        /// or ±∞) or not strictly increasing, its value count is not `keys · C` (`3 · keys · C`
        /// for CUBICSPLINE), or an earlier track already animates the same joint and kind.
        pub fn build(&self) -> Result<ClipBuf, Error> {
            let joints = self.rest.len();
            let mut seen = vec![0u8; joints];
            for (i, t) in self.tracks.iter().enumerate() {
                let bad = |what| Err(Error::InvalidTrack { track: i, what });
                if t.joint >= joints {
                    return bad("joint is not a joint of the rest pose");
                }
                if t.times.is_empty() {
                    return bad("no key times");
                }
                if t.times.iter().any(|x| !x.is_finite()) {
                    return bad("key times must be finite (no NaN or infinity)");
                }
                if t.times
                    .iter()
                    .zip(t.times.iter().skip(1))
                    .any(|(a, b)| a.partial_cmp(b) != Some(core::cmp::Ordering::Less))
                {
                    return bad("key times must be strictly increasing");
                }
                let per_key = t.kind.components()
                    * if t.interpolation == Interpolation::CubicSpline { 3 } else { 1 };
                if Some(t.values.len()) != t.times.len().checked_mul(per_key) {
                    return bad(
                        "value count does not match the key count (3 values per key for CUBICSPLINE)",
                    );
                }
                let bit = 1u8 << t.kind.index();
                let s = seen
                    .get_mut(t.joint)
                    .ok_or(Error::InvalidTrack { track: i, what: "joint out of range" })?;
                if *s & bit != 0 {
                    return bad("an earlier track animates the same joint and channel kind");
                }
                *s |= bit;
            }
            let mut times: Vec<f32> =
                self.tracks.iter().flat_map(|t| t.times.iter().copied()).collect();
            times.sort_by(f32::total_cmp);
            times.dedup();
            if times.is_empty() {
                times.push(0.0);
            }
            let stride = crate::soa::row_stride(joints);
            let channels = ChannelKind::ALL.map(|kind| self.channel(kind, &times, stride));
            Ok(ClipBuf { joints, stride, times, channels })
        }

        /// Evaluates every track of `kind` (and the rest pose for joints without one) at `times`.
        fn channel(&self, kind: ChannelKind, times: &[f32], stride: usize) -> OwnedChannel {
            let joints = self.rest.len();
            let comps = kind.components();
            let tracks: Vec<&Track<'a>> = self.tracks.iter().filter(|t| t.kind == kind).collect();
            let modes = tracks.iter().fold(0u8, |acc, t| acc | t.interpolation.bit());
            let uniform = match modes {
                0 => Some(Interpolation::Step),
                m if m == Interpolation::Step.bit() => Some(Interpolation::Step),
                m if m == Interpolation::Linear.bit() => Some(Interpolation::Linear),
                m if m == Interpolation::CubicSpline.bit() => Some(Interpolation::CubicSpline),
                _ => None,
            };
            let mut per_joint = uniform.is_none().then(|| vec![Interpolation::Step; joints]);
            let cubic = modes & Interpolation::CubicSpline.bit() != 0;
            let rows = times.len() * comps;
            let mut values = zeroed_rows(rows, stride);
            let (mut ins, mut outs) = if cubic {
                (zeroed_rows(rows, stride), zeroed_rows(rows, stride))
            } else {
                (Vec::new(), Vec::new())
            };
            let (values_f, ins_f, outs_f) =
                (floats_mut(&mut values), floats_mut(&mut ins), floats_mut(&mut outs));
            let at = |k: usize, c: usize, j: usize| (k * comps + c) * stride + j;
            // The rest pose for every joint first; tracks overwrite their joints.
            let first = kind.first_component();
            for c in 0..comps {
                let rest = self.rest.components().get(first + c).copied().unwrap_or_default();
                for (j, r) in rest.iter().enumerate() {
                    for k in 0..times.len() {
                        if let Some(v) = values_f.get_mut(at(k, c, j)) {
                            *v = *r;
                        }
                    }
                }
            }
            for t in tracks {
                if let Some(m) = per_joint.as_mut().and_then(|m| m.get_mut(t.joint)) {
                    *m = t.interpolation;
                }
                for (k, &time) in times.iter().enumerate() {
                    let key = evaluate(t, time);
                    let parts = key.value.iter().zip(&key.in_tangent).zip(&key.out_tangent);
                    for (c, ((value, in_tangent), out_tangent)) in parts.enumerate().take(comps) {
                        let i = at(k, c, t.joint);
                        if let Some(v) = values_f.get_mut(i) {
                            *v = *value as f32;
                        }
                        if let Some(v) = ins_f.get_mut(i) {
                            *v = *in_tangent as f32;
                        }
                        if let Some(v) = outs_f.get_mut(i) {
                            *v = *out_tangent as f32;
                        }
                    }
                }
            }
            OwnedChannel {
                per_joint,
                uniform: uniform.unwrap_or(Interpolation::Step),
                values,
                in_tangents: ins,
                out_tangents: outs,
            }
        }
    }

    /// A track's value and tangents at one time, in f64.
    struct Key {
        value: [f64; 4],
        in_tangent: [f64; 4],
        out_tangent: [f64; 4],
    }

    /// Component `c` of value `k` of the track (for CUBICSPLINE `part` 0 is the in-tangent,
    /// 1 the value, 2 the out-tangent; otherwise `part` is ignored).
    fn component(t: &Track<'_>, k: usize, part: usize, c: usize) -> f64 {
        let comps = t.kind.components();
        let i = if t.interpolation == Interpolation::CubicSpline {
            (3 * k + part) * comps + c
        } else {
            k * comps + c
        };
        f64::from(t.values.get(i).copied().unwrap_or(0.0))
    }

    fn value4(t: &Track<'_>, k: usize, part: usize) -> [f64; 4] {
        let comps = t.kind.components();
        core::array::from_fn(|c| if c < comps { component(t, k, part, c) } else { 0.0 })
    }

    /// `f` applied to the components of four 4-vectors, component by component.
    fn zip4(
        a: [f64; 4],
        b: [f64; 4],
        c: [f64; 4],
        d: [f64; 4],
        f: impl Fn(f64, f64, f64, f64) -> f64,
    ) -> [f64; 4] {
        let mut out = [0.0; 4];
        for ((((o, a), b), c), d) in out.iter_mut().zip(a).zip(b).zip(c).zip(d) {
            *o = f(a, b, c, d);
        }
        out
    }

    /// The track's curve at `time` (a key time of the clip), with the tangents a key there
    /// needs so that the clip reproduces the curve (see [`ClipBuilder`]).
    fn evaluate(t: &Track<'_>, time: f32) -> Key {
        let n = t.times.len();
        let zero = [0.0; 4];
        let first = t.times.first().copied().unwrap_or(0.0);
        let last = t.times.last().copied().unwrap_or(0.0);
        let cubic = t.interpolation == Interpolation::CubicSpline;
        let constant =
            |k: usize| Key { value: value4(t, k, 1), in_tangent: zero, out_tangent: zero };
        if n == 1 {
            return constant(0);
        }
        if time < first {
            return constant(0);
        }
        if time > last {
            return constant(n - 1);
        }
        // The key at or before `time`.
        let k = t.times.partition_point(|x| *x <= time).saturating_sub(1);
        let tk = t.times.get(k).copied().unwrap_or(first);
        if time == tk {
            // An original key: its own value and tangents, except the tangents glTF never uses
            // becoming zero where the clip extends past the track (the curve is constant there).
            let mut key = Key { value: value4(t, k, 1), in_tangent: zero, out_tangent: zero };
            if cubic {
                if k > 0 {
                    key.in_tangent = value4(t, k, 0);
                }
                if k + 1 < n {
                    key.out_tangent = value4(t, k, 2);
                }
            }
            return key;
        }
        // Strictly inside segment k..k+1.
        let t0 = f64::from(tk);
        let t1 = f64::from(t.times.get(k + 1).copied().unwrap_or(last));
        let d = t1 - t0;
        let s = (f64::from(time) - t0) / d;
        match t.interpolation {
            Interpolation::Step => constant(k),
            Interpolation::Linear => {
                let (a, b) = (value4(t, k, 1), value4(t, k + 1, 1));
                let value = if t.kind == ChannelKind::Rotation {
                    quat_slerp(Quat::from_xyzw(a), Quat::from_xyzw(b), s).to_xyzw()
                } else {
                    zip4(a, b, zero, zero, |a, b, _, _| a * (1.0 - s) + b * s)
                };
                Key { value, in_tangent: zero, out_tangent: zero }
            }
            Interpolation::CubicSpline => {
                let (v0, b0) = (value4(t, k, 1), value4(t, k, 2));
                let (a1, v1) = (value4(t, k + 1, 0), value4(t, k + 1, 1));
                let (s2, s3) = (s * s, s * s * s);
                let (h00, h10, h01, h11) =
                    (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
                // Derivatives with respect to s; divided by d for time.
                let (g00, g10, g01, g11) = (
                    6.0 * s2 - 6.0 * s,
                    3.0 * s2 - 4.0 * s + 1.0,
                    -6.0 * s2 + 6.0 * s,
                    3.0 * s2 - 2.0 * s,
                );
                let value = zip4(v0, b0, v1, a1, |v0, b0, v1, a1| {
                    h00 * v0 + d * h10 * b0 + h01 * v1 + d * h11 * a1
                });
                let slope = zip4(v0, b0, v1, a1, |v0, b0, v1, a1| {
                    (g00 * v0 + g01 * v1) / d + g10 * b0 + g11 * a1
                });
                Key { value, in_tangent: slope, out_tangent: slope }
            }
        }
    }
}
