//! Vertex streams for the skinning jobs (SoA views or strided AoS), and the checks shared by
//! linear blend and dual-quaternion skinning.

use crate::Error;
use crate::lanes::{MAX_LANES, Simd};
use crate::soa::{Vec3s, Vec3sMut, expect_len};
use core::cell::Cell;

/// A read-only stream of one 3D vector per vertex: SoA component slices (the fast path) or
/// strided AoS floats (an interleaved vertex buffer).
#[derive(Clone, Copy, Debug)]
pub enum Vec3Stream<'a> {
    /// One slice per component.
    Soa(Vec3s<'a>),
    /// `x y z` at a fixed stride in one slice of floats.
    Strided(Strided<'a>),
}

/// A stream of one 3D vector per vertex that a job writes: SoA component slices or strided
/// AoS floats.
#[derive(Debug)]
pub enum Vec3StreamMut<'a> {
    /// One slice per component.
    Soa(Vec3sMut<'a>),
    /// `x y z` at a fixed stride in one slice of floats (possibly shared with other
    /// streams, see [`StridedMut::interleaved`]).
    Strided(StridedMut<'a>),
}

impl Vec3Stream<'_> {
    /// The number of vectors.
    pub fn len(&self) -> usize {
        match self {
            Vec3Stream::Soa(v) => v.len(),
            Vec3Stream::Strided(v) => v.len,
        }
    }
    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Vec3StreamMut<'_> {
    /// The number of vectors.
    pub fn len(&self) -> usize {
        match self {
            Vec3StreamMut::Soa(v) => v.len(),
            Vec3StreamMut::Strided(v) => v.len,
        }
    }
    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl<'a> From<Vec3s<'a>> for Vec3Stream<'a> {
    fn from(v: Vec3s<'a>) -> Self {
        Vec3Stream::Soa(v)
    }
}
impl<'a> From<Strided<'a>> for Vec3Stream<'a> {
    fn from(v: Strided<'a>) -> Self {
        Vec3Stream::Strided(v)
    }
}
impl<'a> From<Vec3sMut<'a>> for Vec3StreamMut<'a> {
    fn from(v: Vec3sMut<'a>) -> Self {
        Vec3StreamMut::Soa(v)
    }
}
impl<'a> From<StridedMut<'a>> for Vec3StreamMut<'a> {
    fn from(v: StridedMut<'a>) -> Self {
        Vec3StreamMut::Strided(v)
    }
}

/// `len` vectors in `data`: vector `i` is `data[offset + i·stride ..][..3]` (`x y z`). The
/// stride counts floats, not bytes.
#[derive(Clone, Copy, Debug)]
pub struct Strided<'a> {
    data: &'a [f32],
    offset: usize,
    stride: usize,
    len: usize,
}

/// Checks a strided layout: stride at least 3, and the last vector inside `data_len`.
fn check_strided(data_len: usize, offset: usize, stride: usize, len: usize) -> Result<(), Error> {
    if stride < 3 {
        return Err(Error::InvalidArgument {
            what: "a strided vertex stream needs a stride of at least 3 floats",
        });
    }
    let Some(last) = len.checked_sub(1) else { return Ok(()) };
    let end =
        last.checked_mul(stride).and_then(|x| x.checked_add(offset)).and_then(|x| x.checked_add(3));
    match end {
        Some(end) if end <= data_len => Ok(()),
        _ => Err(Error::InvalidArgument {
            what: "a strided vertex stream runs past the end of its data",
        }),
    }
}

impl<'a> Strided<'a> {
    /// `len` vectors at `offset + i·stride` in `data`. [`Error::InvalidArgument`] if
    /// `stride < 3` or the last vector does not fit in `data`.
    pub fn new(data: &'a [f32], offset: usize, stride: usize, len: usize) -> Result<Self, Error> {
        check_strided(data.len(), offset, stride, len)?;
        Ok(Strided { data, offset, stride, len })
    }
    /// The number of vectors.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// `len` vectors in a slice of floats that a job writes, at `offset + i·stride`. Several
/// streams may share one buffer ([`interleaved`](Self::interleaved)): writes go through
/// [`Cell`]s, so overlapping streams are memory-safe (the job writing later wins).
#[derive(Clone, Copy, Debug)]
pub struct StridedMut<'a> {
    data: &'a [Cell<f32>],
    offset: usize,
    stride: usize,
    len: usize,
}

impl<'a> StridedMut<'a> {
    /// `len` vectors at `offset + i·stride` in `data`. [`Error::InvalidArgument`] if
    /// `stride < 3` or the last vector does not fit in `data`.
    pub fn new(
        data: &'a mut [f32],
        offset: usize,
        stride: usize,
        len: usize,
    ) -> Result<Self, Error> {
        check_strided(data.len(), offset, stride, len)?;
        Ok(StridedMut { data: Cell::from_mut(data).as_slice_of_cells(), offset, stride, len })
    }

    /// `N` streams interleaved in one vertex buffer, one per offset (for example positions at
    /// 0 and normals at 3 in a buffer of stride 8), each of `len` vectors. Errors as for
    /// [`new`](Self::new), for any of the offsets.
    pub fn interleaved<const N: usize>(
        data: &'a mut [f32],
        stride: usize,
        len: usize,
        offsets: [usize; N],
    ) -> Result<[Self; N], Error> {
        for o in offsets {
            check_strided(data.len(), o, stride, len)?;
        }
        let data: &'a [Cell<f32>] = Cell::from_mut(data).as_slice_of_cells();
        Ok(offsets.map(|offset| StridedMut { data, offset, stride, len }))
    }

    /// The number of vectors.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Vectors `i..end` (at most one chunk) as three lane vectors, zero-padded.
#[inline(always)]
pub(super) fn load3<S: Simd>(s: S, src: &Vec3Stream<'_>, i: usize, end: usize) -> [S::V; 3] {
    match src {
        Vec3Stream::Soa(v) => {
            let [x, y, z] = v.c;
            [
                s.load(x.get(i..end).unwrap_or_default()),
                s.load(y.get(i..end).unwrap_or_default()),
                s.load(z.get(i..end).unwrap_or_default()),
            ]
        }
        Vec3Stream::Strided(st) => {
            let mut buf = [[0.0f32; MAX_LANES]; 3];
            for l in 0..(end - i).min(S::LANES).min(MAX_LANES) {
                let at = st.offset + (i + l) * st.stride;
                for (c, b) in buf.iter_mut().enumerate() {
                    if let (Some(b), Some(x)) = (b.get_mut(l), st.data.get(at + c)) {
                        *b = *x;
                    }
                }
            }
            let [x, y, z] = &buf;
            [s.load(x), s.load(y), s.load(z)]
        }
    }
}

/// Writes lanes `0..end - i` of `v` to vectors `i..end` of `dst`.
#[inline(always)]
pub(super) fn store3<S: Simd>(
    s: S,
    dst: &mut Vec3StreamMut<'_>,
    i: usize,
    end: usize,
    v: [S::V; 3],
) {
    match dst {
        Vec3StreamMut::Soa(d) => {
            for (c, v) in d.c.iter_mut().zip(v) {
                s.store(v, c.get_mut(i..end).unwrap_or_default());
            }
        }
        Vec3StreamMut::Strided(st) => {
            let mut buf = [[0.0f32; MAX_LANES]; 3];
            for (b, v) in buf.iter_mut().zip(v) {
                s.store(v, b);
            }
            for l in 0..(end - i).min(S::LANES).min(MAX_LANES) {
                let at = st.offset + (i + l) * st.stride;
                for (c, b) in buf.iter().enumerate() {
                    if let (Some(b), Some(x)) = (b.get(l), st.data.get(at + c)) {
                        x.set(*b);
                    }
                }
            }
        }
    }
}

const JOINT_SLOTS: [&str; 8] = [
    "joints[0]",
    "joints[1]",
    "joints[2]",
    "joints[3]",
    "joints[4]",
    "joints[5]",
    "joints[6]",
    "joints[7]",
];
const WEIGHT_SLOTS: [&str; 8] = [
    "weights[0]",
    "weights[1]",
    "weights[2]",
    "weights[3]",
    "weights[4]",
    "weights[5]",
    "weights[6]",
    "weights[7]",
];

/// The length checks shared by the skinning jobs, in their documented order: `K ≥ 1`;
/// every output and optional stream as long as `positions` (`n`); every joint and weight
/// slot of length `n`.
pub(super) fn validate_lengths<const K: usize>(
    positions: &Vec3Stream<'_>,
    out_positions: &Vec3StreamMut<'_>,
    normals: Option<&(Vec3Stream<'_>, Vec3StreamMut<'_>)>,
    tangents: Option<&(Vec3Stream<'_>, Vec3StreamMut<'_>)>,
    joints: &[&[u16]; K],
    weights: &[&[f32]; K],
) -> Result<(), Error> {
    if K == 0 {
        return Err(Error::InvalidArgument {
            what: "skinning needs at least one influence per vertex",
        });
    }
    let n = positions.len();
    expect_len("out_positions", n, out_positions.len())?;
    if let Some((a, b)) = normals {
        expect_len("normals", n, a.len())?;
        expect_len("out_normals", n, b.len())?;
    }
    if let Some((a, b)) = tangents {
        expect_len("tangents", n, a.len())?;
        expect_len("out_tangents", n, b.len())?;
    }
    for (k, j) in joints.iter().enumerate() {
        expect_len(JOINT_SLOTS.get(k).copied().unwrap_or("joints"), n, j.len())?;
    }
    for (k, w) in weights.iter().enumerate() {
        expect_len(WEIGHT_SLOTS.get(k).copied().unwrap_or("weights"), n, w.len())?;
    }
    Ok(())
}

/// Every joint index below `palette_len`; the first bad one (vertex by vertex, then slot by
/// slot) is reported.
pub(super) fn validate_joints<const K: usize>(
    palette_len: usize,
    joints: &[&[u16]; K],
) -> Result<(), Error> {
    let n = joints.iter().map(|j| j.len()).max().unwrap_or(0);
    // Fast check (vectorises); only on failure find the first bad vertex in the documented
    // order. Indices up to `u16::MAX` fit any palette longer than that.
    if n == 0 {
        return Ok(());
    }
    if let Some(last) = palette_len.checked_sub(1) {
        let last = u16::try_from(last).unwrap_or(u16::MAX);
        if joints.iter().all(|j| all_at_most(j, last)) {
            return Ok(());
        }
    }
    for vertex in 0..n {
        for (influence, j) in joints.iter().enumerate() {
            let joint = usize::from(j.get(vertex).copied().unwrap_or(0));
            if joint >= palette_len {
                return Err(Error::JointIndexOutOfRange { vertex, influence, joint });
            }
        }
    }
    Ok(())
}

/// Whether every index is at most `last`: an OR of `j − last` saturated at 0, a plain
/// reduction that the loop vectoriser turns into `psubusw` and `por` even on SSE2. (The
/// running maximum this replaces, written as sixteen lanes by hand, compiled partly to
/// scalar compares: 7 % of a 10 000-vertex LBS job.)
fn all_at_most(j: &[u16], last: u16) -> bool {
    j.iter().fold(0, |m, x| m | x.saturating_sub(last)) == 0
}

/// Slot `k`'s slice of vertices `i..end`, for every slot.
#[inline(always)]
pub(super) fn chunk_of<'a, T, const K: usize>(
    slots: &[&'a [T]; K],
    i: usize,
    end: usize,
) -> [&'a [T]; K] {
    let mut out: [&'a [T]; K] = [&[]; K];
    for (o, s) in out.iter_mut().zip(slots) {
        *o = s.get(i..end).unwrap_or_default();
    }
    out
}
