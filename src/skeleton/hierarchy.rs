//! The joint hierarchy: a parent array validated once.

use crate::Error;

/// The parent index of a root joint.
pub const NO_PARENT: u16 = u16::MAX;

/// The most joints a skeleton can have: joint indices are `u16` and `u16::MAX` means "no
/// parent".
pub const MAX_JOINTS: usize = u16::MAX as usize;

/// A validated joint hierarchy borrowed from the caller's parent array (no allocation).
///
/// Joints are numbered `0..len()`; `parents[j]` is `j`'s parent or [`NO_PARENT`]. Every parent
/// comes before its children. Several roots are allowed.
///
/// Any parents-first order gives the same models; *level order* (sorted by depth,
/// [`Skeleton::levels`] detects it) puts the independent joints of one depth side by side,
/// and *breadth-first* order (what [`Skeleton::level_order`] gives: each level grouped by
/// parent, in the parents' order) also keeps a run of siblings' parents together, which the
/// AVX-512 local-to-model uses.
#[derive(Clone, Copy, Debug)]
pub struct Skeleton<'a> {
    parents: &'a [u16],
    names: Option<&'a [&'a str]>,
    levels: Option<usize>,
}

impl<'a> Skeleton<'a> {
    /// Validates `parents`: at most [`MAX_JOINTS`] joints ([`Error::TooManyJoints`]); each
    /// parent is [`NO_PARENT`] or a joint index ([`Error::ParentOutOfRange`]) that comes
    /// before its child ([`Error::ParentNotBeforeChild`], which is also how a cycle or a
    /// joint that is its own parent shows up). Errors name the first offending joint.
    pub fn new(parents: &'a [u16]) -> Result<Self, Error> {
        if parents.len() > MAX_JOINTS {
            return Err(Error::TooManyJoints { count: parents.len() });
        }
        for (joint, &p) in parents.iter().enumerate() {
            let parent = usize::from(p);
            if p == NO_PARENT {
                continue;
            }
            if parent >= parents.len() {
                return Err(Error::ParentOutOfRange { joint, parent });
            }
            if parent >= joint {
                return Err(Error::ParentNotBeforeChild { joint, parent });
            }
        }
        Ok(Skeleton { parents, names: None, levels: count_levels(parents) })
    }

    /// The same skeleton with joint names, one per joint ([`Error::LengthMismatch`]
    /// otherwise).
    pub fn with_names(self, names: &'a [&'a str]) -> Result<Self, Error> {
        crate::soa::expect_len("names", self.parents.len(), names.len())?;
        Ok(Skeleton { names: Some(names), ..self })
    }

    /// The number of joints.
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// True if there are no joints.
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// The parent array.
    pub fn parents(&self) -> &'a [u16] {
        self.parents
    }

    /// Joint `j`'s parent, or `None` for a root or an index past the end.
    pub fn parent(&self, j: usize) -> Option<usize> {
        self.parents.get(j).filter(|p| **p != NO_PARENT).map(|p| usize::from(*p))
    }

    /// Joint `j`'s name, if the skeleton has names.
    pub fn name(&self, j: usize) -> Option<&'a str> {
        self.names.and_then(|n| n.get(j).copied())
    }

    /// The index of the joint with this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.and_then(|n| n.iter().position(|x| *x == name))
    }

    /// The number of depth levels if the joints are in level order (roots first, then every
    /// joint of depth 1, then depth 2, …), else `None`.
    pub fn levels(&self) -> Option<usize> {
        self.levels
    }

    /// The permutation that sorts `parents` into breadth-first level order: roots in index
    /// order, then each level's joints grouped by parent in the parents' new order, siblings
    /// in index order: `order[new] = old`. Remap joint data with it once at load time; the
    /// parents of the reordered skeleton are `inverse[parents[order[new]]]`.
    #[cfg(feature = "alloc")]
    pub fn level_order(&self) -> alloc::vec::Vec<u16> {
        let n = self.parents.len();
        // Children lists as one array: `first[p]..first[p + 1]` of `kids` are `p`'s children,
        // in index order (a counting sort by parent).
        let mut first = alloc::vec![0usize; n + 1];
        for j in 0..n {
            if let Some(slot) = self.parent(j).and_then(|p| first.get_mut(p + 1)) {
                *slot += 1;
            }
        }
        for p in 0..n {
            let before = first.get(p).copied().unwrap_or(0);
            if let Some(slot) = first.get_mut(p + 1) {
                *slot += before;
            }
        }
        let mut fill = first.clone();
        let mut kids = alloc::vec![0u16; n];
        for j in 0..n {
            if let Some(p) = self.parent(j) {
                let at = fill.get(p).copied().unwrap_or(0);
                if let (Some(k), Some(f)) = (kids.get_mut(at), fill.get_mut(p)) {
                    *k = j as u16;
                    *f += 1;
                }
            }
        }
        let mut order: alloc::vec::Vec<u16> =
            (0..n).filter(|j| self.parent(*j).is_none()).map(|j| j as u16).collect();
        let mut next = 0;
        while let Some(p) = order.get(next).map(|p| usize::from(*p)) {
            let (a, b) =
                (first.get(p).copied().unwrap_or(0), first.get(p + 1).copied().unwrap_or(0));
            order.extend_from_slice(kids.get(a..b).unwrap_or_default());
            next += 1;
        }
        order
    }
}

/// The number of levels if `parents` is in level order: a joint starts a new level when its
/// parent lies in the current one, and must not have a parent older than the previous one.
fn count_levels(parents: &[u16]) -> Option<usize> {
    if parents.is_empty() {
        return Some(0);
    }
    let (mut prev_start, mut cur_start, mut levels) = (0usize, 0usize, 1usize);
    for (j, &p) in parents.iter().enumerate() {
        if p == NO_PARENT {
            if cur_start != 0 {
                return None;
            }
            continue;
        }
        let p = usize::from(p);
        if p >= cur_start {
            prev_start = cur_start;
            cur_start = j;
            levels += 1;
        } else if p < prev_start {
            return None;
        }
    }
    Some(levels)
}
