//! Pose blending (weighted, partial, additive, rest-pose fill-in) against a literal f64
//! evaluation of the job's definition with the reference path's quaternions, on every backend
//! and in both modes; hand-checked values; bit identity; every validation error.

use crate::common;

use common::soa::{LENGTHS, Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::Quat;
use quatlanes::skeleton::{BlendLayer, BlendingJob};
use quatlanes::{Backend, Error, Kernels, Mode, Trs, TrsMut};

fn trs(p: &Soa<10>) -> Trs<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p.c.each_ref().map(|v| v.as_slice());
    Trs::new(a, b, c, d, e, f, g, h, i, j).unwrap()
}

fn trs_mut(p: &mut Soa<10>) -> TrsMut<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p.c.each_mut().map(|v| v.as_mut_slice());
    TrsMut::new(a, b, c, d, e, f, g, h, i, j).unwrap()
}

/// A layer's data: pose, weight, optional joint weights.
#[derive(Clone, Debug)]
struct Layer {
    pose: Soa<10>,
    weight: f32,
    joint_weights: Option<Vec<f32>>,
}

impl Layer {
    fn new(rows: &[[f32; 10]], weight: f32) -> Layer {
        Layer { pose: Soa::from_rows(rows), weight, joint_weights: None }
    }
    fn view(&self) -> BlendLayer<'_> {
        BlendLayer {
            pose: trs(&self.pose),
            weight: self.weight,
            joint_weights: self.joint_weights.as_deref(),
        }
    }
}

fn blend(
    k: Kernels,
    layers: &[Layer],
    additive: &[Layer],
    rest: &Soa<10>,
    threshold: f32,
) -> Soa<10> {
    let l: Vec<BlendLayer<'_>> = layers.iter().map(Layer::view).collect();
    let a: Vec<BlendLayer<'_>> = additive.iter().map(Layer::view).collect();
    let mut out = Soa::<10>::nans(rest.len());
    let mut job = BlendingJob::new(&l, &a, trs(rest), trs_mut(&mut out));
    job.threshold = threshold;
    job.run_with(k).unwrap();
    out
}

fn quat(r: &[f64; 10]) -> Quat<f64> {
    Quat::from_xyzw([r[3], r[4], r[5], r[6]])
}

/// The job's definition, literally, in f64.
fn reference(
    layers: &[Layer],
    additive: &[Layer],
    rest: &Soa<10>,
    threshold: f32,
) -> Vec<[f64; 10]> {
    let weight_at = |l: &Layer, j: usize| -> f64 {
        let jw = l
            .joint_weights
            .as_ref()
            .map_or(1.0, |w| if w[j] > 0.0 { f64::from(w[j]) } else { 0.0 });
        f64::from(l.weight) * jw
    };
    (0..rest.len())
        .map(|j| {
            let rest_row = rest.row(j).map(f64::from);
            let active: Vec<(&Layer, f64)> =
                layers.iter().filter(|l| l.weight != 0.0).map(|l| (l, weight_at(l, j))).collect();
            let total: f64 = active.iter().map(|(_, w)| w).sum();
            let mut pose = rest_row;
            if total > 0.0 {
                let r = (f64::from(threshold) - total).max(0.0);
                let denom = total + r;
                let mut terms: Vec<([f64; 10], f64)> =
                    active.iter().map(|(l, w)| (l.pose.row(j).map(f64::from), *w)).collect();
                terms.push((rest_row, r));
                let mut acc = Quat::new(0.0, 0.0, 0.0, 0.0);
                pose = [0.0; 10];
                for (x, w) in terms {
                    for c in [0, 1, 2, 7, 8, 9] {
                        pose[c] += x[c] * w / denom;
                    }
                    let q = quat(&x);
                    let sign = if acc.dot(q) < 0.0 { -1.0 } else { 1.0 };
                    acc = acc + q.scale(sign * w);
                }
                let q = acc.normalize();
                [pose[3], pose[4], pose[5], pose[6]] = q.to_xyzw();
            }
            for l in additive.iter().filter(|l| l.weight != 0.0) {
                let w = weight_at(l, j);
                let x = l.pose.row(j).map(f64::from);
                for c in 0..3 {
                    pose[c] += w * x[c];
                }
                let qa = quat(&x);
                let qa =
                    if x[6] < 0.0 || (x[6] == 0.0 && x[6].is_sign_negative()) { -qa } else { qa };
                let a = Quat::new(1.0 + w * (qa.w - 1.0), w * qa.x, w * qa.y, w * qa.z).normalize();
                [pose[3], pose[4], pose[5], pose[6]] = (a * quat(&pose)).to_xyzw();
                for c in 7..10 {
                    pose[c] *= (1.0 - w) + w * x[c];
                }
            }
            pose
        })
        .collect()
}

/// Largest errors: translation and scale absolute over `max(1, |largest input|)`, rotation
/// absolute (sign-blind: blending aligns signs to the first layer, which the reference does
/// too, so this only forgives rounding at a dot product of exactly zero).
fn errors(got: &Soa<10>, want: &[[f64; 10]], scale: f64) -> (f64, f64) {
    let (mut v, mut r) = (0.0f64, 0.0f64);
    for (j, w) in want.iter().enumerate() {
        let g = got.row(j).map(f64::from);
        for c in [0, 1, 2, 7, 8, 9] {
            v = v.max((g[c] - w[c]).abs() / scale);
        }
        let (gq, wq) = (quat(&g), quat(w));
        r = r.max(gq.max_abs_diff(wq).min(gq.max_abs_diff(-wq)));
        assert!(!g.iter().any(|x| x.is_nan()), "NaN at joint {j}: {g:?}");
    }
    (v, r)
}

const VEC_BOUND: f64 = 1e-6;
const ROT_BOUND: f64 = 1e-6;

fn random_pose(rng: &mut Rng, n: usize) -> Soa<10> {
    let rows: Vec<[f32; 10]> = (0..n)
        .map(|_| {
            let q = rng.unit_quat();
            let sign = if rng.next_u64().is_multiple_of(2) { 1.0 } else { -1.0 };
            let t = [0; 3].map(|_| rng.uniform(-10.0, 10.0) as f32);
            let s = [0; 3].map(|_| rng.uniform(0.5, 2.0) as f32);
            let q = q.map(|c| (c * sign) as f32);
            [t[0], t[1], t[2], q[0], q[1], q[2], q[3], s[0], s[1], s[2]]
        })
        .collect();
    Soa::from_rows(&rows)
}

fn random_layer(rng: &mut Rng, n: usize, additive: bool) -> Layer {
    let weight = match rng.next_u64() % 6 {
        0 => 0.0,
        1 => rng.uniform(0.0, 0.05) as f32,
        _ => rng.uniform(0.0, if additive { 1.0 } else { 3.0 }) as f32,
    };
    let joint_weights = rng.next_u64().is_multiple_of(2).then(|| {
        (0..n)
            .map(|_| match rng.next_u64() % 8 {
                0 => 0.0,
                1 => -0.5,
                2 => f32::NAN,
                _ => rng.uniform(0.0, 1.0) as f32,
            })
            .collect()
    });
    let mut pose = random_pose(rng, n);
    if additive {
        // Additive deltas: small translations, rotations and scales near 1.
        for j in 0..n {
            for c in 0..3 {
                pose.c[c][j] *= 0.1;
            }
            let q = rng.unit_quat();
            let a: [f64; 4] = core::array::from_fn(|c| if c == 3 { 1.0 } else { 0.0 } + 0.4 * q[c]);
            let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
            let sign = if rng.next_u64().is_multiple_of(2) { 1.0 } else { -1.0 };
            for (c, a) in a.iter().enumerate() {
                pose.c[3 + c][j] = (sign * a / norm) as f32;
            }
        }
    }
    Layer { pose, weight, joint_weights }
}

fn check_random(
    rng: &mut Rng,
    n: usize,
    layers: usize,
    additive: usize,
) -> Result<(f64, f64), TestCaseError> {
    let ls: Vec<Layer> = (0..layers).map(|_| random_layer(rng, n, false)).collect();
    let adds: Vec<Layer> = (0..additive).map(|_| random_layer(rng, n, true)).collect();
    let rest = random_pose(rng, n);
    let threshold = [0.1f32, 0.5, 1e-3][(rng.next_u64() % 3) as usize];
    let want = reference(&ls, &adds, &rest, threshold);
    let mut worst = (0.0f64, 0.0f64);
    for k in every_backend_and_mode() {
        let got = blend(k, &ls, &adds, &rest, threshold);
        let (v, r) = errors(&got, &want, 10.0);
        prop_assert!(v <= VEC_BOUND && r <= ROT_BOUND, "{k:?} n={n}: {v:e} {r:e}");
        worst = (worst.0.max(v), worst.1.max(r));
    }
    Ok(worst)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn every_backend_matches_the_reference(
        seed in any::<u64>(),
        n in 0usize..40,
        layers in 0usize..5,
        additive in 0usize..3,
    ) {
        check_random(&mut Rng(seed), n, layers, additive)?;
    }
}

/// 10⁶ joints per backend and mode: two layers (one partial) and one additive layer, the
/// "two clips and a correction" case, in batches of 10⁵.
#[test]
fn accuracy_over_a_million_joints() {
    let mut rng = Rng(77);
    let kernels = every_backend_and_mode();
    let mut worst = vec![(0.0f64, 0.0f64); kernels.len()];
    for _ in 0..10 {
        let n = common::samples(1_000_000) / 10;
        let mut a = random_layer(&mut rng, n, false);
        let mut b = random_layer(&mut rng, n, false);
        (a.weight, b.weight) = (0.7, 0.3);
        a.joint_weights = None;
        let mut add = random_layer(&mut rng, n, true);
        add.weight = 0.8;
        let rest = random_pose(&mut rng, n);
        let ls = [a, b];
        let want = reference(&ls, std::slice::from_ref(&add), &rest, 0.1);
        for (w, k) in worst.iter_mut().zip(&kernels) {
            let got = blend(*k, &ls, std::slice::from_ref(&add), &rest, 0.1);
            let (v, r) = errors(&got, &want, 10.0);
            *w = (w.0.max(v), w.1.max(r));
        }
    }
    for (w, k) in worst.iter().zip(&kernels) {
        eprintln!(
            "blending {:?} {:?}: translation/scale {:.2e}, rotation {:.2e}",
            k.backend(),
            k.precision(),
            w.0,
            w.1
        );
        assert!(w.0 <= VEC_BOUND && w.1 <= ROT_BOUND, "{k:?}: {w:?}");
    }
}

#[test]
fn backends_are_bit_identical_for_every_joint_count() {
    let mut rng = Rng(5);
    let scalar = Kernels::with_backend(Backend::Scalar).unwrap();
    for n in LENGTHS {
        let ls: Vec<Layer> = (0..3).map(|_| random_layer(&mut rng, n, false)).collect();
        let adds: Vec<Layer> = (0..2).map(|_| random_layer(&mut rng, n, true)).collect();
        let rest = random_pose(&mut rng, n);
        let want = blend(scalar, &ls, &adds, &rest, 0.1);
        for k in every_backend() {
            assert_bit_identical(&blend(k, &ls, &adds, &rest, 0.1), &want, &format!("{k:?} n={n}"));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Hand-checked values.

const H: f32 = core::f32::consts::FRAC_1_SQRT_2;
const ID: [f32; 10] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];

fn row(t: [f32; 3], q: [f32; 4], s: [f32; 3]) -> [f32; 10] {
    [t[0], t[1], t[2], q[0], q[1], q[2], q[3], s[0], s[1], s[2]]
}

fn about_z(deg: f64) -> [f64; 4] {
    let a = deg.to_radians() / 2.0;
    [0.0, 0.0, a.sin(), a.cos()]
}

fn assert_close(got: [f32; 10], want: [f64; 10], tol: f64, what: &str) {
    for c in 0..10 {
        assert!(
            (f64::from(got[c]) - want[c]).abs() <= tol,
            "{what}: component {c}: {got:?} vs {want:?}"
        );
    }
}

fn with_q(t: [f64; 3], q: [f64; 4], s: [f64; 3]) -> [f64; 10] {
    [t[0], t[1], t[2], q[0], q[1], q[2], q[3], s[0], s[1], s[2]]
}

#[test]
fn two_halves_average() {
    let a = Layer::new(&[row([2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0])], 0.5);
    let b = Layer::new(&[row([0.0, 4.0, 0.0], [0.0, 0.0, H, H], [3.0, 1.0, 1.0])], 0.5);
    let rest = Soa::from_rows(&[ID]);
    let want = with_q([1.0, 2.0, 0.0], about_z(45.0), [2.0, 1.0, 1.0]);
    for k in every_backend_and_mode() {
        assert_close(
            blend(k, &[a.clone(), b.clone()], &[], &rest, 0.1).row(0),
            want,
            1e-6,
            &format!("{k:?}"),
        );
        // Weights need not sum to 1: 2 and 2 is the same blend.
        let (mut a2, mut b2) = (a.clone(), b.clone());
        (a2.weight, b2.weight) = (2.0, 2.0);
        assert_close(blend(k, &[a2, b2], &[], &rest, 0.1).row(0), want, 1e-6, &format!("{k:?}"));
    }
}

#[test]
fn one_layer_of_weight_one_is_that_pose() {
    let mut rng = Rng(3);
    let a = Layer { pose: random_pose(&mut rng, 20), weight: 1.0, joint_weights: None };
    let rest = random_pose(&mut rng, 20);
    for k in every_backend_and_mode() {
        let got = blend(k, std::slice::from_ref(&a), &[], &rest, 0.1);
        for j in 0..20 {
            let (g, w) = (got.row(j), a.pose.row(j));
            // Deterministic: the weight is normalised by a correctly rounded 1/1 = 1, so
            // translation and scale are copied; fast mode's reciprocal estimate is within an
            // ulp or so of 1.
            if k.precision() == quatlanes::Mode::Deterministic {
                assert_eq!(&g[0..3], &w[0..3], "{k:?}");
                assert_eq!(&g[7..10], &w[7..10], "{k:?}");
            }
            assert_close(g, w.map(f64::from), 2e-6, &format!("{k:?}"));
        }
    }
}

#[test]
fn opposite_signs_blend_as_one_rotation() {
    // q and −q: the second is flipped into the first's hemisphere, the blend is q.
    let q = [0.1f32, -0.5, 0.3, 0.8];
    let n = q.iter().map(|c| c * c).sum::<f32>().sqrt();
    let q = q.map(|c| c / n);
    let a = Layer::new(&[row([0.0; 3], q, [1.0; 3])], 0.3);
    let b = Layer::new(&[row([0.0; 3], q.map(|c| -c), [1.0; 3])], 0.7);
    let rest = Soa::from_rows(&[ID]);
    for k in every_backend_and_mode() {
        let g = blend(k, &[a.clone(), b.clone()], &[], &rest, 0.1).row(0);
        for c in 0..4 {
            assert!((g[3 + c] - q[c]).abs() < 1e-6, "{k:?}: {g:?}");
        }
    }
}

#[test]
fn zero_weights_give_the_rest_pose_exactly() {
    let mut rng = Rng(4);
    let rest = random_pose(&mut rng, 19);
    let mut a = Layer { pose: random_pose(&mut rng, 19), weight: 0.0, joint_weights: None };
    for k in every_backend_and_mode() {
        assert_bit_identical(&blend(k, &[], &[], &rest, 0.1), &rest, "no layers");
        assert_bit_identical(
            &blend(k, std::slice::from_ref(&a), &[], &rest, 0.1),
            &rest,
            "weight 0",
        );
    }
    // Zero joint weights everywhere: the rest pose, exactly.
    a.weight = 1.0;
    a.joint_weights = Some(vec![0.0; 19]);
    for k in every_backend_and_mode() {
        assert_bit_identical(
            &blend(k, std::slice::from_ref(&a), &[], &rest, 0.1),
            &rest,
            "joint weights 0",
        );
    }
}

#[test]
fn below_the_threshold_the_rest_pose_fills_in() {
    // Weight 0.05 against threshold 0.1: the rest pose joins with 0.05, so halfway.
    let a = Layer::new(&[row([2.0, 0.0, 0.0], [0.0, 0.0, H, H], [3.0, 3.0, 3.0])], 0.05);
    let rest = Soa::from_rows(&[ID]);
    for k in every_backend_and_mode() {
        let g = blend(k, std::slice::from_ref(&a), &[], &rest, 0.1).row(0);
        assert_close(
            g,
            with_q([1.0, 0.0, 0.0], about_z(45.0), [2.0, 2.0, 2.0]),
            1e-6,
            &format!("{k:?}"),
        );
        // With a threshold of 0.05 the layer alone decides.
        let g = blend(k, std::slice::from_ref(&a), &[], &rest, 0.05).row(0);
        assert_close(
            g,
            with_q([2.0, 0.0, 0.0], about_z(90.0), [3.0, 3.0, 3.0]),
            1e-6,
            &format!("{k:?}"),
        );
    }
}

#[test]
fn the_rest_pose_reaches_only_the_joints_below_the_threshold() {
    // Joint weights 1, 0.05 and 0 against threshold 0.1, over a rest pose of NaNs: the rest
    // pose is read (joint weights), reaches joints 1 and 2, and stays out of joint 0, whose
    // −0 components stay −0 (adding 0·rest would have made them +0, or NaN here).
    let mut a = Layer::new(&[row([-0.0, 2.0, -0.0], [-0.0, 0.0, -0.0, 1.0], [1.0; 3]); 3], 1.0);
    a.joint_weights = Some(vec![1.0, 0.05, 0.0]);
    let rest = Soa::from_rows(&[[f32::NAN; 10]; 3]);
    let want = row([-0.0, 2.0, -0.0], [-0.0, 0.0, -0.0, 1.0], [1.0; 3]);
    for k in every_backend_and_mode() {
        let g = blend(k, std::slice::from_ref(&a), &[], &rest, 0.1);
        if k.precision() == Mode::Deterministic {
            assert_eq!(g.row(0).map(f32::to_bits), want.map(f32::to_bits), "{k:?}");
        } else {
            // The fast mode's reciprocal estimates: within 1e-6, the zeros' signs kept.
            for (g, w) in g.row(0).into_iter().zip(want) {
                assert!((g - w).abs() <= 1e-6 && g.is_sign_negative() == w.is_sign_negative());
            }
        }
        for j in [1, 2] {
            assert!(g.row(j).iter().all(|x| x.is_nan()), "joint {j} on {k:?}: {:?}", g.row(j));
        }
    }
}

#[test]
fn partial_blending_with_joint_weights() {
    // Layer a everywhere, layer b only on joint 1; negative and NaN joint weights count as 0.
    let a = Layer::new(&[row([1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0; 3]); 4], 1.0);
    let mut b = Layer::new(&[row([3.0, 0.0, 0.0], [0.0, 0.0, H, H], [1.0; 3]); 4], 1.0);
    b.joint_weights = Some(vec![0.0, 1.0, -1.0, f32::NAN]);
    let rest = Soa::from_rows(&[ID; 4]);
    for k in every_backend_and_mode() {
        let out = blend(k, &[a.clone(), b.clone()], &[], &rest, 0.1);
        for j in [0, 2, 3] {
            assert_close(
                out.row(j),
                with_q([1.0, 0.0, 0.0], about_z(0.0), [1.0; 3]),
                1e-6,
                &format!("{k:?} joint {j}"),
            );
        }
        assert_close(
            out.row(1),
            with_q([2.0, 0.0, 0.0], about_z(45.0), [1.0; 3]),
            1e-6,
            &format!("{k:?} joint 1"),
        );
    }
}

/// Layer rotations need not be unit: the blend `Σ wᵢ·qᵢ` takes them as given (a longer
/// quaternion pulls harder) and the result is normalised. By hand: `2·identity` and
/// `Rz(90°)` at ½ each give `normalize((0, 0, ½·√½, 1 + ½·√½))`, about 32.8° rather than
/// the 45° of unit inputs; one layer of `(0, 0, 0, 3)` gives the identity; and random
/// layers with rotations of length 0.2 to 5 against the f64 definition.
#[test]
fn non_unit_layer_rotations_blend_as_given_and_come_out_unit() {
    let a = Layer::new(&[row([0.0; 3], [0.0, 0.0, 0.0, 2.0], [1.0; 3])], 0.5);
    let b = Layer::new(&[row([0.0; 3], [0.0, 0.0, H, H], [1.0; 3])], 0.5);
    let rest = Soa::from_rows(&[ID]);
    let h = f64::from(H);
    let n = (0.25 * h * h + (1.0 + 0.5 * h).powi(2)).sqrt();
    let want = with_q([0.0; 3], [0.0, 0.0, 0.5 * h / n, (1.0 + 0.5 * h) / n], [1.0; 3]);
    let three = Layer::new(&[row([0.0; 3], [0.0, 0.0, 0.0, 3.0], [1.0; 3])], 1.0);
    for k in every_backend_and_mode() {
        let g = blend(k, &[a.clone(), b.clone()], &[], &rest, 0.1).row(0);
        assert_close(g, want, 1e-6, &format!("{k:?}"));
        let g = blend(k, std::slice::from_ref(&three), &[], &rest, 0.1).row(0);
        assert_close(g, ID.map(f64::from), 1e-6, &format!("{k:?}"));
    }
    let mut rng = Rng(21);
    for _ in 0..20 {
        let n = 1 + (rng.next_u64() % 40) as usize;
        let mut ls: Vec<Layer> = (0..3).map(|_| random_layer(&mut rng, n, false)).collect();
        for l in &mut ls {
            for j in 0..n {
                let scale = rng.uniform(0.2, 5.0) as f32;
                for c in 3..7 {
                    l.pose.c[c][j] *= scale;
                }
            }
        }
        let rest = random_pose(&mut rng, n);
        let want = reference(&ls, &[], &rest, 0.1);
        for k in every_backend_and_mode() {
            let got = blend(k, &ls, &[], &rest, 0.1);
            let (v, r) = errors(&got, &want, 10.0);
            assert!(v <= VEC_BOUND && r <= ROT_BOUND, "{k:?} n={n}: {v:e} {r:e}");
            for j in 0..n {
                let q = got.row(j);
                let len = q[3..7].iter().map(|c| f64::from(*c).powi(2)).sum::<f64>().sqrt();
                assert!((len - 1.0).abs() < 1e-6, "{k:?} joint {j}: |q| = {len}");
            }
        }
    }
}

/// A layer of non-zero weight is read for every joint: NaN (or ∞) in its pose reaches a
/// joint even where its joint weight is 0 (or negative, or NaN), in the components that read
/// it (translation and scale per component, the rotation whole). A layer of weight 0 is not
/// read at all, and one joint's NaN never reaches another joint.
#[test]
fn nan_in_a_layer_pose_reaches_its_joint_even_under_joint_weight_zero() {
    let base = row([1.0, 2.0, 3.0], [0.0, 0.0, H, H], [1.0, 2.0, 3.0]);
    let mut a = Layer::new(&[base; 5], 1.0);
    a.joint_weights = Some(vec![0.0, 0.0, -1.0, f32::NAN, 1.0]);
    a.pose.c[0][0] = f32::NAN; // joint 0: translation x
    a.pose.c[5][1] = f32::NAN; // joint 1: rotation z
    a.pose.c[9][2] = f32::INFINITY; // joint 2: scale z
    a.pose.c[8][3] = f32::NAN; // joint 3: scale y
    let b = Layer::new(&[row([0.0; 3], [0.0, 0.0, 0.0, 1.0], [2.0; 3]); 5], 1.0);
    let mut ignored = Layer::new(&[[f32::NAN; 10]; 5], 0.0);
    ignored.joint_weights = Some(vec![1.0; 5]);
    let rest = Soa::from_rows(&[ID; 5]);
    for k in every_backend_and_mode() {
        let out = blend(k, &[a.clone(), b.clone(), ignored.clone()], &[], &rest, 0.1);
        let nan_at = |j: usize| -> Vec<usize> {
            (0..10).filter(|&c| out.row(j)[c].is_nan()).collect::<Vec<_>>()
        };
        assert_eq!(nan_at(0), vec![0], "{k:?}: {:?}", out.row(0));
        assert_eq!(nan_at(1), vec![3, 4, 5, 6], "{k:?}: {:?}", out.row(1));
        assert_eq!(nan_at(2), vec![9], "{k:?}: {:?}", out.row(2)); // 0·∞
        assert_eq!(nan_at(3), vec![8], "{k:?}: {:?}", out.row(3));
        // Joint 4 (joint weight 1, no bad value) is the average of the two layers.
        let h = f64::from(H);
        let n = (0.25 * h * h + (0.5 + 0.5 * h).powi(2)).sqrt();
        let want =
            with_q([0.5, 1.0, 1.5], [0.0, 0.0, 0.5 * h / n, (0.5 + 0.5 * h) / n], [1.5, 2.0, 2.5]);
        assert_close(out.row(4), want, 1e-6, &format!("{k:?}"));
        // Joints 0 to 3 otherwise take layer b alone (the only weight there).
        for j in 0..4 {
            let g = out.row(j);
            for c in (0..10).filter(|c| !nan_at(j).contains(c)) {
                let w = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0][c];
                assert!((f64::from(g[c]) - w).abs() <= 1e-6, "{k:?} joint {j}: {g:?}");
            }
        }
    }
}

#[test]
fn additive_layers_add_compose_and_scale() {
    let base = Layer::new(&[row([1.0, 2.0, 3.0], [0.0, 0.0, H, H], [2.0, 2.0, 2.0])], 1.0);
    let rest = Soa::from_rows(&[ID]);
    // +90° about x, translation (1, 0, 0), scale 3 in x.
    let add = Layer::new(&[row([1.0, 0.0, 0.0], [H, 0.0, 0.0, H], [3.0, 1.0, 1.0])], 1.0);
    let qx = Quat::from_xyzw([
        core::f64::consts::FRAC_1_SQRT_2,
        0.0,
        0.0,
        core::f64::consts::FRAC_1_SQRT_2,
    ]);
    let qz = Quat::from_xyzw(about_z(90.0));
    for k in every_backend_and_mode() {
        let g =
            blend(k, std::slice::from_ref(&base), std::slice::from_ref(&add), &rest, 0.1).row(0);
        assert_close(
            g,
            with_q([2.0, 2.0, 3.0], (qx * qz).to_xyzw(), [6.0, 2.0, 2.0]),
            1e-6,
            &format!("{k:?}"),
        );
        // Half weight: half the translation, half the angle (nlerp of the identity and 90° is
        // exactly 45° at ½), scale lerp(1, 3, ½) = 2.
        let mut half = add.clone();
        half.weight = 0.5;
        let q45 = Quat::from_xyzw([
            (core::f64::consts::PI / 8.0).sin(),
            0.0,
            0.0,
            (core::f64::consts::PI / 8.0).cos(),
        ]);
        let g =
            blend(k, std::slice::from_ref(&base), std::slice::from_ref(&half), &rest, 0.1).row(0);
        assert_close(
            g,
            with_q([1.5, 2.0, 3.0], (q45 * qz).to_xyzw(), [4.0, 2.0, 2.0]),
            1e-6,
            &format!("{k:?}"),
        );
        // The additive rotation's sign does not matter.
        let mut neg = add.clone();
        for c in 3..7 {
            neg.pose.c[c][0] = -neg.pose.c[c][0];
        }
        let g2 =
            blend(k, std::slice::from_ref(&base), std::slice::from_ref(&neg), &rest, 0.1).row(0);
        let g1 =
            blend(k, std::slice::from_ref(&base), std::slice::from_ref(&add), &rest, 0.1).row(0);
        assert_close(g2, g1.map(f64::from), 1e-6, &format!("{k:?}"));
    }
}

// ---------------------------------------------------------------------------------------------
// Validation: one test per failure condition, and nothing written.

fn try_blend(
    layers: &[Layer],
    additive: &[Layer],
    rest: &Soa<10>,
    out_len: usize,
    threshold: f32,
) -> Result<(), Error> {
    let l: Vec<BlendLayer<'_>> = layers.iter().map(Layer::view).collect();
    let a: Vec<BlendLayer<'_>> = additive.iter().map(Layer::view).collect();
    let mut out = Soa::<10>::nans(out_len);
    let mut job = BlendingJob::new(&l, &a, trs(rest), trs_mut(&mut out));
    job.threshold = threshold;
    let r = job.run();
    if r.is_err() {
        assert!(out.c.iter().flatten().all(|x| x.is_nan()), "written despite {r:?}");
    }
    r
}

fn fixture() -> (Layer, Soa<10>) {
    let mut rng = Rng(1);
    (
        Layer { pose: random_pose(&mut rng, 5), weight: 1.0, joint_weights: None },
        random_pose(&mut rng, 5),
    )
}

#[test]
fn rejects_a_wrong_output_length() {
    let (l, rest) = fixture();
    assert_eq!(
        try_blend(&[l], &[], &rest, 4, 0.1),
        Err(Error::LengthMismatch { what: "output", expected: 5, found: 4 })
    );
}

#[test]
fn rejects_a_wrong_layer_pose_length() {
    let (_, rest) = fixture();
    let short = Layer { pose: random_pose(&mut Rng(2), 6), weight: 1.0, joint_weights: None };
    assert_eq!(
        try_blend(&[short], &[], &rest, 5, 0.1),
        Err(Error::LengthMismatch { what: "layer pose", expected: 5, found: 6 })
    );
}

#[test]
fn rejects_a_wrong_joint_weights_length() {
    let (mut l, rest) = fixture();
    l.joint_weights = Some(vec![1.0; 4]);
    assert_eq!(
        try_blend(&[l], &[], &rest, 5, 0.1),
        Err(Error::LengthMismatch { what: "layer joint weights", expected: 5, found: 4 })
    );
}

#[test]
fn rejects_a_wrong_additive_pose_length() {
    let (l, rest) = fixture();
    let short = Layer { pose: random_pose(&mut Rng(2), 3), weight: 1.0, joint_weights: None };
    assert_eq!(
        try_blend(&[l], &[short], &rest, 5, 0.1),
        Err(Error::LengthMismatch { what: "additive layer pose", expected: 5, found: 3 })
    );
}

#[test]
fn rejects_a_wrong_additive_joint_weights_length() {
    let (l, rest) = fixture();
    let mut a = l.clone();
    a.joint_weights = Some(vec![1.0; 6]);
    assert_eq!(
        try_blend(&[l], &[a], &rest, 5, 0.1),
        Err(Error::LengthMismatch { what: "additive layer joint weights", expected: 5, found: 6 })
    );
}

#[test]
fn rejects_negative_nan_and_infinite_weights() {
    let (l, rest) = fixture();
    for w in [-0.5f32, f32::NAN, f32::INFINITY] {
        let mut bad = l.clone();
        bad.weight = w;
        assert!(
            matches!(
                try_blend(&[bad.clone()], &[], &rest, 5, 0.1),
                Err(Error::InvalidArgument { .. })
            ),
            "{w}"
        );
        assert!(
            matches!(
                try_blend(core::slice::from_ref(&l), &[bad], &rest, 5, 0.1),
                Err(Error::InvalidArgument { .. })
            ),
            "{w}"
        );
    }
}

#[test]
fn rejects_a_bad_threshold() {
    let (l, rest) = fixture();
    for t in [0.0f32, -1.0, f32::NAN, f32::INFINITY] {
        assert!(
            matches!(
                try_blend(core::slice::from_ref(&l), &[], &rest, 5, t),
                Err(Error::InvalidArgument { .. })
            ),
            "{t}"
        );
    }
}
