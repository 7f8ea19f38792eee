//! The f64 reference path against test vectors written by scipy's
//! `scipy.spatial.transform.Rotation` and `Slerp` (tests/data/gen_scipy_vectors.py; what each
//! file holds is in tests/data/README.md).
//!
//! The files are compiled in with `include_str!`, so the test needs no file system at run
//! time. scipy's conventions are the crate's: quaternions scalar-last `[x, y, z, w]` (read
//! with `Quat::from_xyzw`), matrices row-major acting on column vectors, `a * b` applies `b`
//! first, and Euler sequence `"xyz"` is extrinsic, `"XYZ"` intrinsic.

mod common;

use common::quat_distance;
use quatlanes::reference::{
    Mat3, Quat, Vec3, mat3_to_rotvec, quat_to_rotvec, rotvec_to_mat3, rotvec_to_quat,
};

const ROTVEC: &str = include_str!("data/scipy_rotvec.txt");
const QUAT_ROTVEC: &str = include_str!("data/scipy_quat_rotvec.txt");
const MATRIX: &str = include_str!("data/scipy_matrix.txt");
const PRODUCT: &str = include_str!("data/scipy_product.txt");
const APPLY: &str = include_str!("data/scipy_apply.txt");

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
        Quat::from_xyzw([
            self.nums[at],
            self.nums[at + 1],
            self.nums[at + 2],
            self.nums[at + 3],
        ])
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
        text.lines()
            .any(|l| l.starts_with("# scipy ") && l.contains(" seed ")),
        "data file header must name scipy's version and the seed"
    );
    let out: Vec<Record<'_>> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|(i, l)| {
            let fields: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(
                fields.len(),
                words + nums,
                "line {}: wrong field count",
                i + 1
            );
            let nums = fields[words..]
                .iter()
                .map(|f| {
                    f.parse::<f64>()
                        .unwrap_or_else(|e| panic!("line {}: {f}: {e}", i + 1))
                })
                .collect();
            Record {
                line: i + 1,
                words: fields[..words].to_vec(),
                nums,
            }
        })
        .collect();
    assert!(out.len() >= min_records, "only {} records", out.len());
    out
}

fn vec_diff(a: Vec3<f64>, b: Vec3<f64>) -> f64 {
    a.max_abs_diff(b)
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
        assert!(
            got.max_abs_diff(want) <= tol,
            "line {}: {got:?} vs {want:?}",
            r.line
        );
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
    let a = records(ROTVEC, 1, 19, 40)
        .into_iter()
        .map(|r| (r.line, r.quat(3), r.vec3(16)));
    let b = records(QUAT_ROTVEC, 1, 7, 20)
        .into_iter()
        .map(|r| (r.line, r.quat(0), r.vec3(4)));
    for (line, q, want) in a.chain(b) {
        let got = quat_to_rotvec(q);
        let d = vec_diff(got, want);
        assert!(d <= 4e-15, "line {line}: {got:?} vs {want:?} (diff {d:e})");
        assert!(got.length() <= core::f64::consts::PI + 1e-15);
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
        assert!(
            rebuilt <= 1e-14,
            "line {} ({}): rebuilt diff {rebuilt:e}",
            r.line,
            r.tag()
        );
        // The vector itself: exact π has two answers (v and −v), and scipy's choice follows
        // the rounding of w, so compare up to sign there. Near π the angle comes from atan2
        // of the skew part and the trace, and the axis from the symmetric part, so it stays
        // as accurate as elsewhere.
        let d = match r.tag() {
            "pi" => vec_diff(got, want).min(vec_diff(got, -want)),
            _ => vec_diff(got, want),
        };
        let tol = 1e-14;
        assert!(
            d <= tol,
            "line {} ({}): {got:?} vs {want:?} (diff {d:e})",
            r.line,
            r.tag()
        );
    }
}

// ---------------------------------------------------------------- matrices

#[test]
fn mat3_to_quat_matches_scipy_up_to_sign() {
    let recs = records(MATRIX, 1, 13, 40);
    for tag in [
        "rand",
        "trace",
        "d0",
        "d1",
        "d2",
        "pi",
        "ident",
        "perturbed",
    ] {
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
        assert!(
            d <= tol,
            "line {} ({}): {got:?} vs {want:?} (diff {d:e})",
            r.line,
            r.tag()
        );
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
        assert!(
            got.max_abs_diff(want) <= 1e-15,
            "line {}: {got:?} vs {want:?}",
            r.line
        );
    }
    // The order matters: with the factors swapped, every random pair misses scipy's result
    // (the first record, a and its inverse, commutes).
    let swapped_differs = recs
        .iter()
        .filter(|r| quat_distance(r.quat(4) * r.quat(0), r.quat(8)) > 1e-3)
        .count();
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
        assert!(
            vec_diff(got, want) <= tol,
            "line {}: {got:?} vs {want:?}",
            r.line
        );
        let got = q.to_mat3().mul_vec3(v);
        assert!(
            vec_diff(got, want) <= tol,
            "line {}: matrix {got:?} vs {want:?}",
            r.line
        );
    }
}
