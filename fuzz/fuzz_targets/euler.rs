//! Matrix → Euler → matrix (and quaternion → Euler → matrix) for all 24 conventions, through
//! the reference and through the batched kernels on every backend and mode, with the middle
//! angle biased to gimbal lock: exactly ±π/2 (Tait–Bryan) or 0 / π (proper Euler), tiny
//! offsets from it, and anywhere.
//!
//! Checked, for rotation matrices (built in `f64` from the angles, rounded to `f32`):
//! - the `f64` reference rebuilds the matrix within 1e-6 (the input's own distance from a
//!   rotation is below 2e-7, and the reference adds rounding of order 1e-15);
//! - the batched kernels rebuild it within their documented 2e-6 plus that distance (the
//!   rounded matrix's max-entry distance from the exact rotation), the angles are in their
//!   documented ranges (outer ones in `(−π, π]` as `f32` values), the lock flag is set at exact
//!   lock and then the third angle is 0, and away from lock (≥ 0.1 rad) each angle is within
//!   2e-6 of the reference's;
//! - quaternion → Euler on the same rotations, the quaternions sometimes scaled by 1e-6..1e9
//!   (the formulas are homogeneous): the rebuilt matrix within 2e-6 of `q/|q|`'s, exact lock
//!   flagged;
//! - the deterministic mode is bit-identical to the scalar backend;
//! - hostile entries (NaN, ±∞, any bits; non-orthogonal matrices): no panic, bit identity,
//!   NaN angles and no flag for any non-finite entry, angles in range and `c = 0` when flagged
//!   for the rest, `q` and `−q` the same bits, the zero quaternion `(0, b₀, 0)` flagged.
#![no_main]

use arbitrary::{Result, Unstructured};
use core::f64::consts::{FRAC_PI_2, PI};
use libfuzzer_sys::fuzz_target;
use quatlanes::reference::{self, Mat3, Quat};
use quatlanes::{EulerOrder, Mode};
use quatlanes_fuzz::*;

#[path = "../../tests/common/catalogue.rs"]
#[allow(dead_code)]
mod catalogue;

use catalogue::euler_run;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let _ = match u.arbitrary::<u8>().unwrap_or(0) % 3 {
        0 => hostile(&mut u),
        _ => round_trip(&mut u),
    };
});

const MAX_LEN: usize = 40;

/// The middle angle: at a lock angle, a tiny offset from one, or anywhere in range.
fn middle(u: &mut Unstructured<'_>, proper: bool) -> Result<(f64, bool)> {
    let locks: &[f64] = if proper { &[0.0, PI] } else { &[FRAC_PI_2, -FRAC_PI_2] };
    let lock = locks[usize::from(u.arbitrary::<bool>()?)];
    let tag: u8 = u.arbitrary()?;
    let toward = if lock > 0.0 { -1.0 } else { 1.0 };
    Ok(match tag % 4 {
        0 => (lock, true),
        // Into the range by 10^-9 .. 10^-1 rad.
        1 | 2 => (lock + toward * log_uniform(u, -9.0, -1.0)?, false),
        _ => {
            let (lo, hi) = if proper { (0.0, PI) } else { (-FRAC_PI_2, FRAC_PI_2) };
            (in_range(u, lo, hi)?, false)
        }
    })
}

/// An outer angle: often exactly 0 or ±π, otherwise anywhere in (−π, π].
fn outer(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(match u.arbitrary::<u8>()? % 5 {
        0 => 0.0,
        1 => PI,
        2 => -FRAC_PI_2,
        _ => in_range(u, -PI, PI)?,
    })
}

fn cols(m: &Mat3<f64>) -> [f64; 9] {
    let c = m.to_cols();
    [c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0], c[2][1], c[2][2]]
}

fn mat(m: &[f64; 9]) -> Mat3<f64> {
    Mat3::from_cols([[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]])
}

/// The wrapped difference of two angles (so that −π and π agree).
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    d.min(2.0 * PI - d)
}

fn round_trip(u: &mut Unstructured<'_>) -> Result<()> {
    let n = u.int_in_range(0..=MAX_LEN)?;
    // One batch per convention: the same bytes, read again, give each its own lock angles.
    let seed: Vec<u8> = (0..n * 12).map(|_| u.arbitrary::<u8>().unwrap_or(0)).collect();
    let handles = all_handles();
    // One convention per input (coverage guides the choice), or all 24 on the same bytes.
    let pick = u.int_in_range(0..=24usize)?;
    for order in EulerOrder::ALL
        .into_iter()
        .enumerate()
        .filter(|(i, _)| pick == 24 || *i == pick)
        .map(|(_, o)| o)
    {
        let mut v = Unstructured::new(&seed);
        let proper = order.is_proper();
        let mut locked = Vec::with_capacity(n);
        let mut rows = Vec::with_capacity(n);
        let mut scales = Vec::with_capacity(n);
        for _ in 0..n {
            let (b, at_lock) = middle(&mut v, proper)?;
            let angles = [outer(&mut v)?, b, outer(&mut v)?];
            let exact = cols(&reference::euler_to_mat3(order, angles));
            let m = exact.map(f32_round);
            scales.push(if v.arbitrary::<u8>()? % 4 == 0 {
                log_uniform(&mut v, -6.0, 9.0)?
            } else {
                1.0
            });
            locked.push(at_lock);
            rows.push((angles, m, max_abs_diff(&m, &exact)));
        }
        // The reference, in f64 on the rounded entries.
        for (angles, m, _) in &rows {
            let e = reference::mat3_to_euler(order, &mat(m));
            let back = cols(&reference::euler_to_mat3(order, e.angles));
            let d = max_abs_diff(&back, m);
            assert!(d <= 1e-6, "reference {}: {angles:?} rebuilt off by {d:e}", order.scipy_name());
            // The f32 reference rebuilds within its own lock tolerance (16 ε) and rounding.
            let m32 = Mat3::from_cols(mat(m).to_cols().map(|c| c.map(|x| x as f32)));
            let e32 = reference::mat3_to_euler(order, &m32);
            let back32 = cols(&reference::euler_to_mat3(order, e32.angles.map(f64::from)));
            let d32 = max_abs_diff(&back32, m);
            assert!(
                d32 <= 4e-6,
                "f32 reference {}: {angles:?} rebuilt off by {d32:e}",
                order.scipy_name()
            );
        }
        let entries: Vec<Vec<f32>> =
            (0..9).map(|c| rows.iter().map(|(_, m, _)| m[c] as f32).collect()).collect();
        let refs: Vec<&[f32]> = entries.iter().map(|v| v.as_slice()).collect();
        let mut scalar_out = None;
        for k in &handles {
            let mut out = vec![vec![0.0f32; n]; 4];
            euler_run(3, order, *k, &refs, &mut out).expect("equal lengths are accepted");
            if k.precision() == Mode::Deterministic {
                match &scalar_out {
                    None => scalar_out = Some(out.clone()),
                    Some(s) => same_bits(
                        s,
                        &out,
                        &format!("mat3_to_euler {} on {k:?}", order.scipy_name()),
                    ),
                }
            }
            for (e, (angles, want, distance)) in rows.iter().enumerate() {
                let got: [f64; 3] = [0, 1, 2].map(|c| f64::from(out[c][e]));
                let flag = out[3][e] != 0.0;
                let name = order.scipy_name();
                // Rebuilt exactly (in f64) from the f32 angles, as the bound is stated.
                let rebuilt = cols(&reference::euler_to_mat3(order, got));
                let d = max_abs_diff(&rebuilt, want);
                let bound = 2e-6 + distance;
                assert!(
                    d <= bound,
                    "mat3_to_euler {name} on {k:?}: {angles:?} rebuilt off by {d:e} > {bound:e} (flag {flag})"
                );
                check_ranges(order, got, &format!("mat3_to_euler {name} on {k:?} for {angles:?}"));
                if locked[e] {
                    assert!(
                        flag,
                        "mat3_to_euler {name} on {k:?}: exact lock {angles:?} not flagged: {got:?}"
                    );
                }
                if flag {
                    assert!(got[2] == 0.0, "{name} on {k:?}: locked but third angle {}", got[2]);
                }
                // Away from lock, the angles themselves against the f64 reference.
                let lock_distance = if order.is_proper() {
                    angles[1].abs().min((PI - angles[1]).abs())
                } else {
                    (FRAC_PI_2 - angles[1].abs()).abs()
                };
                if lock_distance >= 0.1 {
                    let r = reference::mat3_to_euler(order, &mat(want));
                    for (g, w) in got.iter().zip(r.angles) {
                        let d = angle_diff(*g, w);
                        assert!(
                            d <= 2e-6,
                            "mat3_to_euler {name} on {k:?}: {got:?} vs {:?} ({d:e})",
                            r.angles
                        );
                    }
                }
            }
            // Quaternion → Euler → matrix on the same rotations (quaternions from f64).
            let quats: Vec<Vec<f32>> = {
                let q: Vec<[f64; 4]> = rows
                    .iter()
                    .zip(&scales)
                    .map(|((angles, _, _), s)| {
                        reference::euler_to_quat(order, *angles).to_xyzw().map(|c| c * s)
                    })
                    .collect();
                (0..4).map(|c| q.iter().map(|q| q[c] as f32).collect()).collect()
            };
            let qrefs: Vec<&[f32]> = quats.iter().map(|v| v.as_slice()).collect();
            let mut qa = vec![vec![0.0f32; n]; 4];
            euler_run(2, order, *k, &qrefs, &mut qa).expect("equal lengths are accepted");
            for e in 0..n {
                let q = Quat::from_xyzw([0, 1, 2, 3].map(|c| f64::from(quats[c][e])));
                let want = cols(&q.normalize().to_mat3());
                let rebuilt =
                    cols(&reference::euler_to_mat3(order, [0, 1, 2].map(|c| f64::from(qa[c][e]))));
                let d = max_abs_diff(&rebuilt, &want);
                assert!(
                    d <= 2e-6,
                    "quat_to_euler {} on {k:?}: rebuilt off by {d:e} (|q| = {})",
                    order.scipy_name(),
                    q.norm()
                );
                let got = [0, 1, 2].map(|c| f64::from(qa[c][e]));
                check_ranges(order, got, &format!("quat_to_euler {} on {k:?}", order.scipy_name()));
                if qa[3][e] != 0.0 {
                    assert!(
                        got[2] == 0.0,
                        "quat_to_euler {} on {k:?}: locked but third angle {}",
                        order.scipy_name(),
                        got[2]
                    );
                }
                if locked[e] {
                    assert!(
                        qa[3][e] != 0.0,
                        "quat_to_euler {} on {k:?}: exact lock not flagged",
                        order.scipy_name()
                    );
                }
            }
        }
    }
    Ok(())
}

/// The documented ranges: `a`, `c` in `(−π, π]`, `b` in `[−π/2, π/2]` or `[0, π]` (`f32`
/// values of the constants).
fn check_ranges(order: EulerOrder, got: [f64; 3], what: &str) {
    let pi = f64::from(core::f32::consts::PI);
    let half = f64::from(core::f32::consts::FRAC_PI_2);
    for a in [got[0], got[2]] {
        assert!(a > -pi && a <= pi, "{what}: outer angle {a} of {got:?} not in (−π, π]");
    }
    let (lo, hi) = if order.is_proper() { (0.0, pi) } else { (-half, half) };
    assert!(got[1] >= lo && got[1] <= hi, "{what}: middle angle of {got:?} not in [{lo}, {hi}]");
}

fn hostile(u: &mut Unstructured<'_>) -> Result<()> {
    let n = u.int_in_range(0..=MAX_LEN)?;
    let order = EulerOrder::ALL[u.int_in_range(0..=23usize)?];
    // A rotation with some entries replaced by hostile values (or all of them).
    let all_hostile = u.arbitrary::<bool>()?;
    let mut entries = vec![vec![0.0f32; n]; 9];
    for e in 0..n {
        let q = unit_quat(u)?;
        let m = cols(&Quat::from_xyzw(q).to_mat3());
        for c in 0..9 {
            entries[c][e] = if all_hostile || u.arbitrary::<u8>()? % 8 == 0 {
                hostile_f32(u)?
            } else {
                m[c] as f32
            };
        }
    }
    let refs: Vec<&[f32]> = entries.iter().map(|v| v.as_slice()).collect();
    let quats: Vec<&[f32]> = refs[..4].to_vec();
    for which in [2usize, 3] {
        let s: &[&[f32]] = if which == 2 { &quats } else { &refs };
        let mut want = vec![vec![0.0f32; n]; 4];
        euler_run(which, order, scalar(), s, &mut want).expect("equal lengths are accepted");
        for k in all_handles() {
            let mut got = vec![vec![0.0f32; n]; 4];
            euler_run(which, order, k, s, &mut got).expect("equal lengths are accepted");
            if k.precision() == Mode::Deterministic {
                same_bits(
                    &want,
                    &got,
                    &format!("extraction {which} {} on {k:?}", order.scipy_name()),
                );
            }
            for e in 0..n {
                let a = [got[0][e], got[1][e], got[2][e]];
                let name = order.scipy_name();
                if s.iter().any(|c| !c[e].is_finite()) {
                    assert!(
                        a.iter().all(|x| x.is_nan()),
                        "{which} {name} on {k:?}: non-finite in, {a:?} out"
                    );
                    assert!(got[3][e] == 0.0, "{which} {name} on {k:?}: non-finite in, flag set");
                } else if !a.iter().any(|x| x.is_nan()) {
                    // Finite in (any matrix, any quaternion): the ranges and the lock rule.
                    check_ranges(order, a.map(f64::from), &format!("{which} {name} on {k:?}"));
                    if got[3][e] != 0.0 {
                        assert!(
                            a[2] == 0.0,
                            "{which} {name} on {k:?}: locked but third angle {}",
                            a[2]
                        );
                    }
                }
                // "The zero quaternion gives (0, b₀, 0) with b₀ the lock angle −π/2 resp. 0,
                // flagged."
                if which == 2 && s.iter().all(|c| c[e] == 0.0) {
                    let b0 = if order.is_proper() { 0.0 } else { -core::f32::consts::FRAC_PI_2 };
                    assert!(
                        a == [0.0, b0, 0.0] && got[3][e] == 1.0,
                        "quat_to_euler {name} on {k:?}: zero quaternion gives {a:?}, flag {}",
                        got[3][e]
                    );
                }
            }
            // "q and −q give the same bits."
            if which == 2 {
                let neg: Vec<Vec<f32>> = s.iter().map(|c| c.iter().map(|x| -x).collect()).collect();
                let neg_refs: Vec<&[f32]> = neg.iter().map(|v| v.as_slice()).collect();
                let mut flipped = vec![vec![0.0f32; n]; 4];
                euler_run(2, order, k, &neg_refs, &mut flipped)
                    .expect("equal lengths are accepted");
                same_bits(
                    &got,
                    &flipped,
                    &format!("quat_to_euler {} on {k:?}: q against −q", order.scipy_name()),
                );
            }
        }
    }
    Ok(())
}
