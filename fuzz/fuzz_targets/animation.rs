//! Arbitrary clips, times, poses and weights through `Clip::with_stride`, `SamplingJob`,
//! `CrowdSamplingJob`, `BlendingJob` and `SampledBlendingJob`, on every backend and mode.
//!
//! - Clips: key times that are sometimes hostile (NaN, ±∞, repeats, decreasing), every
//!   channel STEP, LINEAR, CUBICSPLINE or mixed per joint, row strides past the joint count
//!   with the padding full of NaN, and sometimes a value array one short. `with_stride`
//!   accepts exactly the valid ones.
//! - Sampling (hostile or bounded keys, hostile times, both wraps, every rotation formula):
//!   a NaN time (or an infinite looping one) and a wrong output length are errors that write
//!   nothing; otherwise every element is written, the deterministic mode is bit-identical to
//!   the scalar backend, the strided clip gives the packed clip's bits (its padding is never
//!   read), NaN in the other joints' keys does not reach a joint, finite translation and
//!   scale keys come back exactly at their key times, each character of a crowd gets the
//!   bits the single job gives it, and sampling and blending in one pass gives the bits of
//!   the two jobs one after the other.
//! - Blending (hostile or bounded poses, weights, joint weights, additive layers and
//!   threshold): invalid weights and thresholds are errors that write nothing; otherwise
//!   every element is written, the deterministic mode is bit-identical to the scalar
//!   backend, a joint depends only on its own inputs, and a joint whose layer weights are all
//!   zero gets the rest pose (no additive layers).
#![no_main]

use arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use quatlanes::skeleton::{
    BlendLayer, BlendingJob, ChannelKeys, ChannelKind, Clip, ClipLayer, CrowdSamplingJob,
    Interpolation, Interpolations, LinearRotation, SampledBlendingJob, SamplingJob, Wrap,
};
use quatlanes::{Error, Kernels, Mode, Trs, TrsMut};
use quatlanes_fuzz::*;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let _ = run(&mut u);
});

const MAX_JOINTS: usize = 24;
const MODES: [Interpolation; 3] =
    [Interpolation::Step, Interpolation::Linear, Interpolation::CubicSpline];
const ROTATIONS: [LinearRotation; 3] =
    [LinearRotation::Slerp, LinearRotation::SlerpFast, LinearRotation::Nlerp];

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let d = clip_data(u)?;
    let handles = all_handles();
    let packed = d.clip(d.joints);
    let strided = d.clip(d.stride);
    let want_valid = d.valid();
    assert_eq!(
        strided.is_ok(),
        want_valid,
        "Clip::with_stride gave {:?} for times {:?} (short values: {})",
        strided.as_ref().err(),
        d.times,
        d.short
    );
    assert_eq!(packed.is_ok(), want_valid, "Clip::new gave {:?}", packed.as_ref().err());
    if let (Ok(packed), Ok(strided)) = (packed, strided) {
        sampling(u, &d, packed, strided, &handles)?;
    }
    blending(u, d.joints, &handles)
}

// ---------------------------------------------------------------------------------------------
// Clips.

/// A clip's data: `values[i]` (and the tangents) in rows `stride` floats apart.
struct ClipData {
    joints: usize,
    stride: usize,
    times: Vec<f32>,
    /// Per kind: one mode per joint (`modes[i]`), or `modes[i][0]` for every joint.
    per_joint: [bool; 3],
    modes: [Vec<Interpolation>; 3],
    values: [Vec<f32>; 3],
    ins: [Vec<f32>; 3],
    outs: [Vec<f32>; 3],
    /// Finite translation and scale values and tangents.
    finite: bool,
    /// The clip's rotation values are to be one float short (an invalid clip).
    short: bool,
}

fn clip_data(u: &mut Unstructured<'_>) -> Result<ClipData> {
    let joints = u.int_in_range(0..=MAX_JOINTS)?;
    let stride = joints + usize::from(u.int_in_range(0u8..=17)?);
    let keys = u.int_in_range(1..=6usize)?;
    let hostile_times = u.arbitrary::<u8>()? % 8 == 0;
    let mut times = Vec::with_capacity(keys);
    let mut t = in_range(u, -2.0, 2.0)?;
    for _ in 0..keys {
        times.push(if hostile_times { hostile_f32(u)? } else { t as f32 });
        t += in_range(u, 0.01, 1.0)?;
    }
    let bounded = u.arbitrary::<bool>()?;
    let mut d = ClipData {
        joints,
        stride,
        times,
        per_joint: [false; 3],
        modes: Default::default(),
        values: Default::default(),
        ins: Default::default(),
        outs: Default::default(),
        finite: true,
        short: false,
    };
    for (i, kind) in ChannelKind::ALL.into_iter().enumerate() {
        let comps = kind.components();
        let tag = u.int_in_range(0u8..=3)?;
        d.per_joint[i] = tag == 3;
        d.modes[i] = (0..joints.max(1))
            .map(|_| Ok(MODES[usize::from(if tag == 3 { u.int_in_range(0u8..=2)? } else { tag })]))
            .collect::<Result<_>>()?;
        let used = if d.per_joint[i] { &d.modes[i][..joints] } else { &d.modes[i][..1] };
        let cubic = used.contains(&Interpolation::CubicSpline);
        let rows = keys * comps;
        d.values[i] = vec![f32::NAN; rows * stride];
        if cubic {
            d.ins[i] = vec![f32::NAN; rows * stride];
            d.outs[i] = vec![f32::NAN; rows * stride];
        }
        for k in 0..keys {
            for j in 0..joints {
                let v = key_value(u, kind, bounded)?;
                for c in 0..comps {
                    let at = (k * comps + c) * stride + j;
                    d.values[i][at] = v[c];
                    if cubic {
                        d.ins[i][at] = tangent(u, bounded)?;
                        d.outs[i][at] = tangent(u, bounded)?;
                    }
                }
            }
        }
        if kind != ChannelKind::Rotation {
            d.finite &= (0..joints).all(|j| {
                (0..rows).all(|r| {
                    let at = r * stride + j;
                    [&d.values[i], &d.ins[i], &d.outs[i]]
                        .iter()
                        .all(|v| v.get(at).is_none_or(|x| x.is_finite()))
                })
            });
        }
    }
    d.short = u.arbitrary::<u8>()? % 16 == 0 && joints > 0;
    Ok(d)
}

fn key_value(u: &mut Unstructured<'_>, kind: ChannelKind, bounded: bool) -> Result<[f32; 4]> {
    if !bounded {
        return Ok([hostile_f32(u)?, hostile_f32(u)?, hostile_f32(u)?, hostile_f32(u)?]);
    }
    Ok(match kind {
        ChannelKind::Rotation => unit_quat(u)?.map(|c| c as f32),
        _ => [0; 4].map(|_| in_range(u, -2.0, 2.0).unwrap_or(0.0) as f32),
    })
}

fn tangent(u: &mut Unstructured<'_>, bounded: bool) -> Result<f32> {
    if bounded { Ok(in_range(u, -4.0, 4.0)? as f32) } else { hostile_f32(u) }
}

impl ClipData {
    /// What `Clip::with_stride` must accept.
    fn valid(&self) -> bool {
        let increasing = self.times.windows(2).all(|w| w[0] < w[1]);
        self.times.iter().all(|t| t.is_finite()) && increasing && !self.short
    }

    /// The channel keys of kind `i`, borrowing `rows` (values, in- and out-tangents).
    fn keys<'a>(&'a self, i: usize, rows: &'a [Vec<f32>; 3]) -> ChannelKeys<'a> {
        ChannelKeys {
            interpolation: if self.per_joint[i] {
                Interpolations::PerJoint(self.modes[i].get(..self.joints).unwrap_or_default())
            } else {
                Interpolations::All(self.modes[i][0])
            },
            values: &rows[0],
            in_tangents: &rows[1],
            out_tangents: &rows[2],
        }
    }

    /// The clip with rows `stride` floats apart (the data's own stride, or the joint count:
    /// packed), the rotation values one short if the data says so.
    fn clip(&self, stride: usize) -> core::result::Result<OwnedClip<'_>, Error> {
        let mut rows = [0, 1, 2].map(|i| {
            [&self.values[i], &self.ins[i], &self.outs[i]].map(|v| self.repack(v, stride))
        });
        if self.short {
            rows[1][0].pop();
        }
        OwnedClip::new(self, stride, rows)
    }

    /// `v` (rows of the data's stride) with rows `stride` apart.
    fn repack(&self, v: &[f32], stride: usize) -> Vec<f32> {
        if stride == self.stride || self.stride == 0 {
            return v.to_vec();
        }
        v.chunks(self.stride).flat_map(|row| row.iter().take(self.joints)).copied().collect()
    }

    /// This clip with every joint but `keep` holding NaN (values and tangents).
    fn poisoned(&self, keep: usize) -> ClipData {
        let poison = |v: &[f32]| -> Vec<f32> {
            v.iter()
                .enumerate()
                .map(|(at, x)| if at % self.stride.max(1) == keep { *x } else { f32::NAN })
                .collect()
        };
        ClipData {
            joints: self.joints,
            stride: self.stride,
            times: self.times.clone(),
            per_joint: self.per_joint,
            modes: self.modes.clone(),
            values: self.values.each_ref().map(|v| poison(v)),
            ins: self.ins.each_ref().map(|v| poison(v)),
            outs: self.outs.each_ref().map(|v| poison(v)),
            finite: false,
            short: self.short,
        }
    }
}

/// A validated clip and the repacked rows it borrows.
struct OwnedClip<'a> {
    data: &'a ClipData,
    stride: usize,
    rows: [[Vec<f32>; 3]; 3],
}

impl<'a> OwnedClip<'a> {
    fn new(
        data: &'a ClipData,
        stride: usize,
        rows: [[Vec<f32>; 3]; 3],
    ) -> core::result::Result<Self, Error> {
        let c = OwnedClip { data, stride, rows };
        c.view().map(|_| ())?;
        Ok(c)
    }

    fn view(&self) -> core::result::Result<Clip<'_>, Error> {
        let d = self.data;
        let [t, r, s] = [0, 1, 2].map(|i| d.keys(i, &self.rows[i]));
        Clip::with_stride(d.joints, self.stride, &d.times, t, r, s)
    }
}

// ---------------------------------------------------------------------------------------------
// Sampling.

fn sampling(
    u: &mut Unstructured<'_>,
    d: &ClipData,
    packed: OwnedClip<'_>,
    strided: OwnedClip<'_>,
    handles: &[Kernels],
) -> Result<()> {
    let (packed, strided) = (packed.view().expect("valid"), strided.view().expect("valid"));
    let n = d.joints;
    let key = u.int_in_range(0..=d.times.len() - 1)?;
    let time = match u.int_in_range(0u8..=3)? {
        0 => d.times[key],
        1 => hostile_f32(u)?,
        _ => in_range(u, f64::from(d.times[0]) - 0.5, f64::from(d.times[d.times.len() - 1]) + 0.5)?
            as f32,
    };
    let wrap = if u.arbitrary()? { Wrap::Loop } else { Wrap::Clamp };
    let rotation = ROTATIONS[usize::from(u.int_in_range(0u8..=2)?)];
    let bad_time = time.is_nan() || (wrap == Wrap::Loop && !time.is_finite());
    let what = format!("time {time:e} {wrap:?} {rotation:?}, {n} joints, stride {}", d.stride);

    let scalar_pose = sample(scalar(), strided, time, wrap, rotation, n);
    let Ok(scalar_pose) = scalar_pose else {
        assert!(bad_time, "{what}: {scalar_pose:?}");
        return Ok(());
    };
    assert!(!bad_time, "{what}: a bad time was accepted");
    let keep = if n > 0 { u.int_in_range(0..=n - 1)? } else { 0 };
    let poisoned = d.poisoned(keep);
    let poisoned = poisoned.clip(d.stride).expect("valid");
    let poisoned = poisoned.view().expect("valid");
    for k in handles {
        let got = sample(*k, strided, time, wrap, rotation, n).expect("valid");
        if k.precision() == Mode::Deterministic {
            same_bits(&got, &scalar_pose, &format!("{what}: {k:?} against scalar"));
        }
        let p = sample(*k, packed, time, wrap, rotation, n).expect("valid");
        same_bits(&got, &p, &format!("{what}: {k:?} strided against packed"));
        if n > 0 {
            let q = sample(*k, poisoned, time, wrap, rotation, n).expect("valid");
            for c in 0..10 {
                assert_eq!(
                    canonical_bits(q[c][keep]),
                    canonical_bits(got[c][keep]),
                    "{what}: {k:?}: NaN in other joints reached joint {keep} (component {c})"
                );
            }
        }
        // At a key time (clamped, inside the keys), finite translation and scale keys come
        // back exactly; a looping time at the last key wraps to the first.
        if d.finite && time == d.times[key] && wrap == Wrap::Clamp {
            for (kind, first) in [(ChannelKind::Translation, 0), (ChannelKind::Scale, 7)] {
                let i = if first == 0 { 0 } else { 2 };
                for j in 0..n {
                    for c in 0..3 {
                        let want = d.values[i][(key * 3 + c) * d.stride + j];
                        assert!(
                            got[first + c][j] == want,
                            "{what}: {k:?}: {kind:?} {c} of joint {j} at key {key}: {} vs {want}",
                            got[first + c][j]
                        );
                    }
                }
            }
        }
        // A wrong output length writes nothing.
        let mut long = vec![vec![sentinel(); n + 1]; 10];
        let r = SamplingJob::new(strided, time, trs_mut(&mut long)).run_with(*k);
        assert!(matches!(r, Err(Error::LengthMismatch { .. })), "{what}: {r:?}");
        assert!(long.iter().flatten().all(|x| is_sentinel(*x)), "{what}: wrote on error");
    }

    // The clip at a few times blended in one pass: what sampling each and blending gives.
    let layers: Vec<ClipLayer<'_>> = (0..u.int_in_range(0..=3usize)?)
        .map(|_| {
            let t = in_range(
                u,
                f64::from(d.times[0]) - 0.5,
                f64::from(d.times[d.times.len() - 1]) + 0.5,
            )?;
            let w = if u.arbitrary::<u8>()? % 4 == 0 { 0.0 } else { in_range(u, 0.0, 2.0)? };
            Ok(ClipLayer::new(strided, t as f32, w as f32))
        })
        .collect::<Result<_>>()?;
    let rest = pose(u, n)?;
    for k in handles {
        let poses: Vec<Vec<Vec<f32>>> = layers
            .iter()
            .map(|l| sample(*k, packed, l.time, wrap, rotation, n).expect("valid"))
            .collect();
        let staged: Vec<BlendLayer<'_>> =
            poses.iter().zip(&layers).map(|(p, l)| BlendLayer::new(trs(p), l.weight)).collect();
        let mut want = vec![vec![sentinel(); n]; 10];
        BlendingJob::new(&staged, &[], trs(&rest), trs_mut(&mut want)).run_with(*k).expect("valid");
        let mut got = vec![vec![sentinel(); n]; 10];
        let mut job = SampledBlendingJob::new(&layers, trs(&rest), trs_mut(&mut got));
        job.wrap = wrap;
        job.rotation = rotation;
        job.run_with(*k).expect("valid");
        same_bits(&got, &want, &format!("{what}: {k:?}: sampled blending against the stages"));
    }

    // A crowd at its own times: each character what the single job gives it.
    let chars = u.int_in_range(0..=9usize)?;
    let times: Vec<f32> = (0..chars)
        .map(|_| {
            if u.arbitrary::<u8>()? % 16 == 0 {
                hostile_f32(u)
            } else {
                Ok(in_range(
                    u,
                    f64::from(d.times[0]) - 1.0,
                    f64::from(d.times[d.times.len() - 1]) + 1.0,
                )? as f32)
            }
        })
        .collect::<Result<_>>()?;
    let bad = times.iter().any(|t| t.is_nan() || (wrap == Wrap::Loop && !t.is_finite()));
    for k in handles {
        let mut out = vec![vec![sentinel(); n * chars]; 10];
        let mut job = CrowdSamplingJob::new(strided, &times, trs_mut(&mut out));
        job.wrap = wrap;
        job.rotation = rotation;
        let r = job.run_with(*k);
        if bad {
            assert!(matches!(r, Err(Error::InvalidArgument { .. })), "crowd {times:?}: {r:?}");
            assert!(out.iter().flatten().all(|x| is_sentinel(*x)), "crowd wrote on error");
            continue;
        }
        assert_eq!(r, Ok(()), "crowd at {times:?}");
        for (c, t) in times.iter().enumerate() {
            let one = sample(*k, packed, *t, wrap, rotation, n).expect("valid");
            for j in 0..n {
                for s in 0..10 {
                    assert_eq!(
                        canonical_bits(out[s][j * chars + c]),
                        canonical_bits(one[s][j]),
                        "{k:?} {wrap:?} {rotation:?}: crowd character {c} at {t:e}, joint {j}, component {s}"
                    );
                }
            }
        }
    }
    Ok(())
}

fn sample(
    k: Kernels,
    clip: Clip<'_>,
    time: f32,
    wrap: Wrap,
    rotation: LinearRotation,
    n: usize,
) -> core::result::Result<Vec<Vec<f32>>, Error> {
    let mut out = vec![vec![sentinel(); n]; 10];
    let mut job = SamplingJob::new(clip, time, trs_mut(&mut out));
    job.wrap = wrap;
    job.rotation = rotation;
    written(k, job.run_with(k), out)
}

// ---------------------------------------------------------------------------------------------
// Blending.

/// One layer: its pose, weight and optional joint weights.
struct Layer {
    pose: Vec<Vec<f32>>,
    weight: f32,
    joint_weights: Option<Vec<f32>>,
}

fn pose(u: &mut Unstructured<'_>, n: usize) -> Result<Vec<Vec<f32>>> {
    if u.arbitrary()? {
        return (0..10).map(|_| hostile_stream(u, n)).collect();
    }
    let mut p: Vec<Vec<f32>> = (0..10).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        let q = unit_quat(u)?;
        for c in 0..10 {
            let x = match c {
                3..=6 => q[c - 3],
                _ => in_range(u, -2.0, 2.0)?,
            };
            p[c].push(x as f32);
        }
    }
    Ok(p)
}

fn layer(u: &mut Unstructured<'_>, n: usize) -> Result<Layer> {
    let weight = match u.int_in_range(0u8..=7)? {
        0 => 0.0,
        1 => hostile_f32(u)?,
        _ => in_range(u, 0.0, 2.0)? as f32,
    };
    let joint_weights = match u.int_in_range(0u8..=3)? {
        0 => Some(hostile_stream(u, n)?),
        1 => Some((0..n).map(|_| Ok(in_range(u, -0.5, 1.0)? as f32)).collect::<Result<_>>()?),
        _ => None,
    };
    Ok(Layer { pose: pose(u, n)?, weight, joint_weights })
}

fn blend_layers(layers: &[Layer]) -> Vec<BlendLayer<'_>> {
    layers
        .iter()
        .map(|l| BlendLayer {
            pose: trs(&l.pose),
            weight: l.weight,
            joint_weights: l.joint_weights.as_deref(),
        })
        .collect()
}

fn blend(
    k: Kernels,
    layers: &[Layer],
    additive: &[Layer],
    rest: &[Vec<f32>],
    threshold: f32,
) -> core::result::Result<Vec<Vec<f32>>, Error> {
    let n = rest.first().map_or(0, Vec::len);
    let (l, a) = (blend_layers(layers), blend_layers(additive));
    let mut out = vec![vec![sentinel(); n]; 10];
    let mut job = BlendingJob::new(&l, &a, trs(rest), trs_mut(&mut out));
    job.threshold = threshold;
    written(k, job.run_with(k), out)
}

fn blending(u: &mut Unstructured<'_>, n: usize, handles: &[Kernels]) -> Result<()> {
    let layers: Vec<Layer> =
        (0..u.int_in_range(0..=4usize)?).map(|_| layer(u, n)).collect::<Result<_>>()?;
    let additive: Vec<Layer> =
        (0..u.int_in_range(0..=2usize)?).map(|_| layer(u, n)).collect::<Result<_>>()?;
    let rest = pose(u, n)?;
    let threshold = if u.arbitrary::<u8>()? % 8 == 0 { hostile_f32(u)? } else { 0.1 };
    let valid = threshold.is_finite()
        && threshold > 0.0
        && layers.iter().chain(&additive).all(|l| l.weight.is_finite() && l.weight >= 0.0);
    let what = format!(
        "{} layers (weights {:?}), {} additive, threshold {threshold:e}, {n} joints",
        layers.len(),
        layers.iter().map(|l| l.weight).collect::<Vec<_>>(),
        additive.len()
    );
    let want = blend(scalar(), &layers, &additive, &rest, threshold);
    let Ok(want) = want else {
        assert!(!valid, "{what}: {want:?}");
        return Ok(());
    };
    assert!(valid, "{what}: accepted");
    let keep = if n > 0 { u.int_in_range(0..=n - 1)? } else { 0 };
    let poison = |p: &[Vec<f32>]| -> Vec<Vec<f32>> {
        p.iter()
            .map(|c| {
                c.iter().enumerate().map(|(j, x)| if j == keep { *x } else { f32::NAN }).collect()
            })
            .collect()
    };
    let poison_layer = |l: &Layer| Layer {
        pose: poison(&l.pose),
        weight: l.weight,
        joint_weights: l.joint_weights.as_ref().map(|w| poison(core::slice::from_ref(w)).remove(0)),
    };
    let (pl, pa) = (
        layers.iter().map(poison_layer).collect::<Vec<_>>(),
        additive.iter().map(poison_layer).collect::<Vec<_>>(),
    );
    let prest = poison(&rest);
    // Joints where every layer's weight is zero (as the kernel sums them, in f32).
    let zero_weight: Vec<bool> = (0..n)
        .map(|j| {
            layers.iter().filter(|l| l.weight != 0.0).all(|l| {
                let jw =
                    l.joint_weights.as_ref().map_or(1.0, |w| if w[j] > 0.0 { w[j] } else { 0.0 });
                l.weight * jw == 0.0
            })
        })
        .collect();
    for k in handles {
        let got = blend(*k, &layers, &additive, &rest, threshold).expect("valid");
        if k.precision() == Mode::Deterministic {
            same_bits(&got, &want, &format!("{what}: {k:?} against scalar"));
        }
        if n > 0 {
            let q = blend(*k, &pl, &pa, &prest, threshold).expect("valid");
            for c in 0..10 {
                assert_eq!(
                    canonical_bits(q[c][keep]),
                    canonical_bits(got[c][keep]),
                    "{what}: {k:?}: NaN in other joints reached joint {keep} (component {c})"
                );
            }
        }
        if additive.is_empty() {
            for (j, zero) in zero_weight.iter().enumerate() {
                if !zero {
                    continue;
                }
                for c in 0..10 {
                    let (g, r) = (got[c][j], rest[c][j]);
                    assert!(
                        g == r || (g.is_nan() && r.is_nan()),
                        "{what}: {k:?}: joint {j} of zero weight, component {c}: {g:e}, rest {r:e}"
                    );
                }
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Helpers.

/// `out` if the job succeeded (every element written), else its error (nothing written).
fn written(
    k: Kernels,
    r: core::result::Result<(), Error>,
    out: Vec<Vec<f32>>,
) -> core::result::Result<Vec<Vec<f32>>, Error> {
    match r {
        Ok(()) => {
            assert!(
                !out.iter().flatten().any(|x| is_sentinel(*x)),
                "{k:?}: not every element written"
            );
            Ok(out)
        }
        Err(e) => {
            assert!(out.iter().flatten().all(|x| is_sentinel(*x)), "{k:?}: wrote before {e:?}");
            Err(e)
        }
    }
}

fn trs(p: &[Vec<f32>]) -> Trs<'_> {
    let s: Vec<&[f32]> = p.iter().map(|v| v.as_slice()).collect();
    Trs::new(s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9]).expect("equal lengths")
}

fn trs_mut(p: &mut [Vec<f32>]) -> TrsMut<'_> {
    let [a, b, c, d, e, f, g, h, i, j] = p else { panic!("10 streams") };
    TrsMut::new(a, b, c, d, e, f, g, h, i, j).expect("equal lengths")
}
