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
/// its pose reaches the joint even where its joint weight is 0; the rest pose reaches only
/// the joints where `W < threshold` (`r > 0`; elsewhere it is not added at all, so its NaNs
/// stay out and a −0 of the layers' sum stays −0), and is read only when some joint needs it
/// (some layer has joint weights, or the layer weights sum to less than `threshold`). Error
/// against the f64 reference of the same formula: ≤ 1e-6 absolute per rotation component
/// and ≤ 4 ulp relative to the largest weighted term for translation and scale, both modes.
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
/// ([`SampledBlendingJob`](super::SampledBlendingJob)). Rotations and the linear components
/// are asked for separately: the blend runs them as two loops.
pub(super) trait LayerSource {
    /// The layer's weight.
    fn weight(&self) -> f32;
    /// Whether it has per-joint weights (then the rest pose may fill in anywhere).
    fn partial(&self) -> bool;
    /// Its per-joint weights for joints `j..j + len`, if any (before the "not > 0 counts as
    /// 0" rule).
    fn joint_weight<S: Simd>(&self, s: S, j: usize, len: usize) -> Option<S::V>;
    /// Its rotations (`x y z w`) for joints `j..j + len`.
    fn rotation<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 4];
    /// Its translations then scales (`tx ty tz sx sy sz`) for joints `j..j + len`.
    fn linear<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 6];
}

impl LayerSource for BlendLayer<'_> {
    #[inline(always)]
    fn weight(&self) -> f32 {
        self.weight
    }
    #[inline(always)]
    fn partial(&self) -> bool {
        self.joint_weights.is_some()
    }
    #[inline(always)]
    fn joint_weight<S: Simd>(&self, s: S, j: usize, len: usize) -> Option<S::V> {
        load_joint_weights(s, self.joint_weights, j, len)
    }
    #[inline(always)]
    fn rotation<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 4] {
        rotation_rows(&self.pose).load(s, j, len)
    }
    #[inline(always)]
    fn linear<S: Simd, P: Precision>(&self, s: S, j: usize, len: usize) -> [S::V; 6] {
        linear_rows(&self.pose).load(s, j, len)
    }
}

/// A pose's rotation rows, `x y z w`.
#[inline(always)]
pub(super) fn rotation_rows<'a>(pose: &Trs<'a>) -> Rows<'a, 4> {
    let [_, _, _, rx, ry, rz, rw, _, _, _] = pose.c;
    Rows::new([rx, ry, rz, rw])
}

/// A pose's translation then scale rows, `tx ty tz sx sy sz`.
#[inline(always)]
pub(super) fn linear_rows<'a>(pose: &Trs<'a>) -> Rows<'a, 6> {
    let [tx, ty, tz, _, _, _, _, sx, sy, sz] = pose.c;
    Rows::new([tx, ty, tz, sx, sy, sz])
}

/// Joints `j..j + len` of per-joint weights, if there are any.
#[inline(always)]
pub(super) fn load_joint_weights<S: Simd>(
    s: S,
    weights: Option<&[f32]>,
    j: usize,
    len: usize,
) -> Option<S::V> {
    let x = weights?.get(j..j + len).unwrap_or_default();
    Some(if len == S::LANES { s.load(x) } else { s.load_partial(x) })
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
        partial |= l.partial();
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

/// A layer's weight for joints `j..j + len`.
#[inline(always)]
fn layer_weight<S: Simd, L: LayerSource>(s: S, layer: &L, j: usize, len: usize) -> S::V {
    let w = s.splat(layer.weight());
    match layer.joint_weight(s, j, len) {
        None => w,
        Some(x) => {
            let zero = s.splat(0.0);
            w * S::V::select(zero.lt(x), x, zero)
        }
    }
}

/// The total weight of the layers at joints `j..j + len` (summed in order), or `None` if
/// no layer has a non-zero weight.
#[inline(always)]
fn total_weight<S: Simd, L: LayerSource>(s: S, layers: &[L], j: usize, len: usize) -> Option<S::V> {
    let mut total = None;
    for l in layers.iter().filter(|l| l.weight() != 0.0) {
        let w = layer_weight(s, l, j, len);
        total = Some(match total {
            Some(t) => t + w,
            None => w,
        });
    }
    total
}

/// Adds `w·q` to the accumulated rotation `acc`, with `q` flipped into its hemisphere.
#[inline(always)]
pub(super) fn accumulate_rotation<V: Vector, P: Precision>(acc: &mut [V; 4], q: [V; 4], w: V) {
    let d = quat_dot(*acc, q);
    let wq = V::select(d.lt(w.splat_like(0.0)), -w, w);
    for (a, q) in acc.iter_mut().zip(q) {
        *a = P::mul_add(q, wq, *a);
    }
}

/// Stores `acc / |acc|` (the blend's final normalisation) at joints `j..j + len` of `out`.
#[inline(always)]
pub(super) fn store_normalised<S: Simd, P: Precision>(
    s: S,
    out: &mut RowsMut<'_, 4>,
    acc: [S::V; 4],
    j: usize,
    len: usize,
) {
    let k = P::rsqrt(quat_dot(acc, acc));
    out.store(s, j, len, [acc[0] * k, acc[1] * k, acc[2] * k, acc[3] * k]);
}

impl<L: LayerSource> Kernel for Blend<'_, L> {
    type Output = ();
    /// Two loops over the joints, rotations then translations and scales, each writing its
    /// own output rows: the components do not depend on each other (only on the weights,
    /// computed in each loop), and one loop over all ten spilled most of its values to the
    /// stack.
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let Blend { layers, additive, rest, threshold, rest_needed, out } = self;
        let n = rest.len();
        let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = out;
        let blend = BlendChunk { layers, additive, threshold, rest_needed };
        let (rest_rotation, rest_linear) = (rotation_rows(&rest), linear_rows(&rest));
        let mut out = RowsMut::new([rx, ry, rz, rw]);
        // Each chunk finished a chunk later (see `BlendChunk::rotation_sum`).
        let mut pending = None;
        let mut j = 0;
        while j < n {
            let len = if n - j < S::LANES { n - j } else { S::LANES };
            let sum = blend.rotation_sum::<S, P>(s, &rest_rotation, j, len);
            if let Some((sum, j, len)) = pending {
                out.store(s, j, len, blend.rotation_finish::<S, P>(s, sum, j, len));
            }
            pending = Some((sum, j, len));
            j += len;
        }
        if let Some((sum, j, len)) = pending {
            out.store(s, j, len, blend.rotation_finish::<S, P>(s, sum, j, len));
        }
        let mut out = RowsMut::new([tx, ty, tz, sx, sy, sz]);
        let mut j = 0;
        while j < n {
            let len = if n - j < S::LANES { n - j } else { S::LANES };
            out.store(s, j, len, blend.linear::<S, P>(s, &rest_linear, j, len));
            j += len;
        }
    }
}

/// [`BlendChunk::rotation_sum`]'s result: the weighted sum `q` (the rest pose itself where no
/// layer has weight: `total` is `None`), the layers' total weight, and the rest pose's
/// rotations where it took part.
#[derive(Clone, Copy)]
pub(super) struct RotationSum<V> {
    q: [V; 4],
    total: Option<V>,
    rest: Option<[V; 4]>,
}

/// [`BlendChunk::weights`]' result for a chunk: the layers' total weight, `max(total,
/// threshold)` and its reciprocal.
#[derive(Clone, Copy)]
pub(super) struct ChunkWeights<V> {
    total: V,
    denom: V,
    inv: V,
}

/// What both loops of [`Blend`] need for a chunk (and the crowd frame's per-character
/// blend, which supplies its rows itself).
pub(super) struct BlendChunk<'a, L> {
    pub(super) layers: &'a [L],
    pub(super) additive: &'a [BlendLayer<'a>],
    pub(super) threshold: f32,
    /// Whether the rest pose takes part (see [`run`]): a decision for the whole job, or for
    /// one character of a crowd frame (whose weights are the same for all its joints). Where
    /// it does, it joins only the joints whose layers' weight is below the threshold.
    pub(super) rest_needed: bool,
}

impl<L: LayerSource> BlendChunk<'_, L> {
    /// The blended rotations of joints `j..j + len`, first part: the layers' weighted sum,
    /// each term in the hemisphere of the sum so far, with the rest pose's share below the
    /// threshold. Loops run it a chunk ahead of [`rotation_finish`](Self::rotation_finish)
    /// (software pipelining), so that the normalisation's square root and division, at the
    /// end of a long chain, run beside the next chunk's sampling and sum instead of holding
    /// up the out-of-order window: about 6 % of a blend of two sampled clips. (The crowd
    /// frame, four chunks per character, runs a chunk's translations and scales between its
    /// sum and finish instead.)
    #[inline(always)]
    pub(super) fn rotation_sum<S: Simd, P: Precision>(
        &self,
        s: S,
        rest: &Rows<'_, 4>,
        j: usize,
        len: usize,
    ) -> RotationSum<S::V> {
        self.rotation_sum_with::<S, P>(s, rest, j, len, self.weights::<S, P>(s, j, len))
    }

    /// The layers' total weight at joints `j..j + len`, with the blend's denominator
    /// (`max(total, threshold)`) and its reciprocal: `None` if no layer has a non-zero
    /// weight. The crowd frame, whose layers weigh the same at every joint of a character,
    /// computes them once per character instead of once per chunk (its `_with` calls).
    #[inline(always)]
    pub(super) fn weights<S: Simd, P: Precision>(
        &self,
        s: S,
        j: usize,
        len: usize,
    ) -> Option<ChunkWeights<S::V>> {
        let total = total_weight(s, self.layers, j, len)?;
        let denom = total.max(s.splat(self.threshold));
        Some(ChunkWeights { total, denom, inv: P::recip(denom) })
    }

    /// [`rotation_sum`](Self::rotation_sum) with the chunk's [`weights`](Self::weights).
    #[inline(always)]
    pub(super) fn rotation_sum_with<S: Simd, P: Precision>(
        &self,
        s: S,
        rest: &Rows<'_, 4>,
        j: usize,
        len: usize,
        weights: Option<ChunkWeights<S::V>>,
    ) -> RotationSum<S::V> {
        let zero = s.splat(0.0);
        match weights {
            None => RotationSum { q: rest.load(s, j, len), total: None, rest: None },
            Some(ChunkWeights { total, denom, inv }) => {
                let threshold = s.splat(self.threshold);
                let mut q = [zero; 4];
                let mut first = true;
                for l in self.layers.iter().filter(|l| l.weight() != 0.0) {
                    let w = layer_weight(s, l, j, len) * inv;
                    let x = l.rotation::<S, P>(s, j, len);
                    if first {
                        q = [x[0] * w, x[1] * w, x[2] * w, x[3] * w];
                        first = false;
                    } else {
                        accumulate_rotation::<S::V, P>(&mut q, x, w);
                    }
                }
                let r = if self.rest_needed { Some(rest.load(s, j, len)) } else { None };
                if let Some(r) = r {
                    // Only where the layers' weight is below the threshold: elsewhere the
                    // rest pose's weight is 0, and adding `±0·q_rest` would only turn a −0
                    // into +0 (and carry a NaN of the rest pose).
                    let below = total.lt(threshold);
                    let mut with_rest = q;
                    accumulate_rotation::<S::V, P>(&mut with_rest, r, (denom - total) * inv);
                    for (c, w) in q.iter_mut().zip(with_rest) {
                        *c = S::V::select(below, w, *c);
                    }
                }
                RotationSum { q, total: Some(total), rest: r }
            }
        }
    }

    /// The blended rotations of joints `j..j + len` from their `sum`: the normalisation (the
    /// rest pose where the layers' weight is 0), then the additive layers.
    #[inline(always)]
    pub(super) fn rotation_finish<S: Simd, P: Precision>(
        &self,
        s: S,
        sum: RotationSum<S::V>,
        j: usize,
        len: usize,
    ) -> [S::V; 4] {
        let (zero, one) = (s.splat(0.0), s.splat(1.0));
        let RotationSum { mut q, total, rest } = sum;
        if let Some(total) = total {
            let k = P::rsqrt(quat_dot(q, q));
            for c in q.iter_mut() {
                *c = *c * k;
            }
            if let Some(r) = rest {
                let none = total.le(zero);
                for (c, r) in q.iter_mut().zip(r) {
                    *c = S::V::select(none, r, *c);
                }
            }
        }
        for l in self.additive.iter().filter(|l| l.weight != 0.0) {
            let w = layer_weight(s, l, j, len);
            let [x, y, z, qw] = l.rotation::<S, P>(s, j, len);
            // nlerp(1, ±q_add, w) with the sign making its w component ≥ 0.
            let ws = w.flip_sign(qw);
            let a = [x * ws, y * ws, z * ws, P::mul_add(qw.abs() - one, w, one)];
            let k = P::rsqrt(quat_dot(a, a));
            q = quat_mul([a[0] * k, a[1] * k, a[2] * k, a[3] * k], q);
        }
        q
    }

    /// The blended translations and scales of joints `j..j + len` (`tx ty tz sx sy sz`): the
    /// layers' weighted sum with the rest pose's share; then the additive layers (translations
    /// added, scales multiplied by `1 − w + w·s`).
    #[inline(always)]
    pub(super) fn linear<S: Simd, P: Precision>(
        &self,
        s: S,
        rest: &Rows<'_, 6>,
        j: usize,
        len: usize,
    ) -> [S::V; 6] {
        self.linear_with::<S, P>(s, rest, j, len, self.weights::<S, P>(s, j, len))
    }

    /// [`linear`](Self::linear) with the chunk's [`weights`](Self::weights).
    #[inline(always)]
    pub(super) fn linear_with<S: Simd, P: Precision>(
        &self,
        s: S,
        rest: &Rows<'_, 6>,
        j: usize,
        len: usize,
        weights: Option<ChunkWeights<S::V>>,
    ) -> [S::V; 6] {
        let zero = s.splat(0.0);
        let mut p = match weights {
            None => rest.load(s, j, len),
            Some(ChunkWeights { total, denom, inv }) => {
                let threshold = s.splat(self.threshold);
                let mut p = [zero; 6];
                let mut first = true;
                for l in self.layers.iter().filter(|l| l.weight() != 0.0) {
                    let w = layer_weight(s, l, j, len) * inv;
                    let x = l.linear::<S, P>(s, j, len);
                    for (p, x) in p.iter_mut().zip(x) {
                        *p = if first { x * w } else { P::mul_add(x, w, *p) };
                    }
                    first = false;
                }
                if self.rest_needed {
                    // As for the rotations: the rest pose's share only below the threshold.
                    let r = rest.load(s, j, len);
                    let w = (denom - total) * inv;
                    let (none, below) = (total.le(zero), total.lt(threshold));
                    for (p, r) in p.iter_mut().zip(r) {
                        *p = S::V::select(none, r, S::V::select(below, P::mul_add(r, w, *p), *p));
                    }
                }
                p
            }
        };
        for l in self.additive.iter().filter(|l| l.weight != 0.0) {
            let w = layer_weight(s, l, j, len);
            let x = l.linear::<S, P>(s, j, len);
            let u = s.splat(1.0) - w;
            let ([t0, t1, t2, s0, s1, s2], [x0, x1, x2, x3, x4, x5]) = (p, x);
            p = [
                P::mul_add(x0, w, t0),
                P::mul_add(x1, w, t1),
                P::mul_add(x2, w, t2),
                s0 * P::mul_add(x3, w, u),
                s1 * P::mul_add(x4, w, u),
                s2 * P::mul_add(x5, w, u),
            ];
        }
        p
    }
}
