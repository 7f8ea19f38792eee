//! The skeleton jobs at realistic sizes beside glam 0.34 done the straightforward way, in
//! joints (or vertices) per second: local-to-model (one character, a crowd), linear blend and
//! dual-quaternion skinning, sampling + blending of two clips, and the whole crowd frame.
//!
//! `cargo bench --bench skeleton -- 'lbs/'` runs one group; the command line's
//! `--warm-up-time` and `--measurement-time` apply (the defaults are short).
//!
//! Labels: a backend's name is that backend forced, deterministic; `dispatched` the best
//! backend, deterministic; `…-fast` the same in the fast mode; `reference` the scalar
//! reference path in f32 (where it is cheap enough to run); `glam` a plain loop over glam's
//! AoS types; `memory-floor` (one-pass sampling + blending, crowd frame) only the memory
//! traffic its job cannot avoid, with no arithmetic.

#[macro_use]
#[path = "common/cpu_time.rs"]
mod cpu_time;

use cpu_time::CpuTime;
use criterion::measurement::Measurement;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion, SamplingMode, Throughput};
use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A};
use quatlanes::reference::{self, Hierarchy, Mat4, Roots};
use quatlanes::skeleton::{
    BlendLayer, BlendingJob, ClipBuf, ClipLayer, CrowdFrameJob, CrowdFrameLayer,
    CrowdLocalToModelJob, CrowdSamplingJob, DqsJob, DualQuatPaletteJob, Interpolation, LbsJob,
    LinearRotation, LocalToModelJob, PaletteDualQuat, PaletteMatrix, SampledBlendingJob,
    SamplingJob, Skeleton, SkinningPaletteJob, Wrap,
};
use quatlanes::{AffineBuf, Backend, Kernels, Mode, TrsBuf, Vec3Buf};
use quatlanes_assets::procedural;
use std::hint::black_box;
use std::time::Duration;

// ---------------------------------------------------------------------------------------------
// Set-up shared by the groups.

/// Short default timings on the `Criterion` itself, so that the command line's
/// `--warm-up-time`, `--measurement-time` and `--sample-size` still override them.
fn config<M: Measurement>(m: M) -> Criterion<M> {
    Criterion::default()
        .with_measurement(m)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1200))
        .sample_size(20)
}

/// Every backend forced and the dispatched handle, deterministic, then with `fast` the same
/// in the fast mode.
fn handles(fast: bool) -> Vec<(String, Kernels)> {
    let mut v: Vec<(String, Kernels)> = Backend::available()
        .map(|b| (b.name().to_string(), Kernels::with_backend(b).unwrap()))
        .collect();
    v.push(("dispatched".to_string(), Kernels::new()));
    if fast {
        let fast: Vec<_> =
            v.iter().map(|(l, k)| (format!("{l}-fast"), k.mode(Mode::Fast))).collect();
        v.extend(fast);
    }
    v
}

/// A group sampled flat (every sample the same number of iterations), so that each sample is
/// long enough for [`CpuTime`]'s resolution.
fn group<'a, M: Measurement>(c: &'a mut Criterion<M>, name: &str) -> BenchmarkGroup<'a, M> {
    let mut g = c.benchmark_group(name);
    g.sampling_mode(SamplingMode::Flat);
    g
}

fn bench<M: Measurement>(
    g: &mut BenchmarkGroup<'_, M>,
    label: &str,
    n: usize,
    mut f: impl FnMut(),
) {
    g.bench_function(BenchmarkId::new(label, n), |b| b.iter(&mut f));
}

/// A pose of `characters` copies of a clip's key `k`, each at its own key, joint-major.
fn crowd_pose(s: &procedural::Skeleton, clip: &procedural::Clip, characters: usize) -> TrsBuf {
    let joints = s.parents.len();
    let mut rows = vec![[0.0f32; 10]; joints * characters];
    for c in 0..characters {
        let key = &clip.keys[c % clip.keys.len()];
        for j in 0..joints {
            rows[j * characters + c] = key[j];
        }
    }
    TrsBuf::from_rows(&rows)
}

type GlamTrs = (Vec3, Quat, Vec3);

fn glam_trs(r: &[f32; 10]) -> GlamTrs {
    (
        Vec3::new(r[0], r[1], r[2]),
        Quat::from_xyzw(r[3], r[4], r[5], r[6]),
        Vec3::new(r[7], r[8], r[9]),
    )
}

fn glam_locals(rows: &[[f32; 10]]) -> Vec<GlamTrs> {
    rows.iter().map(glam_trs).collect()
}

fn glam_affine(m: &[f32; 12]) -> Affine3A {
    Affine3A::from_cols_array(m)
}

fn clip_buf(c: &procedural::Clip) -> ClipBuf {
    let poses: Vec<TrsBuf> = c.keys.iter().map(|k| TrsBuf::from_rows(k)).collect();
    let views: Vec<_> = poses.iter().map(|p| p.view()).collect();
    ClipBuf::from_poses(&c.times, &views, Interpolation::Linear).unwrap()
}

/// A clip as glam values: key times and `keys[k][j]`.
struct GlamClip {
    times: Vec<f32>,
    keys: Vec<Vec<GlamTrs>>,
}

impl GlamClip {
    fn new(c: &procedural::Clip) -> Self {
        GlamClip { times: c.times.clone(), keys: c.keys.iter().map(|k| glam_locals(k)).collect() }
    }

    /// The keys around `t` (clamped) and the fraction between them.
    fn segment(&self, t: f32) -> (usize, usize, f32) {
        let n = self.times.len();
        if n < 2 || t <= self.times[0] {
            return (0, 0, 0.0);
        }
        if t >= self.times[n - 1] {
            return (n - 1, n - 1, 0.0);
        }
        let i = self.times.partition_point(|x| *x <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        (i - 1, i, (t - t0) / (t1 - t0))
    }

    /// The keys as flat floats, key-major, ten per joint: per key the bytes of the crate's
    /// clips (which keep each channel's rows apart).
    fn key_floats(&self) -> Vec<f32> {
        self.keys
            .iter()
            .flat_map(|k| {
                k.iter().flat_map(|(t, r, s)| {
                    let mut row = [0.0f32; 10];
                    row[..3].copy_from_slice(&t.to_array());
                    row[3..7].copy_from_slice(&r.to_array());
                    row[7..].copy_from_slice(&s.to_array());
                    row
                })
            })
            .collect()
    }

    /// Joint `j` at the segment: lerp, slerp, lerp.
    #[inline]
    fn sample(&self, (k0, k1, s): (usize, usize, f32), j: usize) -> GlamTrs {
        let (a, b) = (&self.keys[k0][j], &self.keys[k1][j]);
        (a.0.lerp(b.0, s), a.1.slerp(b.1, s), a.2.lerp(b.2, s))
    }
}

/// Two poses blended with weights `wa + wb = 1`: lerp, sign-aligned weighted sum normalised.
#[inline]
fn glam_blend(a: GlamTrs, b: GlamTrs, wa: f32, wb: f32) -> GlamTrs {
    let qb = if a.1.dot(b.1) < 0.0 { -b.1 } else { b.1 };
    (a.0 * wa + b.0 * wb, (a.1 * wa + qb * wb).normalize(), a.2 * wa + b.2 * wb)
}

/// The loop times of the clip's duration for `n` characters.
fn crowd_times(n: usize, duration: f32, step: f32) -> Vec<f32> {
    (0..n).map(|c| (c as f32 * step) % duration).collect()
}

// ---------------------------------------------------------------------------------------------
// Local-to-model.

fn local_to_model<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = group(c, "local_to_model");
    let vars = handles(true);
    for joints in [64usize, 256, 1024] {
        let s = procedural::skeleton(joints, 7);
        let clip = procedural::clip(&s, 16, 1.0, 8);
        let sk = Skeleton::new(&s.parents).unwrap();
        let locals = TrsBuf::from_rows(&clip.keys[3]);
        let mut models = AffineBuf::zeros(joints);
        g.throughput(Throughput::Elements(joints as u64));
        for (label, k) in &vars {
            bench(&mut g, label, joints, || {
                LocalToModelJob::new(&sk, locals.view(), models.view_mut())
                    .run_with(black_box(*k))
                    .unwrap()
            });
        }
        let h = Hierarchy::new(&s.parents, Roots::Many).unwrap();
        let rows = &clip.keys[3];
        let mut ref_locals = vec![Mat4::<f32>::identity(); joints];
        let mut ref_models = vec![Mat4::<f32>::identity(); joints];
        bench(&mut g, "reference", joints, || {
            for (l, r) in ref_locals.iter_mut().zip(black_box(rows)) {
                *l = reference::trs_to_affine(
                    reference::Vec3::new(r[0], r[1], r[2]),
                    reference::Quat::from_xyzw([r[3], r[4], r[5], r[6]]),
                    reference::Vec3::new(r[7], r[8], r[9]),
                );
            }
            reference::local_to_model(&h, &ref_locals, &mut ref_models).unwrap();
            black_box(&mut ref_models);
        });
        let gl = glam_locals(rows);
        let mut gm = vec![Affine3A::IDENTITY; joints];
        bench(&mut g, "glam", joints, || {
            for (j, (t, r, sc)) in black_box(&gl).iter().enumerate() {
                let local = Affine3A::from_scale_rotation_translation(*sc, *r, *t);
                gm[j] = match s.parents[j] {
                    procedural::NO_PARENT => local,
                    p => gm[usize::from(p)] * local,
                };
            }
            black_box(&mut gm);
        });
    }
    // The same 1 024-joint skeleton in depth-first order (as glTF files usually list their
    // joints): not in level order, so AVX-512 takes it one joint at a time.
    let s = procedural::skeleton(1024, 7);
    let clip = procedural::clip(&s, 16, 1.0, 8);
    let (parents, order) = depth_first(&s.parents);
    let sk = Skeleton::new(&parents).unwrap();
    assert!(sk.levels().is_none());
    let rows: Vec<[f32; 10]> = order.iter().map(|old| clip.keys[3][*old]).collect();
    let locals = TrsBuf::from_rows(&rows);
    let mut models = AffineBuf::zeros(1024);
    for (label, k) in handles(false) {
        bench(&mut g, &format!("{label}-depth-first"), 1024, || {
            LocalToModelJob::new(&sk, locals.view(), models.view_mut())
                .run_with(black_box(k))
                .unwrap()
        });
    }
    let gl = glam_locals(&rows);
    let mut gm = vec![Affine3A::IDENTITY; 1024];
    bench(&mut g, "glam-depth-first", 1024, || {
        for (j, (t, r, sc)) in black_box(&gl).iter().enumerate() {
            let local = Affine3A::from_scale_rotation_translation(*sc, *r, *t);
            gm[j] = match parents[j] {
                procedural::NO_PARENT => local,
                p => gm[usize::from(p)] * local,
            };
        }
        black_box(&mut gm);
    });
    g.finish();
}

/// `parents` reordered depth first (each joint followed by its subtrees, children in index
/// order): the new parent array and `order[new] = old`.
fn depth_first(parents: &[u16]) -> (Vec<u16>, Vec<usize>) {
    let n = parents.len();
    let mut children = vec![Vec::new(); n];
    let mut stack = Vec::new();
    for (j, p) in parents.iter().enumerate().rev() {
        match *p {
            procedural::NO_PARENT => stack.push(j),
            p => children[usize::from(p)].push(j),
        }
    }
    let mut order = Vec::with_capacity(n);
    while let Some(j) = stack.pop() {
        order.push(j);
        stack.extend(children[j].iter().copied());
    }
    let mut new = vec![0u16; n];
    for (i, old) in order.iter().enumerate() {
        new[*old] = i as u16;
    }
    let remapped = order
        .iter()
        .map(|old| match parents[*old] {
            procedural::NO_PARENT => procedural::NO_PARENT,
            p => new[usize::from(p)],
        })
        .collect();
    (remapped, order)
}

fn crowd_local_to_model<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = group(c, "crowd_local_to_model");
    let vars = handles(false);
    let s = procedural::skeleton(64, 7);
    let clip = procedural::clip(&s, 16, 1.0, 8);
    let sk = Skeleton::new(&s.parents).unwrap();
    for characters in [64usize, 1000] {
        let locals = crowd_pose(&s, &clip, characters);
        let mut models = AffineBuf::zeros(64 * characters);
        g.throughput(Throughput::Elements((64 * characters) as u64));
        for (label, k) in &vars {
            bench(&mut g, label, characters, || {
                CrowdLocalToModelJob {
                    skeleton: &sk,
                    characters,
                    locals: locals.view(),
                    models: models.view_mut(),
                }
                .run_with(black_box(*k))
                .unwrap()
            });
        }
        let gl: Vec<_> =
            (0..characters).map(|c| glam_locals(&clip.keys[c % clip.keys.len()])).collect();
        let mut gm = vec![Affine3A::IDENTITY; 64 * characters];
        bench(&mut g, "glam", characters, || {
            for (c, locals) in black_box(&gl).iter().enumerate() {
                let out = &mut gm[c * 64..(c + 1) * 64];
                for (j, (t, r, sc)) in locals.iter().enumerate() {
                    let local = Affine3A::from_scale_rotation_translation(*sc, *r, *t);
                    out[j] = match s.parents[j] {
                        procedural::NO_PARENT => local,
                        p => out[usize::from(p)] * local,
                    };
                }
            }
            black_box(&mut gm);
        });
    }
    g.finish();
}

// ---------------------------------------------------------------------------------------------
// Skinning: 4 influences, positions and normals.

/// A posed 64-joint palette and a mesh of `n` vertices around its bones.
struct Skin {
    palette: Vec<PaletteMatrix>,
    dual_quats: Vec<PaletteDualQuat>,
    mesh: procedural::Mesh,
    joints: [Vec<u16>; 4],
    weights: [Vec<f32>; 4],
    positions: Vec3Buf,
    normals: Vec3Buf,
}

fn skin(n: usize) -> Skin {
    let s = procedural::skeleton(64, 7);
    let clip = procedural::clip(&s, 16, 1.0, 8);
    let sk = Skeleton::new(&s.parents).unwrap();
    let locals = TrsBuf::from_rows(&clip.keys[5]);
    let mut models = AffineBuf::zeros(64);
    LocalToModelJob::new(&sk, locals.view(), models.view_mut()).run().unwrap();
    let ib = AffineBuf::from_rows(&procedural::inverse_binds(&s));
    let mut palette = vec![PaletteMatrix::IDENTITY; 64];
    SkinningPaletteJob::new(models.view(), ib.view(), &mut palette).run().unwrap();
    let mut dual_quats = vec![PaletteDualQuat::IDENTITY; 64];
    DualQuatPaletteJob { palette: &palette, dual_quats: &mut dual_quats }.run().unwrap();
    let mesh = procedural::mesh(&s, n, 4);
    Skin {
        joints: core::array::from_fn(|k| mesh.joints.iter().map(|j| j[k]).collect()),
        weights: core::array::from_fn(|k| mesh.weights.iter().map(|w| w[k]).collect()),
        positions: Vec3Buf::from_rows(&mesh.positions),
        normals: Vec3Buf::from_rows(&mesh.normals),
        palette,
        dual_quats,
        mesh,
    }
}

fn reference_influences(m: &procedural::Mesh) -> Vec<reference::Influences<f32>> {
    m.joints
        .iter()
        .zip(&m.weights)
        .map(|(j, w)| reference::Influences { joints: *j, weights: *w })
        .collect()
}

fn lbs<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = group(c, "lbs");
    let vars = handles(true);
    for n in [10_000usize, 100_000] {
        let sk = skin(n);
        let mut out_p = Vec3Buf::zeros(n);
        let mut out_n = Vec3Buf::zeros(n);
        g.throughput(Throughput::Elements(n as u64));
        let joints = sk.joints.each_ref().map(|v| v.as_slice());
        let weights = sk.weights.each_ref().map(|v| v.as_slice());
        for (label, k) in &vars {
            bench(&mut g, label, n, || {
                LbsJob::<4>::new(
                    &sk.palette,
                    joints,
                    weights,
                    sk.positions.view(),
                    out_p.view_mut(),
                )
                .with_normals(sk.normals.view(), out_n.view_mut())
                .run_with(black_box(*k))
                .unwrap()
            });
        }
        if n <= 10_000 {
            let pal: Vec<Mat4<f32>> = sk
                .palette
                .iter()
                .map(|p| {
                    let m = p.affine();
                    Mat4::from_cols([
                        [m[0], m[1], m[2], 0.0],
                        [m[3], m[4], m[5], 0.0],
                        [m[6], m[7], m[8], 0.0],
                        [m[9], m[10], m[11], 1.0],
                    ])
                })
                .collect();
            let pos: Vec<_> =
                sk.mesh.positions.iter().map(|p| reference::Vec3::from_array(*p)).collect();
            let nrm: Vec<_> =
                sk.mesh.normals.iter().map(|p| reference::Vec3::from_array(*p)).collect();
            let infl = reference_influences(&sk.mesh);
            let mut rp = vec![reference::Vec3::zero(); n];
            let mut rn = vec![reference::Vec3::zero(); n];
            bench(&mut g, "reference", n, || {
                reference::skin_lbs(&pal, black_box(&pos), &nrm, &infl, &mut rp, &mut rn).unwrap()
            });
        }
        // glam: an Affine3A palette, four matrices blended per vertex, then a point and a
        // vector transformed.
        let pal: Vec<Affine3A> = sk.palette.iter().map(|p| glam_affine(&p.affine())).collect();
        let pos: Vec<Vec3A> = sk.mesh.positions.iter().map(|p| Vec3A::from_array(*p)).collect();
        let nrm: Vec<Vec3A> = sk.mesh.normals.iter().map(|p| Vec3A::from_array(*p)).collect();
        let mut gp = vec![Vec3A::ZERO; n];
        let mut gn = vec![Vec3A::ZERO; n];
        bench(&mut g, "glam", n, || {
            let (js, ws) = (black_box(&sk.mesh.joints), &sk.mesh.weights);
            for v in 0..n {
                let (j, w) = (js[v], ws[v]);
                let m0 = &pal[usize::from(j[0])];
                let mut m: Mat3A = m0.matrix3 * w[0];
                let mut t: Vec3A = m0.translation * w[0];
                for k in 1..4 {
                    let mk = &pal[usize::from(j[k])];
                    m += mk.matrix3 * w[k];
                    t += mk.translation * w[k];
                }
                let b = Affine3A { matrix3: m, translation: t };
                gp[v] = b.transform_point3a(pos[v]);
                gn[v] = b.transform_vector3a(nrm[v]);
            }
            black_box((&mut gp, &mut gn));
        });
    }
    g.finish();
}

/// glam dual quaternions: (real, dual) quaternion pairs.
fn glam_dual_quats(p: &[PaletteDualQuat]) -> Vec<(Quat, Quat)> {
    p.iter().map(|d| (Quat::from_array(d.real()), Quat::from_array(d.dual()))).collect()
}

fn dqs<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = group(c, "dqs");
    let vars = handles(true);
    for n in [10_000usize, 100_000] {
        let sk = skin(n);
        let mut out_p = Vec3Buf::zeros(n);
        let mut out_n = Vec3Buf::zeros(n);
        g.throughput(Throughput::Elements(n as u64));
        let joints = sk.joints.each_ref().map(|v| v.as_slice());
        let weights = sk.weights.each_ref().map(|v| v.as_slice());
        for (label, k) in &vars {
            bench(&mut g, label, n, || {
                DqsJob::<4>::new(
                    &sk.dual_quats,
                    joints,
                    weights,
                    sk.positions.view(),
                    out_p.view_mut(),
                )
                .with_normals(sk.normals.view(), out_n.view_mut())
                .run_with(black_box(*k))
                .unwrap()
            });
        }
        if n <= 10_000 {
            let dq: Vec<reference::DualQuat<f32>> = sk
                .dual_quats
                .iter()
                .map(|d| {
                    reference::DualQuat::new(
                        reference::Quat::from_xyzw(d.real()),
                        reference::Quat::from_xyzw(d.dual()),
                    )
                })
                .collect();
            let pos: Vec<_> =
                sk.mesh.positions.iter().map(|p| reference::Vec3::from_array(*p)).collect();
            let nrm: Vec<_> =
                sk.mesh.normals.iter().map(|p| reference::Vec3::from_array(*p)).collect();
            let infl = reference_influences(&sk.mesh);
            let mut rp = vec![reference::Vec3::zero(); n];
            let mut rn = vec![reference::Vec3::zero(); n];
            bench(&mut g, "reference", n, || {
                reference::skin_dqs(&dq, black_box(&pos), &nrm, &infl, &mut rp, &mut rn).unwrap()
            });
        }
        // glam: (real, dual) quaternion pairs, sign-aligned to the strongest influence,
        // blended, normalised; p' = r p r* + 2·vec(d r*), n' = r n r*.
        let pal = glam_dual_quats(&sk.dual_quats);
        let pos: Vec<Vec3> = sk.mesh.positions.iter().map(|p| Vec3::from_array(*p)).collect();
        let nrm: Vec<Vec3> = sk.mesh.normals.iter().map(|p| Vec3::from_array(*p)).collect();
        let mut gp = vec![Vec3::ZERO; n];
        let mut gn = vec![Vec3::ZERO; n];
        bench(&mut g, "glam", n, || {
            let (js, ws) = (black_box(&sk.mesh.joints), &sk.mesh.weights);
            for v in 0..n {
                let (j, w) = (js[v], ws[v]);
                let mut best = 0;
                for k in 1..4 {
                    if w[k] > w[best] {
                        best = k;
                    }
                }
                let pivot = pal[usize::from(j[best])].0;
                let (mut r, mut d) =
                    (Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), Quat::from_xyzw(0.0, 0.0, 0.0, 0.0));
                for k in 0..4 {
                    let (qr, qd) = pal[usize::from(j[k])];
                    let wk = if pivot.dot(qr) < 0.0 { -w[k] } else { w[k] };
                    r += qr * wk;
                    d += qd * wk;
                }
                let inv = 1.0 / r.length();
                let (r, d) = (r * inv, d * inv);
                let t = d * r.conjugate();
                gp[v] = r * pos[v] + 2.0 * Vec3::new(t.x, t.y, t.z);
                gn[v] = r * nrm[v];
            }
            black_box((&mut gp, &mut gn));
        });
    }
    g.finish();
}

// ---------------------------------------------------------------------------------------------
// Sampling + blending of two clips.

fn sampling_blending<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = group(c, "sampling_blending");
    let vars = handles(true);
    for joints in [64usize, 256, 1024] {
        let s = procedural::skeleton(joints, 7);
        let (ca, cb) = (procedural::clip(&s, 31, 1.0, 2), procedural::clip(&s, 17, 0.8, 3));
        let (a, b) = (clip_buf(&ca), clip_buf(&cb));
        let rest = TrsBuf::from_rows(&s.rest);
        let (mut sa, mut sb, mut out) =
            (TrsBuf::zeros(joints), TrsBuf::zeros(joints), TrsBuf::zeros(joints));
        g.throughput(Throughput::Elements(joints as u64));
        for (label, k) in &vars {
            bench(&mut g, label, joints, || {
                let k = black_box(*k);
                SamplingJob::new(a.view(), 0.37, sa.view_mut()).run_with(k).unwrap();
                SamplingJob::new(b.view(), 0.52, sb.view_mut()).run_with(k).unwrap();
                let layers = [BlendLayer::new(sa.view(), 0.3), BlendLayer::new(sb.view(), 0.7)];
                BlendingJob::new(&layers, &[], rest.view(), out.view_mut()).run_with(k).unwrap();
            });
            // The same in one pass: no intermediate poses.
            bench(&mut g, &format!("fused-{label}"), joints, || {
                let k = black_box(*k);
                let layers =
                    [ClipLayer::new(a.view(), 0.37, 0.3), ClipLayer::new(b.view(), 0.52, 0.7)];
                SampledBlendingJob::new(&layers, rest.view(), out.view_mut()).run_with(k).unwrap();
            });
        }
        // One pass with the cheaper LINEAR rotation formulas (nlerp is ozz-animation's).
        for (formula, rotation) in
            [("nlerp", LinearRotation::Nlerp), ("slerpfast", LinearRotation::SlerpFast)]
        {
            bench(&mut g, &format!("fused-{formula}-dispatched"), joints, || {
                let layers =
                    [ClipLayer::new(a.view(), 0.37, 0.3), ClipLayer::new(b.view(), 0.52, 0.7)];
                let mut job = SampledBlendingJob::new(&layers, rest.view(), out.view_mut());
                job.rotation = rotation;
                job.run_with(black_box(Kernels::new())).unwrap();
            });
        }
        let (ga, gb) = (GlamClip::new(&ca), GlamClip::new(&cb));
        let mut gout = vec![(Vec3::ZERO, Quat::IDENTITY, Vec3::ONE); joints];
        bench(&mut g, "glam", joints, || {
            let (sa, sb) = (ga.segment(black_box(0.37)), gb.segment(black_box(0.52)));
            for (j, o) in gout.iter_mut().enumerate() {
                *o = glam_blend(ga.sample(sa, j), gb.sample(sb, j), 0.3, 0.7);
            }
            black_box(&mut gout);
        });
        // The memory traffic of one pass and nothing else: the two keys of each clip read, the
        // ten output components written.
        let keys = [ga.key_floats(), gb.key_floats()];
        let ((a0, a1, _), (b0, b1, _)) = (ga.segment(0.37), gb.segment(0.52));
        let starts = [a0, a1, b0, b1].map(|k| k * joints * 10);
        let mut written = vec![0.0f32; joints * 10];
        bench(&mut g, "memory-floor", joints, || {
            let mut acc = [0.0f32; 16];
            touch_key_rows(black_box(&keys), &starts, joints, &mut acc);
            written.fill(acc.iter().sum());
            black_box(&mut written);
        });
    }
    // The crowd: 1 000 characters × 64 joints, each at its own times and weights.
    let (n, joints) = (1000usize, 64usize);
    let len = n * joints;
    let s = procedural::skeleton(joints, 1);
    let (ca, cb) = (procedural::clip(&s, 31, 1.0, 2), procedural::clip(&s, 17, 0.8, 3));
    let (a, b) = (clip_buf(&ca), clip_buf(&cb));
    let (ta, tb) = (crowd_times(n, 1.0, 0.137), crowd_times(n, 0.8, 0.071));
    let w: Vec<f32> = (0..n).map(|c| (c % 11) as f32 / 10.0).collect();
    let wa: Vec<f32> = (0..len).map(|e| 1.0 - w[e % n]).collect();
    let wb: Vec<f32> = (0..len).map(|e| w[e % n]).collect();
    let rest_rows: Vec<[f32; 10]> = (0..len).map(|e| s.rest[e / n]).collect();
    let rest = TrsBuf::from_rows(&rest_rows);
    let (mut sa, mut sb, mut out) = (TrsBuf::zeros(len), TrsBuf::zeros(len), TrsBuf::zeros(len));
    g.throughput(Throughput::Elements(len as u64));
    let id = "crowd-1000x64";
    for (label, k) in &vars {
        g.bench_function(BenchmarkId::new(label.as_str(), id), |bch| {
            bch.iter(|| {
                let k = black_box(*k);
                for (clip, (times, out)) in [(&a, (&ta, &mut sa)), (&b, (&tb, &mut sb))] {
                    let mut job = CrowdSamplingJob::new(clip.view(), times, out.view_mut());
                    job.wrap = Wrap::Loop;
                    job.run_with(k).unwrap();
                }
                let layers = [
                    BlendLayer { pose: sa.view(), weight: 1.0, joint_weights: Some(&wa) },
                    BlendLayer { pose: sb.view(), weight: 1.0, joint_weights: Some(&wb) },
                ];
                BlendingJob::new(&layers, &[], rest.view(), out.view_mut()).run_with(k).unwrap();
            })
        });
    }
    let (ga, gb) = (GlamClip::new(&ca), GlamClip::new(&cb));
    let mut gout = vec![(Vec3::ZERO, Quat::IDENTITY, Vec3::ONE); len];
    g.bench_function(BenchmarkId::new("glam", id), |bch| {
        bch.iter(|| {
            for c in 0..n {
                let (sa, sb) = (ga.segment(ta[c] % 1.0), gb.segment(tb[c] % 0.8));
                let out = &mut gout[c * joints..(c + 1) * joints];
                for (j, o) in out.iter_mut().enumerate() {
                    *o = glam_blend(ga.sample(sa, j), gb.sample(sb, j), 1.0 - w[c], w[c]);
                }
            }
            black_box(&mut gout);
        })
    });
    g.finish();
}

// ---------------------------------------------------------------------------------------------
// The whole crowd frame: sample → blend → local-to-model → palette, 1 000 × 64.

/// The crowd of the frame benches and the `crowd` example's defaults.
struct Crowd {
    s: procedural::Skeleton,
    sk_parents: Vec<u16>,
    clips: [ClipBuf; 2],
    glam_clips: [GlamClip; 2],
    times: [Vec<f32>; 2],
    weights: [Vec<f32>; 2],
    rest: TrsBuf,
    inverse_binds: AffineBuf,
    ib_rows: Vec<[f32; 12]>,
}

fn crowd(n: usize, joints: usize) -> Crowd {
    let s = procedural::skeleton(joints, 1);
    let (ca, cb) = (procedural::clip(&s, 31, 1.0, 2), procedural::clip(&s, 17, 0.8, 3));
    let w: Vec<f32> = (0..n).map(|c| (c % 11) as f32 / 10.0).collect();
    let ib_rows = procedural::inverse_binds(&s);
    Crowd {
        sk_parents: s.parents.clone(),
        clips: [clip_buf(&ca), clip_buf(&cb)],
        glam_clips: [GlamClip::new(&ca), GlamClip::new(&cb)],
        times: [crowd_times(n, 1.0, 0.137), crowd_times(n, 0.8, 0.071)],
        weights: [w.iter().map(|w| 1.0 - w).collect(), w],
        rest: TrsBuf::from_rows(&s.rest),
        inverse_binds: AffineBuf::from_rows(&ib_rows),
        ib_rows,
        s,
    }
}

fn crowd_frame<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = group(c, "crowd_frame");
    let (n, joints) = (1000usize, 64usize);
    let len = n * joints;
    let cr = crowd(n, joints);
    let sk = Skeleton::new(&cr.sk_parents).unwrap();
    let layers: Vec<CrowdFrameLayer<'_>> = (0..2)
        .map(|l| CrowdFrameLayer {
            clip: cr.clips[l].view(),
            times: &cr.times[l],
            weights: &cr.weights[l],
        })
        .collect();
    let mut palette = vec![PaletteMatrix::IDENTITY; len];
    g.throughput(Throughput::Elements(len as u64));
    let id = "1000x64";
    let mut run = |g: &mut BenchmarkGroup<'_, M>,
                   label: &str,
                   k: Kernels,
                   chunk: usize,
                   rotation: LinearRotation| {
        let mut scratch = vec![0.0f32; CrowdFrameJob::scratch_len(joints, 2, chunk)];
        g.bench_function(BenchmarkId::new(label, id), |b| {
            b.iter(|| {
                let mut job = CrowdFrameJob::new(
                    &sk,
                    n,
                    &layers,
                    cr.rest.view(),
                    cr.inverse_binds.view(),
                    &mut palette,
                    &mut scratch,
                );
                job.wrap = Wrap::Loop;
                job.rotation = rotation;
                job.chunk = chunk;
                job.run_with(black_box(k)).unwrap();
            })
        });
    };
    let default = CrowdFrameJob::default_chunk(joints);
    for (label, k) in handles(true) {
        run(&mut g, &label, k, default, LinearRotation::Slerp);
    }
    for chunk in [16, 64, 128, 1000] {
        let label = format!("dispatched-chunk{chunk}");
        run(&mut g, &label, Kernels::new(), chunk, LinearRotation::Slerp);
    }
    for (name, rotation) in
        [("nlerp", LinearRotation::Nlerp), ("slerpfast", LinearRotation::SlerpFast)]
    {
        for (label, k) in handles(true).into_iter().filter(|(l, _)| l.starts_with("dispatched")) {
            run(&mut g, &format!("{label}-{name}"), k, default, rotation);
        }
    }
    // The same stages over the whole crowd, one after the other.
    let rest_rows: Vec<[f32; 10]> = (0..len).map(|e| cr.s.rest[e / n]).collect();
    let rest = TrsBuf::from_rows(&rest_rows);
    let jw: Vec<Vec<f32>> =
        cr.weights.iter().map(|w| (0..len).map(|e| w[e % n]).collect()).collect();
    let ib_rows: Vec<[f32; 12]> = (0..len).map(|e| cr.ib_rows[e / n]).collect();
    let ib = AffineBuf::from_rows(&ib_rows);
    let mut sampled = [TrsBuf::zeros(len), TrsBuf::zeros(len)];
    let mut blended = TrsBuf::zeros(len);
    let mut models = AffineBuf::zeros(len);
    let mut staged_palette = vec![PaletteMatrix::IDENTITY; len];
    g.bench_function(BenchmarkId::new("staged-dispatched", id), |b| {
        b.iter(|| {
            let k = black_box(Kernels::new());
            for ((clip, times), out) in cr.clips.iter().zip(&cr.times).zip(sampled.iter_mut()) {
                let mut job = CrowdSamplingJob::new(clip.view(), times, out.view_mut());
                job.wrap = Wrap::Loop;
                job.run_with(k).unwrap();
            }
            let layers = [
                BlendLayer { pose: sampled[0].view(), weight: 1.0, joint_weights: Some(&jw[0]) },
                BlendLayer { pose: sampled[1].view(), weight: 1.0, joint_weights: Some(&jw[1]) },
            ];
            BlendingJob::new(&layers, &[], rest.view(), blended.view_mut()).run_with(k).unwrap();
            CrowdLocalToModelJob {
                skeleton: &sk,
                characters: n,
                locals: blended.view(),
                models: models.view_mut(),
            }
            .run_with(k)
            .unwrap();
            SkinningPaletteJob::new(models.view(), ib.view(), &mut staged_palette)
                .run_with(k)
                .unwrap();
        })
    });
    // glam, one character at a time: sample both clips, blend, TRS → Affine3A chain, times
    // the inverse bind.
    let gib: Vec<Affine3A> = cr.ib_rows.iter().map(glam_affine).collect();
    let mut gmodels = vec![Affine3A::IDENTITY; joints];
    let mut gpalette = vec![Affine3A::IDENTITY; len];
    let [ga, gb] = &cr.glam_clips;
    // The memory traffic no crowd frame avoids, and nothing else: each character's four key
    // rows read (from L2, where the clips live) and its 64 palette entries written (one cache
    // line each), in the frame's order.
    let keys: Vec<Vec<f32>> = cr.glam_clips.iter().map(|c| c.key_floats()).collect();
    let rows: Vec<[usize; 4]> = (0..n)
        .map(|ch| {
            let (a0, a1, _) = ga.segment(cr.times[0][ch]);
            let (b0, b1, _) = gb.segment(cr.times[1][ch]);
            [a0, a1, b0, b1].map(|k| k * joints * 10)
        })
        .collect();
    let mut floor_palette = vec![PaletteMatrix::IDENTITY; len];
    let mut entries = vec![PaletteMatrix::IDENTITY; joints];
    g.bench_function(BenchmarkId::new("memory-floor", id), |b| {
        b.iter(|| {
            let keys = black_box(&keys);
            let mut acc = [0.0f32; 16];
            for (ch, starts) in rows.iter().enumerate() {
                touch_key_rows(keys, starts, joints, &mut acc);
                entries[0].0 = acc;
                floor_palette[ch * joints..(ch + 1) * joints].copy_from_slice(&entries);
            }
            black_box(&mut floor_palette);
        })
    });
    // Its two halves on their own.
    g.bench_function(BenchmarkId::new("memory-floor-reads", id), |b| {
        b.iter(|| {
            let keys = black_box(&keys);
            let mut acc = [0.0f32; 16];
            for starts in rows.iter() {
                touch_key_rows(keys, starts, joints, &mut acc);
            }
            black_box(acc);
        })
    });
    g.bench_function(BenchmarkId::new("memory-floor-writes", id), |b| {
        b.iter(|| {
            for ch in 0..n {
                floor_palette[ch * joints..(ch + 1) * joints].copy_from_slice(&entries);
            }
            black_box(&mut floor_palette);
        })
    });
    g.bench_function(BenchmarkId::new("glam", id), |b| {
        b.iter(|| {
            for ch in 0..n {
                let sa = ga.segment(black_box(cr.times[0][ch]));
                let sb = gb.segment(cr.times[1][ch]);
                let (wa, wb) = (cr.weights[0][ch], cr.weights[1][ch]);
                let out = &mut gpalette[ch * joints..(ch + 1) * joints];
                for j in 0..joints {
                    let (t, r, s) = glam_blend(ga.sample(sa, j), gb.sample(sb, j), wa, wb);
                    let local = Affine3A::from_scale_rotation_translation(s, r, t);
                    gmodels[j] = match cr.s.parents[j] {
                        procedural::NO_PARENT => local,
                        p => gmodels[usize::from(p)] * local,
                    };
                    out[j] = gmodels[j] * gib[j];
                }
            }
            black_box(&mut gpalette);
        })
    });
    g.finish();
}

/// One float of every cache line of four key rows of `joints` keys (`starts`: layer 0's two
/// keys in `keys[0]`, layer 1's in `keys[1]`) added into `acc`: every line comes into L1,
/// with sixteen independent sums (and one load per line) so that the line fetches, not the
/// additions, set the pace. Plain code, so SSE2 (the bench's target), but a scalar load per
/// line needs no wider one.
#[inline]
fn touch_key_rows(keys: &[Vec<f32>], starts: &[usize; 4], joints: usize, acc: &mut [f32; 16]) {
    for (l, start) in starts.iter().enumerate() {
        let row = &keys[l / 2][*start..*start + joints * 10];
        let mut blocks = row.chunks_exact(256);
        for block in &mut blocks {
            for (k, a) in acc.iter_mut().enumerate() {
                *a += block[16 * k];
            }
        }
        for (a, line) in acc.iter_mut().zip(blocks.remainder().chunks(16)) {
            *a += line[0];
        }
    }
}

/// The stages of one chunk of the crowd frame (32 characters × 64 joints, the default chunk,
/// cache-resident), each on its own, to show where the frame's time goes.
fn crowd_frame_stages<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = group(c, "crowd_frame_stages");
    let (n, joints) = (32usize, 64usize);
    let len = n * joints;
    let cr = crowd(n, joints);
    let sk = Skeleton::new(&cr.sk_parents).unwrap();
    let rest_rows: Vec<[f32; 10]> = (0..len).map(|e| cr.s.rest[e / n]).collect();
    let rest = TrsBuf::from_rows(&rest_rows);
    let jw: Vec<Vec<f32>> =
        cr.weights.iter().map(|w| (0..len).map(|e| w[e % n]).collect()).collect();
    let ib_rows: Vec<[f32; 12]> = (0..len).map(|e| cr.ib_rows[e / n]).collect();
    let ib = AffineBuf::from_rows(&ib_rows);
    let mut sampled = [TrsBuf::zeros(len), TrsBuf::zeros(len)];
    let mut blended = TrsBuf::zeros(len);
    let mut models = AffineBuf::zeros(len);
    let mut palette = vec![PaletteMatrix::IDENTITY; len];
    g.throughput(Throughput::Elements(len as u64));
    let id = "32x64";
    for (label, k) in handles(true).into_iter().filter(|(l, _)| l.starts_with("dispatched")) {
        g.bench_function(BenchmarkId::new(format!("sample2-{label}"), id), |b| {
            b.iter(|| {
                for ((clip, times), out) in cr.clips.iter().zip(&cr.times).zip(sampled.iter_mut()) {
                    let mut job = CrowdSamplingJob::new(clip.view(), times, out.view_mut());
                    job.wrap = Wrap::Loop;
                    job.run_with(black_box(k)).unwrap();
                }
            })
        });
        for (name, rotation) in
            [("nlerp", LinearRotation::Nlerp), ("slerpfast", LinearRotation::SlerpFast)]
        {
            g.bench_function(BenchmarkId::new(format!("sample2-{name}-{label}"), id), |b| {
                b.iter(|| {
                    for ((clip, times), out) in
                        cr.clips.iter().zip(&cr.times).zip(sampled.iter_mut())
                    {
                        let mut job = CrowdSamplingJob::new(clip.view(), times, out.view_mut());
                        job.wrap = Wrap::Loop;
                        job.rotation = rotation;
                        job.run_with(black_box(k)).unwrap();
                    }
                })
            });
        }
        // The same samples one character at a time (SIMD over joints, character-major
        // output): the crowd job's cost beyond this is its transposition to joint-major.
        let mut per_char: Vec<TrsBuf> = (0..2 * n).map(|_| TrsBuf::zeros(joints)).collect();
        g.bench_function(BenchmarkId::new(format!("sample2-per-character-{label}"), id), |b| {
            b.iter(|| {
                for (i, out) in per_char.iter_mut().enumerate() {
                    let (l, ch) = (i % 2, i / 2);
                    let mut job =
                        SamplingJob::new(cr.clips[l].view(), cr.times[l][ch], out.view_mut());
                    job.wrap = Wrap::Loop;
                    job.run_with(black_box(k)).unwrap();
                }
            })
        });
        g.bench_function(BenchmarkId::new(format!("blend-{label}"), id), |b| {
            b.iter(|| {
                let layers = [
                    BlendLayer {
                        pose: sampled[0].view(),
                        weight: 1.0,
                        joint_weights: Some(&jw[0]),
                    },
                    BlendLayer {
                        pose: sampled[1].view(),
                        weight: 1.0,
                        joint_weights: Some(&jw[1]),
                    },
                ];
                BlendingJob::new(&layers, &[], rest.view(), blended.view_mut())
                    .run_with(black_box(k))
                    .unwrap();
            })
        });
        g.bench_function(BenchmarkId::new(format!("l2m-{label}"), id), |b| {
            b.iter(|| {
                CrowdLocalToModelJob {
                    skeleton: &sk,
                    characters: n,
                    locals: blended.view(),
                    models: models.view_mut(),
                }
                .run_with(black_box(k))
                .unwrap();
            })
        });
        g.bench_function(BenchmarkId::new(format!("palette-{label}"), id), |b| {
            b.iter(|| {
                SkinningPaletteJob::new(models.view(), ib.view(), &mut palette)
                    .run_with(black_box(k))
                    .unwrap();
            })
        });
    }
    g.finish();
}

wall_or_cpu_time_main!(
    config;
    local_to_model, crowd_local_to_model, lbs, dqs, sampling_blending, crowd_frame,
    crowd_frame_stages,
);
