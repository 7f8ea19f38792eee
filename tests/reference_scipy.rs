//! The f64 reference path against test vectors written by scipy's
//! `scipy.spatial.transform.Rotation` and `Slerp` (tests/data/gen_scipy_vectors.py; what each
//! file holds is in tests/data/README.md).
//!
//! The files are compiled in with `include_str!`, so the test needs no file system at run
//! time. scipy's conventions are the crate's: quaternions scalar-last `[x, y, z, w]` (read
//! with `Quat::from_xyzw`), matrices row-major acting on column vectors, `a * b` applies `b`
//! first, and Euler sequence `"xyz"` is extrinsic, `"XYZ"` intrinsic.

use crate::common;

use common::quat_distance;
use core::f64::consts::{PI, TAU};
use quatlanes::EulerOrder;
use quatlanes::reference::{
    EulerAngles, Mat3, Quat, Vec3, euler_to_mat3, euler_to_quat, mat3_to_euler, mat3_to_rotvec,
    quat_slerp, quat_to_euler, quat_to_rotvec, rotvec_to_mat3, rotvec_to_quat,
};

const EULER: &str = include_str!("data/scipy_euler.txt");
const ROTVEC: &str = include_str!("data/scipy_rotvec.txt");
const QUAT_ROTVEC: &str = include_str!("data/scipy_quat_rotvec.txt");
const MATRIX: &str = include_str!("data/scipy_matrix.txt");
const PRODUCT: &str = include_str!("data/scipy_product.txt");
const APPLY: &str = include_str!("data/scipy_apply.txt");
const SLERP: &str = include_str!("data/scipy_slerp.txt");

/// One data line: its leading word fields, then its numbers.
struct Record<'a> {
    line: usize,
    words: Vec<&'a str>,
    nums: Vec<f64>,
}

impl Record<'_> {
    fn tag(&self) -> &str {
        self.words[self.words.len() - 1]
    }
    fn quat(&self, at: usize) -> Quat<f64> {
        Quat::from_xyzw([self.nums[at], self.nums[at + 1], self.nums[at + 2], self.nums[at + 3]])
    }
    fn vec3(&self, at: usize) -> Vec3<f64> {
        Vec3::new(self.nums[at], self.nums[at + 1], self.nums[at + 2])
    }
    fn mat3(&self, at: usize) -> Mat3<f64> {
        let n = &self.nums[at..at + 9];
        Mat3::from_rows([[n[0], n[1], n[2]], [n[3], n[4], n[5]], [n[6], n[7], n[8]]])
    }
}

/// Parses a data file: `#` lines are comments; every other non-empty line has `words` word
/// fields followed by exactly `nums` numbers. Also checks the header names scipy's version
/// and the seed, and that there are at least `min_records` records.
fn records(text: &str, words: usize, nums: usize, min_records: usize) -> Vec<Record<'_>> {
    assert!(
        text.lines().any(|l| l.starts_with("# scipy ") && l.contains(" seed ")),
        "data file header must name scipy's version and the seed"
    );
    let out: Vec<Record<'_>> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|(i, l)| {
            let fields: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(fields.len(), words + nums, "line {}: wrong field count", i + 1);
            let nums = fields[words..]
                .iter()
                .map(|f| f.parse::<f64>().unwrap_or_else(|e| panic!("line {}: {f}: {e}", i + 1)))
                .collect();
            Record { line: i + 1, words: fields[..words].to_vec(), nums }
        })
        .collect();
    assert!(out.len() >= min_records, "only {} records", out.len());
    out
}

fn vec_diff(a: Vec3<f64>, b: Vec3<f64>) -> f64 {
    a.max_abs_diff(b)
}

/// Angle of the rotation taking `a` to `b`, blind to the signs: `2·atan2(|v|, |w|)` of `a⁻¹ b`.
fn rotation_angle_between(a: Quat<f64>, b: Quat<f64>) -> f64 {
    let d = a.conjugate() * b;
    2.0 * d.vector().length().atan2(d.w.abs())
}

/// `x` reduced modulo 2π to `(−π, π]`.
fn wrap(x: f64) -> f64 {
    let r = x.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// Largest difference of two angle triples, the first and third compared modulo 2π (scipy
/// returns them in `[−π, π]`, the crate in `(−π, π]`).
fn euler_diff(got: [f64; 3], want: [f64; 3]) -> f64 {
    wrap(got[0] - want[0]).abs().max((got[1] - want[1]).abs()).max(wrap(got[2] - want[2]).abs())
}

// ---------------------------------------------------------------- Euler angles

/// The Euler records with their convention parsed from scipy's spelling.
fn euler_records() -> Vec<(EulerOrder, Record<'static>)> {
    let recs: Vec<_> = records(EULER, 2, 19, 24 * 26)
        .into_iter()
        .map(|r| {
            let order = EulerOrder::from_scipy(r.words[0])
                .unwrap_or_else(|| panic!("line {}: bad convention {}", r.line, r.words[0]));
            assert_eq!(order.scipy_name(), r.words[0]);
            (order, r)
        })
        .collect();
    // Every one of the 24 conventions, each with random, lock and near-lock records.
    for order in EulerOrder::ALL {
        for tag in ["rand", "lock", "near7", "near4"] {
            assert!(
                recs.iter().any(|(o, r)| *o == order && r.tag() == tag),
                "{order}: no {tag} records"
            );
        }
    }
    recs
}

#[test]
fn euler_to_mat3_matches_scipy_for_all_24_conventions() {
    for (order, r) in euler_records() {
        let angles = [r.nums[0], r.nums[1], r.nums[2]];
        let got = euler_to_mat3(order, angles);
        let d = got.max_abs_diff(&r.mat3(3));
        assert!(d <= 4e-15, "line {} ({order}, {}): diff {d:e}", r.line, r.tag());
    }
}

#[test]
fn euler_to_quat_matches_scipy_for_all_24_conventions() {
    for (order, r) in euler_records() {
        let angles = [r.nums[0], r.nums[1], r.nums[2]];
        let want = r.quat(12);
        let got = euler_to_quat(order, angles);
        // scipy composes the same elementary quaternions in the same order, so even the sign
        // agrees (the crate documents the sign as the product's, with no hemisphere chosen).
        let d = got.max_abs_diff(want);
        assert!(d <= 4e-15, "line {} ({order}, {}): {got:?} vs {want:?}", r.line, r.tag());
    }
}

/// Checks extracted angles against scipy's `as_euler` for one record.
fn check_extraction(order: EulerOrder, r: &Record<'_>, got: EulerAngles<f64>, from: &str) {
    let [a, b, c] = got.angles;
    let want = [r.nums[16], r.nums[17], r.nums[18]];
    let at = format!("line {} ({order}, {}, {from})", r.line, r.tag());
    // The documented ranges.
    assert!(a > -PI && a <= PI && c > -PI && c <= PI, "{at}: outer angles {a} {c}");
    if order.is_proper() {
        assert!((0.0..=PI).contains(&b), "{at}: middle angle {b}");
    } else {
        assert!((-PI / 2.0..=PI / 2.0).contains(&b), "{at}: middle angle {b}");
    }
    // The rebuilt rotation is always accurate, at and near gimbal lock too.
    let rebuilt = euler_to_mat3(order, got.angles).max_abs_diff(&r.mat3(3));
    assert!(rebuilt <= 4e-15, "{at}: rebuilt diff {rebuilt:e}");
    let d = euler_diff(got.angles, want);
    match r.tag() {
        "lock" => {
            // Both set the third angle to 0 and put the whole rotation in the first.
            assert!(got.gimbal_locked, "{at}: lock not flagged");
            assert_eq!(c, 0.0, "{at}");
            assert_eq!(want[2], 0.0, "{at}");
            assert!(d <= 1e-14, "{at}: {:?} vs {want:?} (diff {d:e})", got.angles);
        }
        "near7" => {
            // 1e-7 from lock is not lock for the crate (its tolerance is 16 ε on cos b), so
            // the angles are the general ones, conditioned like 1/1e-7. scipy calls most of
            // these records locked (its threshold is 1e-7 on the angle) and zeroes the third
            // angle, so its angles rebuild the rotation only to ~1e-7: compare angles only
            // where scipy did not flag lock; the rebuilt rotation was checked above.
            assert!(!got.gimbal_locked, "{at}: flagged as locked");
            if want[2] != 0.0 {
                assert!(d <= 1e-8, "{at}: {:?} vs {want:?} (diff {d:e})", got.angles);
            }
        }
        "near4" => {
            assert!(!got.gimbal_locked, "{at}: flagged as locked");
            assert!(d <= 1e-11, "{at}: {:?} vs {want:?} (diff {d:e})", got.angles);
        }
        _ => {
            assert!(!got.gimbal_locked, "{at}: flagged as locked");
            assert!(d <= 1e-12, "{at}: {:?} vs {want:?} (diff {d:e})", got.angles);
        }
    }
}

#[test]
fn mat3_to_euler_matches_scipy_as_euler_for_all_24_conventions() {
    for (order, r) in euler_records() {
        let got = mat3_to_euler(order, &r.mat3(3));
        check_extraction(order, &r, got, "matrix");
    }
}

#[test]
fn quat_to_euler_matches_scipy_as_euler_for_all_24_conventions() {
    for (order, r) in euler_records() {
        let q = r.quat(12);
        check_extraction(order, &r, quat_to_euler(order, q), "quat");
        // q and −q are the same rotation and give the same angles.
        assert_eq!(quat_to_euler(order, -q).angles, quat_to_euler(order, q).angles);
    }
}

// ---------------------------------------------------------------- rotation vectors

#[test]
fn rotvec_to_quat_matches_scipy() {
    for r in records(ROTVEC, 1, 19, 40) {
        let v = r.vec3(0);
        let want = r.quat(3);
        // scipy's from_rotvec gives w = cos(θ/2), the same sign as exp((0, v/2)).
        let got = rotvec_to_quat(v);
        let tol = 1e-15 * (1.0 + v.length());
        assert!(got.max_abs_diff(want) <= tol, "line {}: {got:?} vs {want:?}", r.line);
    }
}

#[test]
fn rotvec_to_mat3_matches_scipy() {
    for r in records(ROTVEC, 1, 19, 40) {
        let v = r.vec3(0);
        let want = r.mat3(7);
        let got = rotvec_to_mat3(v);
        let tol = 2e-15 * (1.0 + v.length());
        let d = got.max_abs_diff(&want);
        assert!(d <= tol, "line {} ({}): diff {d:e}", r.line, r.tag());
    }
}

#[test]
fn quat_to_rotvec_matches_scipy() {
    // The quaternions of from_rotvec, then quaternions of either sign: both sides take
    // w >= 0 first, so the shortest rotation vector (angle in [0, π]) must agree exactly.
    let a = records(ROTVEC, 1, 19, 40).into_iter().map(|r| (r.line, r.quat(3), r.vec3(16)));
    let b = records(QUAT_ROTVEC, 1, 7, 20).into_iter().map(|r| (r.line, r.quat(0), r.vec3(4)));
    for (line, q, want) in a.chain(b) {
        let got = quat_to_rotvec(q);
        let d = vec_diff(got, want);
        assert!(d <= 4e-15, "line {line}: {got:?} vs {want:?} (diff {d:e})");
        assert!(got.length() <= PI + 1e-15);
    }
}

#[test]
fn mat3_to_rotvec_matches_scipy() {
    for r in records(ROTVEC, 1, 19, 40) {
        let m = r.mat3(7);
        let want = r.vec3(16);
        let got = mat3_to_rotvec(&m);
        // The rebuilt rotation is always accurate.
        let rebuilt = rotvec_to_mat3(got).max_abs_diff(&m);
        assert!(rebuilt <= 1e-14, "line {} ({}): rebuilt diff {rebuilt:e}", r.line, r.tag());
        // The vector itself: exact π has two answers (v and −v), and scipy's choice follows
        // the rounding of w, so compare up to sign there. Near π the angle comes from atan2
        // of the skew part and the trace, and the axis from the symmetric part, so it stays
        // as accurate as elsewhere.
        let d = match r.tag() {
            "pi" => vec_diff(got, want).min(vec_diff(got, -want)),
            _ => vec_diff(got, want),
        };
        let tol = 1e-14;
        assert!(d <= tol, "line {} ({}): {got:?} vs {want:?} (diff {d:e})", r.line, r.tag());
    }
}

// ---------------------------------------------------------------- matrices

#[test]
fn mat3_to_quat_matches_scipy_up_to_sign() {
    let recs = records(MATRIX, 1, 13, 40);
    for tag in ["rand", "trace", "d0", "d1", "d2", "pi", "ident", "perturbed"] {
        assert!(recs.iter().any(|r| r.tag() == tag), "no {tag} records");
    }
    for r in recs {
        let m = r.mat3(0);
        let want = r.quat(9);
        let got = Quat::from_mat3(&m);
        // scipy projects a non-orthogonal matrix to the nearest rotation (SVD); Shepperd's
        // method only normalises, so the two agree to the size of the perturbation (1e-6).
        let tol = if r.tag() == "perturbed" { 3e-6 } else { 1e-15 };
        let d = quat_distance(got, want);
        assert!(d <= tol, "line {} ({}): {got:?} vs {want:?} (diff {d:e})", r.line, r.tag());
    }
}

#[test]
fn quat_to_mat3_matches_scipy() {
    for r in records(MATRIX, 1, 13, 40) {
        if r.tag() == "perturbed" {
            continue;
        }
        let want = r.mat3(0);
        let got = r.quat(9).to_mat3();
        let d = got.max_abs_diff(&want);
        assert!(d <= 1e-15, "line {} ({}): diff {d:e}", r.line, r.tag());
    }
}

// ---------------------------------------------------------------- products and apply

#[test]
fn hamilton_product_matches_scipy_composition() {
    // scipy's `a * b` applies b first, like ours, and gives the Hamilton product with the
    // same sign: so the comparison is not up to sign.
    let recs = records(PRODUCT, 0, 12, 20);
    for r in &recs {
        let (a, b, want) = (r.quat(0), r.quat(4), r.quat(8));
        let got = a * b;
        assert!(got.max_abs_diff(want) <= 1e-15, "line {}: {got:?} vs {want:?}", r.line);
    }
    // The order matters: with the factors swapped, every random pair misses scipy's result
    // (the first record, a and its inverse, commutes).
    let swapped_differs =
        recs.iter().filter(|r| quat_distance(r.quat(4) * r.quat(0), r.quat(8)) > 1e-3).count();
    assert_eq!(swapped_differs, recs.len() - 1);
    assert!(quat_distance(recs[0].quat(8), Quat::identity()) < 1e-15);
}

#[test]
fn rotating_vectors_matches_scipy_apply() {
    let recs = records(APPLY, 0, 10, 20);
    // The first record is the known value: +90° about z takes x to y.
    let first = &recs[0];
    assert!(vec_diff(first.vec3(7), Vec3::new(0.0, 1.0, 0.0)) < 1e-15);
    for r in &recs {
        let (q, v, want) = (r.quat(0), r.vec3(4), r.vec3(7));
        let tol = 1e-15 * (1.0 + v.length()) * 4.0;
        let got = q.rotate_vec3(v);
        assert!(vec_diff(got, want) <= tol, "line {}: {got:?} vs {want:?}", r.line);
        let got = q.to_mat3().mul_vec3(v);
        assert!(vec_diff(got, want) <= tol, "line {}: matrix {got:?} vs {want:?}", r.line);
    }
}

// ---------------------------------------------------------------- slerp

#[test]
fn slerp_matches_scipy() {
    let recs = records(SLERP, 1, 13, 100);
    for tag in ["pos", "neg", "close", "far", "half"] {
        assert!(recs.iter().any(|r| r.tag() == tag), "no {tag} records");
    }
    for r in &recs {
        let (a, b, t, want) = (r.quat(0), r.quat(4), r.nums[8], r.quat(9));
        let got = quat_slerp(a, b, t);
        let at = format!("line {} ({}, t = {t})", r.line, r.tag());
        assert!((got.norm() - 1.0).abs() <= 1e-15, "{at}: norm {}", got.norm());
        if r.tag() == "half" {
            // a⁻¹b is a rotation by π: two shortest paths, scipy and the crate may take
            // different ones. Both must move at constant speed along one of them.
            let from_a = rotation_angle_between(a, got);
            let to_b = rotation_angle_between(got, b);
            assert!((from_a - t * PI).abs() <= 1e-12, "{at}: {from_a} from a");
            assert!((to_b - (1.0 - t) * PI).abs() <= 1e-12, "{at}: {to_b} to b");
            continue;
        }
        // scipy's Slerp is the shortest rotation, a·from_rotvec(t·rotvec(a⁻¹b)); so is ours,
        // and with b flipped to a's hemisphere both give the same quaternion, sign included:
        // for a·b < 0 both end at −b.
        let d = got.max_abs_diff(want);
        assert!(d <= 1e-15, "{at}: {got:?} vs {want:?} (diff {d:e})");
        if t == 1.0 && r.tag() == "neg" {
            assert!(got.max_abs_diff(-b) <= 1e-15, "{at}: should end at -b");
        }
    }
}
