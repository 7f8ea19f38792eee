//! Local-to-model jobs (one character, a sub-range, a crowd) against the f64 reference on
//! every backend, and every validation error.

use crate::common;

use common::soa::{Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use quatlanes::reference::{self, Hierarchy, Mat4, Quat, Roots, Vec3};
use quatlanes::skeleton::{CrowdLocalToModelJob, LocalToModelJob, NO_PARENT, Skeleton};
use quatlanes::{Error, Kernels, Trs, TrsMut};

/// Parents in level order: level sizes random, each parent from the level above.
fn level_ordered_parents(rng: &mut Rng, n: usize) -> Vec<u16> {
    let mut parents = vec![NO_PARENT];
    let (mut start, mut end) = (0usize, 1usize);
    while parents.len() < n {
        let width = 1 + (rng.next_u64() % 24) as usize;
        for _ in 0..width.min(n - parents.len()) {
            parents.push((start + (rng.next_u64() as usize) % (end - start)) as u16);
        }
        (start, end) = (end, parents.len());
    }
    parents
}

/// `chains` chains of equal length side by side, in level order: every level's parents are
/// consecutive joints of the level above.
fn parallel_chains(chains: usize, length: usize) -> Vec<u16> {
    let mut parents = vec![NO_PARENT; chains];
    for level in 1..length {
        for c in 0..chains {
            parents.push(((level - 1) * chains + c) as u16);
        }
    }
    parents
}

/// Parents in an arbitrary parents-first order, with a few extra roots.
fn random_parents(rng: &mut Rng, n: usize) -> Vec<u16> {
    (0..n)
        .map(|j| {
            if j == 0 || rng.next_u64().is_multiple_of(29) {
                NO_PARENT
            } else {
                (rng.next_u64() % j as u64) as u16
            }
        })
        .collect()
}

/// A random local pose: translations within ±1, unit rotations, scales in [0.5, 1.5].
fn random_pose(rng: &mut Rng, n: usize) -> Soa<10> {
    let rows: Vec<[f32; 10]> = (0..n)
        .map(|_| {
            let q = rng.unit_quat();
            let t = [0; 3].map(|_| rng.uniform(-1.0, 1.0) as f32);
            let s = [0; 3].map(|_| rng.uniform(0.5, 1.5) as f32);
            [t[0], t[1], t[2], q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32, s[0], s[1], s[2]]
        })
        .collect();
    Soa::from_rows(&rows)
}

fn trs(p: &Soa<10>) -> Trs<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p.c.each_ref().map(|v| v.as_slice());
    Trs::new(a, b, c, d, e, f, g, h, i, j).unwrap()
}

/// The f64 reference: TRS → 4×4 per joint, then the hierarchy.
fn reference_models(parents: &[u16], pose: &Soa<10>) -> Vec<Mat4<f64>> {
    let h = Hierarchy::new(parents, Roots::Many).unwrap();
    let locals: Vec<Mat4<f64>> = (0..pose.len())
        .map(|i| {
            let r = pose.row(i).map(f64::from);
            reference::trs_to_affine(
                Vec3::new(r[0], r[1], r[2]),
                Quat::from_xyzw([r[3], r[4], r[5], r[6]]),
                Vec3::new(r[7], r[8], r[9]),
            )
        })
        .collect();
    let mut models = vec![Mat4::identity(); locals.len()];
    reference::local_to_model(&h, &locals, &mut models).unwrap();
    models
}

/// Largest entry error relative to the entry scale of the reference matrix.
fn max_error(got: &Soa<12>, want: &[Mat4<f64>]) -> f64 {
    let mut e = 0.0f64;
    for (i, w) in want.iter().enumerate() {
        let cols = w.to_cols();
        let flat = [
            cols[0][0], cols[0][1], cols[0][2], cols[1][0], cols[1][1], cols[1][2], cols[2][0],
            cols[2][1], cols[2][2], cols[3][0], cols[3][1], cols[3][2],
        ];
        let scale = flat.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (g, w) in got.row(i).iter().zip(flat) {
            e = e.max((f64::from(*g) - w).abs() / scale);
        }
    }
    e
}

fn run_single(k: Kernels, sk: &Skeleton<'_>, pose: &Soa<10>) -> Soa<12> {
    let mut out = Soa::<12>::nans(pose.len());
    LocalToModelJob::new(sk, trs(pose), out.affines_mut()).run_with(k).unwrap();
    out
}

/// `full` with joints `from..to` cleared to NaN and then updated by a sub-range job.
fn rerun_sub_range(
    k: Kernels,
    sk: &Skeleton<'_>,
    pose: &Soa<10>,
    full: &Soa<12>,
    (from, to): (usize, usize),
) -> Soa<12> {
    let mut part = full.clone();
    for c in part.c.iter_mut() {
        c[from..to].fill(f32::NAN);
    }
    let mut job = LocalToModelJob::new(sk, trs(pose), part.affines_mut());
    (job.from, job.to) = (from, to);
    job.run_with(k).unwrap();
    part
}

#[test]
fn matches_the_reference_on_every_backend() {
    let mut rng = Rng(3);
    for (n, level) in [(1, true), (7, true), (64, true), (300, true), (64, false), (257, false)] {
        let parents =
            if level { level_ordered_parents(&mut rng, n) } else { random_parents(&mut rng, n) };
        let sk = Skeleton::new(&parents).unwrap();
        assert!(!level || sk.levels().is_some());
        let pose = random_pose(&mut rng, n);
        let want = reference_models(&parents, &pose);
        for k in every_backend_and_mode() {
            let e = max_error(&run_single(k, &sk, &pose), &want);
            assert!(e < 2e-5, "{k:?} n={n} level={level}: {e:e}");
        }
    }
}

#[test]
fn parallel_chains_match_the_reference_and_scalar() {
    let mut rng = Rng(4);
    for (chains, length) in [(16, 4), (20, 5), (3, 30), (33, 3)] {
        let parents = parallel_chains(chains, length);
        let sk = Skeleton::new(&parents).unwrap();
        assert_eq!(sk.levels(), Some(length));
        let pose = random_pose(&mut rng, parents.len());
        let want = reference_models(&parents, &pose);
        let scalar =
            run_single(Kernels::with_backend(quatlanes::Backend::Scalar).unwrap(), &sk, &pose);
        for k in every_backend_and_mode() {
            let got = run_single(k, &sk, &pose);
            assert!(max_error(&got, &want) < 2e-5, "{k:?}");
            if k.precision() == quatlanes::Mode::Deterministic {
                assert_bit_identical(&got, &scalar, &format!("{k:?}"));
            }
        }
    }
}

#[test]
fn backends_are_bit_identical() {
    let mut rng = Rng(5);
    let scalar = Kernels::with_backend(quatlanes::Backend::Scalar).unwrap();
    for n in [0usize, 1, 2, 5, 17, 33, 49, 100] {
        for level in [true, false] {
            let parents = if level || n == 0 {
                level_ordered_parents(&mut rng, n.max(1))
            } else {
                random_parents(&mut rng, n)
            };
            let parents = &parents[..n.min(parents.len())];
            let sk = Skeleton::new(parents).unwrap();
            let pose = random_pose(&mut rng, n);
            let want = run_single(scalar, &sk, &pose);
            for k in every_backend() {
                assert_bit_identical(&run_single(k, &sk, &pose), &want, &format!("{k:?} n={n}"));
            }
        }
    }
}

/// Level order with wide levels whose parents are drawn anywhere in the level above: blocks
/// of sixteen joints whose parents spread over many earlier blocks.
fn wide_levels(rng: &mut Rng, widths: &[usize]) -> Vec<u16> {
    let mut parents = vec![NO_PARENT];
    let (mut start, mut end) = (0usize, 1usize);
    for &w in widths {
        for _ in 0..w {
            parents.push((start + (rng.next_u64() as usize) % (end - start)) as u16);
        }
        (start, end) = (end, parents.len());
    }
    parents
}

/// Breadth-first order of a random tree (each joint's parent drawn among the earlier
/// joints): every level grouped by parent, in the parents' order.
fn breadth_first(rng: &mut Rng, n: usize) -> Vec<u16> {
    let tree = random_parents(rng, n);
    let mut order: Vec<usize> = (0..n).filter(|j| tree[*j] == NO_PARENT).collect();
    let mut next = 0;
    while next < order.len() {
        let p = order[next];
        order.extend((0..n).filter(|j| usize::from(tree[*j]) == p));
        next += 1;
    }
    let mut new = vec![0u16; n];
    for (i, old) in order.iter().enumerate() {
        new[*old] = i as u16;
    }
    order
        .iter()
        .map(|old| tree[*old])
        .map(|p| if p == NO_PARENT { p } else { new[usize::from(p)] })
        .collect()
}

/// Depth-first chains of 30 joints hanging from a spine of 10, so that from joint 266 on a
/// chain's first joint has its parent more than 256 joints back.
fn chains_off_a_spine(n: usize) -> Vec<u16> {
    (0..n)
        .map(|j| match j {
            0 => NO_PARENT,
            1..10 => (j - 1) as u16,
            _ if (j - 10) % 30 == 0 => ((j / 30) % 10) as u16,
            _ => (j - 1) as u16,
        })
        .collect()
}

#[test]
fn every_parent_layout_matches_the_reference_and_scalar() {
    let mut rng = Rng(12);
    let scalar = Kernels::with_backend(quatlanes::Backend::Scalar).unwrap();
    let layouts = [
        ("wide levels", wide_levels(&mut rng, &[3, 40, 300, 250, 90, 17])),
        ("breadth first", breadth_first(&mut rng, 700)),
        ("chains off a spine", chains_off_a_spine(700)),
    ];
    for (name, parents) in &layouts {
        let sk = Skeleton::new(parents).unwrap();
        assert_eq!(sk.levels().is_some(), *name != "chains off a spine", "{name}");
        let n = parents.len();
        let pose = random_pose(&mut rng, n);
        let want = reference_models(parents, &pose);
        let exact = run_single(scalar, &sk, &pose);
        for k in every_backend_and_mode() {
            let got = run_single(k, &sk, &pose);
            let e = max_error(&got, &want);
            assert!(e < 2e-5, "{k:?} {name}: {e:e}");
            if k.precision() == quatlanes::Mode::Deterministic {
                assert_bit_identical(&got, &exact, &format!("{k:?} {name}"));
            }
            // Sub-ranges starting inside a level and a block: parents before `from` come
            // from the earlier full update, and the joints get the same bits as in it.
            for (from, to) in [(5, n), (77, 500), (300, 301), (n - 20, n)] {
                let part = rerun_sub_range(k, &sk, &pose, &got, (from, to));
                assert_bit_identical(&part, &got, &format!("{k:?} {name} {from}..{to}"));
            }
        }
    }
}

#[test]
fn a_chain_checked_by_hand() {
    // Three joints, each translating by x and turning 90° about z: the model-space origins
    // are (0,0,0)·…: joint 0 at (1,0,0); joint 1 at (1,1,0); joint 2 at (0,1,0).
    let parents = [NO_PARENT, 0, 1];
    let sk = Skeleton::new(&parents).unwrap();
    let h = core::f32::consts::FRAC_1_SQRT_2;
    let row = [1.0, 0.0, 0.0, 0.0, 0.0, h, h, 1.0, 1.0, 1.0];
    let pose = Soa::from_rows(&[row, row, row]);
    for k in every_backend_and_mode() {
        let m = run_single(k, &sk, &pose);
        let t: Vec<[f32; 3]> = (0..3)
            .map(|i| {
                let r = m.row(i);
                [r[9], r[10], r[11]]
            })
            .collect();
        let want = [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        for (g, w) in t.iter().zip(want) {
            for (a, b) in g.iter().zip(w) {
                assert!((a - b).abs() < 1e-6, "{k:?}: {t:?}");
            }
        }
    }
}

#[test]
fn a_sub_range_updates_only_its_joints() {
    let mut rng = Rng(9);
    let parents = level_ordered_parents(&mut rng, 80);
    let sk = Skeleton::new(&parents).unwrap();
    let pose = random_pose(&mut rng, 80);
    for k in every_backend() {
        let full = run_single(k, &sk, &pose);
        let part = rerun_sub_range(k, &sk, &pose, &full, (30, 60));
        assert_bit_identical(&part, &full, &format!("{k:?}"));
    }
}

#[test]
fn nan_reaches_only_the_joint_and_its_descendants() {
    let parents = [NO_PARENT, 0, 0, 1, 2];
    let sk = Skeleton::new(&parents).unwrap();
    let mut rng = Rng(1);
    let mut pose = random_pose(&mut rng, 5);
    pose.c[3][1] = f32::NAN; // joint 1's rotation
    for k in every_backend_and_mode() {
        let m = run_single(k, &sk, &pose);
        for (j, bad) in [false, true, false, true, false].into_iter().enumerate() {
            assert_eq!(m.row(j).iter().any(|v| v.is_nan()), bad, "{k:?} joint {j}");
        }
    }
}

/// Rotations are used as stored, not normalised: a joint's local linear part is the
/// formula matrix of its quaternion (`quat_to_mat3`'s). By hand: a root rotated by
/// `(0, 0, 1, 1)`, whose formula matrix is `2·Rz(90°) − I`, moves its children to
/// `(−1, 2, 0)` and `(−3, 1, 0)` (the normalised rotation would give `(0, 1, 0)` and
/// `(−1, 1, 0)`); and random poses with rotations of length 0.7 to 1.4 against the f64
/// reference, which takes them as stored too, in level order and in any order.
#[test]
fn non_unit_rotations_are_used_as_stored() {
    let sk = Skeleton::new(&[NO_PARENT, 0, 1]).unwrap();
    let pose = Soa::from_rows(&[
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
    ]);
    let linear = [-1.0, 2.0, 0.0, -2.0, -1.0, 0.0, 0.0, 0.0, 1.0];
    for k in every_backend_and_mode() {
        let m = run_single(k, &sk, &pose);
        for (j, t) in [[0.0, 0.0, 0.0], [-1.0, 2.0, 0.0], [-3.0, 1.0, 0.0]].into_iter().enumerate()
        {
            let r = m.row(j).map(|x| x + 0.0);
            assert_eq!(r[..9], linear, "{k:?} joint {j}: {r:?}");
            assert_eq!(r[9..], t, "{k:?} joint {j}: {r:?}");
        }
    }
    let mut rng = Rng(12);
    for (n, level) in [(64, true), (300, true), (64, false), (257, false)] {
        let parents =
            if level { level_ordered_parents(&mut rng, n) } else { random_parents(&mut rng, n) };
        let sk = Skeleton::new(&parents).unwrap();
        let mut pose = random_pose(&mut rng, n);
        for j in 0..n {
            let scale = rng.uniform(0.7, 1.4) as f32;
            for c in 3..7 {
                pose.c[c][j] *= scale;
            }
        }
        let want = reference_models(&parents, &pose);
        for k in every_backend_and_mode() {
            let e = max_error(&run_single(k, &sk, &pose), &want);
            assert!(e < 2e-5, "{k:?} n={n} level={level}: {e:e}");
        }
    }
}

/// Mostly chains (the parent is the joint before, which the crowd kernel keeps in registers),
/// with branches to any earlier joint and a few roots.
fn chain_heavy_parents(rng: &mut Rng, n: usize) -> Vec<u16> {
    (0..n)
        .map(|j| match rng.next_u64() % 8 {
            _ if j == 0 => NO_PARENT,
            0 => NO_PARENT,
            1 | 2 => (rng.next_u64() % j as u64) as u16,
            _ => (j - 1) as u16,
        })
        .collect()
}

#[test]
fn crowd_matches_each_character_alone() {
    let mut rng = Rng(12);
    let level_ordered = level_ordered_parents(&mut rng, 40);
    let chain_heavy = chain_heavy_parents(&mut rng, 40);
    for (parents, characters) in [1usize, 3, 16, 37]
        .into_iter()
        .map(|c| (&level_ordered, c))
        .chain([5usize, 16, 33].into_iter().map(|c| (&chain_heavy, c)))
    {
        let sk = Skeleton::new(parents).unwrap();
        let poses: Vec<Soa<10>> = (0..characters).map(|_| random_pose(&mut rng, 40)).collect();
        // Joint-major: element j·characters + c.
        let mut crowd = Soa::<10>::zeros(40 * characters);
        for (c, p) in poses.iter().enumerate() {
            for j in 0..40 {
                for k in 0..10 {
                    crowd.c[k][j * characters + c] = p.c[k][j];
                }
            }
        }
        let scalar = Kernels::with_backend(quatlanes::Backend::Scalar).unwrap();
        let mut first: Option<Soa<12>> = None;
        for k in every_backend_and_mode() {
            let mut out = Soa::<12>::nans(40 * characters);
            CrowdLocalToModelJob {
                skeleton: &sk,
                characters,
                locals: trs(&crowd),
                models: out.affines_mut(),
            }
            .run_with(k)
            .unwrap();
            for (c, p) in poses.iter().enumerate() {
                let want = reference_models(parents, p);
                let mut one = Soa::<12>::zeros(40);
                for j in 0..40 {
                    for e in 0..12 {
                        one.c[e][j] = out.c[e][j * characters + c];
                    }
                }
                let err = max_error(&one, &want);
                assert!(err < 2e-5, "{k:?} c={c}: {err:e}");
                if k.precision() == quatlanes::Mode::Deterministic {
                    assert_bit_identical(&one, &run_single(scalar, &sk, p), "crowd vs single");
                }
            }
            if k.precision() == quatlanes::Mode::Deterministic {
                if let Some(f) = &first {
                    assert_bit_identical(&out, f, &format!("{k:?}"));
                } else {
                    first = Some(out);
                }
            }
        }
    }
}

#[test]
fn validation_errors() {
    // The skeleton: each kind of bad parent array.
    assert_eq!(
        Skeleton::new(&[NO_PARENT, 2, 0]).unwrap_err(),
        Error::ParentNotBeforeChild { joint: 1, parent: 2 }
    );
    assert_eq!(
        Skeleton::new(&[NO_PARENT, 1]).unwrap_err(),
        Error::ParentNotBeforeChild { joint: 1, parent: 1 }
    );
    assert_eq!(
        Skeleton::new(&[NO_PARENT, 7]).unwrap_err(),
        Error::ParentOutOfRange { joint: 1, parent: 7 }
    );
    let too_many = vec![NO_PARENT; quatlanes::skeleton::MAX_JOINTS + 1];
    assert_eq!(Skeleton::new(&too_many).unwrap_err(), Error::TooManyJoints { count: 65_536 });
    // Not under miri: building 65 535 joints took 45 s of its CI time there, and
    // `Skeleton::new` has no `unsafe` (natively and on the cross targets it runs).
    if !cfg!(miri) {
        let max = vec![NO_PARENT; quatlanes::skeleton::MAX_JOINTS];
        assert!(Skeleton::new(&max).is_ok());
    }
    let names = ["a", "b"];
    let sk = Skeleton::new(&[NO_PARENT, 0]).unwrap();
    assert!(sk.with_names(&names[..1]).is_err());
    let named = sk.with_names(&names).unwrap();
    assert_eq!((named.find("b"), named.name(0)), (Some(1), Some("a")));

    // The job: lengths and range, and nothing written on failure.
    let pose = random_pose(&mut Rng(2), 2);
    let mut short = Soa::<12>::nans(1);
    let err = LocalToModelJob::new(&sk, trs(&pose), short.affines_mut()).run().unwrap_err();
    assert!(matches!(err, Error::LengthMismatch { what: "models", expected: 2, found: 1 }));
    assert!(short.c.iter().flatten().all(|v| v.is_nan()));
    let three = random_pose(&mut Rng(2), 3);
    let mut out = Soa::<12>::nans(2);
    let err = LocalToModelJob::new(&sk, trs(&three), out.affines_mut()).validate().unwrap_err();
    assert!(matches!(err, Error::LengthMismatch { what: "locals", .. }));
    let mut job = LocalToModelJob::new(&sk, trs(&pose), out.affines_mut());
    (job.from, job.to) = (1, 3);
    assert!(matches!(job.run(), Err(Error::InvalidArgument { .. })));
    let mut job = LocalToModelJob::new(&sk, trs(&pose), out.affines_mut());
    (job.from, job.to) = (2, 1);
    assert!(matches!(job.run(), Err(Error::InvalidArgument { .. })));
    assert!(out.c.iter().flatten().all(|v| v.is_nan()));
    let mut crowd_out = Soa::<12>::nans(3);
    let err = CrowdLocalToModelJob {
        skeleton: &sk,
        characters: 2,
        locals: trs(&three),
        models: crowd_out.affines_mut(),
    }
    .run()
    .unwrap_err();
    assert!(matches!(err, Error::LengthMismatch { what: "locals", expected: 4, found: 3 }));
}

#[test]
fn level_order_is_detected_and_computed() {
    assert_eq!(Skeleton::new(&[NO_PARENT, 0, 0, 1, 2]).unwrap().levels(), Some(3));
    assert_eq!(Skeleton::new(&[NO_PARENT, 0, 1, 0]).unwrap().levels(), None);
    assert_eq!(Skeleton::new(&[]).unwrap().levels(), Some(0));
    let dfs = [NO_PARENT, 0, 1, 0, 3];
    let order = Skeleton::new(&dfs).unwrap().level_order();
    assert_eq!(order, vec![0, 1, 3, 2, 4]);
    // Breadth first: joint 4 (child of 1) before joint 3 (child of 2), and the result is in
    // level order.
    let tree = [NO_PARENT, 0, 0, 2, 1];
    let order = Skeleton::new(&tree).unwrap().level_order();
    assert_eq!(order, vec![0, 1, 2, 4, 3]);
    let mut new = [0u16; 5];
    for (i, old) in order.iter().enumerate() {
        new[usize::from(*old)] = i as u16;
    }
    let remapped: Vec<u16> = order
        .iter()
        .map(|old| tree[usize::from(*old)])
        .map(|p| if p == NO_PARENT { p } else { new[usize::from(p)] })
        .collect();
    assert_eq!(remapped, vec![NO_PARENT, 0, 0, 1, 2]);
    assert_eq!(Skeleton::new(&remapped).unwrap().levels(), Some(3));
    let _ = TrsMut::new(
        &mut [],
        &mut [],
        &mut [],
        &mut [],
        &mut [],
        &mut [],
        &mut [],
        &mut [],
        &mut [],
        &mut [],
    );
}

/// Parents within `reach` joints before each joint (a root where `reach` allows none or the
/// draw says so): from chains (reach 1) to bushy hierarchies whose parents lie far back.
fn near_parents(codes: &[u16], reach: usize) -> Vec<u16> {
    codes
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let back = 1 + usize::from(*c) % reach;
            if j == 0 || c % 17 == 0 || back > j { NO_PARENT } else { (j - back) as u16 }
        })
        .collect()
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Every backend against the f64 reference, and bit for bit against the scalar backend,
    /// on random hierarchies whose parents lie at most `reach` joints back, over a random
    /// sub-range (cleared to NaN) after a full update.
    #[test]
    fn near_and_far_parents_match_the_reference(
        codes in proptest::collection::vec(proptest::prelude::any::<u16>(), 1..120),
        reach in 1usize..70,
        seed in proptest::prelude::any::<u64>(),
        cut in (0.0f64..1.0, 0.0f64..1.0),
    ) {
        let parents = near_parents(&codes, reach);
        let n = parents.len();
        let sk = Skeleton::new(&parents).unwrap();
        let pose = random_pose(&mut Rng(seed), n);
        let want = reference_models(&parents, &pose);
        let scalar = run_single(Kernels::with_backend(quatlanes::Backend::Scalar).unwrap(), &sk, &pose);
        let (a, b) = ((cut.0 * n as f64) as usize, (cut.1 * n as f64) as usize);
        let (from, to) = (a.min(b), a.max(b));
        for k in every_backend_and_mode() {
            let got = run_single(k, &sk, &pose);
            let e = max_error(&got, &want);
            proptest::prop_assert!(e < 2e-5, "{:?}: {:e}", k, e);
            if k.precision() == quatlanes::Mode::Deterministic {
                assert_bit_identical(&got, &scalar, &format!("{k:?}"));
            }
            let part = rerun_sub_range(k, &sk, &pose, &got, (from, to));
            assert_bit_identical(&part, &got, &format!("{k:?} {from}..{to}"));
        }
    }
}
