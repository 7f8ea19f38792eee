//! The integration tests, as one test binary: every `tests/<topic>.rs` is a module of it.
//!
//! One binary instead of one per file: `tests/common` and the dev-dependencies' generic code
//! (proptest's strategies above all) are compiled and linked once rather than per file, which
//! CI does four times over (x86-64, aarch64, wasm32-wasip1 with and without simd128), and
//! libtest balances all the tests over the cores at once. Run one file's tests with a filter:
//! `cargo test --test suite kernels_quat::`.

mod common;

mod determinism_digest;
mod fuzz_regressions;
mod kernels_axis_angle;
mod kernels_euler;
mod kernels_interpolate;
mod kernels_quat;
mod kernels_rotation;
mod kernels_transform;
mod kernels_trig;
mod miri;
mod reference_axis_angle;
mod reference_dual_quat;
mod reference_euler;
mod reference_interpolate;
mod reference_quaternion;
mod reference_scipy;
mod reference_skeleton;
mod reference_skinning;
mod reference_transform;
mod skeleton_blending;
mod skeleton_crowd_frame;
mod skeleton_ik;
mod skeleton_local_to_model;
mod skeleton_sampled_blending;
mod skeleton_sampling;
mod skeleton_skinning;
mod soa;
