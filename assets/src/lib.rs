//! Content for the quatlanes examples, tests, benchmarks and fuzzers: loaders for BVH motion
//! capture and skinned glTF 2.0 characters, and procedural skeletons, clips and meshes, all as
//! plain arrays (no quatlanes types, so that the crate's examples, benches and fuzzers can
//! all use them and the tests stay independent of what they test).
//!
//! Malformed input is an error naming the problem (the line for BVH, the accessor or node
//! for glTF), never a panic.

pub mod bvh;
pub mod gltf_skin;
pub mod procedural;
