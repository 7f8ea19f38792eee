//! The batched transform kernels — TRS → affine, points and directions by 3×4, 4×4 and 2D
//! homogeneous matrices — against the f64 reference, on every backend and in both modes.

use crate::common;

use common::soa::{LENGTHS, Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::{self, Mat3, Mat4, Quat, Vec2, Vec3};
use quatlanes::{Backend, Error, Kernels};

// ---------------------------------------------------------------------------------------
// Conversions and error measures.

fn note(k: Kernels) -> String {
    format!("{} {:?}", k.backend().name(), k.precision())
}

fn vec64(r: [f32; 3]) -> Vec3<f64> {
    Vec3::from_array(r.map(f64::from))
}

/// The 4×4 matrix of a 3×4 affine's column-major entries (bottom row `0 0 0 1`).
fn affine64(a: [f32; 12]) -> Mat4<f64> {
    let a = a.map(f64::from);
    let linear = Mat3::from_cols([[a[0], a[1], a[2]], [a[3], a[4], a[5]], [a[6], a[7], a[8]]]);
    reference::affine_from_linear_translation(linear, Vec3::new(a[9], a[10], a[11]))
}

/// A 4×4 matrix from its 16 column-major entries.
fn mat4_64(a: [f32; 16]) -> Mat4<f64> {
    let a = a.map(f64::from);
    Mat4::from_cols(core::array::from_fn(|c| core::array::from_fn(|r| a[4 * c + r])))
}

/// A homogeneous 2D (3×3) matrix from its column-major entries.
fn mat3_64(a: [f32; 9]) -> Mat3<f64> {
    let a = a.map(f64::from);
    Mat3::from_cols([[a[0], a[1], a[2]], [a[3], a[4], a[5]], [a[6], a[7], a[8]]])
}

/// `|got − want|`, infinite if either is NaN (so NaNs never hide).
fn err(got: f32, want: f64) -> f64 {
    let d = (f64::from(got) - want).abs();
    if d.is_nan() { f64::INFINITY } else { d }
}

/// `Σ_j |m_rj v_j|` over a row of `m` and the homogeneous `v`: the scale of the bound.
fn row_scale<const N: usize>(m: &[[f64; N]; N], r: usize, v: [f64; N]) -> f64 {
    (0..N).map(|j| (m[r][j] * v[j]).abs()).sum()
}

// ---------------------------------------------------------------------------------------
// Inputs.

fn uniform_rows<const K: usize>(rng: &mut Rng, n: usize, h: f64) -> Soa<K> {
    let rows: Vec<[f32; K]> = (0..n).map(|_| [0; K].map(|_| rng.uniform(-h, h) as f32)).collect();
    Soa::from_rows(&rows)
}

fn unit_quats(rng: &mut Rng, n: usize) -> Soa<4> {
    let rows: Vec<[f32; 4]> = (0..n).map(|_| rng.unit_quat().map(|c| c as f32)).collect();
    Soa::from_rows(&rows)
}

/// 4×4 matrices: random entries, and in one of two a bottom row `0 0 0 1` (affine).
fn mat4s(rng: &mut Rng, n: usize) -> Soa<16> {
    let mut m = uniform_rows::<16>(rng, n, 10.0);
    for i in (0..n).step_by(2) {
        for (c, v) in [(3, 0.0), (7, 0.0), (11, 0.0), (15, 1.0)] {
            m.c[c][i] = v;
        }
    }
    m
}

// ---------------------------------------------------------------------------------------
// Running the kernels.

fn trs(k: Kernels, t: &Soa<3>, r: &Soa<4>, s: &Soa<3>) -> Soa<12> {
    let mut out = Soa::nans(t.len());
    k.trs_to_affine(t.vec3s(), r.quats(), s.vec3s(), out.affines_mut()).unwrap();
    out
}

/// Points and directions by 3×4 affines.
fn affine_apply(k: Kernels, m: &Soa<12>, p: &Soa<3>) -> [Soa<3>; 2] {
    let mut out = [Soa::nans(p.len()), Soa::nans(p.len())];
    k.transform_points(m.affines(), p.vec3s(), out[0].vec3s_mut()).unwrap();
    k.transform_directions(m.affines(), p.vec3s(), out[1].vec3s_mut()).unwrap();
    out
}

/// Points and directions by one 3×4 affine for the whole batch.
fn broadcast_apply(k: Kernels, m: &[f32; 12], p: &Soa<3>) -> [Soa<3>; 2] {
    let mut out = [Soa::nans(p.len()), Soa::nans(p.len())];
    k.transform_points_broadcast(m, p.vec3s(), out[0].vec3s_mut()).unwrap();
    k.transform_directions_broadcast(m, p.vec3s(), out[1].vec3s_mut()).unwrap();
    out
}

/// Points (with the perspective divide) and directions by 4×4 matrices.
fn mat4_apply(k: Kernels, m: &Soa<16>, p: &Soa<3>) -> [Soa<3>; 2] {
    let mut out = [Soa::nans(p.len()), Soa::nans(p.len())];
    k.transform_points_mat4(m.mat4s(), p.vec3s(), out[0].vec3s_mut()).unwrap();
    k.transform_directions_mat4(m.mat4s(), p.vec3s(), out[1].vec3s_mut()).unwrap();
    out
}

/// 2D points and directions by homogeneous 3×3 matrices.
fn apply_2d(k: Kernels, m: &Soa<9>, p: &Soa<2>) -> [Soa<2>; 2] {
    let mut out = [Soa::nans(p.len()), Soa::nans(p.len())];
    k.transform_points_2d(m.mat3s(), p.vec2s(), out[0].vec2s_mut()).unwrap();
    k.transform_directions_2d(m.mat3s(), p.vec2s(), out[1].vec2s_mut()).unwrap();
    out
}

// ---------------------------------------------------------------------------------------
// Errors against the reference, each relative to its stated scale.

/// TRS → affine: linear entries relative to `|s_j|` of their column; the translation must
/// be exact.
fn trs_error(k: Kernels, t: &Soa<3>, r: &Soa<4>, s: &Soa<3>) -> f64 {
    let out = trs(k, t, r, s);
    let mut e = 0.0f64;
    for i in 0..t.len() {
        let q = Quat::from_xyzw(r.row(i).map(f64::from));
        let sv = vec64(s.row(i));
        let want = reference::trs_to_affine(vec64(t.row(i)), q, sv).m;
        let got = out.row(i);
        let sj = sv.to_array();
        for c in 0..3 {
            for row in 0..3 {
                e = e.max(err(got[3 * c + row], want[row][c]) / sj[c].abs().max(f64::MIN_POSITIVE));
            }
        }
        assert_eq!(got[9..], t.row(i), "{}: translation copied exactly", note(k));
    }
    e
}

/// Points and directions by affines, relative to `Σ_j |m_ij p_j| + |t_i|`.
fn affine_errors(k: Kernels, m: &Soa<12>, p: &Soa<3>) -> [f64; 2] {
    let [pts, dirs] = affine_apply(k, m, p);
    let mut e = [0.0f64; 2];
    for i in 0..p.len() {
        let mi = affine64(m.row(i));
        let v = vec64(p.row(i));
        let (wp, wd) = (
            reference::transform_point3(&mi, v).to_array(),
            reference::transform_direction3(&mi, v).to_array(),
        );
        let (hp, hd) = ([v.x, v.y, v.z, 1.0], [v.x, v.y, v.z, 0.0]);
        for r in 0..3 {
            let (sp, sd) = (row_scale(&mi.m, r, hp), row_scale(&mi.m, r, hd));
            e[0] = e[0].max(err(pts.c[r][i], wp[r]) / sp.max(f64::MIN_POSITIVE));
            e[1] = e[1].max(err(dirs.c[r][i], wd[r]) / sd.max(f64::MIN_POSITIVE));
        }
    }
    e
}

/// Points by 4×4 with the divide, relative to `(S_i + |out_i| S_w) / |w'|`; directions
/// relative to `Σ_j |m_ij d_j|`.
fn mat4_errors(k: Kernels, m: &Soa<16>, p: &Soa<3>) -> [f64; 2] {
    let [pts, dirs] = mat4_apply(k, m, p);
    let mut e = [0.0f64; 2];
    for i in 0..p.len() {
        let mi = mat4_64(m.row(i));
        let v = vec64(p.row(i));
        let h = [v.x, v.y, v.z, 1.0];
        let [x, y, z, w] = mi.mul_array(h);
        let want = [x / w, y / w, z / w];
        let wd = reference::transform_direction3(&mi, v).to_array();
        let sw = row_scale(&mi.m, 3, h);
        for r in 0..3 {
            let scale = (row_scale(&mi.m, r, h) + want[r].abs() * sw) / w.abs();
            e[0] = e[0].max(err(pts.c[r][i], want[r]) / scale.max(f64::MIN_POSITIVE));
            let sd = row_scale(&mi.m, r, [v.x, v.y, v.z, 0.0]);
            e[1] = e[1].max(err(dirs.c[r][i], wd[r]) / sd.max(f64::MIN_POSITIVE));
        }
    }
    e
}

/// 2D points and directions, relative to `Σ_j |m_ij p_j|` (with the translation term for
/// points).
fn errors_2d(k: Kernels, m: &Soa<9>, p: &Soa<2>) -> [f64; 2] {
    let [pts, dirs] = apply_2d(k, m, p);
    let mut e = [0.0f64; 2];
    for i in 0..p.len() {
        let mi = mat3_64(m.row(i));
        let v = Vec2::new(f64::from(p.c[0][i]), f64::from(p.c[1][i]));
        let wp = reference::transform_point2(&mi, v).to_array();
        let wd = reference::transform_direction2(&mi, v).to_array();
        for r in 0..2 {
            let sp = row_scale(&mi.m, r, [v.x, v.y, 1.0]);
            let sd = row_scale(&mi.m, r, [v.x, v.y, 0.0]);
            e[0] = e[0].max(err(pts.c[r][i], wp[r]) / sp.max(f64::MIN_POSITIVE));
            e[1] = e[1].max(err(dirs.c[r][i], wd[r]) / sd.max(f64::MIN_POSITIVE));
        }
    }
    e
}

// ---------------------------------------------------------------------------------------
// Accuracy over 10⁶ inputs, both modes, every backend.

/// Inputs per accuracy test: 2²⁰ (fewer under emulation: `common::samples`).
fn n() -> usize {
    common::samples(1 << 20)
}

#[test]
fn trs_accuracy_over_a_million_inputs() {
    // Translations and scales in [−10, 10] (negative scales included), unit rotations.
    let mut rng = Rng(201);
    let t = uniform_rows::<3>(&mut rng, n(), 10.0);
    let r = unit_quats(&mut rng, n());
    let s = uniform_rows::<3>(&mut rng, n(), 10.0);
    for k in every_backend_and_mode() {
        let e = trs_error(k, &t, &r, &s);
        eprintln!("{}: trs_to_affine {e:.2e} (relative to the column's scale)", note(k));
        assert!(e <= 1e-6, "{}: {e:e}", note(k));
    }
}

#[test]
fn affine_transform_accuracy_over_a_million_inputs() {
    let mut rng = Rng(202);
    let m = uniform_rows::<12>(&mut rng, n(), 10.0);
    let p = uniform_rows::<3>(&mut rng, n(), 10.0);
    for k in every_backend_and_mode() {
        let e = affine_errors(k, &m, &p);
        eprintln!("{}: transform_points {:.2e} transform_directions {:.2e}", note(k), e[0], e[1]);
        assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: {e:?}", note(k));
    }
}

#[test]
fn mat4_transform_accuracy_over_a_million_inputs() {
    let mut rng = Rng(203);
    let m = mat4s(&mut rng, n());
    let p = uniform_rows::<3>(&mut rng, n(), 10.0);
    for k in every_backend_and_mode() {
        let e = mat4_errors(k, &m, &p);
        eprintln!(
            "{}: transform_points_mat4 {:.2e} transform_directions_mat4 {:.2e}",
            note(k),
            e[0],
            e[1]
        );
        assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: {e:?}", note(k));
    }
}

#[test]
fn transform_2d_accuracy_over_a_million_inputs() {
    // Full random 3×3 matrices: the bottom row is ignored, as the reference does.
    let mut rng = Rng(204);
    let m = uniform_rows::<9>(&mut rng, n(), 10.0);
    let p = uniform_rows::<2>(&mut rng, n(), 10.0);
    for k in every_backend_and_mode() {
        let e = errors_2d(k, &m, &p);
        eprintln!(
            "{}: transform_points_2d {:.2e} transform_directions_2d {:.2e}",
            note(k),
            e[0],
            e[1]
        );
        assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: {e:?}", note(k));
    }
}

// ---------------------------------------------------------------------------------------
// Deterministic mode: every backend gives the scalar backend's bits, on every length.

#[test]
fn backends_are_bit_identical_for_every_length() {
    let mut rng = Rng(205);
    let scalar = Kernels::with_backend(Backend::Scalar).unwrap();
    for n in LENGTHS {
        let t = uniform_rows::<3>(&mut rng, n, 10.0);
        let r = unit_quats(&mut rng, n);
        let s = uniform_rows::<3>(&mut rng, n, 10.0);
        let a = uniform_rows::<12>(&mut rng, n, 10.0);
        let m4 = mat4s(&mut rng, n);
        let m3 = uniform_rows::<9>(&mut rng, n, 10.0);
        let p2 = uniform_rows::<2>(&mut rng, n, 10.0);
        let one: [f32; 12] = core::array::from_fn(|_| rng.uniform(-10.0, 10.0) as f32);
        for k in every_backend() {
            let note = format!("{}, n = {n}", k.backend().name());
            assert_bit_identical(&trs(k, &t, &r, &s), &trs(scalar, &t, &r, &s), &note);
            for (g, w) in affine_apply(k, &a, &t).iter().zip(&affine_apply(scalar, &a, &t)) {
                assert_bit_identical(g, w, &note);
            }
            for (g, w) in
                broadcast_apply(k, &one, &t).iter().zip(&broadcast_apply(scalar, &one, &t))
            {
                assert_bit_identical(g, w, &note);
            }
            for (g, w) in mat4_apply(k, &m4, &t).iter().zip(&mat4_apply(scalar, &m4, &t)) {
                assert_bit_identical(g, w, &note);
            }
            for (g, w) in apply_2d(k, &m3, &p2).iter().zip(&apply_2d(scalar, &m3, &p2)) {
                assert_bit_identical(g, w, &note);
            }
        }
    }
}

#[test]
fn broadcast_gives_the_bits_of_the_repeated_matrix() {
    let mut rng = Rng(206);
    let p = uniform_rows::<3>(&mut rng, 1000, 10.0);
    let one: [f32; 12] = core::array::from_fn(|_| rng.uniform(-10.0, 10.0) as f32);
    let repeated = Soa::from_rows(&vec![one; p.len()]);
    for k in every_backend_and_mode() {
        let (b, r) = (broadcast_apply(k, &one, &p), affine_apply(k, &repeated, &p));
        for (b, r) in b.iter().zip(&r) {
            assert_bit_identical(b, r, &note(k));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Hand-picked cases.

const NAN: f32 = f32::NAN;
const INF: f32 = f32::INFINITY;

#[test]
fn trs_edge_cases() {
    let h = core::f32::consts::FRAC_1_SQRT_2;
    // (t, r, s)
    let cases: [([f32; 3], [f32; 4], [f32; 3]); 5] = [
        ([1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0]), // translation only
        ([0.0; 3], [0.0, 0.0, h, h], [2.0, 3.0, 4.0]),            // Rz(π/2)·diag(2, 3, 4)
        ([0.0; 3], [1.0, 0.0, 0.0, 0.0], [-1.0, 0.0, 1e-40]),     // π, negative/zero/denormal scale
        ([NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0; 3]),        // NaN translation
        ([0.0; 3], [0.0, 0.0, 0.0, 1.0], [INF, 1.0, 1.0]),        // infinite scale
    ];
    let t = Soa::from_rows(&cases.map(|c| c.0));
    let r = Soa::from_rows(&cases.map(|c| c.1));
    let s = Soa::from_rows(&cases.map(|c| c.2));
    for k in every_backend_and_mode() {
        let n = note(k);
        let out = trs(k, &t, &r, &s);
        assert_eq!(out.row(0), [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 3.0], "{n}");
        // Rz(π/2) diag(2, 3, 4): columns (0, 2, 0), (−3, 0, 0), (0, 0, 4).
        let want = [0.0, 2.0, 0.0, -3.0, 0.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0];
        let got = out.row(1);
        assert!(got.iter().zip(&want).all(|(g, w)| err(*g, *w) < 1e-6), "{n}: {got:?}");
        // π about x is diag(1, −1, −1): columns (−1, 0, 0), (0, −0, 0), (0, 0, −1e-40).
        let got = out.row(2);
        assert_eq!([got[0], got[4], got[8]], [-1.0, 0.0, -1e-40], "{n}: {got:?}");
        assert!(out.row(3)[9].is_nan() && out.row(3)[..9].iter().all(|c| c.is_finite()), "{n}");
        assert!(
            out.row(4)[0].is_infinite() && out.row(4)[3..].iter().all(|c| c.is_finite()),
            "{n}"
        );
        // A point through the affine equals t + R (s ⊙ p).
        let p = Soa::from_rows(&[[1.0f32, 1.0, 1.0]; 5]);
        let [pts, _] = affine_apply(k, &out, &p);
        assert!(pts.row(1).iter().zip(&[-3.0, 2.0, 4.0]).all(|(g, w)| err(*g, *w) < 1e-6), "{n}");
    }
}

/// A non-unit rotation is not normalised: the linear part is `quat_to_mat3`'s formula matrix
/// of `r` (which is `|r|²` times a rotation plus `(1 − |r|²)·I`) times `diag(s)`. By hand:
/// `(0, 0, 0, 2)` gives the identity, `(0, 0, 1, 1)` gives `2·Rz(90°) − I`; and random
/// rotations scaled by 0.1 to 10 against the reference's formula matrix, with the bound
/// scaled by `max(1, |r|²)`.
#[test]
fn trs_of_non_unit_rotations_is_the_formula_matrix() {
    let t = Soa::from_rows(&[[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]]);
    let r = Soa::from_rows(&[[0.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 1.0]]);
    let s = Soa::from_rows(&[[2.0, 3.0, 4.0]; 2]);
    let want = [
        [2.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 4.0, 1.0, 2.0, 3.0],
        [-2.0, 4.0, 0.0, -6.0, -3.0, 0.0, 0.0, 0.0, 4.0, -1.0, 0.5, 0.0],
    ];
    for k in every_backend_and_mode() {
        let out = trs(k, &t, &r, &s);
        for (i, w) in want.iter().enumerate() {
            assert_eq!(out.row(i).map(|x| x + 0.0), *w, "{}: case {i}", note(k));
        }
    }
    let mut rng = Rng(61);
    let n = 4096;
    let rows: Vec<[f32; 4]> = (0..n)
        .map(|_| {
            let scale = rng.uniform(0.1, 10.0);
            rng.unit_quat().map(|c| (c * scale) as f32)
        })
        .collect();
    let r = Soa::from_rows(&rows);
    let t = uniform_rows::<3>(&mut rng, n, 10.0);
    let s = uniform_rows::<3>(&mut rng, n, 3.0);
    for k in every_backend_and_mode() {
        let out = trs(k, &t, &r, &s);
        for i in 0..n {
            let q = Quat::from_xyzw(r.row(i).map(f64::from));
            let n2 = q.dot(q).max(1.0);
            let sv = vec64(s.row(i));
            let want = reference::trs_to_affine(vec64(t.row(i)), q, sv).m;
            let got = out.row(i);
            for c in 0..3 {
                for row in 0..3 {
                    let e = err(got[3 * c + row], want[row][c]) / (n2 * sv.to_array()[c].abs());
                    assert!(e <= 1e-6, "{}: element {i} entry ({row}, {c}): {e:e}", note(k));
                }
            }
            assert_eq!(got[9..], t.row(i), "{}: translation copied exactly", note(k));
        }
    }
}

#[test]
fn transform_edge_cases() {
    let id12 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 5.0, 6.0, 7.0];
    let m = Soa::from_rows(&[id12, id12, id12, [NAN; 12]]);
    let p = Soa::from_rows(&[[1.0, 2.0, 3.0], [INF, 0.0, 0.0], [1e-40, 0.0, -0.0], [1.0; 3]]);
    // A perspective matrix: w' = −z (OpenGL-style), so z = 0 divides by zero.
    let mut persp = [0.0f32; 16];
    persp[0] = 1.0;
    persp[5] = 1.0;
    persp[10] = -1.0;
    persp[11] = -1.0; // m32: w' = −z
    persp[14] = -0.2; // m23
    let m4 = Soa::from_rows(&[persp, persp, persp]);
    let p4 = Soa::from_rows(&[[1.0, 2.0, -2.0], [1.0, 1.0, 0.0], [0.0, 0.0, 0.0]]);
    for k in every_backend_and_mode() {
        let n = note(k);
        let [pts, dirs] = affine_apply(k, &m, &p);
        assert_eq!(pts.row(0), [6.0, 8.0, 10.0], "{n}");
        assert_eq!(dirs.row(0), [1.0, 2.0, 3.0], "{n}: translation has no effect");
        // ∞·0 gives NaN in the other components: IEEE, never a panic.
        assert!(pts.row(1)[0].is_infinite() || pts.row(1)[0].is_nan(), "{n}");
        assert_eq!(pts.row(2), [5.0, 6.0, 7.0], "{n}");
        assert_eq!(dirs.row(2)[0], 1e-40, "{n}: denormals are kept");
        assert!(pts.row(3).iter().all(|c| c.is_nan()), "{n}");
        let [pp, pd] = mat4_apply(k, &m4, &p4);
        // (1, 2, −2) → (1, 2, 2 − 0.2, 2) / 2.
        let want = [0.5, 1.0, 0.9];
        assert!(
            pp.row(0).iter().zip(&want).all(|(g, w)| err(*g, *w) < 1e-7),
            "{n}: {:?}",
            pp.row(0)
        );
        assert_eq!(pd.row(0), [1.0, 2.0, 2.0], "{n}: no divide for directions");
        // w' = 0: ±∞ or NaN, no panic.
        assert!(pp.row(1).iter().all(|c| !c.is_finite()), "{n}: {:?}", pp.row(1));
        assert!(pp.row(2).iter().any(|c| !c.is_finite()), "{n}: {:?}", pp.row(2));
    }
    // 2D: translation by (3, 4) after a rotation by π/2; the bottom row is not read.
    let m2 = Soa::from_rows(&[[0.0, 1.0, 9.0, -1.0, 0.0, 9.0, 3.0, 4.0, 9.0]]);
    let p2 = Soa::from_rows(&[[1.0, 0.0]]);
    for k in every_backend_and_mode() {
        let [pts, dirs] = apply_2d(k, &m2, &p2);
        assert_eq!(pts.row(0), [3.0, 5.0], "{}", note(k));
        assert_eq!(dirs.row(0), [0.0, 1.0], "{}", note(k));
    }
}

#[test]
fn affine_mat4_agrees_with_the_3x4_form_in_the_deterministic_mode() {
    // With bottom row 0 0 0 1 the divide is by exactly 1 (the fast mode's refined
    // reciprocal of 1 may be an ulp off, which the accuracy tests cover).
    let mut rng = Rng(207);
    let a = uniform_rows::<12>(&mut rng, 4096, 10.0);
    let p = uniform_rows::<3>(&mut rng, 4096, 10.0);
    let m4 = Soa::from_rows(
        &(0..a.len())
            .map(|i| {
                let r = a.row(i);
                [
                    r[0], r[1], r[2], 0.0, r[3], r[4], r[5], 0.0, r[6], r[7], r[8], 0.0, r[9],
                    r[10], r[11], 1.0,
                ]
            })
            .collect::<Vec<_>>(),
    );
    for k in every_backend() {
        let (x, y) = (affine_apply(k, &a, &p), mat4_apply(k, &m4, &p));
        for (x, y) in x.iter().zip(&y) {
            assert_bit_identical(x, y, &note(k));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Length mismatches.

#[test]
fn mismatched_lengths_are_errors_and_write_nothing() {
    let v5 = Soa::<3>::zeros(5);
    let v4 = Soa::<3>::zeros(4);
    let q5 = Soa::<4>::zeros(5);
    let q4 = Soa::<4>::zeros(4);
    let a5 = Soa::<12>::zeros(5);
    let m5 = Soa::<16>::zeros(5);
    let h5 = Soa::<9>::zeros(5);
    let p4 = Soa::<2>::zeros(4);
    let one = [0.0f32; 12];
    let is = |what: &'static str, e: Result<(), Error>| matches!(e, Err(Error::LengthMismatch { what: w, .. }) if w == what);
    for k in every_backend_and_mode() {
        let mut out = Soa::<12>::nans(5);
        assert!(is("r", k.trs_to_affine(v5.vec3s(), q4.quats(), v5.vec3s(), out.affines_mut())));
        assert!(is("s", k.trs_to_affine(v5.vec3s(), q5.quats(), v4.vec3s(), out.affines_mut())));
        let mut short = Soa::<12>::nans(4);
        assert!(is(
            "out",
            k.trs_to_affine(v5.vec3s(), q5.quats(), v5.vec3s(), short.affines_mut())
        ));
        assert!(out.c.iter().chain(&short.c).flatten().all(|c| c.is_nan()));

        let mut o5 = Soa::<3>::nans(5);
        let mut o4 = Soa::<3>::nans(4);
        assert!(is("p", k.transform_points(a5.affines(), v4.vec3s(), o5.vec3s_mut())));
        assert!(is("d", k.transform_directions(a5.affines(), v4.vec3s(), o5.vec3s_mut())));
        assert!(is("out", k.transform_points(a5.affines(), v5.vec3s(), o4.vec3s_mut())));
        assert!(is("out", k.transform_directions(a5.affines(), v5.vec3s(), o4.vec3s_mut())));
        assert!(is("out", k.transform_points_broadcast(&one, v5.vec3s(), o4.vec3s_mut())));
        assert!(is("out", k.transform_directions_broadcast(&one, v5.vec3s(), o4.vec3s_mut())));
        assert!(is("p", k.transform_points_mat4(m5.mat4s(), v4.vec3s(), o5.vec3s_mut())));
        assert!(is("d", k.transform_directions_mat4(m5.mat4s(), v4.vec3s(), o5.vec3s_mut())));
        assert!(is("out", k.transform_points_mat4(m5.mat4s(), v5.vec3s(), o4.vec3s_mut())));
        assert!(is("out", k.transform_directions_mat4(m5.mat4s(), v5.vec3s(), o4.vec3s_mut())));
        assert!(o5.c.iter().chain(&o4.c).flatten().all(|c| c.is_nan()));

        let mut q5o = Soa::<2>::nans(5);
        assert!(is("p", k.transform_points_2d(h5.mat3s(), p4.vec2s(), q5o.vec2s_mut())));
        assert!(is("d", k.transform_directions_2d(h5.mat3s(), p4.vec2s(), q5o.vec2s_mut())));
        let p5 = Soa::<2>::zeros(5);
        let mut q4o = Soa::<2>::nans(4);
        assert!(is("out", k.transform_points_2d(h5.mat3s(), p5.vec2s(), q4o.vec2s_mut())));
        assert!(is("out", k.transform_directions_2d(h5.mat3s(), p5.vec2s(), q4o.vec2s_mut())));
        assert!(q5o.c.iter().chain(&q4o.c).flatten().all(|c| c.is_nan()));
    }
}

// ---------------------------------------------------------------------------------------
// Property tests: every backend and mode against the reference.

fn rows_of<const K: usize>(rows: impl Iterator<Item = [f32; K]>) -> Soa<K> {
    Soa::from_rows(&rows.collect::<Vec<_>>())
}

fn vec3_32(v: &Vec3<f64>) -> [f32; 3] {
    v.to_array().map(|c| c as f32)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn trs_matches_the_reference(
        rows in prop::collection::vec((common::vec3(), common::unit_quat(), common::vec3()), 0..40)
    ) {
        let t = rows_of(rows.iter().map(|(t, _, _)| vec3_32(t)));
        let r = rows_of(rows.iter().map(|(_, q, _)| q.cast::<f32>().to_xyzw()));
        let s = rows_of(rows.iter().map(|(_, _, s)| vec3_32(s)));
        for k in every_backend_and_mode() {
            let e = trs_error(k, &t, &r, &s);
            prop_assert!(e <= 1e-6, "{}: {:e}", note(k), e);
        }
    }

    #[test]
    fn transforms_match_the_reference(
        rows in prop::collection::vec(
            (prop::array::uniform16(-10.0f64..10.0), common::vec3(), prop::bool::ANY), 0..40)
    ) {
        // 4×4: affine or projective; 3×4: its top three rows; 2D: its upper-left 3×3.
        let m4 = rows_of(rows.iter().map(|(m, _, affine)| {
            let mut m = m.map(|c| c as f32);
            if *affine {
                (m[3], m[7], m[11], m[15]) = (0.0, 0.0, 0.0, 1.0);
            }
            m
        }));
        let a = rows_of((0..m4.len()).map(|i| {
            let r = m4.row(i);
            [r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10], r[12], r[13], r[14]]
        }));
        let m3 = rows_of((0..m4.len()).map(|i| {
            let r = m4.row(i);
            [r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10]]
        }));
        let p = rows_of(rows.iter().map(|(_, v, _)| vec3_32(v)));
        let p2 = rows_of((0..p.len()).map(|i| [p.c[0][i], p.c[1][i]]));
        for k in every_backend_and_mode() {
            let e = affine_errors(k, &a, &p);
            prop_assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: affine {:?}", note(k), e);
            let e = mat4_errors(k, &m4, &p);
            prop_assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: mat4 {:?}", note(k), e);
            let e = errors_2d(k, &m3, &p2);
            prop_assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: 2d {:?}", note(k), e);
        }
    }
}

#[test]
fn glam_agrees() {
    // glam 0.34 (f64) as an independent third opinion on the conventions, with the same
    // relative bounds as against the reference.
    use glam::{DAffine3, DMat3, DMat4, DQuat, DVec2, DVec3};
    let mut rng = Rng(208);
    let n = 4096;
    let t = uniform_rows::<3>(&mut rng, n, 10.0);
    let r = unit_quats(&mut rng, n);
    let s = uniform_rows::<3>(&mut rng, n, 10.0);
    let a = uniform_rows::<12>(&mut rng, n, 10.0);
    let m4 = mat4s(&mut rng, n);
    let m3 = uniform_rows::<9>(&mut rng, n, 10.0);
    let p2 = uniform_rows::<2>(&mut rng, n, 10.0);
    let d3 = |r: [f32; 3]| DVec3::from_array(r.map(f64::from));
    for k in every_backend_and_mode() {
        let nk = note(k);
        let affine = trs(k, &t, &r, &s);
        let [pts, _] = affine_apply(k, &a, &t);
        let [proj, _] = mat4_apply(k, &m4, &t);
        let [pts2, _] = apply_2d(k, &m3, &p2);
        for i in 0..n {
            let [x, y, z, w] = r.row(i).map(f64::from);
            let g = DAffine3::from_scale_rotation_translation(
                d3(s.row(i)),
                DQuat::from_xyzw(x, y, z, w),
                d3(t.row(i)),
            )
            .to_cols_array();
            let smax = s.row(i).iter().fold(0.0f64, |m, c| m.max(f64::from(c.abs())));
            for (j, (got, want)) in affine.row(i).iter().zip(&g).enumerate() {
                assert!(err(*got, *want) <= 1e-6 * smax.max(1.0), "{nk}: trs entry {j}");
            }
            let p = d3(t.row(i));
            let ga = DAffine3::from_cols_array(&a.row(i).map(f64::from));
            let want = ga.transform_point3(p).to_array();
            let ref_m = affine64(a.row(i));
            for (c, want) in want.iter().enumerate() {
                let sc = row_scale(&ref_m.m, c, [p.x, p.y, p.z, 1.0]);
                assert!(err(pts.c[c][i], *want) <= 1e-6 * sc, "{nk}: point {c}");
            }
            let gm = DMat4::from_cols_array(&m4.row(i).map(f64::from));
            let want = gm.project_point3(p).to_array();
            let ref_m = mat4_64(m4.row(i));
            let h = [p.x, p.y, p.z, 1.0];
            let wp = ref_m.mul_array(h)[3];
            for (c, want) in want.iter().enumerate() {
                let sc =
                    (row_scale(&ref_m.m, c, h) + want.abs() * row_scale(&ref_m.m, 3, h)) / wp.abs();
                assert!(err(proj.c[c][i], *want) <= 1e-6 * sc, "{nk}: projected {c}");
            }
            let g3 = DMat3::from_cols_array(&m3.row(i).map(f64::from));
            let q = DVec2::new(f64::from(p2.c[0][i]), f64::from(p2.c[1][i]));
            let want = g3.transform_point2(q).to_array();
            let ref_m = mat3_64(m3.row(i));
            for (c, want) in want.iter().enumerate() {
                let sc = row_scale(&ref_m.m, c, [q.x, q.y, 1.0]);
                assert!(err(pts2.c[c][i], *want) <= 1e-6 * sc, "{nk}: 2d point {c}");
            }
        }
    }
}
