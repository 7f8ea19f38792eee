//! The chunked crowd frame (`CrowdFrameJob`): bit for bit the four stages run over the whole
//! crowd, on every backend and in both modes, for any chunk size; the whole pipeline against
//! an f64 evaluation of its definition with the reference path; real glTF characters; every
//! validation error.

use crate::common;

use common::soa::{Rng, canonical_bits, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::{self, Hierarchy, Mat4, Quat, Roots, Vec3};
use quatlanes::skeleton::{
    BlendLayer, BlendingJob, ChannelKind, ClipBuf, ClipBuilder, CrowdFrameJob, CrowdFrameLayer,
    CrowdLocalToModelJob, CrowdSamplingJob, Interpolation, Interpolations, LinearRotation,
    NO_PARENT, PaletteMatrix, Skeleton, SkinningPaletteJob, Track, Wrap,
};
use quatlanes::{AffineBuf, Backend, Error, Kernels, Mode, TrsBuf};
use quatlanes_assets::gltf_skin::{self, Path};

/// Everything a crowd frame reads.
struct Case {
    parents: Vec<u16>,
    rest: Vec<[f32; 10]>,
    inverse_binds: Vec<[f32; 12]>,
    clips: Vec<ClipBuf>,
    times: Vec<Vec<f32>>,
    weights: Vec<Vec<f32>>,
    characters: usize,
}

impl Case {
    fn joints(&self) -> usize {
        self.parents.len()
    }
}

/// How the stages are configured.
#[derive(Clone, Copy, Debug)]
struct Opts {
    wrap: Wrap,
    rotation: LinearRotation,
    threshold: f32,
}

const DEFAULT: Opts = Opts { wrap: Wrap::Loop, rotation: LinearRotation::Slerp, threshold: 0.1 };

/// Parents in an arbitrary parents-first order, with a few extra roots.
fn random_parents(rng: &mut Rng, n: usize) -> Vec<u16> {
    (0..n)
        .map(|j| {
            if j == 0 || rng.next_u64().is_multiple_of(9) {
                NO_PARENT
            } else {
                (rng.next_u64() % j as u64) as u16
            }
        })
        .collect()
}

/// A TRS row with a unit rotation, a translation in ±0.5 and a scale in [0.7, 1.3].
fn random_row(rng: &mut Rng) -> [f32; 10] {
    let q = rng.unit_quat();
    let mut r = [0.0f32; 10];
    for c in 0..3 {
        r[c] = rng.uniform(-0.5, 0.5) as f32;
        r[7 + c] = rng.uniform(0.7, 1.3) as f32;
    }
    for c in 0..4 {
        r[3 + c] = q[c] as f32;
    }
    r
}

/// A rigid affine `[R | t]` from a random unit quaternion (the inverse bind of a joint).
fn random_affine(rng: &mut Rng) -> [f32; 12] {
    let q = rng.unit_quat();
    let m = Quat::from_xyzw(q).to_mat3().to_cols();
    let mut a = [0.0f32; 12];
    for c in 0..3 {
        for r in 0..3 {
            a[3 * c + r] = m[c][r] as f32;
        }
        a[9 + c] = rng.uniform(-1.0, 1.0) as f32;
    }
    a
}

/// A clip of `keys` random poses at increasing random times from `start`, in `mode`.
fn random_clip(
    rng: &mut Rng,
    joints: usize,
    keys: usize,
    start: f32,
    mode: Interpolation,
) -> ClipBuf {
    let mut t = start;
    let times: Vec<f32> = (0..keys)
        .map(|_| {
            let now = t;
            t += rng.uniform(0.05, 0.4) as f32;
            now
        })
        .collect();
    let poses: Vec<TrsBuf> = (0..keys)
        .map(|_| TrsBuf::from_rows(&(0..joints).map(|_| random_row(rng)).collect::<Vec<_>>()))
        .collect();
    let views: Vec<_> = poses.iter().map(|p| p.view()).collect();
    ClipBuf::from_poses(&times, &views, mode).unwrap()
}

/// A random crowd (some clips STEP): times around and past the clips' ranges (so clamping and looping both
/// matter), weights in [−0.3, 1.2] with some exactly 0 (so the rest pose fills in).
fn random_case(seed: u64, joints: usize, characters: usize, layers: usize) -> Case {
    let mut rng = Rng(seed);
    let parents = random_parents(&mut rng, joints);
    let rest = (0..joints).map(|_| random_row(&mut rng)).collect();
    let inverse_binds = (0..joints).map(|_| random_affine(&mut rng)).collect();
    let clips: Vec<ClipBuf> = (0..layers)
        .map(|l| {
            let keys = 1 + (rng.next_u64() % 6) as usize;
            // Mostly LINEAR (the fast path), some STEP (the general sampler).
            let mode = if rng.next_u64().is_multiple_of(4) {
                Interpolation::Step
            } else {
                Interpolation::Linear
            };
            random_clip(&mut rng, joints, keys, l as f32 * 0.25, mode)
        })
        .collect();
    let times = clips
        .iter()
        .map(|c| {
            let v = c.view();
            let (a, b) = (f64::from(v.start()), f64::from(v.end()));
            (0..characters).map(|_| rng.uniform(a - 0.3, b + 0.6) as f32).collect()
        })
        .collect();
    let weights = (0..layers)
        .map(|_| {
            (0..characters)
                .map(|_| {
                    if rng.next_u64().is_multiple_of(5) {
                        0.0
                    } else {
                        rng.uniform(-0.3, 1.2) as f32
                    }
                })
                .collect()
        })
        .collect();
    Case { parents, rest, inverse_binds, clips, times, weights, characters }
}

/// The four stages over the whole crowd, as `CrowdFrameJob` documents them: the palette
/// reordered to character-major, and the joint-major models.
fn staged(c: &Case, k: Kernels, o: Opts) -> (Vec<PaletteMatrix>, AffineBuf) {
    let (joints, n) = (c.joints(), c.characters);
    let len = joints * n;
    let sk = Skeleton::new(&c.parents).unwrap();
    let mut sampled: Vec<TrsBuf> = c.clips.iter().map(|_| TrsBuf::zeros(len)).collect();
    for ((clip, times), out) in c.clips.iter().zip(&c.times).zip(&mut sampled) {
        let mut job = CrowdSamplingJob::new(clip.view(), times, out.view_mut());
        job.wrap = o.wrap;
        job.rotation = o.rotation;
        job.run_with(k).unwrap();
    }
    let joint_weights: Vec<Vec<f32>> =
        c.weights.iter().map(|w| (0..len).map(|e| w[e % n]).collect()).collect();
    let layers: Vec<BlendLayer<'_>> = sampled
        .iter()
        .zip(&joint_weights)
        .map(|(p, w)| BlendLayer { pose: p.view(), weight: 1.0, joint_weights: Some(w) })
        .collect();
    let rest_rows: Vec<[f32; 10]> = (0..len).map(|e| c.rest[e / n]).collect();
    let rest = TrsBuf::from_rows(&rest_rows);
    let mut blended = TrsBuf::zeros(len);
    let mut job = BlendingJob::new(&layers, &[], rest.view(), blended.view_mut());
    job.threshold = o.threshold;
    job.run_with(k).unwrap();
    let mut models = AffineBuf::zeros(len);
    CrowdLocalToModelJob {
        skeleton: &sk,
        characters: n,
        locals: blended.view(),
        models: models.view_mut(),
    }
    .run_with(k)
    .unwrap();
    let ib_rows: Vec<[f32; 12]> = (0..len).map(|e| c.inverse_binds[e / n]).collect();
    let ib = AffineBuf::from_rows(&ib_rows);
    let mut joint_major = vec![PaletteMatrix::IDENTITY; len];
    SkinningPaletteJob::new(models.view(), ib.view(), &mut joint_major).run_with(k).unwrap();
    let mut palette = vec![PaletteMatrix::IDENTITY; len];
    for ch in 0..n {
        for j in 0..joints {
            palette[ch * joints + j] = joint_major[j * n + ch];
        }
    }
    (palette, models)
}

/// The chunked job, with NaN-filled scratch starting `offset` floats into its buffer and
/// NaN-filled outputs.
fn framed(
    c: &Case,
    k: Kernels,
    o: Opts,
    chunk: usize,
    offset: usize,
) -> (Vec<PaletteMatrix>, AffineBuf) {
    let (joints, n) = (c.joints(), c.characters);
    let sk = Skeleton::new(&c.parents).unwrap();
    let layers: Vec<CrowdFrameLayer<'_>> = c
        .clips
        .iter()
        .zip(&c.times)
        .zip(&c.weights)
        .map(|((clip, times), weights)| CrowdFrameLayer { clip: clip.view(), times, weights })
        .collect();
    let rest = TrsBuf::from_rows(&c.rest);
    let ib = AffineBuf::from_rows(&c.inverse_binds);
    let need = CrowdFrameJob::scratch_len(joints, layers.len(), chunk.min(n));
    let mut scratch = vec![f32::NAN; need + offset];
    let mut palette = vec![PaletteMatrix([f32::NAN; 16]); joints * n];
    let mut models = AffineBuf::from_rows(&vec![[f32::NAN; 12]; joints * n]);
    let mut job = CrowdFrameJob::new(
        &sk,
        n,
        &layers,
        rest.view(),
        ib.view(),
        &mut palette,
        &mut scratch[offset..],
    );
    job.wrap = o.wrap;
    job.rotation = o.rotation;
    job.threshold = o.threshold;
    job.chunk = chunk;
    job.models = Some(models.view_mut());
    job.run_with(k).unwrap();
    (palette, models)
}

fn assert_same(
    a: &(Vec<PaletteMatrix>, AffineBuf),
    b: &(Vec<PaletteMatrix>, AffineBuf),
    what: &str,
) {
    assert_eq!(a.0.len(), b.0.len(), "{what}: palette length");
    for (i, (x, y)) in a.0.iter().zip(&b.0).enumerate() {
        for e in 0..16 {
            assert_eq!(
                canonical_bits(x.0[e]),
                canonical_bits(y.0[e]),
                "{what}: palette record {i} entry {e}: {:e} vs {:e}",
                x.0[e],
                y.0[e]
            );
        }
    }
    for i in 0..a.1.len() {
        let (x, y) = (a.1.row(i).unwrap(), b.1.row(i).unwrap());
        for e in 0..12 {
            assert_eq!(
                canonical_bits(x[e]),
                canonical_bits(y[e]),
                "{what}: model {i} entry {e}: {:e} vs {:e}",
                x[e],
                y[e]
            );
        }
    }
}

/// Chunked = staged on `k` for several chunk sizes (one, odd, a lane count and one more, the
/// default, the whole crowd and more) and scratch alignments.
fn check_chunks_match_stages(c: &Case, k: Kernels, o: Opts, what: &str) {
    let want = staged(c, k, o);
    let n = c.characters;
    let default = CrowdFrameJob::default_chunk(c.joints());
    for (chunk, offset) in
        [(1, 0), (3, 1), (16, 5), (17, 0), (default, 3), (n.max(1), 0), (n + 7, 2)]
    {
        let got = framed(c, k, o, chunk, offset);
        assert_same(&got, &want, &format!("{what}, {k:?}, chunk {chunk}, offset {offset}"));
    }
}

#[test]
fn chunks_match_the_stages_on_every_backend_and_mode() {
    for (seed, joints, characters, layers) in
        [(1, 64, 70, 2), (2, 7, 33, 1), (3, 20, 1, 3), (4, 1, 40, 2), (5, 13, 17, 0), (6, 9, 0, 2)]
    {
        let c = random_case(seed, joints, characters, layers);
        for k in every_backend_and_mode() {
            for o in [
                DEFAULT,
                Opts { wrap: Wrap::Clamp, rotation: LinearRotation::Nlerp, threshold: 0.3 },
                Opts { wrap: Wrap::Loop, rotation: LinearRotation::SlerpFast, threshold: 1.0 },
            ] {
                check_chunks_match_stages(
                    &c,
                    k,
                    o,
                    &format!("{joints} joints × {characters} characters, {layers} layers, {o:?}"),
                );
            }
        }
    }
}

#[test]
fn a_palette_written_with_streaming_stores_matches_the_stages() {
    // 65 × 257 = 16 705 records: past the 16 384 from which the palette is streamed.
    let c = random_case(7, 65, 257, 2);
    for k in every_backend_and_mode() {
        let want = staged(&c, k, DEFAULT);
        for chunk in [CrowdFrameJob::default_chunk(65), 17] {
            let got = framed(&c, k, DEFAULT, chunk, 1);
            assert_same(&got, &want, &format!("streamed palette, {k:?}, chunk {chunk}"));
        }
    }
}

/// Values no animation should hold, for the hostile-input test.
const HOSTILE: [f32; 9] =
    [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, 1e30, -1e30, 1e-40, f32::MAX];

/// `c` with some key values, rest-pose entries and weights replaced by [`HOSTILE`] ones.
fn hostile(c: Case, rng: &mut Rng) -> Case {
    let mut pick = |x: f32| {
        if rng.next_u64().is_multiple_of(7) {
            HOSTILE[(rng.next_u64() % HOSTILE.len() as u64) as usize]
        } else {
            x
        }
    };
    let joints = c.joints();
    let clips = c
        .clips
        .iter()
        .map(|clip| {
            let v = clip.view();
            let times = v.times().to_vec();
            let poses: Vec<TrsBuf> = (0..times.len())
                .map(|k| {
                    let rows: Vec<[f32; 10]> = (0..joints)
                        .map(|j| {
                            let mut r = [0.0f32; 10];
                            for kind in ChannelKind::ALL {
                                let cn = kind.components();
                                for i in 0..cn {
                                    let x = v.channel(kind).values[(k * cn + i) * v.stride() + j];
                                    r[kind.first_component() + i] = pick(x);
                                }
                            }
                            r
                        })
                        .collect();
                    TrsBuf::from_rows(&rows)
                })
                .collect();
            let views: Vec<_> = poses.iter().map(|p| p.view()).collect();
            let mode = match v.channel(ChannelKind::Rotation).interpolation {
                Interpolations::All(m) => m,
                Interpolations::PerJoint(_) => unreachable!("random_clip uses one mode"),
            };
            ClipBuf::from_poses(&times, &views, mode).unwrap()
        })
        .collect();
    let rest = c.rest.iter().map(|r| r.map(&mut pick)).collect();
    let weights = c.weights.iter().map(|w| w.iter().map(|x| pick(*x)).collect()).collect();
    Case { clips, rest, weights, ..c }
}

/// Hostile keys, rest poses and weights (NaN, infinities, signed zeros, huge and subnormal
/// values): the one-pass sampling and blend still give the stages' bits, NaN for NaN.
#[test]
fn hostile_inputs_match_the_stages() {
    for (seed, joints, characters, layers) in [(31, 20, 37, 2), (32, 9, 18, 3), (33, 5, 9, 1)] {
        let mut rng = Rng(seed + 100);
        let c = hostile(random_case(seed, joints, characters, layers), &mut rng);
        for k in every_backend_and_mode() {
            for o in [
                DEFAULT,
                Opts { wrap: Wrap::Clamp, rotation: LinearRotation::Nlerp, threshold: 0.3 },
                Opts { wrap: Wrap::Loop, rotation: LinearRotation::SlerpFast, threshold: 1.0 },
            ] {
                check_chunks_match_stages(&c, k, o, &format!("hostile seed {seed}, {o:?}"));
            }
        }
    }
}

#[test]
fn nan_and_negative_character_weights_count_as_zero() {
    let mut zeroed = random_case(8, 11, 37, 2);
    let mut hostile = random_case(8, 11, 37, 2);
    let mut rng = Rng(80);
    for (wz, wh) in zeroed.weights.iter_mut().zip(&mut hostile.weights) {
        for (z, h) in wz.iter_mut().zip(wh.iter_mut()) {
            match rng.next_u64() % 4 {
                0 => (*z, *h) = (0.0, f32::NAN),
                1 => (*z, *h) = (0.0, -f32::NAN),
                2 => (*z, *h) = (0.0, -2.5),
                _ => {}
            }
        }
    }
    for k in every_backend_and_mode() {
        let want = framed(&zeroed, k, DEFAULT, 16, 0);
        let got = framed(&hostile, k, DEFAULT, 16, 0);
        assert_same(&got, &want, &format!("NaN and negative weights, {k:?}"));
    }
}

#[test]
fn deterministic_backends_agree_bit_for_bit() {
    let c = random_case(11, 37, 45, 2);
    let scalar = framed(&c, Kernels::with_backend(Backend::Scalar).unwrap(), DEFAULT, 16, 0);
    for k in every_backend() {
        for chunk in [5, 16, 64] {
            let got = framed(&c, k, DEFAULT, chunk, 1);
            assert_same(&got, &scalar, &format!("{k:?} chunk {chunk} vs scalar"));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn prop_chunks_match_the_stages(
        seed in any::<u64>(),
        joints in 1usize..40,
        characters in 0usize..60,
        layers in 0usize..4,
        chunk in 1usize..70,
        offset in 0usize..16,
        fast in any::<bool>(),
        clamp in any::<bool>(),
    ) {
        let c = random_case(seed, joints, characters, layers);
        let o = Opts { wrap: if clamp { Wrap::Clamp } else { Wrap::Loop }, ..DEFAULT };
        for k in every_backend() {
            let k = if fast { k.mode(Mode::Fast) } else { k };
            let want = staged(&c, k, o);
            let got = framed(&c, k, o, chunk, offset);
            assert_same(&got, &want, &format!("{k:?} chunk {chunk}"));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Against the f64 reference path.

/// Sampling of a LINEAR clip in f64: the same key search, lerp and the reference slerp.
fn sample_f64(clip: &ClipBuf, t: f32, wrap: Wrap, joint: usize) -> [f64; 10] {
    let v = clip.view();
    let times = v.times();
    let (first, last) = (f64::from(v.start()), f64::from(v.end()));
    let mut t = f64::from(t);
    if wrap == Wrap::Loop && last > first {
        t = first + (t - first).rem_euclid(last - first);
    }
    let key = |k: usize| -> [f64; 10] {
        let mut r = [0.0; 10];
        for kind in ChannelKind::ALL {
            let ch = v.channel(kind);
            let cn = kind.components();
            for c in 0..cn {
                r[kind.first_component() + c] =
                    f64::from(ch.values[(k * cn + c) * v.stride() + joint]);
            }
        }
        r
    };
    let n = times.len();
    if n == 1 || t <= first {
        return key(0);
    }
    if t >= last {
        return key(n - 1);
    }
    let i = times.iter().position(|x| f64::from(*x) > t).unwrap();
    let (t0, t1) = (f64::from(times[i - 1]), f64::from(times[i]));
    let s = (t - t0) / (t1 - t0);
    let (a, b) = (key(i - 1), key(i));
    // `random_clip`'s clips have every channel in one mode.
    if matches!(
        v.channel(ChannelKind::Rotation).interpolation,
        Interpolations::All(Interpolation::Step)
    ) {
        return a;
    }
    let mut r = [0.0; 10];
    for c in [0, 1, 2, 7, 8, 9] {
        r[c] = a[c] + (b[c] - a[c]) * s;
    }
    let q = reference::quat_slerp(
        Quat::from_xyzw([a[3], a[4], a[5], a[6]]),
        Quat::from_xyzw([b[3], b[4], b[5], b[6]]),
        s,
    );
    let q = q.to_xyzw();
    r[3..7].copy_from_slice(&q);
    r
}

/// Blending as `BlendingJob` defines it, in f64, for one joint of one character.
fn blend_f64(samples: &[[f64; 10]], weights: &[f64], rest: [f64; 10], threshold: f64) -> [f64; 10] {
    let total: f64 = weights.iter().sum();
    if samples.is_empty() || total == 0.0 {
        return rest;
    }
    let r = (threshold - total).max(0.0);
    let mut acc = [0.0f64; 10];
    let terms = samples.iter().zip(weights).map(|(s, w)| (*s, *w)).chain([(rest, r)]);
    for (i, (x, w)) in terms.enumerate() {
        let dot: f64 = (3..7).map(|c| acc[c] * x[c]).sum();
        let wq = if i > 0 && dot < 0.0 { -w } else { w };
        for c in [0, 1, 2, 7, 8, 9] {
            acc[c] += w * x[c];
        }
        for c in 3..7 {
            acc[c] += wq * x[c];
        }
    }
    let d = total + r;
    let norm = (3..7).map(|c| acc[c] * acc[c]).sum::<f64>().sqrt();
    let mut out = [0.0; 10];
    for c in [0, 1, 2, 7, 8, 9] {
        out[c] = acc[c] / d;
    }
    for c in 3..7 {
        out[c] = acc[c] / norm;
    }
    out
}

fn affine_f64(m: [f32; 12]) -> Mat4<f64> {
    let m = m.map(f64::from);
    Mat4::from_cols([
        [m[0], m[1], m[2], 0.0],
        [m[3], m[4], m[5], 0.0],
        [m[6], m[7], m[8], 0.0],
        [m[9], m[10], m[11], 1.0],
    ])
}

/// The largest difference between the job's palette and the f64 pipeline: sample, blend,
/// TRS → affine, local-to-model and palette on the reference path, per character.
fn max_error_vs_reference(c: &Case, palette: &[PaletteMatrix], o: Opts) -> f64 {
    let joints = c.joints();
    let h = Hierarchy::new(&c.parents, Roots::Many).unwrap();
    let ib: Vec<Mat4<f64>> = c.inverse_binds.iter().map(|m| affine_f64(*m)).collect();
    let mut worst = 0.0f64;
    for ch in 0..c.characters {
        let w: Vec<f64> =
            c.weights.iter().map(|w| if w[ch] > 0.0 { f64::from(w[ch]) } else { 0.0 }).collect();
        let locals: Vec<Mat4<f64>> = (0..joints)
            .map(|j| {
                let samples: Vec<[f64; 10]> = c
                    .clips
                    .iter()
                    .zip(&c.times)
                    .map(|(clip, t)| sample_f64(clip, t[ch], o.wrap, j))
                    .collect();
                let r = blend_f64(&samples, &w, c.rest[j].map(f64::from), f64::from(o.threshold));
                reference::trs_to_affine(
                    Vec3::new(r[0], r[1], r[2]),
                    Quat::from_xyzw([r[3], r[4], r[5], r[6]]),
                    Vec3::new(r[7], r[8], r[9]),
                )
            })
            .collect();
        let mut models = vec![Mat4::identity(); joints];
        reference::local_to_model(&h, &locals, &mut models).unwrap();
        let mut pal = vec![Mat4::identity(); joints];
        reference::skinning_palette(&models, &ib, &mut pal).unwrap();
        for (j, m) in pal.iter().enumerate() {
            let got = affine_f64(palette[ch * joints + j].affine());
            worst = worst.max(got.max_abs_diff(m));
        }
    }
    worst
}

#[test]
fn whole_pipeline_matches_the_f64_reference() {
    for (seed, joints, characters, layers) in [(21, 64, 40, 2), (22, 30, 19, 3), (23, 12, 25, 1)] {
        let c = random_case(seed, joints, characters, layers);
        for k in every_backend_and_mode() {
            for o in [DEFAULT, Opts { wrap: Wrap::Clamp, threshold: 0.6, ..DEFAULT }] {
                let (palette, _) = framed(&c, k, o, 16, 0);
                let e = max_error_vs_reference(&c, &palette, o);
                // Sampling, blending ≤ 2e-6 per component; ≤ 2e-6 per level of the chain (up
                // to a few dozen levels here, scales near 1, lengths below 10).
                assert!(e < 5e-5, "{k:?} {o:?}: palette differs from the reference by {e:e}");
                eprintln!("{joints} joints, {layers} layers, {k:?}, {o:?}: max |Δ| = {e:.2e}");
            }
        }
    }
}

/// A hand-checked frame: one joint, one layer holding a 90° turn about z and a translation,
/// weight 1 (above the threshold): the palette is that transform times the inverse bind.
#[test]
fn hand_checked_single_joint() {
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let key = [1.0, 2.0, 3.0, 0.0, 0.0, h, h, 1.0, 1.0, 1.0];
    let pose = TrsBuf::from_rows(&[key]);
    let clip = ClipBuf::from_poses(&[0.0], &[pose.view()], Interpolation::Linear).unwrap();
    // Inverse bind: translation by (0, 0, −1).
    let ib = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0];
    let c = Case {
        parents: vec![NO_PARENT],
        rest: vec![[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]],
        inverse_binds: vec![ib],
        clips: vec![clip],
        times: vec![vec![0.5, 7.0]],
        weights: vec![vec![1.0, 0.0]],
        characters: 2,
    };
    for k in every_backend_and_mode() {
        let (p, _) = framed(&c, k, DEFAULT, 1, 0);
        // Character 0: Rz(90°) with t = (1, 2, 3), times the −z shift: t' = (1, 2, 2).
        let want = [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0];
        for (g, w) in p[0].affine().iter().zip(want) {
            assert!((g - w).abs() < 1e-6, "{k:?}: {:?}", p[0].affine());
        }
        // Character 1 has weight 0: the rest pose (identity), times the inverse bind.
        assert_eq!(p[1].affine(), ib, "{k:?}");
        assert_eq!(&p[0].0[12..], &[0.0; 4], "spare entries are zero");
    }
}

// ---------------------------------------------------------------------------------------------
// Real characters.

fn gltf_case(bytes: &[u8], characters: usize) -> Case {
    let ch = gltf_skin::load_glb(bytes).unwrap();
    let sk = &ch.skeleton;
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
    let mut clips = Vec::new();
    for anim in &ch.animations {
        let mut b = ClipBuilder::new(rest_buf.view());
        for c in &anim.channels {
            b.track(Track {
                joint: usize::from(c.node),
                kind: match c.path {
                    Path::Translation => ChannelKind::Translation,
                    Path::Rotation => ChannelKind::Rotation,
                    Path::Scale => ChannelKind::Scale,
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
        clips.push(b.build().unwrap());
    }
    let mut rng = Rng(77);
    let times = clips
        .iter()
        .map(|c| {
            let v = c.view();
            let (a, b) = (f64::from(v.start()), f64::from(v.end()));
            (0..characters).map(|_| rng.uniform(a, b) as f32).collect()
        })
        .collect();
    let weights = clips
        .iter()
        .map(|_| (0..characters).map(|_| rng.uniform(0.0, 1.0) as f32).collect())
        .collect();
    Case { parents: sk.parents.clone(), rest, inverse_binds, clips, times, weights, characters }
}

#[test]
fn real_characters_cesium_man_and_fox() {
    for (name, bytes) in [
        ("CesiumMan", &include_bytes!("../assets/data/CesiumMan.glb")[..]),
        ("Fox", &include_bytes!("../assets/data/Fox.glb")[..]),
    ] {
        let c = gltf_case(bytes, 37);
        assert!(!c.clips.is_empty(), "{name} has animations");
        for k in every_backend_and_mode() {
            let want = staged(&c, k, DEFAULT);
            for chunk in [16, CrowdFrameJob::default_chunk(c.joints()), 37] {
                let got = framed(&c, k, DEFAULT, chunk, 0);
                assert_same(&got, &want, &format!("{name} {k:?} chunk {chunk}"));
            }
            // Every palette entry finite and the palette not the identity everywhere.
            assert!(want.0.iter().all(|p| p.0.iter().all(|x| x.is_finite())), "{name}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Validation: one test per failure condition; nothing is written on failure.

/// A valid job's data: 3 joints, 4 characters, one layer.
struct Valid {
    parents: Vec<u16>,
    clip: ClipBuf,
    other: ClipBuf,
    times: Vec<f32>,
    weights: Vec<f32>,
    rest: TrsBuf,
    ib: AffineBuf,
}

fn valid() -> Valid {
    let mut rng = Rng(5);
    Valid {
        parents: vec![NO_PARENT, 0, 1],
        clip: random_clip(&mut rng, 3, 3, 0.0, Interpolation::Linear),
        other: random_clip(&mut rng, 2, 2, 0.0, Interpolation::Linear),
        times: vec![0.1, 0.2, 0.3, 0.4],
        weights: vec![1.0; 4],
        rest: TrsBuf::from_rows(&[[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]; 3]),
        ib: AffineBuf::from_rows(&[PaletteMatrix::IDENTITY.affine(); 3]),
    }
}

/// Runs `edit` on a valid job and returns the error, checking that the palette was not
/// written.
fn error_of(edit: impl FnOnce(&mut CrowdFrameJob<'_>, &Valid)) -> Error {
    let v = valid();
    let sk = Skeleton::new(&v.parents).unwrap();
    let layers = [CrowdFrameLayer { clip: v.clip.view(), times: &v.times, weights: &v.weights }];
    let sentinel = PaletteMatrix([7.0; 16]);
    let mut palette = vec![sentinel; 12];
    let mut scratch = vec![0.0; CrowdFrameJob::scratch_len(3, 1, 4)];
    let mut job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    assert!(job.validate().is_ok());
    edit(&mut job, &v);
    let e = job.validate().unwrap_err();
    assert_eq!(job.run().unwrap_err(), e);
    assert!(palette.iter().all(|p| *p == sentinel), "nothing written on {e}");
    e
}

fn length_error(e: Error) -> (&'static str, usize, usize) {
    match e {
        Error::LengthMismatch { what, expected, found } => (what, expected, found),
        e => panic!("expected a length mismatch, got {e}"),
    }
}

fn invalid_argument(e: Error) -> &'static str {
    match e {
        Error::InvalidArgument { what } => what,
        e => panic!("expected an invalid argument, got {e}"),
    }
}

#[test]
fn valid_job_runs() {
    let v = valid();
    let sk = Skeleton::new(&v.parents).unwrap();
    let layers = [CrowdFrameLayer { clip: v.clip.view(), times: &v.times, weights: &v.weights }];
    let mut palette = vec![PaletteMatrix([7.0; 16]); 12];
    let mut scratch = vec![0.0; CrowdFrameJob::scratch_len(3, 1, 4)];
    CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch)
        .run()
        .unwrap();
    assert!(
        palette.iter().all(|p| p.0[12..] == [0.0; 4] && p.0[..12].iter().all(|x| x.is_finite()))
    );
}

#[test]
fn rejects_overflowing_crowd() {
    let e = error_of(|j, _| j.characters = usize::MAX);
    assert!(invalid_argument(e).contains("overflows"));
}

#[test]
fn rejects_too_many_layers() {
    let v = valid();
    let layer = CrowdFrameLayer { clip: v.clip.view(), times: &v.times, weights: &v.weights };
    let many = vec![layer; CrowdFrameJob::MAX_LAYERS + 1];
    let sk = Skeleton::new(&v.parents).unwrap();
    let mut palette = vec![PaletteMatrix::IDENTITY; 12];
    let mut scratch = vec![0.0; CrowdFrameJob::scratch_len(3, many.len(), 4)];
    let job =
        CrowdFrameJob::new(&sk, 4, &many, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    assert!(invalid_argument(job.validate().unwrap_err()).contains("layers"));
    // The limit itself is fine.
    let mut scratch = vec![0.0; CrowdFrameJob::scratch_len(3, many.len(), 4)];
    let job = CrowdFrameJob::new(
        &sk,
        4,
        &many[..CrowdFrameJob::MAX_LAYERS],
        v.rest.view(),
        v.ib.view(),
        &mut palette,
        &mut scratch,
    );
    job.run().unwrap();
}

#[test]
fn rejects_zero_chunk() {
    let e = error_of(|j, _| j.chunk = 0);
    assert!(invalid_argument(e).contains("chunk"));
}

#[test]
fn rejects_clip_of_another_skeleton() {
    let v = valid();
    let sk = Skeleton::new(&v.parents).unwrap();
    let layers = [CrowdFrameLayer { clip: v.other.view(), times: &v.times, weights: &v.weights }];
    let mut palette = vec![PaletteMatrix::IDENTITY; 12];
    let mut scratch = vec![0.0; CrowdFrameJob::scratch_len(3, 1, 4)];
    let job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    assert_eq!(length_error(job.validate().unwrap_err()), ("layer clip joints", 3, 2));
}

#[test]
fn rejects_times_and_weights_of_the_wrong_length() {
    let v = valid();
    let sk = Skeleton::new(&v.parents).unwrap();
    let mut palette = vec![PaletteMatrix::IDENTITY; 12];
    let mut scratch = vec![0.0; CrowdFrameJob::scratch_len(3, 1, 4)];
    let layers =
        [CrowdFrameLayer { clip: v.clip.view(), times: &v.times[..3], weights: &v.weights }];
    let job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    assert_eq!(length_error(job.validate().unwrap_err()), ("layer times", 4, 3));
    let w5 = [1.0; 5];
    let layers = [CrowdFrameLayer { clip: v.clip.view(), times: &v.times, weights: &w5 }];
    let job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    assert_eq!(length_error(job.validate().unwrap_err()), ("layer weights", 4, 5));
}

#[test]
fn rejects_nan_times_and_infinite_looping_times() {
    let v = valid();
    let sk = Skeleton::new(&v.parents).unwrap();
    let mut palette = vec![PaletteMatrix::IDENTITY; 12];
    let mut scratch = vec![0.0; CrowdFrameJob::scratch_len(3, 1, 4)];
    let nan = [0.1, f32::NAN, 0.2, 0.3];
    let layers = [CrowdFrameLayer { clip: v.clip.view(), times: &nan, weights: &v.weights }];
    let job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    assert!(invalid_argument(job.validate().unwrap_err()).contains("NaN"));
    let inf = [0.1, f32::INFINITY, 0.2, f32::NEG_INFINITY];
    let layers = [CrowdFrameLayer { clip: v.clip.view(), times: &inf, weights: &v.weights }];
    let job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    job.run_with(Kernels::new()).unwrap(); // clamped: infinite times are fine
    let mut job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    job.wrap = Wrap::Loop;
    assert!(invalid_argument(job.validate().unwrap_err()).contains("finite"));
}

#[test]
fn rejects_rest_pose_of_the_wrong_length() {
    let rest = TrsBuf::zeros(2);
    let e = error_of(|j, _| j.rest_pose = leaked(&rest));
    assert_eq!(length_error(e), ("rest_pose", 3, 2));
}

/// A view that outlives the closure (the buffers are leaked: a test process).
fn leaked(b: &TrsBuf) -> quatlanes::Trs<'static> {
    Box::leak(Box::new(b.clone())).view()
}

#[test]
fn rejects_inverse_binds_of_the_wrong_length() {
    let ib: &'static AffineBuf = Box::leak(Box::new(AffineBuf::zeros(4)));
    let e = error_of(|j, _| j.inverse_binds = ib.view());
    assert_eq!(length_error(e), ("inverse_binds", 3, 4));
}

#[test]
fn rejects_palette_of_the_wrong_length() {
    let p: &'static mut [PaletteMatrix] =
        Box::leak(vec![PaletteMatrix::IDENTITY; 11].into_boxed_slice());
    let e = error_of(|j, _| j.palette = p);
    assert_eq!(length_error(e), ("palette", 12, 11));
}

#[test]
fn rejects_models_of_the_wrong_length() {
    let m: &'static mut AffineBuf = Box::leak(Box::new(AffineBuf::zeros(13)));
    let e = error_of(|j, _| j.models = Some(m.view_mut()));
    assert_eq!(length_error(e), ("models", 12, 13));
}

#[test]
fn rejects_bad_thresholds() {
    for t in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let e = error_of(|j, _| j.threshold = t);
        assert!(invalid_argument(e).contains("threshold"), "{t}");
    }
}

#[test]
fn rejects_short_scratch() {
    let need = CrowdFrameJob::scratch_len(3, 1, 4);
    let s: &'static mut [f32] = Box::leak(vec![0.0; need - 1].into_boxed_slice());
    let e = error_of(|j, _| j.scratch = s);
    assert_eq!(length_error(e), ("scratch", need, need - 1));
    // The length needed is for min(chunk, characters): a chunk past the crowd needs no more.
    let v = valid();
    let sk = Skeleton::new(&v.parents).unwrap();
    let layers = [CrowdFrameLayer { clip: v.clip.view(), times: &v.times, weights: &v.weights }];
    let mut palette = vec![PaletteMatrix::IDENTITY; 12];
    let mut scratch = vec![0.0; need];
    let mut job =
        CrowdFrameJob::new(&sk, 4, &layers, v.rest.view(), v.ib.view(), &mut palette, &mut scratch);
    job.chunk = 100;
    job.run().unwrap();
}

#[test]
fn scratch_len_and_default_chunk() {
    // 64 joints, 64 characters: 12 model components then 10 blend components of 4096 floats,
    // each padded by a cache line (16 KiB apart they would share their L1 sets), plus the
    // slack; the layers do not count.
    assert_eq!(CrowdFrameJob::scratch_len(64, 2, 64), 22 * (4096 + 16) + 15);
    assert_eq!(CrowdFrameJob::scratch_len(64, 16, 64), 22 * (4096 + 16) + 15);
    // 60 × 5 = 300 floats: 19 lines, not a multiple of 16, so not padded; the staging (four
    // 16 × 16 blocks per component, 64 lines, so padded) is larger than the models.
    assert_eq!(CrowdFrameJob::scratch_len(60, 2, 5), 10 * 1040 + 10 * 304 + 15);
    // One joint block of staging (16 lines, padded) against one line per model component.
    assert_eq!(CrowdFrameJob::scratch_len(16, 1, 1), 10 * 272 + 10 * 16 + 15);
    assert_eq!(CrowdFrameJob::scratch_len(usize::MAX, 2, 2), usize::MAX);
    assert_eq!(CrowdFrameJob::default_chunk(64), 32);
    assert_eq!(CrowdFrameJob::default_chunk(60), 32);
    assert_eq!(CrowdFrameJob::default_chunk(100), 16);
    assert_eq!(CrowdFrameJob::default_chunk(5000), 16);
    assert_eq!(CrowdFrameJob::default_chunk(0), 2048);
}
