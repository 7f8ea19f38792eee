//! Local-to-model: local TRS poses to model-space 3×4 affine transforms, for one character
//! (joints side by side) or a crowd sharing a skeleton (characters side by side).

use super::Skeleton;
use crate::dispatch::Kernel;
use crate::kernels::algebra::{affine_mul, trs_to_affine};
use crate::lanes::{self, MAX_LANES, Precision, Simd, Vector};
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
        let (from, to) = (job.from, job.to);
        let locals = job.locals.c;
        let mut models = job.models.c;
        let lanes = S::LANES;
        let mut idx = [0u32; MAX_LANES];
        let mut root = [0.0f32; MAX_LANES];
        let mut j = from;
        while j < to {
            // The run: consecutive joints whose parents are all before `j`, so already done.
            let limit = if to - j < lanes { to } else { j + lanes };
            let mut end = j;
            // Whether the parents are consecutive joints (siblings' parents in level order
            // usually are): then they are loaded, not gathered.
            let first = parents.get(j).copied().unwrap_or(super::NO_PARENT);
            let mut consecutive = first != super::NO_PARENT;
            // `limit - j ≤ lanes ≤ MAX_LANES`, so the zip stops at `limit`, not earlier.
            for (i, r) in idx.iter_mut().zip(root.iter_mut()).take(limit - j) {
                let p = parents.get(end).copied().unwrap_or(super::NO_PARENT);
                let k = end - j;
                if p == super::NO_PARENT {
                    (*i, *r) = (0, 1.0);
                    consecutive = false;
                } else if usize::from(p) < j {
                    (*i, *r) = (u32::from(p), 0.0);
                    consecutive &= usize::from(p) == usize::from(first) + k;
                } else {
                    break;
                }
                end += 1;
            }
            let contiguous_parents = consecutive.then_some(usize::from(first));
            run_chunk::<S, P>(s, &locals, &mut models, j, end, &idx, &root, contiguous_parents);
            j = end;
        }
    }
}

/// Joints `j..end` (at most one vector's worth, parents all before `j`): local affine from
/// TRS, times the gathered parent model, or the local itself for roots.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run_chunk<S: Simd, P: Precision>(
    s: S,
    locals: &[&[f32]; 10],
    models: &mut [&mut [f32]; 12],
    j: usize,
    end: usize,
    idx: &[u32; MAX_LANES],
    root: &[f32; MAX_LANES],
    contiguous_parents: Option<usize>,
) {
    let full = end - j == S::LANES;
    let mut trs = [s.splat(0.0); 10];
    for (v, x) in trs.iter_mut().zip(locals.iter()) {
        let x = x.get(j..end).unwrap_or_default();
        *v = if full { s.load(x) } else { s.load_partial(x) };
    }
    let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = trs;
    let local = trs_to_affine([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz]);
    let mut parent = [s.splat(0.0); 12];
    for (v, m) in parent.iter_mut().zip(models.iter()) {
        // Either way the same values arrive, so the results are the same bits.
        *v = match contiguous_parents {
            Some(p) => {
                let m = m.get(p..p + (end - j)).unwrap_or_default();
                if full { s.load(m) } else { s.load_partial(m) }
            }
            None => s.gather(m, idx),
        };
    }
    let model = affine_mul::<S::V, P>(parent, local);
    let is_root = s.load(root).eq(s.splat(1.0));
    for ((m, o), l) in models.iter_mut().zip(model).zip(local) {
        let o = S::V::select(is_root, l, o);
        let m = m.get_mut(j..end).unwrap_or_default();
        if full { s.store(o, m) } else { s.store_partial(o, m) }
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
        let c = job.characters;
        let locals = job.locals.c;
        let mut models = job.models.c;
        for j in 0..job.skeleton.len() {
            let block = j * c..(j + 1) * c;
            let local = locals.map(|x| x.get(block.clone()).unwrap_or_default());
            match job.skeleton.parent(j) {
                None => {
                    let out =
                        models.each_mut().map(|m| m.get_mut(block.clone()).unwrap_or_default());
                    lanes::map(
                        s,
                        local,
                        out,
                        #[inline(always)]
                        |[tx, ty, tz, rx, ry, rz, rw, sx, sy, sz]| {
                            trs_to_affine([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz])
                        },
                    );
                }
                Some(p) => {
                    // The parent's block lies before this joint's: split so that one is read
                    // while the other is written.
                    let mut parent: [&[f32]; 12] = [&[]; 12];
                    let mut out: [&mut [f32]; 12] = Default::default();
                    for ((m, pa), o) in models.iter_mut().zip(parent.iter_mut()).zip(out.iter_mut())
                    {
                        let (done, rest) = m.split_at_mut(block.start.min(m.len()));
                        *pa = done.get(p * c..(p + 1) * c).unwrap_or_default();
                        *o = rest.get_mut(..c).unwrap_or_default();
                    }
                    let [l0, l1, l2, l3, l4, l5, l6, l7, l8, l9] = local;
                    let [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11] = parent;
                    lanes::map(
                        s,
                        [
                            l0, l1, l2, l3, l4, l5, l6, l7, l8, l9, p0, p1, p2, p3, p4, p5, p6, p7,
                            p8, p9, p10, p11,
                        ],
                        out,
                        #[inline(always)]
                        |[
                            tx,
                            ty,
                            tz,
                            rx,
                            ry,
                            rz,
                            rw,
                            sx,
                            sy,
                            sz,
                            a00,
                            a10,
                            a20,
                            a01,
                            a11,
                            a21,
                            a02,
                            a12,
                            a22,
                            atx,
                            aty,
                            atz,
                        ]| {
                            let local = trs_to_affine([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz]);
                            affine_mul::<_, P>(
                                [a00, a10, a20, a01, a11, a21, a02, a12, a22, atx, aty, atz],
                                local,
                            )
                        },
                    );
                }
            }
        }
    }
}
