//! Skinned, animated glTF 2.0 characters (binary `.glb`), read into plain arrays.
//!
//! [`load_glb`] returns a [`Character`]: the skeleton needed to skin the mesh in scene space,
//! the skin's inverse bind matrices, the skinned mesh's vertex streams and every animation's
//! TRS channels. All numbers are `f32`; matrices are column-major `[f32; 16]` (as in glTF);
//! quaternions are `[x, y, z, w]`.
//!
//! # What is read
//!
//! * **The skinned mesh** is the mesh of the first node (in the file's node order) that has both
//!   a `mesh` and a `skin`; that node's skin is the skin. The mesh node's own transform is not
//!   read: glTF skins in scene space and ignores it. `skin.skeleton` and `scenes` are ignored
//!   too: the hierarchy is the node graph itself.
//! * **The skeleton** holds every skin joint plus all of its ancestors (joints or not) up to the
//!   root of the node tree, so that `world(node) = world(parent) · local(node)` over it gives
//!   each joint's scene-space transform, and `world(joint) · inverse_bind(joint)` is the
//!   skinning matrix. Nodes come in depth-first pre-order from the roots (roots in node index
//!   order, children in their `children` order), so parents always come before children.
//! * **The mesh**: all primitives of the mesh, concatenated (vertex streams appended, indices
//!   offset), with one [`PrimitiveRange`] per primitive. See [`Mesh`].
//! * **Animations**: every animation, in file order, with its translation, rotation and scale
//!   channels on skeleton nodes. See [`Animation`] for what is skipped.
//!
//! # Validation
//!
//! Every structural property used is checked, and any violation is a [`GltfError`] whose
//! message names the accessor, buffer view, node, mesh primitive, vertex or animation channel:
//! the GLB container (header, chunk lengths), references between objects, accessor types and
//! component types against what glTF allows for each use, accessor and buffer-view byte ranges
//! (with `byteStride`), sparse accessors (indices in range and strictly increasing), the node
//! graph (a node listed as the child of two parents, a node that is its own ancestor: both are
//! errors, found without recursion), attribute counts equal to the `POSITION` count, joint
//! indices against the skin's joint count, triangle index counts and ranges, keyframe times
//! (finite, `time[0] >= 0`, strictly increasing) and output counts (`keys`, or `3 × keys` for
//! CUBICSPLINE, which also needs 2 keys), one channel per node and path in an animation, and
//! the `u16` limits below. Decoded data is bounded by a budget proportional to the input size,
//! so that a small file cannot make the loader allocate gigabytes (by sharing one accessor
//! between many channels, or with a huge sparse accessor that has no buffer view).
//!
//! Not checked, passed through as stored: vertex positions, normals, weights, inverse bind
//! matrices and keyframe values may be NaN, weights need not sum to 1, quaternions need not be
//! unit length. Accessor and buffer-view offsets need not be aligned to their component size
//! (data is read byte-wise, little-endian). Unknown GLB chunks after the BIN chunk are ignored.
//!
//! The loader never panics on any input. It does not call the `gltf` crate's validation or its
//! accessor reader, which can panic on hostile files in `gltf` 1.4.1 (an out-of-range `POSITION`
//! accessor index panics in validation, a zero-count accessor underflows in the reader, and a
//! GLB header length below 12 underflows in `Glb::from_slice`). It splits the GLB itself,
//! deserialises the JSON chunk with `gltf::json` (serde), and decodes accessors from the BIN
//! chunk with bounds checks.
//!
//! # Limits
//!
//! * Only GLB files whose buffer 0 is the BIN chunk: a buffer with a `uri` (external file or
//!   data URI) is an error when an accessor needs it. Text `.gltf` files are not accepted.
//! * Skeletons of at most 65 535 nodes and skins of at most 65 535 joints (`u16` indices, with
//!   [`NONE`] = `u16::MAX` reserved); at most 8 influences per vertex (`JOINTS_0/1`,
//!   `WEIGHTS_0/1`; a `JOINTS_2` or `WEIGHTS_2` is an error rather than silently dropped).
//! * Only `TRIANGLES` primitives; no quantised attributes (`KHR_mesh_quantization`), no morph
//!   targets (their channels are skipped).

use gltf::json;
use json::accessor::{ComponentType, Type};
use json::animation::{Interpolation as JsonInterpolation, Property};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;
use std::cell::Cell;
use std::fmt;

/// "No index": the parent of a root node, and [`Skeleton::skin_joint_of_node`] of a node that
/// is not a skin joint.
pub const NONE: u16 = u16::MAX;

/// A malformed or unsupported file. The message names the problem and where it is (accessor,
/// buffer view, node, mesh primitive, vertex, animation channel).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GltfError {
    message: String,
}

impl GltfError {
    fn new(message: impl Into<String>) -> Self {
        GltfError { message: message.into() }
    }

    /// The message, the same text as `Display` gives.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for GltfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for GltfError {}

type Result<T> = std::result::Result<T, GltfError>;

macro_rules! bail {
    ($($arg:tt)*) => {
        return Err(GltfError::new(format!($($arg)*)))
    };
}

/// A skinned, animated character: what it takes to skin its mesh in scene space at any time of
/// any of its animations.
#[derive(Clone, Debug, PartialEq)]
pub struct Character {
    /// The skin joints and their ancestors, parents first.
    pub skeleton: Skeleton,
    /// One inverse bind matrix per skin joint (column-major), in skin joint order: the
    /// skinning matrix of skin joint `j` is `world(skeleton.skin_joints[j]) · inverse_binds[j]`.
    /// Identity matrices when the skin has no `inverseBindMatrices`.
    pub inverse_binds: Vec<[f32; 16]>,
    /// The skinned mesh.
    pub mesh: Mesh,
    /// Every animation of the file, in file order (also those left with no channel).
    pub animations: Vec<Animation>,
    /// glTF index of the node whose mesh and skin were read.
    pub mesh_node: u32,
    /// glTF index of the skin.
    pub skin: u32,
}

/// The nodes whose transforms make up the skin joints' scene-space (world) transforms: every
/// skin joint and every ancestor of one, up to the root of the node tree. Parents come before
/// children. All vectors have one entry per skeleton node, except `skin_joints`.
///
/// A node's rest local transform is `T · R · S` from `translations`, `rotations` and `scales`,
/// unless `rest_matrix` holds a matrix for it (see there).
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    /// Parent of each node as an index into this skeleton, or [`NONE`] for a root. Always less
    /// than the node's own index.
    pub parents: Vec<u16>,
    /// Each node's glTF `name`, or an empty string when it has none.
    pub names: Vec<String>,
    /// Each node's glTF node index.
    pub gltf_nodes: Vec<u32>,
    /// Rest local translation (`[0, 0, 0]` when absent).
    pub translations: Vec<[f32; 3]>,
    /// Rest local rotation `[x, y, z, w]` (`[0, 0, 0, 1]` when absent), as stored: not
    /// renormalised.
    pub rotations: Vec<[f32; 4]>,
    /// Rest local scale (`[1, 1, 1]` when absent).
    pub scales: Vec<[f32; 3]>,
    /// For a node given as a `matrix`, the translations, rotations and scales hold its
    /// decomposition `M = T · R · S` (translation = last column, scales = column lengths, the
    /// x scale negated when the determinant is negative, rotation from the normalised columns).
    /// When that decomposition reproduces the matrix (each element of the upper 3×3 within
    /// 1e-5 of its column's length, bottom row exactly `0 0 0 1`) this is `None`, as for nodes
    /// given as TRS. Otherwise (shear, a projective bottom row, a zero or non-finite scale) it
    /// is `Some(matrix)`: the TRS fields are only the closest decomposition, and the rest local
    /// transform is this matrix. Such a node may not be animated (glTF forbids animating
    /// `matrix` nodes; animating one whose matrix is exactly TRS is accepted).
    pub rest_matrix: Vec<Option<[f32; 16]>>,
    /// Skeleton node index of each skin joint, in the skin's joint order (the order that
    /// `JOINTS_n` and the inverse bind matrices use).
    pub skin_joints: Vec<u16>,
    /// Skin joint index of each skeleton node, or [`NONE`] for a non-joint ancestor; the
    /// inverse of `skin_joints`.
    pub skin_joint_of_node: Vec<u16>,
}

impl Skeleton {
    /// Number of skeleton nodes.
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// Whether the skeleton has no node (never the case for a loaded character).
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// Index of the skeleton node with this name, if any (the first one).
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// The skinned mesh: all its primitives concatenated, in primitive order. Every vertex stream
/// has one entry per vertex. `indices` are triangles (three per triangle) into the
/// concatenated streams; a non-indexed primitive gets `first_vertex..first_vertex + count`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// `POSITION`.
    pub positions: Vec<[f32; 3]>,
    /// `NORMAL`, when every primitive has normals; `None` when any primitive has none.
    pub normals: Option<Vec<[f32; 3]>>,
    /// `JOINTS_0`: skin joint indices (unsigned byte or short in the file), each checked to be
    /// less than the skin's joint count.
    pub joints: Vec<[u16; 4]>,
    /// `WEIGHTS_0` (float, or normalised unsigned byte or short in the file), as stored.
    pub weights: Vec<[f32; 4]>,
    /// `JOINTS_1`, influences 5 to 8, when any primitive has them (with `WEIGHTS_1`); vertices
    /// of primitives without them get joints 0 with weights 0.
    pub joints1: Option<Vec<[u16; 4]>>,
    /// `WEIGHTS_1`, present exactly when `joints1` is.
    pub weights1: Option<Vec<[f32; 4]>>,
    /// Triangle list, three indices per triangle, into the concatenated vertex streams.
    pub indices: Vec<u32>,
    /// Where each glTF primitive's vertices and indices are.
    pub primitives: Vec<PrimitiveRange>,
}

/// The vertices and indices of one glTF primitive within a [`Mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PrimitiveRange {
    /// Index of the primitive's first vertex in the mesh's vertex streams.
    pub first_vertex: u32,
    /// Number of vertices.
    pub vertex_count: u32,
    /// Position of the primitive's first index in `Mesh::indices`.
    pub first_index: u32,
    /// Number of indices (3 per triangle).
    pub index_count: u32,
    /// Whether the file gave indices (otherwise they were generated in vertex order).
    pub indexed: bool,
}

/// One glTF animation: the channels that drive skeleton nodes.
///
/// Skipped (not errors): channels on nodes outside the skeleton (the mesh node, cameras,
/// anything that is neither a skin joint nor an ancestor of one), morph target `weights`
/// channels, and channels with a path this crate does not know (an extension's).
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// The animation's glTF `name`.
    pub name: Option<String>,
    /// The kept channels, in file order.
    pub channels: Vec<Channel>,
}

impl Animation {
    /// Earliest first key and latest last key over all channels, or `None` without channels.
    /// glTF does not require the first key to be at 0 (CesiumMan's is at 1/24 s).
    pub fn time_range(&self) -> Option<(f32, f32)> {
        let first = self.channels.iter().filter_map(|c| c.times.first()).copied();
        let last = self.channels.iter().filter_map(|c| c.times.last()).copied();
        let start = first.reduce(f32::min)?;
        let end = last.reduce(f32::max)?;
        Some((start, end))
    }
}

/// One animated property of one skeleton node.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The target, as a skeleton node index.
    pub node: u16,
    /// Which property is animated.
    pub path: Path,
    /// How to interpolate between keys.
    pub interpolation: Interpolation,
    /// Key times in seconds: finite, `times[0] >= 0`, strictly increasing, at least one (two
    /// for CUBICSPLINE).
    pub times: Vec<f32>,
    /// Key values, flattened, [`Path::components`] per value: one value per key, or for
    /// CUBICSPLINE three per key as glTF stores them (in-tangent, value, out-tangent). Rotation
    /// outputs stored as normalised integers are converted to float; quaternions are not
    /// renormalised.
    pub values: Vec<f32>,
}

/// The property a [`Channel`] animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Path {
    /// Local translation, 3 components.
    Translation,
    /// Local rotation quaternion `[x, y, z, w]`, 4 components.
    Rotation,
    /// Local scale, 3 components.
    Scale,
}

impl Path {
    /// Number of `f32` components of one value (3 or 4).
    pub fn components(self) -> usize {
        match self {
            Path::Rotation => 4,
            Path::Translation | Path::Scale => 3,
        }
    }
}

/// Keyframe interpolation, as glTF defines it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Hold each key's value until the next key.
    Step,
    /// Linear (slerp for rotations).
    Linear,
    /// Cubic Hermite spline with in- and out-tangents per key.
    CubicSpline,
}

/// Loads a character from the bytes of a GLB file. See the [module docs](self) for what is read
/// and checked.
pub fn load_glb(bytes: &[u8]) -> std::result::Result<Character, GltfError> {
    let glb = split_glb(bytes)?;
    let root: json::Root = json::deserialize::from_slice(glb.json)
        .map_err(|e| GltfError::new(format!("GLB JSON chunk: {e}")))?;
    // The `gltf` dependency is built without its `names` feature, so names are read from the
    // JSON separately.
    let value: json::Value = json::deserialize::from_slice(glb.json)
        .map_err(|e| GltfError::new(format!("GLB JSON chunk: {e}")))?;
    let names = |key: &str, count: usize| -> Vec<Option<String>> {
        (0..count)
            .map(|i| value.get(key)?.get(i)?.get("name")?.as_str().map(str::to_owned))
            .collect()
    };
    let doc = Doc {
        node_names: names("nodes", root.nodes.len()),
        animation_names: names("animations", root.animations.len()),
        root,
        blob: glb.bin,
        // Decoded components allowed in total: 8 per input byte plus 2^20, far more than any
        // real file needs (each component takes at least one byte of the file) and small
        // enough that a hostile file cannot exhaust memory.
        budget: Cell::new(bytes.len().saturating_mul(8).saturating_add(1 << 20)),
    };
    drop(value);
    doc.character()
}

/// Reads a GLB file and loads it with [`load_glb`]; errors are prefixed with the path.
pub fn load_path(path: impl AsRef<std::path::Path>) -> std::result::Result<Character, GltfError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path)
        .map_err(|e| GltfError::new(format!("{}: cannot read: {e}", path.display())))?;
    load_glb(&bytes).map_err(|e| GltfError::new(format!("{}: {e}", path.display())))
}

// ---------------------------------------------------------------------------------------------
// GLB container

struct Glb<'a> {
    json: &'a [u8],
    bin: Option<&'a [u8]>,
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(le_bytes(b)))
}

fn split_glb(bytes: &[u8]) -> Result<Glb<'_>> {
    if bytes.len() < 12 {
        bail!("not a GLB file: {} bytes, shorter than the 12-byte GLB header", bytes.len());
    }
    if bytes.get(0..4) != Some(b"glTF".as_slice()) {
        bail!(
            "not a GLB file: it does not start with the magic 'glTF' (text .gltf files are not supported)"
        );
    }
    let version = u32_at(bytes, 4).unwrap_or(0);
    if version != 2 {
        bail!("GLB header: version {version}, only glTF 2 is supported");
    }
    let length = u32_at(bytes, 8).unwrap_or(0) as usize;
    if length < 12 || length > bytes.len() {
        bail!("GLB header: total length {length}, but the file has {} bytes", bytes.len());
    }
    let data = bytes.get(12..length).unwrap_or_default();
    let (mut json, mut bin) = (None, None);
    let (mut pos, mut chunk) = (0usize, 0usize);
    while pos < data.len() {
        let at = 12 + pos;
        let (Some(len), Some(kind)) = (u32_at(data, pos), data.get(pos + 4..pos + 8)) else {
            bail!("GLB chunk {chunk}: truncated chunk header at byte {at}");
        };
        let start = pos + 8;
        let Some(body) = start.checked_add(len as usize).and_then(|end| data.get(start..end))
        else {
            bail!(
                "GLB chunk {chunk} at byte {at}: length {len} runs past the end of the file ({} bytes)",
                length
            );
        };
        match (chunk, kind) {
            (0, b"JSON") => json = Some(body),
            (0, _) => bail!(
                "GLB chunk 0: type {:?}, but the first chunk must be JSON",
                kind.escape_ascii().to_string()
            ),
            (1, b"BIN\0") => bin = Some(body),
            (_, b"JSON") => bail!("GLB chunk {chunk} at byte {at}: a second JSON chunk"),
            (_, b"BIN\0") => bail!(
                "GLB chunk {chunk} at byte {at}: a BIN chunk must directly follow the JSON chunk"
            ),
            _ => {} // Unknown chunk types are to be ignored.
        }
        pos = start + body.len();
        chunk += 1;
    }
    let Some(json) = json else {
        bail!("GLB file has no JSON chunk");
    };
    Ok(Glb { json, bin })
}

/// The first `N` bytes of `b` (zero-padded if shorter: callers always pass `N` bytes).
fn le_bytes<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut a = [0u8; N];
    for (d, s) in a.iter_mut().zip(b) {
        *d = *s;
    }
    a
}

// ---------------------------------------------------------------------------------------------
// Document

struct Doc<'a> {
    root: json::Root,
    blob: Option<&'a [u8]>,
    node_names: Vec<Option<String>>,
    animation_names: Vec<Option<String>>,
    budget: Cell<usize>,
}

/// Accessor element type for the checks: glTF `type` and allowed (componentType, normalized).
struct Want {
    ty: Type,
    components: &'static [(ComponentType, bool)],
}

const F32: &[(ComponentType, bool)] = &[(ComponentType::F32, false)];
const JOINT_TYPES: &[(ComponentType, bool)] =
    &[(ComponentType::U8, false), (ComponentType::U16, false)];
const WEIGHT_TYPES: &[(ComponentType, bool)] =
    &[(ComponentType::F32, false), (ComponentType::U8, true), (ComponentType::U16, true)];
const INDEX_TYPES: &[(ComponentType, bool)] =
    &[(ComponentType::U8, false), (ComponentType::U16, false), (ComponentType::U32, false)];
const ROTATION_TYPES: &[(ComponentType, bool)] = &[
    (ComponentType::F32, false),
    (ComponentType::I8, true),
    (ComponentType::U8, true),
    (ComponentType::I16, true),
    (ComponentType::U16, true),
];

fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn type_components(ty: Type) -> usize {
    match ty {
        Type::Scalar => 1,
        Type::Vec2 => 2,
        Type::Vec3 => 3,
        Type::Vec4 | Type::Mat2 => 4,
        Type::Mat3 => 9,
        Type::Mat4 => 16,
    }
}

fn component_name(ct: ComponentType, normalized: bool) -> String {
    let name = match ct {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    };
    if normalized { format!("normalized {name}") } else { name.to_owned() }
}

fn component_size(ct: ComponentType) -> usize {
    match ct {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// One component as `f32`, normalised integers mapped as glTF specifies.
fn component_f32(ct: ComponentType, normalized: bool, b: &[u8]) -> f32 {
    match ct {
        ComponentType::F32 => f32::from_le_bytes(le_bytes(b)),
        ComponentType::U32 => u32::from_le_bytes(le_bytes(b)) as f32,
        ComponentType::U16 => {
            let v = f32::from(u16::from_le_bytes(le_bytes(b)));
            if normalized { v / 65535.0 } else { v }
        }
        ComponentType::I16 => {
            let v = f32::from(i16::from_le_bytes(le_bytes(b)));
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
        ComponentType::U8 => {
            let v = f32::from(b.first().copied().unwrap_or(0));
            if normalized { v / 255.0 } else { v }
        }
        ComponentType::I8 => {
            let v = f32::from(i8::from_le_bytes(le_bytes(b)));
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
    }
}

/// One unsigned integer component (the allowed types are checked before).
fn component_u32(ct: ComponentType, _normalized: bool, b: &[u8]) -> u32 {
    match ct {
        ComponentType::U8 | ComponentType::I8 => u32::from(b.first().copied().unwrap_or(0)),
        ComponentType::U16 | ComponentType::I16 => u32::from(u16::from_le_bytes(le_bytes(b))),
        ComponentType::U32 | ComponentType::F32 => u32::from_le_bytes(le_bytes(b)),
    }
}

fn to_usize(v: u64, what: impl Fn() -> String) -> Result<usize> {
    usize::try_from(v).map_err(|_| GltfError::new(format!("{}: {v} is too large", what())))
}

fn short(name: &str) -> String {
    let mut s: String = name.chars().take(60).collect();
    if s.len() < name.len() {
        s.push('…');
    }
    s
}

impl Doc<'_> {
    fn node_label(&self, i: usize) -> String {
        match self.node_names.get(i).and_then(Option::as_deref) {
            Some(name) => format!("node {i} ('{}')", short(name)),
            None => format!("node {i}"),
        }
    }

    fn animation_label(&self, i: usize) -> String {
        match self.animation_names.get(i).and_then(Option::as_deref) {
            Some(name) => format!("animation {i} ('{}')", short(name)),
            None => format!("animation {i}"),
        }
    }

    fn spend(&self, components: usize, what: &dyn Fn() -> String) -> Result<()> {
        let left = self.budget.get();
        if components > left {
            bail!(
                "{}: {components} components to decode, more than this file's size allows (a hostile or broken file)",
                what()
            );
        }
        self.budget.set(left - components);
        Ok(())
    }

    /// The bytes of buffer `index`: only buffer 0 as the GLB's BIN chunk is supported.
    fn buffer(&self, index: usize, used_by: &dyn Fn() -> String) -> Result<&[u8]> {
        let Some(buffer) = self.root.buffers.get(index) else {
            bail!(
                "{}: buffer {index} does not exist ({} buffers)",
                used_by(),
                self.root.buffers.len()
            );
        };
        if buffer.uri.is_some() {
            bail!(
                "buffer {index} (used by {}): buffers with a uri (external file or data URI) are not supported, only the GLB's BIN chunk",
                used_by()
            );
        }
        if index != 0 {
            bail!(
                "buffer {index} (used by {}): has no uri, but only buffer 0 can be the GLB's BIN chunk",
                used_by()
            );
        }
        let Some(blob) = self.blob else {
            bail!(
                "buffer 0 (used by {}): refers to the GLB's BIN chunk, but the file has none",
                used_by()
            );
        };
        let length = to_usize(buffer.byte_length.0, || "buffer 0: byteLength".to_owned())?;
        let Some(data) = blob.get(..length) else {
            bail!(
                "buffer 0: byteLength {length}, but the GLB's BIN chunk has only {} bytes",
                blob.len()
            );
        };
        Ok(data)
    }

    /// The bytes of buffer view `index` and its byte stride, for elements of `element` bytes.
    /// `strided` is whether a `byteStride` is allowed.
    fn view(
        &self,
        index: usize,
        element: usize,
        strided: bool,
        used_by: &dyn Fn() -> String,
    ) -> Result<(&[u8], usize)> {
        let Some(view) = self.root.buffer_views.get(index) else {
            bail!(
                "{}: bufferView {index} does not exist ({} buffer views)",
                used_by(),
                self.root.buffer_views.len()
            );
        };
        let label = || format!("bufferView {index} (used by {})", used_by());
        let data = self.buffer(view.buffer.value(), &label)?;
        let offset =
            to_usize(view.byte_offset.map_or(0, |o| o.0), || format!("{}: byteOffset", label()))?;
        let length = to_usize(view.byte_length.0, || format!("{}: byteLength", label()))?;
        let Some(bytes) = offset.checked_add(length).and_then(|end| data.get(offset..end)) else {
            bail!(
                "{}: bytes {offset}..{} run past the end of buffer {} ({} bytes)",
                label(),
                offset as u128 + length as u128,
                view.buffer.value(),
                data.len()
            );
        };
        let stride = match view.byte_stride {
            None => element,
            Some(_) if !strided => bail!("{}: must not have a byteStride", label()),
            Some(json::buffer::Stride(s)) if s < element || s > 252 => {
                bail!(
                    "{}: byteStride {s} is not between the element size {element} and 252",
                    label()
                )
            }
            Some(json::buffer::Stride(s)) => s,
        };
        Ok((bytes, stride))
    }

    /// Decodes accessor `index` for the use `what` (e.g. "WEIGHTS_0 of mesh 0 primitive 0"),
    /// checking its type and component type; returns the element count and the flattened
    /// components.
    fn read<T: Copy>(
        &self,
        index: usize,
        what: &str,
        want: &Want,
        convert: fn(ComponentType, bool, &[u8]) -> T,
        zero: T,
    ) -> Result<(usize, Vec<T>)> {
        let Some(acc) = self.root.accessors.get(index) else {
            bail!(
                "{what}: accessor {index} does not exist ({} accessors)",
                self.root.accessors.len()
            );
        };
        let label = || format!("accessor {index} ({what})");
        let ty = match acc.type_ {
            Checked::Valid(ty) => ty,
            Checked::Invalid => bail!("{}: invalid type", label()),
        };
        if ty != want.ty {
            bail!("{}: type {}, expected {}", label(), type_name(ty), type_name(want.ty));
        }
        let ct = match acc.component_type {
            Checked::Valid(json::accessor::GenericComponentType(ct)) => ct,
            Checked::Invalid => bail!("{}: invalid componentType", label()),
        };
        if !want.components.contains(&(ct, acc.normalized)) {
            let allowed: Vec<String> =
                want.components.iter().map(|&(c, n)| component_name(c, n)).collect();
            bail!(
                "{}: component type {}, expected {}",
                label(),
                component_name(ct, acc.normalized),
                allowed.join(" or ")
            );
        }
        let count = to_usize(acc.count.0, || format!("{}: count", label()))?;
        if count == 0 {
            bail!("{}: count is 0", label());
        }
        let components = type_components(ty);
        let size = component_size(ct);
        let element = components * size;
        let Some(total) = count.checked_mul(components) else {
            bail!("{}: count {count} is too large", label());
        };
        self.spend(total, &label)?;

        let mut out = Vec::new();
        if let Some(view_index) = acc.buffer_view {
            let (bytes, stride) = self.view(view_index.value(), element, true, &label)?;
            let offset = to_usize(acc.byte_offset.map_or(0, |o| o.0), || {
                format!("{}: byteOffset", label())
            })?;
            let end = (count - 1)
                .checked_mul(stride)
                .and_then(|v| v.checked_add(offset))
                .and_then(|v| v.checked_add(element));
            if end.is_none_or(|end| end > bytes.len()) {
                bail!(
                    "{}: {count} elements of {element} bytes with stride {stride} from byteOffset {offset} do not fit in bufferView {} ({} bytes)",
                    label(),
                    view_index.value(),
                    bytes.len()
                );
            }
            out.reserve_exact(total);
            for i in 0..count {
                let start = offset + i * stride;
                let Some(e) = bytes.get(start..start + element) else {
                    bail!("{}: element {i} is out of bounds", label());
                };
                out.extend(e.chunks_exact(size).map(|b| convert(ct, acc.normalized, b)));
            }
        } else if acc.sparse.is_some() {
            out = vec![zero; total];
        } else {
            bail!("{}: has neither a bufferView nor sparse values", label());
        }

        if let Some(sparse) = &acc.sparse {
            let slabel = || format!("{}: sparse", label());
            let n = to_usize(sparse.count.0, || format!("{}: count", slabel()))?;
            if n == 0 || n > count {
                bail!("{}: count {n} is not between 1 and the accessor's count {count}", slabel());
            }
            let ict = match sparse.indices.component_type {
                Checked::Valid(json::accessor::IndexComponentType(ct)) => ct,
                Checked::Invalid => bail!("{}: invalid indices componentType", slabel()),
            };
            let isize = component_size(ict);
            let ilabel = || format!("{} indices", slabel());
            let (ibytes, _) =
                self.view(sparse.indices.buffer_view.value(), isize, false, &ilabel)?;
            let ioffset =
                to_usize(sparse.indices.byte_offset.0, || format!("{}: byteOffset", ilabel()))?;
            let Some(ibytes) = n
                .checked_mul(isize)
                .and_then(|len| ioffset.checked_add(len))
                .and_then(|end| ibytes.get(ioffset..end))
            else {
                bail!(
                    "{}: {n} indices from byteOffset {ioffset} do not fit in their bufferView",
                    ilabel()
                );
            };
            let vlabel = || format!("{} values", slabel());
            let (vbytes, _) =
                self.view(sparse.values.buffer_view.value(), element, false, &vlabel)?;
            let voffset =
                to_usize(sparse.values.byte_offset.0, || format!("{}: byteOffset", vlabel()))?;
            let Some(vbytes) = n
                .checked_mul(element)
                .and_then(|len| voffset.checked_add(len))
                .and_then(|end| vbytes.get(voffset..end))
            else {
                bail!(
                    "{}: {n} values from byteOffset {voffset} do not fit in their bufferView",
                    vlabel()
                );
            };
            let mut previous: Option<u32> = None;
            for (k, (ib, vb)) in
                ibytes.chunks_exact(isize).zip(vbytes.chunks_exact(element)).enumerate()
            {
                let target = component_u32(ict, false, ib);
                if previous.is_some_and(|p| target <= p) {
                    bail!(
                        "{}: index {k} ({target}) is not greater than the previous one",
                        ilabel()
                    );
                }
                previous = Some(target);
                let t = target as usize;
                let Some(slot) = t
                    .checked_mul(components)
                    .and_then(|s| Some(s..s.checked_add(components)?))
                    .and_then(|r| out.get_mut(r))
                else {
                    bail!(
                        "{}: index {k} ({target}) is not less than the accessor's count {count}",
                        ilabel()
                    );
                };
                for (d, b) in slot.iter_mut().zip(vb.chunks_exact(size)) {
                    *d = convert(ct, acc.normalized, b);
                }
            }
        }
        Ok((count, out))
    }

    fn read_f32(&self, index: usize, what: &str, want: &Want) -> Result<(usize, Vec<f32>)> {
        self.read(index, what, want, component_f32, 0.0)
    }

    fn read_u32(&self, index: usize, what: &str, want: &Want) -> Result<(usize, Vec<u32>)> {
        self.read(index, what, want, component_u32, 0)
    }

    /// Parent of every glTF node, after checking that the node graph is a forest.
    fn parents(&self) -> Result<Vec<Option<usize>>> {
        let nodes = &self.root.nodes;
        let n = nodes.len();
        let mut parents: Vec<Option<usize>> = vec![None; n];
        for (i, node) in nodes.iter().enumerate() {
            for child in node.children.iter().flatten() {
                let c = child.value();
                if c >= n {
                    bail!("{}: child {c} does not exist ({n} nodes)", self.node_label(i));
                }
                if c == i {
                    bail!("{}: is its own child", self.node_label(i));
                }
                if let Some(p) = parents[c] {
                    bail!(
                        "{} is a child of both node {p} and node {i} (the node hierarchy must be a tree)",
                        self.node_label(c)
                    );
                }
                parents[c] = Some(i);
            }
        }
        // Every node has at most one parent now, so a cycle is a parent chain that comes back
        // to itself. Walk each chain once: 0 = not seen, 1 = on the current walk, 2 = done.
        let mut state = vec![0u8; n];
        let mut walk = Vec::new();
        for start in 0..n {
            let mut cur = start;
            loop {
                match state[cur] {
                    2 => break,
                    1 => bail!(
                        "{} is its own ancestor: the nodes' children form a cycle",
                        self.node_label(cur)
                    ),
                    _ => {
                        state[cur] = 1;
                        walk.push(cur);
                        match parents[cur] {
                            Some(p) => cur = p,
                            None => break,
                        }
                    }
                }
            }
            for &w in &walk {
                state[w] = 2;
            }
            walk.clear();
        }
        Ok(parents)
    }

    /// Rest local TRS of glTF node `i`, and its matrix when that is not exactly TRS.
    fn rest(&self, i: usize) -> Result<(Trs, Option<[f32; 16]>)> {
        let node = &self.root.nodes[i];
        let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        if let Some(m) = node.matrix {
            if node.translation.is_some() || node.rotation.is_some() || node.scale.is_some() {
                bail!("{}: has both a matrix and translation/rotation/scale", self.node_label(i));
            }
            if !finite(&m) {
                bail!("{}: matrix has a non-finite element", self.node_label(i));
            }
            let (trs, exact) = decompose(&m);
            return Ok((trs, if exact { None } else { Some(m) }));
        }
        let t = node.translation.unwrap_or([0.0; 3]);
        let r = node.rotation.as_ref().map_or([0.0, 0.0, 0.0, 1.0], |q| q.0);
        let s = node.scale.unwrap_or([1.0; 3]);
        if !finite(&t) || !finite(&r) || !finite(&s) {
            bail!(
                "{}: translation, rotation or scale has a non-finite component",
                self.node_label(i)
            );
        }
        Ok(((t, r, s), None))
    }

    fn character(&self) -> Result<Character> {
        let parents = self.parents()?;
        let nodes = &self.root.nodes;
        let Some((mesh_node, node)) =
            nodes.iter().enumerate().find(|(_, n)| n.mesh.is_some() && n.skin.is_some())
        else {
            bail!("no node has both a mesh and a skin: there is no skinned mesh");
        };
        let (Some(mesh_index), Some(skin_index)) =
            (node.mesh.map(|m| m.value()), node.skin.map(|s| s.value()))
        else {
            bail!("no skinned mesh");
        };
        let Some(skin) = self.root.skins.get(skin_index) else {
            bail!(
                "{}: skin {skin_index} does not exist ({} skins)",
                self.node_label(mesh_node),
                self.root.skins.len()
            );
        };
        let skeleton = self.skeleton(skin_index, skin, &parents)?;
        let joint_count = skin.joints.len();

        let inverse_binds = match skin.inverse_bind_matrices {
            None => vec![IDENTITY; joint_count],
            Some(a) => {
                let what = format!("inverseBindMatrices of skin {skin_index}");
                let (count, m) =
                    self.read_f32(a.value(), &what, &Want { ty: Type::Mat4, components: F32 })?;
                if count < joint_count {
                    bail!(
                        "accessor {} ({what}): {count} matrices for {joint_count} joints",
                        a.value()
                    );
                }
                m.chunks_exact(16).take(joint_count).map(le_f32x16).collect()
            }
        };

        let Some(mesh) = self.root.meshes.get(mesh_index) else {
            bail!(
                "{}: mesh {mesh_index} does not exist ({} meshes)",
                self.node_label(mesh_node),
                self.root.meshes.len()
            );
        };
        let mesh = self.mesh(mesh_index, mesh, joint_count)?;

        let node_of: Vec<Option<u16>> = {
            let mut v = vec![None; nodes.len()];
            for (k, &g) in skeleton.gltf_nodes.iter().enumerate() {
                v[g as usize] = Some(k as u16);
            }
            v
        };
        let animations = (0..self.root.animations.len())
            .map(|a| self.animation(a, &node_of, &skeleton))
            .collect::<Result<Vec<_>>>()?;

        Ok(Character {
            skeleton,
            inverse_binds,
            mesh,
            animations,
            mesh_node: mesh_node as u32,
            skin: skin_index as u32,
        })
    }

    fn skeleton(
        &self,
        skin_index: usize,
        skin: &json::Skin,
        parents: &[Option<usize>],
    ) -> Result<Skeleton> {
        let n = self.root.nodes.len();
        let joints = &skin.joints;
        if joints.is_empty() {
            bail!("skin {skin_index}: has no joints");
        }
        if joints.len() >= usize::from(NONE) {
            bail!("skin {skin_index}: {} joints, more than the 65 534 supported", joints.len());
        }
        // Mark the joints and all their ancestors.
        let mut joint_of: Vec<Option<usize>> = vec![None; n];
        let mut in_skeleton = vec![false; n];
        for (j, joint) in joints.iter().enumerate() {
            let g = joint.value();
            if g >= n {
                bail!("skin {skin_index}: joint {j} is node {g}, which does not exist ({n} nodes)");
            }
            if let Some(other) = joint_of[g] {
                bail!("skin {skin_index}: joints {other} and {j} are both {}", self.node_label(g));
            }
            joint_of[g] = Some(j);
            let mut cur = Some(g);
            while let Some(c) = cur {
                if in_skeleton[c] {
                    break;
                }
                in_skeleton[c] = true;
                cur = parents[c];
            }
        }
        let size = in_skeleton.iter().filter(|&&b| b).count();
        if size >= usize::from(NONE) {
            bail!(
                "skin {skin_index}: the joints and their ancestors are {size} nodes, more than the 65 534 supported"
            );
        }
        // Depth-first pre-order from the roots, without recursion.
        let mut order = Vec::with_capacity(size);
        let mut stack: Vec<usize> =
            (0..n).rev().filter(|&i| in_skeleton[i] && parents[i].is_none()).collect();
        while let Some(i) = stack.pop() {
            order.push(i);
            if let Some(children) = &self.root.nodes[i].children {
                stack.extend(children.iter().rev().map(|c| c.value()).filter(|&c| in_skeleton[c]));
            }
        }
        let mut index_of = vec![NONE; n];
        for (k, &g) in order.iter().enumerate() {
            index_of[g] = k as u16;
        }
        let mut sk = Skeleton {
            parents: Vec::with_capacity(size),
            names: Vec::with_capacity(size),
            gltf_nodes: Vec::with_capacity(size),
            translations: Vec::with_capacity(size),
            rotations: Vec::with_capacity(size),
            scales: Vec::with_capacity(size),
            rest_matrix: Vec::with_capacity(size),
            skin_joints: joints.iter().map(|j| index_of[j.value()]).collect(),
            skin_joint_of_node: Vec::with_capacity(size),
        };
        for &g in &order {
            sk.parents.push(parents[g].map_or(NONE, |p| index_of[p]));
            sk.names.push(self.node_names.get(g).cloned().flatten().unwrap_or_default());
            sk.gltf_nodes.push(g as u32);
            let ((t, r, s), m) = self.rest(g)?;
            sk.translations.push(t);
            sk.rotations.push(r);
            sk.scales.push(s);
            sk.rest_matrix.push(m);
            sk.skin_joint_of_node.push(joint_of[g].map_or(NONE, |j| j as u16));
        }
        Ok(sk)
    }

    fn mesh(&self, mesh_index: usize, mesh: &json::Mesh, joint_count: usize) -> Result<Mesh> {
        if mesh.primitives.is_empty() {
            bail!("mesh {mesh_index}: has no primitives");
        }
        let mut out = Mesh {
            positions: Vec::new(),
            normals: Some(Vec::new()),
            joints: Vec::new(),
            weights: Vec::new(),
            joints1: None,
            weights1: None,
            indices: Vec::new(),
            primitives: Vec::new(),
        };
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let here = format!("mesh {mesh_index} primitive {p}");
            match prim.mode {
                Checked::Valid(Mode::Triangles) => {}
                Checked::Valid(mode) => bail!("{here}: mode {mode:?}, only TRIANGLES is supported"),
                Checked::Invalid => bail!("{here}: invalid mode"),
            }
            let (mut position, mut normal, mut joints, mut weights) =
                (None, None, [None; 2], [None; 2]);
            for (semantic, accessor) in &prim.attributes {
                let a = accessor.value();
                match semantic {
                    Checked::Valid(Semantic::Positions) => position = Some(a),
                    Checked::Valid(Semantic::Normals) => normal = Some(a),
                    Checked::Valid(Semantic::Joints(set @ (0 | 1))) => {
                        joints[*set as usize] = Some(a)
                    }
                    Checked::Valid(Semantic::Weights(set @ (0 | 1))) => {
                        weights[*set as usize] = Some(a)
                    }
                    Checked::Valid(Semantic::Joints(set))
                    | Checked::Valid(Semantic::Weights(set)) => {
                        bail!(
                            "{here}: has JOINTS_{set}/WEIGHTS_{set}: more than 8 influences per vertex are not supported"
                        )
                    }
                    _ => {}
                }
            }
            let Some(position) = position else {
                bail!("{here}: has no POSITION attribute");
            };
            let (Some(j0), Some(w0)) = (joints[0], weights[0]) else {
                bail!("{here}: is not skinned: JOINTS_0 or WEIGHTS_0 is missing");
            };
            let set1 = match (joints[1], weights[1]) {
                (Some(j), Some(w)) => Some((j, w)),
                (None, None) => None,
                _ => bail!("{here}: has only one of JOINTS_1 and WEIGHTS_1"),
            };

            let what = |name: &str| format!("{name} of {here}");
            let vec3 = Want { ty: Type::Vec3, components: F32 };
            let (vertices, pos) = self.read_f32(position, &what("POSITION"), &vec3)?;
            let first_vertex = out.positions.len();
            if first_vertex.checked_add(vertices).is_none_or(|v| v > u32::MAX as usize) {
                bail!("{here}: too many vertices in total");
            }
            let same_count = |a: usize, count: usize, name: &str| -> Result<()> {
                if count != vertices {
                    bail!(
                        "accessor {a} ({}): count {count}, but POSITION has {vertices} vertices",
                        what(name)
                    );
                }
                Ok(())
            };
            out.positions.extend(pos.chunks_exact(3).map(le_f32x3));

            match normal {
                Some(a) => {
                    let (count, nrm) = self.read_f32(a, &what("NORMAL"), &vec3)?;
                    same_count(a, count, "NORMAL")?;
                    if let Some(normals) = &mut out.normals {
                        normals.extend(nrm.chunks_exact(3).map(le_f32x3));
                    }
                }
                None => out.normals = None,
            }

            let influences = |j: usize, w: usize, set: u32| -> Result<Influences> {
                let jname = format!("JOINTS_{set}");
                let (count, jv) = self.read_u32(
                    j,
                    &what(&jname),
                    &Want { ty: Type::Vec4, components: JOINT_TYPES },
                )?;
                same_count(j, count, &jname)?;
                let wname = format!("WEIGHTS_{set}");
                let (count, wv) = self.read_f32(
                    w,
                    &what(&wname),
                    &Want { ty: Type::Vec4, components: WEIGHT_TYPES },
                )?;
                same_count(w, count, &wname)?;
                let mut js = Vec::with_capacity(vertices);
                for (v, q) in jv.chunks_exact(4).enumerate() {
                    let mut a = [0u16; 4];
                    for (k, (d, &s)) in a.iter_mut().zip(q).enumerate() {
                        if s as usize >= joint_count {
                            bail!(
                                "{here}: vertex {v}: {jname} component {k} is joint {s}, but the skin has {joint_count} joints (accessor {j})"
                            );
                        }
                        *d = s as u16;
                    }
                    js.push(a);
                }
                Ok((js, wv.chunks_exact(4).map(le_f32x4).collect()))
            };
            let (js, ws) = influences(j0, w0, 0)?;
            out.joints.extend(js);
            out.weights.extend(ws);
            match set1 {
                Some((j, w)) => {
                    let (js, ws) = influences(j, w, 1)?;
                    out.joints1.get_or_insert_with(|| vec![[0; 4]; first_vertex]).extend(js);
                    out.weights1.get_or_insert_with(|| vec![[0.0; 4]; first_vertex]).extend(ws);
                }
                None => {
                    if let (Some(j), Some(w)) = (&mut out.joints1, &mut out.weights1) {
                        j.resize(first_vertex + vertices, [0; 4]);
                        w.resize(first_vertex + vertices, [0.0; 4]);
                    }
                }
            }

            let first_index = out.indices.len();
            match prim.indices {
                Some(a) => {
                    let a = a.value();
                    let name = what("indices");
                    let (count, idx) = self.read_u32(
                        a,
                        &name,
                        &Want { ty: Type::Scalar, components: INDEX_TYPES },
                    )?;
                    if count % 3 != 0 {
                        bail!(
                            "accessor {a} ({name}): count {count} is not a multiple of 3 (TRIANGLES)"
                        );
                    }
                    out.indices.reserve(count);
                    for (k, &i) in idx.iter().enumerate() {
                        if i as usize >= vertices {
                            bail!(
                                "accessor {a} ({name}): index {k} is vertex {i}, but the primitive has {vertices} vertices"
                            );
                        }
                        out.indices.push(i + first_vertex as u32);
                    }
                }
                None => {
                    if vertices % 3 != 0 {
                        bail!(
                            "{here}: {vertices} vertices without indices is not a multiple of 3 (TRIANGLES)"
                        );
                    }
                    self.spend(vertices, &|| format!("{here}: generated indices"))?;
                    out.indices.extend(first_vertex as u32..(first_vertex + vertices) as u32);
                }
            }
            let index_count = out.indices.len() - first_index;
            if out.indices.len() > u32::MAX as usize {
                bail!("{here}: too many indices in total");
            }
            out.primitives.push(PrimitiveRange {
                first_vertex: first_vertex as u32,
                vertex_count: vertices as u32,
                first_index: first_index as u32,
                index_count: index_count as u32,
                indexed: prim.indices.is_some(),
            });
        }
        Ok(out)
    }

    fn animation(
        &self,
        a: usize,
        node_of: &[Option<u16>],
        skeleton: &Skeleton,
    ) -> Result<Animation> {
        let anim = &self.root.animations[a];
        let alabel = self.animation_label(a);
        let mut channels: Vec<Channel> = Vec::new();
        let mut seen = vec![[false; 3]; skeleton.len()];
        for (c, ch) in anim.channels.iter().enumerate() {
            let path = match ch.target.path {
                Checked::Valid(Property::Translation) => Path::Translation,
                Checked::Valid(Property::Rotation) => Path::Rotation,
                Checked::Valid(Property::Scale) => Path::Scale,
                Checked::Valid(Property::MorphTargetWeights) | Checked::Invalid => continue,
            };
            let g = ch.target.node.value();
            let Some(target) = node_of.get(g) else {
                bail!(
                    "{alabel} channel {c}: target node {g} does not exist ({} nodes)",
                    node_of.len()
                );
            };
            let Some(node) = *target else { continue };
            let path_name = match path {
                Path::Translation => "translation",
                Path::Rotation => "rotation",
                Path::Scale => "scale",
            };
            let here = format!("{alabel} channel {c} ({path_name} of {})", self.node_label(g));
            if skeleton.rest_matrix[node as usize].is_some() {
                bail!(
                    "{here}: the node is given as a matrix that is not a TRS, and cannot be animated"
                );
            }
            let Some(seen) = seen.get_mut(node as usize).and_then(|s| s.get_mut(path as usize))
            else {
                bail!("{here}: target is not a skeleton node");
            };
            if std::mem::replace(seen, true) {
                bail!("{here}: a second channel for the same node and path");
            }
            let s = ch.sampler.value();
            let Some(sampler) = anim.samplers.get(s) else {
                bail!("{here}: sampler {s} does not exist ({} samplers)", anim.samplers.len());
            };
            let interpolation = match sampler.interpolation {
                Checked::Valid(JsonInterpolation::Step) => Interpolation::Step,
                Checked::Valid(JsonInterpolation::Linear) => Interpolation::Linear,
                Checked::Valid(JsonInterpolation::CubicSpline) => Interpolation::CubicSpline,
                Checked::Invalid => bail!("{here}: sampler {s} has an invalid interpolation"),
            };
            let input = sampler.input.value();
            let iname = format!("input of {here}");
            let (keys, times) =
                self.read_f32(input, &iname, &Want { ty: Type::Scalar, components: F32 })?;
            let mut previous = None;
            for (k, &t) in times.iter().enumerate() {
                if !t.is_finite() || (k == 0 && t < 0.0) {
                    bail!("accessor {input} ({iname}): time {k} is {t}, not a finite time >= 0");
                }
                if let Some(p) = previous
                    && t <= p
                {
                    bail!(
                        "accessor {input} ({iname}): time {k} ({t}) is not greater than time {} ({p})",
                        k - 1
                    );
                }
                previous = Some(t);
            }
            let output = sampler.output.value();
            let oname = format!("output of {here}");
            let want = match path {
                Path::Rotation => Want { ty: Type::Vec4, components: ROTATION_TYPES },
                Path::Translation | Path::Scale => Want { ty: Type::Vec3, components: F32 },
            };
            let (count, values) = self.read_f32(output, &oname, &want)?;
            let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
            if interpolation == Interpolation::CubicSpline && keys < 2 {
                bail!("{here}: CUBICSPLINE needs at least 2 keys, the input has {keys}");
            }
            if Some(count) != keys.checked_mul(per_key) {
                bail!(
                    "accessor {output} ({oname}): {count} values for {keys} keys (expected {}{})",
                    keys as u128 * per_key as u128,
                    if per_key == 3 { ": in-tangent, value and out-tangent per key" } else { "" }
                );
            }
            channels.push(Channel { node, path, interpolation, times, values });
        }
        Ok(Animation { name: self.animation_names.get(a).cloned().flatten(), channels })
    }
}

/// Translation, rotation, scale.
type Trs = ([f32; 3], [f32; 4], [f32; 3]);

/// Joint indices and weights of one set (`JOINTS_n`, `WEIGHTS_n`).
type Influences = (Vec<[u16; 4]>, Vec<[f32; 4]>);

const IDENTITY: [f32; 16] =
    [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

fn le_f32x3(c: &[f32]) -> [f32; 3] {
    let mut a = [0.0; 3];
    for (d, s) in a.iter_mut().zip(c) {
        *d = *s;
    }
    a
}

fn le_f32x4(c: &[f32]) -> [f32; 4] {
    let mut a = [0.0; 4];
    for (d, s) in a.iter_mut().zip(c) {
        *d = *s;
    }
    a
}

fn le_f32x16(c: &[f32]) -> [f32; 16] {
    let mut a = [0.0; 16];
    for (d, s) in a.iter_mut().zip(c) {
        *d = *s;
    }
    a
}

/// `M = T · R · S` from a column-major matrix, in f64; `exact` when recomposing reproduces the
/// matrix (see [`Skeleton::rest_matrix`]).
fn decompose(m: &[f32; 16]) -> (Trs, bool) {
    let t = [m[12], m[13], m[14]];
    let col = |j: usize| [f64::from(m[4 * j]), f64::from(m[4 * j + 1]), f64::from(m[4 * j + 2])];
    let c = [col(0), col(1), col(2)];
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    };
    let det = {
        let x = cross(c[1], c[2]);
        c[0][0] * x[0] + c[0][1] * x[1] + c[0][2] * x[2]
    };
    let mut s = [len(c[0]), len(c[1]), len(c[2])];
    if det < 0.0 {
        s[0] = -s[0];
    }
    let s32 = [s[0] as f32, s[1] as f32, s[2] as f32];
    if s.iter().any(|x| x.is_nan() || x.abs() <= 1e-30 || x.is_infinite()) {
        return ((t, [0.0, 0.0, 0.0, 1.0], s32), false);
    }
    // r[row][col]
    let r = |i: usize, j: usize| c[j][i] / s[j];
    let trace = r(0, 0) + r(1, 1) + r(2, 2);
    let q = if trace > 0.0 {
        let k = (trace + 1.0).sqrt() * 2.0;
        [(r(2, 1) - r(1, 2)) / k, (r(0, 2) - r(2, 0)) / k, (r(1, 0) - r(0, 1)) / k, 0.25 * k]
    } else if r(0, 0) > r(1, 1) && r(0, 0) > r(2, 2) {
        let k = (1.0 + r(0, 0) - r(1, 1) - r(2, 2)).sqrt() * 2.0;
        [0.25 * k, (r(0, 1) + r(1, 0)) / k, (r(0, 2) + r(2, 0)) / k, (r(2, 1) - r(1, 2)) / k]
    } else if r(1, 1) > r(2, 2) {
        let k = (1.0 + r(1, 1) - r(0, 0) - r(2, 2)).sqrt() * 2.0;
        [(r(0, 1) + r(1, 0)) / k, 0.25 * k, (r(1, 2) + r(2, 1)) / k, (r(0, 2) - r(2, 0)) / k]
    } else {
        let k = (1.0 + r(2, 2) - r(0, 0) - r(1, 1)).sqrt() * 2.0;
        [(r(0, 2) + r(2, 0)) / k, (r(1, 2) + r(2, 1)) / k, 0.25 * k, (r(1, 0) - r(0, 1)) / k]
    };
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let q32 = if n.is_finite() && n > 0.0 {
        [(q[0] / n) as f32, (q[1] / n) as f32, (q[2] / n) as f32, (q[3] / n) as f32]
    } else {
        return ((t, [0.0, 0.0, 0.0, 1.0], s32), false);
    };
    // Recompose with the rounded values and compare.
    let [x, y, z, w] = q32.map(f64::from);
    let rot = [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w)],
        [2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w)],
        [2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y)],
    ]; // rot[col][row]
    let mut exact = m[3] == 0.0 && m[7] == 0.0 && m[11] == 0.0 && m[15] == 1.0;
    for j in 0..3 {
        let tol = 1e-5 * s[j].abs();
        for i in 0..3 {
            if (rot[j][i] * f64::from(s32[j]) - c[j][i]).abs() > tol {
                exact = false;
            }
        }
    }
    ((t, q32, s32), exact)
}
