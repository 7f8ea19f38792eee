//! Blending local poses: a weighted mix of layers (with per-joint weights for partial
//! blending), the rest pose where the layers' weight runs out, then additive layers on top,
//! in the manner of ozz-animation's `BlendingJob`. SIMD over joints; any element-wise layout
//! works (a joint-major crowd pose too, with per-element joint weights).

use crate::dispatch::Kernel;
use crate::kernels::algebra::{quat_dot, quat_mul};
use crate::lanes::{Precision, Rows, RowsMut, Simd, Vector};
use crate::soa::{Trs, TrsMut, expect_len};
use crate::{Error, Kernels};

/// One input pose of a [`BlendingJob`] and its weights.
#[derive(Clone, Copy, Debug)]
pub struct BlendLayer<'a> {
    /// The local pose, one element per joint.
    pub pose: Trs<'a>,
    /// The layer's weight: finite and ≥ 0. A layer of weight 0 is skipped (its pose is not
    /// read).
    pub weight: f32,
    /// Optional per-joint weights (partial blending), multiplied with `weight`; a value that
    /// is not > 0 (negative, zero, NaN) counts as 0. Without them every joint has weight 1.
    pub joint_weights: Option<&'a [f32]>,
}

impl<'a> BlendLayer<'a> {
    /// A layer over every joint.
    pub fn new(pose: Trs<'a>, weight: f32) -> Self {
        BlendLayer { pose, weight, joint_weights: None }
    }
}

/// Blends layers of local poses into one.
///
/// For each joint `j`, with `wᵢ = weightᵢ · max(joint_weightsᵢ[j], 0)` (or `weightᵢ`) for
/// the layers of non-zero weight, `W = Σ wᵢ` and the rest pose's weight
/// `r = max(threshold − W, 0)` (ozz's fade: the rest pose fills in where the layers' weight
/// falls below `threshold`):
/// - translation and scale: `(Σ wᵢ·xᵢ + r·x_rest) / (W + r)` — the weights are normalised,
///   so weights that do not sum to 1 are fine;
/// - rotation: `normalize(Σ ±wᵢ·qᵢ ± r·q_rest)`, each term's sign chosen so that its dot
///   product with the sum of the terms before it (in layer order, the rest pose last) is not
///   negative (quaternion sign alignment: `q` and `−q` blend as the one rotation they are);
/// - where `W = 0` (every weight zero for that joint, or no layer of non-zero weight) the
///   result is the rest pose exactly (up to the sign of zero).
///
/// Then each additive layer, in order, with `w` its weight at the joint (as above):
/// translation `t += w·t_add`; rotation `q = normalize(nlerp(1, q_add, w)) · q`, where
/// `q_add` is first flipped to `w ≥ 0` and the nlerp from the identity is
/// `(w·x, w·y, w·z, 1 + w·(q_w − 1))` (not clamped: weights above 1 extrapolate); scale
/// `s *= (1 − w) + w·s_add` (component-wise `lerp(1, s_add, w)`).
///
/// Numeric behaviour: poses are used as given (layer rotations need not be unit, the blend is
/// normalised); a layer of non-zero weight is read for every joint, so a NaN or infinity in
/// its pose reaches the joint even where its joint weight is 0; the rest pose is read only
/// when some joint needs it (some layer has joint weights, or the layer weights sum to less
/// than `threshold`). Error against the f64 reference of the same formula: ≤ 1e-6 absolute
/// per rotation component and ≤ 4 ulp relative to the largest weighted term for translation
/// and scale, both modes.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `output`, a layer's `pose` or a layer's `joint_weights`
///   does not have one element per joint of `rest_pose` (additive layers too);
/// - [`Error::InvalidArgument`] if a layer's weight is negative, NaN or infinite, or
///   `threshold` is not finite and > 0.
#[derive(Debug)]
pub struct BlendingJob<'a> {
    /// The layers blended, in order.
    pub layers: &'a [BlendLayer<'a>],
    /// The additive layers applied afterwards, in order.
    pub additive: &'a [BlendLayer<'a>],
    /// The rest pose; its length is the joint count.
    pub rest_pose: Trs<'a>,
    /// Below this total weight the rest pose fills in (ozz's default: 0.1).
    pub threshold: f32,
    /// The blended pose.
    pub output: TrsMut<'a>,
}

impl<'a> BlendingJob<'a> {
    /// A job with the default threshold 0.1.
    pub fn new(
        layers: &'a [BlendLayer<'a>],
        additive: &'a [BlendLayer<'a>],
        rest_pose: Trs<'a>,
        output: TrsMut<'a>,
    ) -> Self {
        BlendingJob { layers, additive, rest_pose, threshold: 0.1, output }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.rest_pose.len();
        check_frame(n, self.output.len(), self.threshold)?;
        check_layers(self.layers, n, "layer pose", "layer joint weights")?;
        check_layers(self.additive, n, "additive layer pose", "additive layer joint weights")
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        run(kernels, self.layers, self.additive, self.rest_pose, self.threshold, self.output);
        Ok(())
    }
}

/// `Ok` if the output has `n` elements and the threshold is finite and > 0.
pub(super) fn check_frame(n: usize, output: usize, threshold: f32) -> Result<(), Error> {
    expect_len("output", n, output)?;
    if !(threshold.is_finite() && threshold > 0.0) {
        return Err(Error::InvalidArgument { what: "blending threshold must be finite and > 0" });
    }
    Ok(())
}

/// `Ok` if a layer's weight is finite and ≥ 0 and its joint weights (if any) number `n`.
pub(super) fn check_weights(
    n: usize,
    weight: f32,
    joint_weights: Option<&[f32]>,
    name: &'static str,
) -> Result<(), Error> {
    if let Some(w) = joint_weights {
        expect_len(name, n, w.len())?;
    }
    if !(weight.is_finite() && weight >= 0.0) {
        return Err(Error::InvalidArgument { what: "a layer weight is negative, NaN or infinite" });
    }
    Ok(())
}

/// `Ok` if every layer has a pose of `n` elements and valid weights.
pub(super) fn check_layers(
    layers: &[BlendLayer<'_>],
    n: usize,
    pose: &'static str,
    weights: &'static str,
) -> Result<(), Error> {
    for l in layers {
        expect_len(pose, n, l.pose.len())?;
        check_weights(n, l.weight, l.joint_weights, weights)?;
    }
    Ok(())
}

/// Where a blended layer's pose comes from, a chunk of joints at a time: a pose in memory
/// ([`BlendLayer`]) or a clip sampled on the way
/// ([`SampledBlendingJob`](super::SampledBlendingJob)).
pub(super) trait LayerSource {
    /// The layer's weight.
    fn weight(&self) -> f32;
    /// Its per-joint weights, if any.
    fn joint_weights(&self) -> Option<&[f32]>;
    /// The 10 components of its pose for joints `j..j + len`.
    fn pose<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 10];
}

impl LayerSource for BlendLayer<'_> {
    #[inline(always)]
    fn weight(&self) -> f32 {
        self.weight
    }
    #[inline(always)]
    fn joint_weights(&self) -> Option<&[f32]> {
        self.joint_weights
    }
    #[inline(always)]
    fn pose<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 10] {
        load_pose(s, &self.pose, j, len)
    }
}

/// Blends validated layers on `kernels`' backend and mode.
pub(super) fn run<L: LayerSource>(
    kernels: Kernels,
    layers: &[L],
    additive: &[BlendLayer<'_>],
    rest: Trs<'_>,
    threshold: f32,
    output: TrsMut<'_>,
) {
    // The rest pose is needed unless no layer has joint weights and the layer weights,
    // summed in the order the kernel sums them, reach the threshold: a decision for the
    // whole job, so every backend makes the same one.
    let mut total: Option<f32> = None;
    let mut partial = false;
    for l in layers.iter().filter(|l| l.weight() != 0.0) {
        total = Some(total.map_or(l.weight(), |t| t + l.weight()));
        partial |= l.joint_weights().is_some();
    }
    let rest_needed = partial || !total.is_some_and(|t| t >= threshold);
    kernels.run(Blend { layers, additive, rest, threshold, rest_needed, out: output.c });
}

struct Blend<'a, L> {
    layers: &'a [L],
    additive: &'a [BlendLayer<'a>],
    rest: Trs<'a>,
    threshold: f32,
    rest_needed: bool,
    out: [&'a mut [f32]; 10],
}

/// The 10 components of a pose for joints `j..j + len`.
#[inline(always)]
fn load_pose<S: Simd>(s: S, pose: &Trs<'_>, j: usize, len: usize) -> [S::V; 10] {
    Rows::new(pose.c).load(s, j, len)
}

/// A layer's weight for joints `j..j + len`.
#[inline(always)]
fn layer_weight<S: Simd, L: LayerSource>(s: S, layer: &L, j: usize, len: usize) -> S::V {
    let w = s.splat(layer.weight());
    match layer.joint_weights() {
        None => w,
        Some(jw) => {
            let x = jw.get(j..j + len).unwrap_or_default();
            let x = if len == S::LANES { s.load(x) } else { s.load_partial(x) };
            let zero = s.splat(0.0);
            w * S::V::select(zero.lt(x), x, zero)
        }
    }
}

/// Adds `w·x` to the accumulated pose `acc`, flipping the rotation term into the hemisphere
/// of the accumulated rotation.
#[inline(always)]
fn accumulate<V: Vector, P: Precision>(acc: &mut [V; 10], x: [V; 10], w: V) {
    let q = [x[3], x[4], x[5], x[6]];
    let d = quat_dot([acc[3], acc[4], acc[5], acc[6]], q);
    let zero = w.splat_like(0.0);
    let wq = V::select(d.lt(zero), -w, w);
    let ws = [w, w, w, wq, wq, wq, wq, w, w, w];
    for ((a, x), w) in acc.iter_mut().zip(x).zip(ws) {
        *a = P::mul_add(x, w, *a);
    }
}

impl<L: LayerSource> Kernel for Blend<'_, L> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let Blend { layers, additive, rest, threshold, rest_needed, out } = self;
        let n = rest.len();
        let mut out = RowsMut::new(out);
        let zero = s.splat(0.0);
        let one = s.splat(1.0);
        let mut j = 0;
        while j < n {
            let len = if n - j < S::LANES { n - j } else { S::LANES };
            // Total weight W of the layers at these joints.
            let mut total = zero;
            let mut any = false;
            for l in layers.iter().filter(|l| l.weight() != 0.0) {
                let w = layer_weight(s, l, j, len);
                total = if any { total + w } else { w };
                any = true;
            }
            let mut pose = [zero; 10];
            if !any {
                pose = load_pose(s, &rest, j, len);
            } else {
                let denom = total.max(s.splat(threshold));
                let inv = P::recip(denom);
                let mut first = true;
                for l in layers.iter().filter(|l| l.weight() != 0.0) {
                    let w = layer_weight(s, l, j, len) * inv;
                    let x = l.pose::<S, P>(s, j, len);
                    if first {
                        for (p, x) in pose.iter_mut().zip(x) {
                            *p = x * w;
                        }
                        first = false;
                    } else {
                        accumulate::<S::V, P>(&mut pose, x, w);
                    }
                }
                let r = if rest_needed { Some(load_pose(s, &rest, j, len)) } else { None };
                if let Some(r) = r {
                    accumulate::<S::V, P>(&mut pose, r, (denom - total) * inv);
                }
                let q = [pose[3], pose[4], pose[5], pose[6]];
                let k = P::rsqrt(quat_dot(q, q));
                for c in pose.iter_mut().take(7).skip(3) {
                    *c = *c * k;
                }
                if let Some(r) = r {
                    let none = total.le(zero);
                    for (p, r) in pose.iter_mut().zip(r) {
                        *p = S::V::select(none, r, *p);
                    }
                }
            }
            for l in additive.iter().filter(|l| l.weight != 0.0) {
                let w = layer_weight(s, l, j, len);
                let x = load_pose(s, &l.pose, j, len);
                for (p, x) in pose.iter_mut().zip(x).take(3) {
                    *p = P::mul_add(x, w, *p);
                }
                // nlerp(1, ±q_add, w) with the sign making its w component ≥ 0.
                let ws = w.flip_sign(x[6]);
                let a = [x[3] * ws, x[4] * ws, x[5] * ws, P::mul_add(x[6].abs() - one, w, one)];
                let k = P::rsqrt(quat_dot(a, a));
                let a = [a[0] * k, a[1] * k, a[2] * k, a[3] * k];
                let q = quat_mul(a, [pose[3], pose[4], pose[5], pose[6]]);
                pose[3..7].copy_from_slice(&q);
                let u = one - w;
                // Slices, not `.skip(7)` (an out-of-line `Zip::nth` call, see skinning_dqs).
                let (p, x) =
                    (pose.get_mut(7..).unwrap_or_default(), x.get(7..).unwrap_or_default());
                for (p, x) in p.iter_mut().zip(x) {
                    *p = *p * P::mul_add(*x, w, u);
                }
            }
            out.store(s, j, len, pose);
            j += len;
        }
    }
}
