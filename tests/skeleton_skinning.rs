//! Skinning jobs (palette, dual-quaternion palette, LBS and DQS with 1, 2, 3, 4 and 8
//! influences) against the f64 reference on every backend and mode; bit identity across
//! backends; every validation error; NaN; the candy wrapper; strided streams.

use crate::common;

use common::soa::{LENGTHS, Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::{self, DualQuat, Influences, Mat4, Quat, Vec3};
use quatlanes::skeleton::{
    DqsJob, DualQuatPaletteJob, LbsJob, PaletteDualQuat, PaletteMatrix, SkinningPaletteJob,
    Strided, StridedMut,
};
use quatlanes::{Backend, Error, Kernels, Mode, Vec3s};

// ------------------------------------------------------------------------------- data

fn record_of(m: &Mat4<f64>) -> PaletteMatrix {
    let c = m.to_cols();
    let f = |x: f64| x as f32;
    PaletteMatrix::from_affine([
        f(c[0][0]),
        f(c[0][1]),
        f(c[0][2]),
        f(c[1][0]),
        f(c[1][1]),
        f(c[1][2]),
        f(c[2][0]),
        f(c[2][1]),
        f(c[2][2]),
        f(c[3][0]),
        f(c[3][1]),
        f(c[3][2]),
    ])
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

fn dq_record(d: &DualQuat<f64>) -> PaletteDualQuat {
    PaletteDualQuat::new(d.real.to_xyzw().map(|x| x as f32), d.dual.to_xyzw().map(|x| x as f32))
}

fn dq_of(r: &PaletteDualQuat) -> DualQuat<f64> {
    DualQuat::new(
        Quat::from_xyzw(r.real().map(f64::from)),
        Quat::from_xyzw(r.dual().map(f64::from)),
    )
}

/// Rigid palette matrices: random rotations, translations within ±10.
fn rigid_palette(rng: &mut Rng, n: usize) -> Vec<PaletteMatrix> {
    (0..n)
        .map(|_| {
            let q = rng.unit_quat();
            let t = [0; 3].map(|_| rng.uniform(-10.0, 10.0));
            record_of(&reference::trs_to_affine(
                Vec3::new(t[0], t[1], t[2]),
                Quat::from_xyzw(q),
                Vec3::new(1.0, 1.0, 1.0),
            ))
        })
        .collect()
}

/// General palette matrices: rotation, non-uniform (sometimes mirrored) scale in 0.3..3,
/// translation within ±10.
fn general_palette(rng: &mut Rng, n: usize) -> Vec<PaletteMatrix> {
    (0..n)
        .map(|_| {
            let q = rng.unit_quat();
            let t = [0; 3].map(|_| rng.uniform(-10.0, 10.0));
            let s = [0; 3].map(|_| {
                rng.uniform(0.3, 3.0) * if rng.next_u64().is_multiple_of(5) { -1.0 } else { 1.0 }
            });
            record_of(&reference::trs_to_affine(
                Vec3::new(t[0], t[1], t[2]),
                Quat::from_xyzw(q),
                Vec3::new(s[0], s[1], s[2]),
            ))
        })
        .collect()
}

/// A mesh with eight influence slots; `weights::<K>` normalises the first `K`.
#[derive(Clone, Debug)]
struct Mesh {
    pos: Soa<3>,
    nrm: Soa<3>,
    tan: Soa<3>,
    joints: [Vec<u16>; 8],
    raw: [Vec<f64>; 8],
}

impl Mesh {
    fn random(rng: &mut Rng, n: usize, joints: usize) -> Mesh {
        let unit = |rng: &mut Rng| {
            let q = rng.unit_quat();
            let l = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt().max(1e-3);
            [(q[0] / l) as f32, (q[1] / l) as f32, (q[2] / l) as f32]
        };
        let pos: Vec<[f32; 3]> =
            (0..n).map(|_| [0; 3].map(|_| rng.uniform(-10.0, 10.0) as f32)).collect();
        let nrm: Vec<[f32; 3]> = (0..n).map(|_| unit(rng)).collect();
        let tan: Vec<[f32; 3]> = (0..n).map(|_| unit(rng)).collect();
        Mesh {
            pos: Soa::from_rows(&pos),
            nrm: Soa::from_rows(&nrm),
            tan: Soa::from_rows(&tan),
            joints: core::array::from_fn(|_| {
                (0..n).map(|_| (rng.next_u64() % joints as u64) as u16).collect()
            }),
            raw: core::array::from_fn(|_| (0..n).map(|_| rng.uniform(0.01, 1.0)).collect()),
        }
    }
    fn len(&self) -> usize {
        self.pos.len()
    }
    fn weights<const K: usize>(&self) -> [Vec<f32>; K] {
        let n = self.len();
        let sums: Vec<f64> = (0..n).map(|v| (0..K).map(|k| self.raw[k][v]).sum()).collect();
        core::array::from_fn(|k| (0..n).map(|v| (self.raw[k][v] / sums[v]) as f32).collect())
    }
    fn joints<const K: usize>(&self) -> [&[u16]; K] {
        core::array::from_fn(|k| self.joints[k].as_slice())
    }
}

fn refs<const K: usize>(w: &[Vec<f32>; K]) -> [&[f32]; K] {
    core::array::from_fn(|k| w[k].as_slice())
}

fn v3(s: &Soa<3>, i: usize) -> Vec3<f64> {
    let r = s.row(i);
    Vec3::new(r[0].into(), r[1].into(), r[2].into())
}

/// Outputs of a skinning run: positions, normals, tangents.
type Out = [Soa<3>; 3];

fn run_lbs<const K: usize>(
    k: Kernels,
    palette: &[PaletteMatrix],
    normal_palette: Option<&[PaletteMatrix]>,
    mesh: &Mesh,
    w: &[Vec<f32>; K],
) -> Out {
    let n = mesh.len();
    let mut out = [Soa::<3>::nans(n), Soa::<3>::nans(n), Soa::<3>::nans(n)];
    let [op, on, ot] = &mut out;
    let mut job =
        LbsJob::new(palette, mesh.joints::<K>(), refs(w), mesh.pos.vec3s(), op.vec3s_mut())
            .with_normals(mesh.nrm.vec3s(), on.vec3s_mut())
            .with_tangents(mesh.tan.vec3s(), ot.vec3s_mut());
    job.normal_palette = normal_palette;
    job.run_with(k).unwrap();
    out
}

fn run_dqs<const K: usize>(
    k: Kernels,
    palette: &[PaletteDualQuat],
    mesh: &Mesh,
    w: &[Vec<f32>; K],
) -> Out {
    let n = mesh.len();
    let mut out = [Soa::<3>::nans(n), Soa::<3>::nans(n), Soa::<3>::nans(n)];
    let [op, on, ot] = &mut out;
    DqsJob::new(palette, mesh.joints::<K>(), refs(w), mesh.pos.vec3s(), op.vec3s_mut())
        .with_normals(mesh.nrm.vec3s(), on.vec3s_mut())
        .with_tangents(mesh.tan.vec3s(), ot.vec3s_mut())
        .run_with(k)
        .unwrap();
    out
}

/// The reference LBS for `K` slots: `skin_lbs` on groups of four slots (unused slots joint 0,
/// weight 0), summed (LBS is linear in the influences); tangents `Σ wₖ Aₖ t` from
/// `transform_direction3`. Also the per-vertex scales of the error bound.
struct RefOut {
    pos: Vec<Vec3<f64>>,
    nrm: Vec<Vec3<f64>>,
    tan: Vec<Vec3<f64>>,
    /// `Σ|wₖ|(‖Aₖ‖·|p|₁ + |tₖ|)`, `Σ|wₖ|‖Nₖ‖·|n|₁`, `Σ|wₖ|‖Aₖ‖·|t|₁`.
    scale: Vec<[f64; 3]>,
}

fn max_abs(m: &Mat4<f64>) -> f64 {
    let mut x = 0.0f64;
    for r in 0..3 {
        for c in 0..3 {
            x = x.max(m.m[r][c].abs());
        }
    }
    x
}
fn l1(v: Vec3<f64>) -> f64 {
    v.x.abs() + v.y.abs() + v.z.abs()
}

fn ref_lbs<const K: usize>(palette: &[PaletteMatrix], mesh: &Mesh, w: &[Vec<f32>; K]) -> RefOut {
    let pal: Vec<Mat4<f64>> = palette.iter().map(mat_of).collect();
    let n = mesh.len();
    let pos: Vec<Vec3<f64>> = (0..n).map(|i| v3(&mesh.pos, i)).collect();
    let nrm: Vec<Vec3<f64>> = (0..n).map(|i| v3(&mesh.nrm, i)).collect();
    let mut out = RefOut {
        pos: vec![Vec3::zero(); n],
        nrm: vec![Vec3::zero(); n],
        tan: vec![Vec3::zero(); n],
        scale: vec![[0.0; 3]; n],
    };
    for g in (0..K).step_by(4) {
        let inf: Vec<Influences<f64>> = (0..n)
            .map(|v| {
                let mut j = [0u16; 4];
                let mut x = [0.0f64; 4];
                for s in 0..4 {
                    if g + s < K {
                        j[s] = mesh.joints[g + s][v];
                        x[s] = f64::from(w[g + s][v]);
                    }
                }
                Influences::new(j, x)
            })
            .collect();
        let (mut op, mut on) = (vec![Vec3::zero(); n], vec![Vec3::zero(); n]);
        reference::skin_lbs(&pal, &pos, &nrm, &inf, &mut op, &mut on).unwrap();
        for v in 0..n {
            out.pos[v] = out.pos[v] + op[v];
            out.nrm[v] = out.nrm[v] + on[v];
        }
    }
    for v in 0..n {
        let t = v3(&mesh.tan, v);
        for k in 0..K {
            let m = &pal[usize::from(mesh.joints[k][v])];
            let wk = f64::from(w[k][v]);
            out.tan[v] = out.tan[v] + reference::transform_direction3(m, t) * wk;
            let nm = reference::normal_matrix(&reference::affine_linear(m));
            let nmax = (0..3)
                .flat_map(|r| (0..3).map(move |c| (r, c)))
                .fold(0.0f64, |a, (r, c)| a.max(nm.m[r][c].abs()));
            let s = &mut out.scale[v];
            s[0] += wk.abs() * (max_abs(m) * l1(pos[v]) + l1(reference::affine_translation(m)));
            s[1] += wk.abs() * nmax * l1(nrm[v]);
            s[2] += wk.abs() * max_abs(m) * l1(t);
        }
    }
    out
}

/// The reference DQS for `K` slots, written from the reference's dual-quaternion operations
/// exactly as `skin_dqs` does it for four (checked against `skin_dqs` for `K ≤ 4`). Also
/// flags vertices whose antipodality decision is ambiguous (`|pivot · σₖ| < 1e-5`).
fn ref_dqs<const K: usize>(
    palette: &[PaletteDualQuat],
    mesh: &Mesh,
    w: &[Vec<f32>; K],
) -> (RefOut, Vec<bool>) {
    let pal: Vec<DualQuat<f64>> = palette.iter().map(dq_of).collect();
    let n = mesh.len();
    let mut out = RefOut { pos: vec![], nrm: vec![], tan: vec![], scale: vec![] };
    let mut ambiguous = vec![false; n];
    for v in 0..n {
        let wk: [f64; K] = core::array::from_fn(|k| f64::from(w[k][v]));
        let mut best = 0;
        for k in 1..K {
            if wk[k] > wk[best] {
                best = k;
            }
        }
        let pivot = pal[usize::from(mesh.joints[best][v])];
        let mut b = DualQuat::default();
        let mut tmax = 0.0f64;
        for k in 0..K {
            let dq = pal[usize::from(mesh.joints[k][v])];
            let d = pivot.dot_real(dq);
            ambiguous[v] |= d.abs() < 1e-5;
            b = b + dq.scale(if d < 0.0 { -wk[k] } else { wk[k] });
            tmax = tmax.max(dq.normalize().translation().length());
        }
        let b = b.normalize();
        let p = v3(&mesh.pos, v);
        out.pos.push(b.transform_point(p));
        out.nrm.push(b.transform_vector(v3(&mesh.nrm, v)));
        out.tan.push(b.transform_vector(v3(&mesh.tan, v)));
        out.scale.push([p.length() + tmax, 1.0, 1.0]);
    }
    if K <= 4 {
        // The extension agrees with the reference itself.
        let inf: Vec<Influences<f64>> = (0..n)
            .map(|v| {
                let mut j = [0u16; 4];
                let mut x = [0.0f64; 4];
                for k in 0..K {
                    j[k] = mesh.joints[k][v];
                    x[k] = f64::from(w[k][v]);
                }
                Influences::new(j, x)
            })
            .collect();
        let pos: Vec<Vec3<f64>> = (0..n).map(|i| v3(&mesh.pos, i)).collect();
        let nrm: Vec<Vec3<f64>> = (0..n).map(|i| v3(&mesh.nrm, i)).collect();
        let (mut op, mut on) = (vec![Vec3::zero(); n], vec![Vec3::zero(); n]);
        reference::skin_dqs(&pal, &pos, &nrm, &inf, &mut op, &mut on).unwrap();
        for v in 0..n {
            assert!(op[v].max_abs_diff(out.pos[v]) < 1e-9 && on[v].max_abs_diff(out.nrm[v]) < 1e-9);
        }
    }
    (out, ambiguous)
}

/// Largest error of each output relative to its scale, skipping `skip`ped vertices.
fn rel_errors(got: &Out, want: &RefOut, skip: Option<&[bool]>) -> [f64; 3] {
    let mut e = [0.0f64; 3];
    for v in 0..got[0].len() {
        if skip.is_some_and(|s| s[v]) {
            continue;
        }
        let w = [want.pos[v], want.nrm[v], want.tan[v]];
        for o in 0..3 {
            let g = v3(&got[o], v);
            e[o] = e[o].max(g.max_abs_diff(w[o]) / want.scale[v][o].max(1e-30));
        }
    }
    e
}

/// The normal palette of `palette` through `SkinningPaletteJob` (identity inverse binds).
fn normal_palette_of(k: Kernels, palette: &[PaletteMatrix]) -> Vec<PaletteMatrix> {
    let n = palette.len();
    let models = Soa::<12>::from_rows(&palette.iter().map(|r| r.affine()).collect::<Vec<_>>());
    let ident = Soa::<12>::from_rows(&vec![PaletteMatrix::IDENTITY.affine(); n]);
    let mut pal = vec![PaletteMatrix::default(); n];
    let mut np = vec![PaletteMatrix::default(); n];
    SkinningPaletteJob::new(models.affines(), ident.affines(), &mut pal)
        .with_normal_palette(&mut np)
        .run_with(k)
        .unwrap();
    assert_eq!(
        pal.iter().map(|r| r.affine().map(|x| x + 0.0)).collect::<Vec<_>>(),
        palette.iter().map(|r| r.affine()).collect::<Vec<_>>()
    );
    np
}

fn dq_palette_of(k: Kernels, palette: &[PaletteMatrix]) -> Vec<PaletteDualQuat> {
    let mut out = vec![PaletteDualQuat::default(); palette.len()];
    DualQuatPaletteJob { palette, dual_quats: &mut out }.run_with(k).unwrap();
    out
}

/// The f64 reference dual quaternions of a rigid palette, rounded to f32 records.
fn ref_dq_palette(palette: &[PaletteMatrix]) -> Vec<PaletteDualQuat> {
    palette.iter().map(|r| dq_record(&reference::dual_quat_from_rigid(&mat_of(r)))).collect()
}

// ------------------------------------------------------------- accuracy, every backend

/// LBS bound: 1e-6 of the sum of the absolute terms (see `LbsJob`'s docs).
const LBS_BOUND: f64 = 1e-6;
/// DQS bound: 2e-6 of `|p| + |t|max` for positions, 2e-6 absolute for unit directions.
const DQS_BOUND: f64 = 2e-6;

fn check_lbs<const K: usize>(rng: &mut Rng, n: usize, joints: usize) {
    let mesh = Mesh::random(rng, n, joints);
    let w = mesh.weights::<K>();
    let rigid = rigid_palette(rng, joints);
    let general = general_palette(rng, joints);
    let want_rigid = ref_lbs(&rigid, &mesh, &w);
    let want_general = ref_lbs(&general, &mesh, &w);
    for k in every_backend_and_mode() {
        let e = rel_errors(&run_lbs(k, &rigid, None, &mesh, &w), &want_rigid, None);
        assert!(e.iter().all(|e| *e <= LBS_BOUND), "{k:?} K={K} rigid: {e:?}");
        let np = normal_palette_of(k, &general);
        let e = rel_errors(&run_lbs(k, &general, Some(&np), &mesh, &w), &want_general, None);
        assert!(e.iter().all(|e| *e <= LBS_BOUND), "{k:?} K={K} general: {e:?}");
    }
}

fn check_dqs<const K: usize>(rng: &mut Rng, n: usize, joints: usize) {
    let mesh = Mesh::random(rng, n, joints);
    let w = mesh.weights::<K>();
    let palette = ref_dq_palette(&rigid_palette(rng, joints));
    let (want, ambiguous) = ref_dqs(&palette, &mesh, &w);
    for k in every_backend_and_mode() {
        let e = rel_errors(&run_dqs(k, &palette, &mesh, &w), &want, Some(&ambiguous));
        assert!(e.iter().all(|e| *e <= DQS_BOUND), "{k:?} K={K}: {e:?}");
    }
}

#[test]
fn lbs_matches_the_reference_for_every_influence_count() {
    let mut rng = Rng(41);
    check_lbs::<1>(&mut rng, 300, 7);
    check_lbs::<2>(&mut rng, 300, 7);
    check_lbs::<3>(&mut rng, 300, 7);
    check_lbs::<4>(&mut rng, 300, 70);
    check_lbs::<8>(&mut rng, 300, 70);
}

#[test]
fn dqs_matches_the_reference_for_every_influence_count() {
    let mut rng = Rng(42);
    check_dqs::<1>(&mut rng, 300, 7);
    check_dqs::<2>(&mut rng, 300, 7);
    check_dqs::<3>(&mut rng, 300, 7);
    check_dqs::<4>(&mut rng, 300, 70);
    check_dqs::<8>(&mut rng, 300, 70);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random palettes (rigid and general), influences and weights: every job, every
    /// backend, both modes, against the reference.
    #[test]
    fn skinning_matches_the_reference(seed in any::<u64>(), n in 0usize..40, joints in 1usize..12) {
        let mut rng = Rng(seed);
        check_lbs::<1>(&mut rng, n, joints);
        check_lbs::<4>(&mut rng, n, joints);
        check_lbs::<8>(&mut rng, n, joints);
        check_dqs::<2>(&mut rng, n, joints);
        check_dqs::<4>(&mut rng, n, joints);
        check_dqs::<8>(&mut rng, n, joints);
    }

    /// Unnormalised weights (any sign and size): LBS scales with them, DQS divides a common
    /// factor out; both still match the reference.
    #[test]
    fn unnormalised_weights(seed in any::<u64>(), scale in -3.0f64..3.0) {
        prop_assume!(scale.abs() > 0.1);
        let mut rng = Rng(seed);
        let mesh = Mesh::random(&mut rng, 20, 5);
        let w: [Vec<f32>; 4] = core::array::from_fn(|k| mesh.raw[k].iter().map(|x| (x * scale) as f32).collect());
        let rigid = rigid_palette(&mut rng, 5);
        let want = ref_lbs(&rigid, &mesh, &w);
        let dq = ref_dq_palette(&rigid);
        let (want_dq, amb) = ref_dqs(&dq, &mesh, &w);
        for k in every_backend_and_mode() {
            let e = rel_errors(&run_lbs(k, &rigid, None, &mesh, &w), &want, None);
            prop_assert!(e.iter().all(|e| *e <= LBS_BOUND), "{:?}: {:?}", k, e);
            let e = rel_errors(&run_dqs(k, &dq, &mesh, &w), &want_dq, Some(&amb));
            prop_assert!(e.iter().all(|e| *e <= DQS_BOUND), "{:?}: {:?}", k, e);
        }
    }
}

/// 10⁶ vertices per backend and mode, four influences: the measured maxima for the README.
#[test]
fn accuracy_over_a_million_vertices() {
    let mut rng = Rng(7);
    let n = common::samples(1_000_000);
    let mesh = Mesh::random(&mut rng, n, 64);
    let w = mesh.weights::<4>();
    let rigid = rigid_palette(&mut rng, 64);
    let general = general_palette(&mut rng, 64);
    let want_rigid = ref_lbs(&rigid, &mesh, &w);
    let want_general = ref_lbs(&general, &mesh, &w);
    let dq = ref_dq_palette(&rigid);
    let (want_dq, amb) = ref_dqs(&dq, &mesh, &w);
    for k in every_backend_and_mode() {
        let e1 = rel_errors(&run_lbs(k, &rigid, None, &mesh, &w), &want_rigid, None);
        let np = normal_palette_of(k, &general);
        let e2 = rel_errors(&run_lbs(k, &general, Some(&np), &mesh, &w), &want_general, None);
        let e3 = rel_errors(&run_dqs(k, &dq, &mesh, &w), &want_dq, Some(&amb));
        eprintln!(
            "{:>8} {:?}: LBS rigid {:.2e} {:.2e} {:.2e} | LBS general + normal palette {:.2e} {:.2e} {:.2e} | DQS {:.2e} {:.2e} {:.2e} (skipped {} ambiguous)",
            k.backend().name(),
            k.precision(),
            e1[0],
            e1[1],
            e1[2],
            e2[0],
            e2[1],
            e2[2],
            e3[0],
            e3[1],
            e3[2],
            amb.iter().filter(|a| **a).count()
        );
        assert!(e1.iter().chain(&e2).all(|e| *e <= LBS_BOUND), "{k:?}");
        assert!(e3.iter().all(|e| *e <= DQS_BOUND), "{k:?}");
    }
}

#[test]
fn palette_jobs_match_the_reference() {
    let mut rng = Rng(11);
    // Measured maxima: palette, normal palette, dq real, dq dual.
    let mut worst = [0.0f64; 4];
    for n in [0usize, 1, 5, 16, 17, 64, 300] {
        let models = general_palette(&mut rng, n);
        let binds = general_palette(&mut rng, n);
        let m_soa = Soa::<12>::from_rows(&models.iter().map(|r| r.affine()).collect::<Vec<_>>());
        let b_soa = Soa::<12>::from_rows(&binds.iter().map(|r| r.affine()).collect::<Vec<_>>());
        let mf: Vec<Mat4<f64>> = models.iter().map(mat_of).collect();
        let bf: Vec<Mat4<f64>> = binds.iter().map(mat_of).collect();
        let mut want = vec![Mat4::identity(); n];
        reference::skinning_palette(&mf, &bf, &mut want).unwrap();
        let rigid = rigid_palette(&mut rng, n);
        let mut want_dq = vec![DualQuat::identity(); n];
        reference::dual_quat_palette(&rigid.iter().map(mat_of).collect::<Vec<_>>(), &mut want_dq)
            .unwrap();
        for k in every_backend_and_mode() {
            let mut pal = vec![PaletteMatrix([f32::NAN; 16]); n];
            let mut np = vec![PaletteMatrix([f32::NAN; 16]); n];
            SkinningPaletteJob::new(m_soa.affines(), b_soa.affines(), &mut pal)
                .with_normal_palette(&mut np)
                .run_with(k)
                .unwrap();
            for j in 0..n {
                assert_eq!(&pal[j].0[12..], &[0.0; 4], "spare entries");
                let scale = max_abs(&mf[j])
                    .max(reference::affine_translation(&mf[j]).length() + 1.0)
                    * max_abs(&bf[j]).max(reference::affine_translation(&bf[j]).length() + 1.0);
                let e = mat_of(&pal[j]).max_abs_diff(&want[j]) / scale;
                assert!(e <= 2e-7, "{k:?} palette {j}: {e:e}");
                worst[0] = worst[0].max(e);
                let nm = reference::normal_matrix(&reference::affine_linear(&want[j]));
                let got = reference::affine_linear(&mat_of(&np[j]));
                let nmax = nm.m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
                let e = got.max_abs_diff(&nm) / nmax;
                assert!(e <= 4e-6, "{k:?} normal palette {j}: {e:e}");
                worst[1] = worst[1].max(e);
                assert_eq!(&np[j].0[9..], &[0.0; 7], "normal record translation and spare");
            }
            let dq = dq_palette_of(k, &rigid);
            for j in 0..n {
                let (g, w) = (dq_of(&dq[j]), want_dq[j]);
                let er = g.real.max_abs_diff(w.real).min(g.real.max_abs_diff(-w.real));
                let t = w.translation().length();
                let ed = g.dual.max_abs_diff(w.dual).min(g.dual.max_abs_diff(-w.dual)) / (1.0 + t);
                assert!(er <= 1e-6 && ed <= 1e-6, "{k:?} dq {j}: {er:e} {ed:e}");
                (worst[2], worst[3]) = (worst[2].max(er), worst[3].max(ed));
            }
        }
    }
    eprintln!(
        "palette {:.2e}, normal palette {:.2e} (condition numbers up to 100), dq real {:.2e}, dq dual {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
}

/// The whole chain for DQS: matrix palette → dual-quaternion palette job → DQS, against the
/// reference chain (`dual_quat_palette` then `skin_dqs`).
#[test]
fn dqs_from_the_matrix_palette() {
    let mut rng = Rng(19);
    let mesh = Mesh::random(&mut rng, 500, 30);
    let w = mesh.weights::<4>();
    let rigid = rigid_palette(&mut rng, 30);
    let exact = rigid
        .iter()
        .map(|r| dq_record(&reference::dual_quat_from_rigid(&mat_of(r))))
        .collect::<Vec<_>>();
    let (want, amb) = ref_dqs(&exact, &mesh, &w);
    for k in every_backend_and_mode() {
        let dq = dq_palette_of(k, &rigid);
        let e = rel_errors(&run_dqs(k, &dq, &mesh, &w), &want, Some(&amb));
        // The palette conversion adds its own ≤ 1e-6 to the rotation.
        assert!(e.iter().all(|e| *e <= 2.0 * DQS_BOUND), "{k:?}: {e:?}");
    }
}

// ------------------------------------------------------------------- bit identity

fn check_bits<const K: usize>(rng: &mut Rng, n: usize) {
    let joints = 1 + n % 23;
    let mesh = Mesh::random(rng, n, joints);
    let w = mesh.weights::<K>();
    let rigid = rigid_palette(rng, joints);
    let general = general_palette(rng, joints);
    let scalar = Kernels::with_backend(Backend::Scalar).unwrap();
    let np = normal_palette_of(scalar, &general);
    let dq = dq_palette_of(scalar, &rigid);
    let want = [
        run_lbs(scalar, &rigid, None, &mesh, &w),
        run_lbs(scalar, &general, Some(&np), &mesh, &w),
        run_dqs(scalar, &dq, &mesh, &w),
    ];
    for k in every_backend() {
        let np_k = normal_palette_of(k, &general);
        assert_eq!(np_k, np, "{k:?} normal palette n={joints}");
        let dq_k = dq_palette_of(k, &rigid);
        assert_eq!(dq_k, dq, "{k:?} dq palette n={joints}");
        let got = [
            run_lbs(k, &rigid, None, &mesh, &w),
            run_lbs(k, &general, Some(&np), &mesh, &w),
            run_dqs(k, &dq, &mesh, &w),
        ];
        for (job, (g, w)) in ["lbs", "lbs+np", "dqs"].iter().zip(got.iter().zip(&want)) {
            for (o, (g, w)) in g.iter().zip(w).enumerate() {
                assert_bit_identical(g, w, &format!("{k:?} {job} K={K} n={n} output {o}"));
            }
        }
    }
}

/// Positions alone, with normals, with tangents (each its own SoA chunk loop), with and
/// without a normal palette: each output has the bits of the same output of the run with
/// all three streams, and the streams not given stay unwritten. Tangents take `palette`
/// even when there is a normal palette.
#[test]
fn every_stream_combination_gives_the_bits_of_the_full_run() {
    let mut rng = Rng(41);
    let mesh = Mesh::random(&mut rng, 37, 9);
    let w = mesh.weights::<4>();
    let general = general_palette(&mut rng, 9);
    for k in every_backend_and_mode() {
        let np = normal_palette_of(k, &general);
        for npal in [None, Some(np.as_slice())] {
            let full = run_lbs(k, &general, npal, &mesh, &w);
            for (normals, tangents) in [(false, false), (true, false), (false, true)] {
                let n = mesh.len();
                let mut out = [Soa::<3>::nans(n), Soa::<3>::nans(n), Soa::<3>::nans(n)];
                let [op, on, ot] = &mut out;
                let mut job = LbsJob::new(
                    &general,
                    mesh.joints::<4>(),
                    refs(&w),
                    mesh.pos.vec3s(),
                    op.vec3s_mut(),
                );
                if normals {
                    job = job.with_normals(mesh.nrm.vec3s(), on.vec3s_mut());
                }
                if tangents {
                    job = job.with_tangents(mesh.tan.vec3s(), ot.vec3s_mut());
                }
                job.normal_palette = npal;
                job.run_with(k).unwrap();
                let what = format!("{k:?} normal palette {}", npal.is_some());
                check_subset(&out, &full, normals, tangents, &what);
            }
        }
    }
}

/// The same for DQS (no normal palette there).
#[test]
fn every_dqs_stream_combination_gives_the_bits_of_the_full_run() {
    let mut rng = Rng(43);
    let mesh = Mesh::random(&mut rng, 37, 9);
    let w = mesh.weights::<4>();
    let dq = ref_dq_palette(&rigid_palette(&mut rng, 9));
    for k in every_backend_and_mode() {
        let full = run_dqs(k, &dq, &mesh, &w);
        for (normals, tangents) in [(false, false), (true, false), (false, true)] {
            let n = mesh.len();
            let mut out = [Soa::<3>::nans(n), Soa::<3>::nans(n), Soa::<3>::nans(n)];
            let [op, on, ot] = &mut out;
            let mut job =
                DqsJob::new(&dq, mesh.joints::<4>(), refs(&w), mesh.pos.vec3s(), op.vec3s_mut());
            if normals {
                job = job.with_normals(mesh.nrm.vec3s(), on.vec3s_mut());
            }
            if tangents {
                job = job.with_tangents(mesh.tan.vec3s(), ot.vec3s_mut());
            }
            job.run_with(k).unwrap();
            check_subset(&out, &full, normals, tangents, &format!("{k:?} dqs"));
        }
    }
}

/// Positions always, normals and tangents where given, have the full run's bits; the
/// outputs not given are still NaN (unwritten).
fn check_subset(out: &Out, full: &Out, normals: bool, tangents: bool, what: &str) {
    for (o, given) in [true, normals, tangents].into_iter().enumerate() {
        let what = format!("{what}, normals {normals} tangents {tangents}: output {o}");
        if given {
            assert_bit_identical(&out[o], &full[o], &what);
        } else {
            let n = out[o].len();
            assert!((0..n).all(|v| out[o].row(v).iter().all(|x| x.is_nan())), "{what}");
        }
    }
}

#[test]
fn backends_are_bit_identical() {
    let mut rng = Rng(23);
    for n in LENGTHS.chain([1000, 4099]) {
        check_bits::<1>(&mut rng, n);
        check_bits::<2>(&mut rng, n);
        check_bits::<3>(&mut rng, n);
        check_bits::<4>(&mut rng, n);
        check_bits::<8>(&mut rng, n);
    }
}

#[test]
fn a_vertex_does_not_depend_on_its_position_in_the_batch() {
    let mut rng = Rng(29);
    let mesh = Mesh::random(&mut rng, 37, 9);
    let w = mesh.weights::<4>();
    let rigid = rigid_palette(&mut rng, 9);
    let dq = ref_dq_palette(&rigid);
    for k in every_backend_and_mode() {
        let all = [run_lbs(k, &rigid, None, &mesh, &w), run_dqs(k, &dq, &mesh, &w)];
        for start in [1usize, 5, 20, 36] {
            let mut tail = mesh.clone();
            for s in [&mut tail.pos, &mut tail.nrm, &mut tail.tan] {
                for c in s.c.iter_mut() {
                    c.drain(..start);
                }
            }
            for j in tail.joints.iter_mut() {
                j.drain(..start);
            }
            let wt: [Vec<f32>; 4] = core::array::from_fn(|k| w[k][start..].to_vec());
            let part = [run_lbs(k, &rigid, None, &tail, &wt), run_dqs(k, &dq, &tail, &wt)];
            for (a, p) in all.iter().zip(&part) {
                for (a, p) in a.iter().zip(p) {
                    let mut a = a.clone();
                    for c in a.c.iter_mut() {
                        c.drain(..start);
                    }
                    assert_bit_identical(p, &a, &format!("{k:?} start {start}"));
                }
            }
        }
    }
}

// -------------------------------------------------------------- hand-checked cases

#[test]
fn one_influence_is_the_joint_transform() {
    // Joint 1: 90° about z, then translate (1, 2, 3). (1, 0, 0) ↦ (1, 3, 3).
    let h = core::f64::consts::FRAC_1_SQRT_2;
    let m = reference::trs_to_affine(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::new(h, 0.0, 0.0, h),
        Vec3::new(1.0, 1.0, 1.0),
    );
    let palette = [PaletteMatrix::IDENTITY, record_of(&m)];
    let dq = ref_dq_palette(&palette);
    let pos = Soa::from_rows(&[[1.0f32, 0.0, 0.0]]);
    let j = [1u16];
    let w = [1.0f32];
    for k in every_backend_and_mode() {
        let mut out = Soa::<3>::nans(1);
        LbsJob::new(&palette, [&j[..]], [&w[..]], pos.vec3s(), out.vec3s_mut())
            .run_with(k)
            .unwrap();
        let got = out.row(0);
        assert!(
            (got[0] - 1.0).abs() < 1e-6
                && (got[1] - 3.0).abs() < 1e-6
                && (got[2] - 3.0).abs() < 1e-6,
            "{k:?} {got:?}"
        );
        let mut out = Soa::<3>::nans(1);
        DqsJob::new(&dq, [&j[..]], [&w[..]], pos.vec3s(), out.vec3s_mut()).run_with(k).unwrap();
        let got = out.row(0);
        assert!(
            (got[0] - 1.0).abs() < 1e-6
                && (got[1] - 3.0).abs() < 1e-6
                && (got[2] - 3.0).abs() < 1e-6,
            "{k:?} {got:?}"
        );
    }
}

/// Two joints, the second twisted by 170° about the bone axis x; a ring of vertices weighted
/// half and half. LBS collapses the ring towards the axis (radius |cos 85°| ≈ 0.087), DQS
/// keeps its radius.
#[test]
fn candy_wrapper() {
    let angle = 170f64.to_radians();
    let twist = reference::trs_to_affine(
        Vec3::zero(),
        Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), angle),
        Vec3::new(1.0, 1.0, 1.0),
    );
    let palette = [PaletteMatrix::IDENTITY, record_of(&twist)];
    let dq = dq_palette_of(Kernels::new(), &palette);
    let rows: Vec<[f32; 3]> = (0..24)
        .map(|i| {
            let a = i as f32 * core::f32::consts::TAU / 24.0;
            [0.5, a.cos(), a.sin()]
        })
        .collect();
    let pos = Soa::from_rows(&rows);
    let (j0, j1) = (vec![0u16; 24], vec![1u16; 24]);
    let half = [0.5f32; 24];
    for k in every_backend_and_mode() {
        let radius = |s: &Soa<3>, i: usize| {
            let r = s.row(i);
            (r[1] * r[1] + r[2] * r[2]).sqrt()
        };
        let mut lbs = Soa::<3>::nans(24);
        LbsJob::new(
            &palette,
            [&j0[..], &j1[..]],
            [&half[..], &half[..]],
            pos.vec3s(),
            lbs.vec3s_mut(),
        )
        .run_with(k)
        .unwrap();
        let mut dqs = Soa::<3>::nans(24);
        DqsJob::new(&dq, [&j0[..], &j1[..]], [&half[..], &half[..]], pos.vec3s(), dqs.vec3s_mut())
            .run_with(k)
            .unwrap();
        for i in 0..24 {
            let (rl, rd) = (radius(&lbs, i), radius(&dqs, i));
            assert!(
                (f64::from(rl) - (angle / 2.0).cos().abs()).abs() < 1e-5,
                "{k:?} LBS radius {rl}"
            );
            assert!((rd - 1.0).abs() < 1e-5, "{k:?} DQS radius {rd}");
            assert!((lbs.row(i)[0] - 0.5).abs() < 1e-6 && (dqs.row(i)[0] - 0.5).abs() < 1e-6);
        }
    }
}

/// The antipodality fix: the same joint given as `σ` and `−σ` blends to that joint, whatever
/// the weights.
#[test]
fn antipodal_records_blend_to_the_same_transform() {
    let m = reference::trs_to_affine(
        Vec3::new(1.0, -2.0, 0.5),
        Quat::from_axis_angle(Vec3::new(0.0, 1.0, 0.0), 2.0),
        Vec3::new(1.0, 1.0, 1.0),
    );
    let d = reference::dual_quat_from_rigid(&m);
    let palette = [dq_record(&d), dq_record(&-d)];
    let pos = Soa::from_rows(&[[1.0f32, 2.0, 3.0]; 3]);
    let want = reference::transform_point3(&m, Vec3::new(1.0, 2.0, 3.0));
    let (j0, j1) = (vec![0u16; 3], vec![1u16; 3]);
    let (w0, w1) = (vec![0.3f32, 0.5, 0.9], vec![0.7f32, 0.5, 0.1]);
    for k in every_backend_and_mode() {
        let mut out = Soa::<3>::nans(3);
        DqsJob::new(&palette, [&j0[..], &j1[..]], [&w0[..], &w1[..]], pos.vec3s(), out.vec3s_mut())
            .run_with(k)
            .unwrap();
        for i in 0..3 {
            assert!(v3(&out, i).max_abs_diff(want) < 1e-5, "{k:?} {i}: {:?}", out.row(i));
        }
    }
}

#[test]
fn nan_weights_give_nan_outputs() {
    let mut rng = Rng(31);
    let mesh = Mesh::random(&mut rng, 40, 6);
    let mut w = mesh.weights::<4>();
    let bad = [0usize, 7, 16, 17, 39];
    for (i, &v) in bad.iter().enumerate() {
        w[i % 4][v] = f32::NAN;
    }
    let rigid = rigid_palette(&mut rng, 6);
    let dq = ref_dq_palette(&rigid);
    for k in every_backend_and_mode() {
        for out in [run_lbs(k, &rigid, None, &mesh, &w), run_dqs(k, &dq, &mesh, &w)] {
            for v in 0..40 {
                for o in &out {
                    let nan = o.row(v).iter().all(|x| x.is_nan());
                    let fin = o.row(v).iter().all(|x| x.is_finite());
                    assert!(
                        if bad.contains(&v) { nan } else { fin },
                        "{k:?} vertex {v}: {:?}",
                        o.row(v)
                    );
                }
            }
        }
    }
}

/// NaN palette entries reach the vertices that name their joint, in any slot (a weight of 0
/// too: `0·NaN`), and only those. LBS blends the matrices entry by entry and does not
/// normalise, so NaN in joint 3's translation x reaches only position x, and NaN in joint
/// 5's `m11` only the y components (normals and tangents included); DQS normalises the
/// blend, so NaN in joint 3's record makes every output of its vertices NaN.
#[test]
fn nan_palette_entries_reach_only_the_vertices_that_name_their_joint() {
    let mut rng = Rng(37);
    let mesh = Mesh::random(&mut rng, 60, 6);
    let mut w = mesh.weights::<4>();
    for v in (0..60).step_by(7) {
        w[3][v] = 0.0;
    }
    let names = |v: usize, j: u16| (0..4).any(|k| mesh.joints[k][v] == j);
    assert!((0..60).any(|v| !names(v, 3) && !names(v, 5)) && (0..60).any(|v| names(v, 3)));
    let mut palette = general_palette(&mut rng, 6);
    let mut a = palette[3].affine();
    a[9] = f32::NAN;
    palette[3] = PaletteMatrix::from_affine(a);
    let mut a = palette[5].affine();
    a[4] = f32::NAN;
    palette[5] = PaletteMatrix::from_affine(a);
    let mut dq = ref_dq_palette(&rigid_palette(&mut rng, 6));
    dq[3].0[1] = f32::NAN;
    for k in every_backend_and_mode() {
        let out = run_lbs(k, &palette, None, &mesh, &w);
        for v in 0..60 {
            let (j3, j5) = (names(v, 3), names(v, 5));
            let want = [[j3, j5, false], [false, j5, false], [false, j5, false]];
            for (o, want) in out.iter().zip(want) {
                let got = o.row(v).map(f32::is_nan);
                assert_eq!(got, want, "LBS {k:?} vertex {v}: {:?}", o.row(v));
                assert!(o.row(v).iter().all(|x| x.is_nan() || x.is_finite()));
            }
        }
        let out = run_dqs(k, &dq, &mesh, &w);
        for v in 0..60 {
            for o in &out {
                let row = o.row(v);
                let ok = if names(v, 3) {
                    row.iter().all(|x| x.is_nan())
                } else {
                    row.iter().all(|x| x.is_finite())
                };
                assert!(ok, "DQS {k:?} vertex {v}: {row:?}");
            }
        }
    }
}

/// `DualQuatPaletteJob` keeps only the rigid part: of a palette with uniform, non-uniform and
/// mirrored scales and shears it gives unit dual quaternions (`|r| = 1`, `r·d = 0`) that
/// carry the palette's translation exactly (`t = 2·vec(d r*)`), with the rotation of the
/// reference's `dual_quat_from_rigid` on the same matrix (away from ties in Shepperd's
/// choice, where f32 and f64 may pick different candidates).
#[test]
fn dual_quat_palette_of_scaled_or_sheared_entries_is_rigid() {
    let mut rng = Rng(41);
    let n = 600;
    let palette: Vec<PaletteMatrix> = (0..n)
        .map(|i| {
            let q = Quat::from_xyzw(rng.unit_quat());
            let t = [0; 3].map(|_| rng.uniform(-10.0, 10.0));
            let s = match i % 3 {
                0 => [rng.uniform(0.3, 3.0); 3],
                _ => [0; 3].map(|_| rng.uniform(0.3, 3.0) * if i % 5 == 0 { -1.0 } else { 1.0 }),
            };
            let mut lin = q.to_mat3().m;
            for row in &mut lin {
                for (c, x) in row.iter_mut().enumerate() {
                    *x *= s[c];
                }
            }
            if i % 4 == 1 {
                // A shear: column 1 += 0.4 · column 0.
                let sh = rng.uniform(-0.4, 0.4);
                for row in &mut lin {
                    row[1] += sh * row[0];
                }
            }
            let mut a = [0.0f32; 12];
            for c in 0..3 {
                for r in 0..3 {
                    a[3 * c + r] = lin[r][c] as f32;
                }
                a[9 + c] = t[c] as f32;
            }
            PaletteMatrix::from_affine(a)
        })
        .collect();
    let (mut compared, mut skipped) = (0, 0);
    for k in every_backend_and_mode() {
        let dq = dq_palette_of(k, &palette);
        for (j, (g, p)) in dq.iter().zip(&palette).enumerate() {
            let g = dq_of(g);
            let (r, d) = (g.real, g.dual);
            let t = reference::affine_translation(&mat_of(p));
            let tl = 1.0 + t.length();
            assert!((r.dot(r).sqrt() - 1.0).abs() <= 1e-6, "{k:?} {j}: |r|² = {}", r.dot(r));
            assert!(r.dot(d).abs() <= 1e-6 * tl, "{k:?} {j}: r·d = {:e}", r.dot(d));
            let tt = d * r.conjugate();
            let got_t = Vec3::new(2.0 * tt.x, 2.0 * tt.y, 2.0 * tt.z);
            assert!(got_t.max_abs_diff(t) <= 2e-6 * tl, "{k:?} {j}: {got_t:?} vs {t:?}");
            let m = p.affine().map(f64::from);
            let mut cands = [m[0] + m[4] + m[8], m[0], m[4], m[8]];
            cands.sort_by(|a, b| b.total_cmp(a));
            if cands[0] - cands[1] < 1e-5 {
                skipped += 1;
                continue;
            }
            compared += 1;
            let want = reference::dual_quat_from_rigid(&mat_of(p)).real;
            let e = r.max_abs_diff(want).min(r.max_abs_diff(-want));
            assert!(e <= 1e-6, "{k:?} {j}: rotation {e:e}");
        }
    }
    assert!(compared > 10 * skipped, "{compared} compared, {skipped} near a tie");
}

/// A uniform scale is not dropped either: `mat3_to_quat`'s `1 + trace` does not scale with the
/// matrix, so `DualQuatPaletteJob` of `s·Rz(90°)` gives the unit quaternion of a different
/// angle, as the job's rustdoc says: `2·Rz(90°)` gives the real part `(0, 0, 0.8, 0.6)`
/// (106.26° about z), `0.5·Rz(90°)` gives `(0, 0, 2/√13, 3/√13) ≈ (0, 0, 0.5547, 0.8321)`
/// (67.38°). Rotations by 0 and π come through a positive uniform scale unchanged (`2·I`
/// gives the identity, `2·Rz(180°)` gives `(0, 0, 1, 0)`). The translation is kept in every
/// case. Every backend and mode, and the f64 reference's `dual_quat_from_rigid`.
#[test]
fn dual_quat_palette_distorts_the_rotation_of_a_uniformly_scaled_matrix() {
    let affine = |l: [f32; 9]| {
        let mut a = [0.0; 12];
        a[..9].copy_from_slice(&l);
        a[9..].copy_from_slice(&[1.0, -2.0, 3.0]);
        PaletteMatrix::from_affine(a)
    };
    // Column-major linear parts: s·Rz(90°) takes x to s·y and y to −s·x.
    let rz90 = |s: f32| affine([0.0, s, 0.0, -s, 0.0, 0.0, 0.0, 0.0, s]);
    let palette = [
        rz90(2.0),
        rz90(0.5),
        affine([2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0]),
        affine([-2.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 2.0]),
        rz90(1.0),
    ];
    let h = core::f64::consts::FRAC_1_SQRT_2;
    let want: [[f64; 4]; 5] = [
        [0.0, 0.0, 0.8, 0.6],
        [0.0, 0.0, 2.0 / 13f64.sqrt(), 3.0 / 13f64.sqrt()],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, h, h],
    ];
    let t = Vec3::new(1.0, -2.0, 3.0);
    // The f64 reference does the same.
    for (p, w) in palette.iter().zip(&want) {
        let real = reference::dual_quat_from_rigid(&mat_of(p)).real;
        assert!(real.max_abs_diff(Quat::from_xyzw(*w)) <= 1e-12, "reference: {real:?}");
    }
    for k in every_backend_and_mode() {
        let dq = dq_palette_of(k, &palette);
        for (j, (g, w)) in dq.iter().zip(&want).enumerate() {
            let g = dq_of(g);
            let e = g.real.max_abs_diff(Quat::from_xyzw(*w));
            assert!(e <= 1e-6, "{k:?} {j}: real part {:?}, want {w:?}", g.real);
            let tt = g.dual * g.real.conjugate();
            let got_t = Vec3::new(2.0 * tt.x, 2.0 * tt.y, 2.0 * tt.z);
            assert!(got_t.max_abs_diff(t) <= 4e-6, "{k:?} {j}: translation {got_t:?}");
        }
        // The angles: 2·atan2(|v|, w).
        let angle = |j: usize| 2.0 * f64::from(dq[j].real()[2]).atan2(f64::from(dq[j].real()[3]));
        assert!((angle(0).to_degrees() - 106.26).abs() < 0.01, "{k:?}: {}", angle(0).to_degrees());
        assert!((angle(1).to_degrees() - 67.38).abs() < 0.01, "{k:?}: {}", angle(1).to_degrees());
    }
}

/// The normal palette is the cofactor matrix over the determinant: a singular linear part
/// (rank 2, rank 1, zero, and columns `a, b, a + b` with every entry non-zero, all exactly
/// singular in f32) gives ±∞ or NaN in every linear entry (`c/0`, `0/0`), never a panic;
/// the translation and spare entries stay zero, the palette itself is the model matrix, and
/// a regular neighbour in the same chunk is unaffected.
#[test]
fn a_singular_palette_gives_a_non_finite_normal_matrix() {
    let id_t = |l: [f32; 9]| -> [f32; 12] {
        let mut a = [0.0; 12];
        a[..9].copy_from_slice(&l);
        a[9..].copy_from_slice(&[1.0, -2.0, 3.0]);
        a
    };
    let singular = [
        id_t([1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0]),
        id_t([1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0]),
        id_t([0.0; 9]),
        id_t([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 5.0, 7.0, 9.0]),
    ];
    let regular = id_t([0.0, 2.0, 0.0, -3.0, 0.0, 0.0, 0.0, 0.0, 4.0]);
    let mut rows = Vec::new();
    for _ in 0..5 {
        rows.extend(singular);
        rows.push(regular);
    }
    let palette: Vec<PaletteMatrix> = rows.iter().map(|a| PaletteMatrix::from_affine(*a)).collect();
    let want = reference::normal_matrix(&reference::affine_linear(&mat_of(&palette[4])));
    for k in every_backend_and_mode() {
        let np = normal_palette_of(k, &palette);
        for (i, r) in np.iter().enumerate() {
            let a = r.affine();
            assert_eq!(&r.0[9..], &[0.0; 7], "{k:?} {i}: translation and spare entries");
            if i % 5 == 4 {
                let got = reference::affine_linear(&mat_of(r));
                assert!(got.max_abs_diff(&want) <= 1e-6, "{k:?} {i}: {a:?}");
            } else {
                assert!(a[..9].iter().all(|x| !x.is_finite()), "{k:?} {i}: {a:?}");
            }
        }
    }
}

#[test]
fn zero_weights_give_nan_in_dqs_and_zero_in_lbs() {
    let palette = [PaletteMatrix::IDENTITY];
    let dq = [PaletteDualQuat::IDENTITY];
    let pos = Soa::from_rows(&[[1.0f32, 2.0, 3.0]]);
    let (j, w) = ([0u16], [0.0f32]);
    for k in every_backend_and_mode() {
        let mut out = Soa::<3>::nans(1);
        LbsJob::new(&palette, [&j[..]], [&w[..]], pos.vec3s(), out.vec3s_mut())
            .run_with(k)
            .unwrap();
        assert_eq!(out.row(0), [0.0; 3]);
        let mut out = Soa::<3>::zeros(1);
        DqsJob::new(&dq, [&j[..]], [&w[..]], pos.vec3s(), out.vec3s_mut()).run_with(k).unwrap();
        assert!(out.row(0).iter().all(|x| x.is_nan()), "{k:?}");
    }
}

// --------------------------------------------------------------- strided streams

#[test]
fn strided_streams_give_the_same_bits_as_soa() {
    let mut rng = Rng(37);
    let n = 53;
    let mesh = Mesh::random(&mut rng, n, 11);
    let w = mesh.weights::<4>();
    let rigid = rigid_palette(&mut rng, 11);
    let dq = ref_dq_palette(&rigid);
    // Interleaved input: [p n t pad] per vertex, stride 10, starting at 1.
    let stride = 10;
    let mut vb = vec![0.0f32; 1 + n * stride];
    for v in 0..n {
        for (o, s) in [&mesh.pos, &mesh.nrm, &mesh.tan].iter().enumerate() {
            let r = s.row(v);
            vb[1 + v * stride + 3 * o..][..3].copy_from_slice(&r);
        }
    }
    for k in every_backend_and_mode() {
        for dqs in [false, true] {
            let want =
                if dqs { run_dqs(k, &dq, &mesh, &w) } else { run_lbs(k, &rigid, None, &mesh, &w) };
            let mut ob = vec![f32::NAN; n * stride];
            {
                let [op, on, ot] = StridedMut::interleaved(&mut ob, stride, n, [0, 3, 6]).unwrap();
                let s = |o: usize| Strided::new(&vb, 1 + 3 * o, stride, n).unwrap();
                if dqs {
                    DqsJob::new(&dq, mesh.joints::<4>(), refs(&w), s(0), op)
                        .with_normals(s(1), on)
                        .with_tangents(s(2), ot)
                        .run_with(k)
                        .unwrap();
                } else {
                    LbsJob::new(&rigid, mesh.joints::<4>(), refs(&w), s(0), op)
                        .with_normals(s(1), on)
                        .with_tangents(s(2), ot)
                        .run_with(k)
                        .unwrap();
                }
            }
            for (o, want) in want.iter().enumerate() {
                let got: Vec<[f32; 3]> =
                    (0..n).map(|v| ob[v * stride + 3 * o..][..3].try_into().unwrap()).collect();
                assert_bit_identical(
                    &Soa::from_rows(&got),
                    want,
                    &format!("{k:?} dqs={dqs} output {o}"),
                );
            }
            for v in 0..n {
                assert!(ob[v * stride + 9].is_nan(), "padding written");
            }
        }
    }
}

#[test]
fn strided_layout_errors() {
    let mut data = vec![0.0f32; 30];
    let bad_stride = Error::InvalidArgument {
        what: "a strided vertex stream needs a stride of at least 3 floats",
    };
    let past_end =
        Error::InvalidArgument { what: "a strided vertex stream runs past the end of its data" };
    assert_eq!(Strided::new(&data, 0, 2, 5).unwrap_err(), bad_stride);
    assert_eq!(Strided::new(&data, 0, 10, 4).unwrap_err(), past_end);
    assert_eq!(Strided::new(&data, 8, 10, 3).unwrap_err(), past_end);
    assert_eq!(Strided::new(&data, usize::MAX, 10, 3).unwrap_err(), past_end);
    assert_eq!(Strided::new(&data, 0, usize::MAX, 3).unwrap_err(), past_end);
    assert!(Strided::new(&data, 0, 10, 3).is_ok() && Strided::new(&data, 27, 10, 1).is_ok());
    assert!(Strided::new(&data, 100, 10, 0).is_ok(), "an empty stream fits anywhere");
    assert_eq!(StridedMut::new(&mut data, 0, 2, 5).unwrap_err(), bad_stride);
    assert_eq!(StridedMut::new(&mut data, 28, 3, 1).unwrap_err(), past_end);
    assert_eq!(StridedMut::interleaved(&mut data, 6, 5, [0, 4]).unwrap_err(), past_end);
    assert!(StridedMut::interleaved(&mut data, 6, 5, [0, 3]).is_ok());
}

// -------------------------------------------------------------- validation errors

/// A small valid setup: 5 vertices, 3 joints; each error test breaks one thing.
struct Setup {
    palette: Vec<PaletteMatrix>,
    dq: Vec<PaletteDualQuat>,
    pos: Soa<3>,
    short: Soa<3>,
    joints: [Vec<u16>; 2],
    weights: [Vec<f32>; 2],
}

fn setup() -> Setup {
    let mut rng = Rng(3);
    let palette = rigid_palette(&mut rng, 3);
    Setup {
        dq: ref_dq_palette(&palette),
        palette,
        pos: Soa::from_rows(&[[1.0, 2.0, 3.0]; 5]),
        short: Soa::from_rows(&[[1.0, 2.0, 3.0]; 4]),
        joints: [vec![0, 1, 2, 1, 0], vec![2, 2, 1, 0, 1]],
        weights: [vec![0.5; 5], vec![0.5; 5]],
    }
}

fn lm(what: &'static str, expected: usize, found: usize) -> Error {
    Error::LengthMismatch { what, expected, found }
}

/// Runs `f` on a NaN-filled output of 5 (or `short`: 4) vectors and checks it failed with
/// `err` and wrote nothing.
fn expect_err(err: Error, f: impl FnOnce(quatlanes::Vec3sMut<'_>) -> Result<(), Error>) {
    let mut out = Soa::<3>::nans(5);
    assert_eq!(f(out.vec3s_mut()), Err(err));
    assert!(out.c.iter().flatten().all(|x| x.is_nan()), "written despite the error");
}

fn jw(s: &Setup) -> ([&[u16]; 2], [&[f32]; 2]) {
    ([&s.joints[0], &s.joints[1]], [&s.weights[0], &s.weights[1]])
}

#[test]
fn a_valid_setup_runs() {
    let s = setup();
    let (j, w) = jw(&s);
    let mut out = Soa::<3>::nans(5);
    LbsJob::new(&s.palette, j, w, s.pos.vec3s(), out.vec3s_mut()).run().unwrap();
    assert!(out.c.iter().flatten().all(|x| x.is_finite()));
    DqsJob::new(&s.dq, j, w, s.pos.vec3s(), out.vec3s_mut()).run().unwrap();
}

#[test]
fn error_no_influences() {
    let s = setup();
    let err = Error::InvalidArgument { what: "skinning needs at least one influence per vertex" };
    expect_err(err, |o| LbsJob::<0>::new(&s.palette, [], [], s.pos.vec3s(), o).run());
    expect_err(err, |o| DqsJob::<0>::new(&s.dq, [], [], s.pos.vec3s(), o).run());
}

#[test]
fn error_out_positions_length() {
    let s = setup();
    let (j, w) = jw(&s);
    let mut out = Soa::<3>::nans(4);
    assert_eq!(
        LbsJob::new(&s.palette, j, w, s.pos.vec3s(), out.vec3s_mut()).run(),
        Err(lm("out_positions", 5, 4))
    );
    assert_eq!(
        DqsJob::new(&s.dq, j, w, s.pos.vec3s(), out.vec3s_mut()).run(),
        Err(lm("out_positions", 5, 4))
    );
    assert!(out.c.iter().flatten().all(|x| x.is_nan()));
}

#[test]
fn error_normals_length() {
    let s = setup();
    let (j, w) = jw(&s);
    let mut on = Soa::<3>::nans(5);
    expect_err(lm("normals", 5, 4), |o| {
        LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o)
            .with_normals(s.short.vec3s(), on.vec3s_mut())
            .run()
    });
    expect_err(lm("normals", 5, 4), |o| {
        DqsJob::new(&s.dq, j, w, s.pos.vec3s(), o)
            .with_normals(s.short.vec3s(), on.vec3s_mut())
            .run()
    });
}

#[test]
fn error_out_normals_length() {
    let s = setup();
    let (j, w) = jw(&s);
    let mut on = Soa::<3>::nans(4);
    expect_err(lm("out_normals", 5, 4), |o| {
        LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o)
            .with_normals(s.pos.vec3s(), on.vec3s_mut())
            .run()
    });
    expect_err(lm("out_normals", 5, 4), |o| {
        DqsJob::new(&s.dq, j, w, s.pos.vec3s(), o).with_normals(s.pos.vec3s(), on.vec3s_mut()).run()
    });
}

#[test]
fn error_tangents_length() {
    let s = setup();
    let (j, w) = jw(&s);
    let mut ot = Soa::<3>::nans(5);
    expect_err(lm("tangents", 5, 4), |o| {
        LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o)
            .with_tangents(s.short.vec3s(), ot.vec3s_mut())
            .run()
    });
    expect_err(lm("tangents", 5, 4), |o| {
        DqsJob::new(&s.dq, j, w, s.pos.vec3s(), o)
            .with_tangents(s.short.vec3s(), ot.vec3s_mut())
            .run()
    });
}

#[test]
fn error_out_tangents_length() {
    let s = setup();
    let (j, w) = jw(&s);
    let mut ot = Soa::<3>::nans(4);
    expect_err(lm("out_tangents", 5, 4), |o| {
        LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o)
            .with_tangents(s.pos.vec3s(), ot.vec3s_mut())
            .run()
    });
    expect_err(lm("out_tangents", 5, 4), |o| {
        DqsJob::new(&s.dq, j, w, s.pos.vec3s(), o)
            .with_tangents(s.pos.vec3s(), ot.vec3s_mut())
            .run()
    });
}

#[test]
fn error_joints_slot_length() {
    let s = setup();
    let (_, w) = jw(&s);
    let j = [&s.joints[0][..], &s.joints[1][..4]];
    expect_err(lm("joints[1]", 5, 4), |o| LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o).run());
    expect_err(lm("joints[1]", 5, 4), |o| DqsJob::new(&s.dq, j, w, s.pos.vec3s(), o).run());
}

#[test]
fn error_weights_slot_length() {
    let s = setup();
    let (j, _) = jw(&s);
    let w = [&s.weights[0][..3], &s.weights[1][..]];
    expect_err(lm("weights[0]", 5, 3), |o| LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o).run());
    expect_err(lm("weights[0]", 5, 3), |o| DqsJob::new(&s.dq, j, w, s.pos.vec3s(), o).run());
}

#[test]
fn error_normal_palette_length() {
    let s = setup();
    let (j, w) = jw(&s);
    expect_err(lm("normal_palette", 3, 2), |o| {
        LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o).with_normal_palette(&s.palette[..2]).run()
    });
}

/// The index check at the top of the `u16` range: 65 535 is the last valid index of a
/// 65 536-entry palette and out of range for a 65 535-entry one; any index fits a longer
/// palette.
#[test]
fn joint_indices_at_the_u16_limit() {
    let pos = Soa::<3>::from_rows(&[[1.0, 2.0, 3.0]; 3]);
    let joints: [&[u16]; 1] = [&[0, 65_535, 7]];
    let weights: [&[f32]; 1] = [&[1.0; 3]];
    for (palette_len, ok) in [(65_534, false), (65_535, false), (65_536, true), (70_000, true)] {
        let palette = vec![PaletteMatrix::IDENTITY; palette_len];
        let mut out = Soa::<3>::nans(3);
        let r = LbsJob::new(&palette, joints, weights, pos.vec3s(), out.vec3s_mut()).run();
        let want = if ok {
            Ok(())
        } else {
            Err(Error::JointIndexOutOfRange { vertex: 1, influence: 0, joint: 65_535 })
        };
        assert_eq!(r, want, "palette of {palette_len}");
        if ok {
            assert_eq!(out.row(1), [1.0, 2.0, 3.0], "palette of {palette_len}");
        }
    }
}

#[test]
fn error_joint_index_out_of_range() {
    let mut s = setup();
    s.joints[1][3] = 3;
    s.joints[0][4] = 9;
    s.joints[1][4] = 700;
    let (j, w) = jw(&s);
    let err = Error::JointIndexOutOfRange { vertex: 3, influence: 1, joint: 3 };
    expect_err(err, |o| LbsJob::new(&s.palette, j, w, s.pos.vec3s(), o).run());
    expect_err(err, |o| DqsJob::new(&s.dq, j, w, s.pos.vec3s(), o).run());
    // An empty palette: the first slot of the first vertex.
    let err = Error::JointIndexOutOfRange { vertex: 0, influence: 0, joint: 0 };
    expect_err(err, |o| LbsJob::new(&[], j, w, s.pos.vec3s(), o).run());
    expect_err(err, |o| DqsJob::new(&[], j, w, s.pos.vec3s(), o).run());
    // Lengths are checked before indices.
    let mut out = Soa::<3>::nans(4);
    assert_eq!(
        LbsJob::new(&s.palette, j, w, s.pos.vec3s(), out.vec3s_mut()).run(),
        Err(lm("out_positions", 5, 4))
    );
}

#[test]
fn error_skinning_palette_lengths() {
    let m = Soa::<12>::from_rows(&[PaletteMatrix::IDENTITY.affine(); 4]);
    let short = Soa::<12>::from_rows(&[PaletteMatrix::IDENTITY.affine(); 3]);
    let nan = PaletteMatrix([f32::NAN; 16]);
    let (mut p4, mut p3) = (vec![nan; 4], vec![nan; 3]);
    let untouched = |p: &[PaletteMatrix]| p.iter().all(|r| r.0.iter().all(|x| x.is_nan()));
    assert_eq!(
        SkinningPaletteJob::new(m.affines(), short.affines(), &mut p4).run(),
        Err(lm("inverse_binds", 4, 3))
    );
    assert_eq!(
        SkinningPaletteJob::new(m.affines(), m.affines(), &mut p3).run(),
        Err(lm("palette", 4, 3))
    );
    assert_eq!(
        SkinningPaletteJob::new(m.affines(), m.affines(), &mut p4)
            .with_normal_palette(&mut p3)
            .run(),
        Err(lm("normal_palette", 4, 3))
    );
    assert!(untouched(&p4) && untouched(&p3));
}

#[test]
fn error_dual_quat_palette_length() {
    let palette = [PaletteMatrix::IDENTITY; 4];
    let mut out = [PaletteDualQuat([f32::NAN; 8]); 3];
    assert_eq!(
        DualQuatPaletteJob { palette: &palette, dual_quats: &mut out }.run(),
        Err(lm("dual_quats", 4, 3))
    );
    assert!(out.iter().all(|r| r.0.iter().all(|x| x.is_nan())));
}

#[test]
fn empty_batches_are_fine() {
    let palette: [PaletteMatrix; 0] = [];
    let e: [f32; 0] = [];
    let j: [u16; 0] = [];
    let mut o = ([0.0f32; 0], [0.0f32; 0], [0.0f32; 0]);
    for k in every_backend_and_mode() {
        let out = quatlanes::Vec3sMut::new(&mut o.0, &mut o.1, &mut o.2).unwrap();
        LbsJob::new(&palette, [&j[..]; 4], [&e[..]; 4], Vec3s::new(&e, &e, &e).unwrap(), out)
            .run_with(k)
            .unwrap();
    }
    let _ = Mode::Fast;
}
