//! The skinning palette: one aligned 16-float record per joint, `model · inverse bind`, and
//! optionally the records of the joints' normal matrices.
//!
//! # Layout
//! Skinning reads a handful of palette entries per vertex by joint index. SoA would need a
//! gather per entry and per influence (about 7 ns per vertex for four influences); instead
//! each entry is one [`PaletteMatrix`]: 16 floats on a 64-byte boundary, one cache line, of
//! which 12 hold the 3×4 affine (column-major linear part, then translation) and 4 are spare
//! (zero). A wide backend loads a vertex's records whole, blends them with the vertex's
//! weights in registers and transposes the blended matrices into lanes.
//!
//! The palette is a plain slice: `&[PaletteMatrix]` to read, `&mut [PaletteMatrix]` to write.
//! Owned storage is any `Vec<PaletteMatrix>` or array (the type's alignment makes it 64-byte
//! aligned). Joint indices are `u16`, so a skinning palette has at most 65 536 entries that
//! can be referred to.
//!
//! # Normals
//! [`SkinningPaletteJob`] can also write the *normal palette*: the inverse transpose
//! `(A⁻¹)ᵀ` of each entry's linear part `A`, in the same record layout (translation zero).
//! Linear blend skinning uses it for normals when given ([`LbsJob::normal_palette`]); for a
//! rigid palette (no scale or shear) it equals the palette itself and is not needed.
//!
//! [`LbsJob::normal_palette`]: super::LbsJob::normal_palette

use crate::dispatch::Kernel;
use crate::kernels::algebra::{affine_mul, cross};
use crate::lanes::{Precision, Simd, Vector};
use crate::soa::{Affines, expect_len};
use crate::{Error, Kernels};

pub use crate::lanes::{PaletteDualQuat, PaletteMatrix};

impl PaletteMatrix {
    /// The identity transform.
    pub const IDENTITY: PaletteMatrix = PaletteMatrix([
        1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ]);

    /// The record of a 3×4 affine given as `[m00, m10, m20, m01, m11, m21, m02, m12, m22,
    /// tx, ty, tz]` (the order of [`Affines`]); the spare entries are zero.
    pub const fn from_affine(m: [f32; 12]) -> Self {
        let [a, b, c, d, e, f, g, h, i, j, k, l] = m;
        PaletteMatrix([a, b, c, d, e, f, g, h, i, j, k, l, 0.0, 0.0, 0.0, 0.0])
    }

    /// The record of a column-major 4×4 matrix (glam's `Mat4::to_cols_array` order); its
    /// bottom row is ignored (assumed `0 0 0 1`).
    pub const fn from_mat4_cols(m: [f32; 16]) -> Self {
        let [a, b, c, _, d, e, f, _, g, h, i, _, j, k, l, _] = m;
        Self::from_affine([a, b, c, d, e, f, g, h, i, j, k, l])
    }

    /// The 3×4 affine entries, in the order of [`from_affine`](Self::from_affine).
    pub const fn affine(&self) -> [f32; 12] {
        let [a, b, c, d, e, f, g, h, i, j, k, l, ..] = self.0;
        [a, b, c, d, e, f, g, h, i, j, k, l]
    }
}

impl PaletteDualQuat {
    /// The identity transform `1 + ε·0`.
    pub const IDENTITY: PaletteDualQuat = PaletteDualQuat([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);

    /// The record of `real + ε dual`, both `[x, y, z, w]`.
    pub const fn new(real: [f32; 4], dual: [f32; 4]) -> Self {
        let ([a, b, c, d], [e, f, g, h]) = (real, dual);
        PaletteDualQuat([a, b, c, d, e, f, g, h])
    }

    /// The real part `[x, y, z, w]` (the rotation).
    pub const fn real(&self) -> [f32; 4] {
        let [a, b, c, d, ..] = self.0;
        [a, b, c, d]
    }

    /// The dual part `[x, y, z, w]`.
    pub const fn dual(&self) -> [f32; 4] {
        let [.., e, f, g, h] = self.0;
        [e, f, g, h]
    }
}

/// The skinning palette: `palette[j] = models[j] · inverse_binds[j]` (3×4 affine product,
/// applies the inverse bind matrix first), which takes a vertex from bind-pose model space
/// into joint `j`'s current model space. Optionally also `normal_palette[j] = (A⁻¹)ᵀ` for the
/// linear part `A` of `palette[j]`, by the cofactor matrix over the determinant.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `inverse_binds`, `palette` or `normal_palette` does not
///   have one element per entry of `models` (named in that order).
///
/// Numbers: NaN or infinite entries propagate to the entries they touch; a singular linear
/// part gives infinite or NaN normal-palette entries, never a panic. The spare record
/// entries are written as zero. Error bound against the f64 reference, both modes:
/// ≤ 2e-7 · ‖M‖·‖B‖ per entry (max-abs norms of the two factors, each at least `1 + |t|`;
/// measured 3.0e-8); the normal palette ≤ 4e-6 relative to its largest entry for linear
/// parts of condition number up to 100 (measured 4.0e-7).
#[derive(Debug)]
pub struct SkinningPaletteJob<'a> {
    /// Model-space joint transforms.
    pub models: Affines<'a>,
    /// Inverse bind matrices, one per joint.
    pub inverse_binds: Affines<'a>,
    /// Output: the palette, one record per joint.
    pub palette: &'a mut [PaletteMatrix],
    /// Optional output: the normal palette, one record per joint.
    pub normal_palette: Option<&'a mut [PaletteMatrix]>,
}

impl<'a> SkinningPaletteJob<'a> {
    /// A job writing only the palette.
    pub fn new(
        models: Affines<'a>,
        inverse_binds: Affines<'a>,
        palette: &'a mut [PaletteMatrix],
    ) -> Self {
        SkinningPaletteJob { models, inverse_binds, palette, normal_palette: None }
    }

    /// The same job, also writing the normal palette.
    pub fn with_normal_palette(self, normal_palette: &'a mut [PaletteMatrix]) -> Self {
        SkinningPaletteJob { normal_palette: Some(normal_palette), ..self }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.models.len();
        expect_len("inverse_binds", n, self.inverse_binds.len())?;
        expect_len("palette", n, self.palette.len())?;
        if let Some(np) = &self.normal_palette {
            expect_len("normal_palette", n, np.len())?;
        }
        Ok(())
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        kernels.run(PaletteKernel { job: self });
        Ok(())
    }
}

struct PaletteKernel<'a> {
    job: SkinningPaletteJob<'a>,
}

impl Kernel for PaletteKernel<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let SkinningPaletteJob { models, inverse_binds, palette, mut normal_palette } = self.job;
        let n = models.len().min(inverse_binds.len()).min(palette.len());
        let mut i = 0;
        while i < n {
            let end = if n - i > S::LANES { i + S::LANES } else { n };
            let mut a = [s.splat(0.0); 12];
            let mut b = [s.splat(0.0); 12];
            for (v, x) in a.iter_mut().zip(models.c.iter()) {
                *v = s.load(x.get(i..end).unwrap_or_default());
            }
            for (v, x) in b.iter_mut().zip(inverse_binds.c.iter()) {
                *v = s.load(x.get(i..end).unwrap_or_default());
            }
            let m = affine_mul::<S::V, P>(a, b);
            s.store_records(&m, palette, i, 1, end - i, false);
            if let Some(np) = normal_palette.as_deref_mut() {
                let nm = normal_matrix::<S::V, P>(&m);
                s.store_records(&nm, np, i, 1, end - i, false);
            }
            i = end;
        }
    }
}

/// The inverse transpose of `m`'s linear part as a record with zero translation: columns
/// `(a₁ × a₂, a₂ × a₀, a₀ × a₁) / det` for the columns `aᵢ` of `A`, `det = a₀ · (a₁ × a₂)`.
#[inline(always)]
fn normal_matrix<V: Vector, P: Precision>(m: &[V; 12]) -> [V; 12] {
    let [m00, m10, m20, m01, m11, m21, m02, m12, m22, ..] = *m;
    let (a0, a1, a2) = ([m00, m10, m20], [m01, m11, m21], [m02, m12, m22]);
    let c0 = cross(a1, a2);
    let c1 = cross(a2, a0);
    let c2 = cross(a0, a1);
    let det = m00 * c0[0] + m10 * c0[1] + m20 * c0[2];
    let inv = P::recip(det);
    let o = m00.splat_like(0.0);
    [
        c0[0] * inv,
        c0[1] * inv,
        c0[2] * inv,
        c1[0] * inv,
        c1[1] * inv,
        c1[2] * inv,
        c2[0] * inv,
        c2[1] * inv,
        c2[2] * inv,
        o,
        o,
        o,
    ]
}
