//! Skins a glTF 2.0 character at one time of one of its animations with the crate's jobs,
//! writes the skinned mesh as Wavefront OBJ (and optionally a flat-shaded PNG), and checks it
//! against the f64 reference path.
//!
//! ```text
//! cargo run --release --example skin_gltf -- FILE --time T [--dqs] [--anim NAME]
//!     --obj OUT.obj [--png OUT.png] [--size PIXELS]
//! ```
//!
//! * `FILE`: a binary glTF (`.glb`) with a skinned mesh, read by `quatlanes_assets::gltf_skin`
//!   (which parses the JSON with the `gltf` crate's serde types and decodes every accessor
//!   itself, with bounds checks: malformed files are errors naming the accessor, buffer view,
//!   node or channel, never a panic).
//! * `--time T`: seconds. Outside the animation's key range the first or last key holds
//!   (clamping, as glTF specifies: CesiumMan's first key is at 1/24 s, so `--time 0` gives
//!   its first key).
//! * `--anim NAME`: the animation with this name (or, if none has it, this 0-based index);
//!   default the file's first animation. A file without animations is skinned at its rest pose.
//! * `--dqs`: dual-quaternion skinning instead of linear blend skinning.
//! * `--obj OUT.obj`: the skinned mesh: `v x y z` lines in the vertex order of the glTF
//!   primitives (all primitives of the mesh, in order), then `f a b c` lines (1-based).
//! * `--png OUT.png`: a flat-shaded picture: orthographic front view (looking down −z, +y up,
//!   the glTF front +z towards the viewer), z-buffer, Lambert shading from each triangle's face
//!   normal (two-sided). `--size` sets its width and height (default 512).
//!
//! Skinning in scene space, as the glTF specification defines it: the skeleton holds every skin
//! joint and all of its ancestors (joints or not), so each joint's world transform includes
//! its non-joint ancestors (CesiumMan's `Z_UP` and `Armature` matrix nodes); the skinned mesh
//! node's own transform is ignored. Jobs: `ClipBuilder` (the glTF channels → one clip),
//! `SamplingJob` (clamped, slerp) → `LocalToModelJob` → `SkinningPaletteJob` (world × inverse
//! bind, with the normal palette) → `LbsJob` (or `DualQuatPaletteJob` + `DqsJob`), with 4 or 8
//! influences per vertex.
//!
//! Check: the same frame on the reference path in f64 (`quatlanes::reference`): the glTF
//! channels sampled directly by the specification's formulas (clamp, STEP, LINEAR with slerp,
//! CUBICSPLINE), `T·R·S`, local-to-model, palette, `skin_lbs` / `skin_dqs`. The largest position
//! deviation is printed, also relative to the mesh size (the diagonal of the skinned mesh's
//! bounding box); the example fails if that exceeds [`BOUND`].

use quatlanes::reference::{self, DualQuat, Hierarchy, Mat4, Quat, Roots, Vec3};
use quatlanes::skeleton::{
    ChannelKind, ClipBuilder, DqsJob, DualQuatPaletteJob, Interpolation, LbsJob, LocalToModelJob,
    PaletteDualQuat, PaletteMatrix, SamplingJob, Skeleton, SkinningPaletteJob, Track,
};
use quatlanes::{AffineBuf, Kernels, TrsBuf, Vec3Buf};
use quatlanes_assets::gltf_skin::{self, Animation, Character, Path as ChannelPath};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The largest accepted position deviation from the f64 reference, relative to the mesh size.
const BOUND: f64 = 1e-4;

const USAGE: &str = "usage: skin_gltf FILE --time T [--dqs] [--anim NAME] --obj OUT.obj \
                     [--png OUT.png] [--size PIXELS]";

/// The command line.
#[derive(Debug)]
struct Args {
    file: PathBuf,
    time: f32,
    dqs: bool,
    anim: Option<String>,
    obj: PathBuf,
    png: Option<PathBuf>,
    size: usize,
}

fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Args, String> {
    let (mut file, mut time, mut dqs, mut anim, mut obj, mut png, mut size) =
        (None, None, false, None, None, None, 512);
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| it.next().ok_or_else(|| format!("{flag} needs a value"));
        match a.as_str() {
            "--time" => {
                let v = value("--time")?;
                let t: f32 =
                    v.parse().map_err(|_| format!("--time: {v:?} is not a number of seconds"))?;
                if t.is_nan() {
                    return Err("--time: NaN is not a time".into());
                }
                time = Some(t);
            }
            "--dqs" => dqs = true,
            "--anim" => anim = Some(value("--anim")?),
            "--obj" => obj = Some(PathBuf::from(value("--obj")?)),
            "--png" => png = Some(PathBuf::from(value("--png")?)),
            "--size" => {
                let v = value("--size")?;
                size =
                    v.parse().ok().filter(|s| (16..=8192).contains(s)).ok_or_else(|| {
                        format!("--size: {v:?} is not a pixel count from 16 to 8192")
                    })?;
            }
            "-h" | "--help" => return Err(USAGE.into()),
            s if s.starts_with("--") => return Err(format!("unknown option {s}\n{USAGE}")),
            _ if file.is_some() => return Err(format!("a second input file {a:?}\n{USAGE}")),
            _ => file = Some(PathBuf::from(a)),
        }
    }
    Ok(Args {
        file: file.ok_or_else(|| format!("no glTF file given\n{USAGE}"))?,
        time: time.ok_or_else(|| format!("--time T is required\n{USAGE}"))?,
        dqs,
        anim,
        obj: obj.ok_or_else(|| format!("--obj OUT.obj is required\n{USAGE}"))?,
        png,
        size,
    })
}

/// A readable name of animation `i`.
fn animation_label(ch: &Character, i: usize) -> String {
    match ch.animations.get(i).and_then(|a| a.name.as_deref()) {
        Some(n) => format!("{n:?} (animation {i})"),
        None => format!("animation {i} (unnamed)"),
    }
}

/// The animation `--anim` names: by name first, then as an index; `None` picks the first.
fn select_animation(ch: &Character, anim: Option<&str>) -> Result<Option<usize>, String> {
    let Some(want) = anim else {
        return Ok((!ch.animations.is_empty()).then_some(0));
    };
    if let Some(i) = ch.animations.iter().position(|a| a.name.as_deref() == Some(want)) {
        return Ok(Some(i));
    }
    if let Ok(i) = want.parse::<usize>()
        && i < ch.animations.len()
    {
        return Ok(Some(i));
    }
    let names: Vec<String> = (0..ch.animations.len()).map(|i| animation_label(ch, i)).collect();
    Err(format!(
        "--anim: no animation {want:?}; the file has {}",
        if names.is_empty() { "none".to_string() } else { names.join(", ") }
    ))
}

/// The skinned mesh of one frame, from the jobs and from the f64 reference.
#[derive(Debug)]
struct Skinned {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    reference_positions: Vec<[f64; 3]>,
    reference_normals: Option<Vec<[f64; 3]>>,
}

impl Skinned {
    /// The diagonal of the reference's bounding box.
    fn size(&self) -> f64 {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &self.reference_positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let d: f64 = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum();
        if d.is_finite() { d.sqrt() } else { 0.0 }
    }

    /// Largest absolute coordinate difference of the positions (NaN counts as infinite).
    fn position_deviation(&self) -> f64 {
        max_deviation(&self.positions, &self.reference_positions)
    }

    /// Largest absolute component difference of the normals, if the mesh has normals.
    fn normal_deviation(&self) -> Option<f64> {
        Some(max_deviation(self.normals.as_ref()?, self.reference_normals.as_ref()?))
    }
}

fn max_deviation(a: &[[f32; 3]], b: &[[f64; 3]]) -> f64 {
    let mut worst = if a.len() == b.len() { 0.0f64 } else { f64::INFINITY };
    for (p, q) in a.iter().zip(b) {
        for k in 0..3 {
            let d = (f64::from(p[k]) - q[k]).abs();
            worst = if d.is_nan() { f64::INFINITY } else { worst.max(d) };
        }
    }
    worst
}

/// Column-major 4×4 → the 12 affine entries (the bottom row is dropped: glTF's inverse bind
/// matrices are affine).
fn affine_of(m: &[f32; 16]) -> [f32; 12] {
    [m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10], m[12], m[13], m[14]]
}

fn kind_of(p: ChannelPath) -> ChannelKind {
    match p {
        ChannelPath::Translation => ChannelKind::Translation,
        ChannelPath::Rotation => ChannelKind::Rotation,
        ChannelPath::Scale => ChannelKind::Scale,
    }
}

fn interpolation_of(i: gltf_skin::Interpolation) -> Interpolation {
    match i {
        gltf_skin::Interpolation::Step => Interpolation::Step,
        gltf_skin::Interpolation::Linear => Interpolation::Linear,
        gltf_skin::Interpolation::CubicSpline => Interpolation::CubicSpline,
    }
}

/// Skins `ch` at `time` of animation `anim` (`None`: the rest pose) with the jobs on `kernels`,
/// and on the f64 reference path.
fn skin(
    ch: &Character,
    anim: Option<usize>,
    time: f32,
    dqs: bool,
    kernels: Kernels,
) -> Result<Skinned, String> {
    let sk = &ch.skeleton;
    let mesh = &ch.mesh;
    let err = |what: &str, e: quatlanes::Error| format!("{what}: {e}");
    // A node given as a matrix that is not T·R·S (shear, projective row) has no TRS pose.
    if let Some(i) = sk.rest_matrix.iter().position(Option::is_some) {
        return Err(format!(
            "node {} ({:?}) has a matrix that is not a translation·rotation·scale (shear or a \
             projective row); the TRS local-to-model job cannot represent it",
            sk.gltf_nodes.get(i).copied().unwrap_or(0),
            sk.names.get(i).map_or("", String::as_str)
        ));
    }
    let n = sk.len();
    let rest_rows: Vec<[f32; 10]> = (0..n)
        .map(|i| {
            let (t, r, s) = (sk.translations[i], sk.rotations[i], sk.scales[i]);
            [t[0], t[1], t[2], r[0], r[1], r[2], r[3], s[0], s[1], s[2]]
        })
        .collect();
    let rest = TrsBuf::from_rows(&rest_rows);

    // Sample: the glTF channels as one clip, then the pose at `time` (clamped, slerp).
    let mut builder = ClipBuilder::new(rest.view());
    let animation = anim.and_then(|a| ch.animations.get(a));
    for c in animation.map_or(&[][..], |a| &a.channels) {
        builder.track(Track {
            joint: usize::from(c.node),
            kind: kind_of(c.path),
            interpolation: interpolation_of(c.interpolation),
            times: &c.times,
            values: &c.values,
        });
    }
    let clip = builder.build().map_err(|e| err("animation", e))?;
    let mut pose = TrsBuf::zeros(n);
    SamplingJob::new(clip.view(), time, pose.view_mut())
        .run_with(kernels)
        .map_err(|e| err("sampling", e))?;

    // World (scene-space) transforms of every skeleton node.
    let skeleton = Skeleton::new(&sk.parents).map_err(|e| err("skeleton", e))?;
    let mut world = AffineBuf::zeros(n);
    LocalToModelJob::new(&skeleton, pose.view(), world.view_mut())
        .run_with(kernels)
        .map_err(|e| err("local to model", e))?;

    // Palette: world(joint) · inverse bind, in skin joint order.
    let joint_rows: Vec<[f32; 12]> = sk
        .skin_joints
        .iter()
        .map(|&node| world.row(usize::from(node)).unwrap_or([f32::NAN; 12]))
        .collect();
    let joint_world = AffineBuf::from_rows(&joint_rows);
    let ib_rows: Vec<[f32; 12]> = ch.inverse_binds.iter().map(affine_of).collect();
    let inverse_binds = AffineBuf::from_rows(&ib_rows);
    let joints = joint_rows.len();
    let mut palette = vec![PaletteMatrix::IDENTITY; joints];
    let mut normal_palette = vec![PaletteMatrix::IDENTITY; joints];
    SkinningPaletteJob::new(joint_world.view(), inverse_binds.view(), &mut palette)
        .with_normal_palette(&mut normal_palette)
        .run_with(kernels)
        .map_err(|e| err("palette", e))?;

    // Influences, SoA: slot k of every vertex.
    let mut slot_joints: Vec<Vec<u16>> =
        (0..4).map(|k| mesh.joints.iter().map(|j| j[k]).collect()).collect();
    let mut slot_weights: Vec<Vec<f32>> =
        (0..4).map(|k| mesh.weights.iter().map(|w| w[k]).collect()).collect();
    if let (Some(j1), Some(w1)) = (&mesh.joints1, &mesh.weights1) {
        slot_joints.extend((0..4).map(|k| j1.iter().map(|j| j[k]).collect::<Vec<u16>>()));
        slot_weights.extend((0..4).map(|k| w1.iter().map(|w| w[k]).collect::<Vec<f32>>()));
    }
    let streams = Streams {
        joints: slot_joints.iter().map(Vec::as_slice).collect(),
        weights: slot_weights.iter().map(Vec::as_slice).collect(),
        positions: Vec3Buf::from_rows(&mesh.positions),
        normals: mesh.normals.as_deref().map(Vec3Buf::from_rows),
    };
    let (positions, normals) = if slot_joints.len() == 8 {
        streams.skin::<8>(&palette, &normal_palette, dqs, kernels)?
    } else {
        streams.skin::<4>(&palette, &normal_palette, dqs, kernels)?
    };

    let (reference_positions, reference_normals) = reference_skin(ch, animation, time, dqs)?;
    Ok(Skinned { positions, normals, reference_positions, reference_normals })
}

/// The mesh's vertex streams, ready for the skinning jobs.
struct Streams<'a> {
    joints: Vec<&'a [u16]>,
    weights: Vec<&'a [f32]>,
    positions: Vec3Buf,
    normals: Option<Vec3Buf>,
}

/// Skinned positions and (if the mesh has them) normals.
type Output = (Vec<[f32; 3]>, Option<Vec<[f32; 3]>>);

impl Streams<'_> {
    /// LBS (positions and normals through the normal palette) or DQS with `K` influences.
    fn skin<const K: usize>(
        &self,
        palette: &[PaletteMatrix],
        normal_palette: &[PaletteMatrix],
        dqs: bool,
        kernels: Kernels,
    ) -> Result<Output, String> {
        let err = |what: &str, e: quatlanes::Error| format!("{what}: {e}");
        let v = self.positions.len();
        let joints: [&[u16]; K] =
            std::array::from_fn(|k| self.joints.get(k).copied().unwrap_or_default());
        let weights: [&[f32]; K] =
            std::array::from_fn(|k| self.weights.get(k).copied().unwrap_or_default());
        let mut p = Vec3Buf::zeros(v);
        let mut nrm = Vec3Buf::zeros(if self.normals.is_some() { v } else { 0 });
        if dqs {
            let mut dq = vec![PaletteDualQuat::IDENTITY; palette.len()];
            DualQuatPaletteJob { palette, dual_quats: &mut dq }
                .run_with(kernels)
                .map_err(|e| err("dual-quaternion palette", e))?;
            let mut job =
                DqsJob::<K>::new(&dq, joints, weights, self.positions.view(), p.view_mut());
            if let Some(n) = &self.normals {
                job = job.with_normals(n.view(), nrm.view_mut());
            }
            job.run_with(kernels).map_err(|e| err("DQS", e))?;
        } else {
            let mut job =
                LbsJob::<K>::new(palette, joints, weights, self.positions.view(), p.view_mut())
                    .with_normal_palette(normal_palette);
            if let Some(n) = &self.normals {
                job = job.with_normals(n.view(), nrm.view_mut());
            }
            job.run_with(kernels).map_err(|e| err("LBS", e))?;
        }
        let rows = |b: &Vec3Buf| (0..b.len()).map(|i| b.row(i).unwrap_or([f32::NAN; 3])).collect();
        Ok((rows(&p), self.normals.as_ref().map(|_| rows(&nrm))))
    }
}

// ---------------------------------------------------------------------------------------------
// The f64 reference path

/// One channel sampled at `time` in f64 as glTF 2.0 (Appendix C) specifies: clamped outside
/// the keys; STEP holds the earlier key; LINEAR lerps, or slerps rotations (shortest path);
/// CUBICSPLINE is the Hermite spline with tangents scaled by the key interval, rotations
/// normalised after it. The result holds the path's 3 or 4 components (then a 0).
fn sample_channel(c: &gltf_skin::Channel, time: f64) -> [f64; 4] {
    let comps = c.path.components();
    let cubic = c.interpolation == gltf_skin::Interpolation::CubicSpline;
    // Part 0 in-tangent, 1 value, 2 out-tangent (CUBICSPLINE); otherwise the value.
    let get = |k: usize, part: usize| -> [f64; 4] {
        let base = if cubic { (3 * k + part) * comps } else { k * comps };
        std::array::from_fn(|i| {
            if i < comps { c.values.get(base + i).map_or(f64::NAN, |v| f64::from(*v)) } else { 0.0 }
        })
    };
    let n = c.times.len();
    let t = |k: usize| c.times.get(k).map_or(f64::NAN, |t| f64::from(*t));
    if n == 0 {
        return [f64::NAN; 4];
    }
    if time <= t(0) {
        return get(0, 1);
    }
    if time >= t(n - 1) {
        return get(n - 1, 1);
    }
    let k = c.times.partition_point(|x| f64::from(*x) <= time).clamp(1, n - 1) - 1;
    let (t0, t1) = (t(k), t(k + 1));
    let d = t1 - t0;
    let s = (time - t0) / d;
    match c.interpolation {
        gltf_skin::Interpolation::Step => get(k, 1),
        gltf_skin::Interpolation::Linear => {
            let (a, b) = (get(k, 1), get(k + 1, 1));
            if c.path == ChannelPath::Rotation {
                reference::quat_slerp(Quat::from_xyzw(a), Quat::from_xyzw(b), s).to_xyzw()
            } else {
                std::array::from_fn(|i| a[i] + s * (b[i] - a[i]))
            }
        }
        gltf_skin::Interpolation::CubicSpline => {
            let (v0, b0, a1, v1) = (get(k, 1), get(k, 2), get(k + 1, 0), get(k + 1, 1));
            let (s2, s3) = (s * s, s * s * s);
            let v: [f64; 4] = std::array::from_fn(|i| {
                (2.0 * s3 - 3.0 * s2 + 1.0) * v0[i]
                    + d * (s3 - 2.0 * s2 + s) * b0[i]
                    + (-2.0 * s3 + 3.0 * s2) * v1[i]
                    + d * (s3 - s2) * a1[i]
            });
            if c.path == ChannelPath::Rotation {
                Quat::from_xyzw(v).normalize().to_xyzw()
            } else {
                v
            }
        }
    }
}

/// Reference positions and (if the mesh has them) normals, in f64.
type ReferenceOutput = (Vec<[f64; 3]>, Option<Vec<[f64; 3]>>);

/// The reference: positions and normals of the mesh skinned in f64.
fn reference_skin(
    ch: &Character,
    animation: Option<&Animation>,
    time: f32,
    dqs: bool,
) -> Result<ReferenceOutput, String> {
    let sk = &ch.skeleton;
    let err = |what: &str, e: quatlanes::Error| format!("reference {what}: {e}");
    let v3 = |a: [f32; 3]| a.map(f64::from);
    let mut t: Vec<[f64; 3]> = sk.translations.iter().copied().map(v3).collect();
    let mut r: Vec<[f64; 4]> = sk.rotations.iter().map(|q| q.map(f64::from)).collect();
    let mut s: Vec<[f64; 3]> = sk.scales.iter().copied().map(v3).collect();
    for c in animation.map_or(&[][..], |a| &a.channels) {
        let x = sample_channel(c, f64::from(time));
        let node = usize::from(c.node);
        match c.path {
            ChannelPath::Translation => t.get_mut(node).map(|d| *d = [x[0], x[1], x[2]]),
            ChannelPath::Rotation => r.get_mut(node).map(|d| *d = x),
            ChannelPath::Scale => s.get_mut(node).map(|d| *d = [x[0], x[1], x[2]]),
        };
    }
    let locals: Vec<Mat4<f64>> = (0..sk.len())
        .map(|i| {
            reference::trs_to_affine(
                Vec3::from_array(t[i]),
                Quat::from_xyzw(r[i]),
                Vec3::from_array(s[i]),
            )
        })
        .collect();
    let h = Hierarchy::new(&sk.parents, Roots::Many).map_err(|e| err("hierarchy", e))?;
    let mut world = vec![Mat4::identity(); sk.len()];
    reference::local_to_model(&h, &locals, &mut world).map_err(|e| err("local to model", e))?;
    let joint_world: Vec<Mat4<f64>> = sk
        .skin_joints
        .iter()
        .map(|&n| world.get(usize::from(n)).copied().unwrap_or_else(Mat4::identity))
        .collect();
    let ib: Vec<Mat4<f64>> = ch
        .inverse_binds
        .iter()
        .map(|m| {
            let m = m.map(f64::from);
            Mat4::from_cols([
                [m[0], m[1], m[2], m[3]],
                [m[4], m[5], m[6], m[7]],
                [m[8], m[9], m[10], m[11]],
                [m[12], m[13], m[14], m[15]],
            ])
        })
        .collect();
    let mut palette = vec![Mat4::identity(); joint_world.len()];
    reference::skinning_palette(&joint_world, &ib, &mut palette).map_err(|e| err("palette", e))?;

    let mesh = &ch.mesh;
    let nv = mesh.positions.len();
    let pos: Vec<Vec3<f64>> = mesh.positions.iter().map(|p| Vec3::from_array(v3(*p))).collect();
    let nrm: Vec<Vec3<f64>> = match &mesh.normals {
        Some(n) => n.iter().map(|p| Vec3::from_array(v3(*p))).collect(),
        None => vec![Vec3::zero(); nv],
    };
    let influences = |j: &[[u16; 4]], w: &[[f32; 4]]| -> Vec<reference::Influences<f64>> {
        j.iter().zip(w).map(|(j, w)| reference::Influences::new(*j, w.map(f64::from))).collect()
    };
    let first = influences(&mesh.joints, &mesh.weights);
    let second = match (&mesh.joints1, &mesh.weights1) {
        (Some(j), Some(w)) => Some(influences(j, w)),
        _ => None,
    };
    let (mut op, mut on) = (vec![Vec3::zero(); nv], vec![Vec3::zero(); nv]);
    match (dqs, &second) {
        (false, _) => {
            reference::skin_lbs(&palette, &pos, &nrm, &first, &mut op, &mut on)
                .map_err(|e| err("LBS", e))?;
            if let Some(second) = &second {
                // LBS is a sum over the influences: slots 5 to 8 add to slots 1 to 4.
                let (mut p2, mut n2) = (vec![Vec3::zero(); nv], vec![Vec3::zero(); nv]);
                reference::skin_lbs(&palette, &pos, &nrm, second, &mut p2, &mut n2)
                    .map_err(|e| err("LBS", e))?;
                for (a, b) in op.iter_mut().zip(p2).chain(on.iter_mut().zip(n2)) {
                    *a = *a + b;
                }
            }
        }
        (true, None) => {
            let mut dq = vec![DualQuat::identity(); palette.len()];
            reference::dual_quat_palette(&palette, &mut dq).map_err(|e| err("DQS palette", e))?;
            reference::skin_dqs(&dq, &pos, &nrm, &first, &mut op, &mut on)
                .map_err(|e| err("DQS", e))?;
        }
        (true, Some(second)) => {
            let mut dq = vec![DualQuat::identity(); palette.len()];
            reference::dual_quat_palette(&palette, &mut dq).map_err(|e| err("DQS palette", e))?;
            skin_dqs8(&dq, &pos, &nrm, &first, second, &mut op, &mut on)?;
        }
    }
    let out = |v: &[Vec3<f64>]| v.iter().map(|p| p.to_array()).collect();
    Ok((out(&op), mesh.normals.as_ref().map(|_| out(&on))))
}

/// `reference::skin_dqs`'s formula with 8 influences (that function takes 4): pivot = the
/// strongest slot (the first on ties), signs aligned to it, blend normalised, then applied.
fn skin_dqs8(
    palette: &[DualQuat<f64>],
    pos: &[Vec3<f64>],
    nrm: &[Vec3<f64>],
    first: &[reference::Influences<f64>],
    second: &[reference::Influences<f64>],
    out_p: &mut [Vec3<f64>],
    out_n: &mut [Vec3<f64>],
) -> Result<(), String> {
    for (v, (a, b)) in first.iter().zip(second).enumerate() {
        let slots: Vec<(u16, f64)> = a
            .joints
            .iter()
            .zip(a.weights)
            .chain(b.joints.iter().zip(b.weights))
            .map(|(j, w)| (*j, w))
            .collect();
        let dq = |j: u16| {
            palette
                .get(usize::from(j))
                .copied()
                .ok_or_else(|| format!("reference DQS: vertex {v} names joint {j}"))
        };
        let mut best = 0;
        for (k, s) in slots.iter().enumerate() {
            if s.1 > slots[best].1 {
                best = k;
            }
        }
        let pivot = dq(slots[best].0)?;
        let mut blend = DualQuat::default();
        for &(j, w) in &slots {
            let d = dq(j)?;
            let w = if pivot.dot_real(d) < 0.0 { -w } else { w };
            blend = blend + d.scale(w);
        }
        let b = blend.normalize();
        if let (Some(p), Some(o)) = (pos.get(v), out_p.get_mut(v)) {
            *o = b.transform_point(*p);
        }
        if let (Some(n), Some(o)) = (nrm.get(v), out_n.get_mut(v)) {
            *o = b.transform_vector(*n);
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// OBJ

/// `v` lines (shortest `f32` decimals, which read back exactly), then `f` lines (1-based).
fn write_obj(
    w: &mut impl Write,
    header: &str,
    positions: &[[f32; 3]],
    indices: &[u32],
) -> std::io::Result<()> {
    for line in header.lines() {
        writeln!(w, "# {line}")?;
    }
    for p in positions {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
    }
    for t in indices.chunks_exact(3) {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    w.flush()
}

// ---------------------------------------------------------------------------------------------
// Flat-shaded picture and a minimal PNG encoder

/// Background colour.
const BACKGROUND: [u8; 3] = [255, 255, 255];

/// An RGB image of the mesh: orthographic front view (x right, y up, looking down −z), the
/// mesh's bounding box fitted with a margin, z-buffered (larger z is nearer), each triangle in
/// one colour: `0.2 + 0.8·|n·l|` of a base colour, `n` its face normal, `l` a light from the
/// upper left front. Triangles with a non-finite or out-of-range corner are skipped.
fn render(positions: &[[f32; 3]], indices: &[u32], size: usize) -> Vec<u8> {
    let mut rgb = BACKGROUND.repeat(size * size);
    let mut depth = vec![f64::NEG_INFINITY; size * size];
    let finite: Vec<&[f32; 3]> =
        positions.iter().filter(|p| p.iter().all(|x| x.is_finite())).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &finite {
        for k in 0..2 {
            lo[k] = lo[k].min(f64::from(p[k]));
            hi[k] = hi[k].max(f64::from(p[k]));
        }
    }
    if finite.is_empty() {
        return rgb;
    }
    let margin = size as f64 * 0.05;
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-30);
    let scale = (size as f64 - 2.0 * margin) / extent;
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let half = size as f64 / 2.0;
    // Screen position (pixels, row 0 at the top) and depth.
    let project =
        |p: [f64; 3]| [half + (p[0] - centre[0]) * scale, half - (p[1] - centre[1]) * scale, p[2]];
    let light = {
        let l = [-0.4f64, 0.5, 1.0];
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        l.map(|x| x / n)
    };
    let base = [110.0f64, 150.0, 210.0];
    for t in indices.chunks_exact(3) {
        let corner = |i: u32| {
            positions
                .get(i as usize)
                .map(|p| p.map(f64::from))
                .filter(|p| p.iter().all(|x| x.is_finite()))
        };
        let (Some(a), Some(b), Some(c)) = (corner(t[0]), corner(t[1]), corner(t[2])) else {
            continue;
        };
        let (u, v) =
            ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if len.is_nan() || len <= 0.0 {
            continue;
        }
        let lambert = ((n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / len).abs();
        let shade = 0.2 + 0.8 * lambert;
        let colour = base.map(|c| (c * shade).round().clamp(0.0, 255.0) as u8);
        let (pa, pb, pc) = (project(a), project(b), project(c));
        let area = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
        if area == 0.0 {
            continue; // seen edge-on
        }
        let x0 = pa[0].min(pb[0]).min(pc[0]).floor().max(0.0) as usize;
        let x1 = (pa[0].max(pb[0]).max(pc[0]).ceil().min(size as f64)) as usize;
        let y0 = pa[1].min(pb[1]).min(pc[1]).floor().max(0.0) as usize;
        let y1 = (pa[1].max(pb[1]).max(pc[1]).ceil().min(size as f64)) as usize;
        for y in y0..y1 {
            for x in x0..x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let edge = |p: [f64; 3], q: [f64; 3]| {
                    ((q[0] - p[0]) * (py - p[1]) - (q[1] - p[1]) * (px - p[0])) / area
                };
                // Barycentric weights of a, b, c (each the sub-triangle opposite it).
                let (wa, wb, wc) = (edge(pb, pc), edge(pc, pa), edge(pa, pb));
                if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                    continue;
                }
                let z = wa * pa[2] + wb * pb[2] + wc * pc[2];
                let i = y * size + x;
                if let Some(d) = depth.get_mut(i)
                    && z > *d
                {
                    *d = z;
                    if let Some(px) = rgb.get_mut(3 * i..3 * i + 3) {
                        px.copy_from_slice(&colour);
                    }
                }
            }
        }
    }
    rgb
}

/// CRC-32 (ISO 3309, as PNG uses), table-driven.
fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut n = 0;
        while n < 256 {
            let mut c = n as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                k += 1;
            }
            t[n] = c;
            n += 1;
        }
        t
    };
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c = TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

/// Adler-32 (zlib's checksum).
fn adler32(bytes: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for chunk in bytes.chunks(5552) {
        for &x in chunk {
            a += u32::from(x);
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    (b << 16) | a
}

/// An 8-bit RGB PNG of `width × height` pixels (`rgb` row by row, top row first), compressed
/// with zlib's stored (uncompressed) deflate blocks: a valid PNG that every reader opens, about
/// 3 bytes per pixel.
fn encode_png(width: usize, height: usize, rgb: &[u8]) -> Vec<u8> {
    // Scanlines, each with filter type 0 (none).
    let mut raw = Vec::with_capacity(height * (3 * width + 1));
    for row in rgb.chunks(3 * width.max(1)).take(height) {
        raw.push(0);
        raw.extend_from_slice(row);
    }
    let mut z = vec![0x78, 0x01]; // deflate, 32 KiB window, no preset dictionary
    let blocks: Vec<&[u8]> = if raw.is_empty() { vec![&[]] } else { raw.chunks(65_535).collect() };
    for (i, block) in blocks.iter().enumerate() {
        z.push(u8::from(i + 1 == blocks.len())); // BFINAL, BTYPE 00 (stored)
        let len = block.len() as u16;
        z.extend_from_slice(&len.to_le_bytes());
        z.extend_from_slice(&(!len).to_le_bytes());
        z.extend_from_slice(block);
    }
    z.extend_from_slice(&adler32(&raw).to_be_bytes());

    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8; 4], data: &[u8]| {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let start = png.len();
        png.extend_from_slice(kind);
        png.extend_from_slice(data);
        let crc = crc32(&png[start..]);
        png.extend_from_slice(&crc.to_be_bytes());
    };
    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&(width as u32).to_be_bytes());
    ihdr.extend_from_slice(&(height as u32).to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8 bits, RGB, deflate, adaptive filters, no interlace
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &z);
    chunk(b"IEND", &[]);
    png
}

// ---------------------------------------------------------------------------------------------
// The run

/// What a run did.
#[derive(Debug)]
struct Report {
    character: Character,
    animation: Option<usize>,
    skinned: Skinned,
}

fn write_file(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), String> {
    let file = std::fs::File::create(path)
        .map_err(|e| format!("{}: cannot create: {e}", path.display()))?;
    write(&mut BufWriter::new(file)).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

fn run(args: &Args, kernels: Kernels) -> Result<Report, String> {
    let character = gltf_skin::load_path(&args.file).map_err(|e| e.to_string())?;
    let animation = select_animation(&character, args.anim.as_deref())?;
    let skinned = skin(&character, animation, args.time, args.dqs, kernels)?;
    let mesh = &character.mesh;
    let header = format!(
        "skinned by quatlanes' skin_gltf example ({}) from {}\n{} at t = {} s\n{} vertices, {} triangles",
        if args.dqs { "dual-quaternion skinning" } else { "linear blend skinning" },
        args.file.display(),
        animation.map_or("rest pose".to_string(), |a| animation_label(&character, a)),
        args.time,
        mesh.positions.len(),
        mesh.indices.len() / 3
    );
    write_file(&args.obj, |w| write_obj(w, &header, &skinned.positions, &mesh.indices))?;
    if let Some(png) = &args.png {
        let rgb = render(&skinned.positions, &mesh.indices, args.size);
        let bytes = encode_png(args.size, args.size, &rgb);
        write_file(png, |w| {
            w.write_all(&bytes)?;
            w.flush()
        })?;
    }
    Ok(Report { character, animation, skinned })
}

fn main() -> ExitCode {
    let args = match parse_args(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("skin_gltf: {e}");
            return ExitCode::FAILURE;
        }
    };
    let kernels = Kernels::new();
    let start = std::time::Instant::now();
    let r = match run(&args, kernels) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("skin_gltf: {e}");
            return ExitCode::FAILURE;
        }
    };
    let ch = &r.character;
    println!(
        "skin_gltf: {}: {} skeleton nodes ({} skin joints), {} vertices, {} triangles, {} influences",
        args.file.display(),
        ch.skeleton.len(),
        ch.skeleton.skin_joints.len(),
        ch.mesh.positions.len(),
        ch.mesh.indices.len() / 3,
        if ch.mesh.joints1.is_some() { 8 } else { 4 }
    );
    match r.animation {
        Some(a) => {
            let range = ch.animations.get(a).and_then(Animation::time_range);
            let clamped = match range {
                Some((s, _)) if args.time < s => {
                    format!(" (before the first key: clamped to {s} s)")
                }
                Some((_, e)) if args.time > e => format!(" (after the last key: clamped to {e} s)"),
                _ => String::new(),
            };
            println!(
                "  {} keys {} at t = {} s{clamped}",
                animation_label(ch, a),
                range.map_or("none".into(), |(s, e)| format!("{s}..{e} s")),
                args.time
            );
        }
        None => println!("  no animation: the rest pose"),
    }
    println!(
        "  {} on backend {} → {}{} ({:.1} ms)",
        if args.dqs { "DQS" } else { "LBS" },
        kernels.backend().name(),
        args.obj.display(),
        args.png.as_ref().map_or(String::new(), |p| format!(", {}", p.display())),
        start.elapsed().as_secs_f64() * 1e3
    );
    let s = &r.skinned;
    let (dev, size) = (s.position_deviation(), s.size());
    let rel = dev / size.max(f64::MIN_POSITIVE);
    let ok = rel <= BOUND;
    println!(
        "  vs the f64 reference path: positions max |Δ| = {dev:.2e} ({rel:.2e} of the mesh size \
         {size:.3}; {}, bound {BOUND:.0e}){}",
        if ok { "ok" } else { "TOO LARGE" },
        s.normal_deviation()
            .map_or(" ; no normals".into(), |d| format!(", normals max |Δ| = {d:.2e}"))
    );
    if ok {
        ExitCode::SUCCESS
    } else {
        eprintln!("skin_gltf: the deviation from the reference exceeds the bound");
        ExitCode::FAILURE
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quatlanes::Backend;

    fn data(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/data").join(name)
    }

    /// A fresh temporary path for this test process.
    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("quatlanes-skin-gltf-{}-{name}", std::process::id()))
    }

    fn load(name: &str) -> Character {
        gltf_skin::load_path(data(name)).unwrap()
    }

    fn args(file: &Path, time: f32, dqs: bool, anim: Option<&str>, tag: &str) -> Args {
        Args {
            file: file.to_path_buf(),
            time,
            dqs,
            anim: anim.map(str::to_string),
            obj: temp(&format!("{tag}.obj")),
            png: Some(temp(&format!("{tag}.png"))),
            size: 128,
        }
    }

    /// Runs the example; returns the report and the OBJ and PNG files' contents.
    fn run_args(a: &Args) -> Result<(Report, String, Vec<u8>), String> {
        let r = run(a, Kernels::new());
        let obj = std::fs::read_to_string(&a.obj).unwrap_or_default();
        let png = a.png.as_ref().and_then(|p| std::fs::read(p).ok()).unwrap_or_default();
        let _ = std::fs::remove_file(&a.obj);
        if let Some(p) = &a.png {
            let _ = std::fs::remove_file(p);
        }
        r.map(|r| (r, obj, png))
    }

    fn bits(v: &[[f32; 3]]) -> Vec<u32> {
        v.iter().flat_map(|p| p.map(f32::to_bits)).collect()
    }

    fn relative(s: &Skinned) -> f64 {
        s.position_deviation() / s.size()
    }

    #[test]
    fn both_characters_match_the_reference_lbs_and_dqs() {
        for (name, vertices) in [("CesiumMan.glb", 3273), ("Fox.glb", 1728)] {
            let ch = load(name);
            assert_eq!(ch.mesh.positions.len(), vertices);
            for a in 0..ch.animations.len() {
                let (start, end) = ch.animations[a].time_range().unwrap();
                for t in [
                    start - 1.0,
                    start,
                    0.37 * start + 0.63 * end,
                    0.5 * (start + end),
                    end,
                    end + 3.0,
                ] {
                    for dqs in [false, true] {
                        let s = skin(&ch, Some(a), t, dqs, Kernels::new()).unwrap();
                        let rel = relative(&s);
                        println!("{name} anim {a} t {t} dqs {dqs}: {:.2e} of the size", rel);
                        assert!(rel <= BOUND, "{name} anim {a} t {t} dqs {dqs}: {rel}");
                        // Much tighter in fact: f32 rounding only.
                        assert!(rel <= 2e-6, "{name} anim {a} t {t} dqs {dqs}: {rel}");
                        if let Some(d) = s.normal_deviation() {
                            assert!(d <= 2e-5, "{name} normals: {d}");
                        }
                        assert!(s.size() > 1.0, "{name}: a mesh of size {}", s.size());
                    }
                }
            }
        }
    }

    #[test]
    fn the_pose_changes_with_time_and_animation() {
        // Guards the test above against a pose that ignores its inputs.
        let fox = load("Fox.glb");
        let at = |a: usize, t: f32| skin(&fox, Some(a), t, false, Kernels::new()).unwrap();
        let max_move =
            |x: &Skinned, y: &Skinned| max_deviation(&x.positions, &y.reference_positions);
        let (a, b) = (at(1, 0.1), at(1, 0.4));
        assert!(max_move(&a, &b) > 1.0, "Walk moves the fox by {}", max_move(&a, &b));
        let c = at(2, 0.1);
        assert!(max_move(&a, &c) > 1.0, "Walk and Run differ by {}", max_move(&a, &c));
        // Selection by name, by index and the default.
        assert_eq!(select_animation(&fox, Some("Run")).unwrap(), Some(2));
        assert_eq!(select_animation(&fox, Some("1")).unwrap(), Some(1));
        assert_eq!(select_animation(&fox, None).unwrap(), Some(0));
        let e = select_animation(&fox, Some("Jump")).unwrap_err();
        for w in ["\"Jump\"", "\"Survey\"", "\"Walk\"", "\"Run\""] {
            assert!(e.contains(w), "{e:?} does not mention {w}");
        }
    }

    #[test]
    fn cesium_man_clamps_before_its_first_key() {
        let ch = load("CesiumMan.glb");
        let (start, end) = ch.animations[0].time_range().unwrap();
        assert!((start - 1.0 / 24.0).abs() < 1e-6, "first key at {start}");
        for dqs in [false, true] {
            let at = |t: f32| skin(&ch, Some(0), t, dqs, Kernels::new()).unwrap();
            let first = at(start);
            for t in [0.0, -5.0, f32::NEG_INFINITY, start * 0.5] {
                assert_eq!(bits(&at(t).positions), bits(&first.positions), "t = {t}");
            }
            let last = at(end);
            for t in [end + 0.001, 50.0, f32::INFINITY] {
                assert_eq!(bits(&at(t).positions), bits(&last.positions), "t = {t}");
            }
            // Just after the first key the mesh moves: the clamp is a clamp, not a freeze.
            let later = at(start + 0.2);
            assert!(max_deviation(&later.positions, &first.reference_positions) > 1e-3);
            // The reference clamps too: at t = 0 it is the first key's pose.
            assert!(max_deviation(&at(0.0).positions, &first.reference_positions) < 1e-5);
        }
    }

    #[test]
    fn skinning_is_in_scene_space() {
        // CesiumMan's joints sit under the non-joint `Z_UP` and `Armature` matrix nodes, which
        // turn the z-up figure y-up: skinned in scene space it stands along +y.
        let ch = load("CesiumMan.glb");
        assert_eq!(ch.skeleton.skin_joint_of_node[..2], [gltf_skin::NONE, gltf_skin::NONE]);
        let s = skin(&ch, Some(0), 1.0, false, Kernels::new()).unwrap();
        let extent = |k: usize| {
            let v = s.positions.iter().map(|p| p[k]);
            v.clone().fold(f32::MIN, f32::max) - v.fold(f32::MAX, f32::min)
        };
        let (x, y, z) = (extent(0), extent(1), extent(2));
        assert!(y > 1.3 && y > 1.4 * x && y > 1.4 * z, "extents x {x} y {y} z {z}");
        let feet = s.positions.iter().map(|p| p[1]).fold(f32::MAX, f32::min);
        assert!(feet.abs() < 0.05, "the feet are at y = {feet}, not on the ground y = 0");
        // The fox's rest pose is its bind pose: skinning the rest pose (including the non-joint
        // `root` ancestor) reproduces the bind-pose mesh.
        let fox = load("Fox.glb");
        for dqs in [false, true] {
            let s = skin(&fox, None, 0.0, dqs, Kernels::new()).unwrap();
            let d = max_deviation(
                &s.positions,
                &fox.mesh.positions.iter().map(|p| p.map(f64::from)).collect::<Vec<_>>(),
            );
            assert!(d <= 1e-4 * s.size(), "dqs {dqs}: rest pose moved the mesh by {d}");
        }
    }

    #[test]
    fn every_backend_gives_the_same_bits() {
        let ch = load("CesiumMan.glb");
        for dqs in [false, true] {
            let scalar = Kernels::with_backend(Backend::Scalar).unwrap();
            let want = skin(&ch, Some(0), 0.77, dqs, scalar).unwrap();
            for b in Backend::available() {
                let got = skin(&ch, Some(0), 0.77, dqs, Kernels::with_backend(b).unwrap()).unwrap();
                assert_eq!(bits(&got.positions), bits(&want.positions), "{} dqs {dqs}", b.name());
                assert_eq!(
                    got.normals.as_deref().map(bits),
                    want.normals.as_deref().map(bits),
                    "{} dqs {dqs}",
                    b.name()
                );
            }
        }
    }

    #[test]
    fn eight_influences() {
        // Split each vertex's first influence in two halves, the second half in slot 5: the
        // same skinning through the 8-influence jobs and reference.
        let ch = load("CesiumMan.glb");
        let mut split = ch.clone();
        let m = &mut split.mesh;
        let (mut j1, mut w1) = (vec![[0u16; 4]; m.joints.len()], vec![[0.0f32; 4]; m.joints.len()]);
        for v in 0..m.joints.len() {
            j1[v][0] = m.joints[v][0];
            w1[v][0] = m.weights[v][0] * 0.5;
            m.weights[v][0] -= w1[v][0];
        }
        m.joints1 = Some(j1);
        m.weights1 = Some(w1);
        for dqs in [false, true] {
            let four = skin(&ch, Some(0), 1.2, dqs, Kernels::new()).unwrap();
            let eight = skin(&split, Some(0), 1.2, dqs, Kernels::new()).unwrap();
            assert!(relative(&eight) <= 2e-6, "dqs {dqs}: {}", relative(&eight));
            let d = max_deviation(&eight.positions, &four.reference_positions);
            assert!(d <= 2e-6 * four.size(), "dqs {dqs}: 8 slots differ from 4 by {d}");
            let r = max_deviation(
                &eight.reference_positions.iter().map(|p| p.map(|x| x as f32)).collect::<Vec<_>>(),
                &four.reference_positions,
            );
            assert!(r <= 1e-6, "dqs {dqs}: the references differ by {r}");
        }
    }

    #[test]
    fn obj_and_png_files() {
        for (name, vertices, triangles) in [("CesiumMan.glb", 3273, 4672), ("Fox.glb", 1728, 576)] {
            let a = args(&data(name), 0.5, false, None, name);
            let (r, obj, png) = run_args(&a).unwrap();
            let mut v = Vec::new();
            let mut f = Vec::new();
            let mut seen_f = false;
            for line in obj.lines() {
                let mut it = line.split_whitespace();
                match it.next() {
                    Some("v") => {
                        assert!(!seen_f, "a v line after the f lines");
                        let p: Vec<f32> = it.map(|x| x.parse().unwrap()).collect();
                        v.push([p[0], p[1], p[2]]);
                    }
                    Some("f") => {
                        seen_f = true;
                        let t: Vec<u32> = it.map(|x| x.parse().unwrap()).collect();
                        assert_eq!(t.len(), 3);
                        f.extend(t);
                    }
                    Some(x) => assert!(x.starts_with('#'), "unexpected line {line:?}"),
                    None => {}
                }
            }
            let primitive = r.character.mesh.primitives[0];
            assert_eq!(r.character.mesh.primitives.len(), 1);
            assert_eq!(v.len(), primitive.vertex_count as usize);
            assert_eq!(v.len(), vertices);
            assert_eq!(f.len(), 3 * triangles);
            // The skinned positions exactly, in the primitive's vertex order; 1-based faces.
            assert_eq!(bits(&v), bits(&r.skinned.positions));
            assert_eq!(f.iter().min(), Some(&1));
            assert_eq!(f.iter().max(), Some(&(vertices as u32)));
            let want: Vec<u32> = r.character.mesh.indices.iter().map(|i| i + 1).collect();
            assert_eq!(f, want);
            let (w, h, rgb) = decode_png(&png);
            assert_eq!((w, h), (128, 128));
            let covered = rgb.chunks(3).filter(|p| *p != BACKGROUND).count();
            let fraction = covered as f64 / (w * h) as f64;
            assert!((0.03..0.6).contains(&fraction), "{name}: {fraction} of the picture covered");
        }
    }

    /// Reads a PNG as `encode_png` writes it (RGB, stored deflate blocks, no filters),
    /// checking every CRC with a bitwise CRC-32, the zlib header, block lengths and Adler-32.
    fn decode_png(png: &[u8]) -> (usize, usize, Vec<u8>) {
        fn crc_bitwise(bytes: &[u8]) -> u32 {
            let mut c = !0u32;
            for &b in bytes {
                c ^= u32::from(b);
                for _ in 0..8 {
                    c = if c & 1 == 1 { (c >> 1) ^ 0xEDB8_8320 } else { c >> 1 };
                }
            }
            !c
        }
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let be = |b: &[u8]| u32::from_be_bytes(b.try_into().unwrap()) as usize;
        let (mut at, mut ihdr, mut idat, mut kinds) = (8, Vec::new(), Vec::new(), Vec::new());
        while at < png.len() {
            let len = be(&png[at..at + 4]);
            let body = &png[at + 4..at + 8 + len];
            assert_eq!(be(&png[at + 8 + len..at + 12 + len]) as u32, crc_bitwise(body));
            kinds.push(body[..4].to_vec());
            match &body[..4] {
                b"IHDR" => ihdr = body[4..].to_vec(),
                b"IDAT" => idat.extend_from_slice(&body[4..]),
                _ => {}
            }
            at += 12 + len;
        }
        assert_eq!(kinds, [b"IHDR".to_vec(), b"IDAT".to_vec(), b"IEND".to_vec()]);
        let (w, h) = (be(&ihdr[0..4]), be(&ihdr[4..8]));
        assert_eq!(ihdr[8..], [8, 2, 0, 0, 0]);
        assert_eq!(idat[0], 0x78);
        assert_eq!((u32::from(idat[0]) * 256 + u32::from(idat[1])) % 31, 0, "zlib FCHECK");
        let (mut i, mut raw) = (2, Vec::new());
        loop {
            let last = idat[i] & 1 == 1;
            assert_eq!(idat[i] >> 1, 0, "stored block");
            let len = usize::from(u16::from_le_bytes([idat[i + 1], idat[i + 2]]));
            let nlen = u16::from_le_bytes([idat[i + 3], idat[i + 4]]);
            assert_eq!(nlen, !(len as u16));
            raw.extend_from_slice(&idat[i + 5..i + 5 + len]);
            i += 5 + len;
            if last {
                break;
            }
        }
        assert_eq!(be(&idat[i..i + 4]) as u32, adler32(&raw));
        assert_eq!(i + 4, idat.len());
        assert_eq!(raw.len(), h * (3 * w + 1));
        let mut rgb = Vec::new();
        for row in raw.chunks(3 * w + 1) {
            assert_eq!(row[0], 0, "filter type none");
            rgb.extend_from_slice(&row[1..]);
        }
        (w, h, rgb)
    }

    #[test]
    fn checksums_and_png_round_trip() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
        assert_eq!(adler32(b""), 1);
        // Large enough for the Adler-32 reduction and for several stored blocks.
        let (w, h) = (300, 200);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let png = encode_png(w, h, &rgb);
        assert_eq!(decode_png(&png), (w, h, rgb));
    }

    #[test]
    fn picture_orientation_depth_and_shading() {
        // A triangle facing the viewer in the upper left (+y up, −x left), and behind it a
        // tilted one from the lower right whose tip reaches under the first.
        let positions = [
            [-1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-0.9, 0.8, -1.0],
            [1.0, -1.0, -0.5],
            [1.0, 0.9, -2.0],
        ];
        let size = 64;
        let rgb = render(&positions, &[0, 1, 2, 3, 4, 5], size);
        let px = |x: usize, y: usize| {
            let i = 3 * (y * size + x);
            [rgb[i], rgb[i + 1], rgb[i + 2]]
        };
        // Pixel centres map to (x, y) = ((px + 0.5 − 32) / 28.8, (32 − py − 0.5) / 28.8).
        let front = px(5, 20); // (−0.92, 0.40): the first triangle only
        assert_ne!(front, BACKGROUND);
        let back = px(55, 50); // (0.82, −0.64): the second only
        assert_ne!(back, BACKGROUND);
        assert_ne!(front, back, "different face normals, different shades");
        assert_eq!(px(60, 4), BACKGROUND, "upper right is outside both");
        assert_eq!(px(3, 60), BACKGROUND, "lower left is outside both");
        assert_eq!(px(20, 40), BACKGROUND, "below the first, left of the second");
        // (−0.71, 0.71) is covered by both: the nearer (first) triangle wins, drawn first or
        // last.
        assert_eq!(px(11, 11), front);
        let rgb2 = render(&positions, &[3, 4, 5, 0, 1, 2], size);
        assert_eq!(rgb2, rgb);
        // Lambert: the front triangle's normal (0, 0, 1) against the light (−0.4, 0.5, 1)/|·|.
        let shade = 0.2 + 0.8 * (1.0 / (0.16f64 + 0.25 + 1.0).sqrt());
        assert_eq!(front, [110.0, 150.0, 210.0].map(|c: f64| (c * shade).round() as u8));
        // NaN corners and degenerate triangles are skipped.
        let bad = [[f32::NAN, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 2.0, 0.0]];
        let rgb = render(&bad, &[0, 1, 2, 1, 2, 3, 1, 2, 9], 16);
        assert!(rgb.chunks(3).all(|p| p == BACKGROUND));
    }

    #[test]
    fn malformed_input_is_an_error_naming_the_problem() {
        let cesium = std::fs::read(data("CesiumMan.glb")).unwrap();
        let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
            ("truncated-header", cesium[..10].to_vec(), vec!["12-byte GLB header"]),
            ("truncated-json", cesium[..1000].to_vec(), vec!["GLB"]),
            ("truncated-half", cesium[..cesium.len() / 2].to_vec(), vec!["GLB"]),
            ("not-glb", b"hello, this is not a GLB file at all".to_vec(), vec!["not a GLB"]),
        ];
        for (tag, bytes, words) in cases {
            let file = temp(&format!("{tag}.glb"));
            std::fs::write(&file, &bytes).unwrap();
            let e = run_args(&args(&file, 0.5, false, None, tag)).unwrap_err();
            let _ = std::fs::remove_file(&file);
            println!("{tag}: {e}");
            assert!(e.contains(&*file.display().to_string()), "{e:?} does not name the file");
            for w in words {
                assert!(e.contains(w), "{tag}: {e:?} does not mention {w:?}");
            }
        }
        // Every truncation: an error, never a panic.
        for cut in (0..cesium.len()).step_by(4099) {
            assert!(gltf_skin::load_glb(&cesium[..cut]).is_err(), "cut at {cut}");
        }
        let missing = temp("missing.glb");
        let e = run_args(&args(&missing, 0.5, false, None, "missing")).unwrap_err();
        assert!(e.contains("missing.glb") && e.contains("cannot read"), "{e}");
        let e = run_args(&args(&data("Fox.glb"), 0.5, false, Some("Jump"), "jump")).unwrap_err();
        assert!(e.contains("--anim") && e.contains("Jump"), "{e}");
        // An output that cannot be written.
        let mut a = args(&data("Fox.glb"), 0.5, false, None, "noout");
        a.obj = temp("no-such-dir/out.obj");
        let e = run_args(&a).unwrap_err();
        assert!(e.contains("out.obj") && e.contains("cannot create"), "{e}");
        // Arguments.
        let parse = |v: &[&str]| parse_args(v.iter().map(|s| s.to_string()));
        assert!(parse(&["a.glb", "--obj", "o.obj"]).unwrap_err().contains("--time"));
        assert!(parse(&["a.glb", "--time", "1"]).unwrap_err().contains("--obj"));
        assert!(parse(&["--time", "1", "--obj", "o"]).unwrap_err().contains("no glTF file"));
        assert!(parse(&["a.glb", "--time", "abc"]).unwrap_err().contains("\"abc\""));
        assert!(parse(&["a.glb", "--time", "NaN"]).unwrap_err().contains("NaN"));
        assert!(parse(&["a.glb", "--time"]).unwrap_err().contains("--time needs a value"));
        assert!(parse(&["a.glb", "--size", "3"]).unwrap_err().contains("--size"));
        assert!(parse(&["a.glb", "--frobnicate"]).unwrap_err().contains("--frobnicate"));
        let a = parse(&[
            "a.glb", "--time", "-0.5", "--dqs", "--anim", "Walk", "--obj", "o.obj", "--png",
            "p.png", "--size", "64",
        ])
        .unwrap();
        assert_eq!(a.time, -0.5);
        assert!(a.dqs);
        assert_eq!(a.anim.as_deref(), Some("Walk"));
        assert_eq!((a.obj, a.png, a.size), ("o.obj".into(), Some("p.png".into()), 64));
    }

    #[test]
    fn step_and_cubic_spline_match_the_reference() {
        // CesiumMan's LINEAR channels re-labelled STEP, and turned into CUBICSPLINE with
        // finite-difference tangents (in- and out-tangent differing, to catch a swap).
        let ch = load("CesiumMan.glb");
        let mut step = ch.clone();
        let mut cubic = ch.clone();
        for c in &mut step.animations[0].channels {
            c.interpolation = gltf_skin::Interpolation::Step;
        }
        for c in &mut cubic.animations[0].channels {
            let comps = c.path.components();
            let n = c.times.len();
            let mut values = Vec::with_capacity(3 * c.values.len());
            for k in 0..n {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                let dt = (c.times[b] - c.times[a]).max(1e-3);
                for part in 0..3 {
                    for i in 0..comps {
                        let v = c.values[k * comps + i];
                        let slope = (c.values[b * comps + i] - c.values[a * comps + i]) / dt;
                        values.push(match part {
                            0 => 0.5 * slope,
                            1 => v,
                            _ => 1.5 * slope,
                        });
                    }
                }
            }
            c.values = values;
            c.interpolation = gltf_skin::Interpolation::CubicSpline;
        }
        let (start, end) = ch.animations[0].time_range().unwrap();
        for (name, character) in [("STEP", &step), ("CUBICSPLINE", &cubic)] {
            for t in [start, 0.3 * start + 0.7 * end, 0.777, end - 0.01] {
                let s = skin(character, Some(0), t, false, Kernels::new()).unwrap();
                let rel = relative(&s);
                assert!(rel <= 2e-6, "{name} t {t}: {rel}");
                let linear = skin(&ch, Some(0), t, false, Kernels::new()).unwrap();
                let d = max_deviation(&s.positions, &linear.reference_positions);
                if t != start {
                    assert!(d > 1e-4, "{name} t {t}: the same mesh as LINEAR ({d})");
                }
            }
        }
        // STEP holds the earlier key: just before key 10 it is key 9's pose.
        let times = &ch.animations[0].channels[0].times;
        let a = skin(&step, Some(0), times[10] - 1e-4, false, Kernels::new()).unwrap();
        let b = skin(&ch, Some(0), times[9], false, Kernels::new()).unwrap();
        assert_eq!(bits(&a.positions), bits(&b.positions));
    }

    #[test]
    fn a_non_trs_matrix_node_is_an_error() {
        let mut ch = load("CesiumMan.glb");
        ch.skeleton.rest_matrix[1] =
            Some([1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let e = skin(&ch, Some(0), 0.5, false, Kernels::new()).unwrap_err();
        assert!(e.contains("node 1") && e.contains("Armature") && e.contains("not a"), "{e}");
    }
}
