//! Skinning: linear blend and dual-quaternion skinning of points and normals.
//!
//! Every vertex has up to [`MAX_INFLUENCES`] influences ([`Influences`]): four joint indices
//! into the skinning palette (matrices from [`skinning_palette`](super::skinning_palette) for
//! [`skin_lbs`], their dual quaternions from [`dual_quat_palette`] for [`skin_dqs`]) and four
//! weights. Unused slots carry weight 0, but their joint index must still be a valid palette
//! index (glTF stores `0` there). Weights are used exactly as given: they are **not**
//! renormalised, so with [`skin_lbs`] weights that do not sum to 1 scale the result (with
//! [`skin_dqs`] a common factor cancels in its normalisation step), and NaN weights give NaN
//! outputs.
//!
//! All slices are AoS, one entry per vertex. Every structural check (lengths, joint indices)
//! is done before anything is written; a failing call leaves the outputs untouched.

use super::{
    DualQuat, Float, Mat4, Quat, Vec3, affine_linear, affine_translation, normal_matrix,
    transform_point3,
};
use crate::Error;

/// The number of influence slots per vertex.
pub const MAX_INFLUENCES: usize = 4;

/// The joints influencing one vertex and their weights, slot by slot: slot `k` blends the
/// palette entry `joints[k]` with weight `weights[k]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Influences<F> {
    /// Palette indices, one per slot (each must be `< palette.len()`, also for weight 0).
    pub joints: [u16; MAX_INFLUENCES],
    /// Weights, one per slot; used as given (not renormalised).
    pub weights: [F; MAX_INFLUENCES],
}

impl<F: Float> Influences<F> {
    /// Influences with these joints and weights.
    pub const fn new(joints: [u16; MAX_INFLUENCES], weights: [F; MAX_INFLUENCES]) -> Self {
        Influences { joints, weights }
    }

    /// A single influence: `joint` with weight 1 in slot 0; the other slots name joint 0 with
    /// weight 0.
    pub fn single(joint: u16) -> Self {
        let o = F::ZERO;
        Influences { joints: [joint, 0, 0, 0], weights: [F::ONE, o, o, o] }
    }
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), Error> {
    if expected == found { Ok(()) } else { Err(Error::LengthMismatch { what, expected, found }) }
}

/// The checks shared by the skinning functions: all per-vertex slices as long as
/// `positions`, then every joint index (vertex by vertex, slot by slot) below `palette_len`.
fn validate<F: Float>(
    palette_len: usize,
    positions: usize,
    normals: usize,
    influences: &[Influences<F>],
    out_positions: usize,
    out_normals: usize,
) -> Result<(), Error> {
    check_len("normals", positions, normals)?;
    check_len("influences", positions, influences.len())?;
    check_len("out_positions", positions, out_positions)?;
    check_len("out_normals", positions, out_normals)?;
    for (vertex, inf) in influences.iter().enumerate() {
        for (influence, &j) in inf.joints.iter().enumerate() {
            let joint = usize::from(j);
            if joint >= palette_len {
                return Err(Error::JointIndexOutOfRange { vertex, influence, joint });
            }
        }
    }
    Ok(())
}

/// Linear blend skinning of points and normals. For each vertex with influences
/// `(jₖ, wₖ)`, `Mₖ = palette[jₖ]` and `Nₖ = (Aₖ⁻¹)ᵀ` the normal matrix of `Mₖ`'s linear part
/// `Aₖ` ([`normal_matrix`]):
///
/// ```text
/// p' = Σₖ wₖ · (Mₖ p)        (points: w = 1, translation applies)
/// n' = Σₖ wₖ · (Nₖ n)        (normals: inverse transpose, translation ignored)
/// ```
///
/// The inverse transpose keeps each joint's normal perpendicular to its transformed
/// tangents also under non-uniform scale or shear; for rigid palettes `Nₖ = Aₖ`. The
/// normals are **not** normalised. Weights are used as given (not renormalised; zero
/// weights contribute exactly nothing for finite inputs). A palette matrix with a singular
/// linear part gives infinite or NaN normals for its vertices; NaN inputs give NaN outputs.
/// (A fast path may blend the matrices first, `(Σ wₖ Mₖ) p`, which is the same up to
/// rounding.)
///
/// Errors (checked in this order, before anything is written):
/// - `normals`, `influences`, `out_positions` or `out_normals` not as long as `positions`
///   → [`Error::LengthMismatch`] naming the argument;
/// - a joint index `≥ palette.len()` in any slot → [`Error::JointIndexOutOfRange`] naming
///   the first such vertex and slot.
pub fn skin_lbs<F: Float>(
    palette: &[Mat4<F>],
    positions: &[Vec3<F>],
    normals: &[Vec3<F>],
    influences: &[Influences<F>],
    out_positions: &mut [Vec3<F>],
    out_normals: &mut [Vec3<F>],
) -> Result<(), Error> {
    validate(
        palette.len(),
        positions.len(),
        normals.len(),
        influences,
        out_positions.len(),
        out_normals.len(),
    )?;
    for (v, inf) in influences.iter().enumerate() {
        let (p, n) = (positions[v], normals[v]);
        let mut sum_p = Vec3::zero();
        let mut sum_n = Vec3::zero();
        for k in 0..MAX_INFLUENCES {
            let m = &palette[usize::from(inf.joints[k])];
            let w = inf.weights[k];
            sum_p = sum_p + transform_point3(m, p) * w;
            sum_n = sum_n + normal_matrix(&affine_linear(m)).mul_vec3(n) * w;
        }
        out_positions[v] = sum_p;
        out_normals[v] = sum_n;
    }
    Ok(())
}

/// The unit dual quaternion of a rigid palette matrix `[[R, t], [0, 1]]`: rotation
/// [`Quat::from_mat3`]`(R)` (which picks `w ≥ 0`) followed by translation `t`, via
/// [`DualQuat::from_rotation_translation`]. Precondition (not checked): `R` is a rotation.
/// Scale and shear are not representable and are not factored out: a scaled or sheared `R`
/// gives a unit dual quaternion with translation `t` but a distorted rotation, even for a
/// uniform positive scale (`2·Rz(90°)` gives the rotation by 106.3° about z, `0.5·Rz(90°)`
/// 67.4°; see [`Quat::from_mat3`]).
pub fn dual_quat_from_rigid<F: Float>(m: &Mat4<F>) -> DualQuat<F> {
    DualQuat::from_rotation_translation(Quat::from_mat3(&affine_linear(m)), affine_translation(m))
}

/// Converts a rigid matrix palette into a dual-quaternion palette for [`skin_dqs`]:
/// `out[i] = dual_quat_from_rigid(&palette[i])`, with the same precondition as
/// [`dual_quat_from_rigid`].
///
/// Errors (before anything is written): `out.len() != palette.len()` →
/// [`Error::LengthMismatch`] naming `"out"`.
pub fn dual_quat_palette<F: Float>(
    palette: &[Mat4<F>],
    out: &mut [DualQuat<F>],
) -> Result<(), Error> {
    check_len("out", palette.len(), out.len())?;
    for (o, m) in out.iter_mut().zip(palette) {
        *o = dual_quat_from_rigid(m);
    }
    Ok(())
}

/// The slot with the largest weight (the lowest such slot on ties; slot 0 if every weight is
/// NaN): the pivot DQS aligns the other influences' signs to.
fn strongest_slot<F: Float>(weights: &[F; MAX_INFLUENCES]) -> usize {
    let mut best = 0;
    for k in 1..MAX_INFLUENCES {
        if weights[k] > weights[best] {
            best = k;
        }
    }
    best
}

/// Dual-quaternion skinning of points and normals (Kavan et al.). For each vertex with
/// influences `(jₖ, wₖ)` and `σₖ = palette[jₖ]` (unit dual quaternions of rigid transforms):
///
/// ```text
/// pivot = σ of the slot with the largest weight (lowest slot on ties)
/// sₖ    = −1 if pivot.real · σₖ.real < 0, else +1     (antipodality: σ and −σ are the same
///                                                        transform; align to the pivot)
/// b     = normalize(Σₖ wₖ · sₖ · σₖ)                   (DualQuat::normalize)
/// p'    = b.transform_point(p),   n' = b.transform_vector(n)
/// ```
///
/// The blend is a rigid transform, so lengths and angles are preserved (no "candy-wrapper"
/// collapse of linear blending at large twists), and normals are rotated (still unit if the
/// input was). Only rotation and translation are skinned: scale is not representable.
///
/// Weights are used as given (not renormalised), but the normalisation step divides out any
/// common positive factor, so unlike [`skin_lbs`] the result does not change when all
/// weights are scaled. Weights whose blend has a zero real part (for example all weights 0)
/// give NaN outputs, as do NaN weights or NaN palette entries; nothing panics.
///
/// Errors: the same checks, in the same order, as [`skin_lbs`], before anything is
/// written.
pub fn skin_dqs<F: Float>(
    palette: &[DualQuat<F>],
    positions: &[Vec3<F>],
    normals: &[Vec3<F>],
    influences: &[Influences<F>],
    out_positions: &mut [Vec3<F>],
    out_normals: &mut [Vec3<F>],
) -> Result<(), Error> {
    validate(
        palette.len(),
        positions.len(),
        normals.len(),
        influences,
        out_positions.len(),
        out_normals.len(),
    )?;
    for (v, inf) in influences.iter().enumerate() {
        let pivot = palette[usize::from(inf.joints[strongest_slot(&inf.weights)])];
        let mut blend = DualQuat::default(); // all components 0
        for k in 0..MAX_INFLUENCES {
            let dq = palette[usize::from(inf.joints[k])];
            let w = if pivot.dot_real(dq) < F::ZERO { -inf.weights[k] } else { inf.weights[k] };
            blend = blend + dq.scale(w);
        }
        let b = blend.normalize();
        out_positions[v] = b.transform_point(positions[v]);
        out_normals[v] = b.transform_vector(normals[v]);
    }
    Ok(())
}
