//! Linear blend skinning of positions, normals and tangents, specialised per influence count.

use super::PaletteMatrix;
use super::skinning_streams::{
    Vec3Stream, Vec3StreamMut, chunk_of, load3, store3, validate_joints, validate_lengths,
};
use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::{Error, Kernels};

/// Linear blend skinning with `K` influences per vertex (any `K ≥ 1`; specialised at compile
/// time, the common ones being 1, 2, 3, 4 and 8).
///
/// For vertex `v` with joint indices `jₖ = joints[k][v]` and weights `wₖ = weights[k][v]`:
///
/// ```text
/// B  = Σₖ wₖ · palette[jₖ]               (the blended 3×4 affine [A | t], slot order)
/// p' = A p + t                            (positions)
/// t' = A t                                (tangents: directions, no translation)
/// n' = Σₖ wₖ · normal_palette[jₖ] · n     (normals, with a normal palette)
/// n' = A n                                (normals, without one)
/// ```
///
/// This is [`reference::skin_lbs`](crate::reference::skin_lbs) (`Σₖ wₖ·(Mₖ p)` and
/// `Σₖ wₖ·(Nₖ n)` with `Nₖ = (Aₖ⁻¹)ᵀ`) up to rounding, blending the matrices first. With a
/// normal palette from [`SkinningPaletteJob`](super::SkinningPaletteJob) the normals match
/// the reference for any palette. Without one, normals use the palette's own linear parts,
/// which equals the reference when every palette matrix is rigid (rotation and translation
/// only: `(R⁻¹)ᵀ = R`); under uniform scale `s` a joint's normals come out scaled by `s²`
/// instead of `1/s` (the same direction), and under non-uniform scale or shear their
/// direction is wrong, so give the normal palette then. Normals are **not** normalised,
/// like the reference's.
///
/// Weights are used as given: **not** renormalised (weights that do not sum to 1 scale the
/// result), zero weights contribute nothing for finite palettes. NaN weights, positions or
/// palette entries give NaN outputs for the vertices they touch; nothing panics.
///
/// Streams: SoA component slices (the fast path) or strided AoS ([`Vec3Stream`]); joint
/// indices and weights are SoA, one slice per influence slot.
///
/// # Errors (from [`validate`](Self::validate), checked in this order, before anything is
/// written)
/// - [`Error::InvalidArgument`] if `K == 0`;
/// - [`Error::LengthMismatch`] if any of `out_positions`, `normals`, `out_normals`,
///   `tangents`, `out_tangents`, `joints[k]`, `weights[k]` (named so, slots in order) does
///   not have one element per position;
/// - [`Error::LengthMismatch`] naming `"normal_palette"` if it is given and not as long as
///   `palette`;
/// - [`Error::JointIndexOutOfRange`] for the first vertex (then slot) whose joint index is
///   not below `palette.len()` (also for weight-0 slots: glTF puts joint 0 there).
///
/// Error bound against the f64 reference, both modes: per component ≤ 1e-6 ·
/// `Σₖ |wₖ|·(‖Aₖ‖·|p|₁ + |tₖ|)` (the sum of the absolute terms; the same with `Nₖ` and
/// without `tₖ` for normals and tangents).
#[derive(Debug)]
pub struct LbsJob<'a, const K: usize> {
    /// The skinning palette.
    pub palette: &'a [PaletteMatrix],
    /// The normal palette (same length), used for normals when given.
    pub normal_palette: Option<&'a [PaletteMatrix]>,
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
    /// Bind-pose tangents and where to write the skinned ones (the `xyz` of glTF's
    /// `TANGENT`; its `w` handedness is unchanged by skinning).
    pub tangents: Option<(Vec3Stream<'a>, Vec3StreamMut<'a>)>,
}

impl<'a, const K: usize> LbsJob<'a, K> {
    /// A job skinning positions only.
    pub fn new(
        palette: &'a [PaletteMatrix],
        joints: [&'a [u16]; K],
        weights: [&'a [f32]; K],
        positions: impl Into<Vec3Stream<'a>>,
        out_positions: impl Into<Vec3StreamMut<'a>>,
    ) -> Self {
        LbsJob {
            palette,
            normal_palette: None,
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
        LbsJob { normals: Some((normals.into(), out.into())), ..self }
    }

    /// The same job, also skinning tangents.
    pub fn with_tangents(
        self,
        tangents: impl Into<Vec3Stream<'a>>,
        out: impl Into<Vec3StreamMut<'a>>,
    ) -> Self {
        LbsJob { tangents: Some((tangents.into(), out.into())), ..self }
    }

    /// The same job, transforming normals by the normal palette.
    pub fn with_normal_palette(self, normal_palette: &'a [PaletteMatrix]) -> Self {
        LbsJob { normal_palette: Some(normal_palette), ..self }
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
        if let Some(np) = self.normal_palette {
            crate::soa::expect_len("normal_palette", self.palette.len(), np.len())?;
        }
        validate_joints(self.palette.len(), &self.joints)
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        kernels.run(Lbs { job: self });
        Ok(())
    }
}

struct Lbs<'a, const K: usize> {
    job: LbsJob<'a, K>,
}

impl<const K: usize> Kernel for Lbs<'_, K> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        use Vec3Stream::Soa as In;
        use Vec3StreamMut::Soa as Out;
        let LbsJob {
            palette,
            normal_palette,
            joints,
            weights,
            positions,
            out_positions,
            normals,
            tangents,
        } = self.job;
        let normals_given = normals.is_some();
        // SoA streams (the fast path): one chunk loop over plain slices per combination of
        // streams; anything strided takes the general loop. Normals go through
        // `normal_palette` where there is one; that test sits outside the chunk loops (one
        // loop per case): inside, the blended matrix's twelve registers were spilled around
        // the branch and reloaded.
        match (positions, out_positions, normals, tangents) {
            (In(p), Out(op), None, None) => {
                lanes::map_skin(
                    s,
                    &joints,
                    &weights,
                    p.c,
                    op.c,
                    #[inline(always)]
                    |j, w, [x, y, z]| {
                        let m = s.blend_matrices::<P, K>(palette, j, w);
                        transform_point::<S::V, P>(&m, [x, y, z])
                    },
                );
            }
            (In(p), Out(op), Some((In(v), Out(ov))), None)
            | (In(p), Out(op), None, Some((In(v), Out(ov)))) => {
                let ([px, py, pz], [vx, vy, vz]) = (p.c, v.c);
                let ([a, b, c], [d, e, f]) = (op.c, ov.c);
                let (inputs, outputs) = ([px, py, pz, vx, vy, vz], [a, b, c, d, e, f]);
                // Tangents alone always take `palette`; normals take `normal_palette`.
                let np = if normals_given { normal_palette } else { None };
                match np {
                    None => lanes::map_skin(
                        s,
                        &joints,
                        &weights,
                        inputs,
                        outputs,
                        #[inline(always)]
                        |j, w, x| point_vector::<S, P, K>(s, palette, j, w, x),
                    ),
                    Some(np) => lanes::map_skin(
                        s,
                        &joints,
                        &weights,
                        inputs,
                        outputs,
                        #[inline(always)]
                        |j, w, x| point_normal::<S, P, K>(s, palette, np, j, w, x).0,
                    ),
                }
            }
            (In(p), Out(op), Some((In(n), Out(on))), Some((In(t), Out(ot)))) => {
                let ([px, py, pz], [nx, ny, nz], [tx, ty, tz]) = (p.c, n.c, t.c);
                let ([a, b, c], [d, e, f], [g, h, k]) = (op.c, on.c, ot.c);
                let inputs = [px, py, pz, nx, ny, nz, tx, ty, tz];
                let outputs = [a, b, c, d, e, f, g, h, k];
                match normal_palette {
                    None => lanes::map_skin(
                        s,
                        &joints,
                        &weights,
                        inputs,
                        outputs,
                        #[inline(always)]
                        |j, w, [x, y, z, u, v, t, q, r, o]| {
                            let m = s.blend_matrices::<P, K>(palette, j, w);
                            let [a, b, c] = transform_point::<S::V, P>(&m, [x, y, z]);
                            let [d, e, f] = transform_vector::<S::V, P>(&m, [u, v, t]);
                            let [g, h, k] = transform_vector::<S::V, P>(&m, [q, r, o]);
                            [a, b, c, d, e, f, g, h, k]
                        },
                    ),
                    Some(np) => lanes::map_skin(
                        s,
                        &joints,
                        &weights,
                        inputs,
                        outputs,
                        #[inline(always)]
                        |j, w, [x, y, z, u, v, t, q, r, o]| {
                            let ([a, b, c, d, e, f], m) =
                                point_normal::<S, P, K>(s, palette, np, j, w, [x, y, z, u, v, t]);
                            let [g, h, k] = transform_vector::<S::V, P>(&m, [q, r, o]);
                            [a, b, c, d, e, f, g, h, k]
                        },
                    ),
                }
            }
            (positions, mut out_positions, mut normals, mut tangents) => {
                let n = positions.len();
                let mut i = 0;
                while i < n {
                    let end = if n - i > S::LANES { i + S::LANES } else { n };
                    let j = chunk_of(&joints, i, end);
                    let w = chunk_of(&weights, i, end);
                    let m = s.blend_matrices::<P, K>(palette, &j, &w);
                    let p = load3(s, &positions, i, end);
                    store3(s, &mut out_positions, i, end, transform_point::<S::V, P>(&m, p));
                    if let Some((src, dst)) = &mut normals {
                        let v = load3(s, src, i, end);
                        let r = match normal_palette {
                            Some(np) => transform_vector::<S::V, P>(
                                &s.blend_matrices::<P, K>(np, &j, &w),
                                v,
                            ),
                            None => transform_vector::<S::V, P>(&m, v),
                        };
                        store3(s, dst, i, end, r);
                    }
                    if let Some((src, dst)) = &mut tangents {
                        let v = load3(s, src, i, end);
                        store3(s, dst, i, end, transform_vector::<S::V, P>(&m, v));
                    }
                    i = end;
                }
            }
        }
    }
}

/// One chunk's positions and one vector stream, both through the blend of `palette`.
#[inline(always)]
fn point_vector<S: Simd, P: Precision, const K: usize>(
    s: S,
    palette: &[PaletteMatrix],
    j: &[&[u16]; K],
    w: &[&[f32]; K],
    [x, y, z, u, v, t]: [S::V; 6],
) -> [S::V; 6] {
    let m = s.blend_matrices::<P, K>(palette, j, w);
    let [a, b, c] = transform_point::<S::V, P>(&m, [x, y, z]);
    let [d, e, f] = transform_vector::<S::V, P>(&m, [u, v, t]);
    [a, b, c, d, e, f]
}

/// One chunk's positions through the blend of `palette` and normals through that of
/// `normal_palette`; also returns the first blend (for tangents).
#[inline(always)]
fn point_normal<S: Simd, P: Precision, const K: usize>(
    s: S,
    palette: &[PaletteMatrix],
    normal_palette: &[PaletteMatrix],
    j: &[&[u16]; K],
    w: &[&[f32]; K],
    [x, y, z, u, v, t]: [S::V; 6],
) -> ([S::V; 6], [S::V; 12]) {
    let m = s.blend_matrices::<P, K>(palette, j, w);
    let [a, b, c] = transform_point::<S::V, P>(&m, [x, y, z]);
    let n = s.blend_matrices::<P, K>(normal_palette, j, w);
    let [d, e, f] = transform_vector::<S::V, P>(&n, [u, v, t]);
    ([a, b, c, d, e, f], m)
}

/// `A p + t` for the affine `m` (column-major, translation last), each row summed left to
/// right then the translation added, as in `affine_mul`.
#[inline(always)]
pub(super) fn transform_point<V: Vector, P: Precision>(m: &[V; 12], p: [V; 3]) -> [V; 3] {
    let [m00, m10, m20, m01, m11, m21, m02, m12, m22, tx, ty, tz] = *m;
    let [x, y, z] = p;
    [
        P::mul_add(m02, z, P::mul_add(m01, y, m00 * x)) + tx,
        P::mul_add(m12, z, P::mul_add(m11, y, m10 * x)) + ty,
        P::mul_add(m22, z, P::mul_add(m21, y, m20 * x)) + tz,
    ]
}

/// `A v` for the linear part of `m`.
#[inline(always)]
pub(super) fn transform_vector<V: Vector, P: Precision>(m: &[V; 12], v: [V; 3]) -> [V; 3] {
    let [m00, m10, m20, m01, m11, m21, m02, m12, m22, ..] = *m;
    let [x, y, z] = v;
    [
        P::mul_add(m02, z, P::mul_add(m01, y, m00 * x)),
        P::mul_add(m12, z, P::mul_add(m11, y, m10 * x)),
        P::mul_add(m22, z, P::mul_add(m21, y, m20 * x)),
    ]
}
