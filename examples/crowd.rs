//! The crate's main job: a crowd, one frame, every stage on every backend this CPU runs and
//! on the reference path, checked, with a per-stage timing table.
//!
//! ```text
//! cargo run --release --example crowd [-- --characters N --joints N --vertices N --skinned N
//!                                         --chunk N --gltf FILE.glb]
//! ```
//!
//! The character is procedural (a skeleton of `--joints` joints, two looping clips, a mesh of
//! `--vertices` vertices with 4 influences), or with `--gltf` the skinned character of a
//! glTF 2.0 binary file: its skeleton (skin joints and their ancestors, so joint transforms
//! are in scene space), its first animation (and its second, if it has one, as the second
//! layer; otherwise the first again at other times), its mesh with the first 4 influences.
//!
//! Stages: sample two clips per character at its own times (`CrowdSamplingJob`), blend them
//! with per-character weights (`BlendingJob`), local-to-model with SIMD lanes across
//! characters (`CrowdLocalToModelJob`), the skinning palette (`SkinningPaletteJob`) — run
//! one after the other over the whole crowd, and as one `CrowdFrameJob` over chunks of
//! characters that stay in cache — then linear blend and dual-quaternion skinning (`LbsJob`,
//! `DualQuatPaletteJob` + `DqsJob`) of the mesh for the first characters, from the frame
//! job's palette.
//!
//! Checks: the frame job gives the same bits as the stages; every backend gives the same bits
//! as the scalar backend (the deterministic mode); the models, LBS and DQS agree with the f64
//! reference path (`quatlanes::reference`) computed from the same blended pose, in the
//! deterministic mode and in the fast mode.

use quatlanes::reference::{self, Hierarchy, Mat4, Quat, Roots, Vec3};
use quatlanes::skeleton::{
    BlendLayer, BlendingJob, ChannelKind, ClipBuf, ClipBuilder, CrowdFrameJob, CrowdFrameLayer,
    CrowdLocalToModelJob, CrowdSamplingJob, DqsJob, DualQuatPaletteJob, Interpolation, LbsJob,
    PaletteDualQuat, PaletteMatrix, Skeleton, SkinningPaletteJob, Track, Wrap,
};
use quatlanes::{AffineBuf, Backend, Kernels, Mode, TrsBuf, Vec3Buf};
use quatlanes_assets::{gltf_skin, procedural};
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "usage: crowd [--characters N] [--joints N] [--vertices N] [--skinned N] \
                     [--chunk N] [--gltf FILE.glb]";

struct Args {
    characters: usize,
    joints: usize,
    vertices: usize,
    skinned: usize,
    chunk: Option<usize>,
    gltf: Option<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut a =
        Args { characters: 1000, joints: 64, vertices: 5000, skinned: 16, chunk: None, gltf: None };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "--gltf" {
            a.gltf = Some(it.next().ok_or("--gltf needs a file")?);
            continue;
        }
        let mut value = || -> Result<usize, String> {
            it.next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("{flag} needs a whole number"))
        };
        match flag.as_str() {
            "--characters" => a.characters = value()?.clamp(1, 1 << 20),
            "--joints" => a.joints = value()?.clamp(1, 4096),
            "--vertices" => a.vertices = value()?.min(1 << 22),
            "--skinned" => a.skinned = value()?,
            "--chunk" => a.chunk = Some(value()?.max(1)),
            "-h" | "--help" => return Err(USAGE.into()),
            _ => return Err(format!("unknown argument {flag}\n{USAGE}")),
        }
    }
    a.skinned = a.skinned.min(a.characters);
    Ok(a)
}

/// A skinned mesh; joint indices are skeleton joints (nodes).
struct Mesh {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    joints: Vec<[u16; 4]>,
    weights: Vec<[f32; 4]>,
}

/// Everything a frame reads.
struct Scene {
    name: String,
    parents: Vec<u16>,
    rest: Vec<[f32; 10]>,
    /// One clip per layer.
    clips: Vec<ClipBuf>,
    /// Per joint (identity for joints that do not skin).
    inverse_binds: Vec<[f32; 12]>,
    mesh: Mesh,
    /// Per layer, one time and one weight per character.
    times: Vec<Vec<f32>>,
    weights: Vec<Vec<f32>>,
    characters: usize,
    skinned: usize,
    chunk: usize,
}

impl Scene {
    fn joints(&self) -> usize {
        self.parents.len()
    }
}

/// Times spread over each clip's range, and weights `1 − w`, `w` with `w` cycling through
/// 0, 0.1, …, 1.
fn crowd_inputs(clips: &[ClipBuf], n: usize) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let steps = [0.137f64, 0.071];
    let times = clips
        .iter()
        .zip(steps)
        .map(|(c, step)| {
            let v = c.view();
            let (a, b) = (f64::from(v.start()), f64::from(v.end()));
            (0..n).map(|i| (a + (i as f64 * step).fract() * (b - a)) as f32).collect()
        })
        .collect();
    let w: Vec<f32> = (0..n).map(|c| (c % 11) as f32 / 10.0).collect();
    let weights = vec![w.iter().map(|w| 1.0 - w).collect(), w];
    (times, weights)
}

fn procedural_scene(a: &Args) -> Scene {
    let skeleton = procedural::skeleton(a.joints, 1);
    let clip = |keys, duration, seed| {
        let c = procedural::clip(&skeleton, keys, duration, seed);
        let poses: Vec<TrsBuf> = c.keys.iter().map(|k| TrsBuf::from_rows(k)).collect();
        let views: Vec<_> = poses.iter().map(|p| p.view()).collect();
        ClipBuf::from_poses(&c.times, &views, Interpolation::Linear).expect("procedural clip")
    };
    let clips = vec![clip(31, 1.0, 2), clip(17, 0.8, 3)];
    let m = procedural::mesh(&skeleton, a.vertices, 4);
    let (times, weights) = crowd_inputs(&clips, a.characters);
    Scene {
        name: format!("procedural, {} joints", a.joints),
        inverse_binds: procedural::inverse_binds(&skeleton),
        parents: skeleton.parents,
        rest: skeleton.rest,
        clips,
        mesh: Mesh {
            positions: m.positions,
            normals: Some(m.normals),
            joints: m.joints,
            weights: m.weights,
        },
        times,
        weights,
        characters: a.characters,
        skinned: a.skinned,
        chunk: a.chunk.unwrap_or(CrowdFrameJob::default_chunk(a.joints)),
    }
}

/// One glTF animation as a clip over the skeleton's nodes.
fn gltf_clip(rest: &TrsBuf, anim: &gltf_skin::Animation) -> Result<ClipBuf, String> {
    let mut b = ClipBuilder::new(rest.view());
    for c in &anim.channels {
        b.track(Track {
            joint: usize::from(c.node),
            kind: match c.path {
                gltf_skin::Path::Translation => ChannelKind::Translation,
                gltf_skin::Path::Rotation => ChannelKind::Rotation,
                gltf_skin::Path::Scale => ChannelKind::Scale,
            },
            interpolation: match c.interpolation {
                gltf_skin::Interpolation::Step => Interpolation::Step,
                gltf_skin::Interpolation::Linear => Interpolation::Linear,
                gltf_skin::Interpolation::CubicSpline => Interpolation::CubicSpline,
            },
            times: &c.times,
            values: &c.values,
        });
    }
    b.build().map_err(|e| format!("animation {:?}: {e}", anim.name.as_deref().unwrap_or("")))
}

fn gltf_scene(a: &Args, path: &str) -> Result<Scene, String> {
    let ch = gltf_skin::load_path(path).map_err(|e| e.to_string())?;
    let sk = &ch.skeleton;
    if let Some(j) = sk.rest_matrix.iter().position(Option::is_some) {
        return Err(format!(
            "{path}: node {} ({:?}) has a rest matrix that is not a TRS transform, which this \
             example does not handle",
            sk.gltf_nodes[j], sk.names[j]
        ));
    }
    let rest: Vec<[f32; 10]> = (0..sk.len())
        .map(|j| {
            let (t, r, s) = (sk.translations[j], sk.rotations[j], sk.scales[j]);
            [t[0], t[1], t[2], r[0], r[1], r[2], r[3], s[0], s[1], s[2]]
        })
        .collect();
    let rest_buf = TrsBuf::from_rows(&rest);
    let mut inverse_binds = vec![PaletteMatrix::IDENTITY.affine(); sk.len()];
    for (j, node) in sk.skin_joints.iter().enumerate() {
        inverse_binds[usize::from(*node)] =
            PaletteMatrix::from_mat4_cols(ch.inverse_binds[j]).affine();
    }
    let first = ch.animations.first().ok_or_else(|| format!("{path}: no animation"))?;
    let mut clips = vec![gltf_clip(&rest_buf, first)?];
    clips.push(match ch.animations.get(1) {
        Some(second) => gltf_clip(&rest_buf, second)?,
        None => clips[0].clone(),
    });
    let mut names: Vec<String> = ch
        .animations
        .iter()
        .take(2)
        .enumerate()
        .map(|(i, an)| an.name.clone().unwrap_or_else(|| format!("#{i}")))
        .collect();
    if names.len() == 1 {
        names.push(format!("{} at other times", names[0]));
    }
    let m = &ch.mesh;
    let joints = m.joints.iter().map(|j| j.map(|j| sk.skin_joints[usize::from(j)])).collect();
    let (times, weights) = crowd_inputs(&clips, a.characters);
    let note = if m.joints1.is_some() { ", first 4 of 8 influences" } else { "" };
    Ok(Scene {
        name: format!(
            "{path}: {} nodes ({} skin joints), animations {}{}{note}",
            sk.len(),
            sk.skin_joints.len(),
            names.join(" + "),
            if m.normals.is_none() { ", no normals" } else { "" },
        ),
        chunk: a.chunk.unwrap_or(CrowdFrameJob::default_chunk(sk.len())),
        parents: sk.parents.clone(),
        rest,
        clips,
        inverse_binds,
        mesh: Mesh {
            positions: m.positions.clone(),
            normals: m.normals.clone(),
            joints,
            weights: m.weights.clone(),
        },
        times,
        weights,
        characters: a.characters,
        skinned: a.skinned,
    })
}

/// One skinned character's outputs.
struct Skinned {
    lbs: (Vec3Buf, Vec3Buf),
    dqs: (Vec3Buf, Vec3Buf),
}

/// Every buffer a frame writes, allocated once.
struct Work {
    sampled: Vec<TrsBuf>,
    joint_weights: Vec<Vec<f32>>,
    rest: TrsBuf,
    blended: TrsBuf,
    models: AffineBuf,
    inverse_binds: AffineBuf,
    /// The staged palette, joint-major.
    staged_palette: Vec<PaletteMatrix>,
    /// The frame job's palette (character-major) and models (joint-major).
    palette: Vec<PaletteMatrix>,
    frame_models: AffineBuf,
    scratch: Vec<f32>,
    dual_quats: Vec<PaletteDualQuat>,
    skinned: Vec<Skinned>,
}

impl Work {
    fn new(s: &Scene) -> Work {
        let (joints, n) = (s.joints(), s.characters);
        let len = joints * n;
        let rest_rows: Vec<[f32; 10]> = (0..len).map(|e| s.rest[e / n]).collect();
        let ib_rows: Vec<[f32; 12]> = (0..len).map(|e| s.inverse_binds[e / n]).collect();
        let v = s.mesh.positions.len();
        Work {
            sampled: s.clips.iter().map(|_| TrsBuf::zeros(len)).collect(),
            joint_weights: s.weights.iter().map(|w| (0..len).map(|e| w[e % n]).collect()).collect(),
            rest: TrsBuf::from_rows(&rest_rows),
            blended: TrsBuf::zeros(len),
            models: AffineBuf::zeros(len),
            inverse_binds: AffineBuf::from_rows(&ib_rows),
            staged_palette: vec![PaletteMatrix::IDENTITY; len],
            palette: vec![PaletteMatrix::IDENTITY; len],
            frame_models: AffineBuf::zeros(len),
            scratch: vec![0.0; CrowdFrameJob::scratch_len(joints, s.clips.len(), s.chunk)],
            dual_quats: vec![PaletteDualQuat::IDENTITY; joints],
            skinned: (0..s.skinned)
                .map(|_| Skinned {
                    lbs: (Vec3Buf::zeros(v), Vec3Buf::zeros(v)),
                    dqs: (Vec3Buf::zeros(v), Vec3Buf::zeros(v)),
                })
                .collect(),
        }
    }
}

/// Stages timed: sample, blend, local-to-model, palette (staged), the frame job, LBS, DQS.
const STAGES: usize = 7;

/// Runs one frame on `k`: the stages one after the other, the frame job, skinning.
fn run_frame(s: &Scene, k: Kernels, w: &mut Work) -> Result<[f64; STAGES], String> {
    let (joints, n) = (s.joints(), s.characters);
    let sk = Skeleton::new(&s.parents).map_err(|e| e.to_string())?;
    let mut seconds = [0.0; STAGES];
    let mut clock = Instant::now();

    for ((clip, times), out) in s.clips.iter().zip(&s.times).zip(w.sampled.iter_mut()) {
        let mut job = CrowdSamplingJob::new(clip.view(), times, out.view_mut());
        job.wrap = Wrap::Loop;
        job.run_with(k).map_err(err("sampling"))?;
    }
    seconds[0] = lap(&mut clock);
    let layers: Vec<BlendLayer<'_>> = w
        .sampled
        .iter()
        .zip(&w.joint_weights)
        .map(|(p, jw)| BlendLayer { pose: p.view(), weight: 1.0, joint_weights: Some(jw) })
        .collect();
    BlendingJob::new(&layers, &[], w.rest.view(), w.blended.view_mut())
        .run_with(k)
        .map_err(err("blending"))?;
    seconds[1] = lap(&mut clock);
    CrowdLocalToModelJob {
        skeleton: &sk,
        characters: n,
        locals: w.blended.view(),
        models: w.models.view_mut(),
    }
    .run_with(k)
    .map_err(err("local-to-model"))?;
    seconds[2] = lap(&mut clock);
    SkinningPaletteJob::new(w.models.view(), w.inverse_binds.view(), &mut w.staged_palette)
        .run_with(k)
        .map_err(err("palette"))?;
    seconds[3] = lap(&mut clock);

    let frame_layers: Vec<CrowdFrameLayer<'_>> = s
        .clips
        .iter()
        .zip(&s.times)
        .zip(&s.weights)
        .map(|((clip, times), weights)| CrowdFrameLayer { clip: clip.view(), times, weights })
        .collect();
    let rest = TrsBuf::from_rows(&s.rest);
    let ib = AffineBuf::from_rows(&s.inverse_binds);
    clock = Instant::now();
    let mut job = CrowdFrameJob::new(
        &sk,
        n,
        &frame_layers,
        rest.view(),
        ib.view(),
        &mut w.palette,
        &mut w.scratch,
    );
    job.wrap = Wrap::Loop;
    job.chunk = s.chunk;
    job.models = Some(w.frame_models.view_mut());
    job.run_with(k).map_err(err("crowd frame"))?;
    seconds[4] = lap(&mut clock);

    // Skinning of the first characters, each from its contiguous slice of the palette.
    let m = &s.mesh;
    let js: [Vec<u16>; 4] = core::array::from_fn(|i| m.joints.iter().map(|j| j[i]).collect());
    let ws: [Vec<f32>; 4] = core::array::from_fn(|i| m.weights.iter().map(|w| w[i]).collect());
    let positions = Vec3Buf::from_rows(&m.positions);
    let normals = m.normals.as_ref().map(|n| Vec3Buf::from_rows(n));
    let (js, ws) = (js.each_ref().map(|v| v.as_slice()), ws.each_ref().map(|v| v.as_slice()));
    clock = Instant::now();
    for (c, out) in w.skinned.iter_mut().enumerate() {
        let palette = &w.palette[c * joints..(c + 1) * joints];
        let job = LbsJob::<4>::new(palette, js, ws, positions.view(), out.lbs.0.view_mut());
        match &normals {
            Some(nrm) => job.with_normals(nrm.view(), out.lbs.1.view_mut()).run_with(k),
            None => job.run_with(k),
        }
        .map_err(err("LBS"))?;
    }
    seconds[5] = lap(&mut clock);
    for (c, out) in w.skinned.iter_mut().enumerate() {
        let palette = &w.palette[c * joints..(c + 1) * joints];
        DualQuatPaletteJob { palette, dual_quats: &mut w.dual_quats }
            .run_with(k)
            .map_err(err("dual-quaternion palette"))?;
        let job = DqsJob::<4>::new(&w.dual_quats, js, ws, positions.view(), out.dqs.0.view_mut());
        match &normals {
            Some(nrm) => job.with_normals(nrm.view(), out.dqs.1.view_mut()).run_with(k),
            None => job.run_with(k),
        }
        .map_err(err("DQS"))?;
    }
    seconds[6] = lap(&mut clock);
    Ok(seconds)
}

/// The seconds since `clock`, which is restarted.
fn lap(clock: &mut Instant) -> f64 {
    let t = clock.elapsed().as_secs_f64();
    *clock = Instant::now();
    t
}

fn err(what: &'static str) -> impl Fn(quatlanes::Error) -> String {
    move |e| format!("{what}: {e}")
}

fn bits(x: f32) -> u32 {
    if x.is_nan() { u32::MAX } else { x.to_bits() }
}

fn same_records(a: &[PaletteMatrix], b: &[PaletteMatrix]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.0.map(bits) == y.0.map(bits))
}

fn same_vec3(a: &Vec3Buf, b: &Vec3Buf) -> bool {
    a.view().components().iter().zip(b.view().components()).all(|(u, v)| {
        u.len() == v.len() && u.iter().zip(v.iter()).all(|(s, t)| bits(*s) == bits(*t))
    })
}

/// Whether the frame job gave exactly the staged results of the same run.
fn frame_matches_stages(s: &Scene, w: &Work) -> bool {
    let (joints, n) = (s.joints(), s.characters);
    let reordered: Vec<PaletteMatrix> =
        (0..joints * n).map(|i| w.staged_palette[(i % joints) * n + i / joints]).collect();
    same_records(&reordered, &w.palette) && w.models == w.frame_models
}

/// Whether two runs gave the same bits everywhere.
fn same_bits(a: &Work, b: &Work) -> bool {
    a.blended == b.blended
        && a.models == b.models
        && same_records(&a.staged_palette, &b.staged_palette)
        && same_records(&a.palette, &b.palette)
        && a.skinned.iter().zip(&b.skinned).all(|(x, y)| {
            same_vec3(&x.lbs.0, &y.lbs.0)
                && same_vec3(&x.lbs.1, &y.lbs.1)
                && same_vec3(&x.dqs.0, &y.dqs.0)
                && same_vec3(&x.dqs.1, &y.dqs.1)
        })
}

fn affine(m: [f32; 12]) -> Mat4<f64> {
    let m = m.map(f64::from);
    Mat4::from_cols([
        [m[0], m[1], m[2], 0.0],
        [m[3], m[4], m[5], 0.0],
        [m[6], m[7], m[8], 0.0],
        [m[9], m[10], m[11], 1.0],
    ])
}

/// The largest differences from the f64 reference, each relative to `max(1, the largest
/// magnitude of what is compared)`: models, LBS positions, DQS positions; and the seconds
/// the reference took for one character (local-to-model + palette, LBS, DQS: the fastest
/// character, so that a moment without the CPU on a shared machine does not count).
struct Deviation {
    worst: [f64; 3],
    seconds: [f64; 3],
}

/// The f64 reference from the run's own blended pose for `checked` characters: local-to-model
/// and palette, LBS and DQS of the mesh (for skinned characters).
fn check_reference(s: &Scene, w: &Work, checked: &[usize]) -> Deviation {
    let (joints, n) = (s.joints(), s.characters);
    let h = Hierarchy::new(&s.parents, Roots::Many).expect("validated hierarchy");
    let ib: Vec<Mat4<f64>> = s.inverse_binds.iter().map(|m| affine(*m)).collect();
    let m = &s.mesh;
    let infl: Vec<reference::Influences<f64>> = m
        .joints
        .iter()
        .zip(&m.weights)
        .map(|(j, w)| reference::Influences { joints: *j, weights: w.map(f64::from) })
        .collect();
    let pos: Vec<Vec3<f64>> =
        m.positions.iter().map(|p| Vec3::from_array(p.map(f64::from))).collect();
    let nrm: Vec<Vec3<f64>> = match &m.normals {
        Some(v) => v.iter().map(|p| Vec3::from_array(p.map(f64::from))).collect(),
        None => vec![Vec3::zero(); pos.len()],
    };
    let mut d = Deviation { worst: [0.0; 3], seconds: [f64::INFINITY; 3] };
    for &c in checked {
        let t = Instant::now();
        let locals: Vec<Mat4<f64>> = (0..joints)
            .map(|j| {
                let r = w.blended.row(j * n + c).unwrap_or([0.0; 10]).map(f64::from);
                reference::trs_to_affine(
                    Vec3::new(r[0], r[1], r[2]),
                    Quat::from_xyzw([r[3], r[4], r[5], r[6]]),
                    Vec3::new(r[7], r[8], r[9]),
                )
            })
            .collect();
        let mut models = vec![Mat4::identity(); joints];
        reference::local_to_model(&h, &locals, &mut models).expect("reference local-to-model");
        let mut palette = vec![Mat4::identity(); joints];
        reference::skinning_palette(&models, &ib, &mut palette).expect("reference palette");
        d.seconds[0] = d.seconds[0].min(t.elapsed().as_secs_f64());
        let scale = models.iter().flat_map(|m| m.col(3)).fold(1.0f64, |a, x| a.max(x.abs()));
        for (j, want) in models.iter().enumerate() {
            let got = affine(w.frame_models.row(j * n + c).unwrap_or([f32::NAN; 12]));
            d.worst[0] = d.worst[0].max(got.max_abs_diff(want) / scale);
        }
        let Some(sk) = w.skinned.get(c) else { continue };
        let t = Instant::now();
        let (mut lp, mut ln) = (vec![Vec3::zero(); pos.len()], vec![Vec3::zero(); pos.len()]);
        reference::skin_lbs(&palette, &pos, &nrm, &infl, &mut lp, &mut ln).expect("reference LBS");
        d.seconds[1] = d.seconds[1].min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let mut dq = vec![reference::DualQuat::identity(); joints];
        reference::dual_quat_palette(&palette, &mut dq).expect("reference DQ palette");
        let (mut dp, mut dn) = (vec![Vec3::zero(); pos.len()], vec![Vec3::zero(); pos.len()]);
        reference::skin_dqs(&dq, &pos, &nrm, &infl, &mut dp, &mut dn).expect("reference DQS");
        d.seconds[2] = d.seconds[2].min(t.elapsed().as_secs_f64());
        for (slot, (want, got)) in [(1, (&lp, &sk.lbs.0)), (2, (&dp, &sk.dqs.0))] {
            let scale =
                want.iter().fold(1.0f64, |a, p| a.max(p.x.abs().max(p.y.abs()).max(p.z.abs())));
            for (i, p) in want.iter().enumerate() {
                let g = got.row(i).unwrap_or([f32::NAN; 3]).map(f64::from);
                let e = Vec3::from_array(g).max_abs_diff(*p);
                // NaN counts as a failure.
                d.worst[slot] =
                    if e.is_nan() { f64::INFINITY } else { d.worst[slot].max(e / scale) };
            }
        }
    }
    d
}

/// Prints the deviations and returns whether they are within bounds.
fn report_deviation(label: &str, d: &Deviation) -> bool {
    let mut ok = true;
    for (name, w) in [("local-to-model", d.worst[0]), ("LBS", d.worst[1]), ("DQS", d.worst[2])] {
        let bound = 1e-5;
        let verdict = if w <= bound { "ok" } else { "TOO LARGE" };
        println!(
            "  {label:<13} {name:<15} vs the f64 reference: max |Δ|/scale = {w:.2e} ({verdict}, bound {bound:.0e})"
        );
        ok &= w <= bound;
    }
    ok
}

fn main() -> ExitCode {
    match run() {
        Ok(true) => {
            println!("all checks passed");
            ExitCode::SUCCESS
        }
        Ok(false) => {
            eprintln!("crowd: a check failed");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("crowd: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<bool, String> {
    let args = parse_args()?;
    let s = match &args.gltf {
        Some(path) => gltf_scene(&args, path)?,
        None => procedural_scene(&args),
    };
    let joints = s.joints();
    let total_joints = (joints * s.characters) as f64;
    let vertices = s.mesh.positions.len();
    println!("crowd: {}", s.name);
    println!(
        "  {} characters × {joints} joints, chunks of {} characters; {vertices} vertices skinned for the first {}",
        s.characters, s.chunk, s.skinned
    );

    let mut ok = true;
    let scalar_k = Kernels::with_backend(Backend::Scalar).map_err(|e| e.to_string())?;
    let mut scalar = Work::new(&s);
    run_frame(&s, scalar_k, &mut scalar)?;
    let checked: Vec<usize> = (0..s.skinned).chain([s.characters / 2, s.characters - 1]).collect();
    let d = check_reference(&s, &scalar, &checked);
    ok &= report_deviation("deterministic", &d);
    let fast_k = Kernels::new().mode(Mode::Fast);
    let mut fast = Work::new(&s);
    run_frame(&s, fast_k, &mut fast)?;
    ok &= report_deviation("fast", &check_reference(&s, &fast, &checked));
    ok &= frame_matches_stages(&s, &scalar);

    println!();
    println!(
        "{:<15} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}  same bits",
        "backend", "sample", "blend", "l→m", "palette", "staged", "frame", "LBS", "DQS"
    );
    println!(
        "{:<15} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}  as scalar",
        "",
        "ns/joint",
        "ns/joint",
        "ns/joint",
        "ns/joint",
        "ns/joint",
        "ns/joint",
        "ns/vert",
        "ns/vert"
    );
    let verts = (vertices * s.skinned).max(1) as f64;
    let mut work = Work::new(&s);
    let mut dispatched = [0.0; STAGES];
    let mut rows: Vec<(String, Kernels)> = Backend::available()
        .map(|b| (b.name().to_string(), Kernels::with_backend(b).expect("available")))
        .collect();
    rows.push((format!("{}-fast", Backend::best().name()), fast_k));
    for (name, k) in rows {
        // Warm up once (the first run touches the buffers), then take the best of three.
        let mut best = run_frame(&s, k, &mut work)?;
        for _ in 0..3 {
            let t = run_frame(&s, k, &mut work)?;
            for (x, y) in best.iter_mut().zip(t) {
                *x = x.min(y);
            }
        }
        let deterministic = k.precision() == Mode::Deterministic;
        let same = same_bits(&work, &scalar);
        let frame_ok = frame_matches_stages(&s, &work);
        ok &= frame_ok && (same || !deterministic);
        if k == Kernels::new() {
            dispatched = best;
        }
        let per_joint = |x: f64| x * 1e9 / total_joints;
        let staged: f64 = best[..4].iter().sum();
        println!(
            "{:<15} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2}  {}{}",
            name,
            per_joint(best[0]),
            per_joint(best[1]),
            per_joint(best[2]),
            per_joint(best[3]),
            per_joint(staged),
            per_joint(best[4]),
            best[5] * 1e9 / verts,
            best[6] * 1e9 / verts,
            match (deterministic, same) {
                (true, true) => "yes",
                (true, false) => "NO",
                (false, _) => "(fast: checked against the reference)",
            },
            if frame_ok { "" } else { "; FRAME JOB DIFFERS FROM THE STAGES" },
        );
    }
    // No skinned character: no skinning timings (shown as "—").
    let num = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "—".to_string() };
    let times = |x: f64| if x.is_finite() { format!("{x:.0}×") } else { "—".to_string() };
    let r = d.seconds;
    let (rl2m, rlbs, rdqs) = (
        r[0] * 1e9 / joints as f64,
        r[1] * 1e9 / vertices.max(1) as f64,
        r[2] * 1e9 / vertices.max(1) as f64,
    );
    println!(
        "{:<15} {:>8} {:>8} {:>17} {:>8} {:>8} {:>8} {:>8}  (f64, one character at a time)",
        "reference",
        "—",
        "—",
        num(rl2m),
        "",
        "",
        num(rlbs),
        num(rdqs)
    );
    let l2m_pal = (dispatched[2] + dispatched[3]) * 1e9 / total_joints;
    println!(
        "speed-up of the dispatched backend ({}) over the reference: local-to-model + palette {}, LBS {}, DQS {}",
        Backend::best().name(),
        times(rl2m / l2m_pal),
        times(rlbs / (dispatched[5] * 1e9 / verts)),
        times(rdqs / (dispatched[6] * 1e9 / verts)),
    );
    Ok(ok)
}
