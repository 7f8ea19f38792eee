//! `SampledBlendingJob` against `SamplingJob` per layer followed by `BlendingJob`, bit for
//! bit, on every backend and mode (LINEAR and STEP clips, packed and padded rows, zero and
//! partial weights, additive layers, both wraps, every rotation formula); every validation
//! error, with nothing written.

use crate::common;

use common::soa::{Rng, Soa, assert_bit_identical, every_backend_and_mode};
use quatlanes::skeleton::{
    BlendLayer, BlendingJob, ClipBuf, ClipLayer, Interpolation, LinearRotation, MAX_CLIP_LAYERS,
    SampledBlendingJob, SamplingJob, Wrap,
};
use quatlanes::{Error, Kernels, Trs, TrsMut};

fn trs(p: &Soa<10>) -> Trs<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p.c.each_ref().map(|v| v.as_slice());
    Trs::new(a, b, c, d, e, f, g, h, i, j).unwrap()
}

fn trs_mut(p: &mut Soa<10>) -> TrsMut<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p.c.each_mut().map(|v| v.as_mut_slice());
    TrsMut::new(a, b, c, d, e, f, g, h, i, j).unwrap()
}

const ROTATIONS: [LinearRotation; 3] =
    [LinearRotation::Slerp, LinearRotation::SlerpFast, LinearRotation::Nlerp];
const TIMES: [f32; 4] = [0.0, 0.25, 0.5, 1.0];

fn random_pose(rng: &mut Rng, n: usize) -> Soa<10> {
    let rows: Vec<[f32; 10]> = (0..n)
        .map(|_| {
            let q = rng.unit_quat().map(|c| c as f32);
            let t = [0; 3].map(|_| rng.uniform(-10.0, 10.0) as f32);
            let s = [0; 3].map(|_| rng.uniform(0.5, 2.0) as f32);
            [t[0], t[1], t[2], q[0], q[1], q[2], q[3], s[0], s[1], s[2]]
        })
        .collect();
    Soa::from_rows(&rows)
}

/// A clip of `n` joints with keys at [`TIMES`], LINEAR or STEP.
fn random_clip(rng: &mut Rng, n: usize, mode: Interpolation) -> ClipBuf {
    let poses: Vec<Soa<10>> = TIMES.iter().map(|_| random_pose(rng, n)).collect();
    let views: Vec<Trs<'_>> = poses.iter().map(trs).collect();
    ClipBuf::from_poses(&TIMES, &views, mode).unwrap()
}

fn random_weight(rng: &mut Rng) -> f32 {
    match rng.next_u64() % 6 {
        0 => 0.0,
        1 => rng.uniform(0.0, 0.05) as f32,
        _ => rng.uniform(0.0, 2.0) as f32,
    }
}

fn random_joint_weights(rng: &mut Rng, n: usize) -> Option<Vec<f32>> {
    rng.next_u64().is_multiple_of(3).then(|| {
        (0..n)
            .map(|_| match rng.next_u64() % 8 {
                0 => 0.0,
                1 => -0.5,
                2 => f32::NAN,
                _ => rng.uniform(0.0, 1.0) as f32,
            })
            .collect()
    })
}

/// Everything a job takes, owned.
struct Case {
    clips: Vec<ClipBuf>,
    times: Vec<f32>,
    weights: Vec<f32>,
    joint_weights: Vec<Option<Vec<f32>>>,
    additive: Vec<(Soa<10>, f32, Option<Vec<f32>>)>,
    rest: Soa<10>,
    threshold: f32,
    wrap: Wrap,
    rotation: LinearRotation,
}

fn random_case(rng: &mut Rng, n: usize, layers: usize) -> Case {
    let modes = [Interpolation::Linear, Interpolation::Linear, Interpolation::Step];
    let clips = (0..layers)
        .map(|_| {
            let mode = modes[(rng.next_u64() % 3) as usize];
            random_clip(rng, n, mode)
        })
        .collect();
    let additive = (0..rng.next_u64() % 3)
        .map(|_| {
            let w = rng.uniform(0.0, 1.0) as f32;
            (random_pose(rng, n), w, random_joint_weights(rng, n))
        })
        .collect();
    Case {
        clips,
        times: (0..layers).map(|_| rng.uniform(-0.2, 1.3) as f32).collect(),
        weights: (0..layers).map(|_| random_weight(rng)).collect(),
        joint_weights: (0..layers).map(|_| random_joint_weights(rng, n)).collect(),
        additive,
        rest: random_pose(rng, n),
        threshold: [0.1f32, 0.5, 1e-3][(rng.next_u64() % 3) as usize],
        wrap: if rng.next_u64().is_multiple_of(2) { Wrap::Loop } else { Wrap::Clamp },
        rotation: ROTATIONS[(rng.next_u64() % 3) as usize],
    }
}

impl Case {
    fn clip_layers(&self) -> Vec<ClipLayer<'_>> {
        (0..self.clips.len())
            .map(|i| ClipLayer {
                clip: self.clips[i].view(),
                time: self.times[i],
                weight: self.weights[i],
                joint_weights: self.joint_weights[i].as_deref(),
            })
            .collect()
    }

    fn additive_layers(&self) -> Vec<BlendLayer<'_>> {
        self.additive
            .iter()
            .map(|(p, w, jw)| BlendLayer { pose: trs(p), weight: *w, joint_weights: jw.as_deref() })
            .collect()
    }

    fn fused(&self, k: Kernels) -> Result<Soa<10>, Error> {
        let (layers, additive) = (self.clip_layers(), self.additive_layers());
        let mut out = Soa::<10>::nans(self.rest.len());
        let mut job = SampledBlendingJob::new(&layers, trs(&self.rest), trs_mut(&mut out));
        job.wrap = self.wrap;
        job.rotation = self.rotation;
        job.additive = &additive;
        job.threshold = self.threshold;
        let r = job.run_with(k);
        if r.is_err() {
            assert!(out.c.iter().flatten().all(|x| x.is_nan()), "written despite {r:?}");
        }
        r.map(|()| out)
    }

    /// Each clip sampled into a pose, then the poses blended.
    fn staged(&self, k: Kernels) -> Soa<10> {
        let n = self.rest.len();
        let poses: Vec<Soa<10>> = (0..self.clips.len())
            .map(|i| {
                let mut p = Soa::<10>::nans(n);
                let mut job =
                    SamplingJob::new(self.clips[i].view(), self.times[i], trs_mut(&mut p));
                job.wrap = self.wrap;
                job.rotation = self.rotation;
                job.run_with(k).unwrap();
                p
            })
            .collect();
        let layers: Vec<BlendLayer<'_>> = (0..poses.len())
            .map(|i| BlendLayer {
                pose: trs(&poses[i]),
                weight: self.weights[i],
                joint_weights: self.joint_weights[i].as_deref(),
            })
            .collect();
        let additive = self.additive_layers();
        let mut out = Soa::<10>::nans(n);
        let mut job = BlendingJob::new(&layers, &additive, trs(&self.rest), trs_mut(&mut out));
        job.threshold = self.threshold;
        job.run_with(k).unwrap();
        out
    }
}

#[test]
fn matches_sampling_then_blending_bit_for_bit() {
    let mut rng = Rng(77);
    // 256 joints: owned clips pad their rows there (272 floats apart).
    for n in [0usize, 1, 5, 8, 16, 17, 33, 49, 256] {
        for layers in 0..=MAX_CLIP_LAYERS {
            for _ in 0..if n == 256 { 1 } else { 3 } {
                let case = random_case(&mut rng, n, layers);
                for k in every_backend_and_mode() {
                    let what = format!(
                        "{k:?} n={n} layers={layers} weights={:?} {:?} {:?}",
                        case.weights, case.wrap, case.rotation
                    );
                    assert_bit_identical(&case.fused(k).unwrap(), &case.staged(k), &what);
                }
            }
        }
    }
}

/// The job's own loops for the common case (every clip LINEAR, no joint weights, no additive
/// layers, weights computed once per job), with every rotation formula, zero weights and
/// totals below the threshold (the rest pose's share), against the two jobs.
#[test]
fn the_linear_path_matches_sampling_then_blending_bit_for_bit() {
    let mut rng = Rng(91);
    for n in [0usize, 1, 5, 8, 16, 17, 33, 49, 256] {
        for layers in 0..=MAX_CLIP_LAYERS {
            for rotation in ROTATIONS {
                let mut case = random_case(&mut rng, n, layers);
                case.clips =
                    (0..layers).map(|_| random_clip(&mut rng, n, Interpolation::Linear)).collect();
                case.joint_weights = vec![None; layers];
                case.additive.clear();
                case.rotation = rotation;
                for k in every_backend_and_mode() {
                    let what = format!(
                        "{k:?} n={n} layers={layers} weights={:?} {:?} {rotation:?}",
                        case.weights, case.wrap
                    );
                    assert_bit_identical(&case.fused(k).unwrap(), &case.staged(k), &what);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Validation: one test per failure condition, and nothing written.

fn fixture() -> Case {
    let mut case = random_case(&mut Rng(5), 6, 2);
    case.weights = vec![0.5, 0.5];
    case.joint_weights = vec![None, None];
    case.additive.clear();
    case
}

fn run(case: &Case) -> Result<Soa<10>, Error> {
    case.fused(Kernels::new())
}

#[test]
fn rejects_a_wrong_output_length() {
    let case = fixture();
    let layers = case.clip_layers();
    let mut out = Soa::<10>::nans(5);
    let r = SampledBlendingJob::new(&layers, trs(&case.rest), trs_mut(&mut out)).run();
    assert_eq!(r, Err(Error::LengthMismatch { what: "output", expected: 6, found: 5 }));
    assert!(out.c.iter().flatten().all(|x| x.is_nan()));
}

#[test]
fn rejects_a_clip_of_another_joint_count() {
    let mut case = fixture();
    case.clips[1] = random_clip(&mut Rng(6), 7, Interpolation::Linear);
    assert_eq!(
        run(&case).err(),
        Some(Error::LengthMismatch { what: "layer clip joints", expected: 6, found: 7 })
    );
}

#[test]
fn rejects_a_wrong_joint_weights_length() {
    let mut case = fixture();
    case.joint_weights[0] = Some(vec![1.0; 5]);
    assert_eq!(
        run(&case).err(),
        Some(Error::LengthMismatch { what: "layer joint weights", expected: 6, found: 5 })
    );
}

#[test]
fn rejects_a_wrong_additive_layer() {
    let mut case = fixture();
    case.additive = vec![(random_pose(&mut Rng(7), 4), 1.0, None)];
    assert_eq!(
        run(&case).err(),
        Some(Error::LengthMismatch { what: "additive layer pose", expected: 6, found: 4 })
    );
    case.additive = vec![(random_pose(&mut Rng(7), 6), 1.0, Some(vec![1.0; 3]))];
    assert_eq!(
        run(&case).err(),
        Some(Error::LengthMismatch { what: "additive layer joint weights", expected: 6, found: 3 })
    );
}

#[test]
fn rejects_more_than_max_clip_layers() {
    let mut rng = Rng(8);
    let mut case = random_case(&mut rng, 3, MAX_CLIP_LAYERS + 1);
    assert!(matches!(run(&case), Err(Error::InvalidArgument { what }) if what.contains("MAX")));
    case.clips.pop();
    case.times.pop();
    case.weights.pop();
    case.joint_weights.pop();
    assert!(run(&case).is_ok());
}

#[test]
fn rejects_negative_nan_and_infinite_weights() {
    for w in [-0.5f32, f32::NAN, f32::INFINITY] {
        let mut case = fixture();
        case.weights[1] = w;
        assert!(
            matches!(run(&case), Err(Error::InvalidArgument { what }) if what.contains("weight"))
        );
        let mut case = fixture();
        case.additive = vec![(random_pose(&mut Rng(9), 6), w, None)];
        assert!(
            matches!(run(&case), Err(Error::InvalidArgument { what }) if what.contains("weight"))
        );
    }
}

#[test]
fn rejects_a_nan_time_and_an_infinite_looping_one() {
    let mut case = fixture();
    case.times[1] = f32::NAN;
    assert!(matches!(run(&case), Err(Error::InvalidArgument { what }) if what.contains("NaN")));
    case.times[1] = f32::INFINITY;
    case.wrap = Wrap::Clamp;
    assert!(run(&case).is_ok(), "a clamped infinite time is the last key");
    case.wrap = Wrap::Loop;
    assert!(matches!(run(&case), Err(Error::InvalidArgument { what }) if what.contains("finite")));
}

#[test]
fn rejects_a_bad_threshold() {
    for t in [0.0f32, -1.0, f32::NAN, f32::INFINITY] {
        let mut case = fixture();
        case.threshold = t;
        assert!(
            matches!(run(&case), Err(Error::InvalidArgument { what }) if what.contains("threshold")),
            "{t}"
        );
    }
}
