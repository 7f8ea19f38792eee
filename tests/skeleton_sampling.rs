//! Keyframe sampling (one character and a crowd) and clip building, against a literal f64
//! evaluation of glTF's interpolation (glTF 2.0, Appendix C) with the reference path's lerp,
//! nlerp and slerp, on every backend and in both modes; hand-checked values; the builder's
//! exactness on random tracks and on the real CesiumMan and Fox animations; bit identity;
//! every validation error.

use crate::common;

use common::soa::{LENGTHS, Rng, Soa, assert_bit_identical, every_backend, every_backend_and_mode};
use proptest::prelude::*;
use quatlanes::reference::{Quat, lerp, quat_nlerp, quat_slerp};
use quatlanes::skeleton::{
    ChannelKeys, ChannelKind, Clip, ClipBuf, ClipBuilder, CrowdSamplingJob, Interpolation,
    Interpolations, LinearRotation, SamplingJob, Track, Wrap,
};
use quatlanes::{Backend, Error, Kernels, Trs, TrsMut};
use quatlanes_assets::gltf_skin::{self, Path};

use ChannelKind::{Rotation, Scale, Translation};
use Interpolation::{CubicSpline, Linear, Step};

const MODES: [Interpolation; 3] = [Step, Linear, CubicSpline];
const ROTATIONS: [LinearRotation; 3] =
    [LinearRotation::Slerp, LinearRotation::SlerpFast, LinearRotation::Nlerp];

fn trs(p: &Soa<10>) -> Trs<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p.c.each_ref().map(|v| v.as_slice());
    Trs::new(a, b, c, d, e, f, g, h, i, j).unwrap()
}

fn trs_mut(p: &mut Soa<10>) -> TrsMut<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p.c.each_mut().map(|v| v.as_mut_slice());
    TrsMut::new(a, b, c, d, e, f, g, h, i, j).unwrap()
}

fn scalar() -> Kernels {
    Kernels::with_backend(Backend::Scalar).unwrap()
}

// ---------------------------------------------------------------------------------------------
// The f64 oracle: one glTF track evaluated literally.

/// A track in glTF's layout: `values` holds `components` floats per value, one value per key
/// or (CUBICSPLINE) in-tangent, value, out-tangent per key.
#[derive(Clone, Debug)]
struct RefTrack {
    kind: ChannelKind,
    interpolation: Interpolation,
    times: Vec<f32>,
    values: Vec<f32>,
}

impl RefTrack {
    fn get(&self, k: usize, part: usize) -> [f64; 4] {
        let comps = self.kind.components();
        let per = if self.interpolation == CubicSpline { 3 } else { 1 };
        let part = if per == 3 { part } else { 0 };
        core::array::from_fn(|c| {
            if c < comps { f64::from(self.values[(k * per + part) * comps + c]) } else { 0.0 }
        })
    }

    /// The value at `t`: clamped outside the keys, STEP the earlier key, LINEAR lerp or
    /// (rotation) slerp / nlerp, CUBICSPLINE the Hermite spline with tangents scaled by the
    /// key interval, rotations normalised after it.
    fn eval(&self, t: f64, rot: LinearRotation) -> [f64; 4] {
        let n = self.times.len();
        let first = f64::from(self.times[0]);
        let last = f64::from(self.times[n - 1]);
        if n == 1 || t <= first {
            return self.get(0, 1);
        }
        if t >= last {
            return self.get(n - 1, 1);
        }
        let k = self.times.iter().rposition(|x| f64::from(*x) <= t).unwrap();
        let (t0, t1) = (f64::from(self.times[k]), f64::from(self.times[k + 1]));
        let d = t1 - t0;
        let s = (t - t0) / d;
        let (v0, v1) = (self.get(k, 1), self.get(k + 1, 1));
        match self.interpolation {
            Step => v0,
            Linear if self.kind == Rotation => {
                let (a, b) = (Quat::from_xyzw(v0), Quat::from_xyzw(v1));
                match rot {
                    LinearRotation::Nlerp => quat_nlerp(a, b, s),
                    _ => quat_slerp(a, b, s),
                }
                .to_xyzw()
            }
            Linear => core::array::from_fn(|c| lerp(v0[c], v1[c], s)),
            CubicSpline => {
                let (b0, a1) = (self.get(k, 2), self.get(k + 1, 0));
                let (s2, s3) = (s * s, s * s * s);
                let p: [f64; 4] = core::array::from_fn(|c| {
                    (2.0 * s3 - 3.0 * s2 + 1.0) * v0[c]
                        + d * (s3 - 2.0 * s2 + s) * b0[c]
                        + (-2.0 * s3 + 3.0 * s2) * v1[c]
                        + d * (s3 - s2) * a1[c]
                });
                if self.kind == Rotation { Quat::from_xyzw(p).normalize().to_xyzw() } else { p }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Random clips laid out directly (the sampler's input format).

/// A clip's data in the crate's layout, with one mode per joint and kind.
#[derive(Clone, Debug)]
struct Data {
    joints: usize,
    times: Vec<f32>,
    per_joint: [bool; 3],
    modes: [Vec<Interpolation>; 3],
    values: [Vec<f32>; 3],
    ins: [Vec<f32>; 3],
    outs: [Vec<f32>; 3],
}

/// How a kind's modes are chosen.
#[derive(Clone, Copy, Debug)]
enum Choice {
    All(Interpolation),
    Mixed,
}

fn unit_quat_near(rng: &mut Rng, q: [f64; 4], spread: f64) -> [f64; 4] {
    let r = rng.unit_quat();
    let p: [f64; 4] = core::array::from_fn(|c| q[c] + spread * r[c]);
    let n = p.iter().map(|c| c * c).sum::<f64>().sqrt();
    p.map(|c| c / n)
}

/// A random value of `kind` for key `k` of a joint (previous key `prev`); rotations of
/// CUBICSPLINE joints stay in one hemisphere (as real cubic data does) so that the spline
/// stays away from zero before it is normalised.
fn random_value(
    rng: &mut Rng,
    kind: ChannelKind,
    mode: Interpolation,
    prev: Option<[f64; 4]>,
) -> [f64; 4] {
    match kind {
        Translation => [0; 4].map(|_| rng.uniform(-10.0, 10.0)),
        Scale => [0; 4].map(|_| rng.uniform(0.5, 2.0)),
        Rotation => {
            let q = match prev {
                Some(p) if rng.next_u64().is_multiple_of(2) => {
                    let spread = rng.uniform(0.0, 0.5);
                    unit_quat_near(rng, p, spread)
                }
                _ => rng.unit_quat(),
            };
            match (mode, prev) {
                (CubicSpline, Some(p))
                    if q.iter().zip(p).map(|(a, b)| a * b).sum::<f64>() < 0.0 =>
                {
                    q.map(|c| -c)
                }
                // Random signs otherwise: slerp and nlerp must take the shortest path.
                (CubicSpline, _) => q,
                _ if rng.next_u64().is_multiple_of(3) => q.map(|c| -c),
                _ => q,
            }
        }
    }
}

fn random_tangent(rng: &mut Rng, kind: ChannelKind) -> [f64; 4] {
    let r = if kind == Rotation { 0.5 } else { 5.0 };
    [0; 4].map(|_| rng.uniform(-r, r))
}

fn random_times(rng: &mut Rng, keys: usize) -> Vec<f32> {
    let mut t = rng.uniform(0.0, 1.0);
    (0..keys)
        .map(|_| {
            let x = t as f32;
            t += rng.uniform(0.05, 0.5);
            x
        })
        .collect()
}

fn random_data(rng: &mut Rng, joints: usize, keys: usize, choice: [Choice; 3]) -> Data {
    let times = random_times(rng, keys);
    let mut d = Data {
        joints,
        times,
        per_joint: [false; 3],
        modes: Default::default(),
        values: Default::default(),
        ins: Default::default(),
        outs: Default::default(),
    };
    for (i, kind) in ChannelKind::ALL.into_iter().enumerate() {
        let comps = kind.components();
        d.modes[i] = (0..joints)
            .map(|_| match choice[i] {
                Choice::All(m) => m,
                Choice::Mixed => MODES[(rng.next_u64() % 3) as usize],
            })
            .collect();
        d.per_joint[i] = matches!(choice[i], Choice::Mixed);
        let cubic =
            d.modes[i].contains(&CubicSpline) || matches!(choice[i], Choice::All(CubicSpline));
        let n = keys * comps * joints;
        d.values[i] = vec![0.0; n];
        if cubic {
            d.ins[i] = vec![0.0; n];
            d.outs[i] = vec![0.0; n];
        }
        for j in 0..joints {
            let mut prev = None;
            for k in 0..keys {
                let v = random_value(rng, kind, d.modes[i][j], prev);
                prev = Some(v);
                let (a, b) = (random_tangent(rng, kind), random_tangent(rng, kind));
                for c in 0..comps {
                    let at = (k * comps + c) * joints + j;
                    d.values[i][at] = v[c] as f32;
                    if cubic {
                        d.ins[i][at] = a[c] as f32;
                        d.outs[i][at] = b[c] as f32;
                    }
                }
            }
        }
    }
    d
}

impl Data {
    fn keys(&self, i: usize) -> ChannelKeys<'_> {
        ChannelKeys {
            interpolation: if self.per_joint[i] {
                Interpolations::PerJoint(&self.modes[i])
            } else {
                Interpolations::All(self.modes[i].first().copied().unwrap_or(Linear))
            },
            values: &self.values[i],
            in_tangents: &self.ins[i],
            out_tangents: &self.outs[i],
        }
    }

    fn clip(&self) -> Clip<'_> {
        Clip::new(self.joints, &self.times, self.keys(0), self.keys(1), self.keys(2)).unwrap()
    }

    /// Joint `j`'s track of kind `i`, in glTF's layout.
    fn track(&self, i: usize, j: usize) -> RefTrack {
        let kind = ChannelKind::ALL[i];
        let comps = kind.components();
        let mode = self.modes[i][j];
        let mut values = Vec::new();
        for k in 0..self.times.len() {
            for part in if mode == CubicSpline { 0..3 } else { 1..2 } {
                let src = match part {
                    0 => &self.ins[i],
                    1 => &self.values[i],
                    _ => &self.outs[i],
                };
                for c in 0..comps {
                    values.push(src[(k * comps + c) * self.joints + j]);
                }
            }
        }
        RefTrack { kind, interpolation: mode, times: self.times.clone(), values }
    }

    /// Whether a translation or scale joint is CUBICSPLINE.
    fn cubic(&self) -> bool {
        [0, 2].iter().any(|&i| self.modes[i].contains(&CubicSpline))
    }

    /// The largest translation or scale value or tangent.
    fn magnitude(&self) -> f64 {
        [0, 2]
            .iter()
            .flat_map(|&i| self.values[i].iter().chain(&self.ins[i]).chain(&self.outs[i]))
            .fold(0.0f64, |m, x| m.max(f64::from(x.abs())))
    }

    /// Every joint's three tracks.
    fn tracks(&self) -> Vec<[RefTrack; 3]> {
        (0..self.joints).map(|j| [0, 1, 2].map(|i| self.track(i, j))).collect()
    }

    /// The reference pose at `t`.
    fn reference(&self, t: f64, rot: LinearRotation) -> Vec<[f64; 10]> {
        reference_pose(&self.tracks(), t, rot)
    }
}

/// The pose of per-joint tracks at `t`.
fn reference_pose(tracks: &[[RefTrack; 3]], t: f64, rot: LinearRotation) -> Vec<[f64; 10]> {
    tracks
        .iter()
        .map(|[a, b, c]| {
            let [tr, r, s] = [a.eval(t, rot), b.eval(t, rot), c.eval(t, rot)];
            [tr[0], tr[1], tr[2], r[0], r[1], r[2], r[3], s[0], s[1], s[2]]
        })
        .collect()
}

fn sample(k: Kernels, clip: Clip<'_>, t: f32, wrap: Wrap, rot: LinearRotation) -> Soa<10> {
    let mut out = Soa::<10>::nans(clip.joints());
    let mut job = SamplingJob::new(clip, t, trs_mut(&mut out));
    job.wrap = wrap;
    job.rotation = rot;
    job.run_with(k).unwrap();
    out
}

/// Largest errors: translation and scale absolute over the data's magnitude `scale` (the
/// largest value or tangent, at least 1), rotation absolute.
#[derive(Clone, Copy, Debug)]
struct Errors {
    scale: f64,
    vec: f64,
    rot: f64,
}

impl Errors {
    fn new(scale: f64) -> Errors {
        Errors { scale: scale.max(1.0), vec: 0.0, rot: 0.0 }
    }

    fn add(&mut self, got: &Soa<10>, want: &[[f64; 10]]) {
        for (j, w) in want.iter().enumerate() {
            let g = got.row(j);
            for c in 0..10 {
                let e = (f64::from(g[c]) - w[c]).abs();
                let e = if (3..7).contains(&c) { e } else { e / self.scale };
                assert!(!e.is_nan(), "NaN at joint {j} component {c}: {g:?} vs {w:?}");
                if (3..7).contains(&c) {
                    self.rot = self.rot.max(e);
                } else {
                    self.vec = self.vec.max(e);
                }
            }
        }
    }
}

/// Rotation bounds per LINEAR formula (cubic: 1e-6 too); translation and scale 2 ulp
/// (2⁻²³ each) of the data's magnitude for STEP and LINEAR, 8 ulp where a joint is
/// CUBICSPLINE (four products and three sums of terms up to that magnitude, and the rounded
/// Hermite weights).
fn rot_bound(rot: LinearRotation) -> f64 {
    match rot {
        LinearRotation::Slerp => 2e-6,
        LinearRotation::SlerpFast => 5e-6,
        LinearRotation::Nlerp => 1e-6,
    }
}

const ULP: f64 = 1.0 / 8_388_608.0;

fn vec_bound(cubic: bool) -> f64 {
    if cubic { 8.0 * ULP } else { 2.0 * ULP }
}

// ---------------------------------------------------------------------------------------------
// Hand-checked values.

/// One joint, keys at 1 and 3: translation (0,0,0) → (4,−8,2), rotation identity → 90° about
/// z, scale (1,1,1) → (3,1,2).
fn two_key_clip() -> (Vec<f32>, [Vec<f32>; 3]) {
    let h = core::f32::consts::FRAC_1_SQRT_2;
    (
        vec![1.0, 3.0],
        [
            vec![0.0, 0.0, 0.0, 4.0, -8.0, 2.0],
            vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, h, h],
            vec![1.0, 1.0, 1.0, 3.0, 1.0, 2.0],
        ],
    )
}

/// A one-joint LINEAR clip of `two_key_clip`'s keys.
fn linear_clip<'a>(times: &'a [f32], v: &'a [Vec<f32>; 3]) -> Clip<'a> {
    let keys = |i: usize| ChannelKeys::new(Linear, &v[i]);
    Clip::new(1, times, keys(0), keys(1), keys(2)).unwrap()
}

#[test]
fn two_keys_by_hand() {
    let (times, v) = two_key_clip();
    let clip = linear_clip(&times, &v);
    let half_angle = |deg: f64| {
        let a = deg.to_radians() / 2.0;
        [0.0, 0.0, a.sin(), a.cos()]
    };
    // (time, translation, rotation angle about z in degrees, scale)
    let cases: [(f32, [f32; 3], f64, [f32; 3]); 6] = [
        (1.0, [0.0, 0.0, 0.0], 0.0, [1.0, 1.0, 1.0]),
        (1.5, [1.0, -2.0, 0.5], 22.5, [1.5, 1.0, 1.25]),
        (2.0, [2.0, -4.0, 1.0], 45.0, [2.0, 1.0, 1.5]),
        (3.0, [4.0, -8.0, 2.0], 90.0, [3.0, 1.0, 2.0]),
        (0.0, [0.0, 0.0, 0.0], 0.0, [1.0, 1.0, 1.0]),
        (10.0, [4.0, -8.0, 2.0], 90.0, [3.0, 1.0, 2.0]),
    ];
    for k in every_backend_and_mode() {
        for rot in ROTATIONS {
            for (t, tr, deg, sc) in cases {
                let r = sample(k, clip, t, Wrap::Clamp, rot).row(0);
                assert_eq!(&r[0..3], &tr, "{k:?} {rot:?} t={t}");
                assert_eq!(&r[7..10], &sc, "{k:?} {rot:?} t={t}");
                // Nlerp is off slerp's angle at ¼ (by 0.35°); at 0, ½ and 1 they agree.
                let deg = if rot == LinearRotation::Nlerp && t == 1.5 {
                    (0.25f64 * core::f64::consts::FRAC_1_SQRT_2
                        / (0.75 + 0.25 * core::f64::consts::FRAC_1_SQRT_2))
                        .atan()
                        .to_degrees()
                        * 2.0
                } else {
                    deg
                };
                let want = half_angle(deg);
                for c in 0..4 {
                    assert!(
                        (f64::from(r[3 + c]) - want[c]).abs() < 2e-6,
                        "{k:?} {rot:?} t={t}: {r:?} vs {want:?}"
                    );
                }
            }
        }
        // At the keys themselves the result is the key, bit for bit.
        let r = sample(k, clip, 3.0, Wrap::Clamp, LinearRotation::Slerp).row(0);
        assert_eq!(&r[3..7], &v[1][4..8]);
    }
}

/// The key search (a guess from the mean spacing, checked, else a binary search) finds the
/// key at or before the time on evenly spaced keys, nearly even ones and uneven ones: at each
/// key, a float either side of it and between keys. A STEP clip whose translation is the key
/// index shows which key was found.
#[test]
fn key_search_finds_the_segment_for_any_spacing() {
    let mut rng = Rng(41);
    let even = |n: usize, dt: f32, t0: f32| (0..n).map(|k| t0 + k as f32 * dt).collect::<Vec<_>>();
    let mut spacings = vec![
        even(2, 1.0, 0.0),
        even(31, 1.0 / 30.0, 0.0),
        even(240, 1.0 / 60.0, 3.25),
        even(1000, 0.001, -0.5),
    ];
    // Nearly even (jitter of a few percent of the step), then uneven.
    spacings.push((0..97).map(|k| k as f32 * 0.04 + rng.uniform(-0.001, 0.001) as f32).collect());
    spacings.push(random_times(&mut rng, 50));
    let mut uneven = random_times(&mut rng, 20);
    let end = uneven[19];
    uneven.extend((1..40).map(|k| end + k as f32 * 1e-3));
    spacings.push(uneven);
    for times in &spacings {
        assert!(times.windows(2).all(|w| w[0] < w[1]));
        let n = times.len();
        let t: Vec<f32> = (0..n).flat_map(|k| [k as f32, 0.0, 0.0]).collect();
        let q: Vec<f32> = (0..n).flat_map(|_| [0.0f32, 0.0, 0.0, 1.0]).collect();
        let sc: Vec<f32> = (0..n).flat_map(|_| [1.0f32; 3]).collect();
        let clip = Clip::new(
            1,
            times,
            ChannelKeys::new(Step, &t),
            ChannelKeys::new(Step, &q),
            ChannelKeys::new(Step, &sc),
        )
        .unwrap();
        let mut probes = Vec::new();
        for (k, &x) in times.iter().enumerate() {
            probes.extend([x, x.next_down(), x.next_up()]);
            if let Some(&y) = times.get(k + 1) {
                probes.push(x + (y - x) * 0.5);
            }
        }
        for _ in 0..200 {
            probes.push(rng.uniform(f64::from(times[0]), f64::from(times[n - 1])) as f32);
        }
        let k = Kernels::new();
        for time in probes {
            let want = times.iter().rposition(|x| *x <= time).unwrap_or(0);
            let got = sample(k, clip, time, Wrap::Clamp, LinearRotation::Slerp).row(0)[0];
            assert_eq!(got, want as f32, "{n} keys, t = {time:e}");
        }
    }
}

#[test]
fn step_jumps_at_the_next_key() {
    let times = [0.0f32, 1.0, 2.0];
    let t = [10.0f32, 0.0, 0.0, 20.0, 0.0, 0.0, 30.0, 0.0, 0.0];
    let q = [0.0f32, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    let s = [1.0f32, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0];
    let clip = Clip::new(
        1,
        &times,
        ChannelKeys::new(Step, &t),
        ChannelKeys::new(Step, &q),
        ChannelKeys::new(Step, &s),
    )
    .unwrap();
    for k in every_backend_and_mode() {
        for (time, key) in [
            (-1.0f32, 0usize),
            (0.0, 0),
            (0.999, 0),
            (1.0, 1),
            (1.5, 1),
            (1.999_999, 1),
            (2.0, 2),
            (5.0, 2),
        ] {
            let r = sample(k, clip, time, Wrap::Clamp, LinearRotation::Slerp).row(0);
            assert_eq!(r[0], t[3 * key], "{k:?} t={time}");
            assert_eq!(&r[3..7], &q[4 * key..4 * key + 4], "{k:?} t={time}");
            assert_eq!(r[7], s[3 * key], "{k:?} t={time}");
        }
    }
}

#[test]
fn cubic_spline_with_known_tangents() {
    // Keys at 0 and 2 (d = 2). x: v = 0 → 0 with out-tangent 1 and in-tangent −1, so
    // p = d(s³ − 2s² + s) − d(s³ − s²) = 2(s − s²). y: 1 → 3 with zero tangents,
    // p = 1 + 2(3s² − 2s³). z: 0 → 0 with both tangents 1, p = d((s³ − 2s² + s) + (s³ − s²)).
    // Rotation: identity → 180° about z with zero tangents: at s = ½ the raw spline is
    // (0, 0, ½, ½), normalised 90° about z.
    let times = [0.0f32, 2.0];
    let v = [0.0f32, 1.0, 0.0, 0.0, 3.0, 0.0];
    let ins = [0.0f32, 0.0, 0.0, -1.0, 0.0, 1.0];
    let outs = [1.0f32, 0.0, 1.0, 0.0, 0.0, 0.0];
    let q = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let z = [0.0f32; 8];
    let cubic = |values, in_tangents, out_tangents| ChannelKeys {
        interpolation: Interpolations::All(CubicSpline),
        values,
        in_tangents,
        out_tangents,
    };
    let clip =
        Clip::new(1, &times, cubic(&v, &ins, &outs), cubic(&q, &z, &z), cubic(&v, &ins, &outs))
            .unwrap();
    let want = |s: f64| {
        let (s2, s3) = (s * s, s * s * s);
        [2.0 * (s - s2), 1.0 + 2.0 * (3.0 * s2 - 2.0 * s3), 2.0 * ((s3 - 2.0 * s2 + s) + (s3 - s2))]
    };
    for k in every_backend_and_mode() {
        for (time, s) in [
            (0.0f32, 0.0f64),
            (0.5, 0.25),
            (1.0, 0.5),
            (1.5, 0.75),
            (2.0, 1.0),
            (-1.0, 0.0),
            (3.0, 1.0),
        ] {
            let r = sample(k, clip, time, Wrap::Clamp, LinearRotation::Slerp).row(0);
            for (c, w) in want(s).into_iter().enumerate() {
                assert!((f64::from(r[c]) - w).abs() < 1e-6, "{k:?} t={time}: {r:?}");
                assert!((f64::from(r[7 + c]) - w).abs() < 1e-6, "{k:?} t={time}: {r:?}");
            }
        }
        let r = sample(k, clip, 1.0, Wrap::Clamp, LinearRotation::Slerp).row(0);
        let h = core::f64::consts::FRAC_1_SQRT_2;
        for (g, w) in r[3..7].iter().zip([0.0, 0.0, h, h]) {
            assert!((f64::from(*g) - w).abs() < 1e-6, "{k:?}: {r:?}");
        }
        // The worked values: p_x(½) = 0.5, p_y(¼) = 1.3125.
        assert!(
            (sample(k, clip, 1.0, Wrap::Clamp, LinearRotation::Slerp).row(0)[0] - 0.5).abs() < 1e-6
        );
        assert!(
            (sample(k, clip, 0.5, Wrap::Clamp, LinearRotation::Slerp).row(0)[1] - 1.3125).abs()
                < 1e-6
        );
    }
}

/// NaN in a key reaches only the joints and components that use it: three joints, keys at
/// 0, 1, 2, 3, with NaN at key 1 in joint 1's translation x, joint 2's rotation x and joint
/// 0's scale z (and, for CUBICSPLINE, joint 0's translation y out-tangent at key 1). STEP
/// reads key 1 only on [1, 2) and copies one component; LINEAR and CUBICSPLINE read it on
/// both neighbouring segments, the rotation formulas (dot products, normalisation) spread it
/// over all four rotation components, and an out-tangent is read only after its key.
/// Nothing else becomes NaN, and the segment [2, 3] does not see key 1 at all.
#[test]
fn nan_in_a_key_reaches_only_the_joints_and_components_that_use_it() {
    const J: usize = 3;
    let times = [0.0f32, 1.0, 2.0, 3.0];
    let at = |c: usize, comps: usize, k: usize, j: usize| (k * comps + c) * J + j;
    let mut t = vec![0.0f32; 4 * 3 * J];
    let mut r = vec![0.0f32; 4 * 4 * J];
    let mut sc = vec![0.0f32; 4 * 3 * J];
    for k in 0..4 {
        for j in 0..J {
            for c in 0..3 {
                t[at(c, 3, k, j)] = (k + j + c) as f32;
                sc[at(c, 3, k, j)] = 1.0 + 0.25 * (k * c + j) as f32;
            }
            let half = 0.1 * (k + 2 * j) as f32;
            r[at(2, 4, k, j)] = half.sin();
            r[at(3, 4, k, j)] = half.cos();
        }
    }
    t[at(0, 3, 1, 1)] = f32::NAN;
    r[at(0, 4, 1, 2)] = f32::NAN;
    sc[at(2, 3, 1, 0)] = f32::NAN;
    let tan3 = vec![0.25f32; t.len()];
    let tan4 = vec![0.0f32; r.len()];
    let mut t_out = tan3.clone();
    t_out[at(1, 3, 1, 0)] = f32::NAN;
    fn keys<'a>(
        mode: Interpolation,
        v: &'a [f32],
        ins: &'a [f32],
        outs: &'a [f32],
    ) -> ChannelKeys<'a> {
        let cubic = mode == CubicSpline;
        ChannelKeys {
            interpolation: Interpolations::All(mode),
            values: v,
            in_tangents: if cubic { ins } else { &[] },
            out_tangents: if cubic { outs } else { &[] },
        }
    }
    for mode in MODES {
        let clip = Clip::new(
            J,
            &times,
            keys(mode, &t, &tan3, &t_out),
            keys(mode, &r, &tan4, &tan4),
            keys(mode, &sc, &tan3, &tan3),
        )
        .unwrap();
        for (time, segment) in [(0.5f32, 0), (1.5, 1), (2.5, 2)] {
            // (joint, component) pairs expected NaN.
            let reads_key_1 = match mode {
                Step => segment == 1,
                _ => segment < 2,
            };
            let mut want: Vec<(usize, usize)> = Vec::new();
            if reads_key_1 {
                want.push((0, 9));
                if mode == CubicSpline && segment == 1 {
                    want.push((0, 1));
                }
                want.push((1, 0));
                if mode == Step {
                    want.push((2, 3));
                } else {
                    want.extend([(2, 3), (2, 4), (2, 5), (2, 6)]);
                }
            }
            want.sort();
            for k in every_backend_and_mode() {
                for rot in ROTATIONS {
                    let out = sample(k, clip, time, Wrap::Clamp, rot);
                    let got: Vec<(usize, usize)> = (0..J)
                        .flat_map(|j| (0..10).map(move |c| (j, c)))
                        .filter(|&(j, c)| out.row(j)[c].is_nan())
                        .collect();
                    assert_eq!(got, want, "{k:?} {mode:?} {rot:?} t={time}");
                }
            }
        }
    }
}

#[test]
fn looping_wraps_the_time() {
    let (times, v) = two_key_clip();
    let clip = linear_clip(&times, &v);
    for k in every_backend_and_mode() {
        for (t, same_as) in [
            (3.5f32, 1.5f32),
            (-0.5, 1.5),
            (3.0, 1.0),
            (5.0, 1.0),
            (2.25, 2.25),
            (-100.0, 2.0),
            (1.0e6 + 1.0, 1.0),
            (1.0e6, 2.0),
        ] {
            let a = sample(k, clip, t, Wrap::Loop, LinearRotation::Slerp);
            let b = sample(k, clip, same_as, Wrap::Clamp, LinearRotation::Slerp);
            assert_bit_identical(&a, &b, &format!("{k:?} t={t}"));
        }
    }
}

/// The documented wrap `start + (t − start) mod (end − start)` in f64, with `libm::floor`:
/// the job's own floor (a conversion to `i64` where that is exact) must give the same time
/// for times at, beside and between whole periods, negative, tiny and beyond 2⁵² periods.
#[test]
fn looping_wraps_as_the_formula_with_libm_floor() {
    let (times, v) = two_key_clip();
    let clip = linear_clip(&times, &v);
    let (first, last) = (f64::from(times[0]), f64::from(times[1]));
    let wrapped = |t: f32| {
        let (d, u) = (last - first, f64::from(t) - first);
        let w = (first + (u - d * libm::floor(u / d))) as f32;
        if f64::from(w) >= last || f64::from(w) < first { first as f32 } else { w }
    };
    let mut rng = Rng(4242);
    let mut ts: Vec<f32> = vec![
        -0.0,
        0.0,
        1.0,
        3.0,
        -1.0,
        -3.0,
        0.999_999_9,
        1.000_000_1,
        -1.0e-30,
        1.0e-30,
        2.999_999_8,
        -2.999_999_8,
        1.0e15,
        -1.0e15,
        9.0e15,
        -9.0e15,
        1.0e20,
        -1.0e20,
        3.4e38,
        -3.4e38,
    ];
    for k in -40i32..40 {
        let p = 1.0 + 2.0 * k as f32;
        ts.extend([p, p.next_up(), p.next_down(), p + 0.5]);
    }
    ts.extend((0..200).map(|_| rng.uniform(-1.0e7, 1.0e7) as f32));
    let k = Kernels::with_backend(Backend::Scalar).unwrap();
    for t in ts {
        let a = sample(k, clip, t, Wrap::Loop, LinearRotation::Slerp);
        let b = sample(k, clip, wrapped(t), Wrap::Clamp, LinearRotation::Slerp);
        assert_bit_identical(&a, &b, &format!("t={t}"));
    }
}

#[test]
fn a_one_key_clip_gives_its_key_at_every_time() {
    let times = [0.5f32];
    let mut rng = Rng(77);
    let d = random_data(&mut rng, 5, 1, [Choice::Mixed; 3]);
    let d = Data { times: times.to_vec(), ..d };
    for k in every_backend_and_mode() {
        for t in [-1.0f32, 0.5, 7.0] {
            for wrap in [Wrap::Clamp, Wrap::Loop] {
                let got = sample(k, d.clip(), t, wrap, LinearRotation::Slerp);
                for j in 0..5 {
                    let r = got.row(j);
                    for (i, kind) in ChannelKind::ALL.into_iter().enumerate() {
                        for c in 0..kind.components() {
                            let want = d.values[i][c * 5 + j];
                            let g = r[kind.first_component() + c];
                            if d.modes[i][j] == CubicSpline && kind == Rotation {
                                let n = (0..4)
                                    .map(|c| d.values[i][c * 5 + j].powi(2))
                                    .sum::<f32>()
                                    .sqrt();
                                assert!((g - want / n).abs() < 1e-6);
                            } else {
                                assert_eq!(g, want, "{k:?} joint {j} {kind:?}");
                            }
                        }
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Against the oracle.

fn check_data(d: &Data, times: &[f64]) -> Result<(), TestCaseError> {
    for rot in ROTATIONS {
        for &t in times {
            let want = d.reference(f64::from(t as f32), rot);
            for k in every_backend_and_mode() {
                let got = sample(k, d.clip(), t as f32, Wrap::Clamp, rot);
                let mut e = Errors::new(d.magnitude());
                e.add(&got, &want);
                prop_assert!(
                    e.vec <= vec_bound(d.cubic()) && e.rot <= rot_bound(rot),
                    "{k:?} {rot:?} t={t}: {e:?}"
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn every_backend_matches_the_oracle(
        seed in any::<u64>(),
        joints in 0usize..40,
        keys in 1usize..6,
        choice in prop::array::uniform3(0usize..4),
        times in prop::collection::vec(-0.5f64..3.0, 1..5),
    ) {
        let mut rng = Rng(seed);
        let choice = choice.map(|c| if c == 3 { Choice::Mixed } else { Choice::All(MODES[c]) });
        let d = random_data(&mut rng, joints, keys, choice);
        check_data(&d, &times)?;
        // Exactly at every key time, too.
        let at_keys: Vec<f64> = d.times.iter().map(|t| f64::from(*t)).collect();
        check_data(&d, &at_keys)?;
    }
}

/// 10⁶ joint samples per backend and mode and per formula: 1 000 joints × 1 000 times, for
/// a LINEAR clip, a CUBICSPLINE clip and a mixed one.
#[test]
fn accuracy_over_a_million_samples() {
    let mut rng = Rng(2024);
    let cases = [
        ("linear", [Choice::All(Linear); 3]),
        ("cubic", [Choice::All(CubicSpline); 3]),
        ("mixed", [Choice::Mixed; 3]),
    ];
    for (name, choice) in cases {
        let d = random_data(&mut rng, 1000, 9, choice);
        let (first, last) = (f64::from(d.times[0]), f64::from(*d.times.last().unwrap()));
        let times: Vec<f32> = (0..common::samples(1_000_000) / 1000)
            .map(|_| rng.uniform(first, last) as f32)
            .collect();
        let rots: &[LinearRotation] =
            if name == "cubic" { &[LinearRotation::Slerp] } else { &ROTATIONS };
        for &rot in rots {
            let mut errs = vec![Errors::new(d.magnitude()); every_backend_and_mode().len()];
            let tracks = d.tracks();
            for &t in &times {
                let want = reference_pose(&tracks, f64::from(t), rot);
                for (e, k) in errs.iter_mut().zip(every_backend_and_mode()) {
                    e.add(&sample(k, d.clip(), t, Wrap::Clamp, rot), &want);
                }
            }
            for (e, k) in errs.iter().zip(every_backend_and_mode()) {
                eprintln!(
                    "sampling {name} {rot:?} {:?} {:?}: translation/scale {:.2e}, rotation {:.2e}",
                    k.backend(),
                    k.precision(),
                    e.vec,
                    e.rot
                );
                assert!(e.vec <= vec_bound(d.cubic()), "{name} {rot:?} {k:?}: {e:?}");
                assert!(e.rot <= rot_bound(rot), "{name} {rot:?} {k:?}: {e:?}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Bit identity and the crowd.

#[test]
fn backends_are_bit_identical_for_every_joint_count() {
    let mut rng = Rng(31);
    for joints in LENGTHS {
        for choice in [[Choice::All(Linear); 3], [Choice::All(CubicSpline); 3], [Choice::Mixed; 3]]
        {
            let d = random_data(&mut rng, joints, 4, choice);
            let t = rng.uniform(f64::from(d.times[0]) - 0.1, f64::from(d.times[3]) + 0.1) as f32;
            for rot in ROTATIONS {
                let want = sample(scalar(), d.clip(), t, Wrap::Clamp, rot);
                for k in every_backend() {
                    let got = sample(k, d.clip(), t, Wrap::Clamp, rot);
                    assert_bit_identical(
                        &got,
                        &want,
                        &format!("{k:?} {rot:?} joints={joints} {choice:?}"),
                    );
                }
            }
        }
    }
}

fn sample_crowd(
    k: Kernels,
    clip: Clip<'_>,
    times: &[f32],
    wrap: Wrap,
    rot: LinearRotation,
) -> Soa<10> {
    let mut out = Soa::<10>::nans(clip.joints() * times.len());
    let mut job = CrowdSamplingJob::new(clip, times, trs_mut(&mut out));
    job.wrap = wrap;
    job.rotation = rot;
    job.run_with(k).unwrap();
    out
}

#[test]
fn the_crowd_is_joint_major_and_matches_single_sampling_bit_for_bit() {
    let mut rng = Rng(8);
    for (joints, chars) in
        [(0usize, 3usize), (3, 0), (1, 1), (5, 17), (16, 16), (33, 15), (20, 33), (64, 40)]
    {
        let d = random_data(
            &mut rng,
            joints,
            5,
            [Choice::All(Linear), Choice::Mixed, Choice::All(CubicSpline)],
        );
        let times: Vec<f32> = (0..chars).map(|_| rng.uniform(-0.2, 2.5) as f32).collect();
        for wrap in [Wrap::Clamp, Wrap::Loop] {
            for rot in ROTATIONS {
                for k in every_backend_and_mode() {
                    let crowd = sample_crowd(k, d.clip(), &times, wrap, rot);
                    for (c, t) in times.iter().enumerate() {
                        let one = sample(k, d.clip(), *t, wrap, rot);
                        for j in 0..joints {
                            let (a, b) = (crowd.row(j * chars + c), one.row(j));
                            assert_eq!(
                                a.map(f32::to_bits),
                                b.map(f32::to_bits),
                                "{k:?} {rot:?} joint {j} character {c}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn crowd_backends_are_bit_identical() {
    let mut rng = Rng(12);
    for chars in [0usize, 1, 4, 15, 16, 17, 31, 49] {
        let joints = (rng.next_u64() % 40) as usize;
        let d = random_data(&mut rng, joints, 6, [Choice::Mixed; 3]);
        let times: Vec<f32> = (0..chars).map(|_| rng.uniform(-0.2, 3.0) as f32).collect();
        let want = sample_crowd(scalar(), d.clip(), &times, Wrap::Clamp, LinearRotation::Slerp);
        for k in every_backend() {
            let got = sample_crowd(k, d.clip(), &times, Wrap::Clamp, LinearRotation::Slerp);
            assert_bit_identical(&got, &want, &format!("{k:?} chars={chars}"));
        }
    }
}

/// `rows` rows of `joints` floats, each followed by `stride − joints` NaNs.
fn padded(rows: &[f32], joints: usize, stride: usize) -> Vec<f32> {
    rows.chunks(joints.max(1))
        .flat_map(|r| r.iter().copied().chain(core::iter::repeat_n(f32::NAN, stride - joints)))
        .collect()
}

#[test]
fn a_strided_clip_samples_bit_for_bit_as_the_packed_one_and_never_reads_its_padding() {
    let mut rng = Rng(44);
    for joints in [1usize, 7, 16, 33] {
        for choice in [[Choice::All(Linear); 3], [Choice::All(CubicSpline); 3], [Choice::Mixed; 3]]
        {
            let d = random_data(&mut rng, joints, 4, choice);
            for stride in [joints + 1, joints + 16, 2 * joints + 5] {
                let pad = |v: &[Vec<f32>; 3]| v.each_ref().map(|x| padded(x, joints, stride));
                let (values, ins, outs) = (pad(&d.values), pad(&d.ins), pad(&d.outs));
                let keys = |i: usize| ChannelKeys {
                    values: &values[i],
                    in_tangents: &ins[i],
                    out_tangents: &outs[i],
                    ..d.keys(i)
                };
                let clip =
                    Clip::with_stride(joints, stride, &d.times, keys(0), keys(1), keys(2)).unwrap();
                assert_eq!(clip.stride(), stride);
                let times: Vec<f32> = (0..5).map(|_| rng.uniform(-0.2, 2.0) as f32).collect();
                for rot in ROTATIONS {
                    for k in every_backend_and_mode() {
                        let what = format!("{k:?} {rot:?} joints={joints} stride={stride}");
                        let (t, wrap) = (times[0], Wrap::Clamp);
                        let want = sample(k, d.clip(), t, wrap, rot);
                        assert_bit_identical(&sample(k, clip, t, wrap, rot), &want, &what);
                        let want = sample_crowd(k, d.clip(), &times, Wrap::Loop, rot);
                        let got = sample_crowd(k, clip, &times, Wrap::Loop, rot);
                        assert_bit_identical(&got, &want, &what);
                    }
                }
            }
        }
    }
}

#[test]
fn owned_clips_pad_rows_that_would_be_a_multiple_of_1_kib_apart_and_align_them() {
    for (joints, stride) in [
        (0usize, 0usize),
        (1, 16),
        (64, 64),
        (240, 240),
        (250, 272),
        (256, 272),
        (512, 528),
        (1024, 1040),
        (1000, 1008),
    ] {
        let pose = Soa::<10>::nans(joints);
        let clip = ClipBuf::from_poses(&[0.0, 1.0], &[trs(&pose), trs(&pose)], Linear).unwrap();
        let v = clip.view();
        assert_eq!((v.joints(), v.stride()), (joints, stride), "{joints} joints");
        for kind in ChannelKind::ALL {
            let values = v.channel(kind).values;
            assert_eq!(values.len(), 2 * kind.components() * stride);
            assert_eq!(values.as_ptr() as usize % 64, 0, "{joints} joints {kind:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The builder.

/// Random tracks for some of `joints` joints, each with its own key times (drawn partly from
/// a shared pool, so that some coincide) and mode (`modes` restricts them).
fn random_tracks(rng: &mut Rng, joints: usize, modes: &[Interpolation]) -> Vec<(usize, RefTrack)> {
    let pool: Vec<f32> = random_times(rng, 12);
    let mut tracks = Vec::new();
    for j in 0..joints {
        for kind in ChannelKind::ALL {
            if rng.next_u64().is_multiple_of(4) {
                continue; // no track: the rest pose
            }
            let mode = modes[(rng.next_u64() % modes.len() as u64) as usize];
            let mut times: Vec<f32> = (0..1 + rng.next_u64() % 6)
                .map(|_| {
                    if rng.next_u64().is_multiple_of(2) {
                        pool[(rng.next_u64() % pool.len() as u64) as usize]
                    } else {
                        rng.uniform(0.0, 4.0) as f32
                    }
                })
                .collect();
            times.sort_by(f32::total_cmp);
            times.dedup();
            let mut values = Vec::new();
            let mut prev = None;
            for _ in &times {
                let v = random_value(rng, kind, mode, prev);
                prev = Some(v);
                let parts = if mode == CubicSpline {
                    vec![random_tangent(rng, kind), v, random_tangent(rng, kind)]
                } else {
                    vec![v]
                };
                for p in parts {
                    values.extend(p[..kind.components()].iter().map(|x| *x as f32));
                }
            }
            tracks.push((j, RefTrack { kind, interpolation: mode, times, values }));
        }
    }
    tracks
}

fn random_rest(rng: &mut Rng, joints: usize) -> Soa<10> {
    let rows: Vec<[f32; 10]> = (0..joints)
        .map(|_| {
            let q = rng.unit_quat();
            let t = [0; 3].map(|_| rng.uniform(-1.0, 1.0) as f32);
            let s = [0; 3].map(|_| rng.uniform(0.5, 1.5) as f32);
            [t[0], t[1], t[2], q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32, s[0], s[1], s[2]]
        })
        .collect();
    Soa::from_rows(&rows)
}

/// Builds a clip from tracks tagged with their joints.
fn build(rest: &Soa<10>, tracks: &[(usize, RefTrack)]) -> Result<ClipBuf, Error> {
    let mut b = ClipBuilder::new(trs(rest));
    for (joint, t) in tracks {
        b.track(Track {
            joint: *joint,
            kind: t.kind,
            interpolation: t.interpolation,
            times: &t.times,
            values: &t.values,
        });
    }
    b.build()
}

/// The pose the original tracks give at `t` (the rest pose where a joint has no track).
fn evaluate_tracks(rest: &Soa<10>, tracks: &[(usize, RefTrack)], t: f64) -> Vec<[f64; 10]> {
    let mut pose: Vec<[f64; 10]> = (0..rest.len()).map(|j| rest.row(j).map(f64::from)).collect();
    for (j, tr) in tracks {
        let v = tr.eval(t, LinearRotation::Slerp);
        let first = tr.kind.first_component();
        let n = tr.kind.components();
        pose[*j][first..first + n].copy_from_slice(&v[..n]);
    }
    pose
}

/// Sampling a built clip against the original tracks: the inserted keys are rounded to f32
/// once, then sampled, so twice the sampling bound.
fn built_vec_bound(tracks: &[(usize, RefTrack)]) -> f64 {
    2.0 * vec_bound(
        tracks.iter().any(|(_, t)| t.kind != Rotation && t.interpolation == CubicSpline),
    )
}

fn check_builder(
    rest: &Soa<10>,
    tracks: &[(usize, RefTrack)],
    rng: &mut Rng,
    what: &str,
) -> Errors {
    let clip = build(rest, tracks).unwrap();
    let view = clip.view();
    assert_eq!(view.joints(), rest.len());
    // Every track key time is a clip key time.
    for (_, t) in tracks {
        for x in &t.times {
            assert!(view.times().contains(x));
        }
    }
    let (lo, hi) = (f64::from(view.start()) - 0.3, f64::from(view.end()) + 0.3);
    let mut times: Vec<f32> = (0..40).map(|_| rng.uniform(lo, hi) as f32).collect();
    times.extend(tracks.iter().flat_map(|(_, t)| t.times.iter().copied()).take(40));
    let magnitude = tracks
        .iter()
        .filter(|(_, t)| t.kind != Rotation)
        .flat_map(|(_, t)| t.values.iter())
        .chain(rest.c[0].iter().chain(&rest.c[1]).chain(&rest.c[2]))
        .fold(0.0f64, |m, x| m.max(f64::from(x.abs())));
    let mut errs = Errors::new(magnitude);
    for t in times {
        let want = evaluate_tracks(rest, tracks, f64::from(t));
        for k in every_backend_and_mode() {
            let got = sample(k, view, t, Wrap::Clamp, LinearRotation::Slerp);
            let mut e = Errors::new(magnitude);
            e.add(&got, &want);
            assert!(e.vec <= built_vec_bound(tracks) && e.rot <= 2e-6, "{what} {k:?} t={t}: {e:?}");
            errs.vec = errs.vec.max(e.vec);
            errs.rot = errs.rot.max(e.rot);
        }
    }
    errs
}

#[test]
fn the_builder_reproduces_the_tracks_exactly() {
    let mut rng = Rng(99);
    let mut worst = Errors::new(1.0);
    for (what, modes) in [
        ("step", &[Step][..]),
        ("linear", &[Linear][..]),
        ("cubic", &[CubicSpline][..]),
        ("mixed", &[Step, Linear, CubicSpline][..]),
        ("step+linear", &[Step, Linear][..]),
        ("linear+cubic", &[Linear, CubicSpline][..]),
    ] {
        for joints in [1usize, 3, 17, 40] {
            let rest = random_rest(&mut rng, joints);
            let tracks = random_tracks(&mut rng, joints, modes);
            let e = check_builder(&rest, &tracks, &mut rng, what);
            worst.vec = worst.vec.max(e.vec);
            worst.rot = worst.rot.max(e.rot);
        }
    }
    eprintln!("builder exactness: translation/scale {:.2e}, rotation {:.2e}", worst.vec, worst.rot);
}

#[test]
fn the_builder_picks_one_mode_per_kind_when_tracks_agree() {
    let rest = random_rest(&mut Rng(1), 3);
    let lin = RefTrack {
        kind: Translation,
        interpolation: Linear,
        times: vec![0.0, 1.0],
        values: vec![0.0; 6],
    };
    let step =
        RefTrack { kind: Translation, interpolation: Step, times: vec![0.5], values: vec![1.0; 3] };
    let clip = build(&rest, &[(0, lin.clone()), (2, lin.clone())]).unwrap();
    let v = clip.view();
    assert_eq!(v.channel(Translation).interpolation, Interpolations::All(Linear));
    // Kinds without tracks are STEP: the rest pose, copied.
    assert_eq!(v.channel(Rotation).interpolation, Interpolations::All(Step));
    assert!(v.channel(Translation).in_tangents.is_empty());
    let clip = build(&rest, &[(0, lin), (1, step)]).unwrap();
    assert_eq!(
        clip.view().channel(Translation).interpolation,
        Interpolations::PerJoint(&[Linear, Step, Step])
    );
    assert_eq!(clip.view().times(), &[0.0, 0.5, 1.0]);
    // No tracks: one key at 0 holding the rest pose.
    let clip = build(&rest, &[]).unwrap();
    assert_eq!(clip.view().times(), &[0.0]);
    for k in every_backend() {
        let got = sample(k, clip.view(), 3.0, Wrap::Clamp, LinearRotation::Slerp);
        assert_bit_identical(&got, &rest, &format!("{k:?}"));
    }
}

#[test]
fn from_poses_matches_the_builder() {
    let mut rng = Rng(5);
    let poses: Vec<Soa<10>> = (0..4).map(|_| random_rest(&mut rng, 9)).collect();
    let views: Vec<Trs<'_>> = poses.iter().map(trs).collect();
    let times = [0.0f32, 0.25, 0.5, 1.0];
    for mode in [Step, Linear] {
        let clip = ClipBuf::from_poses(&times, &views, mode).unwrap();
        let mut tracks = Vec::new();
        for j in 0..9 {
            for kind in ChannelKind::ALL {
                let first = kind.first_component();
                let values = poses
                    .iter()
                    .flat_map(|p| (0..kind.components()).map(move |c| p.c[first + c][j]))
                    .collect();
                tracks.push((
                    j,
                    RefTrack { kind, interpolation: mode, times: times.to_vec(), values },
                ));
            }
        }
        let built = build(&poses[0], &tracks).unwrap();
        assert_eq!(clip, built);
    }
    assert!(matches!(
        ClipBuf::from_poses(&times, &views, CubicSpline),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        ClipBuf::from_poses(&times[..3], &views, Linear),
        Err(Error::InvalidArgument { .. })
    ));
}

/// Builds a clip from every channel of every animation of a real glTF file and checks it
/// against the channels evaluated directly, at times before, inside and after the keys.
fn check_gltf(bytes: &[u8], name: &str) {
    let ch = gltf_skin::load_glb(bytes).unwrap();
    let sk = &ch.skeleton;
    let rows: Vec<[f32; 10]> = (0..sk.len())
        .map(|j| {
            let (t, r, s) = (sk.translations[j], sk.rotations[j], sk.scales[j]);
            [t[0], t[1], t[2], r[0], r[1], r[2], r[3], s[0], s[1], s[2]]
        })
        .collect();
    let rest = Soa::from_rows(&rows);
    let mut rng = Rng(4);
    assert!(!ch.animations.is_empty());
    for (a, anim) in ch.animations.iter().enumerate() {
        let tracks: Vec<(usize, RefTrack)> = anim
            .channels
            .iter()
            .map(|c| {
                let kind = match c.path {
                    Path::Translation => Translation,
                    Path::Rotation => Rotation,
                    Path::Scale => Scale,
                };
                let interpolation = match c.interpolation {
                    gltf_skin::Interpolation::Step => Step,
                    gltf_skin::Interpolation::Linear => Linear,
                    gltf_skin::Interpolation::CubicSpline => CubicSpline,
                };
                (
                    usize::from(c.node),
                    RefTrack {
                        kind,
                        interpolation,
                        times: c.times.clone(),
                        values: c.values.clone(),
                    },
                )
            })
            .collect();
        let e = check_builder(&rest, &tracks, &mut rng, &format!("{name} animation {a}"));
        let (start, end) = anim.time_range().unwrap();
        eprintln!(
            "{name} animation {a} ({} channels, {start}..{end} s): translation/scale {:.2e}, rotation {:.2e}",
            tracks.len(),
            e.vec,
            e.rot
        );
    }
}

#[test]
fn real_characters_cesium_man_and_fox() {
    check_gltf(include_bytes!("../assets/data/CesiumMan.glb"), "CesiumMan");
    check_gltf(include_bytes!("../assets/data/Fox.glb"), "Fox");
}

// ---------------------------------------------------------------------------------------------
// Validation: one test per failure condition.

fn lin(values: &[f32]) -> ChannelKeys<'_> {
    ChannelKeys::new(Linear, values)
}

#[test]
fn clip_rejects_empty_times() {
    assert!(matches!(
        Clip::new(0, &[], lin(&[]), lin(&[]), lin(&[])),
        Err(Error::InvalidArgument { .. })
    ));
}

#[test]
fn clip_rejects_nan_and_infinite_times() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let e = Clip::new(0, &[0.0, bad], lin(&[]), lin(&[]), lin(&[])).unwrap_err();
        assert!(matches!(e, Error::InvalidArgument { what } if what.contains("finite")), "{e}");
    }
}

#[test]
fn clip_rejects_times_not_strictly_increasing() {
    for times in [[0.0f32, 1.0, 1.0], [0.0, 2.0, 1.0]] {
        let e = Clip::new(0, &times, lin(&[]), lin(&[]), lin(&[])).unwrap_err();
        assert!(matches!(e, Error::InvalidArgument { what } if what.contains("increasing")), "{e}");
    }
}

#[test]
fn clip_rejects_overflowing_sizes() {
    let e = Clip::new(usize::MAX / 2, &[0.0, 1.0], lin(&[]), lin(&[]), lin(&[])).unwrap_err();
    assert!(matches!(e, Error::InvalidArgument { what } if what.contains("overflow")), "{e}");
}

#[test]
fn clip_rejects_a_stride_below_the_joint_count() {
    let t = [0.0f32; 12];
    let e = Clip::with_stride(2, 1, &[0.0, 1.0], lin(&t[..6]), lin(&t[..8]), lin(&t[..6]));
    let e = e.unwrap_err();
    assert!(matches!(e, Error::InvalidArgument { what } if what.contains("stride")), "{e}");
    // Values for stride 3 where 4 were declared.
    let e = Clip::with_stride(2, 4, &[0.0], lin(&t[..9]), lin(&t), lin(&t[..12])).unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "translation values", expected: 12, found: 9 });
}

#[test]
fn clip_rejects_value_counts() {
    let t = [0.0f32; 6];
    let r = [0.0f32; 8];
    let e = Clip::new(1, &[0.0, 1.0], lin(&t), lin(&r[..7]), lin(&t)).unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "rotation values", expected: 8, found: 7 });
    let e = Clip::new(1, &[0.0, 1.0], lin(&t[..5]), lin(&r), lin(&t)).unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "translation values", expected: 6, found: 5 });
}

#[test]
fn clip_rejects_tangent_counts() {
    let t = [0.0f32; 6];
    let cubic = ChannelKeys {
        interpolation: Interpolations::All(CubicSpline),
        values: &t,
        in_tangents: &t,
        out_tangents: &t[..3],
    };
    let e = Clip::new(1, &[0.0, 1.0], lin(&t), lin(&[0.0; 8]), cubic).unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "scale out-tangents", expected: 6, found: 3 });
    // Tangents given where no joint is cubic.
    let stray = ChannelKeys { in_tangents: &t, ..lin(&t) };
    let e = Clip::new(1, &[0.0, 1.0], stray, lin(&[0.0; 8]), lin(&t)).unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "translation in-tangents", expected: 0, found: 6 });
}

#[test]
fn clip_rejects_per_joint_mode_counts() {
    let t = [0.0f32; 12];
    let per = ChannelKeys { interpolation: Interpolations::PerJoint(&[Step]), ..lin(&t) };
    let e = Clip::new(2, &[0.0, 1.0], per, lin(&[0.0; 16]), lin(&t)).unwrap_err();
    assert_eq!(
        e,
        Error::LengthMismatch { what: "translation interpolation", expected: 2, found: 1 }
    );
}

fn small_clip() -> Data {
    random_data(&mut Rng(3), 4, 3, [Choice::Mixed; 3])
}

#[test]
fn sampling_rejects_a_wrong_output_length_and_writes_nothing() {
    let d = small_clip();
    let mut out = Soa::<10>::nans(3);
    let e = SamplingJob::new(d.clip(), 0.5, trs_mut(&mut out)).run().unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "output", expected: 4, found: 3 });
    assert!(out.c.iter().flatten().all(|x| x.is_nan()));
}

#[test]
fn sampling_rejects_a_nan_time() {
    let d = small_clip();
    let mut out = Soa::<10>::nans(4);
    let e = SamplingJob::new(d.clip(), f32::NAN, trs_mut(&mut out)).run().unwrap_err();
    assert!(matches!(e, Error::InvalidArgument { what } if what.contains("NaN")));
    assert!(out.c.iter().flatten().all(|x| x.is_nan()));
}

#[test]
fn sampling_rejects_an_infinite_looping_time_but_clamps_one() {
    let d = small_clip();
    let mut out = Soa::<10>::nans(4);
    let mut job = SamplingJob::new(d.clip(), f32::INFINITY, trs_mut(&mut out));
    job.wrap = Wrap::Loop;
    assert!(matches!(job.run(), Err(Error::InvalidArgument { .. })));
    assert!(out.c.iter().flatten().all(|x| x.is_nan()));
    let end = sample(Kernels::new(), d.clip(), f32::INFINITY, Wrap::Clamp, LinearRotation::Slerp);
    let last = sample(Kernels::new(), d.clip(), d.times[2], Wrap::Clamp, LinearRotation::Slerp);
    assert_bit_identical(&end, &last, "+inf clamps to the last key");
}

#[test]
fn crowd_rejects_a_wrong_output_length() {
    let d = small_clip();
    let mut out = Soa::<10>::nans(4 * 3 - 1);
    let e = CrowdSamplingJob::new(d.clip(), &[0.0, 0.1, 0.2], trs_mut(&mut out)).run().unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "output", expected: 12, found: 11 });
    assert!(out.c.iter().flatten().all(|x| x.is_nan()));
}

#[test]
fn crowd_rejects_a_nan_time_and_an_infinite_looping_one() {
    let d = small_clip();
    let mut out = Soa::<10>::nans(12);
    let e = CrowdSamplingJob::new(d.clip(), &[0.0, f32::NAN, 0.2], trs_mut(&mut out))
        .run()
        .unwrap_err();
    assert!(matches!(e, Error::InvalidArgument { .. }));
    let mut job =
        CrowdSamplingJob::new(d.clip(), &[0.0, 0.1, f32::NEG_INFINITY], trs_mut(&mut out));
    job.wrap = Wrap::Loop;
    assert!(matches!(job.run(), Err(Error::InvalidArgument { .. })));
    assert!(out.c.iter().flatten().all(|x| x.is_nan()));
}

fn one_track(
    joint: usize,
    interpolation: Interpolation,
    times: Vec<f32>,
    values: Vec<f32>,
) -> Result<ClipBuf, Error> {
    let rest = random_rest(&mut Rng(1), 2);
    build(&rest, &[(joint, RefTrack { kind: Translation, interpolation, times, values })])
}

fn track_error(r: Result<ClipBuf, Error>) -> (usize, &'static str) {
    match r {
        Err(Error::InvalidTrack { track, what }) => (track, what),
        other => panic!("expected InvalidTrack, got {other:?}"),
    }
}

#[test]
fn builder_rejects_a_joint_out_of_range() {
    let (track, what) = track_error(one_track(2, Linear, vec![0.0], vec![0.0; 3]));
    assert_eq!(track, 0);
    assert!(what.contains("joint"), "{what}");
}

#[test]
fn builder_rejects_empty_times() {
    let (_, what) = track_error(one_track(0, Linear, vec![], vec![]));
    assert!(what.contains("no key"), "{what}");
}

#[test]
fn builder_rejects_nan_times() {
    let (_, what) = track_error(one_track(0, Linear, vec![0.0, f32::NAN], vec![0.0; 6]));
    assert!(what.contains("finite"), "{what}");
}

#[test]
fn builder_rejects_times_not_increasing() {
    let (_, what) = track_error(one_track(0, Step, vec![1.0, 0.5], vec![0.0; 6]));
    assert!(what.contains("increasing"), "{what}");
}

#[test]
fn builder_rejects_value_counts() {
    let (_, what) = track_error(one_track(0, Linear, vec![0.0, 1.0], vec![0.0; 5]));
    assert!(what.contains("value count"), "{what}");
    // CUBICSPLINE needs in-tangent, value and out-tangent per key.
    let (_, what) = track_error(one_track(0, CubicSpline, vec![0.0, 1.0], vec![0.0; 6]));
    assert!(what.contains("value count"), "{what}");
}

#[test]
fn builder_rejects_a_second_track_for_the_same_joint_and_kind() {
    let rest = random_rest(&mut Rng(1), 2);
    let t = RefTrack {
        kind: Rotation,
        interpolation: Linear,
        times: vec![0.0],
        values: vec![0.0, 0.0, 0.0, 1.0],
    };
    let s = RefTrack { kind: Scale, interpolation: Linear, times: vec![0.0], values: vec![1.0; 3] };
    let r = build(&rest, &[(1, t.clone()), (1, s), (0, t.clone()), (1, t)]);
    assert_eq!(track_error(r).0, 3);
}
