//! The crate's main job: a procedural crowd, one frame, every stage on every backend this CPU
//! runs and on the reference path, checked, with a per-stage timing table.
//!
//! ```text
//! cargo run --release --example crowd [-- --characters N --joints N --vertices N --skinned N]
//! ```
//!
//! Stages: sample two looping clips per character at its own time (`CrowdSamplingJob`), blend
//! them with per-character weights (`BlendingJob`), local-to-model with SIMD lanes across
//! characters (`CrowdLocalToModelJob`), the skinning palette (`SkinningPaletteJob`), then
//! linear blend and dual-quaternion skinning (`LbsJob`, `DqsJob`) of a mesh for the first
//! characters. Checks: every backend's outputs are bit-identical to the scalar backend's
//! (the deterministic mode), and the hierarchy, palette and skinning agree with the f64
//! reference path (`quatlanes::reference`) computed from the same blended pose.

use quatlanes::reference::{self, Hierarchy, Mat4, Quat, Roots, Vec3};
use quatlanes::skeleton::{
    BlendLayer, BlendingJob, ClipBuf, CrowdLocalToModelJob, CrowdSamplingJob, DqsJob,
    DualQuatPaletteJob, Interpolation, LbsJob, PaletteDualQuat, PaletteMatrix, Skeleton,
    SkinningPaletteJob, Wrap,
};
use quatlanes::{AffineBuf, Backend, Kernels, TrsBuf, Vec3Buf};
use quatlanes_assets::procedural;
use std::process::ExitCode;
use std::time::Instant;

struct Args {
    characters: usize,
    joints: usize,
    vertices: usize,
    skinned: usize,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args { characters: 1000, joints: 64, vertices: 5000, skinned: 16 };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || -> Result<usize, String> {
            it.next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("{flag} needs a whole number"))
        };
        match flag.as_str() {
            "--characters" => a.characters = value()?.max(1),
            "--joints" => a.joints = value()?.clamp(1, 4096),
            "--vertices" => a.vertices = value()?,
            "--skinned" => a.skinned = value()?,
            "--gltf" => return Err("--gltf is not supported yet: the crowd is procedural".into()),
            _ => {
                return Err(format!(
                    "unknown argument {flag}\nusage: crowd [--characters N] [--joints N] [--vertices N] [--skinned N]"
                ));
            }
        }
    }
    a.skinned = a.skinned.min(a.characters);
    Ok(a)
}

/// Everything one frame computes, kept for the checks.
struct Frame {
    blended: TrsBuf,
    models: AffineBuf,
    palette: Vec<PaletteMatrix>,
    skinned_lbs: Vec<Vec3Buf>,
    skinned_dqs: Vec<Vec3Buf>,
    /// Seconds per stage: sample, blend, local-to-model, palette, LBS, DQS.
    seconds: [f64; 6],
}

struct Scene {
    skeleton: procedural::Skeleton,
    clips: [ClipBuf; 2],
    inverse_binds: Vec<[f32; 12]>,
    mesh: procedural::Mesh,
    times: [Vec<f32>; 2],
    weights: Vec<f32>,
    characters: usize,
    skinned: usize,
}

fn scene(a: &Args) -> Scene {
    let skeleton = procedural::skeleton(a.joints, 1);
    let clip = |keys, duration, seed| {
        let c = procedural::clip(&skeleton, keys, duration, seed);
        let poses: Vec<TrsBuf> = c.keys.iter().map(|k| TrsBuf::from_rows(k)).collect();
        let views: Vec<_> = poses.iter().map(|p| p.view()).collect();
        ClipBuf::from_poses(&c.times, &views, Interpolation::Linear).expect("procedural clip")
    };
    let clips = [clip(31, 1.0, 2), clip(17, 0.8, 3)];
    let inverse_binds = procedural::inverse_binds(&skeleton);
    let mesh = procedural::mesh(&skeleton, a.vertices, 4);
    let n = a.characters;
    let times = [
        (0..n).map(|c| (c as f32 * 0.137) % 1.0).collect(),
        (0..n).map(|c| (c as f32 * 0.071) % 0.8).collect(),
    ];
    let weights = (0..n).map(|c| (c % 11) as f32 / 10.0).collect();
    Scene {
        skeleton,
        clips,
        inverse_binds,
        mesh,
        times,
        weights,
        characters: n,
        skinned: a.skinned,
    }
}

/// Joint `j` of character `c` in the crowd's joint-major layout.
fn at(characters: usize, j: usize, c: usize) -> usize {
    j * characters + c
}

fn run_frame(s: &Scene, k: Kernels) -> Frame {
    let (joints, n) = (s.skeleton.parents.len(), s.characters);
    let len = joints * n;
    // Buffers and per-joint inputs are prepared outside the timed stages.
    let mut sampled = [TrsBuf::zeros(len), TrsBuf::zeros(len)];
    let wa: Vec<f32> = (0..len).map(|e| 1.0 - s.weights[e % n]).collect();
    let wb: Vec<f32> = (0..len).map(|e| s.weights[e % n]).collect();
    let rest_rows: Vec<[f32; 10]> = (0..len).map(|e| s.skeleton.rest[e / n]).collect();
    let rest = TrsBuf::from_rows(&rest_rows);
    let mut blended = TrsBuf::zeros(len);

    let mut seconds = [0.0; 6];
    let mut clock = Instant::now();
    let mut lap = |i: usize, clock: &mut Instant| {
        seconds[i] += clock.elapsed().as_secs_f64();
        *clock = Instant::now();
    };

    for ((clip, times), out) in s.clips.iter().zip(&s.times).zip(sampled.iter_mut()) {
        let mut job = CrowdSamplingJob::new(clip.view(), times, out.view_mut());
        job.wrap = Wrap::Loop;
        job.run_with(k).expect("sampling");
    }
    lap(0, &mut clock);

    let layers = [
        BlendLayer { pose: sampled[0].view(), weight: 1.0, joint_weights: Some(&wa) },
        BlendLayer { pose: sampled[1].view(), weight: 1.0, joint_weights: Some(&wb) },
    ];
    BlendingJob::new(&layers, &[], rest.view(), blended.view_mut()).run_with(k).expect("blending");
    lap(1, &mut clock);

    let sk = Skeleton::new(&s.skeleton.parents).expect("procedural skeleton");
    let mut models = AffineBuf::zeros(len);
    CrowdLocalToModelJob {
        skeleton: &sk,
        characters: n,
        locals: blended.view(),
        models: models.view_mut(),
    }
    .run_with(k)
    .expect("local to model");
    lap(2, &mut clock);

    let ib_rows: Vec<[f32; 12]> = (0..len).map(|e| s.inverse_binds[e / n]).collect();
    let inverse_binds = AffineBuf::from_rows(&ib_rows);
    let mut palette = vec![PaletteMatrix::IDENTITY; len];
    SkinningPaletteJob::new(models.view(), inverse_binds.view(), &mut palette)
        .run_with(k)
        .expect("palette");
    lap(3, &mut clock);

    // Skinning of the first characters: each character's palette in joint order.
    let m = &s.mesh;
    let joints_soa: [Vec<u16>; 4] =
        core::array::from_fn(|i| m.joints.iter().map(|j| j[i]).collect());
    let weights_soa: [Vec<f32>; 4] =
        core::array::from_fn(|i| m.weights.iter().map(|w| w[i]).collect());
    let positions = Vec3Buf::from_rows(&m.positions);
    let normals = Vec3Buf::from_rows(&m.normals);
    let mut skinned_lbs = Vec::new();
    let mut skinned_dqs = Vec::new();
    let mut character_palettes = Vec::new();
    for c in 0..s.skinned {
        character_palettes.push((0..joints).map(|j| palette[at(n, j, c)]).collect::<Vec<_>>());
    }
    clock = Instant::now();
    for cp in &character_palettes {
        let mut p = Vec3Buf::zeros(m.positions.len());
        let mut nrm = Vec3Buf::zeros(m.positions.len());
        LbsJob::<4>::new(
            cp,
            joints_soa.each_ref().map(|v| v.as_slice()),
            weights_soa.each_ref().map(|v| v.as_slice()),
            positions.view(),
            p.view_mut(),
        )
        .with_normals(normals.view(), nrm.view_mut())
        .run_with(k)
        .expect("lbs");
        skinned_lbs.push(p);
    }
    lap(4, &mut clock);
    for cp in &character_palettes {
        let mut dq = vec![PaletteDualQuat::IDENTITY; joints];
        DualQuatPaletteJob { palette: cp, dual_quats: &mut dq }.run_with(k).expect("dq palette");
        let mut p = Vec3Buf::zeros(m.positions.len());
        let mut nrm = Vec3Buf::zeros(m.positions.len());
        DqsJob::<4>::new(
            &dq,
            joints_soa.each_ref().map(|v| v.as_slice()),
            weights_soa.each_ref().map(|v| v.as_slice()),
            positions.view(),
            p.view_mut(),
        )
        .with_normals(normals.view(), nrm.view_mut())
        .run_with(k)
        .expect("dqs");
        skinned_dqs.push(p);
    }
    lap(5, &mut clock);
    Frame { blended, models, palette, skinned_lbs, skinned_dqs, seconds }
}

/// One character's f64 reference: model matrices, LBS positions, DQS positions.
type ReferenceCharacter = (Vec<Mat4<f64>>, Vec<Vec3<f64>>, Vec<Vec3<f64>>);

/// The f64 reference for one character from the blended pose: models, LBS and DQS
/// positions.
fn reference_character(s: &Scene, f: &Frame, c: usize) -> ReferenceCharacter {
    let n = s.characters;
    let joints = s.skeleton.parents.len();
    let h = Hierarchy::new(&s.skeleton.parents, Roots::Many).expect("hierarchy");
    let locals: Vec<Mat4<f64>> = (0..joints)
        .map(|j| {
            let r = f.blended.row(at(n, j, c)).expect("row").map(f64::from);
            reference::trs_to_affine(
                Vec3::new(r[0], r[1], r[2]),
                Quat::from_xyzw([r[3], r[4], r[5], r[6]]),
                Vec3::new(r[7], r[8], r[9]),
            )
        })
        .collect();
    let mut models = vec![Mat4::identity(); joints];
    reference::local_to_model(&h, &locals, &mut models).expect("reference l2m");
    let ib: Vec<Mat4<f64>> = s.inverse_binds.iter().map(|m| affine(m.map(f64::from))).collect();
    let mut palette = vec![Mat4::identity(); joints];
    reference::skinning_palette(&models, &ib, &mut palette).expect("reference palette");
    let m = &s.mesh;
    let infl: Vec<reference::Influences<f64>> = m
        .joints
        .iter()
        .zip(&m.weights)
        .map(|(j, w)| reference::Influences { joints: *j, weights: w.map(f64::from) })
        .collect();
    let pos: Vec<Vec3<f64>> =
        m.positions.iter().map(|p| Vec3::from_array(p.map(f64::from))).collect();
    let nrm: Vec<Vec3<f64>> =
        m.normals.iter().map(|p| Vec3::from_array(p.map(f64::from))).collect();
    let (mut lp, mut ln) = (vec![Vec3::zero(); pos.len()], vec![Vec3::zero(); pos.len()]);
    reference::skin_lbs(&palette, &pos, &nrm, &infl, &mut lp, &mut ln).expect("reference lbs");
    let mut dq = vec![reference::DualQuat::identity(); joints];
    reference::dual_quat_palette(&palette, &mut dq).expect("reference dq palette");
    let (mut dp, mut dn) = (vec![Vec3::zero(); pos.len()], vec![Vec3::zero(); pos.len()]);
    reference::skin_dqs(&dq, &pos, &nrm, &infl, &mut dp, &mut dn).expect("reference dqs");
    (models, lp, dp)
}

fn affine(m: [f64; 12]) -> Mat4<f64> {
    Mat4::from_cols([
        [m[0], m[1], m[2], 0.0],
        [m[3], m[4], m[5], 0.0],
        [m[6], m[7], m[8], 0.0],
        [m[9], m[10], m[11], 1.0],
    ])
}

/// Largest absolute difference between two frames' outputs, and whether all bits agree.
fn compare(a: &Frame, b: &Frame) -> bool {
    let bits = |x: f32| if x.is_nan() { u32::MAX } else { x.to_bits() };
    let same3 = |x: &[Vec3Buf], y: &[Vec3Buf]| {
        x.iter().zip(y).all(|(p, q)| {
            p.view()
                .components()
                .iter()
                .zip(q.view().components())
                .all(|(u, v)| u.iter().zip(v.iter()).all(|(s, t)| bits(*s) == bits(*t)))
        })
    };
    a.blended == b.blended
        && a.models == b.models
        && a.palette == b.palette
        && same3(&a.skinned_lbs, &b.skinned_lbs)
        && same3(&a.skinned_dqs, &b.skinned_dqs)
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("crowd: {e}");
            return ExitCode::FAILURE;
        }
    };
    let s = scene(&args);
    let joints = s.skeleton.parents.len();
    let total_joints = joints * s.characters;
    println!(
        "crowd: {} characters × {joints} joints, {} vertices skinned for the first {} characters",
        s.characters,
        s.mesh.positions.len(),
        s.skinned
    );

    let scalar = run_frame(&s, Kernels::with_backend(Backend::Scalar).expect("scalar"));
    let mut ok = true;

    // The reference path from the same blended pose, for a few characters.
    let t = Instant::now();
    let mut worst = [0.0f64; 3];
    let checked: Vec<usize> = (0..s.skinned).chain([s.characters / 2, s.characters - 1]).collect();
    for &c in &checked {
        let (models, lbs, dqs) = reference_character(&s, &scalar, c);
        for (j, m) in models.iter().enumerate() {
            let got = scalar.models.row(at(s.characters, j, c)).expect("row");
            let cols = m.to_cols();
            let want = [
                cols[0][0], cols[0][1], cols[0][2], cols[1][0], cols[1][1], cols[1][2], cols[2][0],
                cols[2][1], cols[2][2], cols[3][0], cols[3][1], cols[3][2],
            ];
            for (g, w) in got.iter().zip(want) {
                worst[0] = worst[0].max((f64::from(*g) - w).abs());
            }
        }
        if c < s.skinned {
            for (i, (l, d)) in lbs.iter().zip(&dqs).enumerate() {
                let gl = scalar.skinned_lbs[c].row(i).expect("row");
                let gd = scalar.skinned_dqs[c].row(i).expect("row");
                worst[1] = worst[1].max(Vec3::from_array(gl.map(f64::from)).max_abs_diff(*l));
                worst[2] = worst[2].max(Vec3::from_array(gd.map(f64::from)).max_abs_diff(*d));
            }
        }
    }
    let reference_seconds = t.elapsed().as_secs_f64() / checked.len() as f64;
    for (name, w, bound) in
        [("local-to-model", worst[0], 1e-5), ("LBS", worst[1], 1e-5), ("DQS", worst[2], 1e-5)]
    {
        let verdict = if w <= bound { "ok" } else { "TOO LARGE" };
        println!(
            "  {name:<15} vs the f64 reference: max |Δ| = {w:.2e} ({verdict}, bound {bound:.0e})"
        );
        ok &= w <= bound;
    }

    println!();
    println!(
        "{:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}  same bits as scalar",
        "backend", "sample", "blend", "l→m", "palette", "LBS", "DQS", "frame"
    );
    println!(
        "{:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}",
        "", "ns/joint", "ns/joint", "ns/joint", "ns/joint", "ns/vert", "ns/vert", "ns/joint"
    );
    let verts = (s.mesh.positions.len() * s.skinned).max(1) as f64;
    for b in Backend::available() {
        let k = Kernels::with_backend(b).expect("available");
        // Warm up once, then take the best of three frames.
        let mut best = run_frame(&s, k);
        for _ in 0..2 {
            let f = run_frame(&s, k);
            for (x, y) in best.seconds.iter_mut().zip(f.seconds) {
                *x = x.min(y);
            }
        }
        let same = compare(&best, &scalar);
        ok &= same;
        let per_joint = |x: f64| x * 1e9 / total_joints as f64;
        let frame: f64 = best.seconds[..4].iter().sum();
        println!(
            "{:<10} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>10.2}  {}",
            b.name(),
            per_joint(best.seconds[0]),
            per_joint(best.seconds[1]),
            per_joint(best.seconds[2]),
            per_joint(best.seconds[3]),
            best.seconds[4] * 1e9 / verts,
            best.seconds[5] * 1e9 / verts,
            per_joint(frame),
            if same { "yes" } else { "NO" }
        );
    }
    println!(
        "reference  (f64, one character: local-to-model + palette + LBS + DQS of {} vertices): {:.1} µs",
        s.mesh.positions.len(),
        reference_seconds * 1e6
    );
    println!("dispatched backend: {}", Backend::best().name());
    if ok {
        println!("all checks passed");
        ExitCode::SUCCESS
    } else {
        eprintln!("crowd: a check failed");
        ExitCode::FAILURE
    }
}
