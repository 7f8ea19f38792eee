//! The example loading paths on arbitrary bytes: `bvh::parse_bytes` and `gltf_skin::load_glb`
//! return a value or an error, never panic, and never allocate without bound (libFuzzer's
//! memory limit catches that).
//!
//! Every input goes to both parsers as it is. It is also wrapped into a GLB container, the
//! bytes before the first NUL as the JSON chunk and the rest as the BIN chunk, so that mutating
//! a glTF JSON text (a corpus seed) reaches the loader's object, accessor and animation checks
//! rather than stopping at the container. A parsed BVH has every accessor called, in range
//! and past the end; a loaded character has its invariants checked.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quatlanes_assets::{bvh, gltf_skin};

fuzz_target!(|data: &[u8]| {
    if let Ok(b) = bvh::parse_bytes(data) {
        exercise_bvh(&b);
    }
    if let Ok(c) = gltf_skin::load_glb(data) {
        check_character(&c);
    }
    let (json, bin) = match data.iter().position(|b| *b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    if let Ok(c) = gltf_skin::load_glb(&glb(json, bin)) {
        check_character(&c);
    }
});

/// A GLB container: header, a JSON chunk (padded with spaces) and a BIN chunk (padded with
/// zeros), as the specification lays it out.
fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let (jl, bl) = (json.len() + pad(json.len()), bin.len() + pad(bin.len()));
    let total = 12 + 8 + jl + if bin.is_empty() { 0 } else { 8 + bl };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(jl as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.resize(out.len() + pad(json.len()), b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bl as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.resize(out.len() + pad(bin.len()), 0);
    }
    out
}

fn exercise_bvh(b: &bvh::Bvh) {
    assert_eq!(b.motion.len(), b.frame_count * b.channel_count, "motion size");
    assert!(b.frame_time.is_finite() && b.frame_time >= 0.0, "frame time {}", b.frame_time);
    let mut channels = 0;
    for (j, joint) in b.joints.iter().enumerate() {
        assert!(
            joint.parent.is_none_or(|p| p < j),
            "joint {j}'s parent {:?} is not before it",
            joint.parent
        );
        assert_eq!(joint.first_channel, channels, "joint {j}'s first channel");
        channels += joint.channels.len();
        let _ = (joint.euler(), joint.position_columns(), joint.rotation_channels().count());
    }
    assert_eq!(channels, b.channel_count, "channel count");
    let frames = b.frame_count.min(4);
    for f in (0..frames).chain([b.frame_count, b.frame_count + 1, usize::MAX]) {
        let row = b.frame(f);
        assert_eq!(row.is_some(), f < b.frame_count, "frame {f} of {}", b.frame_count);
        for j in (0..b.joints.len().min(64)).chain([b.joints.len(), usize::MAX]) {
            let _ = (b.joint_channels(j, f), b.local_translation(j, f), b.euler_degrees(j, f));
        }
    }
}

fn check_character(c: &gltf_skin::Character) {
    let s = &c.skeleton;
    let n = s.len();
    assert_eq!(c.inverse_binds.len(), s.skin_joints.len(), "one inverse bind per skin joint");
    for (i, p) in s.parents.iter().enumerate() {
        assert!(
            *p == gltf_skin::NONE || usize::from(*p) < i,
            "node {i}'s parent {p} is not before it"
        );
    }
    for j in &s.skin_joints {
        assert!(usize::from(*j) < n, "skin joint {j} of {n} nodes");
    }
    let joints = s.skin_joints.len();
    for slot in &c.mesh.joints {
        for j in slot {
            assert!(usize::from(*j) < joints.max(1), "vertex joint {j} of {joints}");
        }
    }
    for slot in c.mesh.joints1.iter().flatten() {
        for j in slot {
            assert!(usize::from(*j) < joints.max(1), "vertex joint {j} of {joints}");
        }
    }
    let vertices = c.mesh.positions.len();
    assert!(
        c.mesh.indices.iter().all(|i| (*i as usize) < vertices),
        "an index past {vertices} vertices"
    );
    assert_eq!(c.mesh.indices.len() % 3, 0, "triangles");
    let _ = format!("{c:?}");
}
