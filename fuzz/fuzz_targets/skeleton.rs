//! Arbitrary parent arrays and poses through `Skeleton::new`, `LocalToModelJob` (whole and
//! sub-range) and `CrowdLocalToModelJob`, on every backend and mode.
//!
//! - Parents: `Skeleton::new` accepts exactly the parents-first arrays of at most
//!   `MAX_JOINTS` joints and otherwise returns the error naming the first bad joint (the same
//!   as the reference `Hierarchy` with any number of roots); `levels()` is `Some` exactly for
//!   level-ordered arrays, and `level_order()` is the breadth-first permutation whose remapped
//!   skeleton is valid, level-ordered, and gives each joint the same model bits.
//! - Bounded poses (translations in ±1, unit rotations, scales of magnitude 0.5..1.5, mirrors
//!   included): every model matrix within the bound below of `reference::local_to_model` in
//!   `f64` on the same `f32` inputs, for the single job and the crowd job.
//! - Any poses (hostile floats): no panic; the deterministic mode bit-identical to the scalar
//!   backend; NaN stays in its joint's subtree (a joint's model depends only on its own and
//!   its ancestors' poses); a sub-range update equals the whole update on its joints and
//!   writes nothing else; the crowd job equals the single job per character; wrong lengths
//!   and ranges are errors that write nothing.
//!
//! The bound: joint `j` at depth `d` (roots 0) with chain scale `S_j` (the product of the
//! largest |scale| of `j` and its ancestors) and reach `T_j = T_parent + S_parent·|t_j|₁`
//! (`|t_j|₁` for a root), every entry within `2e-6·(d + 1)·(S_j + T_j)`. Why: each level
//! adds one TRS → affine (≤ 1e-6 relative to `S`) and one 3×4 product (three-term sums,
//! a few ulp relative to `|parent|·|local|`), and the error already in the parent is carried
//! with the factor `|local| ≤ S`; translations add their lever arm `S_parent·|t_j|`. That is
//! the documented "≤ 2e-6 relative to the product of the chain's scales per level of depth"
//! with the translations' reach made explicit.
#![no_main]

use arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use quatlanes::reference::{self, Hierarchy, Mat4, Quat, Roots, Vec3};
use quatlanes::skeleton::{CrowdLocalToModelJob, LocalToModelJob, MAX_JOINTS, NO_PARENT, Skeleton};
use quatlanes::{AffinesMut, Error, Kernels, Mode, Trs};
use quatlanes_fuzz::*;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let _ = run(&mut u);
});

const MAX_LEN: usize = 80;

fn parents(u: &mut Unstructured<'_>) -> Result<Vec<u16>> {
    let n = u.int_in_range(0..=MAX_LEN)?;
    // How often a parent is arbitrary (often invalid): never, rarely or often.
    let wild = u.int_in_range(0u8..=2)?;
    (0..n)
        .map(|j| {
            let tag: u8 = u.arbitrary()?;
            Ok(match (wild, tag % 16) {
                (_, 0) => NO_PARENT,
                (1, 1) | (2, 1..=6) => u.arbitrary::<u16>()? % (n as u16 + 3),
                (2, 7) => u.arbitrary()?,
                _ if j == 0 => NO_PARENT,
                // Often the previous joint (chains: depth), else any earlier one.
                (_, 8..=11) => (j - 1) as u16,
                _ => u.int_in_range(0..=j - 1)? as u16,
            })
        })
        .collect()
}

/// The error `Skeleton::new` must give: the reference hierarchy's, with any number of roots
/// (it checks the joint limit too).
fn expected(parents: &[u16]) -> core::result::Result<(), Error> {
    Hierarchy::new(parents, Roots::Many).map(|_| ())
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    // Rarely, an array at or past the joint limit (all roots, or one bad parent at the end).
    if u.arbitrary::<u8>()? == 0 {
        let n = MAX_JOINTS + usize::from(u.int_in_range(0u8..=2)?);
        let mut parents = vec![NO_PARENT; n];
        if let Some(last) = parents.last_mut() {
            *last = u.arbitrary()?;
        }
        let got = Skeleton::new(&parents).map(|_| ()).map_err(|e| e);
        let want = expected(&parents);
        assert_eq!(got, want, "{n} joints, the last one's parent {:?}", parents.last());
        return Ok(());
    }
    let parents = parents(u)?;
    let got = Skeleton::new(&parents);
    let want = expected(&parents);
    assert_eq!(got.as_ref().map(|_| ()).map_err(|e| *e), want, "Skeleton::new({parents:?})");
    let Ok(sk) = got else { return Ok(()) };
    let n = parents.len();
    let bounded = u.arbitrary::<bool>()?;
    let pose = if bounded { bounded_pose(u, n)? } else { hostile_pose(u, n)? };
    let handles = all_handles();

    // The whole skeleton on every backend.
    let want = bounded.then(|| reference_models(&parents, &pose));
    let scalar_models = single(scalar(), &sk, &pose);
    for k in &handles {
        let m = single(*k, &sk, &pose);
        if k.precision() == Mode::Deterministic {
            same_bits(&m, &scalar_models, &format!("LocalToModelJob on {k:?}"));
        }
        if let Some(w) = &want {
            check_reference(w, &m, &format!("LocalToModelJob on {k:?}"));
        }
    }

    level_order(&sk, &parents, &pose, &scalar_models);

    // NaN (or anything) in joints outside one joint's chain does not reach it.
    if n > 0 {
        let j = u.int_in_range(0..=n - 1)?;
        let mut chain = vec![false; n];
        let mut at = Some(j);
        while let Some(a) = at {
            chain[a] = true;
            at = sk.parent(a);
        }
        let mut poisoned = pose.clone();
        for x in poisoned.iter_mut() {
            for (i, v) in x.iter_mut().enumerate() {
                if !chain[i] {
                    *v = f32::NAN;
                }
            }
        }
        for k in &handles {
            let a = single(*k, &sk, &pose);
            let b = single(*k, &sk, &poisoned);
            for c in 0..12 {
                assert_eq!(
                    canonical_bits(a[c][j]),
                    canonical_bits(b[c][j]),
                    "{k:?}: NaN outside joint {j}'s chain reached it (entry {c}); parents {parents:?}"
                );
            }
        }
    }

    // A sub-range (or an invalid one).
    let from = u.int_in_range(0..=n + 1)?;
    let to = u.int_in_range(0..=n + 1)?;
    for k in &handles {
        let full = single(*k, &sk, &pose);
        let mut models = full.clone();
        let valid = from <= to && to <= n;
        if valid {
            for c in &mut models {
                for x in &mut c[from..to] {
                    *x = sentinel();
                }
            }
        }
        let before = models.clone();
        let r = {
            let mut job = LocalToModelJob::new(&sk, trs(&pose), affines_mut(&mut models));
            job.from = from;
            job.to = to;
            job.run_with(*k)
        };
        if valid {
            assert_eq!(r, Ok(()), "{k:?}: range {from}..{to} of {n}");
            same_bits(
                &models,
                &full,
                &format!("{k:?}: range {from}..{to} against the whole update"),
            );
        } else {
            assert!(
                matches!(r, Err(Error::InvalidArgument { .. })),
                "{k:?}: range {from}..{to} of {n} gave {r:?}"
            );
            same_bits(&models, &before, "an invalid range wrote");
        }
    }

    // A crowd: characters side by side, each its own pose (rotated copies of the one pose).
    let characters = u.int_in_range(0..=5usize)?;
    let per: Vec<Vec<Vec<f32>>> = (0..characters)
        .map(|c| {
            let mut p = pose.clone();
            for x in &mut p {
                x.rotate_left(if n == 0 { 0 } else { c % n });
            }
            p
        })
        .collect();
    // Joint-major: element j·characters + c.
    let crowd_pose: Vec<Vec<f32>> =
        (0..10).map(|s| (0..n).flat_map(|j| per.iter().map(move |p| p[s][j])).collect()).collect();
    let per_want: Vec<Want> =
        if bounded { per.iter().map(|p| reference_models(&parents, p)).collect() } else { vec![] };
    for k in &handles {
        let mut models = vec![vec![sentinel(); n * characters]; 12];
        CrowdLocalToModelJob {
            skeleton: &sk,
            characters,
            locals: trs(&crowd_pose),
            models: affines_mut(&mut models),
        }
        .run_with(*k)
        .expect("matching lengths");
        for (c, p) in per.iter().enumerate() {
            let one = single(*k, &sk, p);
            let mine: Vec<Vec<f32>> =
                models.iter().map(|m| (0..n).map(|j| m[j * characters + c]).collect()).collect();
            if k.precision() == Mode::Deterministic {
                same_bits(
                    &mine,
                    &one,
                    &format!("crowd character {c} on {k:?} against the single job"),
                );
            }
            if let Some(w) = per_want.get(c) {
                check_reference(w, &mine, &format!("CrowdLocalToModelJob character {c} on {k:?}"));
            }
        }
        // A wrong length is an error that writes nothing.
        if n > 0 && characters > 0 {
            let mut short = vec![vec![sentinel(); n * characters - 1]; 12];
            let r = CrowdLocalToModelJob {
                skeleton: &sk,
                characters,
                locals: trs(&crowd_pose),
                models: affines_mut(&mut short),
            }
            .run_with(*k);
            assert!(matches!(r, Err(Error::LengthMismatch { .. })), "{r:?}");
            assert!(short.iter().flatten().all(|x| is_sentinel(*x)));
        }
    }

    // Wrong lengths for the single job.
    if n > 0 {
        let mut short = vec![vec![sentinel(); n - 1]; 12];
        let r = LocalToModelJob::new(&sk, trs(&pose), affines_mut(&mut short)).run_with(scalar());
        assert!(matches!(r, Err(Error::LengthMismatch { .. })), "{r:?}");
        assert!(short.iter().flatten().all(|x| is_sentinel(*x)));
    }
    Ok(())
}

/// The depth of every joint.
fn depths(parents: &[u16]) -> Vec<usize> {
    let mut d = vec![0usize; parents.len()];
    for j in 0..parents.len() {
        if parents[j] != NO_PARENT {
            d[j] = d[usize::from(parents[j])] + 1;
        }
    }
    d
}

/// `levels()` and `level_order()` against their definitions, and the reordered skeleton's
/// models against the original's, joint by joint, bit for bit (the scalar backend).
fn level_order(sk: &Skeleton<'_>, parents: &[u16], pose: &[Vec<f32>], models: &[Vec<f32>]) {
    let n = parents.len();
    let d = depths(parents);
    let sorted = d.windows(2).all(|w| w[0] <= w[1]);
    // Level order as `levels()` defines it: sorted by depth (roots first).
    let levels = d.iter().max().map_or(0, |m| m + 1);
    assert_eq!(
        sk.levels(),
        if sorted { Some(levels) } else { None },
        "levels() of {parents:?} (depths {d:?})"
    );
    let order = sk.level_order();
    // Breadth first: roots in index order, then each joint's children in index order, taken
    // in the order the joints were reached.
    let mut want: Vec<u16> =
        (0..n as u16).filter(|j| parents[usize::from(*j)] == NO_PARENT).collect();
    let mut next = 0;
    while next < want.len() {
        let p = want[next];
        want.extend((0..n as u16).filter(|j| parents[usize::from(*j)] == p));
        next += 1;
    }
    assert_eq!(order, want, "level_order() of {parents:?}");
    assert!(order.windows(2).all(|w| d[usize::from(w[0])] <= d[usize::from(w[1])]));
    let mut inverse = vec![0u16; n];
    for (new, old) in order.iter().enumerate() {
        inverse[usize::from(*old)] = new as u16;
    }
    let remapped: Vec<u16> = order
        .iter()
        .map(|old| match parents[usize::from(*old)] {
            NO_PARENT => NO_PARENT,
            p => inverse[usize::from(p)],
        })
        .collect();
    let sk2 = Skeleton::new(&remapped).expect("the level-ordered skeleton is valid");
    assert_eq!(sk2.levels(), Some(levels), "the remapped skeleton {remapped:?} is in level order");
    let pose2: Vec<Vec<f32>> =
        pose.iter().map(|c| order.iter().map(|old| c[usize::from(*old)]).collect()).collect();
    let m2 = single(scalar(), &sk2, &pose2);
    for (new, old) in order.iter().enumerate() {
        for c in 0..12 {
            assert_eq!(
                canonical_bits(m2[c][new]),
                canonical_bits(models[c][usize::from(*old)]),
                "joint {old} (now {new}) of {parents:?} after level ordering, entry {c}"
            );
        }
    }
}

/// Translations in ±1, unit rotations, scales of magnitude 0.5..1.5 (sometimes mirrored).
fn bounded_pose(u: &mut Unstructured<'_>, n: usize) -> Result<Vec<Vec<f32>>> {
    let mut pose = vec![Vec::with_capacity(n); 10];
    for _ in 0..n {
        let q = unit_quat(u)?;
        let mut row = [0.0f32; 10];
        for r in &mut row[..3] {
            *r = in_range(u, -1.0, 1.0)? as f32;
        }
        for (r, q) in row[3..7].iter_mut().zip(q) {
            *r = q as f32;
        }
        for r in &mut row[7..] {
            let s = in_range(u, 0.5, 1.5)? as f32;
            *r = if u.arbitrary::<u8>()? % 8 == 0 { -s } else { s };
        }
        for (p, r) in pose.iter_mut().zip(row) {
            p.push(r);
        }
    }
    Ok(pose)
}

fn hostile_pose(u: &mut Unstructured<'_>, n: usize) -> Result<Vec<Vec<f32>>> {
    (0..10).map(|_| hostile_stream(u, n)).collect()
}

fn trs(p: &[Vec<f32>]) -> Trs<'_> {
    let s: Vec<&[f32]> = p.iter().map(|v| v.as_slice()).collect();
    Trs::new(s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9]).expect("equal lengths")
}

fn affines_mut(m: &mut [Vec<f32>]) -> AffinesMut<'_> {
    let [a, b, c, d, e, f, g, h, i, j, k, l] = m else { panic!("12 streams") };
    AffinesMut::new(a, b, c, d, e, f, g, h, i, j, k, l).expect("equal lengths")
}

fn single(k: Kernels, sk: &Skeleton<'_>, pose: &[Vec<f32>]) -> Vec<Vec<f32>> {
    let n = sk.len();
    let mut models = vec![vec![sentinel(); n]; 12];
    LocalToModelJob::new(sk, trs(pose), affines_mut(&mut models))
        .run_with(k)
        .expect("matching lengths");
    for (c, m) in models.iter().enumerate() {
        assert!(!m.iter().any(|x| is_sentinel(*x)), "{k:?}: model entry {c} not written");
    }
    models
}

/// The f64 reference's model matrices (12 entries each) and each joint's bound.
struct Want {
    models: Vec<[f64; 12]>,
    bounds: Vec<f64>,
    depth: Vec<usize>,
}

fn check_reference(want: &Want, got: &[Vec<f32>], what: &str) {
    for (j, (w, bound)) in want.models.iter().zip(&want.bounds).enumerate() {
        for (e, w) in w.iter().enumerate() {
            let g = f64::from(got[e][j]);
            let d = (g - w).abs();
            assert!(
                d <= *bound,
                "{what}: joint {j} (depth {}) entry {e}: {g:e} vs {w:e}, off by {d:e} > {bound:e}",
                want.depth[j]
            );
        }
    }
}

fn reference_models(parents: &[u16], pose: &[Vec<f32>]) -> Want {
    let n = parents.len();
    let h = Hierarchy::new(parents, Roots::Many).expect("valid");
    let row = |j: usize| -> [f64; 10] { core::array::from_fn(|c| f64::from(pose[c][j])) };
    let locals: Vec<Mat4<f64>> = (0..n)
        .map(|j| {
            let r = row(j);
            reference::trs_to_affine(
                Vec3::new(r[0], r[1], r[2]),
                Quat::from_xyzw([r[3], r[4], r[5], r[6]]),
                Vec3::new(r[7], r[8], r[9]),
            )
        })
        .collect();
    let mut models = vec![Mat4::identity(); n];
    reference::local_to_model(&h, &locals, &mut models).expect("valid");
    let (mut depth, mut scale, mut reach) = (vec![0usize; n], vec![0f64; n], vec![0f64; n]);
    for j in 0..n {
        let r = row(j);
        let s = r[7].abs().max(r[8].abs()).max(r[9].abs());
        let t = r[0].abs() + r[1].abs() + r[2].abs();
        (depth[j], scale[j], reach[j]) = match h.parent(j) {
            None => (0, s, t),
            Some(p) => (depth[p] + 1, scale[p] * s, reach[p] + scale[p] * t),
        };
    }
    let models = models
        .iter()
        .map(|m| {
            let c = m.to_cols();
            [
                c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0], c[2][1], c[2][2],
                c[3][0], c[3][1], c[3][2],
            ]
        })
        .collect();
    let bounds = (0..n).map(|j| 2e-6 * (depth[j] + 1) as f64 * (scale[j] + reach[j])).collect();
    Want { models, bounds, depth }
}
