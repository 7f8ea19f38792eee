//! Dual-quaternion skinning: the dual-quaternion palette from the matrix palette, and the
//! blend with the antipodality fix.

use super::skinning_streams::{
    Vec3Stream, Vec3StreamMut, chunk_of, load3, store3, validate_joints, validate_lengths,
};
use super::{PaletteDualQuat, PaletteMatrix};
use crate::dispatch::Kernel;
use crate::kernels::algebra::{cross, quat_dot, quat_mul, rotate};
use crate::kernels::quat_matrix::mat3_to_quat;
use crate::lanes::{self, MAX_LANES, Precision, Simd, Vector};
use crate::soa::expect_len;
use crate::{Error, Kernels};
use core::mem::MaybeUninit;

/// The dual-quaternion palette of a matrix palette: `dual_quats[j] = r + ε·½(0, t)·r` with
/// `r` the unit quaternion of `palette[j]`'s linear part (branch-free Shepperd, `w ≥ 0`, as
/// [`Kernels::mat3_to_quat`]) and `t` its translation — the batched
/// [`reference::dual_quat_palette`](crate::reference::dual_quat_palette).
///
/// The palette must be rigid for the records to carry its rotations: a dual quaternion
/// cannot represent scale or shear, and they are not factored out first. A scaled or sheared
/// entry gives a unit dual quaternion with the entry's translation but a distorted rotation,
/// even for a uniform positive scale, since the `1 + trace` of the matrix → quaternion
/// formula does not scale with the matrix: `2·Rz(90°)` gives the real part
/// `(0, 0, 0.8, 0.6)`, 106.3° about z, and `0.5·Rz(90°)` gives `(0, 0, 0.5547, 0.8321)`,
/// 67.4°; only rotations by 0 or π come through a positive uniform scale unchanged. Skin with
/// [`LbsJob`](super::LbsJob) if the palette scales, or remove the scale first.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] naming `"dual_quats"` if it is not as long as `palette`.
///
/// NaN entries give NaN records. Error bound against the f64 reference on rigid palettes,
/// both modes: ≤ 1e-6 absolute on the real part, ≤ 1e-6·(1 + |t|) on the dual part.
#[derive(Debug)]
pub struct DualQuatPaletteJob<'a> {
    /// The matrix palette.
    pub palette: &'a [PaletteMatrix],
    /// Output: one dual quaternion per palette entry.
    pub dual_quats: &'a mut [PaletteDualQuat],
}

impl DualQuatPaletteJob<'_> {
    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        expect_len("dual_quats", self.palette.len(), self.dual_quats.len())
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        kernels.run(DqPalette { job: self });
        Ok(())
    }
}

struct DqPalette<'a> {
    job: DualQuatPaletteJob<'a>,
}

impl Kernel for DqPalette<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let DualQuatPaletteJob { palette, dual_quats } = self.job;
        let n = palette.len().min(dual_quats.len());
        let mut i = 0;
        while i < n {
            let end = if n - i > S::LANES { i + S::LANES } else { n };
            // Records to lanes (joint count work, not vertex count: plain copies suffice).
            let mut buf = [[0.0f32; MAX_LANES]; 12];
            for (l, r) in palette.get(i..end).unwrap_or_default().iter().enumerate() {
                for (b, x) in buf.iter_mut().zip(&r.0) {
                    if let Some(b) = b.get_mut(l) {
                        *b = *x;
                    }
                }
            }
            let mut m = [s.splat(0.0); 12];
            for (v, b) in m.iter_mut().zip(&buf) {
                *v = s.load(b);
            }
            let [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz] = m;
            let q = mat3_to_quat::<S::V, P>([m00, m10, m20, m01, m11, m21, m02, m12, m22]);
            let half = s.splat(0.5);
            let d = quat_mul([tx, ty, tz, s.splat(0.0)], q);
            let out = [q[0], q[1], q[2], q[3], d[0] * half, d[1] * half, d[2] * half, d[3] * half];
            let mut ob = [[0.0f32; MAX_LANES]; 8];
            for (b, v) in ob.iter_mut().zip(out) {
                s.store(v, b);
            }
            for (l, r) in dual_quats.get_mut(i..end).unwrap_or_default().iter_mut().enumerate() {
                for (x, b) in r.0.iter_mut().zip(&ob) {
                    *x = b.get(l).copied().unwrap_or(0.0);
                }
            }
            i = end;
        }
    }
}

/// Dual-quaternion skinning (Kavan et al.) with `K` influences per vertex (any `K ≥ 1`,
/// specialised at compile time), the batched
/// [`reference::skin_dqs`](crate::reference::skin_dqs) extended to `K` slots.
///
/// For vertex `v` with joint indices `jₖ`, weights `wₖ` and `σₖ = palette[jₖ]`:
///
/// ```text
/// pivot = σ of the slot with the largest weight (the lowest such slot on ties; slot 0 if
///         the weights are NaN)
/// sₖ    = −1 if pivot.real · σₖ.real < 0, else +1   (antipodality fix: σ and −σ are the
///                                                    same transform; align to the pivot)
/// b     = Σₖ (sₖ wₖ) · σₖ                           (slot order)
/// r, d  = b.real / |b.real|, b.dual / |b.real|
/// p'    = r p r* + 2·vec(d r*)                      (rotation, then translation)
/// n'    = r n r*,  t' = r t r*                      (normals and tangents: rotation only)
/// ```
///
/// The blend is rigid, so lengths and angles are kept (no candy-wrapper collapse at large
/// twists) and unit normals stay unit. (`2·vec(d r*)` ignores `d`'s component along `r`,
/// which is what the reference's normalisation removes.) Only rotation and translation are
/// skinned; see [`DualQuatPaletteJob`] for scale.
///
/// Weights are used as given (not renormalised), but the normalisation divides out any
/// common positive factor. A blend with a zero real part (all weights 0, or weights that
/// cancel) gives NaN, as do NaN weights, positions or palette entries; nothing panics.
///
/// # Errors (from [`validate`](Self::validate), checked in this order, before anything is
/// written)
/// - [`Error::InvalidArgument`] if `K == 0`;
/// - [`Error::LengthMismatch`] if any of `out_positions`, `normals`, `out_normals`,
///   `tangents`, `out_tangents`, `joints[k]`, `weights[k]` (named so, slots in order) does
///   not have one element per position;
/// - [`Error::JointIndexOutOfRange`] for the first vertex (then slot) whose joint index is
///   not below `palette.len()`.
///
/// Error bound against the f64 reference, both modes, for unit palettes and weights summing
/// to 1: ≤ 2e-6·(|p| + |t|max) per position component, ≤ 2e-6 per unit normal component
/// (except where the blend's real part nearly vanishes, where DQS itself is ill-conditioned).
#[derive(Debug)]
pub struct DqsJob<'a, const K: usize> {
    /// The dual-quaternion palette (unit dual quaternions).
    pub palette: &'a [PaletteDualQuat],
    /// Joint indices, one slice per influence slot.
    pub joints: [&'a [u16]; K],
    /// Weights, one slice per influence slot.
    pub weights: [&'a [f32]; K],
    /// Bind-pose positions.
    pub positions: Vec3Stream<'a>,
    /// Skinned positions.
    pub out_positions: Vec3StreamMut<'a>,
    /// Bind-pose normals and where to write the skinned ones.
    pub normals: Option<(Vec3Stream<'a>, Vec3StreamMut<'a>)>,
    /// Bind-pose tangents and where to write the skinned ones.
    pub tangents: Option<(Vec3Stream<'a>, Vec3StreamMut<'a>)>,
}

impl<'a, const K: usize> DqsJob<'a, K> {
    /// A job skinning positions only.
    pub fn new(
        palette: &'a [PaletteDualQuat],
        joints: [&'a [u16]; K],
        weights: [&'a [f32]; K],
        positions: impl Into<Vec3Stream<'a>>,
        out_positions: impl Into<Vec3StreamMut<'a>>,
    ) -> Self {
        DqsJob {
            palette,
            joints,
            weights,
            positions: positions.into(),
            out_positions: out_positions.into(),
            normals: None,
            tangents: None,
        }
    }

    /// The same job, also skinning normals.
    pub fn with_normals(
        self,
        normals: impl Into<Vec3Stream<'a>>,
        out: impl Into<Vec3StreamMut<'a>>,
    ) -> Self {
        DqsJob { normals: Some((normals.into(), out.into())), ..self }
    }

    /// The same job, also skinning tangents.
    pub fn with_tangents(
        self,
        tangents: impl Into<Vec3Stream<'a>>,
        out: impl Into<Vec3StreamMut<'a>>,
    ) -> Self {
        DqsJob { tangents: Some((tangents.into(), out.into())), ..self }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        validate_lengths(
            &self.positions,
            &self.out_positions,
            self.normals.as_ref(),
            self.tangents.as_ref(),
            &self.joints,
            &self.weights,
        )?;
        validate_joints(self.palette.len(), &self.joints)
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        kernels.run(Dqs { job: self });
        Ok(())
    }
}

struct Dqs<'a, const K: usize> {
    job: DqsJob<'a, K>,
}

impl<const K: usize> Kernel for Dqs<'_, K> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        use Vec3Stream::Soa as In;
        use Vec3StreamMut::Soa as Out;
        let DqsJob { palette, joints, weights, positions, out_positions, normals, tangents } =
            self.job;
        // SoA streams (the fast path): one chunk loop over plain slices per combination of
        // streams; anything strided takes the general loop.
        match (positions, out_positions, normals, tangents) {
            (In(p), Out(op), None, None) => {
                lanes::map_skin(
                    s,
                    &joints,
                    &weights,
                    p.c,
                    op.c,
                    #[inline(always)]
                    |j, w, p| {
                        let [r, d] = blend::<S, P, K>(s, palette, j, w);
                        transform_point(r, d, p)
                    },
                );
            }
            (In(p), Out(op), Some((In(n), Out(on))), None)
            | (In(p), Out(op), None, Some((In(n), Out(on)))) => {
                let ([px, py, pz], [nx, ny, nz]) = (p.c, n.c);
                let ([a, b, c], [d, e, f]) = (op.c, on.c);
                lanes::map_skin(
                    s,
                    &joints,
                    &weights,
                    [px, py, pz, nx, ny, nz],
                    [a, b, c, d, e, f],
                    #[inline(always)]
                    |j, w, [x, y, z, u, v, t]| {
                        let [r, d] = blend::<S, P, K>(s, palette, j, w);
                        let [a, b, c] = transform_point(r, d, [x, y, z]);
                        let [d, e, f] = rotate(r, [u, v, t]);
                        [a, b, c, d, e, f]
                    },
                );
            }
            (In(p), Out(op), Some((In(n), Out(on))), Some((In(t), Out(ot)))) => {
                let ([px, py, pz], [nx, ny, nz], [tx, ty, tz]) = (p.c, n.c, t.c);
                let ([a, b, c], [d, e, f], [g, h, k]) = (op.c, on.c, ot.c);
                lanes::map_skin(
                    s,
                    &joints,
                    &weights,
                    [px, py, pz, nx, ny, nz, tx, ty, tz],
                    [a, b, c, d, e, f, g, h, k],
                    #[inline(always)]
                    |j, w, [x, y, z, u, v, t, q, o, m]| {
                        let [r, d] = blend::<S, P, K>(s, palette, j, w);
                        let [a, b, c] = transform_point(r, d, [x, y, z]);
                        let [d, e, f] = rotate(r, [u, v, t]);
                        let [g, h, k] = rotate(r, [q, o, m]);
                        [a, b, c, d, e, f, g, h, k]
                    },
                );
            }
            (positions, mut out_positions, mut normals, mut tangents) => {
                let n = positions.len();
                let mut i = 0;
                while i < n {
                    let end = if n - i > S::LANES { i + S::LANES } else { n };
                    let j = chunk_of(&joints, i, end);
                    let w = chunk_of(&weights, i, end);
                    let [r, d] = blend::<S, P, K>(s, palette, &j, &w);
                    let p = load3(s, &positions, i, end);
                    store3(s, &mut out_positions, i, end, transform_point(r, d, p));
                    if let Some((src, dst)) = &mut normals {
                        let v = load3(s, src, i, end);
                        store3(s, dst, i, end, rotate(r, v));
                    }
                    if let Some((src, dst)) = &mut tangents {
                        let v = load3(s, src, i, end);
                        store3(s, dst, i, end, rotate(r, v));
                    }
                    i = end;
                }
            }
        }
    }
}

/// The blended, normalised dual quaternion of one chunk: `[real, dual]`, each `[x, y, z, w]`.
#[inline(always)]
fn blend<S: Simd, P: Precision, const K: usize>(
    s: S,
    palette: &[PaletteDualQuat],
    joints: &[&[u16]; K],
    weights: &[&[f32]; K],
) -> [[S::V; 4]; 2] {
    let zero = s.splat(0.0);
    let mut slots = [const { MaybeUninit::uninit() }; K];
    let dq = lanes::gather_dual_quat_slots(s, palette, joints, &mut slots);
    let mut w = [zero; K];
    for (w, x) in w.iter_mut().zip(weights) {
        *w = s.load(x);
    }
    // The pivot: the first slot with the largest weight (`>` keeps the earlier one on ties
    // and when a weight is NaN).
    let mut best = w[0];
    let mut pivot = [dq[0][0], dq[0][1], dq[0][2], dq[0][3]];
    // Slices, not `.skip(1)`: the skip's first step is an out-of-line `Zip::nth` call,
    // around which every live vector register was spilled and reloaded.
    let (rest, rest_w) = (dq.get(1..).unwrap_or_default(), w.get(1..).unwrap_or_default());
    for (x, w) in rest.iter().zip(rest_w) {
        let m = best.lt(*w);
        best = S::V::select(m, *w, best);
        for (p, x) in pivot.iter_mut().zip(x) {
            *p = S::V::select(m, *x, *p);
        }
    }
    let mut acc = [zero; 8];
    for (k, (x, w)) in dq.iter().zip(&w).enumerate() {
        let flip = quat_dot(pivot, [x[0], x[1], x[2], x[3]]).lt(zero);
        let w = S::V::select(flip, -*w, *w);
        for (a, x) in acc.iter_mut().zip(x) {
            *a = if k == 0 { w * *x } else { P::mul_add(w, *x, *a) };
        }
    }
    let [rx, ry, rz, rw, dx, dy, dz, dw] = acc;
    let inv = P::rsqrt(quat_dot([rx, ry, rz, rw], [rx, ry, rz, rw]));
    [[rx * inv, ry * inv, rz * inv, rw * inv], [dx * inv, dy * inv, dz * inv, dw * inv]]
}

/// `r p r* + t` with `t = 2·vec(d r*) = 2·(r_w d_v − d_w r_v + r_v × d_v)` (`r` unit).
#[inline(always)]
fn transform_point<V: Vector>(r: [V; 4], d: [V; 4], p: [V; 3]) -> [V; 3] {
    let (rv, dv) = ([r[0], r[1], r[2]], [d[0], d[1], d[2]]);
    let c = cross(rv, dv);
    let (rw, dw) = (r[3], d[3]);
    let t = [
        rw * dv[0] - dw * rv[0] + c[0],
        rw * dv[1] - dw * rv[1] + c[1],
        rw * dv[2] - dw * rv[2] + c[2],
    ];
    let q = rotate(r, p);
    [q[0] + (t[0] + t[0]), q[1] + (t[1] + t[1]), q[2] + (t[2] + t[2])]
}
