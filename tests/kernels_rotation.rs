//! The batched rotation kernels — rotating vectors, quaternion ↔ matrix, `Rx`/`Ry`/`Rz`,
//! orthonormalisation — against the f64 reference, on every backend and in both modes.

use crate::common;

use common::soa::{LENGTHS, Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::{self, Mat3, Quat, Vec3};
use quatlanes::{Backend, Error, Kernels, Mode};

// ---------------------------------------------------------------------------------------
// Conversions and error measures.

fn quat64(r: [f32; 4]) -> Quat<f64> {
    Quat::from_xyzw(r.map(f64::from))
}

fn vec64(r: [f32; 3]) -> Vec3<f64> {
    Vec3::from_array(r.map(f64::from))
}

/// A matrix from its column-major entries.
fn mat64(r: [f32; 9]) -> Mat3<f64> {
    let r = r.map(f64::from);
    Mat3::from_cols([[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]])
}

fn mat32(r: [f32; 9]) -> Mat3<f32> {
    Mat3::from_cols([[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]])
}

/// Column-major entries.
fn cols<F: reference::Float>(m: &Mat3<F>) -> [F; 9] {
    let c = m.to_cols();
    [c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0], c[2][1], c[2][2]]
}

fn cols32(m: &Mat3<f64>) -> [f32; 9] {
    cols(m).map(|v| v as f32)
}

/// Largest absolute difference; infinite if either side has a NaN (so NaNs never hide).
fn diff(got: &[f32], want: &[f64]) -> f64 {
    got.iter().zip(want).fold(0.0, |e: f64, (g, w)| {
        let d = (f64::from(*g) - w).abs();
        if d.is_nan() { f64::INFINITY } else { e.max(d) }
    })
}

fn qarr(q: Quat<f64>) -> [f64; 4] {
    q.to_xyzw()
}

/// `min(|a − b|, |a + b|)` for quaternions, NaN-safe.
fn diff_up_to_sign(got: [f32; 4], want: Quat<f64>) -> f64 {
    diff(&got, &qarr(want)).min(diff(&got, &qarr(-want)))
}

fn all_modes_note(k: Kernels) -> String {
    format!("{} {:?}", k.backend().name(), k.precision())
}

// ---------------------------------------------------------------------------------------
// Inputs.

fn random_quats(rng: &mut Rng, n: usize, scale: (f64, f64)) -> Soa<4> {
    let rows: Vec<[f32; 4]> = (0..n)
        .map(|_| {
            let s = rng.uniform(scale.0, scale.1);
            rng.unit_quat().map(|c| (c * s) as f32)
        })
        .collect();
    Soa::from_rows(&rows)
}

/// Vectors uniform in the cube `[−h, h]³`.
fn random_vecs(rng: &mut Rng, n: usize, h: f64) -> Soa<3> {
    let rows: Vec<[f32; 3]> = (0..n).map(|_| [0; 3].map(|_| rng.uniform(-h, h) as f32)).collect();
    Soa::from_rows(&rows)
}

/// Unit quaternions; one in four has `w` within 1e-3 of zero (rotations near π), one in
/// sixty-four exactly zero.
fn quats_with_near_pi(rng: &mut Rng, n: usize) -> Vec<Quat<f64>> {
    (0..n)
        .map(|i| {
            let q = Quat::from_xyzw(rng.unit_quat());
            match i % 64 {
                0 => Quat::new(0.0, q.x, q.y, q.z).normalize(),
                k if k % 4 == 1 => Quat::new(rng.uniform(-1e-3, 1e-3), q.x, q.y, q.z).normalize(),
                _ => q,
            }
        })
        .collect()
}

/// Rotation matrices (f32 entries) of these quaternions.
fn rotation_matrices(qs: &[Quat<f64>]) -> Soa<9> {
    let rows: Vec<[f32; 9]> = qs.iter().map(|q| cols32(&q.to_mat3())).collect();
    Soa::from_rows(&rows)
}

/// Rotations with every entry moved by up to `e`.
fn perturbed_rotations(rng: &mut Rng, n: usize, e: f64) -> Soa<9> {
    let rows: Vec<[f32; 9]> = (0..n)
        .map(|_| {
            let r = cols(&Quat::from_xyzw(rng.unit_quat()).to_mat3());
            r.map(|v| (v + rng.uniform(-e, e)) as f32)
        })
        .collect();
    Soa::from_rows(&rows)
}

// ---------------------------------------------------------------------------------------
// Running the kernels.

fn rotate(k: Kernels, q: &Soa<4>, v: &Soa<3>) -> Soa<3> {
    let mut out = Soa::nans(q.len());
    k.rotate_vec3(q.quats(), v.vec3s(), out.vec3s_mut()).unwrap();
    out
}

fn inverse_rotate(k: Kernels, q: &Soa<4>, v: &Soa<3>) -> Soa<3> {
    let mut out = Soa::nans(q.len());
    k.inverse_rotate_vec3(q.quats(), v.vec3s(), out.vec3s_mut()).unwrap();
    out
}

fn to_mat3(k: Kernels, q: &Soa<4>) -> Soa<9> {
    let mut out = Soa::nans(q.len());
    k.quat_to_mat3(q.quats(), out.mat3s_mut()).unwrap();
    out
}

fn to_affine(k: Kernels, q: &Soa<4>) -> Soa<12> {
    let mut out = Soa::nans(q.len());
    k.quat_to_affine(q.quats(), out.affines_mut()).unwrap();
    out
}

fn from_mat3(k: Kernels, m: &Soa<9>) -> Soa<4> {
    let mut out = Soa::nans(m.len());
    k.mat3_to_quat(m.mat3s(), out.quats_mut()).unwrap();
    out
}

fn axis_rotations(k: Kernels, angles: &[f32]) -> [Soa<9>; 3] {
    let mut out = [Soa::nans(angles.len()), Soa::nans(angles.len()), Soa::nans(angles.len())];
    k.rotation_x(angles, out[0].mat3s_mut()).unwrap();
    k.rotation_y(angles, out[1].mat3s_mut()).unwrap();
    k.rotation_z(angles, out[2].mat3s_mut()).unwrap();
    out
}

fn orthonormalize(k: Kernels, m: &Soa<9>) -> Soa<9> {
    let mut out = Soa::nans(m.len());
    k.orthonormalize(m.mat3s(), out.mat3s_mut()).unwrap();
    out
}

// ---------------------------------------------------------------------------------------
// Error of each kernel over a batch against the f64 reference.

/// Rotation and inverse rotation, relative to `max(1, |q|²) · max(1, |v|)`: against the
/// reference's sandwich products `q v q*` and `q* v q` for unit `q`, and against its matrix
/// `to_mat3(q) · v` (what the kernel documents for every `q`) otherwise.
fn rotate_errors(k: Kernels, q: &Soa<4>, v: &Soa<3>, unit: bool) -> [f64; 2] {
    let (rot, inv) = (rotate(k, q, v), inverse_rotate(k, q, v));
    let mut e = [0.0f64; 2];
    for i in 0..q.len() {
        let (qi, vi) = (quat64(q.row(i)), vec64(v.row(i)));
        let scale = qi.norm_squared().max(1.0) * vi.length().max(1.0);
        let (want, want_inv) = if unit {
            (qi.rotate_vec3(vi), qi.inverse_rotate_vec3(vi))
        } else {
            (qi.to_mat3().mul_vec3(vi), qi.conjugate().to_mat3().mul_vec3(vi))
        };
        e[0] = e[0].max(diff(&rot.row(i), &want.to_array()) / scale);
        e[1] = e[1].max(diff(&inv.row(i), &want_inv.to_array()) / scale);
    }
    e
}

/// Quaternion → matrix and → affine (zero translation), absolute.
fn to_matrix_errors(k: Kernels, q: &Soa<4>) -> [f64; 2] {
    let (m, a) = (to_mat3(k, q), to_affine(k, q));
    let mut e = [0.0f64; 2];
    for i in 0..q.len() {
        let want = cols(&quat64(q.row(i)).to_mat3());
        let mut want_a = [0.0; 12];
        want_a[..9].copy_from_slice(&want);
        e[0] = e[0].max(diff(&m.row(i), &want));
        e[1] = e[1].max(diff(&a.row(i), &want_a));
    }
    e
}

/// Matrix → quaternion against the reference's `from_mat3` of the same (f32) matrix:
/// `[signed error, error up to sign, count of sign differences]`. The sign may only differ
/// where the reference's `w` is within 1e-6 of zero (both signs are then within the bound).
fn from_matrix_errors(k: Kernels, m: &Soa<9>) -> [f64; 3] {
    let out = from_mat3(k, m);
    let mut e = [0.0f64; 3];
    for i in 0..m.len() {
        let want = Quat::from_mat3(&mat64(m.row(i)));
        let got = out.row(i);
        let signed = diff(&got, &qarr(want));
        let unsigned = diff_up_to_sign(got, want);
        if signed > unsigned {
            e[2] += 1.0;
            assert!(want.w.abs() < 1e-6, "{}: sign differs at w = {}", all_modes_note(k), want.w);
        }
        e[0] = e[0].max(if want.w.abs() < 1e-6 { unsigned } else { signed });
        e[1] = e[1].max(unsigned);
    }
    e
}

/// `Rx`, `Ry`, `Rz` against the reference, absolute.
fn axis_rotation_error(k: Kernels, angles: &[f32]) -> [f64; 3] {
    let out = axis_rotations(k, angles);
    let mut e = [0.0f64; 3];
    for (i, a) in angles.iter().enumerate() {
        let a = f64::from(*a);
        let want = [reference::rotation_x(a), reference::rotation_y(a), reference::rotation_z(a)];
        for j in 0..3 {
            e[j] = e[j].max(diff(&out[j].row(i), &cols(&want[j])));
        }
    }
    e
}

fn orthonormalize_error(k: Kernels, m: &Soa<9>) -> f64 {
    let out = orthonormalize(k, m);
    (0..m.len()).fold(0.0, |e, i| {
        e.max(diff(&out.row(i), &cols(&reference::orthonormalize(&mat64(m.row(i))))))
    })
}

// ---------------------------------------------------------------------------------------
// Accuracy over 10⁶ inputs, both modes, every backend.

/// Inputs per accuracy test: 2²⁰ (fewer under emulation: `common::samples`).
fn n() -> usize {
    common::samples(1 << 20)
}

#[test]
fn rotate_accuracy_over_a_million_inputs() {
    // Unit quaternions, vectors in [−1, 1]³ (|v| ≤ √3); the bound is relative to
    // max(1, |v|).
    let mut rng = Rng(101);
    let q = random_quats(&mut rng, n(), (1.0, 1.0));
    let v = random_vecs(&mut rng, n(), 1.0);
    for k in every_backend_and_mode() {
        let e = rotate_errors(k, &q, &v, true);
        eprintln!("{}: rotate {:.2e} inverse rotate {:.2e}", all_modes_note(k), e[0], e[1]);
        assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: {e:?}", all_modes_note(k));
    }
    // Non-unit quaternions give the matrix's product: the same bound relative to
    // max(1, |q|²).
    let q = random_quats(&mut rng, n() / 8, (0.1, 10.0));
    let v = random_vecs(&mut rng, n() / 8, 100.0);
    for k in every_backend_and_mode() {
        let e = rotate_errors(k, &q, &v, false);
        assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: non-unit {e:?}", all_modes_note(k));
    }
}

#[test]
fn quat_to_matrix_accuracy_over_a_million_inputs() {
    let mut rng = Rng(102);
    let q = random_quats(&mut rng, n(), (1.0, 1.0));
    for k in every_backend_and_mode() {
        let e = to_matrix_errors(k, &q);
        eprintln!("{}: quat_to_mat3 {:.2e} quat_to_affine {:.2e}", all_modes_note(k), e[0], e[1]);
        assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: {e:?}", all_modes_note(k));
    }
}

#[test]
fn mat3_to_quat_accuracy_over_a_million_inputs() {
    let mut rng = Rng(103);
    let qs = quats_with_near_pi(&mut rng, n());
    let m = rotation_matrices(&qs);
    for k in every_backend_and_mode() {
        let e = from_matrix_errors(k, &m);
        eprintln!(
            "{}: mat3_to_quat {:.2e} (up to sign {:.2e}, {} sign flips at |w| < 1e-6)",
            all_modes_note(k),
            e[0],
            e[1],
            e[2]
        );
        assert!(e[0] <= 1e-6, "{}: {e:?}", all_modes_note(k));
        // The round trip back to the original quaternion (up to sign) is within the bound
        // too, and the result is canonical: w ≥ 0.
        let out = from_mat3(k, &m);
        let mut round_trip = 0.0f64;
        for (i, q) in qs.iter().enumerate() {
            round_trip = round_trip.max(diff_up_to_sign(out.row(i), *q));
            assert!(out.c[3][i] >= 0.0, "{}: w < 0 at {i}", all_modes_note(k));
        }
        assert!(round_trip <= 1e-6, "{}: round trip {round_trip:e}", all_modes_note(k));
    }
}

#[test]
fn axis_rotation_accuracy_over_a_million_inputs() {
    let mut rng = Rng(104);
    let pi = core::f64::consts::PI;
    let near: Vec<f32> = (0..n()).map(|_| rng.uniform(-8.0 * pi, 8.0 * pi) as f32).collect();
    let far: Vec<f32> = (0..n() / 8).map(|_| rng.uniform(-1e4, 1e4) as f32).collect();
    for k in every_backend_and_mode() {
        let e = axis_rotation_error(k, &near);
        let f = axis_rotation_error(k, &far);
        eprintln!(
            "{}: Rx/Ry/Rz on [−8π, 8π] {:.2e} {:.2e} {:.2e}; up to 1e4 {:.2e}",
            all_modes_note(k),
            e[0],
            e[1],
            e[2],
            f[0].max(f[1]).max(f[2])
        );
        assert!(e.iter().all(|e| *e <= 2e-7), "{}: {e:?}", all_modes_note(k));
        assert!(f.iter().all(|e| *e <= 1e-6), "{}: {f:?}", all_modes_note(k));
    }
}

#[test]
fn orthonormalize_accuracy_over_a_million_inputs() {
    // Rotations with every entry moved by up to 0.1.
    let mut rng = Rng(105);
    let m = perturbed_rotations(&mut rng, n(), 0.1);
    for k in every_backend_and_mode() {
        let e = orthonormalize_error(k, &m);
        eprintln!("{}: orthonormalize {e:.2e}", all_modes_note(k));
        assert!(e <= 1e-6, "{}: {e:e}", all_modes_note(k));
    }
}

#[test]
fn orthonormalize_is_the_f32_reference_bit_for_bit_in_the_deterministic_mode() {
    let mut rng = Rng(106);
    let mut m = perturbed_rotations(&mut rng, 1 << 16, 0.5);
    // Include degenerate and tiny columns: the same NaNs and infinities as the reference.
    m.c[0][0] = 0.0;
    m.c[1][0] = 0.0;
    m.c[2][0] = 0.0;
    for c in 0..3 {
        m.c[c + 3][1] = m.c[c][1] * 2.0;
        m.c[c][2] = 1e-30;
    }
    let want: Vec<[f32; 9]> =
        (0..m.len()).map(|i| cols(&reference::orthonormalize(&mat32(m.row(i))))).collect();
    let want = Soa::from_rows(&want);
    for k in every_backend() {
        assert_bit_identical(&orthonormalize(k, &m), &want, k.backend().name());
    }
}

// ---------------------------------------------------------------------------------------
// Deterministic mode: every backend gives the scalar backend's bits, on every length.

#[test]
fn backends_are_bit_identical_for_every_length() {
    let mut rng = Rng(107);
    let scalar = Kernels::with_backend(Backend::Scalar).unwrap();
    for n in LENGTHS {
        let q = random_quats(&mut rng, n, (0.1, 3.0));
        let v = random_vecs(&mut rng, n, 10.0);
        let qs: Vec<Quat<f64>> = quats_with_near_pi(&mut rng, n);
        let rm = rotation_matrices(&qs);
        let pm = perturbed_rotations(&mut rng, n, 0.3);
        let angles: Vec<f32> = (0..n).map(|_| rng.uniform(-1e3, 1e3) as f32).collect();
        for k in every_backend() {
            let note = format!("{}, n = {n}", k.backend().name());
            assert_bit_identical(&rotate(k, &q, &v), &rotate(scalar, &q, &v), &note);
            let (a, b) = (inverse_rotate(k, &q, &v), inverse_rotate(scalar, &q, &v));
            assert_bit_identical(&a, &b, &note);
            assert_bit_identical(&to_mat3(k, &q), &to_mat3(scalar, &q), &note);
            assert_bit_identical(&to_affine(k, &q), &to_affine(scalar, &q), &note);
            assert_bit_identical(&from_mat3(k, &rm), &from_mat3(scalar, &rm), &note);
            assert_bit_identical(&from_mat3(k, &pm), &from_mat3(scalar, &pm), &note);
            let (a, b) = (axis_rotations(k, &angles), axis_rotations(scalar, &angles));
            for (a, b) in a.iter().zip(&b) {
                assert_bit_identical(a, b, &note);
            }
            assert_bit_identical(&orthonormalize(k, &pm), &orthonormalize(scalar, &pm), &note);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Hand-picked cases.

const NAN: f32 = f32::NAN;
const INF: f32 = f32::INFINITY;

#[test]
fn rotate_edge_cases() {
    let h = core::f32::consts::FRAC_1_SQRT_2;
    let qs = [
        [0.0, 0.0, 0.0, 1.0], // identity
        [1.0, 0.0, 0.0, 0.0], // π about x
        [0.0, 0.0, h, h],     // π/2 about z
        [0.0, 0.0, -h, -h],   // the same rotation, antipodal
        [NAN, 0.0, 0.0, 1.0], // NaN
        [0.0, 0.0, 0.0, 1.0], // identity on an infinite vector
        [0.0, 0.0, h, h],     // π/2 about z on a denormal
        [0.0, 0.0, 0.0, 2.0], // non-unit, no vector part: quat_to_mat3's matrix is I
        [0.0, 0.0, 1.0, 1.0], // non-unit: quat_to_mat3's [[−1, −2, 0], [2, −1, 0], [0, 0, 1]]
    ];
    let vs = [
        [1.0, 2.0, 3.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [INF, 0.0, 0.0],
        [1e-40, 0.0, 0.0],
        [1.0, -2.0, 0.5],
        [1.0, 2.0, 3.0],
    ];
    let (q, v) = (Soa::from_rows(&qs), Soa::from_rows(&vs));
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        let (r, inv) = (rotate(k, &q, &v), inverse_rotate(k, &q, &v));
        assert_eq!(r.row(0), [1.0, 2.0, 3.0], "{note}");
        assert_eq!(r.row(1), [0.0, -1.0, 0.0], "{note}");
        assert!(diff(&r.row(2), &[0.0, 1.0, 0.0]) < 1e-7, "{note}: {:?}", r.row(2));
        assert!(diff(&inv.row(2), &[0.0, -1.0, 0.0]) < 1e-7, "{note}: {:?}", inv.row(2));
        // q and −q give the same bits.
        assert_eq!(r.row(2).map(f32::to_bits), r.row(3).map(f32::to_bits), "{note}");
        assert!(r.row(4).iter().all(|c| c.is_nan()), "{note}");
        assert!(r.row(5).iter().any(|c| !c.is_finite()), "{note}");
        assert!(diff(&r.row(6), &[0.0, 1e-40, 0.0]) < 1e-44, "{note}: {:?}", r.row(6));
        assert_eq!(r.row(7), [1.0, -2.0, 0.5], "{note}");
        assert_eq!(inv.row(7), [1.0, -2.0, 0.5], "{note}");
        assert_eq!(r.row(8), [-5.0, 0.0, 3.0], "{note}");
        assert_eq!(inv.row(8), [3.0, -4.0, 3.0], "{note}");
    }
}

#[test]
fn rotate_agrees_with_the_matrix_and_undoes_itself() {
    let mut rng = Rng(108);
    let q = random_quats(&mut rng, 4096, (1.0, 1.0));
    let v = random_vecs(&mut rng, 4096, 1.0);
    let conj = Soa::from_rows(
        &(0..q.len())
            .map(|i| {
                let [x, y, z, w] = q.row(i);
                [-x, -y, -z, w]
            })
            .collect::<Vec<_>>(),
    );
    for k in every_backend_and_mode() {
        let (r, m) = (rotate(k, &q, &v), to_mat3(k, &q));
        let back = inverse_rotate(k, &q, &r);
        // The inverse rotation is exactly the rotation by the conjugate.
        let by_conj = rotate(k, &conj, &r);
        assert_eq!(back, by_conj, "{}", all_modes_note(k));
        for i in 0..q.len() {
            let mv = mat64(m.row(i)).mul_vec3(vec64(v.row(i)));
            assert!(diff(&r.row(i), &mv.to_array()) < 1e-6, "{}", all_modes_note(k));
            let vi = v.row(i).map(f64::from);
            assert!(diff(&back.row(i), &vi) < 1e-6, "{}", all_modes_note(k));
        }
    }
}

#[test]
fn quat_to_matrix_edge_cases_and_properties() {
    let h = core::f32::consts::FRAC_1_SQRT_2;
    let rows = [
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, -h, 0.0, h],
        [0.0, h, 0.0, -h],
        [NAN, 0.0, 0.0, 1.0],
        [INF, 0.0, 0.0, 1.0],
    ];
    let q = Soa::from_rows(&rows);
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        let (m, a) = (to_mat3(k, &q), to_affine(k, &q));
        assert_eq!(m.row(0), [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], "{note}");
        assert_eq!(m.row(1), [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], "{note}");
        // −π/2 about y: Ry(−π/2), and the antipodal quaternion gives the same bits.
        let want = cols(&reference::rotation_y(-core::f64::consts::FRAC_PI_2));
        assert!(diff(&m.row(2), &want) < 1e-7, "{note}: {:?}", m.row(2));
        assert_eq!(m.row(2), m.row(3), "{note}: q and −q (zeros may differ in sign)");
        assert!(m.row(4).iter().any(|c| c.is_nan()), "{note}");
        assert!(m.row(5).iter().any(|c| !c.is_finite()), "{note}");
        let bits =
            |r: &[f32]| r.iter().map(|c| common::soa::canonical_bits(*c)).collect::<Vec<_>>();
        for i in 0..q.len() {
            assert_eq!(bits(&a.row(i)[..9]), bits(&m.row(i)), "{note}");
            assert_eq!(a.row(i)[9..], [0.0; 3], "{note}");
        }
    }
    // RᵀR = I and det R = 1 for unit quaternions.
    let mut rng = Rng(109);
    let q = random_quats(&mut rng, 4096, (1.0, 1.0));
    for k in every_backend_and_mode() {
        let m = to_mat3(k, &q);
        for i in 0..q.len() {
            let r = mat64(m.row(i));
            assert!(reference::orthogonality_residual(&r) < 1e-6, "{}", all_modes_note(k));
            assert!((r.determinant() - 1.0).abs() < 1e-6, "{}", all_modes_note(k));
        }
    }
}

#[test]
fn mat3_to_quat_edge_cases() {
    let h = core::f32::consts::FRAC_1_SQRT_2 as f64;
    // (matrix rows, expected [x, y, z, w])
    let cases: [([[f32; 3]; 3], [f64; 4]); 9] = [
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, 0.0, 1.0]),
        // π about x, y, z: the diagonal component is positive, w = +0.
        ([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]], [1.0, 0.0, 0.0, 0.0]),
        ([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], [0.0, 1.0, 0.0, 0.0]),
        ([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, 1.0, 0.0]),
        // π about (1, 1, 0)/√2: a tie between m00 and m11.
        ([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]], [h, h, 0.0, 0.0]),
        // π/2 about x: a tie between the trace and m00.
        ([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]], [h, 0.0, 0.0, h]),
        // −π/2 about z: w ≥ 0 is kept, the axis flips.
        ([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, -h, h]),
        // 2π/3 about (1, 1, 1)/√3 (x → y → z → x): trace 0.
        ([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [0.5, 0.5, 0.5, 0.5]),
        // The zero matrix: the identity (as the reference gives).
        ([[0.0; 3]; 3], [0.0, 0.0, 0.0, 1.0]),
    ];
    let rows: Vec<[f32; 9]> = cases
        .iter()
        .map(|(r, _)| cols(&Mat3::from_rows(*r)))
        .chain([
            [NAN, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            [INF, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        ])
        .collect();
    let m = Soa::from_rows(&rows);
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        let out = from_mat3(k, &m);
        for (i, (_, want)) in cases.iter().enumerate() {
            assert!(diff(&out.row(i), want) < 1e-7, "{note}: case {i}: {:?}", out.row(i));
            assert!(out.row(i)[3].is_sign_positive(), "{note}: case {i}: {:?}", out.row(i));
            let reference = Quat::from_mat3(&mat64(m.row(i)));
            assert!(diff(&out.row(i), &qarr(reference)) < 1e-7, "{note}: case {i}");
        }
        // NaN in gives NaN out; infinity never panics.
        assert!(out.row(9).iter().all(|c| c.is_nan()), "{note}");
        let _ = out.row(10);
    }
}

#[test]
fn mat3_to_quat_near_pi_and_every_trace_sign() {
    // Rotations by angles from 0 to π about random axes, the last ones within 1e-6 of π:
    // every branch of Shepperd's choice and every sign of the trace.
    let mut rng = Rng(110);
    let pi = core::f64::consts::PI;
    let mut qs = Vec::new();
    for i in 0..20_000 {
        let axis = Vec3::from_array([0; 3].map(|_| rng.uniform(-1.0, 1.0)));
        let angle = match i % 4 {
            0 => rng.uniform(0.0, pi),
            1 => pi - rng.uniform(0.0, 1e-3),
            2 => pi - rng.uniform(0.0, 1e-6),
            _ => rng.uniform(0.0, 1e-3),
        };
        qs.push(Quat::from_axis_angle(axis, angle));
    }
    let m = rotation_matrices(&qs);
    let traces = (0..m.len()).map(|i| m.c[0][i] + m.c[4][i] + m.c[8][i]);
    assert!(traces.clone().any(|t| t < -0.99) && traces.clone().any(|t| t > 2.99));
    for k in every_backend_and_mode() {
        let e = from_matrix_errors(k, &m);
        assert!(e[0] <= 1e-6, "{}: {e:?}", all_modes_note(k));
    }
}

#[test]
fn mat3_to_quat_on_slightly_non_orthogonal_matrices() {
    // The reference normalises the same formula; away from a tie in Shepperd's choice
    // (where f32 and f64 may pick different candidates, each within O(‖E‖) of the rotation)
    // the kernel gives the reference's quaternion.
    let mut rng = Rng(111);
    let e_max = 1e-3;
    let m = perturbed_rotations(&mut rng, 100_000, e_max);
    for k in every_backend_and_mode() {
        let out = from_mat3(k, &m);
        let (mut worst, mut worst_near_tie) = (0.0f64, 0.0f64);
        for i in 0..m.len() {
            let r = mat64(m.row(i));
            let want = Quat::from_mat3(&r);
            let d = diff_up_to_sign(out.row(i), want);
            let mut cands = [r.m[0][0] + r.m[1][1] + r.m[2][2], r.m[0][0], r.m[1][1], r.m[2][2]];
            cands.sort_by(|a, b| b.total_cmp(a));
            if cands[0] - cands[1] > 1e-5 {
                worst = worst.max(d);
            } else {
                worst_near_tie = worst_near_tie.max(d);
            }
            let n = out.row(i).iter().map(|c| f64::from(*c).powi(2)).sum::<f64>();
            assert!((n - 1.0).abs() < 1e-6, "unit result");
        }
        assert!(worst <= 1e-6, "{}: {worst:e}", all_modes_note(k));
        assert!(worst_near_tie <= 4.0 * e_max, "{}: {worst_near_tie:e}", all_modes_note(k));
    }
}

/// `mat3_to_quat` squares the selected row of Shepperd's matrix, whose entries are about
/// four times the matrix entries: a scaled rotation at 1e18 still gives the f64 reference's
/// quaternion of the same entries, while at 1e19 and beyond the square overflows and every
/// component is zero (deterministic mode: `x · 1/√∞`) or NaN (the fast mode's estimate).
#[test]
fn mat3_to_quat_overflows_beyond_1e18() {
    let mut rng = Rng(113);
    let rots: Vec<[f64; 9]> =
        (0..20).map(|_| cols(&Quat::from_xyzw(rng.unit_quat()).to_mat3())).collect();
    let scaled = |s: f64| {
        Soa::from_rows(&rots.iter().map(|r| r.map(|v| (v * s) as f32)).collect::<Vec<_>>())
    };
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        for s in [1e17, 1e18] {
            let m = scaled(s);
            let out = from_mat3(k, &m);
            for i in 0..m.len() {
                let want = Quat::from_mat3(&mat64(m.row(i)));
                let d = diff_up_to_sign(out.row(i), want);
                assert!(d <= 1e-6, "{note}: scale {s:e}, matrix {i}: {:?} vs {want:?}", out.row(i));
            }
        }
        for s in [1e19, 1e20, 1e30] {
            let out = from_mat3(k, &scaled(s));
            for i in 0..out.len() {
                let q = out.row(i);
                assert!(q.iter().all(|c| *c == 0.0 || c.is_nan()), "{note}: scale {s:e}: {q:?}");
            }
        }
    }
}

/// `n` random rotations (the same ones for every call of the same `n`).
fn random_rotations(n: usize) -> Vec<Mat3<f64>> {
    let mut rng = Rng(114);
    (0..n).map(|_| Quat::from_xyzw(rng.unit_quat()).to_mat3()).collect()
}

/// `rots` with every entry multiplied by `s`, as f32 matrices.
fn scaled_columns(rots: &[Mat3<f64>], s: f64) -> Soa<9> {
    Soa::from_rows(&rots.iter().map(|r| cols(r).map(|v| (v * s) as f32)).collect::<Vec<_>>())
}

/// Whether `k`'s reciprocal square root is exact (`1/√∞ = 0`): the deterministic mode, and
/// the fast modes of the backends without an estimate instruction.
fn exact_rsqrt(k: Kernels) -> bool {
    k.precision() == Mode::Deterministic
        || matches!(k.backend(), Backend::Scalar | Backend::Simd128)
}

/// `orthonormalize` normalises each column by `1/√(v·v)` in f32: columns from 1e-18 to 1e18
/// long (squared lengths normal floats) still give the rotation; a column shorter than
/// about 1e-22, whose squared length underflows to zero, gives NaN.
#[test]
fn orthonormalize_at_the_limits_of_the_squared_length() {
    let rots = random_rotations(20);
    let scaled = |s: f64| scaled_columns(&rots, s);
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        for s in [1e-18, 1e-10, 1e10, 1e18] {
            let out = orthonormalize(k, &scaled(s));
            for (i, r) in rots.iter().enumerate() {
                let d = diff(&out.row(i), &cols(r));
                assert!(d <= 1e-6, "{note}: scale {s:e}, matrix {i}: {d:e} {:?}", out.row(i));
            }
        }
        for s in [1e-23, 1e-30] {
            let out = orthonormalize(k, &scaled(s));
            for i in 0..out.len() {
                assert!(
                    out.row(i).iter().any(|c| c.is_nan()),
                    "{note}: scale {s:e}: {:?}",
                    out.row(i)
                );
            }
        }
    }
}

/// Beyond the normal range of a column's squared length, as the rustdoc of `orthonormalize`
/// documents it. Longer than `√f32::MAX ≈ 1.84e19`: ±0 in all nine entries where the
/// reciprocal square root is exact (`1/√∞ = 0`: the deterministic mode, the scalar and
/// simd128 fast modes), NaN in all nine where it is an estimate refined by a Newton step
/// (`∞·0`: SSE2, AVX2, AVX-512 and NEON fast). Shorter than `√f32::MIN_POSITIVE ≈ 1.08e-19`
/// (`|c|²` subnormal): non-finite entries in the SSE2 and AVX2 fast modes, whose estimate
/// takes a subnormal as 0; elsewhere a gradual loss (measured on these 200 rotations: ≤ 1e-6
/// down to 3.8e-20, 5.3e-20 for AVX-512 fast; 1.0e-3 at 1e-21 in the deterministic mode).
#[test]
fn orthonormalize_beyond_the_squared_length_range() {
    let rots = random_rotations(200);
    let scaled = |s: f64| scaled_columns(&rots, s);
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        let fast = k.precision() == Mode::Fast;
        let exact_rsqrt = exact_rsqrt(k);
        let flushing_estimate = fast && matches!(k.backend(), Backend::Sse2 | Backend::Avx2);
        // Both ends of the normal range are accurate in every mode.
        for s in [1.2e-19, 1.7e19] {
            let out = orthonormalize(k, &scaled(s));
            for (i, r) in rots.iter().enumerate() {
                let d = diff(&out.row(i), &cols(r));
                assert!(d <= 1e-6, "{note}: scale {s:e}, matrix {i}: {d:e} {:?}", out.row(i));
            }
        }
        for s in [1.9e19, 1e20, 1e30, 1e38] {
            let out = orthonormalize(k, &scaled(s));
            for i in 0..out.len() {
                let row = out.row(i);
                if exact_rsqrt {
                    assert!(row.iter().all(|&c| c == 0.0), "{note}: scale {s:e}: {row:?}");
                } else {
                    assert!(row.iter().all(|c| c.is_nan()), "{note}: scale {s:e}: {row:?}");
                }
            }
        }
        for s in [1e-19, 5e-20, 1e-21] {
            let out = orthonormalize(k, &scaled(s));
            let mut worst = 0.0f64;
            for (i, r) in rots.iter().enumerate() {
                let row = out.row(i);
                if flushing_estimate {
                    assert!(row.iter().any(|c| !c.is_finite()), "{note}: scale {s:e}: {row:?}");
                } else {
                    assert!(row.iter().all(|c| c.is_finite()), "{note}: scale {s:e}: {row:?}");
                    worst = worst.max(diff(&row, &cols(r)));
                }
            }
            if exact_rsqrt {
                let bound = if s >= 5e-20 { 1e-6 } else { 2e-3 };
                assert!(worst <= bound, "{note}: scale {s:e}: {worst:e}");
            }
        }
    }
}

#[test]
fn axis_rotation_edge_cases() {
    let pi = core::f32::consts::PI;
    let angles = [0.0, -0.0, pi / 2.0, pi, -pi, 1e4, NAN, INF, -INF, 1e30, 1e-40];
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        let [rx, ry, rz] = axis_rotations(k, &angles);
        let id = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        for r in [&rx, &ry, &rz] {
            assert_eq!(r.row(0), id, "{note}");
            assert!(diff(&r.row(1), &id.map(f64::from)) == 0.0, "{note}");
        }
        // Rx(π/2) turns +y to +z; Ry(π/2) turns +z to +x; Rz(π/2) turns +x to +y.
        let x = rx.row(2);
        assert!(diff(&x, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0]) < 1e-7, "{note}");
        let y = ry.row(2);
        assert!(diff(&y, &[0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0]) < 1e-7, "{note}");
        let z = rz.row(2);
        assert!(diff(&z, &[0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0]) < 1e-7, "{note}");
        for (j, r) in [&rx, &ry, &rz].into_iter().enumerate() {
            let refs = |a: f32| {
                let a = f64::from(a);
                cols(
                    &[reference::rotation_x(a), reference::rotation_y(a), reference::rotation_z(a)]
                        [j],
                )
            };
            assert!(diff(&r.row(3), &refs(pi)) < 2e-7, "{note}");
            assert!(diff(&r.row(4), &refs(-pi)) < 2e-7, "{note}");
            assert!(diff(&r.row(5), &refs(1e4)) < 1e-6, "{note}");
            // NaN and ±∞: NaN in the four trigonometric entries, the others exact.
            for i in 6..9 {
                let row = r.row(i);
                assert_eq!(row.iter().filter(|c| c.is_nan()).count(), 4, "{note}: {row:?}");
                assert_eq!(row[4 * j], 1.0, "{note}: {row:?}");
            }
            // Huge angles: no panic (accuracy is only stated up to 1e4).
            let _ = r.row(9);
            // A denormal angle: the identity up to the tiny sine.
            assert!(diff(&r.row(10), &id.map(f64::from)) < 1e-39, "{note}");
        }
    }
    // Properties: orthonormal with det 1.
    let mut rng = Rng(112);
    let angles: Vec<f32> = (0..4096).map(|_| rng.uniform(-100.0, 100.0) as f32).collect();
    for k in every_backend_and_mode() {
        for r in axis_rotations(k, &angles) {
            for i in 0..angles.len() {
                let m = mat64(r.row(i));
                assert!(reference::orthogonality_residual(&m) < 1e-6);
                assert!((m.determinant() - 1.0).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn orthonormalize_edge_cases() {
    let rows: [[f32; 9]; 7] = [
        // identity: exact
        [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        // reflection: the third column comes back flipped
        [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
        // a scaled rotation (Rz(π/2)·5): the rotation
        [0.0, 5.0, 0.0, -5.0, 0.0, 0.0, 0.0, 0.0, 5.0],
        // zero first column: NaN
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        // parallel first two columns: NaN
        [1.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        // NaN: NaN
        [NAN, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        // infinity: no panic
        [INF, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    ];
    let m = Soa::from_rows(&rows);
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        let out = orthonormalize(k, &m);
        let id = rows[0].map(f64::from);
        if k.precision() == Mode::Deterministic {
            assert_eq!(out.row(0), rows[0], "{note}");
            assert_eq!(out.row(1), rows[0], "{note}");
        }
        assert!(diff(&out.row(0), &id) < 2e-7, "{note}: {:?}", out.row(0));
        assert!(diff(&out.row(1), &id) < 2e-7, "{note}: {:?}", out.row(1));
        let rz = [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        assert!(diff(&out.row(2), &rz) < 1e-7, "{note}: {:?}", out.row(2));
        // Exactly parallel columns give u = 0 only with the correctly rounded normalisation
        // of the deterministic mode; the fast mode's may leave rounding noise in u.
        for i in [3, 4, 5] {
            if i != 4 || k.precision() == Mode::Deterministic {
                assert!(out.row(i).iter().any(|c| c.is_nan()), "{note}: {i}: {:?}", out.row(i));
            }
        }
        // An infinite entry of the first column: NaN there, ±0 in the column's finite
        // entries where 1/√∞ is exactly 0 (NaN from the refined SIMD estimates), NaN in the
        // other two columns.
        let row = out.row(6);
        let exact_rsqrt = exact_rsqrt(k);
        assert!(row[0].is_nan(), "{note}: {row:?}");
        for c in &row[1..3] {
            assert!(if exact_rsqrt { *c == 0.0 } else { c.is_nan() }, "{note}: {row:?}");
        }
        assert!(row[3..].iter().all(|c| c.is_nan()), "{note}: {row:?}");
    }
}

// ---------------------------------------------------------------------------------------
// Length mismatches.

#[test]
fn mismatched_lengths_are_errors_and_write_nothing() {
    let q = Soa::<4>::zeros(5);
    let v = Soa::<3>::zeros(4);
    let m = Soa::<9>::zeros(5);
    let angles = [0.0f32; 5];
    let untouched3 = |o: &Soa<3>| o.c.iter().flatten().all(|c| c.is_nan());
    let untouched9 = |o: &Soa<9>| o.c.iter().flatten().all(|c| c.is_nan());
    for k in every_backend_and_mode() {
        let mut out = Soa::<3>::nans(5);
        let err = k.rotate_vec3(q.quats(), v.vec3s(), out.vec3s_mut()).unwrap_err();
        assert!(matches!(err, Error::LengthMismatch { what: "v", expected: 5, found: 4 }));
        let err = k.inverse_rotate_vec3(q.quats(), v.vec3s(), out.vec3s_mut()).unwrap_err();
        assert!(matches!(err, Error::LengthMismatch { what: "v", expected: 5, found: 4 }));
        assert!(untouched3(&out));
        let mut short = Soa::<3>::nans(4);
        let v5 = Soa::<3>::zeros(5);
        let err = k.rotate_vec3(q.quats(), v5.vec3s(), short.vec3s_mut()).unwrap_err();
        assert!(matches!(err, Error::LengthMismatch { what: "out", expected: 5, found: 4 }));
        assert!(k.inverse_rotate_vec3(q.quats(), v5.vec3s(), short.vec3s_mut()).is_err());
        assert!(untouched3(&short));

        let mut m4 = Soa::<9>::nans(4);
        let err = k.quat_to_mat3(q.quats(), m4.mat3s_mut()).unwrap_err();
        assert!(matches!(err, Error::LengthMismatch { what: "out", expected: 5, found: 4 }));
        assert!(k.orthonormalize(m.mat3s(), m4.mat3s_mut()).is_err());
        assert!(k.rotation_x(&angles, m4.mat3s_mut()).is_err());
        assert!(k.rotation_y(&angles, m4.mat3s_mut()).is_err());
        assert!(k.rotation_z(&angles, m4.mat3s_mut()).is_err());
        assert!(untouched9(&m4));
        let mut a4 = Soa::<12>::nans(4);
        assert!(k.quat_to_affine(q.quats(), a4.affines_mut()).is_err());
        assert!(a4.c.iter().flatten().all(|c| c.is_nan()));
        let mut q6 = Soa::<4>::nans(6);
        let err = k.mat3_to_quat(m.mat3s(), q6.quats_mut()).unwrap_err();
        assert!(matches!(err, Error::LengthMismatch { what: "out", expected: 5, found: 6 }));
        assert!(q6.c.iter().flatten().all(|c| c.is_nan()));
    }
}

// ---------------------------------------------------------------------------------------
// Property tests: every backend and mode against the reference.

fn rows_of<const K: usize>(rows: impl Iterator<Item = [f32; K]>) -> Soa<K> {
    Soa::from_rows(&rows.collect::<Vec<_>>())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn rotate_matches_the_reference(
        rows in prop::collection::vec((common::unit_quat(), common::vec3(), 0.1f64..4.0), 0..40)
    ) {
        let q = rows_of(rows.iter().map(|(q, _, s)| q.scale(*s).cast::<f32>().to_xyzw()));
        let v = rows_of(rows.iter().map(|(_, v, _)| v.to_array().map(|c| c as f32)));
        for k in every_backend_and_mode() {
            let e = rotate_errors(k, &q, &v, false);
            prop_assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: {:?}", all_modes_note(k), e);
        }
    }

    #[test]
    fn quat_to_matrix_matches_the_reference(
        rows in prop::collection::vec(common::unit_quat(), 0..40)
    ) {
        let q = rows_of(rows.iter().map(|q| q.cast::<f32>().to_xyzw()));
        for k in every_backend_and_mode() {
            let e = to_matrix_errors(k, &q);
            prop_assert!(e[0] <= 1e-6 && e[1] <= 1e-6, "{}: {:?}", all_modes_note(k), e);
        }
    }

    #[test]
    fn mat3_to_quat_matches_the_reference(
        rows in prop::collection::vec(common::rotation(), 0..40)
    ) {
        let m = rows_of(rows.iter().map(cols32));
        for k in every_backend_and_mode() {
            let e = from_matrix_errors(k, &m);
            prop_assert!(e[0] <= 1e-6, "{}: {:?}", all_modes_note(k), e);
        }
    }

    #[test]
    fn axis_rotations_match_the_reference(
        rows in prop::collection::vec(common::angle(), 0..40)
    ) {
        let angles: Vec<f32> = rows.iter().map(|a| *a as f32).collect();
        for k in every_backend_and_mode() {
            let e = axis_rotation_error(k, &angles);
            prop_assert!(e.iter().all(|e| *e <= 2e-7), "{}: {:?}", all_modes_note(k), e);
        }
    }

    #[test]
    fn orthonormalize_matches_the_reference(
        rows in prop::collection::vec((common::rotation(), prop::array::uniform9(-0.1f64..0.1)), 0..40)
    ) {
        let m = rows_of(rows.iter().map(|(r, e)| {
            let c = cols(r);
            core::array::from_fn(|j| (c[j] + e[j]) as f32)
        }));
        for k in every_backend_and_mode() {
            let e = orthonormalize_error(k, &m);
            prop_assert!(e <= 1e-6, "{}: {:e}", all_modes_note(k), e);
        }
    }
}

#[test]
fn the_deterministic_mode_is_the_default() {
    assert_eq!(Kernels::new().precision(), Mode::Deterministic);
}

#[test]
fn glam_agrees() {
    // glam 0.34 (f64) as an independent third opinion on the conventions.
    use glam::{DMat3, DQuat, DVec3};
    let mut rng = Rng(113);
    let n = 4096;
    let q = random_quats(&mut rng, n, (1.0, 1.0));
    let v = random_vecs(&mut rng, n, 1.0);
    let angles: Vec<f32> = (0..n).map(|_| rng.uniform(-10.0, 10.0) as f32).collect();
    for k in every_backend_and_mode() {
        let note = all_modes_note(k);
        let (r, inv, m) = (rotate(k, &q, &v), inverse_rotate(k, &q, &v), to_mat3(k, &q));
        let back = from_mat3(k, &m);
        let [rx, ry, rz] = axis_rotations(k, &angles);
        for (i, a) in angles.iter().enumerate() {
            let [x, y, z, w] = q.row(i).map(f64::from);
            let gq = DQuat::from_xyzw(x, y, z, w);
            let gv = DVec3::from_array(v.row(i).map(f64::from));
            assert!(diff(&r.row(i), &gq.mul_vec3(gv).to_array()) < 1e-6, "{note}");
            assert!(diff(&inv.row(i), &gq.inverse().mul_vec3(gv).to_array()) < 1e-6, "{note}");
            assert!(diff(&m.row(i), &DMat3::from_quat(gq).to_cols_array()) < 1e-6, "{note}");
            let gb = DQuat::from_mat3(&DMat3::from_cols_array(&m.row(i).map(f64::from)));
            let gb = Quat::new(gb.w, gb.x, gb.y, gb.z);
            assert!(diff_up_to_sign(back.row(i), gb) < 1e-6, "{note}");
            let a = f64::from(*a);
            assert!(diff(&rx.row(i), &DMat3::from_rotation_x(a).to_cols_array()) < 2e-7, "{note}");
            assert!(diff(&ry.row(i), &DMat3::from_rotation_y(a).to_cols_array()) < 2e-7, "{note}");
            assert!(diff(&rz.row(i), &DMat3::from_rotation_z(a).to_cols_array()) < 2e-7, "{note}");
        }
    }
}
