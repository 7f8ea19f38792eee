//! Layer 2: structure-of-arrays batches as borrowed views over caller-owned component slices.
//!
//! A view holds one `&[f32]` (or `&mut [f32]`) per component. Constructors check that every
//! component has the same length and return [`Error::LengthMismatch`] otherwise, so a view's
//! length is always well defined; batched operations then check that their views agree, once
//! per call, before any work.
//!
//! Any slices work, at any alignment. For speed, keep the components of one batch from
//! starting a multiple of 4 KiB apart, as the owned containers do: a kernel reads or writes
//! the same element of every component together, and components that far apart share L1
//! sets (TRS → 3×4 into such a batch of 1 000 elements took 2.4× its time per element at
//! 1 024, where the components were one cache line off).

// No reachable panic in the public entry points (issue 5): these lints prove it.
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use crate::Error;

#[cfg(feature = "glam")]
mod glam_interop;
#[cfg(feature = "alloc")]
mod owned;

#[cfg(feature = "alloc")]
pub use owned::{AffineBuf, Mat3Buf, Mat4Buf, QuatBuf, TrsBuf, Vec2Buf, Vec3Buf};

macro_rules! soa_views {
    (
        $(#[$doc:meta])*
        $Ref:ident, $Mut:ident, $what:literal, [$($c:ident),+ $(,)?]
    ) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug)]
        pub struct $Ref<'a> {
            pub(crate) c: [&'a [f32]; soa_views!(@count $($c)+)],
        }

        $(#[$doc])*
        ///
        /// The mutable form, written by batched operations.
        #[derive(Debug)]
        pub struct $Mut<'a> {
            pub(crate) c: [&'a mut [f32]; soa_views!(@count $($c)+)],
        }

        impl<'a> $Ref<'a> {
            /// A view over these component slices, which must all have the same length.
            #[allow(clippy::too_many_arguments)]
            pub fn new($($c: &'a [f32]),+) -> Result<Self, Error> {
                let c = [$($c),+];
                check_lengths($what, c.iter().map(|s| s.len()))?;
                Ok($Ref { c })
            }
            /// The number of elements.
            pub fn len(&self) -> usize {
                self.c[0].len()
            }
            /// True if there are no elements.
            pub fn is_empty(&self) -> bool {
                self.len() == 0
            }
            /// The component slices, in the order of [`Self::new`]'s arguments.
            pub fn components(&self) -> &[&'a [f32]] {
                &self.c
            }
        }

        impl<'a> $Mut<'a> {
            /// A view over these component slices, which must all have the same length.
            #[allow(clippy::too_many_arguments)]
            pub fn new($($c: &'a mut [f32]),+) -> Result<Self, Error> {
                let c = [$($c),+];
                check_lengths($what, c.iter().map(|s| s.len()))?;
                Ok($Mut { c })
            }
            /// The number of elements.
            pub fn len(&self) -> usize {
                self.c[0].len()
            }
            /// True if there are no elements.
            pub fn is_empty(&self) -> bool {
                self.len() == 0
            }
            /// A read-only view of the same data.
            pub fn as_ref(&self) -> $Ref<'_> {
                $Ref { c: self.c.each_ref().map(|s| &**s) }
            }
        }
    };
    (@count $($c:ident)+) => { 0 $(+ soa_views!(@one $c))+ };
    (@one $c:ident) => { 1 };
}

soa_views!(
    /// A batch of quaternions `w + x i + y j + z k`, one slice per component.
    Quats, QuatsMut, "quaternion components", [x, y, z, w]
);
soa_views!(
    /// A batch of 3D vectors or points, one slice per component.
    Vec3s, Vec3sMut, "vector components", [x, y, z]
);
soa_views!(
    /// A batch of 2D vectors or points, one slice per component.
    Vec2s, Vec2sMut, "vector components", [x, y]
);
soa_views!(
    /// A batch of 3×3 matrices, one slice per entry, in column-major order (glam's):
    /// `m00 m10 m20` is the first column, `m01 m11 m21` the second, `m02 m12 m22` the third.
    Mat3s, Mat3sMut, "matrix entries",
    [m00, m10, m20, m01, m11, m21, m02, m12, m22]
);
soa_views!(
    /// A batch of 3×4 affine transforms `[A | t]` (a 4×4 with last row `0 0 0 1`), one slice
    /// per entry, column-major like glam's `Affine3A`: the three columns of `A`, then `t`.
    Affines, AffinesMut, "affine entries",
    [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz]
);
soa_views!(
    /// A batch of 4×4 matrices, one slice per entry, column-major (glam's `Mat4`).
    Mat4s, Mat4sMut, "matrix entries",
    [m00, m10, m20, m30, m01, m11, m21, m31, m02, m12, m22, m32, m03, m13, m23, m33]
);

soa_views!(
    /// A batch of translation–rotation–scale transforms (the local pose of a skeleton):
    /// translation `tx ty tz`, rotation quaternion `rx ry rz rw` (`[x, y, z, w]`), scale
    /// `sx sy sz`. The transform is `T·R·S`: scale, then rotate, then translate.
    Trs, TrsMut, "transform components",
    [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz]
);

impl<'a> Trs<'a> {
    /// A pose from its three parts, which must have the same length.
    pub fn from_parts(t: Vec3s<'a>, r: Quats<'a>, s: Vec3s<'a>) -> Result<Self, Error> {
        expect_len("rotations", t.len(), r.len())?;
        expect_len("scales", t.len(), s.len())?;
        let ([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz]) = (t.c, r.c, s.c);
        Ok(Trs { c: [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] })
    }
    /// The translations.
    pub fn translation(&self) -> Vec3s<'a> {
        let [tx, ty, tz, ..] = self.c;
        Vec3s { c: [tx, ty, tz] }
    }
    /// The rotations.
    pub fn rotation(&self) -> Quats<'a> {
        let [_, _, _, rx, ry, rz, rw, ..] = self.c;
        Quats { c: [rx, ry, rz, rw] }
    }
    /// The scales.
    pub fn scale(&self) -> Vec3s<'a> {
        let [.., sx, sy, sz] = self.c;
        Vec3s { c: [sx, sy, sz] }
    }
}

impl<'a> TrsMut<'a> {
    /// A pose from its three parts, which must have the same length.
    pub fn from_parts(t: Vec3sMut<'a>, r: QuatsMut<'a>, s: Vec3sMut<'a>) -> Result<Self, Error> {
        expect_len("rotations", t.len(), r.len())?;
        expect_len("scales", t.len(), s.len())?;
        let ([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz]) = (t.c, r.c, s.c);
        Ok(TrsMut { c: [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] })
    }
    /// The three parts, to write separately.
    pub fn split(self) -> (Vec3sMut<'a>, QuatsMut<'a>, Vec3sMut<'a>) {
        let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = self.c;
        (
            Vec3sMut { c: [tx, ty, tz] },
            QuatsMut { c: [rx, ry, rz, rw] },
            Vec3sMut { c: [sx, sy, sz] },
        )
    }
}

/// `Ok` if every length is the same.
fn check_lengths(what: &'static str, mut lens: impl Iterator<Item = usize>) -> Result<(), Error> {
    let Some(first) = lens.next() else { return Ok(()) };
    for found in lens {
        if found != first {
            return Err(Error::LengthMismatch { what, expected: first, found });
        }
    }
    Ok(())
}

/// `Ok` if a batch argument has the length the operation needs.
pub(crate) fn expect_len(what: &'static str, expected: usize, found: usize) -> Result<(), Error> {
    if expected == found { Ok(()) } else { Err(Error::LengthMismatch { what, expected, found }) }
}

/// Floats from the start of one row of `len` floats to the next, for rows that are read or
/// written together (a clip's key rows, the crowd frame's scratch components): whole 64-byte
/// lines, one more where they would be a multiple of 1 KiB, so that rows a multiple of 4 KiB
/// apart do not all fall into the same few L1 sets. Saturates instead of overflowing.
pub(crate) const fn row_stride(len: usize) -> usize {
    let lines = len.saturating_add(15) / 16;
    let lines = if lines > 0 && lines.is_multiple_of(16) { lines + 1 } else { lines };
    lines.saturating_mul(16)
}

/// The first `e` floats of each of the first `K` components of `region`, laid out
/// `stride` floats apart (a scratch buffer's or a tile's components).
#[inline(always)]
pub(crate) fn components<const K: usize>(region: &[f32], stride: usize, e: usize) -> [&[f32]; K] {
    let mut parts = region.chunks(stride.max(1));
    core::array::from_fn(|_| parts.next().unwrap_or_default().get(..e).unwrap_or_default())
}

/// The mutable form of [`components`].
#[inline(always)]
pub(crate) fn components_mut<const K: usize>(
    region: &mut [f32],
    stride: usize,
    e: usize,
) -> [&mut [f32]; K] {
    let mut parts = region.chunks_mut(stride.max(1));
    core::array::from_fn(|_| parts.next().unwrap_or_default().get_mut(..e).unwrap_or_default())
}
