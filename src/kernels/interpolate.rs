//! Batched interpolation of quaternions: lerp, nlerp, exact slerp and fast approximate slerp.
//!
//! Each operation has two entry points: one with a parameter `t[i]` per element and a
//! `…_uniform` one with one `t` for the whole batch (the common case in animation, where
//! every joint of a pose is sampled at the same time). The uniform form gives the same bits
//! as the per-element form with every `t[i]` equal to it.
//!
//! Conventions (those of [`crate::reference::interpolate`]): `t = 0` gives `a`, `t = 1`
//! gives `b` (or `−b`, see below), `t` is not clamped. `nlerp`, `slerp` and `slerp_fast`
//! take the shortest path: `b` is replaced by `−b` when `a·b < 0` (strictly: `a·b = −0` is not
//! flipped), so `q` and `−q` interpolate as the one rotation they are; `lerp` does not.
//!
//! Error bounds against the f64 reference on unit inputs, `t ∈ [0, 1]`, absolute per
//! component (asserted by `tests/kernels_interpolate.rs` over 10⁶ inputs, both modes):
//! lerp ≤ 2e-7 (the deterministic mode is bit-identical to the reference's f32 instance),
//! nlerp ≤ 1e-6, slerp ≤ 2e-6, slerp_fast ≤ 5e-6.

use crate::dispatch::Kernel;
use crate::lanes::math::{atan2, sin_cos};
use crate::lanes::{self, Mask as _, Precision, Simd, Vector};
use crate::soa::{Quats, QuatsMut, expect_len};
use crate::{Error, Kernels};

/// One interpolation formula on lane vectors: `a`, `b` quaternions `[x, y, z, w]`, `t` the
/// parameter.
///
/// A batch sharing one `t` (every joint of a clip sampled at one time) prepares what depends
/// on `t` alone once ([`prepare`](Self::prepare), scalar) and applies it to every vector
/// ([`eval_uniform`](Self::eval_uniform)); that gives the same bits as [`eval`](Self::eval)
/// with `t` in every lane, which computes the same terms lane by lane.
pub(crate) trait Interpolation: Copy {
    /// The terms that depend on `t` only.
    type Uniform: Copy;
    fn prepare(t: f32) -> Self::Uniform;
    fn eval_uniform<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], u: &Self::Uniform) -> [V; 4];
    fn eval<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: V) -> [V; 4];
}

/// `a · b` in the same order as `algebra::quat_dot` (((x + y) + z) + w), fused in fast mode.
#[inline(always)]
fn dot<V: Vector, P: Precision>(a: [V; 4], b: [V; 4]) -> V {
    P::mul_add(a[3], b[3], P::mul_add(a[2], b[2], P::mul_add(a[1], b[1], a[0] * b[0])))
}

/// `a·ca + b·cb`, component-wise.
#[inline(always)]
fn combine<V: Vector, P: Precision>(a: [V; 4], ca: V, b: [V; 4], cb: V) -> [V; 4] {
    [
        P::mul_add(a[0], ca, b[0] * cb),
        P::mul_add(a[1], ca, b[1] * cb),
        P::mul_add(a[2], ca, b[2] * cb),
        P::mul_add(a[3], ca, b[3] * cb),
    ]
}

/// `−0.0` in the lanes where `a·b < 0` and `+0.0` elsewhere: the sign to give `b`'s
/// coefficient for the shortest path (`flip_sign` with it negates exactly those lanes).
#[inline(always)]
fn shortest_path_sign<V: Vector>(d: V) -> V {
    let zero = d.splat_like(0.0);
    V::select(d.lt(zero), d.splat_like(-0.0), zero)
}

/// `Interpolation` for a type whose `apply` takes `t` itself: nothing to prepare.
macro_rules! plain_interpolation {
    ($ty:ty) => {
        impl Interpolation for $ty {
            type Uniform = f32;
            #[inline(always)]
            fn prepare(t: f32) -> f32 {
                t
            }
            #[inline(always)]
            fn eval_uniform<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: &f32) -> [V; 4] {
                Self::apply::<V, P>(a, b, a[0].splat_like(*t))
            }
            #[inline(always)]
            fn eval<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: V) -> [V; 4] {
                Self::apply::<V, P>(a, b, t)
            }
        }
    };
}

#[derive(Clone, Copy)]
struct Lerp;

impl Lerp {
    #[inline(always)]
    fn apply<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: V) -> [V; 4] {
        let s = t.splat_like(1.0) - t;
        combine::<V, P>(a, s, b, t)
    }
}

plain_interpolation!(Lerp);

#[derive(Clone, Copy)]
pub(crate) struct Nlerp;

impl Nlerp {
    #[inline(always)]
    fn apply<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: V) -> [V; 4] {
        let flip = shortest_path_sign(dot::<V, P>(a, b));
        let s = t.splat_like(1.0) - t;
        // (−b)·t = b·(−t) exactly: flipping the coefficient is flipping b.
        let q = combine::<V, P>(a, s, b, t.flip_sign(flip));
        let r = P::rsqrt(dot::<V, P>(q, q));
        [q[0] * r, q[1] * r, q[2] * r, q[3] * r]
    }
}

plain_interpolation!(Nlerp);

#[derive(Clone, Copy)]
pub(crate) struct Slerp;

impl Slerp {
    /// `0 ≤ t ≤ 1` as two `le`s, false for NaN.
    #[inline(always)]
    fn interior<V: Vector>(t: V) -> V::Mask {
        t.splat_like(0.0).le(t) & t.le(t.splat_like(1.0))
    }

    /// `(c, flip)`: `cos θ = min(|a·b|, 1)` (a dot product ≥ 1 from non-unit inputs gives
    /// lerp's coefficients) and the shortest-path sign.
    #[inline(always)]
    fn cos_and_sign<V: Vector, P: Precision>(a: [V; 4], b: [V; 4]) -> (V, V) {
        let d = dot::<V, P>(a, b);
        (d.abs().min(d.splat_like(1.0)), shortest_path_sign(d))
    }
}

impl Interpolation for Slerp {
    type Uniform = HalfAngle<f32, 4>;
    #[inline(always)]
    fn prepare(t: f32) -> Self::Uniform {
        HalfAngle::new(t, EXACT_A, EXACT_B)
    }
    /// [`eval`](Self::eval) for one `t`: the polynomial where `t ∈ [0, 1]`, else the
    /// trigonometric form, as `eval` selects them lane by lane.
    #[inline(always)]
    fn eval_uniform<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], u: &Self::Uniform) -> [V; 4] {
        let (c, flip) = Slerp::cos_and_sign::<V, P>(a, b);
        if Slerp::interior(u.t) {
            half_angle_slerp::<V, P, 4>(a, b, c, flip, &u.splat(c))
        } else {
            trig_slerp::<V, P>(a, b, c.splat_like(u.t), c, flip)
        }
    }
    /// For `t ∈ [0, 1]`: the half-angle product form of [`SlerpFast`] with four terms
    /// ([`EXACT_A`], [`EXACT_B`]: 2.8e-8 from `sin(sθ)/sin θ` in exact arithmetic, so the f32
    /// roundings dominate) on `c = min(|a·b|, 1)`, so a dot product ≥ 1 gives lerp's
    /// coefficients. No trigonometry, one square root and one division (the deterministic
    /// reciprocal). Outside `[0, 1]` (extrapolation) and for NaN `t`, lane by lane:
    /// [`trig_slerp`], exact at any `t`. A vector runs the trigonometric form only when
    /// one of its lanes needs it, and each lane's result depends only on its own inputs.
    #[inline(always)]
    fn eval<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: V) -> [V; 4] {
        let (c, flip) = Slerp::cos_and_sign::<V, P>(a, b);
        let poly = half_angle_slerp::<V, P, 4>(a, b, c, flip, &HalfAngle::new(t, EXACT_A, EXACT_B));
        let interior = Slerp::interior(t);
        if !(!interior).any() {
            return poly;
        }
        let [tx, ty, tz, tw] = trig_slerp::<V, P>(a, b, t, c, flip);
        let [px, py, pz, pw] = poly;
        [
            V::select(interior, px, tx),
            V::select(interior, py, ty),
            V::select(interior, pz, tz),
            V::select(interior, pw, tw),
        ]
    }
}

/// [`Slerp`] for `t ∈ [0, 1]` only, as sampling has it (a segment's fraction): the same
/// polynomial form and the same bits there, without the extrapolation branch, whose code in
/// the same loop costs registers even when it is never taken. Outside `[0, 1]` the result is
/// the polynomial's, not slerp's; callers guarantee the range.
#[derive(Clone, Copy)]
pub(crate) struct SlerpUnit;

impl SlerpUnit {
    #[inline(always)]
    fn apply<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], h: &HalfAngle<V, 4>) -> [V; 4] {
        let (c, flip) = Slerp::cos_and_sign::<V, P>(a, b);
        half_angle_slerp::<V, P, 4>(a, b, c, flip, h)
    }
}

/// `Interpolation` for a type whose `apply` takes [`HalfAngle`] terms of `K` product terms
/// with the coefficients `A`, `B`: prepared once for a shared `t`, lane by lane otherwise.
macro_rules! half_angle_interpolation {
    ($ty:ty, $k:literal, $a:expr, $b:expr) => {
        impl Interpolation for $ty {
            type Uniform = HalfAngle<f32, $k>;
            #[inline(always)]
            fn prepare(t: f32) -> Self::Uniform {
                HalfAngle::new(t, $a, $b)
            }
            #[inline(always)]
            fn eval_uniform<V: Vector, P: Precision>(
                a: [V; 4],
                b: [V; 4],
                u: &Self::Uniform,
            ) -> [V; 4] {
                Self::apply::<V, P>(a, b, &u.splat(a[0]))
            }
            #[inline(always)]
            fn eval<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: V) -> [V; 4] {
                Self::apply::<V, P>(a, b, &HalfAngle::new(t, $a, $b))
            }
        }
    };
}

half_angle_interpolation!(SlerpUnit, 4, EXACT_A, EXACT_B);

/// Slerp by its trigonometric formula, for any `t` (given `c = min(|a·b|, 1)` and the
/// shortest-path sign): with `u = t` for `t ≤ ½`, `u = 1 − t` above (exact),
/// `p = sin(uθ)/sin θ` and `q = sin((1 − u)θ)/sin θ = cos(uθ) − cos θ · p` (the sine
/// subtraction formula: one `sin_cos` serves both coefficients); `(ca, cb) = (q, p)` or
/// `(p, q)`. `θ = atan2(sin θ, cos θ)` with `sin θ = √((1 − c)(1 + c))`, so `sin(uθ)/sin θ`
/// is a ratio of two consistent values and stays accurate down to the smallest angle f32
/// can tell from zero (`sin θ ≥ 3.4e-4` unless it is 0). Where `sin θ = 0` (`a = ±b`, or a
/// dot product ≥ 1 from non-unit inputs) the coefficients are lerp's `(1 − t, t)`, the limit
/// of slerp. Extrapolation keeps `sin_cos`'s accuracy up to `|tθ| ≈ 1e4`.
#[inline(always)]
fn trig_slerp<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], t: V, c: V, flip: V) -> [V; 4] {
    let one = t.splat_like(1.0);
    let sin2 = (one - c) * (one + c);
    let r = P::rsqrt(sin2);
    let theta = atan2(sin2 * r, c);
    let upper = t.splat_like(0.5).lt(t);
    let u = V::select(upper, one - t, t);
    let (sin_u, cos_u) = sin_cos(u * theta);
    let p = sin_u * r;
    let q = P::mul_add(-c, p, cos_u);
    // sin²θ is 0 or at least 1.19e-7 for f32 inputs; the threshold only has to catch 0.
    let parallel = sin2.lt(t.splat_like(1e-12));
    let p = V::select(parallel, u, p);
    let q = V::select(parallel, one - u, q);
    let ca = V::select(upper, p, q);
    let cb = V::select(upper, q, p);
    combine::<V, P>(a, ca, b, cb.flip_sign(flip))
}

/// Coefficients of Eberly's product form for `f(s, θ) = sin(sθ)/sin θ` on `θ ∈ [0, π/4]`,
/// `s ∈ [0, 1]`: with `y = 1 − cos θ`,
///
/// ```text
/// f ≈ s·(1 + y(b₁ − a₁s²)(1 + y(b₂ − a₂s²)(1 + y(b₃ − a₃s²))))
/// ```
///
/// Eberly's series has `aᵢ = 1/(i(2i + 1))`, `bᵢ = i/(2i + 1)` with the last term scaled by
/// a balancing factor; truncated after 3 terms it errs by 6.2e-6 on this range (4 terms:
/// 6.5e-7). Here all five coefficients of the 3-term form are fitted instead, keeping
/// `a₁ = b₁` so that `f(1, θ) = 1` exactly: Lawson's iteratively reweighted least squares
/// for the minimax error on a 401 × 401 grid of `(s, θ)`, started from Eberly's values,
/// then rounded to f32 and checked on a 3001 × 3001 grid: maximum error 8.23e-7 in exact
/// arithmetic, at the cost of 3 terms.
const FAST_A: [f32; 3] = [0.333_473_24, 0.098_018_48, 0.059_999_53];
const FAST_B: [f32; 3] = [0.333_473_24, 0.390_899_72, 0.568_873_05];

/// The same fit with four terms (seven coefficients, `a₁ = b₁`; Lawson on a 301 × 301 grid,
/// checked after rounding to f32 on 2001 × 2001): 2.84e-8 in exact arithmetic, below the
/// f32 rounding of the evaluation, for [`Slerp`].
const EXACT_A: [f32; 4] = [0.333_325_7, 0.100_167_31, 0.045_999_83, 0.036_508_57];
const EXACT_B: [f32; 4] = [0.333_325_7, 0.400_794_3, 0.407_676_2, 0.655_407_4];

/// What the half-angle slerp needs of `t` alone, for `K` product terms: `t`, and for each
/// half's two ratios `sin(sθ)/sin θ` (at `s₀ = 1 − s` and `s₁ = s`, `s` the position within
/// the half) the product form multiplied out into a polynomial in `y`,
/// `f = s + C₁y + … + C_K y^K` with `C₀ = s`, `Cᵢ = Cᵢ₋₁·(bᵢ − aᵢs²)`. Computed with plain
/// products (no fused multiply-add, whatever the mode), so the scalar terms of a shared `t`
/// and the lane-wise terms of a per-element `t` are the same bits.
///
/// `f(1, θ) = 1` and `f(0, θ) = 0` exactly: at `s = 1`, `b₁ − a₁s² = 0` (`a₁ = b₁`), so every
/// `Cᵢ` (`i ≥ 1`) is 0; at `s = 0` every term is.
#[derive(Clone, Copy, Debug)]
pub(crate) struct HalfAngle<T, const K: usize> {
    t: T,
    s: [T; 2],
    terms: [[T; K]; 2],
}

impl<T: Vector, const K: usize> HalfAngle<T, K> {
    #[inline(always)]
    fn new(t: T, a: [f32; K], b: [f32; K]) -> Self {
        let one = t.splat_like(1.0);
        let lower = t.le(t.splat_like(0.5));
        let t2 = t + t;
        let s1 = T::select(lower, t2, t2 - one);
        let s0 = one - s1;
        HalfAngle { t, s: [s0, s1], terms: [product_terms(s0, a, b), product_terms(s1, a, b)] }
    }
}

/// `Cᵢ = Cᵢ₋₁·(bᵢ − aᵢs²)` from `C₀ = s`, for `i = 1..=K`.
#[inline(always)]
fn product_terms<T: Vector, const K: usize>(s: T, a: [f32; K], b: [f32; K]) -> [T; K] {
    let s2 = s * s;
    let mut c = s;
    let mut out = [s; K];
    for (o, (a, b)) in out.iter_mut().zip(a.into_iter().zip(b)) {
        c = c * (s.splat_like(b) - s.splat_like(a) * s2);
        *o = c;
    }
    out
}

impl<const K: usize> HalfAngle<f32, K> {
    /// The same terms in every lane of `like`'s type.
    #[inline(always)]
    fn splat<V: Vector>(&self, like: V) -> HalfAngle<V, K> {
        let [s0, s1] = self.s;
        let mut terms = [[like; K]; 2];
        for (to, from) in terms.iter_mut().zip(&self.terms) {
            for (t, c) in to.iter_mut().zip(from) {
                *t = like.splat_like(*c);
            }
        }
        HalfAngle {
            t: like.splat_like(self.t),
            s: [like.splat_like(s0), like.splat_like(s1)],
            terms,
        }
    }
}

/// `s + C₁y + … + C_K y^K` (fused in fast mode) by Estrin's scheme for `K` = 3 and 4, in
/// pairs `(s + C₁y) + y²(C₂ + C₃y) + y⁴C₄`: the pairs and `y²` evaluate side by side, a
/// chain of five operations instead of Horner's eight, and slerp's samples wait on this
/// chain (in a blend of sampled clips, about 5 % of the job). Horner's rule otherwise.
#[inline(always)]
fn ratio<V: Vector, P: Precision, const K: usize>(s: V, terms: &[V; K], y: V) -> V {
    match terms.as_slice() {
        [c1, c2, c3] => {
            let y2 = y * y;
            P::mul_add(P::mul_add(*c3, y, *c2), y2, P::mul_add(*c1, y, s))
        }
        [c1, c2, c3, c4] => {
            let y2 = y * y;
            let high = P::mul_add(*c4, y2, P::mul_add(*c3, y, *c2));
            P::mul_add(high, y2, P::mul_add(*c1, y, s))
        }
        _ => {
            let Some((last, rest)) = terms.split_last() else {
                return s;
            };
            let mut f = *last;
            for c in rest.iter().rev() {
                f = P::mul_add(f, y, *c);
            }
            P::mul_add(f, y, s)
        }
    }
}

/// Slerp of `a` and `b` (the shortest-path sign `flip` applied to `b`) at `t ∈ [0, 1]` by
/// Eberly's half-angle method, `c = |a·b|` (`cos θ`), `h` the terms of `t` for `K` product
/// terms: with `m = (a + b')/|a + b'|` (`= slerp(½)`, `|a + b'|² = 2 + 2c` for unit inputs,
/// so `|a + b'| = 2cos(θ/2)`), slerp is `slerp(2t; a, m)` for `t ≤ ½` and
/// `slerp(2t − 1; m, b')` above, on an angle of at most π/4 with `y = 1 − cos(θ/2)`. The
/// result is rewritten in `a` and `b'` (`m = (a + b')·r`, `r = 1/(2cos(θ/2))`), so no
/// quaternion is selected or built: only the two coefficients. `cos(θ/2) = √((1 + c)/2)` is
/// one square root (then `y` needs no division: the reciprocal `r` is computed beside the
/// polynomials, off their path).
#[inline(always)]
fn half_angle_slerp<V: Vector, P: Precision, const K: usize>(
    a: [V; 4],
    b: [V; 4],
    c: V,
    flip: V,
    h: &HalfAngle<V, K>,
) -> [V; 4] {
    let one = c.splat_like(1.0);
    let cos_half = ((one + c) * c.splat_like(0.5)).sqrt();
    let y = one - cos_half;
    let r = P::recip(cos_half + cos_half);
    let lower = h.t.le(h.t.splat_like(0.5));
    let [s0, s1] = h.s;
    let [c0, c1] = &h.terms;
    let (f0, f1) = (ratio::<V, P, K>(s0, c0, y), ratio::<V, P, K>(s1, c1, y));
    let (f0r, f1r) = (f0 * r, f1 * r);
    let ca = V::select(lower, f0 + f1r, f0r);
    let cb = V::select(lower, f1r, f0r + f1);
    combine::<V, P>(a, ca, b, cb.flip_sign(flip))
}

#[derive(Clone, Copy)]
pub(crate) struct SlerpFast;

impl SlerpFast {
    /// [`half_angle_slerp`] with the 3-term fit, on `c = |a·b|` as it is (non-unit inputs
    /// are blended as they are).
    #[inline(always)]
    fn apply<V: Vector, P: Precision>(a: [V; 4], b: [V; 4], h: &HalfAngle<V, 3>) -> [V; 4] {
        let d = dot::<V, P>(a, b);
        half_angle_slerp::<V, P, 3>(a, b, d.abs(), shortest_path_sign(d), h)
    }
}

half_angle_interpolation!(SlerpFast, 3, FAST_A, FAST_B);

/// An interpolation with one `t` per element.
struct PerElement<'a, I> {
    a: Quats<'a>,
    b: Quats<'a>,
    t: &'a [f32],
    out: QuatsMut<'a>,
    _op: I,
}

impl<I: Interpolation> Kernel for PerElement<'_, I> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [ax, ay, az, aw] = self.a.c;
        let [bx, by, bz, bw] = self.b.c;
        lanes::map(
            s,
            [ax, ay, az, aw, bx, by, bz, bw, self.t],
            self.out.c,
            #[inline(always)]
            |[ax, ay, az, aw, bx, by, bz, bw, t]| {
                I::eval::<S::V, P>([ax, ay, az, aw], [bx, by, bz, bw], t)
            },
        );
    }
}

/// An interpolation with one `t` for the whole batch.
struct Uniform<'a, I> {
    a: Quats<'a>,
    b: Quats<'a>,
    t: f32,
    out: QuatsMut<'a>,
    _op: I,
}

impl<I: Interpolation> Kernel for Uniform<'_, I> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let [ax, ay, az, aw] = self.a.c;
        let [bx, by, bz, bw] = self.b.c;
        let u = I::prepare(self.t);
        lanes::map(
            s,
            [ax, ay, az, aw, bx, by, bz, bw],
            self.out.c,
            #[inline(always)]
            |[ax, ay, az, aw, bx, by, bz, bw]| {
                I::eval_uniform::<S::V, P>([ax, ay, az, aw], [bx, by, bz, bw], &u)
            },
        );
    }
}

impl Kernels {
    fn interpolate<I: Interpolation>(
        &self,
        op: I,
        a: Quats<'_>,
        b: Quats<'_>,
        t: &[f32],
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        expect_len("b", a.len(), b.len())?;
        expect_len("t", a.len(), t.len())?;
        expect_len("out", a.len(), out.len())?;
        self.run(PerElement { a, b, t, out, _op: op });
        Ok(())
    }

    fn interpolate_uniform<I: Interpolation>(
        &self,
        op: I,
        a: Quats<'_>,
        b: Quats<'_>,
        t: f32,
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        expect_len("b", a.len(), b.len())?;
        expect_len("out", a.len(), out.len())?;
        self.run(Uniform { a, b, t, out, _op: op });
        Ok(())
    }

    /// `out[i] = (1 − t[i])·a[i] + t[i]·b[i]`, component-wise: no normalisation and no sign
    /// flip (so `a` and `−a` interpolate through zero), as [`crate::reference::quat_lerp`].
    ///
    /// Exact at `t = 0` and `t = 1` for finite inputs; `t` outside `[0, 1]` extrapolates
    /// along the straight line. NaN in a component of `a`, `b` or in `t` gives NaN in that
    /// output component (all four for `t`). Any inputs are accepted (not only unit ones).
    /// Error: the deterministic mode is bit-identical to the reference's f32 instance (two
    /// products and a sum, ≤ 1.5·2⁻²³·(|(1 − t)·a| + |t·b|) per component); the fast mode
    /// fuses one product (same bound).
    ///
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn quat_lerp(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: &[f32],
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate(Lerp, a, b, t, out)
    }

    /// [`Kernels::quat_lerp`] with one `t` for every element.
    pub fn quat_lerp_uniform(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: f32,
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate_uniform(Lerp, a, b, t, out)
    }

    /// Normalised lerp along the shortest path, as [`crate::reference::quat_nlerp`]: with
    /// `b' = −b[i]` where `a[i]·b[i] < 0` and `b[i]` otherwise,
    /// `out[i] = normalize((1 − t[i])·a[i] + t[i]·b')`.
    ///
    /// Error ≤ 1e-6 absolute per component on unit inputs with `t ∈ [0, 1]`, where the sum
    /// has norm at least `1/√2`. Non-unit inputs are blended as they are, and the result is
    /// normalised. Outside `[0, 1]` `t` extrapolates along the line before normalising; where
    /// the sum vanishes (zero inputs, or extrapolating through the origin) the result is NaN,
    /// as it is for NaN in any input (every component). The normalisation has
    /// [`Kernels::quat_normalize`]'s range: sums with norm above about 1e18 or below 1e-18
    /// give the results documented there.
    ///
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn quat_nlerp(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: &[f32],
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate(Nlerp, a, b, t, out)
    }

    /// [`Kernels::quat_nlerp`] with one `t` for every element.
    pub fn quat_nlerp_uniform(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: f32,
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate_uniform(Nlerp, a, b, t, out)
    }

    /// Spherical linear interpolation of unit quaternions along the shortest path, at
    /// constant angular velocity, as [`crate::reference::quat_slerp`]: with `b'` the
    /// shortest-path sign of `b[i]` and `θ` the 4D angle between `a[i]` and `b'`,
    /// `out[i] = (sin((1 − t)θ)·a[i] + sin(tθ)·b') / sin θ`.
    ///
    /// - Method for `t ∈ [0, 1]`: [`Kernels::quat_slerp_fast`]'s, the angle halved and then
    ///   Eberly's product form for `sin(sθ)/sin θ`, here with four terms whose seven
    ///   coefficients are fitted to 2.8e-8 in exact arithmetic (below the f32 roundings of
    ///   the evaluation): no trigonometry, one square root and one reciprocal. For `t`
    ///   outside `[0, 1]` (or NaN), lane by lane, the trigonometric formula: `sin(uθ)/sin θ`
    ///   with `θ` from `atan2` of the same `sin θ` and the crate's `sin_cos`.
    /// - Safe near parallel: both methods stay accurate down to the smallest nonzero angle;
    ///   for `b = ±a` the coefficients are `(1 − t, t)` (the limit; within rounding of it for
    ///   `t ∈ [0, 1]`), so `b = −a` gives `a` (q and −q are one rotation).
    /// - Endpoints: exactly `a` at `t = 0` and exactly `b'` at `t = 1` (up to the sign of
    ///   zero components).
    /// - `t` outside `[0, 1]` extrapolates along the great circle (the formula above for any
    ///   `t`; the crate's `sin_cos` keeps its accuracy up to `|tθ| ≈ 1e4`). NaN in any
    ///   input (`t` included) gives NaN in every component.
    /// - Non-unit inputs are not normalised: `cos θ` is taken as `min(|a·b|, 1)` and the
    ///   coefficients are applied to the inputs as they are (a dot product ≥ 1 gives lerp).
    ///
    /// Error ≤ 2e-6 absolute per component against the f64 reference on unit inputs with
    /// `t ∈ [0, 1]`, both modes.
    ///
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn quat_slerp(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: &[f32],
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate(Slerp, a, b, t, out)
    }

    /// [`Kernels::quat_slerp`] with one `t` for every element.
    pub fn quat_slerp_uniform(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: f32,
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate_uniform(Slerp, a, b, t, out)
    }

    /// Fast approximate slerp of unit quaternions along the shortest path: no trigonometry,
    /// one square root and one reciprocal per element (correctly rounded in the deterministic
    /// mode; the reciprocal a refined estimate in the fast mode).
    ///
    /// Method, in the style of David Eberly's "A Fast and Accurate Algorithm for Computing
    /// SLERP" (2011, and its revised error analysis): the angle is halved first,
    /// `h = (a + b')/|a + b'|` (`|a + b'| = 2cos(θ/2)`, the square root), so that each half
    /// is an interpolation over
    /// at most π/4; there `sin(sθ)/sin θ` is Eberly's product-form polynomial of degree 3
    /// in `cos θ` and 7 in `s`, with its five coefficients fitted for the least maximum
    /// error on that range (8.2e-7, against 6.2e-6 for Eberly's own 3-term coefficients;
    /// see the fitting notes at `FAST_A` in the source). The two coefficients are then
    /// applied to `a` and `b'` directly; the result is not normalised again (its norm is
    /// within about 2e-6 of 1).
    ///
    /// Error ≤ 5e-6 absolute per component against the exact f64 slerp on unit inputs with
    /// `t ∈ [0, 1]` (shortest path), both modes. Exactly `a` at `t = 0`, exactly `b'` at
    /// `t = 1`, and `h` at `t = ½`; `b = −a` gives `a` (up to rounding). Outside `[0, 1]` the
    /// polynomial in `t` is continued: finite for finite `t`, close to slerp just past the
    /// ends but drifting off it (measured: within 2e-6 of slerp for `t ∈ [−0.1, 1.1]`, 7e-5
    /// on `[−0.5, 1.5]`, 4e-3 on `[−1, 2]`; use [`Kernels::quat_slerp`] to extrapolate). NaN
    /// in any input gives NaN in every component. Non-unit inputs are blended as they are.
    ///
    /// All batches must have the same length ([`Error::LengthMismatch`] otherwise, before
    /// anything is written).
    pub fn quat_slerp_fast(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: &[f32],
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate(SlerpFast, a, b, t, out)
    }

    /// [`Kernels::quat_slerp_fast`] with one `t` for every element.
    pub fn quat_slerp_fast_uniform(
        &self,
        a: Quats<'_>,
        b: Quats<'_>,
        t: f32,
        out: QuatsMut<'_>,
    ) -> Result<(), Error> {
        self.interpolate_uniform(SlerpFast, a, b, t, out)
    }
}
