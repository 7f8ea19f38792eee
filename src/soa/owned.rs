//! Owned SoA containers (feature `alloc`): one allocation per batch, every component padded
//! to a multiple of 16 lanes (the widest backend) and starting on a 64-byte boundary.
//!
//! Components are staggered by at least one extra cache line, chosen so that no two
//! components of a batch start a multiple of 4096 bytes apart: the same element of each would
//! then sit in the same L1 set and alias in the 4 KiB store-to-load disambiguation. With one
//! line of stagger alone that happens whenever a component's padded length is 63 lines
//! modulo 64 (993 to 1 008 elements, 2 017 to 2 032, …): every component of the batch then
//! starts at the same address modulo 4096, and TRS → 3×4 into a batch of 1 000 took 2.4×
//! the time per element of a batch of 1 024 (the bench group `owned_lengths`).

use super::{Affines, AffinesMut, Mat3s, Mat3sMut, Mat4s, Mat4sMut, Quats, QuatsMut};
use super::{Trs, TrsMut, Vec2s, Vec2sMut, Vec3s, Vec3sMut};
use crate::lanes::aligned::{Chunk, floats, floats_mut};
use alloc::vec::Vec;

/// `K` components of `len` floats each, padded and aligned as the module says.
#[derive(Clone, Debug, PartialEq)]
struct Storage<const K: usize> {
    chunks: Vec<Chunk>,
    len: usize,
}

impl<const K: usize> Storage<K> {
    fn zeros(len: usize) -> Self {
        let stride = Self::stride(len);
        Storage { chunks: alloc::vec![Chunk::default(); stride * K], len }
    }

    /// Chunks from one component's start to the next: its padded length plus the stagger,
    /// the least of at least one chunk for which no two of the `K` components start a
    /// multiple of 64 chunks (4096 bytes) apart. An odd stride always qualifies, so the
    /// stagger is one or two chunks.
    fn stride(len: usize) -> usize {
        let mut stride = len.div_ceil(16) + 1;
        while (1..K).any(|k| (k * (stride % 64)).is_multiple_of(64)) {
            stride += 1;
        }
        stride
    }

    fn components(&self) -> [&[f32]; K] {
        let mut parts = self.chunks.chunks(Self::stride(self.len));
        core::array::from_fn(|_| {
            let part = parts.next().unwrap_or_default();
            floats(part).get(..self.len).unwrap_or_default()
        })
    }

    fn components_mut(&mut self) -> [&mut [f32]; K] {
        let len = self.len;
        let mut parts = self.chunks.chunks_mut(Self::stride(len));
        core::array::from_fn(|_| {
            let part = parts.next().unwrap_or_default();
            floats_mut(part).get_mut(..len).unwrap_or_default()
        })
    }
}

macro_rules! owned_batch {
    ($(#[$doc:meta])* $Buf:ident, $K:literal, $Ref:ident, $Mut:ident) => {
        $(#[$doc])*
        ///
        /// Storage is padded to a multiple of 16 elements per component and 64-byte aligned;
        /// [`Self::view`] and [`Self::view_mut`] give the batch views that kernels take.
        #[derive(Clone, Debug, PartialEq)]
        pub struct $Buf {
            storage: Storage<$K>,
        }

        impl $Buf {
            /// `len` elements with every component zero.
            pub fn zeros(len: usize) -> Self {
                $Buf { storage: Storage::zeros(len) }
            }
            /// From AoS rows, components in the order of the view's constructor.
            pub fn from_rows(rows: &[[f32; $K]]) -> Self {
                let mut b = Self::zeros(rows.len());
                for (k, c) in b.storage.components_mut().into_iter().enumerate() {
                    for (d, r) in c.iter_mut().zip(rows) {
                        *d = r.get(k).copied().unwrap_or_default();
                    }
                }
                b
            }
            /// Element `i` as an AoS row, or `None` past the end.
            pub fn row(&self, i: usize) -> Option<[f32; $K]> {
                let c = self.storage.components();
                if i >= self.len() {
                    return None;
                }
                Some(core::array::from_fn(|k| c.get(k).and_then(|c| c.get(i)).copied().unwrap_or_default()))
            }
            /// The number of elements.
            pub fn len(&self) -> usize {
                self.storage.len
            }
            /// True if there are no elements.
            pub fn is_empty(&self) -> bool {
                self.storage.len == 0
            }
            /// The read-only view kernels take.
            pub fn view(&self) -> $Ref<'_> {
                $Ref { c: self.storage.components() }
            }
            /// The mutable view kernels write.
            pub fn view_mut(&mut self) -> $Mut<'_> {
                $Mut { c: self.storage.components_mut() }
            }
        }
    };
}

owned_batch!(
    /// An owned batch of quaternions (components `x, y, z, w`).
    QuatBuf, 4, Quats, QuatsMut
);
owned_batch!(
    /// An owned batch of 3D vectors (components `x, y, z`).
    Vec3Buf, 3, Vec3s, Vec3sMut
);
owned_batch!(
    /// An owned batch of 2D vectors (components `x, y`).
    Vec2Buf, 2, Vec2s, Vec2sMut
);
owned_batch!(
    /// An owned batch of 3×3 matrices (column-major entries).
    Mat3Buf, 9, Mat3s, Mat3sMut
);
owned_batch!(
    /// An owned batch of 3×4 affine transforms (column-major entries, then translation).
    AffineBuf, 12, Affines, AffinesMut
);
owned_batch!(
    /// An owned batch of 4×4 matrices (column-major entries).
    Mat4Buf, 16, Mat4s, Mat4sMut
);
owned_batch!(
    /// An owned batch of TRS transforms (translation, rotation `[x, y, z, w]`, scale).
    TrsBuf, 10, Trs, TrsMut
);
