//! The glTF skin loader on the shipped characters (CesiumMan.glb, Fox.glb), on targeted
//! malformations of them, and on many corrupted, truncated and random inputs (never a panic).

use gltf::json::Value;
use quatlanes_assets::gltf_skin::{
    Character, GltfError, Interpolation, NONE, Path, load_glb, load_path,
};

const CESIUM: &[u8] = include_bytes!("../data/CesiumMan.glb");
const FOX: &[u8] = include_bytes!("../data/Fox.glb");

// ---------------------------------------------------------------------------------------------
// f64 helpers (plain math, no quatlanes)

type M4 = [f64; 16]; // column-major

fn mul(a: &M4, b: &M4) -> M4 {
    let mut r = [0.0; 16];
    for c in 0..4 {
        for row in 0..4 {
            r[4 * c + row] = (0..4).map(|k| a[4 * k + row] * b[4 * c + k]).sum();
        }
    }
    r
}

fn trs(t: [f32; 3], q: [f32; 4], s: [f32; 3]) -> M4 {
    let [x, y, z, w] = q.map(f64::from);
    let n = (x * x + y * y + z * z + w * w).sqrt();
    let (x, y, z, w) = (x / n, y / n, z / n, w / n);
    let rot = [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w)],
        [2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w)],
        [2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y)],
    ];
    let mut m = [0.0; 16];
    for (c, col) in rot.iter().enumerate() {
        for (r, v) in col.iter().enumerate() {
            m[4 * c + r] = v * f64::from(s[c]);
        }
    }
    m[12] = f64::from(t[0]);
    m[13] = f64::from(t[1]);
    m[14] = f64::from(t[2]);
    m[15] = 1.0;
    m
}

fn to_f64(m: &[f32; 16]) -> M4 {
    m.map(f64::from)
}

/// Rest-pose world (scene-space) transform of every skeleton node.
fn rest_world(ch: &Character) -> Vec<M4> {
    let sk = &ch.skeleton;
    let mut world: Vec<M4> = Vec::with_capacity(sk.len());
    for i in 0..sk.len() {
        let local = match &sk.rest_matrix[i] {
            Some(m) => to_f64(m),
            None => trs(sk.translations[i], sk.rotations[i], sk.scales[i]),
        };
        let w = match sk.parents[i] {
            NONE => local,
            p => {
                assert!((p as usize) < i, "parent {p} of node {i} does not come first");
                mul(&world[p as usize], &local)
            }
        };
        world.push(w);
    }
    world
}

fn max_diff(a: &M4, b: &M4) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

const I4: M4 = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

// ---------------------------------------------------------------------------------------------
// GLB surgery for the malformed-file tests

fn split(glb: &[u8]) -> (Value, Vec<u8>) {
    let u32_at = |i: usize| u32::from_le_bytes(glb[i..i + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let json: Value = gltf::json::deserialize::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin_len = u32_at(bin_at);
    assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
    (json, glb[bin_at + 8..bin_at + 8 + bin_len].to_vec())
}

fn build(json: &Value, bin: Option<&[u8]>) -> Vec<u8> {
    let mut j = gltf::json::serialize::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.map(<[u8]>::to_vec);
    if let Some(b) = &mut b {
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
    }
    let total = 12 + 8 + j.len() + b.as_ref().map_or(0, |b| 8 + b.len());
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    if let Some(b) = &b {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(b);
    }
    out
}

/// Loads `base` after `edit` changed its JSON and BIN chunk.
fn edited(
    base: &[u8],
    edit: impl FnOnce(&mut Value, &mut Vec<u8>),
) -> Result<Character, GltfError> {
    let (mut json, mut bin) = split(base);
    edit(&mut json, &mut bin);
    load_glb(&build(&json, Some(&bin)))
}

fn error_of(r: Result<Character, GltfError>) -> String {
    match r {
        Ok(_) => panic!("expected an error, the file loaded"),
        Err(e) => {
            assert_eq!(e.to_string(), e.message());
            e.to_string()
        }
    }
}

fn assert_mentions(message: &str, words: &[&str]) {
    for w in words {
        assert!(message.contains(w), "error {message:?} does not mention {w:?}");
    }
}

fn num(v: &Value) -> usize {
    v.as_u64().unwrap() as usize
}

/// Byte position of accessor `a`'s first element in the BIN chunk, and its stride.
fn accessor_at(json: &Value, a: usize) -> (usize, usize) {
    let acc = &json["accessors"][a];
    let view = &json["bufferViews"][num(&acc["bufferView"])];
    let start = view.get("byteOffset").map_or(0, num) + acc.get("byteOffset").map_or(0, num);
    (start, view.get("byteStride").map_or(0, num))
}

// ---------------------------------------------------------------------------------------------
// The shipped characters

#[test]
fn cesium_man() {
    let ch = load_glb(CESIUM).unwrap();
    let sk = &ch.skeleton;
    assert_eq!(sk.skin_joints.len(), 19);
    assert_eq!(ch.inverse_binds.len(), 19);
    assert_eq!(sk.len(), 21, "19 joints + Z_UP + Armature");
    assert_eq!(&sk.names[..3], ["Z_UP", "Armature", "Skeleton_torso_joint_1"]);
    assert_eq!(&sk.parents[..3], [NONE, 0, 1]);
    assert_eq!(&sk.gltf_nodes[..3], [0, 1, 3]);
    assert_eq!(sk.skin_joint_of_node[..3], [NONE, NONE, 0]);
    assert_eq!(sk.rest_matrix[0], None, "Z_UP's matrix is an exact rotation");
    assert_eq!(sk.rest_matrix[1], None, "Armature's matrix is an exact rotation");
    assert!(!sk.gltf_nodes.contains(&2), "the mesh node is not part of the skeleton");
    assert_eq!(ch.mesh_node, 2);
    assert_eq!(ch.skin, 0);
    for (j, &node) in sk.skin_joints.iter().enumerate() {
        assert_eq!(sk.skin_joint_of_node[node as usize] as usize, j);
    }
    for (i, &p) in sk.parents.iter().enumerate() {
        assert!(p == NONE || (p as usize) < i);
    }

    // The matrix nodes' TRS reproduce their matrices.
    let (json, _) = split(CESIUM);
    for (i, g) in [(0usize, 0usize), (1, 1)] {
        let m: Vec<f64> = json["nodes"][g]["matrix"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let m: M4 = m.try_into().unwrap();
        let d = max_diff(&trs(sk.translations[i], sk.rotations[i], sk.scales[i]), &m);
        assert!(d < 1e-6, "node {i}: TRS differs from the matrix by {d}");
    }

    let mesh = &ch.mesh;
    assert_eq!(mesh.positions.len(), 3273);
    assert_eq!(mesh.normals.as_ref().map(Vec::len), Some(3273));
    assert_eq!(mesh.joints.len(), 3273);
    assert_eq!(mesh.weights.len(), 3273);
    assert_eq!(mesh.joints1, None);
    assert_eq!(mesh.weights1, None);
    assert_eq!(mesh.indices.len(), 14016);
    assert_eq!(mesh.indices.len() / 3, 4672);
    assert_eq!(mesh.primitives.len(), 1);
    assert!(mesh.primitives[0].indexed);
    assert!(mesh.indices.iter().all(|&i| i < 3273));
    assert!(mesh.joints.iter().flatten().all(|&j| j < 19));
    for (v, w) in mesh.weights.iter().enumerate() {
        let sum: f64 = w.iter().map(|&x| f64::from(x)).sum();
        assert!((sum - 1.0).abs() < 1e-6, "vertex {v}: weights sum to {sum}");
    }
    let top = mesh.positions.iter().map(|p| p[2]).fold(f32::MIN, f32::max);
    assert!((top - 1.5065).abs() < 1e-3, "the figure is z-up in mesh space, 1.5 tall: {top}");

    assert_eq!(ch.animations.len(), 1);
    let anim = &ch.animations[0];
    assert_eq!(anim.name, None);
    assert_eq!(anim.channels.len(), 57);
    for path in [Path::Translation, Path::Rotation, Path::Scale] {
        assert_eq!(anim.channels.iter().filter(|c| c.path == path).count(), 19);
    }
    for c in &anim.channels {
        assert_eq!(c.interpolation, Interpolation::Linear);
        assert_eq!(c.times.len(), 48);
        assert!((c.times[0] - 0.041667).abs() < 1e-5, "first key at {}", c.times[0]);
        assert!((c.times[47] - 2.0).abs() < 1e-6);
        assert_eq!(c.values.len(), 48 * c.path.components());
        assert_ne!(sk.skin_joint_of_node[c.node as usize], NONE, "only joints are animated");
    }
    let (start, end) = anim.time_range().unwrap();
    assert!((start - 0.041667).abs() < 1e-5 && (end - 2.0).abs() < 1e-6);
}

#[test]
fn fox() {
    let ch = load_glb(FOX).unwrap();
    let sk = &ch.skeleton;
    assert_eq!(sk.skin_joints.len(), 24);
    assert_eq!(ch.inverse_binds.len(), 24);
    assert_eq!(sk.len(), 25, "24 joints + the non-joint root");
    assert_eq!(&sk.names[..2], ["root", "_rootJoint"]);
    assert_eq!(&sk.parents[..2], [NONE, 0]);
    assert_eq!(sk.skin_joint_of_node[0], NONE);
    assert_eq!(sk.skin_joints[0], 1);
    assert_eq!(ch.mesh_node, 1);

    let mesh = &ch.mesh;
    assert_eq!(mesh.positions.len(), 1728);
    assert_eq!(mesh.normals, None);
    assert_eq!(mesh.joints.len(), 1728);
    assert_eq!(mesh.weights.len(), 1728);
    assert_eq!(mesh.indices, (0..1728).collect::<Vec<u32>>());
    assert_eq!(mesh.indices.len() / 3, 576);
    assert!(!mesh.primitives[0].indexed);
    assert!(mesh.joints.iter().flatten().all(|&j| j < 24));

    let names: Vec<_> = ch.animations.iter().map(|a| a.name.as_deref().unwrap()).collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    for (anim, (keys, duration)) in
        ch.animations.iter().zip([(83, 3.417), (18, 0.708), (25, 1.158)])
    {
        assert_eq!(anim.channels.len(), 21);
        let mut targets: Vec<u16> = anim.channels.iter().map(|c| c.node).collect();
        targets.sort_unstable();
        targets.dedup();
        assert_eq!(targets.len(), 20, "20 nodes animated");
        for c in &anim.channels {
            assert_eq!(c.interpolation, Interpolation::Linear);
            assert_eq!(c.times.len(), keys);
            assert!(matches!(c.path, Path::Rotation | Path::Translation));
            assert_eq!(c.values.len(), keys * c.path.components());
        }
        let (start, end) = anim.time_range().unwrap();
        assert_eq!(start, 0.0);
        assert!((f64::from(end) - duration).abs() < 1e-3, "{:?} ends at {end}", anim.name);
    }
}

#[test]
fn fox_rest_pose_is_bind_pose() {
    let ch = load_glb(FOX).unwrap();
    let world = rest_world(&ch);
    for (j, (&node, ib)) in ch.skeleton.skin_joints.iter().zip(&ch.inverse_binds).enumerate() {
        let skin = mul(&world[node as usize], &to_f64(ib));
        // Rotation part to 1e-5; translation (centimetres, the fox is 170 long) to 1e-3.
        let rot = (0..3).flat_map(|c| (0..3).map(move |r| 4 * c + r));
        let drot = rot.map(|k| (skin[k] - I4[k]).abs()).fold(0.0, f64::max);
        let dt = (12..15).map(|k| skin[k].abs()).fold(0.0, f64::max);
        assert!(
            drot < 1e-5 && dt < 1e-3,
            "joint {j}: world · inverse bind is off identity by {drot} / {dt}"
        );
        assert_eq!([skin[3], skin[7], skin[11], skin[15]], [0.0, 0.0, 0.0, 1.0]);
    }
}

#[test]
fn load_path_reads_files_and_names_them() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/");
    let ch = load_path(format!("{dir}CesiumMan.glb")).unwrap();
    assert_eq!(ch, load_glb(CESIUM).unwrap());
    let e = load_path(format!("{dir}missing.glb")).unwrap_err().to_string();
    assert_mentions(&e, &["missing.glb", "cannot read"]);
    let e = load_path(format!("{dir}131_01.bvh")).unwrap_err().to_string();
    assert_mentions(&e, &["131_01.bvh", "not a GLB file"]);
}

// ---------------------------------------------------------------------------------------------
// Supported variations

#[test]
fn sparse_accessor_overrides_elements() {
    let plain = load_glb(FOX).unwrap();
    let ch = edited(FOX, |json, bin| {
        // Vertices 0 and 5 of POSITION (accessor 0) replaced through a sparse section.
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let at = bin.len();
        for i in [0u16, 5] {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        for v in [1.0f32, 2.0, 3.0, -4.0, -5.0, -6.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
        json["buffers"][0]["byteLength"] = Value::from(bin.len());
        let views = json["bufferViews"].as_array_mut().unwrap();
        views.push(gltf::json::deserialize::from_str(&format!(r#"{{"buffer":0,"byteOffset":{at},"byteLength":4}}"#)).unwrap());
        views.push(gltf::json::deserialize::from_str(&format!(r#"{{"buffer":0,"byteOffset":{},"byteLength":24}}"#, at + 4)).unwrap());
        let n = views.len();
        json["accessors"][0]["sparse"] = gltf::json::deserialize::from_str(&format!(
            r#"{{"count":2,"indices":{{"bufferView":{},"componentType":5123}},"values":{{"bufferView":{}}}}}"#,
            n - 2,
            n - 1
        ))
        .unwrap();
    })
    .unwrap();
    let (a, b) = (&plain.mesh.positions, &ch.mesh.positions);
    assert_eq!(b[0], [1.0, 2.0, 3.0]);
    assert_eq!(b[5], [-4.0, -5.0, -6.0]);
    for i in (1..a.len()).filter(|&i| i != 5) {
        assert_eq!(a[i], b[i]);
    }
}

#[test]
fn sparse_accessor_without_buffer_view_is_zeros_then_values() {
    // A translation output of Walk (sampler 2's output is a rotation; find a translation one).
    let ch = edited(FOX, |json, bin| {
        let ch = json["animations"][1]["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["target"]["path"] == "translation")
            .unwrap()
            .clone();
        let s = num(&ch["sampler"]);
        let out = num(&json["animations"][1]["samplers"][s]["output"]);
        let keys = num(&json["accessors"][out]["count"]);
        let at = bin.len();
        bin.extend_from_slice(&1u32.to_le_bytes());
        for v in [7.0f32, 8.0, 9.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
        json["buffers"][0]["byteLength"] = Value::from(bin.len());
        let views = json["bufferViews"].as_array_mut().unwrap();
        views.push(gltf::json::deserialize::from_str(&format!(r#"{{"buffer":0,"byteOffset":{at},"byteLength":4}}"#)).unwrap());
        views.push(gltf::json::deserialize::from_str(&format!(r#"{{"buffer":0,"byteOffset":{},"byteLength":12}}"#, at + 4)).unwrap());
        let n = views.len();
        let acc = json["accessors"].as_array_mut().unwrap();
        acc.push(gltf::json::deserialize::from_str(&format!(
            r#"{{"componentType":5126,"type":"VEC3","count":{keys},"sparse":{{"count":1,"indices":{{"bufferView":{},"componentType":5125}},"values":{{"bufferView":{}}}}}}}"#,
            n - 2,
            n - 1
        ))
        .unwrap());
        let new = acc.len() - 1;
        json["animations"][1]["samplers"][s]["output"] = Value::from(new);
    })
    .unwrap();
    let c = ch.animations[1].channels.iter().find(|c| c.path == Path::Translation).unwrap();
    let mut expected = vec![0.0f32; c.times.len() * 3];
    expected[3..6].copy_from_slice(&[7.0, 8.0, 9.0]);
    assert_eq!(c.values, expected);
}

#[test]
fn eight_influences() {
    let ch = edited(FOX, |json, _| {
        let attrs = &mut json["meshes"][0]["primitives"][0]["attributes"];
        attrs["JOINTS_1"] = attrs["JOINTS_0"].clone();
        attrs["WEIGHTS_1"] = attrs["WEIGHTS_0"].clone();
    })
    .unwrap();
    assert_eq!(ch.mesh.joints1.as_ref(), Some(&ch.mesh.joints));
    assert_eq!(ch.mesh.weights1.as_ref(), Some(&ch.mesh.weights));

    let e = error_of(edited(FOX, |json, _| {
        let attrs = &mut json["meshes"][0]["primitives"][0]["attributes"];
        attrs["JOINTS_1"] = attrs["JOINTS_0"].clone();
    }));
    assert_mentions(&e, &["JOINTS_1", "WEIGHTS_1", "primitive 0"]);
    let e = error_of(edited(FOX, |json, _| {
        let attrs = &mut json["meshes"][0]["primitives"][0]["attributes"];
        attrs["JOINTS_2"] = attrs["JOINTS_0"].clone();
        attrs["WEIGHTS_2"] = attrs["WEIGHTS_0"].clone();
    }));
    assert_mentions(&e, &["more than 8 influences"]);
}

#[test]
fn primitives_are_concatenated() {
    let ch = edited(CESIUM, |json, _| {
        let p = json["meshes"][0]["primitives"][0].clone();
        let mut q = p.clone();
        q["attributes"].as_object_mut().unwrap().remove("NORMAL");
        json["meshes"][0]["primitives"] = Value::Array(vec![p.clone(), p, q]);
    })
    .unwrap();
    let m = &ch.mesh;
    assert_eq!(m.positions.len(), 3 * 3273);
    assert_eq!(m.indices.len(), 3 * 14016);
    assert_eq!(m.normals, None, "the third primitive has no normals");
    assert_eq!(m.primitives[2].first_vertex, 2 * 3273);
    assert_eq!(m.primitives[2].first_index, 2 * 14016);
    let one = load_glb(CESIUM).unwrap().mesh;
    assert_eq!(
        m.indices[14016..28032],
        one.indices.iter().map(|i| i + 3273).collect::<Vec<_>>()[..]
    );
}

#[test]
fn channels_outside_the_skeleton_are_skipped() {
    let ch = edited(FOX, |json, _| {
        let channels = json["animations"][1]["channels"].as_array_mut().unwrap();
        let mut on_mesh_node = channels[0].clone();
        on_mesh_node["target"]["node"] = Value::from(1); // 'fox', the mesh node
        let mut weights = channels[0].clone();
        weights["target"]["path"] = Value::from("weights");
        channels.push(on_mesh_node);
        channels.push(weights);
    })
    .unwrap();
    assert_eq!(ch.animations[1].channels.len(), 21);
}

#[test]
fn cubic_spline_values_are_triplets() {
    // Walk's translation channel turned CUBICSPLINE over a third of its keys.
    let ch = edited(FOX, |json, _| {
        let channels = json["animations"][1]["channels"].as_array().unwrap().clone();
        let c = channels.iter().find(|c| c["target"]["path"] == "translation").unwrap();
        let s = num(&c["sampler"]);
        let input = num(&json["animations"][1]["samplers"][s]["input"]);
        let mut new_input = json["accessors"][input].clone();
        new_input["count"] = Value::from(6); // 18 output values = 6 keys × 3
        new_input.as_object_mut().unwrap().remove("max");
        let acc = json["accessors"].as_array_mut().unwrap();
        acc.push(new_input);
        let n = acc.len() - 1;
        let sampler = &mut json["animations"][1]["samplers"][s];
        sampler["input"] = Value::from(n);
        sampler["interpolation"] = Value::from("CUBICSPLINE");
    })
    .unwrap();
    let c = ch.animations[1].channels.iter().find(|c| c.path == Path::Translation).unwrap();
    assert_eq!(c.interpolation, Interpolation::CubicSpline);
    assert_eq!(c.times.len(), 6);
    assert_eq!(c.values.len(), 6 * 3 * 3);
}

#[test]
fn shear_matrix_is_kept() {
    let ch = edited(CESIUM, |json, _| {
        json["nodes"][0]["matrix"] =
            gltf::json::deserialize::from_str("[1,0,0,0, 0.5,1,0,0, 0,0,1,0, 1,2,3,1]").unwrap();
    })
    .unwrap();
    let m = ch.skeleton.rest_matrix[0].expect("a shear is not TRS");
    assert_eq!(m[4], 0.5);
    assert_eq!(ch.skeleton.translations[0], [1.0, 2.0, 3.0]);
    assert_eq!(ch.skeleton.rest_matrix[1], None);

    // Such a node cannot be animated.
    let e = error_of(edited(CESIUM, |json, _| {
        json["nodes"][0]["matrix"] =
            gltf::json::deserialize::from_str("[1,0,0,0, 0.5,1,0,0, 0,0,1,0, 1,2,3,1]").unwrap();
        json["animations"][0]["channels"][0]["target"]["node"] = Value::from(0);
    }));
    assert_mentions(&e, &["animation 0 channel 0", "node 0 ('Z_UP')", "matrix"]);
}

#[test]
fn mirrored_matrix_decomposes_exactly() {
    let ch = edited(CESIUM, |json, _| {
        json["nodes"][0]["matrix"] =
            gltf::json::deserialize::from_str("[-2,0,0,0, 0,0,-3,0, 0,0.5,0,0, 4,5,6,1]").unwrap();
    })
    .unwrap();
    let sk = &ch.skeleton;
    assert_eq!(sk.rest_matrix[0], None);
    let m: M4 = [-2.0, 0.0, 0.0, 0.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.5, 0.0, 0.0, 4.0, 5.0, 6.0, 1.0];
    assert!(max_diff(&trs(sk.translations[0], sk.rotations[0], sk.scales[0]), &m) < 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Malformed files: each a clear error

#[test]
fn node_graph_errors() {
    let e = error_of(edited(CESIUM, |json, _| {
        json["nodes"][21]["children"] = Value::from(vec![0]); // Z_UP under a leaf joint
    }));
    assert_mentions(&e, &["cycle"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["nodes"][2]["children"] = Value::from(vec![4]); // node 4 is node 3's child already
    }));
    assert_mentions(&e, &["node 4 ('leg_joint_R_1')", "both node 2 and node 3"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["nodes"][5]["children"] = Value::from(vec![5]);
    }));
    assert_mentions(&e, &["node 5", "own child"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["nodes"][5]["children"] = Value::from(vec![99]);
    }));
    assert_mentions(&e, &["node 5 ('leg_joint_R_2')", "child 99"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["skins"][0]["joints"][3] = Value::from(3);
    }));
    assert_mentions(&e, &["skin 0", "joints 0 and 3"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["skins"][0]["joints"][3] = Value::from(1000);
    }));
    assert_mentions(&e, &["skin 0", "joint 3", "node 1000"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["nodes"][2].as_object_mut().unwrap().remove("skin");
    }));
    assert_mentions(&e, &["no node has both a mesh and a skin"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["nodes"][4]["matrix"] = json["nodes"][0]["matrix"].clone();
    }));
    assert_mentions(&e, &["node 4 ('leg_joint_R_1')", "both a matrix and"]);
}

#[test]
fn long_chain_and_big_cycle_do_not_recurse() {
    // 60 000 nodes in one chain of joints, then the same closed into a cycle.
    let chain = |close: bool| {
        let mut s = String::from(r#"{"asset":{"version":"2.0"},"nodes":["#);
        let n = 60_000;
        for i in 0..n {
            if i > 0 {
                s.push(',');
            }
            if i + 1 < n {
                s.push_str(&format!(r#"{{"children":[{}]}}"#, i + 1));
            } else if close {
                s.push_str(r#"{"children":[0]}"#);
            } else {
                s.push_str("{}");
            }
        }
        s.push_str(r#",{"mesh":0,"skin":0}],"skins":[{"joints":[59999]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0,"JOINTS_0":1,"WEIGHTS_0":2}}]}]}"#);
        let json: Value = gltf::json::deserialize::from_str(&s).unwrap();
        build(&json, None)
    };
    let e = error_of(load_glb(&chain(true)));
    assert_mentions(&e, &["cycle"]);
    // Without the cycle: the skeleton (60 000 ancestors) is built, and then the missing buffer
    // is reported.
    let e = error_of(load_glb(&chain(false)));
    assert_mentions(&e, &["accessor 0", "POSITION of mesh 0 primitive 0"]);
}

/// The skeleton's joint indices are `u16` with 65 535 (`NONE`) meaning "no parent", so a skin
/// holds at most 65 534 joints, and its joints plus their ancestors at most 65 534 nodes. A
/// synthetic document without buffers: `roots` parentless joint nodes, then a chain of
/// `chain` nodes whose last is a joint, then the mesh node. Within the limits the skeleton
/// is built and the loader goes on to report the missing vertex buffer.
#[test]
fn skins_beyond_65_534_nodes_are_rejected() {
    let doc = |roots: usize, chain: usize| {
        let mut s = String::from(r#"{"asset":{"version":"2.0"},"nodes":["#);
        for _ in 0..roots {
            s.push_str("{},");
        }
        for i in 0..chain {
            if i + 1 < chain {
                s.push_str(&format!(r#"{{"children":[{}]}},"#, roots + i + 1));
            } else {
                s.push_str("{},");
            }
        }
        let mut joints: Vec<usize> = (0..roots).collect();
        if chain > 0 {
            joints.push(roots + chain - 1);
        }
        let joints: Vec<String> = joints.iter().map(usize::to_string).collect();
        s.push_str(&format!(
            r#"{{"mesh":0,"skin":0}}],"skins":[{{"joints":[{}]}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"JOINTS_0":1,"WEIGHTS_0":2}}}}]}}]}}"#,
            joints.join(",")
        ));
        let json: Value = gltf::json::deserialize::from_str(&s).unwrap();
        build(&json, None)
    };
    let past_the_skeleton = ["accessor 0", "POSITION of mesh 0 primitive 0"];
    // Joints alone.
    let e = error_of(load_glb(&doc(65_535, 0)));
    assert_mentions(&e, &["skin 0", "65535 joints, more than the 65 534 supported"]);
    assert_mentions(&error_of(load_glb(&doc(65_534, 0))), &past_the_skeleton);
    // One joint at the end of a chain: its ancestors count.
    let e = error_of(load_glb(&doc(0, 65_535)));
    assert_mentions(
        &e,
        &["skin 0", "joints and their ancestors are 65535 nodes", "65 534 supported"],
    );
    assert_mentions(&error_of(load_glb(&doc(0, 65_534))), &past_the_skeleton);
    // Joints and ancestors together: 30 000 joints and a chain of 35 535 nodes.
    let e = error_of(load_glb(&doc(30_000, 35_535)));
    assert_mentions(&e, &["joints and their ancestors are 65535 nodes"]);
    assert_mentions(&error_of(load_glb(&doc(30_000, 35_534))), &past_the_skeleton);
    assert_eq!(NONE, 65_535);
}

#[test]
fn accessor_and_buffer_errors() {
    // CesiumMan: accessor 3 = POSITION, 1 = JOINTS_0, 5 = WEIGHTS_0, 0 = indices, bufferView 2
    // holds NORMAL and POSITION.
    let e = error_of(edited(CESIUM, |json, _| {
        json["bufferViews"][2]["byteLength"] = Value::from(10_000_000)
    }));
    assert_mentions(&e, &["bufferView 2", "past the end of buffer 0"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["accessors"][3]["count"] = Value::from(1_000_000_000u64)
    }));
    assert_mentions(&e, &["accessor 3 (POSITION of mesh 0 primitive 0)"]);
    let e = error_of(edited(CESIUM, |json, _| json["accessors"][3]["count"] = Value::from(0)));
    assert_mentions(&e, &["accessor 3", "count is 0"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["accessors"][3]["byteOffset"] = Value::from(u64::MAX)
    }));
    assert_mentions(&e, &["accessor 3", "do not fit"]);
    let e = error_of(edited(CESIUM, |json, _| json["accessors"][5]["count"] = Value::from(3000)));
    assert_mentions(&e, &["accessor 5 (WEIGHTS_0 of mesh 0 primitive 0)", "count 3000", "3273"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["accessors"][1]["componentType"] = Value::from(5126)
    }));
    assert_mentions(
        &e,
        &["accessor 1 (JOINTS_0 of mesh 0 primitive 0)", "FLOAT", "UNSIGNED_SHORT"],
    );
    let e =
        error_of(edited(CESIUM, |json, _| json["accessors"][1]["componentType"] = Value::from(7)));
    assert_mentions(&e, &["accessor 1", "invalid componentType"]);
    let e = error_of(edited(CESIUM, |json, _| json["accessors"][3]["type"] = Value::from("VEC4")));
    assert_mentions(&e, &["accessor 3", "VEC4", "expected VEC3"]);
    let e =
        error_of(edited(CESIUM, |json, _| json["bufferViews"][2]["byteStride"] = Value::from(8)));
    assert_mentions(&e, &["bufferView 2", "byteStride 8"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = Value::from(999)
    }));
    assert_mentions(&e, &["POSITION of mesh 0 primitive 0", "accessor 999 does not exist"]);
    let e = error_of(edited(CESIUM, |json, _| json["accessors"][0]["count"] = Value::from(14015)));
    assert_mentions(&e, &["accessor 0 (indices of mesh 0 primitive 0)", "multiple of 3"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["meshes"][0]["primitives"][0]["mode"] = Value::from(5)
    }));
    assert_mentions(&e, &["mesh 0 primitive 0", "TriangleStrip"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["buffers"][0]["uri"] = Value::from("CesiumMan.bin")
    }));
    assert_mentions(&e, &["buffer 0", "uri"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["buffers"][0]["byteLength"] = Value::from(10_000_000)
    }));
    assert_mentions(&e, &["buffer 0", "byteLength 10000000"]);
    let e = error_of(edited(CESIUM, |json, _| json["accessors"][82]["type"] = Value::from("MAT3")));
    assert_mentions(&e, &["accessor 82 (inverseBindMatrices of skin 0)", "MAT3"]);
    let e = error_of(edited(CESIUM, |json, _| json["accessors"][82]["count"] = Value::from(18)));
    assert_mentions(&e, &["accessor 82", "18 matrices for 19 joints"]);
    // No BIN chunk at all.
    let (json, _) = split(CESIUM);
    let e = error_of(load_glb(&build(&json, None)));
    assert_mentions(&e, &["buffer 0", "has none"]);
    // A sparse accessor with no bufferView and a huge count: refused before allocating.
    let e = error_of(edited(CESIUM, |json, _| {
        let acc = &mut json["accessors"][3];
        acc.as_object_mut().unwrap().remove("bufferView");
        acc["count"] = Value::from(4_000_000_000u64);
        acc["sparse"] = gltf::json::deserialize::from_str(
            r#"{"count":1,"indices":{"bufferView":0,"componentType":5125},"values":{"bufferView":2}}"#,
        )
        .unwrap();
    }));
    assert_mentions(&e, &["accessor 3", "components to decode"]);
}

#[test]
fn sparse_errors() {
    let with_sparse = |indices: [u16; 2]| {
        edited(FOX, |json, bin| {
            let at = bin.len();
            for i in indices {
                bin.extend_from_slice(&i.to_le_bytes());
            }
            bin.extend_from_slice(&[0u8; 24]);
            json["buffers"][0]["byteLength"] = Value::from(bin.len());
            let views = json["bufferViews"].as_array_mut().unwrap();
            views.push(
                gltf::json::deserialize::from_str(&format!(
                    r#"{{"buffer":0,"byteOffset":{at},"byteLength":4}}"#
                ))
                .unwrap(),
            );
            views.push(
                gltf::json::deserialize::from_str(&format!(
                    r#"{{"buffer":0,"byteOffset":{},"byteLength":24}}"#,
                    at + 4
                ))
                .unwrap(),
            );
            let n = views.len();
            json["accessors"][0]["sparse"] = gltf::json::deserialize::from_str(&format!(
                r#"{{"count":2,"indices":{{"bufferView":{},"componentType":5123}},"values":{{"bufferView":{}}}}}"#,
                n - 2,
                n - 1
            ))
            .unwrap();
        })
    };
    assert!(with_sparse([3, 4]).is_ok());
    let e = error_of(with_sparse([4, 3]));
    assert_mentions(
        &e,
        &[
            "accessor 0 (POSITION of mesh 0 primitive 0): sparse indices",
            "index 1 (3)",
            "not greater",
        ],
    );
    let e = error_of(with_sparse([3, 1728]));
    assert_mentions(&e, &["accessor 0", "index 1 (1728)", "count 1728"]);
}

#[test]
fn vertex_data_errors() {
    let (json, _) = split(CESIUM);
    // JOINTS_0 (accessor 1, u16 × 4) of vertex 7, component 2 set to 19 (the skin has 19).
    let (at, stride) = accessor_at(&json, 1);
    let e = error_of(edited(CESIUM, |_, bin| {
        bin[at + 7 * stride + 4..at + 7 * stride + 6].copy_from_slice(&19u16.to_le_bytes())
    }));
    assert_mentions(
        &e,
        &["mesh 0 primitive 0", "vertex 7", "JOINTS_0 component 2", "joint 19", "19 joints"],
    );
    // Index 10 of the index buffer (accessor 0, u16) set past the vertex count.
    let (at, _) = accessor_at(&json, 0);
    let e = error_of(edited(CESIUM, |_, bin| {
        bin[at + 20..at + 22].copy_from_slice(&3273u16.to_le_bytes())
    }));
    assert_mentions(&e, &["accessor 0 (indices of mesh 0 primitive 0)", "index 10", "vertex 3273"]);
}

#[test]
fn animation_errors() {
    let (json, _) = split(CESIUM);
    // Channel 0 of CesiumMan: sampler 0, input accessor 6 (48 times), output accessor 7.
    let (at, _) = accessor_at(&json, 6);
    let e = error_of(edited(CESIUM, |_, bin| {
        let t4: [u8; 4] = bin[at + 16..at + 20].try_into().unwrap();
        bin[at + 20..at + 24].copy_from_slice(&t4); // time 5 = time 4
    }));
    assert_mentions(
        &e,
        &[
            "animation 0 channel 0 (translation of node 3 ('Skeleton_torso_joint_1'))",
            "time 5",
            "not greater than time 4",
        ],
    );
    let e = error_of(edited(CESIUM, |_, bin| {
        bin[at..at + 4].copy_from_slice(&(-1.0f32).to_le_bytes())
    }));
    assert_mentions(&e, &["accessor 6", "time 0 is -1"]);
    let e = error_of(edited(CESIUM, |_, bin| {
        bin[at + 8..at + 12].copy_from_slice(&f32::NAN.to_le_bytes())
    }));
    assert_mentions(&e, &["accessor 6", "time 2 is NaN"]);
    let e = error_of(edited(CESIUM, |json, _| json["accessors"][7]["count"] = Value::from(47)));
    assert_mentions(&e, &["accessor 7 (output of animation 0 channel 0", "47 values for 48 keys"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["animations"][0]["samplers"][0]["interpolation"] = Value::from("CUBICSPLINE")
    }));
    assert_mentions(&e, &["accessor 7", "48 values for 48 keys (expected 144"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["animations"][0]["samplers"][0]["interpolation"] = Value::from("SMOOTH")
    }));
    assert_mentions(&e, &["animation 0 channel 0", "invalid interpolation"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["animations"][0]["channels"][0]["sampler"] = Value::from(500)
    }));
    assert_mentions(&e, &["animation 0 channel 0", "sampler 500 does not exist"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["animations"][0]["channels"][3]["target"]["node"] = Value::from(700)
    }));
    assert_mentions(&e, &["animation 0 channel 3", "node 700 does not exist"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["animations"][0]["channels"][1]["target"] =
            json["animations"][0]["channels"][0]["target"].clone()
    }));
    assert_mentions(&e, &["animation 0 channel 1", "second channel for the same node and path"]);
    let e = error_of(edited(CESIUM, |json, _| {
        json["animations"][0]["samplers"][1]["output"] = Value::from(7)
    }));
    assert_mentions(&e, &["output of animation 0 channel 1 (rotation", "type VEC3, expected VEC4"]);
}

// ---------------------------------------------------------------------------------------------
// Hostile bytes: never a panic

/// Mutations per file and kind (each load takes about a millisecond).
const ROUNDS: usize = 800;

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Loads `bytes` and reports a panic with `what` (so that a crash names its input).
fn survives(bytes: &[u8], what: &dyn Fn() -> String) -> bool {
    match std::panic::catch_unwind(|| load_glb(bytes)) {
        Ok(r) => r.is_ok(),
        Err(_) => panic!("load_glb panicked on {}", what()),
    }
}

#[test]
fn empty_short_and_bad_headers() {
    for bytes in [
        &b""[..],
        b"g",
        b"glTF",
        b"glTF\x02\x00\x00\x00",
        b"glTF\x02\x00\x00\x00\x00\x00\x00\x00", // total length 0 (< 12): underflows in gltf's Glb
        b"glTF\x02\x00\x00\x00\x0b\x00\x00\x00",
        b"glTF\x02\x00\x00\x00\x0c\x00\x00\x00", // no chunk
        b"glTF\x01\x00\x00\x00\x0c\x00\x00\x00",
        b"glTF\x02\x00\x00\x00\xff\xff\xff\xff",
        b"glTF\x02\x00\x00\x00\x18\x00\x00\x00\xff\xff\xff\xffJSON{}  ",
        b"glTF\x02\x00\x00\x00\x18\x00\x00\x00\x04\x00\x00\x00BIN\x00{}  ",
        b"glTF\x02\x00\x00\x00\x18\x00\x00\x00\x04\x00\x00\x00JSON{}  ",
        b"{\"asset\":{\"version\":\"2.0\"}}",
    ] {
        let r = std::panic::catch_unwind(|| load_glb(bytes));
        let r = r.unwrap_or_else(|_| panic!("panicked on {bytes:?}"));
        let e = r.expect_err("not a character");
        assert!(!e.message().is_empty());
    }
    assert_mentions(&load_glb(b"").unwrap_err().to_string(), &["not a GLB file"]);
    assert_mentions(
        &load_glb(b"glTF\x02\x00\x00\x00\x00\x00\x00\x00").unwrap_err().to_string(),
        &["total length 0"],
    );
    let mut fox = FOX.to_vec();
    fox.truncate(FOX.len() - 1);
    assert_mentions(&load_glb(&fox).unwrap_err().to_string(), &["GLB header: total length 162852"]);
    // An empty scene, and an empty skin list.
    let glb =
        build(&gltf::json::deserialize::from_str(r#"{"asset":{"version":"2.0"}}"#).unwrap(), None);
    assert_mentions(
        &load_glb(&glb).unwrap_err().to_string(),
        &["no node has both a mesh and a skin"],
    );
}

#[test]
fn deeply_nested_json() {
    // Nesting in an unknown field and in a known one: serde_json's depth limit answers, no
    // stack overflow.
    for open in ["[", "{\"a\":"] {
        let deep = open.repeat(100_000);
        for json in [
            format!(r#"{{"asset":{{"version":"2.0"}},"unknown":{deep}"#),
            format!(r#"{{"asset":{{"version":"2.0"}},"nodes":[{{"extras":{deep}"#),
        ] {
            let mut j = json.into_bytes();
            while !j.len().is_multiple_of(4) {
                j.push(b' ');
            }
            let mut glb = b"glTF\x02\x00\x00\x00".to_vec();
            glb.extend_from_slice(&((20 + j.len()) as u32).to_le_bytes());
            glb.extend_from_slice(&(j.len() as u32).to_le_bytes());
            glb.extend_from_slice(b"JSON");
            glb.extend_from_slice(&j);
            let e = error_of(load_glb(&glb));
            assert_mentions(&e, &["GLB JSON chunk"]);
        }
    }
}

#[test]
fn truncated_files() {
    for (name, file) in [("CesiumMan", CESIUM), ("Fox", FOX)] {
        // Every length through the headers and the JSON chunk, then every 97th byte.
        let json_end = 20 + u32::from_le_bytes(file[12..16].try_into().unwrap()) as usize;
        let lengths = (0..json_end + 64).chain((json_end + 64..file.len()).step_by(97));
        for len in lengths {
            let cut = &file[..len];
            assert!(!survives(cut, &|| format!("{name} truncated to {len} bytes")));
            // The same with the header's length patched to the cut length.
            if len >= 12 {
                let mut patched = cut.to_vec();
                patched[8..12].copy_from_slice(&(len as u32).to_le_bytes());
                survives(&patched, &|| format!("{name} truncated to {len} bytes, length patched"));
            }
        }
    }
}

#[test]
fn corrupted_bytes() {
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    for (name, file) in [("CesiumMan", CESIUM), ("Fox", FOX)] {
        let json_end = 20 + u32::from_le_bytes(file[12..16].try_into().unwrap()) as usize;
        let (mut ok, mut err) = (0, 0);
        for round in 0..ROUNDS {
            let mut bytes = file.to_vec();
            let flips = 1 + rng.below(4);
            for _ in 0..flips {
                // Most corruptions in the headers and JSON, where the structure is.
                let at = if rng.below(4) == 0 {
                    rng.below(bytes.len())
                } else {
                    rng.below(json_end + 8)
                };
                bytes[at] = rng.next() as u8;
            }
            if survives(&bytes, &|| format!("{name} corruption round {round}")) {
                ok += 1;
            } else {
                err += 1;
            }
        }
        assert_eq!(ok + err, ROUNDS);
    }
}

#[test]
fn corrupted_numbers_in_json() {
    // Digits changed into other digits keep the JSON valid and hit the structural checks:
    // indices, counts, offsets, strides, component types.
    let mut rng = XorShift(0x2545_F491_4F6C_DD1D);
    for (name, file) in [("CesiumMan", CESIUM), ("Fox", FOX)] {
        let json_end = 20 + u32::from_le_bytes(file[12..16].try_into().unwrap()) as usize;
        let digits: Vec<usize> = (20..json_end).filter(|&i| file[i].is_ascii_digit()).collect();
        let mut loaded = 0;
        for round in 0..ROUNDS {
            let mut bytes = file.to_vec();
            for _ in 0..1 + rng.below(3) {
                let at = digits[rng.below(digits.len())];
                bytes[at] = b'0' + rng.below(10) as u8;
            }
            if survives(&bytes, &|| format!("{name} digit corruption round {round}")) {
                loaded += 1;
            }
        }
        // Some changes are harmless (a float's digits), most are caught.
        assert!(loaded > 0 && loaded < ROUNDS, "{name}: {loaded} of {ROUNDS} loaded");
    }
}

#[test]
fn random_bytes() {
    let mut rng = XorShift(0xD1B5_4A32_D192_ED03);
    for round in 0..3000 {
        let len = rng.below(300);
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        if round % 2 == 0 && len >= 20 {
            // A plausible GLB header and JSON chunk header in front of the noise.
            bytes[..4].copy_from_slice(b"glTF");
            bytes[4..8].copy_from_slice(&2u32.to_le_bytes());
            bytes[8..12].copy_from_slice(&(len as u32).to_le_bytes());
            bytes[12..16].copy_from_slice(&((len - 20) as u32).to_le_bytes());
            bytes[16..20].copy_from_slice(b"JSON");
        }
        assert!(!survives(&bytes, &|| format!("random input {round} ({len} bytes)")));
    }
}
