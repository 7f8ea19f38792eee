//! Small tests of every path that runs under `unsafe` (src/lanes/: full and partial chunks,
//! zero-padded loads, masked stores, gathers, the skinning blends), sized so that miri can
//! interpret them in seconds (`.ci/miri`); natively they take milliseconds.
//!
//! Every batch is an exactly sized `Vec`, so a load or store one element past the end is
//! undefined behaviour that miri reports, and every output starts as a sentinel, so an
//! element left unwritten shows. The lengths (see [`LENGTHS`]) give every partial chunk of
//! the 4- and 8-lane backends (the ones miri can run), a full chunk followed by a tail, and
//! two full 8-lane chunks. Each test also asserts that the deterministic mode of every
//! backend gives the scalar backend's bits. The fast mode (the same loads and stores, other
//! arithmetic) runs on the [`FAST_LENGTHS`] only, to keep miri's time down.

use crate::common;

use common::catalogue::{EULER_KERNELS, entries, euler_run};
use common::soa::{Rng, canonical_bits, every_backend, every_backend_and_mode};
use quatlanes::skeleton::{
    ClipBuf, CrowdLocalToModelJob, CrowdSamplingJob, DqsJob, DualQuatPaletteJob, Interpolation,
    LbsJob, LocalToModelJob, NO_PARENT, PaletteDualQuat, PaletteMatrix, Skeleton,
    SkinningPaletteJob, Strided, StridedMut,
};
use quatlanes::{
    AffinesMut, Backend, EulerOrder, Kernels, Mode, QuatBuf, Quats, QuatsMut, Trs, TrsMut, Vec3Buf,
    Vec3s, Vec3sMut,
};

/// Empty, every remainder 1..7 (a partial chunk alone), 4 + 7 and 8 + 3 (full chunks then a
/// tail), two full 8-lane chunks.
const LENGTHS: [usize; 11] = [0, 1, 2, 3, 4, 5, 6, 7, 11, 16, 17];
/// The lengths the fast mode runs on.
const FAST_LENGTHS: [usize; 2] = [7, 11];

/// The handles to compare with the scalar backend for a batch of `n`: every other backend
/// deterministic, and every backend fast for the [`FAST_LENGTHS`], each only up to two of its
/// chunks and one more lane (4-lane SSE2 up to 9: every tail alone and after a full chunk;
/// longer batches add no access pattern it has not run, and cost miri minutes).
fn handles(n: usize) -> Vec<Kernels> {
    every_backend_and_mode()
        .into_iter()
        .filter(|k| {
            if n > 2 * k.backend().lanes().max(4) + 1 {
                false
            } else if k.precision() == Mode::Fast {
                FAST_LENGTHS.contains(&n)
            } else {
                k.backend() != Backend::Scalar
            }
        })
        .collect()
}

/// A bit pattern no kernel produces (a signalling NaN), written into outputs beforehand.
const SENTINEL: u32 = 0x7f80_dead;

fn sentinel(n: usize) -> Vec<f32> {
    vec![f32::from_bits(SENTINEL); n]
}

fn scalar() -> Kernels {
    Kernels::with_backend(Backend::Scalar).unwrap()
}

/// Mostly ordinary values in [−2, 2], with NaN, ±∞, ±0, a denormal and a huge value mixed in.
fn stream(rng: &mut Rng, n: usize) -> Vec<f32> {
    (0..n)
        .map(|_| match rng.next_u64() % 16 {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => -0.0,
            3 => 1e-40,
            4 => -3e30,
            _ => rng.uniform(-2.0, 2.0) as f32,
        })
        .collect()
}

fn written(out: &[Vec<f32>], what: &str) {
    for (c, o) in out.iter().enumerate() {
        assert!(!o.iter().any(|x| x.to_bits() == SENTINEL), "{what}: output {c} not written");
    }
}

fn same_bits(a: &[Vec<f32>], b: &[Vec<f32>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (c, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.len(), y.len(), "{what}");
        for (e, (x, y)) in x.iter().zip(y).enumerate() {
            assert_eq!(canonical_bits(*x), canonical_bits(*y), "{what}: output {c}, element {e}");
        }
    }
}

#[test]
fn every_kernel_on_every_backend_and_tail() {
    let mut rng = Rng(5);
    let all = entries();
    // One convention: the order only permutes the axes, the loads and stores are the same.
    let orders = [EulerOrder::ALL[23]];
    for n in LENGTHS {
        let inputs: Vec<Vec<f32>> = (0..19).map(|_| stream(&mut rng, n)).collect();
        let s: Vec<&[f32]> = inputs.iter().map(|v| v.as_slice()).collect();
        type Call<'a> = Box<dyn Fn(Kernels, &mut [Vec<f32>]) + 'a>;
        let mut calls: Vec<(String, usize, Call<'_>)> = vec![];
        for e in &all {
            let s = s.clone();
            calls.push((
                e.name.to_string(),
                e.outputs,
                Box::new(move |k, o| (e.run)(k, &s[..e.inputs], o).unwrap()),
            ));
        }
        for order in orders {
            for (w, &(name, i, o)) in EULER_KERNELS.iter().enumerate() {
                let s = s.clone();
                let run =
                    move |k, out: &mut [Vec<f32>]| euler_run(w, order, k, &s[..i], out).unwrap();
                calls.push((format!("{name} {order}"), o, Box::new(run)));
            }
        }
        for (name, outputs, run) in &calls {
            let mut want = vec![sentinel(n); *outputs];
            run(scalar(), &mut want);
            written(&want, name);
            for k in handles(n) {
                let mut got = vec![sentinel(n); *outputs];
                run(k, &mut got);
                written(&got, &format!("{name} on {k:?}, n = {n}"));
                if k.precision() == Mode::Deterministic {
                    same_bits(&got, &want, &format!("{name} on {k:?}, n = {n}"));
                }
            }
        }
    }
}

#[test]
fn uniform_and_broadcast_variants_on_every_tail() {
    let mut rng = Rng(6);
    for n in LENGTHS {
        let s: Vec<Vec<f32>> = (0..8).map(|_| stream(&mut rng, n)).collect();
        let p: Vec<Vec<f32>> = (0..3).map(|_| stream(&mut rng, n)).collect();
        let m: [f32; 12] = core::array::from_fn(|i| 0.25 * i as f32 - 1.0);
        let mut want = None;
        for k in every_backend() {
            let a = Quats::new(&s[0], &s[1], &s[2], &s[3]).unwrap();
            let b = Quats::new(&s[4], &s[5], &s[6], &s[7]).unwrap();
            let mut q = vec![sentinel(n); 4];
            let [x, y, z, w] = &mut q[..] else { unreachable!() };
            k.quat_slerp_uniform(a, b, 0.3, QuatsMut::new(x, y, z, w).unwrap()).unwrap();
            let mut v = vec![sentinel(n); 3];
            let [x, y, z] = &mut v[..] else { unreachable!() };
            let pv = Vec3s::new(&p[0], &p[1], &p[2]).unwrap();
            k.transform_points_broadcast(&m, pv, Vec3sMut::new(x, y, z).unwrap()).unwrap();
            written(&q, "slerp_uniform");
            written(&v, "transform_points_broadcast");
            match &want {
                None => want = Some((q, v)),
                Some((wq, wv)) => {
                    same_bits(&q, wq, &format!("slerp_uniform on {k:?}"));
                    same_bits(&v, wv, &format!("transform_points_broadcast on {k:?}"));
                }
            }
        }
    }
}

#[test]
fn owned_containers_feed_the_kernels() {
    // Padded, 64-byte aligned storage: the views stop at the length, the padding is not read
    // as data and the kernels write only the view.
    for n in [0usize, 1, 3, 16, 17] {
        let rows: Vec<[f32; 4]> = (0..n).map(|i| [0.0, 0.0, (i as f32).sin(), 1.0]).collect();
        let a = QuatBuf::from_rows(&rows);
        let v = Vec3Buf::zeros(n);
        for k in every_backend_and_mode() {
            let mut out = QuatBuf::zeros(n);
            k.quat_normalize(a.view(), out.view_mut()).unwrap();
            let mut r = Vec3Buf::zeros(n);
            k.rotate_vec3(a.view(), v.view(), r.view_mut()).unwrap();
            for i in 0..n {
                let q = out.row(i).unwrap();
                assert!((q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0).abs() < 1e-6);
            }
            assert_eq!(out.row(n), None);
        }
    }
}

/// A skeleton of `n` joints: a chain with a branch every third joint, and a second root.
fn parents(n: usize) -> Vec<u16> {
    (0..n)
        .map(|j| match j {
            0 => NO_PARENT,
            5 => NO_PARENT,
            _ if j % 3 == 0 => (j - 2) as u16,
            _ => (j - 1) as u16,
        })
        .collect()
}

fn pose(rng: &mut Rng, n: usize) -> Vec<Vec<f32>> {
    let mut p: Vec<Vec<f32>> = (0..10).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        let q = rng.unit_quat();
        let row = [
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            q[0],
            q[1],
            q[2],
            q[3],
            rng.uniform(0.5, 1.5),
            rng.uniform(0.5, 1.5),
            rng.uniform(0.5, 1.5),
        ];
        for (c, x) in p.iter_mut().zip(row) {
            c.push(x as f32);
        }
    }
    p
}

fn trs(p: &[Vec<f32>]) -> Trs<'_> {
    Trs::new(&p[0], &p[1], &p[2], &p[3], &p[4], &p[5], &p[6], &p[7], &p[8], &p[9]).unwrap()
}

fn affines_mut(m: &mut [Vec<f32>]) -> AffinesMut<'_> {
    let [a, b, c, d, e, f, g, h, i, j, k, l] = m else { unreachable!() };
    AffinesMut::new(a, b, c, d, e, f, g, h, i, j, k, l).unwrap()
}

#[test]
fn local_to_model_whole_sub_range_and_crowd() {
    let mut rng = Rng(7);
    for n in LENGTHS {
        let parents = parents(n);
        let sk = Skeleton::new(&parents).unwrap();
        let p = pose(&mut rng, n);
        let run = |k: Kernels| {
            let mut m = vec![sentinel(n); 12];
            LocalToModelJob::new(&sk, trs(&p), affines_mut(&mut m)).run_with(k).unwrap();
            m
        };
        let want = run(scalar());
        written(&want, "local-to-model");
        for k in handles(n) {
            let got = run(k);
            written(&got, &format!("local-to-model on {k:?}"));
            if k.precision() == Mode::Deterministic {
                same_bits(&got, &want, &format!("local-to-model on {k:?}, n = {n}"));
            }
            // A sub-range writes only its joints.
            let (from, to) = (n / 3, n - n / 4);
            let mut m = want.clone();
            for c in &mut m {
                for x in &mut c[from..to] {
                    *x = f32::from_bits(SENTINEL);
                }
            }
            let mut job = LocalToModelJob::new(&sk, trs(&p), affines_mut(&mut m));
            (job.from, job.to) = (from, to);
            job.run_with(k).unwrap();
            written(&m, "sub-range");
            // A crowd of three characters, joint-major.
            let c = 3;
            let crowd: Vec<Vec<f32>> =
                p.iter().map(|s| s.iter().flat_map(|x| [*x; 3]).collect()).collect();
            let mut m = vec![sentinel(n * c); 12];
            CrowdLocalToModelJob {
                skeleton: &sk,
                characters: c,
                locals: trs(&crowd),
                models: affines_mut(&mut m),
            }
            .run_with(k)
            .unwrap();
            written(&m, &format!("crowd on {k:?}"));
        }
    }
}

fn view(m: &[Vec<f32>]) -> quatlanes::Affines<'_> {
    let [a, b, c, d, e, f, g, h, i, j, k, l] = m else { unreachable!() };
    quatlanes::Affines::new(a, b, c, d, e, f, g, h, i, j, k, l).unwrap()
}

fn palette(rng: &mut Rng, p: usize) -> Vec<PaletteMatrix> {
    (0..p)
        .map(|_| {
            let q = rng.unit_quat();
            let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
            let r = [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y + w * z),
                2.0 * (x * z - w * y),
                2.0 * (x * y - w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z + w * x),
                2.0 * (x * z + w * y),
                2.0 * (y * z - w * x),
                1.0 - 2.0 * (x * x + y * y),
            ];
            let mut a = [0f32; 12];
            for (d, s) in a.iter_mut().zip(r) {
                *d = s as f32;
            }
            for d in &mut a[9..] {
                *d = rng.uniform(-3.0, 3.0) as f32;
            }
            PaletteMatrix::from_affine(a)
        })
        .collect()
}

fn skin<const K: usize>(rng: &mut Rng, dqs: bool) {
    let p = 5;
    let matrices = palette(rng, p);
    let mut duals = vec![PaletteDualQuat([0.0; 8]); p];
    DualQuatPaletteJob { palette: &matrices, dual_quats: &mut duals }.run_with(scalar()).unwrap();
    for n in LENGTHS {
        let joints: [Vec<u16>; K] =
            core::array::from_fn(|_| (0..n).map(|_| (rng.next_u64() % p as u64) as u16).collect());
        let weights: [Vec<f32>; K] =
            core::array::from_fn(|_| (0..n).map(|_| rng.uniform(0.0, 1.0) as f32).collect());
        let pos: Vec<Vec<f32>> = (0..3).map(|_| stream(rng, n)).collect();
        let nrm: Vec<Vec<f32>> = (0..3).map(|_| stream(rng, n)).collect();
        // The same vertices interleaved (position at 0, normal at 3, stride 7).
        let mut aos = vec![0f32; n * 7];
        for v in 0..n {
            for c in 0..3 {
                aos[v * 7 + c] = pos[c][v];
                aos[v * 7 + 3 + c] = nrm[c][v];
            }
        }
        let j: [&[u16]; K] = core::array::from_fn(|s| joints[s].as_slice());
        let w: [&[f32]; K] = core::array::from_fn(|s| weights[s].as_slice());
        let run = |k: Kernels, dqs: bool, strided: bool| -> Vec<Vec<f32>> {
            let mut out = vec![sentinel(n); 6];
            let mut dst = vec![f32::from_bits(SENTINEL); n * 7];
            let pv = Vec3s::new(&pos[0], &pos[1], &pos[2]).unwrap();
            let nv = Vec3s::new(&nrm[0], &nrm[1], &nrm[2]).unwrap();
            let (op, on) = out.split_at_mut(3);
            let [a, b, c] = op else { unreachable!() };
            let [d, e, f] = on else { unreachable!() };
            let (op, on) = (Vec3sMut::new(a, b, c).unwrap(), Vec3sMut::new(d, e, f).unwrap());
            if strided {
                let sp = Strided::new(&aos, 0, 7, n).unwrap();
                let sn = Strided::new(&aos, 3, 7, n).unwrap();
                let [dp, dn] = StridedMut::interleaved(&mut dst, 7, n, [0, 3]).unwrap();
                if dqs {
                    DqsJob::new(&duals, j, w, sp, dp).with_normals(sn, dn).run_with(k).unwrap();
                } else {
                    LbsJob::new(&matrices, j, w, sp, dp).with_normals(sn, dn).run_with(k).unwrap();
                }
                return (0..6).map(|c| (0..n).map(|v| dst[v * 7 + c]).collect()).collect();
            }
            if dqs {
                DqsJob::new(&duals, j, w, pv, op).with_normals(nv, on).run_with(k).unwrap();
            } else {
                LbsJob::new(&matrices, j, w, pv, op).with_normals(nv, on).run_with(k).unwrap();
            }
            out
        };
        let want = run(scalar(), dqs, false);
        written(&want, "skinning");
        for k in handles(n).into_iter().chain([scalar()]) {
            for strided in [false, true] {
                // The scalar backend only for the strided streams (its SoA run is `want`).
                if k == scalar() && !strided {
                    continue;
                }
                let got = run(k, dqs, strided);
                let what = format!("K = {K}, dqs {dqs}, strided {strided} on {k:?}, n = {n}");
                written(&got, &what);
                if k.precision() == Mode::Deterministic {
                    same_bits(&got, &want, &what);
                }
            }
        }
    }
}

// LBS and DQS apart: `.ci/miri`'s AVX-512 build runs only LBS (miri lacks the mask compares
// that DQS's sign alignment uses on that backend).
#[test]
fn lbs_jobs_on_every_backend_and_tail() {
    let mut rng = Rng(8);
    // One odd influence count and the common four (each count is its own instantiation).
    skin::<3>(&mut rng, false);
    skin::<4>(&mut rng, false);
}

#[test]
fn dqs_jobs_on_every_backend_and_tail() {
    let mut rng = Rng(9);
    skin::<3>(&mut rng, true);
    skin::<4>(&mut rng, true);
}

#[test]
fn palette_jobs_on_every_backend() {
    let mut rng = Rng(9);
    for p in 0..=9 {
        let affines = |rng: &mut Rng| -> Vec<Vec<f32>> {
            let m = palette(rng, p);
            (0..12).map(|c| m.iter().map(|r| r.affine()[c]).collect()).collect()
        };
        let (models, inverse) = (affines(&mut rng), affines(&mut rng));
        let mut want = None;
        for k in every_backend() {
            let mut out = vec![PaletteMatrix::from_affine([f32::NAN; 12]); p];
            let mut normals = vec![PaletteMatrix::from_affine([f32::NAN; 12]); p];
            let mut duals = vec![PaletteDualQuat([f32::NAN; 8]); p];
            SkinningPaletteJob::new(view(&models), view(&inverse), &mut out)
                .with_normal_palette(&mut normals)
                .run_with(k)
                .unwrap();
            DualQuatPaletteJob { palette: &out, dual_quats: &mut duals }.run_with(k).unwrap();
            let bits: Vec<u32> = out
                .iter()
                .chain(&normals)
                .flat_map(|m| m.affine())
                .chain(duals.iter().flat_map(|d| d.0))
                .map(canonical_bits)
                .collect();
            match &want {
                None => want = Some(bits),
                Some(w) => assert_eq!(&bits, w, "palettes on {k:?}, {p} entries"),
            }
        }
    }
}

/// The crowd sampling job, whose tile goes through `transpose_block` (in registers on SSE2,
/// AVX2 and AVX-512) and whose LINEAR clip takes the `Rows` loads: 11 joints (a full 8-lane chunk and a tail) × 9 characters (a full chunk of
/// characters and one more), every backend and mode against the scalar backend's bits.
#[test]
fn crowd_sampling_on_every_backend_and_tail() {
    let mut rng = Rng(9);
    let (joints, chars) = (11, 9);
    let keys = [pose(&mut rng, joints), pose(&mut rng, joints)];
    let clip =
        ClipBuf::from_poses(&[0.0, 1.0], &[trs(&keys[0]), trs(&keys[1])], Interpolation::Linear)
            .unwrap();
    let times: Vec<f32> = (0..chars).map(|c| c as f32 / 8.0).collect();
    let run = |k: Kernels| {
        let mut out: Vec<Vec<f32>> = (0..10).map(|_| sentinel(joints * chars)).collect();
        let [a, b, c, d, e, f, g, h, i, j] = &mut out[..] else { unreachable!() };
        let view = TrsMut::new(a, b, c, d, e, f, g, h, i, j).unwrap();
        CrowdSamplingJob::new(clip.view(), &times, view).run_with(k).unwrap();
        out
    };
    let want = run(scalar());
    written(&want, "crowd sampling");
    for k in every_backend_and_mode() {
        let got = run(k);
        written(&got, &format!("crowd sampling on {k:?}"));
        if k.precision() == Mode::Deterministic {
            same_bits(&got, &want, &format!("crowd sampling on {k:?}"));
        }
    }
}
