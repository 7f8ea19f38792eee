//! Joint hierarchies: validated parent arrays, local to model, skinning palettes.
//!
//! A skeleton is a parent array: `parents[i]` is the index of joint `i`'s parent, or
//! [`NO_PARENT`] for a root. Parents come before their children (`parents[i] < i`), so one
//! pass in index order visits every parent before its children; this also rules out cycles
//! and self-parents. Joint transforms are affine 4×4 matrices acting on column vectors:
//! a joint's *local* matrix maps its own space into its parent's, its *model* matrix maps it
//! into the model (root) space, `model[i] = model[parent(i)] · local[i]`.

use super::{Float, Mat4};
use crate::Error;

/// The parent index of a root joint.
pub const NO_PARENT: u16 = u16::MAX;

/// The largest number of joints a [`Hierarchy`] can hold: every index must be a `u16`
/// different from [`NO_PARENT`], so indices run from 0 to 65 534.
pub const MAX_JOINTS: usize = u16::MAX as usize;

/// How many joints without a parent a [`Hierarchy`] may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Roots {
    /// At most one root (an empty hierarchy has none); a second one is
    /// [`Error::SecondRoot`].
    One,
    /// Any number of roots (a forest).
    Many,
}

/// A validated joint hierarchy: a borrowed parent array, parents before children.
///
/// Built only by [`Hierarchy::new`], so every `Hierarchy` satisfies: at most
/// [`MAX_JOINTS`] joints, and each `parents[i]` is either [`NO_PARENT`] or `< i`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hierarchy<'a> {
    parents: &'a [u16],
}

impl<'a> Hierarchy<'a> {
    /// Validates `parents` and borrows it (no allocation). Checks, in this order:
    ///
    /// 1. more than [`MAX_JOINTS`] joints → [`Error::TooManyJoints`];
    /// 2. then joint by joint in index order, the first failure being returned:
    ///    - `parents[i] == NO_PARENT` is a root; a root after the first one with
    ///      [`Roots::One`] → [`Error::SecondRoot`] naming the later root;
    ///    - `parents[i] ≥ parents.len()` (and not `NO_PARENT`) →
    ///      [`Error::ParentOutOfRange`];
    ///    - `i ≤ parents[i] < parents.len()` → [`Error::ParentNotBeforeChild`] (a
    ///      self-parent, a parent stored after its child, or a cycle, which always contains
    ///      such a joint).
    pub fn new(parents: &'a [u16], roots: Roots) -> Result<Self, Error> {
        let n = parents.len();
        if n > MAX_JOINTS {
            return Err(Error::TooManyJoints { count: n });
        }
        let mut seen_root = false;
        for (joint, &p) in parents.iter().enumerate() {
            if p == NO_PARENT {
                if seen_root && roots == Roots::One {
                    return Err(Error::SecondRoot { joint });
                }
                seen_root = true;
            } else {
                let parent = usize::from(p);
                if parent >= n {
                    return Err(Error::ParentOutOfRange { joint, parent });
                }
                if parent >= joint {
                    return Err(Error::ParentNotBeforeChild { joint, parent });
                }
            }
        }
        Ok(Hierarchy { parents })
    }

    /// The number of joints.
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// The parent of joint `i`, or `None` for a root and for `i ≥ len()`.
    pub fn parent(&self, i: usize) -> Option<usize> {
        match self.parents.get(i) {
            Some(&p) if p != NO_PARENT => Some(usize::from(p)),
            _ => None,
        }
    }

    /// The validated parent array.
    pub fn parents(&self) -> &'a [u16] {
        self.parents
    }
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), Error> {
    if expected == found { Ok(()) } else { Err(Error::LengthMismatch { what, expected, found }) }
}

/// Local to model for the whole hierarchy, in index order: `models[i] = locals[i]` for a
/// root and `models[i] = models[parent(i)] · locals[i]` otherwise (apply the local transform
/// first, then the parent's model transform).
///
/// Errors (checked before anything is written): `locals.len() != h.len()` or
/// `models.len() != h.len()` → [`Error::LengthMismatch`] naming `"locals"` or `"models"`.
/// NaN entries propagate to the joint and its descendants.
pub fn local_to_model<F: Float>(
    h: &Hierarchy<'_>,
    locals: &[Mat4<F>],
    models: &mut [Mat4<F>],
) -> Result<(), Error> {
    local_to_model_range(h, locals, models, 0, h.len())
}

/// Local to model for the joints with index in `from..to` only (half-open, like a Rust
/// range), in index order, with the same formula as [`local_to_model`]. Entries of `models`
/// outside `from..to` are neither written nor, except as parents, read.
///
/// Precondition (not checkable): for every joint in the range whose parent lies before
/// `from`, `models[parent]` already holds that parent's valid model matrix. Parents inside
/// the range are computed first (parents precede children). Joints at or after `to` are not
/// updated even if they descend from updated joints, so they may become stale.
///
/// Compared with ozz's `LocalToModelJob`, which walks the subtree of its `from` joint up to
/// `to` (inclusive), this takes a plain index range: in a depth-first ordered skeleton a
/// subtree is the contiguous range from its root to the last descendant, so
/// `from = subtree root`, `to = last descendant + 1` gives ozz's update.
///
/// Errors (checked before anything is written): length mismatches as in
/// [`local_to_model`]; `from > to` or `to > h.len()` → [`Error::InvalidArgument`].
pub fn local_to_model_range<F: Float>(
    h: &Hierarchy<'_>,
    locals: &[Mat4<F>],
    models: &mut [Mat4<F>],
    from: usize,
    to: usize,
) -> Result<(), Error> {
    check_len("locals", h.len(), locals.len())?;
    check_len("models", h.len(), models.len())?;
    if to > h.len() {
        return Err(Error::InvalidArgument { what: "`to` is past the last joint" });
    }
    if from > to {
        return Err(Error::InvalidArgument { what: "`from` is greater than `to`" });
    }
    for i in from..to {
        models[i] = match h.parent(i) {
            None => locals[i],
            Some(p) => models[p] * locals[i],
        };
    }
    Ok(())
}

/// The skinning palette: `palette[i] = models[i] · inverse_binds[i]`, which takes a vertex
/// from bind-pose model space into the joint's space (inverse bind matrix) and then into
/// the current model space. At the bind pose (`models[i] = inverse_binds[i]⁻¹`) it is the
/// identity.
///
/// Errors (checked before anything is written): `inverse_binds.len()` or `palette.len()`
/// different from `models.len()` → [`Error::LengthMismatch`] naming `"inverse_binds"` or
/// `"palette"`.
pub fn skinning_palette<F: Float>(
    models: &[Mat4<F>],
    inverse_binds: &[Mat4<F>],
    palette: &mut [Mat4<F>],
) -> Result<(), Error> {
    check_len("inverse_binds", models.len(), inverse_binds.len())?;
    check_len("palette", models.len(), palette.len())?;
    for ((out, m), ib) in palette.iter_mut().zip(models).zip(inverse_binds) {
        *out = *m * *ib;
    }
    Ok(())
}
