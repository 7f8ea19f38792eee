//! 64-byte aligned, zero-initialised `f32` storage for the owned batch containers.

/// Sixteen floats on a 64-byte boundary: one AVX-512 vector, one cache line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Chunk(pub(crate) [f32; 16]);

/// The chunks' floats as one slice.
pub(crate) fn floats(chunks: &[Chunk]) -> &[f32] {
    // SAFETY: `Chunk` is `repr(C)` around `[f32; 16]` and its alignment (64) equals its size
    // (64 bytes), so it has no padding: `n` chunks are exactly `16 n` consecutive floats, and
    // the borrow of `chunks` covers them all.
    unsafe { core::slice::from_raw_parts(chunks.as_ptr().cast::<f32>(), chunks.len() * 16) }
}

/// The chunks' floats as one mutable slice.
pub(crate) fn floats_mut(chunks: &mut [Chunk]) -> &mut [f32] {
    // SAFETY: as in `floats`; the exclusive borrow of `chunks` makes the floats exclusive.
    unsafe { core::slice::from_raw_parts_mut(chunks.as_mut_ptr().cast::<f32>(), chunks.len() * 16) }
}

const _: () = assert!(core::mem::size_of::<Chunk>() == 64 && core::mem::align_of::<Chunk>() == 64);
