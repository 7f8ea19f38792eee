//! Loaders for the quatlanes examples, tests and fuzzers: BVH motion capture and skinned
//! glTF 2.0 characters, read into plain arrays (no quatlanes types, so that the crate's
//! examples and its fuzzers can both use them).
//!
//! Malformed input is an error naming the problem (the line for BVH, the accessor or node
//! for glTF), never a panic.

pub mod bvh;
pub mod gltf_skin;
