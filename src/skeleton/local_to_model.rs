//! Local-to-model: local TRS poses to model-space 3×4 affine transforms, for one character
//! (joints side by side) or a crowd sharing a skeleton (characters side by side).

use super::Skeleton;
use crate::dispatch::Kernel;
use crate::lanes::{self, Precision, Simd};
use crate::soa::{AffinesMut, Trs, expect_len};
use crate::{Error, Kernels};

/// Local-to-model for one character: `model[j] = model[parent(j)] · local[j]`, roots
/// `model[j] = local[j]`, where `local[j] = T·R·S` of the joint's TRS.
///
/// Joints `from..to` are updated (the whole skeleton by default); joints outside the range
/// are neither read from `locals` nor written, and the models of parents before `from` must
/// already be valid (from an earlier full update), as in ozz-animation's partial update.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `locals` or `models` does not have one element per joint;
/// - [`Error::InvalidArgument`] if `from > to` or `to > skeleton.len()`.
///
/// Method: every joint's local `T·R·S` → 3×4 with SIMD across the joints, then the
/// hierarchy in joint order, each non-root model its parent's times its local, with the same
/// formula and operation order on every backend (so the deterministic mode gives the same
/// bits everywhere). The scalar, NEON and simd128 backends take the hierarchy one joint at
/// a time in scalar f32; SSE2 and AVX2 one joint at a time on whole 4×4 records in
/// registers. AVX-512 runs a skeleton in level order ([`Skeleton::levels`]) sixteen joints
/// side by side, fastest in breadth-first order (what [`Skeleton::level_order`] gives), where
/// a block's parents sit in one or two earlier blocks; any other order one joint at a time on
/// whole 4×4 records in registers.
///
/// Rotations are used as given (not normalised); NaN in a joint's pose reaches the joint and
/// its descendants only. Error bound against the f64 reference: ≤ 2e-6 relative to the
/// product of the joint chain's scales per level of depth (each level adds one product).
#[derive(Debug)]
pub struct LocalToModelJob<'a> {
    /// The hierarchy.
    pub skeleton: &'a Skeleton<'a>,
    /// Local poses, one per joint.
    pub locals: Trs<'a>,
    /// Model-space transforms, one per joint (written for `from..to`).
    pub models: AffinesMut<'a>,
    /// First joint to update.
    pub from: usize,
    /// One past the last joint to update.
    pub to: usize,
}

impl<'a> LocalToModelJob<'a> {
    /// A job over the whole skeleton.
    pub fn new(skeleton: &'a Skeleton<'a>, locals: Trs<'a>, models: AffinesMut<'a>) -> Self {
        LocalToModelJob { skeleton, locals, models, from: 0, to: skeleton.len() }
    }

    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.skeleton.len();
        expect_len("locals", n, self.locals.len())?;
        expect_len("models", n, self.models.len())?;
        if self.from > self.to || self.to > n {
            return Err(Error::InvalidArgument {
                what: "joint range from..to is not within the skeleton",
            });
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
        kernels.run(Single { parents: self.skeleton.parents(), job: self });
        Ok(())
    }
}

struct Single<'a> {
    parents: &'a [u16],
    job: LocalToModelJob<'a>,
}

impl Kernel for Single<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let Single { parents, job } = self;
        let level_order = job.skeleton.levels().is_some();
        let (from, to) = (job.from, job.to);
        let mut models = job.models.c;
        s.local_to_model::<P>(job.locals.c, &mut models, parents, (from, to), level_order);
    }
}

/// Local-to-model for a crowd of characters sharing one skeleton, with SIMD lanes across
/// characters: element `j · characters + c` of `locals` and `models` is joint `j` of
/// character `c` (joint-major). Each joint's transforms for all characters are contiguous,
/// so nothing is gathered.
///
/// # Errors (from [`validate`](Self::validate), before anything is written)
/// - [`Error::LengthMismatch`] if `locals` or `models` does not hold
///   `skeleton.len() · characters` elements.
///
/// Same numeric behaviour and bound as [`LocalToModelJob`].
#[derive(Debug)]
pub struct CrowdLocalToModelJob<'a> {
    /// The hierarchy all characters share.
    pub skeleton: &'a Skeleton<'a>,
    /// The number of characters.
    pub characters: usize,
    /// Local poses, joint-major.
    pub locals: Trs<'a>,
    /// Model-space transforms, joint-major.
    pub models: AffinesMut<'a>,
}

impl CrowdLocalToModelJob<'_> {
    /// Checks every failure condition listed on the type.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self
            .skeleton
            .len()
            .checked_mul(self.characters)
            .ok_or(Error::InvalidArgument { what: "joints × characters overflows" })?;
        expect_len("locals", n, self.locals.len())?;
        expect_len("models", n, self.models.len())
    }

    /// Validates, then runs on the best backend in the deterministic mode.
    pub fn run(self) -> Result<(), Error> {
        self.run_with(Kernels::new())
    }

    /// Validates, then runs on `kernels`' backend and mode.
    pub fn run_with(self, kernels: Kernels) -> Result<(), Error> {
        self.validate()?;
        kernels.run(Crowd { job: self });
        Ok(())
    }
}

struct Crowd<'a> {
    job: CrowdLocalToModelJob<'a>,
}

impl Kernel for Crowd<'_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        let job = self.job;
        let mut models = job.models.c;
        lanes::crowd_local_to_model::<S, P>(
            s,
            job.locals.c,
            &mut models,
            job.skeleton.parents(),
            job.characters,
        );
    }
}
