//! Skinning jobs (`LbsJob`, `DqsJob` with 1, 2, 3, 4 or 8 influences, `DualQuatPaletteJob`)
//! on arbitrary joint indices, weights, palettes and counts, every backend and mode.
//!
//! - Joint indices: `validate()` (and `run_with`) accepts exactly the batches whose indices
//!   are all below the palette length, and otherwise names the first bad vertex, then slot;
//!   nothing is written on an error.
//! - Bounded inputs (rigid or scaled palettes, positions in ±2, unit normals; LBS weights any
//!   values in [−1, 2], not summing to 1; DQS weights convex): LBS within its documented
//!   bound `1e-6·Σₖ|wₖ|·(‖Aₖ‖·|p|₁ + |tₖ|)` of `reference::skin_lbs` (normals with a normal
//!   palette, and without one on rigid palettes; tangents), DQS within
//!   `2e-6·(|p| + |t|max)` per position and `2e-6` per unit normal component of
//!   `reference::skin_dqs` (for K > 4, the same formula extended to K slots in `f64`), the
//!   dual-quaternion palette within 1e-6 (real) and `1e-6·(1 + |t|)` (dual) of
//!   `reference::dual_quat_palette`; a zero-weight slot's joint changes nothing.
//! - Any inputs (hostile floats): no panic, the deterministic mode bit-identical to the scalar
//!   backend, NaN weights or positions give NaN positions for their vertex, and so does a NaN
//!   entry in a palette record the vertex names (every position component for DQS, at least
//!   one for LBS, whose blended matrix entries each reach one component).
//! - DQS tangents are rotated exactly as normals are (`t' = r t r*`): the same bits.
//! - Strided (interleaved AoS) streams give the same bits as SoA ones.
#![no_main]

use arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use quatlanes::reference::{self, DualQuat, Influences, Mat4, Quat, Vec3};
use quatlanes::skeleton::{
    DqsJob, DualQuatPaletteJob, LbsJob, PaletteDualQuat, PaletteMatrix, Strided, StridedMut,
};
use quatlanes::{Error, Kernels, Mode, Vec3s, Vec3sMut};
use quatlanes_fuzz::*;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let _ = match u.arbitrary::<u8>().unwrap_or(0) % 5 {
        0 => case::<1>(&mut u),
        1 => case::<2>(&mut u),
        2 => case::<3>(&mut u),
        3 => case::<4>(&mut u),
        _ => case::<8>(&mut u),
    };
});

const MAX_PALETTE: usize = 24;
const MAX_VERTICES: usize = 50;

/// Everything one run needs, as owned `f32` data.
struct Input<const K: usize> {
    matrices: Vec<PaletteMatrix>,
    normal_matrices: Vec<PaletteMatrix>,
    dual_quats: Vec<PaletteDualQuat>,
    joints: [Vec<u16>; K],
    lbs_weights: [Vec<f32>; K],
    dqs_weights: [Vec<f32>; K],
    positions: [Vec<f32>; 3],
    normals: [Vec<f32>; 3],
    rigid: bool,
}

fn case<const K: usize>(u: &mut Unstructured<'_>) -> Result<()> {
    let bounded = u.arbitrary::<u8>()? % 4 != 0;
    let input = if bounded { bounded_input::<K>(u)? } else { hostile_input::<K>(u)? };
    let p = input.matrices.len();
    let n = input.positions[0].len();
    let expected = first_bad(p, &input.joints);
    let handles = all_handles();

    let reference = if bounded && expected.is_none() { Some(want(&input)) } else { None };
    let mut scalar_out: Option<[Vec<Vec<f32>>; 2]> = None;
    for k in &handles {
        let lbs = run_lbs(*k, &input, true, false);
        let dqs = run_dqs(*k, &input, false);
        match expected {
            Some(e) => {
                for (name, r) in [("LBS", &lbs), ("DQS", &dqs)] {
                    assert_eq!(
                        r.as_ref().err(),
                        Some(&e),
                        "{name} on {k:?}: joints {:?} with {p} palette entries",
                        input.joints
                    );
                }
                continue;
            }
            None => {
                let (lbs, dqs) = (lbs.expect("valid joints"), dqs.expect("valid joints"));
                // Strided streams give the same bits.
                let lbs_strided = run_lbs(*k, &input, true, true).expect("valid joints");
                let dqs_strided = run_dqs(*k, &input, true).expect("valid joints");
                same_bits(&lbs, &lbs_strided, &format!("LBS strided on {k:?}"));
                same_bits(&dqs, &dqs_strided, &format!("DQS strided on {k:?}"));
                if k.precision() == Mode::Deterministic {
                    match &scalar_out {
                        None => scalar_out = Some([lbs.clone(), dqs.clone()]),
                        Some([l, d]) => {
                            same_bits(&lbs, l, &format!("LBS on {k:?} against scalar"));
                            same_bits(&dqs, d, &format!("DQS on {k:?} against scalar"));
                        }
                    }
                }
                for v in 0..n {
                    let named = |f: &dyn Fn(usize) -> bool| {
                        input.joints.iter().any(|j| f(usize::from(j[v])))
                    };
                    if named(&|j| input.matrices[j].affine().iter().any(|x| x.is_nan())) {
                        assert!(
                            (0..3).any(|c| lbs[c][v].is_nan()),
                            "LBS on {k:?}: NaN palette entry, vertex {v} not NaN"
                        );
                    }
                    if named(&|j| input.dual_quats[j].0.iter().any(|x| x.is_nan())) {
                        assert!(
                            (0..3).all(|c| dqs[c][v].is_nan()),
                            "DQS on {k:?}: NaN palette entry, vertex {v} not NaN"
                        );
                    }
                    let nan_in = input.positions.iter().any(|c| c[v].is_nan());
                    if nan_in || input.lbs_weights.iter().any(|w| w[v].is_nan()) {
                        assert!(
                            (0..3).all(|c| lbs[c][v].is_nan()),
                            "LBS on {k:?}: NaN in, vertex {v} not NaN"
                        );
                    }
                    if nan_in || input.dqs_weights.iter().any(|w| w[v].is_nan()) {
                        assert!(
                            (0..3).all(|c| dqs[c][v].is_nan()),
                            "DQS on {k:?}: NaN in, vertex {v} not NaN"
                        );
                    }
                }
                if let Some(want) = &reference {
                    check_lbs(&input, want, &lbs, &format!("LBS on {k:?}"));
                    check_dqs(&input, want, &dqs, &format!("DQS on {k:?}"));
                    if input.rigid {
                        let plain = run_lbs(*k, &input, false, false).expect("valid joints");
                        check_lbs_rigid_normals(
                            &input,
                            want,
                            &plain,
                            &format!("LBS without a normal palette on {k:?}"),
                        );
                    }
                    zero_weight_slots(*k, &input, &lbs, &dqs);
                    check_dq_palette(*k, &input);
                }
            }
        }
    }
    Ok(())
}

/// The error validation must report: the first vertex, then slot, with a bad index.
fn first_bad<const K: usize>(palette: usize, joints: &[Vec<u16>; K]) -> Option<Error> {
    let n = joints[0].len();
    for vertex in 0..n {
        for (influence, j) in joints.iter().enumerate() {
            if usize::from(j[vertex]) >= palette {
                return Some(Error::JointIndexOutOfRange {
                    vertex,
                    influence,
                    joint: usize::from(j[vertex]),
                });
            }
        }
    }
    None
}

fn joints<const K: usize>(u: &mut Unstructured<'_>, p: usize, n: usize) -> Result<[Vec<u16>; K]> {
    let wild = u.int_in_range(0u8..=3)?;
    let mut out: [Vec<u16>; K] = core::array::from_fn(|_| Vec::with_capacity(n));
    for _ in 0..n {
        for slot in &mut out {
            let tag: u8 = u.arbitrary()?;
            slot.push(match (wild, tag % 64) {
                (1, 0) | (2, 0..=3) => u.arbitrary::<u16>()? % (p as u16 + 2),
                (3, 0) => u.arbitrary()?,
                _ if p == 0 => 0,
                _ => u.int_in_range(0..=p - 1)? as u16,
            });
        }
    }
    Ok(out)
}

fn record(m: &Mat4<f64>) -> PaletteMatrix {
    let c = m.to_cols();
    PaletteMatrix::from_affine(
        [
            c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0], c[2][1], c[2][2],
            c[3][0], c[3][1], c[3][2],
        ]
        .map(|x| x as f32),
    )
}

fn mat_of(r: &PaletteMatrix) -> Mat4<f64> {
    let a = r.affine().map(f64::from);
    Mat4::from_cols([
        [a[0], a[1], a[2], 0.0],
        [a[3], a[4], a[5], 0.0],
        [a[6], a[7], a[8], 0.0],
        [a[9], a[10], a[11], 1.0],
    ])
}

fn dq_of(r: &PaletteDualQuat) -> DualQuat<f64> {
    DualQuat::new(
        Quat::from_xyzw(r.real().map(f64::from)),
        Quat::from_xyzw(r.dual().map(f64::from)),
    )
}

fn bounded_input<const K: usize>(u: &mut Unstructured<'_>) -> Result<Input<K>> {
    let p = u.int_in_range(0..=MAX_PALETTE)?;
    let n = u.int_in_range(0..=MAX_VERTICES)?;
    let rigid = u.arbitrary::<bool>()?;
    let (mut matrices, mut normal_matrices, mut dual_quats) = (vec![], vec![], vec![]);
    for _ in 0..p {
        let q = unit_quat(u)?;
        let t = [0; 3].map(|_| in_range(u, -10.0, 10.0).unwrap_or(0.0));
        let s = if rigid {
            [1.0; 3]
        } else {
            [0; 3].map(|_| {
                let s = in_range(u, 0.3, 3.0).unwrap_or(1.0);
                if u.arbitrary::<u8>().unwrap_or(1) % 5 == 0 { -s } else { s }
            })
        };
        let m = reference::trs_to_affine(
            Vec3::new(t[0], t[1], t[2]),
            Quat::from_xyzw(q),
            Vec3::new(s[0], s[1], s[2]),
        );
        let rec = record(&m);
        // The normal matrix of the record as the caller holds it, rounded.
        let nm = reference::normal_matrix(&reference::affine_linear(&mat_of(&rec)));
        normal_matrices.push(record(&reference::affine_from_linear_translation(nm, Vec3::zero())));
        matrices.push(rec);
        let dq =
            DualQuat::from_rotation_translation(Quat::from_xyzw(q), Vec3::new(t[0], t[1], t[2]));
        dual_quats.push(PaletteDualQuat::new(
            dq.real.to_xyzw().map(|x| x as f32),
            dq.dual.to_xyzw().map(|x| x as f32),
        ));
    }
    let joints = joints::<K>(u, p, n)?;
    let mut lbs_weights: [Vec<f32>; K] = core::array::from_fn(|_| Vec::with_capacity(n));
    let mut dqs_weights: [Vec<f32>; K] = core::array::from_fn(|_| Vec::with_capacity(n));
    for _ in 0..n {
        let mut convex = [0f64; K];
        for (k, c) in convex.iter_mut().enumerate() {
            *c = if k > 0 && u.arbitrary::<u8>()? % 3 == 0 { 0.0 } else { unit_interval(u)? };
        }
        let sum: f64 = convex.iter().sum();
        if !(sum > 0.0) {
            convex[0] = 1.0;
        }
        let sum: f64 = convex.iter().sum();
        for (k, c) in convex.iter().enumerate() {
            dqs_weights[k].push((c / sum) as f32);
            let w = match u.arbitrary::<u8>()? % 4 {
                0 => 0.0,
                1 => (c / sum) as f32,
                _ => in_range(u, -1.0, 2.0)? as f32,
            };
            lbs_weights[k].push(w);
        }
    }
    let positions = streams3(u, n, |u| in_range(u, -2.0, 2.0))?;
    let mut normals: [Vec<f32>; 3] = core::array::from_fn(|_| Vec::with_capacity(n));
    for _ in 0..n {
        let q = unit_quat(u)?;
        // The image of +z under a random rotation: a unit vector.
        let v = Quat::from_xyzw(q).rotate_vec3(Vec3::unit_z()).to_array();
        for (c, x) in normals.iter_mut().zip(v) {
            c.push(x as f32);
        }
    }
    Ok(Input {
        matrices,
        normal_matrices,
        dual_quats,
        joints,
        lbs_weights,
        dqs_weights,
        positions,
        normals,
        rigid,
    })
}

fn streams3(
    u: &mut Unstructured<'_>,
    n: usize,
    mut f: impl FnMut(&mut Unstructured<'_>) -> Result<f64>,
) -> Result<[Vec<f32>; 3]> {
    let mut s: [Vec<f32>; 3] = core::array::from_fn(|_| Vec::with_capacity(n));
    for c in &mut s {
        for _ in 0..n {
            c.push(f(u)? as f32);
        }
    }
    Ok(s)
}

fn hostile_input<const K: usize>(u: &mut Unstructured<'_>) -> Result<Input<K>> {
    let p = u.int_in_range(0..=MAX_PALETTE)?;
    let n = u.int_in_range(0..=MAX_VERTICES)?;
    let mut matrices = vec![];
    let mut normal_matrices = vec![];
    let mut dual_quats = vec![];
    for _ in 0..p {
        let mut m = [0f32; 12];
        for x in &mut m {
            *x = hostile_f32(u)?;
        }
        matrices.push(PaletteMatrix::from_affine(m));
        for x in &mut m {
            *x = hostile_f32(u)?;
        }
        normal_matrices.push(PaletteMatrix::from_affine(m));
        let mut d = [0f32; 8];
        for x in &mut d {
            *x = hostile_f32(u)?;
        }
        dual_quats.push(PaletteDualQuat(d));
    }
    let joints = joints::<K>(u, p, n)?;
    let lbs_weights: [Vec<f32>; K] =
        core::array::from_fn(|_| hostile_stream(u, n).unwrap_or_else(|_| vec![0.0; n]));
    let dqs_weights = lbs_weights.clone();
    let positions = [hostile_stream(u, n)?, hostile_stream(u, n)?, hostile_stream(u, n)?];
    let normals = [hostile_stream(u, n)?, hostile_stream(u, n)?, hostile_stream(u, n)?];
    Ok(Input {
        matrices,
        normal_matrices,
        dual_quats,
        joints,
        lbs_weights,
        dqs_weights,
        positions,
        normals,
        rigid: false,
    })
}

/// An interleaved vertex buffer (position at 0, normal at 3, stride 7) holding `p` and `nrm`.
fn interleave(p: &[Vec<f32>; 3], nrm: &[Vec<f32>; 3]) -> Vec<f32> {
    let n = p[0].len();
    let mut buf = vec![sentinel(); n * 7];
    for v in 0..n {
        for c in 0..3 {
            buf[v * 7 + c] = p[c][v];
            buf[v * 7 + 3 + c] = nrm[c][v];
        }
    }
    buf
}

fn deinterleave(buf: &[f32], offset: usize) -> [Vec<f32>; 3] {
    let n = buf.len() / 7;
    core::array::from_fn(|c| (0..n).map(|v| buf[v * 7 + offset + c]).collect())
}

fn vec3s(s: &[Vec<f32>; 3]) -> Vec3s<'_> {
    Vec3s::new(&s[0], &s[1], &s[2]).expect("equal lengths")
}

fn vec3s_mut(s: &mut [Vec<f32>; 3]) -> Vec3sMut<'_> {
    let [x, y, z] = s;
    Vec3sMut::new(x, y, z).expect("equal lengths")
}

/// LBS of positions, normals and tangents (the normals again, as tangents): outputs
/// `[px, py, pz, nx, ny, nz, tx, ty, tz]`.
fn run_lbs<const K: usize>(
    k: Kernels,
    input: &Input<K>,
    normal_palette: bool,
    strided: bool,
) -> core::result::Result<Vec<Vec<f32>>, Error> {
    let n = input.positions[0].len();
    let joints: [&[u16]; K] = core::array::from_fn(|s| input.joints[s].as_slice());
    let weights: [&[f32]; K] = core::array::from_fn(|s| input.lbs_weights[s].as_slice());
    let mut tangents: [Vec<f32>; 3] = core::array::from_fn(|_| vec![sentinel(); n]);
    let out = if strided {
        let src = interleave(&input.positions, &input.normals);
        let mut dst = vec![sentinel(); n * 7];
        let (p, nr) = (
            Strided::new(&src, 0, 7, n).expect("fits"),
            Strided::new(&src, 3, 7, n).expect("fits"),
        );
        let [op, on] = StridedMut::interleaved(&mut dst, 7, n, [0, 3]).expect("fits");
        let mut job = LbsJob::new(&input.matrices, joints, weights, p, op)
            .with_normals(nr, on)
            .with_tangents(vec3s(&input.normals), vec3s_mut(&mut tangents));
        if normal_palette {
            job = job.with_normal_palette(&input.normal_matrices);
        }
        let r = job.run_with(k);
        if r.is_err() {
            assert!(dst.iter().all(|x| is_sentinel(*x)), "LBS wrote before an error");
        }
        r?;
        let [a, b, c] = deinterleave(&dst, 0);
        let [d, e, f] = deinterleave(&dst, 3);
        vec![a, b, c, d, e, f]
    } else {
        let mut p: [Vec<f32>; 3] = core::array::from_fn(|_| vec![sentinel(); n]);
        let mut nr: [Vec<f32>; 3] = core::array::from_fn(|_| vec![sentinel(); n]);
        let mut job = LbsJob::new(
            &input.matrices,
            joints,
            weights,
            vec3s(&input.positions),
            vec3s_mut(&mut p),
        )
        .with_normals(vec3s(&input.normals), vec3s_mut(&mut nr))
        .with_tangents(vec3s(&input.normals), vec3s_mut(&mut tangents));
        if normal_palette {
            job = job.with_normal_palette(&input.normal_matrices);
        }
        let r = job.run_with(k);
        if r.is_err() {
            assert!(
                p.iter().chain(&nr).flatten().all(|x| is_sentinel(*x)),
                "LBS wrote before an error"
            );
        }
        r?;
        let [a, b, c] = p;
        let [d, e, f] = nr;
        vec![a, b, c, d, e, f]
    };
    let mut out = out;
    out.extend(tangents);
    for (c, o) in out.iter().enumerate() {
        assert!(!o.iter().any(|x| is_sentinel(*x)), "LBS on {k:?}: output {c} not written");
    }
    Ok(out)
}

/// DQS of positions and normals, and of the normals again as tangents, which must come out
/// with the normals' bits: outputs `[px, py, pz, nx, ny, nz]`.
fn run_dqs<const K: usize>(
    k: Kernels,
    input: &Input<K>,
    strided: bool,
) -> core::result::Result<Vec<Vec<f32>>, Error> {
    let n = input.positions[0].len();
    let mut tangents: [Vec<f32>; 3] = core::array::from_fn(|_| vec![sentinel(); n]);
    let joints: [&[u16]; K] = core::array::from_fn(|s| input.joints[s].as_slice());
    let weights: [&[f32]; K] = core::array::from_fn(|s| input.dqs_weights[s].as_slice());
    let out = if strided {
        let src = interleave(&input.positions, &input.normals);
        let mut dst = vec![sentinel(); n * 7];
        let (p, nr) = (
            Strided::new(&src, 0, 7, n).expect("fits"),
            Strided::new(&src, 3, 7, n).expect("fits"),
        );
        let [op, on] = StridedMut::interleaved(&mut dst, 7, n, [0, 3]).expect("fits");
        let r = DqsJob::new(&input.dual_quats, joints, weights, p, op)
            .with_normals(nr, on)
            .with_tangents(vec3s(&input.normals), vec3s_mut(&mut tangents))
            .run_with(k);
        if r.is_err() {
            assert!(dst.iter().all(|x| is_sentinel(*x)), "DQS wrote before an error");
        }
        r?;
        let [a, b, c] = deinterleave(&dst, 0);
        let [d, e, f] = deinterleave(&dst, 3);
        vec![a, b, c, d, e, f]
    } else {
        let mut p: [Vec<f32>; 3] = core::array::from_fn(|_| vec![sentinel(); n]);
        let mut nr: [Vec<f32>; 3] = core::array::from_fn(|_| vec![sentinel(); n]);
        let r = DqsJob::new(
            &input.dual_quats,
            joints,
            weights,
            vec3s(&input.positions),
            vec3s_mut(&mut p),
        )
        .with_normals(vec3s(&input.normals), vec3s_mut(&mut nr))
        .with_tangents(vec3s(&input.normals), vec3s_mut(&mut tangents))
        .run_with(k);
        if r.is_err() {
            assert!(
                p.iter().chain(&nr).flatten().all(|x| is_sentinel(*x)),
                "DQS wrote before an error"
            );
        }
        r?;
        let [a, b, c] = p;
        let [d, e, f] = nr;
        vec![a, b, c, d, e, f]
    };
    for (c, o) in out.iter().chain(&tangents).enumerate() {
        assert!(!o.iter().any(|x| is_sentinel(*x)), "DQS on {k:?}: output {c} not written");
    }
    same_bits(&out[3..6], &tangents, &format!("DQS tangents against normals on {k:?}"));
    Ok(out)
}

fn v3(s: &[Vec<f32>; 3], v: usize) -> Vec3<f64> {
    Vec3::new(f64::from(s[0][v]), f64::from(s[1][v]), f64::from(s[2][v]))
}

/// The reference LBS over K slots: the 4-slot reference on groups of four (LBS is linear in
/// the influences, so the groups add up); unused slots name joint 0 with weight 0.
fn reference_lbs<const K: usize>(
    input: &Input<K>,
    mats: &[Mat4<f64>],
    v: usize,
) -> (Vec3<f64>, Vec3<f64>) {
    let (p, n) = (v3(&input.positions, v), v3(&input.normals, v));
    let (mut sp, mut sn) = (Vec3::zero(), Vec3::zero());
    for group in (0..K).step_by(4) {
        let mut j = [0u16; 4];
        let mut w = [0f64; 4];
        for s in 0..4 {
            if let Some(slot) = input.joints.get(group + s) {
                j[s] = slot[v];
                w[s] = f64::from(input.lbs_weights[group + s][v]);
            }
        }
        let (mut op, mut on) = ([Vec3::zero()], [Vec3::zero()]);
        reference::skin_lbs(mats, &[p], &[n], &[Influences::new(j, w)], &mut op, &mut on)
            .expect("valid");
        sp = sp + op[0];
        sn = sn + on[0];
    }
    (sp, sn)
}

fn max_abs(m: &[f32]) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(f64::from(x.abs())))
}

/// The f64 references, per vertex (positions, normals), computed once per input.
struct Want {
    lbs: Vec<(Vec3<f64>, Vec3<f64>)>,
    dqs: Vec<(Vec3<f64>, Vec3<f64>)>,
}

fn want<const K: usize>(input: &Input<K>) -> Want {
    let n = input.positions[0].len();
    let mats: Vec<Mat4<f64>> = input.matrices.iter().map(mat_of).collect();
    let palette: Vec<DualQuat<f64>> = input.dual_quats.iter().map(dq_of).collect();
    let dqs = (0..n)
        .map(|v| {
            let (wp, wn) = reference_dqs(input, v);
            if K <= 4 {
                // The extension agrees with the crate's 4-slot reference.
                let mut j = [0u16; 4];
                let mut w = [0f64; 4];
                for s in 0..K {
                    j[s] = input.joints[s][v];
                    w[s] = f64::from(input.dqs_weights[s][v]);
                }
                let (mut op, mut on) = ([Vec3::zero()], [Vec3::zero()]);
                let (p, nrm) = (v3(&input.positions, v), v3(&input.normals, v));
                reference::skin_dqs(
                    &palette,
                    &[p],
                    &[nrm],
                    &[Influences::new(j, w)],
                    &mut op,
                    &mut on,
                )
                .expect("valid");
                assert!(
                    op[0].max_abs_diff(wp) < 1e-9 && on[0].max_abs_diff(wn) < 1e-9,
                    "the K-slot DQS reference"
                );
            }
            (wp, wn)
        })
        .collect();
    Want { lbs: (0..n).map(|v| reference_lbs(input, &mats, v)).collect(), dqs }
}

fn check_lbs<const K: usize>(input: &Input<K>, want: &Want, got: &[Vec<f32>], what: &str) {
    let n = input.positions[0].len();
    for v in 0..n {
        let (p, nrm) = (v3(&input.positions, v), v3(&input.normals, v));
        let p1 = p.x.abs() + p.y.abs() + p.z.abs();
        let n1 = nrm.x.abs() + nrm.y.abs() + nrm.z.abs();
        let (mut bp, mut bn, mut bt) = (0.0, 0.0, 0.0);
        let mut tangent = Vec3::zero();
        for s in 0..K {
            let j = usize::from(input.joints[s][v]);
            let w = f64::from(input.lbs_weights[s][v]);
            let a = input.matrices[j].affine();
            bp += w.abs() * (max_abs(&a[..9]) * p1 + max_abs(&a[9..]));
            bn += w.abs() * max_abs(&input.normal_matrices[j].affine()[..9]) * n1;
            bt += w.abs() * max_abs(&a[..9]) * n1;
            tangent =
                tangent + reference::affine_linear(&mat_of(&input.matrices[j])).mul_vec3(nrm) * w;
        }
        let (wp, wn) = want.lbs[v];
        for (c, (w, b)) in [(wp.x, bp), (wp.y, bp), (wp.z, bp), (wn.x, bn), (wn.y, bn), (wn.z, bn)]
            .into_iter()
            .chain([(tangent.x, bt), (tangent.y, bt), (tangent.z, bt)])
            .enumerate()
        {
            let g = f64::from(got[c][v]);
            let bound = 1e-6 * b;
            assert!(
                (g - w).abs() <= bound,
                "{what}: output {c} of vertex {v}: {g:e} vs {w:e} (bound {bound:e})"
            );
        }
    }
}

/// Without a normal palette, normals use the palette's own linear parts: the reference's
/// inverse transpose on rigid palettes. The bound is LBS's plus `5e-7·Σ|wₖ|`: the records are
/// rotations rounded to `f32`, whose inverse transpose differs from themselves by a few
/// rounding errors per entry (≤ 3e-7 on a unit normal).
fn check_lbs_rigid_normals<const K: usize>(
    input: &Input<K>,
    want: &Want,
    got: &[Vec<f32>],
    what: &str,
) {
    let n = input.positions[0].len();
    for v in 0..n {
        let n1: f64 = (0..3).map(|c| f64::from(input.normals[c][v]).abs()).sum();
        let bound: f64 = 1e-6
            * (0..K)
                .map(|s| {
                    let j = usize::from(input.joints[s][v]);
                    f64::from(input.lbs_weights[s][v]).abs()
                        * (max_abs(&input.matrices[j].affine()[..9]) * n1 + 0.5)
                })
                .sum::<f64>();
        let (_, wn) = want.lbs[v];
        for (c, w) in [wn.x, wn.y, wn.z].into_iter().enumerate() {
            let g = f64::from(got[3 + c][v]);
            assert!(
                (g - w).abs() <= bound,
                "{what}: normal {c} of vertex {v}: {g:e} vs {w:e} (bound {bound:e})"
            );
        }
    }
}

/// The documented DQS formula over K slots, in f64 (the reference's `skin_dqs` for K ≤ 4).
fn reference_dqs<const K: usize>(input: &Input<K>, v: usize) -> (Vec3<f64>, Vec3<f64>) {
    let dq = |s: usize| dq_of(&input.dual_quats[usize::from(input.joints[s][v])]);
    let w = |s: usize| f64::from(input.dqs_weights[s][v]);
    let mut pivot = 0;
    for s in 1..K {
        if w(s) > w(pivot) {
            pivot = s;
        }
    }
    let mut blend = DualQuat::default();
    for s in 0..K {
        let sign = if dq(pivot).dot_real(dq(s)) < 0.0 { -1.0 } else { 1.0 };
        blend = blend + dq(s).scale(sign * w(s));
    }
    let b = blend.normalize();
    let (p, n) = (v3(&input.positions, v), v3(&input.normals, v));
    (b.transform_point(p), b.transform_vector(n))
}

fn check_dqs<const K: usize>(input: &Input<K>, want: &Want, got: &[Vec<f32>], what: &str) {
    let n = input.positions[0].len();
    let tmax = input.dual_quats.iter().map(|d| dq_of(d).translation().length()).fold(0.0, f64::max);
    for v in 0..n {
        let (wp, wn) = want.dqs[v];
        let p = v3(&input.positions, v);
        let bp = 2e-6 * (p.length() + tmax);
        for (c, (w, b)) in
            [(wp.x, bp), (wp.y, bp), (wp.z, bp), (wn.x, 2e-6), (wn.y, 2e-6), (wn.z, 2e-6)]
                .into_iter()
                .enumerate()
        {
            let g = f64::from(got[c][v]);
            assert!(
                (g - w).abs() <= b,
                "{what}: output {c} of vertex {v}: {g:e} vs {w:e} (bound {b:e})"
            );
        }
    }
}

/// A zero-weight slot's joint does not matter (finite palettes): moving it to another joint
/// leaves every output value unchanged.
fn zero_weight_slots<const K: usize>(
    k: Kernels,
    input: &Input<K>,
    lbs: &[Vec<f32>],
    dqs: &[Vec<f32>],
) {
    let p = input.matrices.len();
    if p < 2 {
        return;
    }
    let mut moved = Input {
        matrices: input.matrices.clone(),
        normal_matrices: input.normal_matrices.clone(),
        dual_quats: input.dual_quats.clone(),
        joints: input.joints.clone(),
        lbs_weights: input.lbs_weights.clone(),
        dqs_weights: input.dqs_weights.clone(),
        positions: input.positions.clone(),
        normals: input.normals.clone(),
        rigid: input.rigid,
    };
    for s in 0..K {
        for v in 0..input.positions[0].len() {
            if input.lbs_weights[s][v] == 0.0 && input.dqs_weights[s][v] == 0.0 {
                moved.joints[s][v] = ((usize::from(input.joints[s][v]) + 1) % p) as u16;
            }
        }
    }
    let l = run_lbs(k, &moved, true, false).expect("valid");
    let d = run_dqs(k, &moved, false).expect("valid");
    for (name, a, b) in [("LBS", lbs, &l), ("DQS", dqs, &d)] {
        for (c, (x, y)) in a.iter().zip(b.iter()).enumerate() {
            for (v, (x, y)) in x.iter().zip(y).enumerate() {
                assert!(
                    x == y,
                    "{name} on {k:?}: moving a zero-weight slot changed output {c} of vertex {v}: {x:e} vs {y:e}"
                );
            }
        }
    }
}

fn check_dq_palette<const K: usize>(k: Kernels, input: &Input<K>) {
    if !input.rigid {
        return;
    }
    let mut out = vec![PaletteDualQuat([sentinel(); 8]); input.matrices.len()];
    DualQuatPaletteJob { palette: &input.matrices, dual_quats: &mut out }
        .run_with(k)
        .expect("matching lengths");
    let mats: Vec<Mat4<f64>> = input.matrices.iter().map(mat_of).collect();
    let mut want = vec![DualQuat::default(); mats.len()];
    reference::dual_quat_palette(&mats, &mut want).expect("matching lengths");
    for (i, (g, w)) in out.iter().zip(&want).enumerate() {
        let g = dq_of(g);
        let t = reference::affine_translation(&mats[i]).length();
        let err = |g: &DualQuat<f64>| (g.real.max_abs_diff(w.real), g.dual.max_abs_diff(w.dual));
        let (mut er, mut ed) = err(&g);
        if w.real.w.abs() < 1e-6 {
            let (fr, fd) = err(&g.scale(-1.0));
            if fr.max(fd) < er.max(ed) {
                (er, ed) = (fr, fd);
            }
        }
        assert!(
            er <= 1e-6 && ed <= 1e-6 * (1.0 + t),
            "DualQuatPaletteJob on {k:?}: entry {i} off by {er:e}, {ed:e}"
        );
    }
}
