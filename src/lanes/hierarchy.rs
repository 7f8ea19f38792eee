//! The one-character local-to-model in two passes, the default of
//! [`Simd::local_to_model`]: every joint's local affine with SIMD across the joints, then the
//! hierarchy in joint order with one scalar 3×4 product per joint.

use super::{Precision, Simd, Vector, map};
use crate::kernels::algebra::{affine_mul, trs_to_affine};

/// `models[j] = T·R·S` of `locals[j]` for `j` in `from..to` (the shortest slice bounds it),
/// SIMD across the joints.
#[inline(always)]
pub(crate) fn local_affines<S: Simd>(
    s: S,
    locals: [&[f32]; 10],
    models: &mut [&mut [f32]; 12],
    from: usize,
    to: usize,
) {
    map(
        s,
        locals.map(|x| x.get(from..to).unwrap_or_default()),
        models.each_mut().map(|m| m.get_mut(from..to).unwrap_or_default()),
        #[inline(always)]
        |[tx, ty, tz, rx, ry, rz, rw, sx, sy, sz]| {
            trs_to_affine([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz])
        },
    );
}

/// `models[j] = models[parents[j]] · models[j]` (3×4 affines, SoA: twelve component
/// slices) for `j` in `from..to` in order, skipping joints whose parent is `u16::MAX`
/// (roots) or not before `j`; the product is `affine_mul`'s, in scalar f32. The
/// one-character local-to-model's second pass: its joints are checked once here, so the
/// loop reads and writes without a bounds check per component. Joints past the shortest
/// slice are not touched.
#[inline(always)]
pub(crate) fn chain_affines<P: Precision>(
    models: &mut [&mut [f32]; 12],
    parents: &[u16],
    from: usize,
    to: usize,
) {
    let n = models.iter().map(|m| m.len()).min().unwrap_or(0).min(parents.len()).min(to);
    let ptr = models.each_mut().map(|m| m.as_mut_ptr());
    // SAFETY: `n` is at most every slice's length and `parents.len()`.
    unsafe { chain_affines_raw::<P>(ptr, parents, from, n) }
}

/// [`chain_affines`] over the component slices' pointers, for joints `from..n`.
///
/// # Safety
/// `n ≤ parents.len()`, and each pointer is valid for reads and writes of `n` floats that
/// nothing else accesses meanwhile.
#[inline(always)]
pub(crate) unsafe fn chain_affines_raw<P: Precision>(
    ptr: [*mut f32; 12],
    parents: &[u16],
    from: usize,
    n: usize,
) {
    for j in from..n {
        // SAFETY: `j < n ≤ parents.len()`.
        let p = usize::from(unsafe { *parents.get_unchecked(j) });
        if p >= j {
            continue;
        }
        let mut parent = [0.0f32; 12];
        let mut local = [0.0f32; 12];
        for ((a, b), m) in parent.iter_mut().zip(local.iter_mut()).zip(ptr) {
            // SAFETY: `p < j < n`, and every pointer is valid for `n` floats.
            (*a, *b) = unsafe { (*m.add(p), *m.add(j)) };
        }
        let model = affine_mul::<f32, P>(parent, local);
        for (m, v) in ptr.iter().zip(model) {
            // SAFETY: as above.
            unsafe { *m.add(j) = v };
        }
    }
}

/// A crowd's local-to-model with SIMD across characters: element `j · characters + c` of
/// `locals` and `models` is joint `j` of character `c`. Joint by joint in order, each
/// character's model is `T·R·S` of its local, times its parent's model unless the joint is a
/// root (or its parent is not before it); the same formulas as [`local_affines`] and
/// [`chain_affines`]. Joints past the shortest slice are not touched.
///
/// With 32 vector registers, one chunk of `LANES` characters at a time walks the whole
/// hierarchy, so the previous joint's model is still in registers when it is the parent (a
/// chain: most joints of a skeleton) and is not read back (AVX-512, 64 × 64: 1.3× faster).
/// With 16, holding it spills more than the reload costs (AVX2 1.4× slower, SSE2 1.6×):
/// there each joint's chunks are done in turn, the parent read back a row at a time. The
/// component pointers are found once, so the joint loop does no slicing.
#[inline(always)]
pub(crate) fn crowd_local_to_model<S: Simd, P: Precision>(
    s: S,
    locals: [&[f32]; 10],
    models: &mut [&mut [f32]; 12],
    parents: &[u16],
    characters: usize,
) {
    if characters == 0 {
        return;
    }
    let len = models.iter().map(|m| m.len()).chain(locals.iter().map(|l| l.len())).min();
    let joints = (len.unwrap_or(0) / characters).min(parents.len());
    let lp = locals.map(|l| l.as_ptr());
    let mp = models.each_mut().map(|m| m.as_mut_ptr());
    let parents = parents.get(..joints).unwrap_or_default();
    let lanes = S::LANES;
    if S::REGISTERS < 32 {
        // SAFETY: as below, for all characters.
        unsafe { joint_by_joint::<S, P>(s, lp, mp, parents, characters) };
        return;
    }
    let mut i = 0;
    while i < characters {
        let w = lanes.min(characters - i);
        // SAFETY: characters `i..i + w` of every joint `j < joints`, elements
        // `j · characters + i..+ w`, lie inside every slice (`joints · characters ≤` each
        // length); `mp`'s slices are written only through these pointers meanwhile.
        unsafe {
            if w == lanes {
                crowd_chunk::<S, P, true>(s, lp, mp, parents, characters, i, w);
            } else {
                crowd_chunk::<S, P, false>(s, lp, mp, parents, characters, i, w);
            }
        }
        i += w;
    }
}

/// [`crowd_local_to_model`] for characters `i..i + w` (`w = LANES` if `FULL`, so loads and
/// stores need no length test), every joint of `parents` in order.
///
/// # Safety
/// For every joint `j < parents.len()`, elements `j · characters + i..+ w` are valid for
/// reads through `lp` and for reads and writes through `mp`, which nothing else accesses
/// meanwhile.
#[inline(always)]
unsafe fn crowd_chunk<S: Simd, P: Precision, const FULL: bool>(
    s: S,
    lp: [*const f32; 10],
    mp: [*mut f32; 12],
    parents: &[u16],
    characters: usize,
    i: usize,
    w: usize,
) {
    // A constant for whole chunks, so that `load_at` and `store_at` lose their length test.
    let (w, lanes) = (if FULL { S::LANES } else { w }, S::LANES);
    let z = s.splat(0.0);
    // The model of the joint before, for these characters (none before joint 0).
    let mut prev = [z; 12];
    for (j, p) in parents.iter().enumerate() {
        let p = usize::from(*p);
        let base = j * characters + i;
        let mut t = [z; 10];
        for (t, l) in t.iter_mut().zip(lp) {
            // SAFETY: `base..base + w` is inside the locals (the caller's).
            *t = unsafe { load_at(s, l.add(base), w, lanes) };
        }
        let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = t;
        let m = trs_to_affine([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz]);
        let model = if p + 1 == j {
            affine_mul::<S::V, P>(prev, m)
        } else if p < j {
            // `affine_mul(parent, m)` a row at a time: each row's four parent entries are
            // loaded where they are used, so the parent's twelve vectors and the product's
            // are never live together (with them, the loop spent more time on spills than
            // on arithmetic).
            let pb = p * characters + i;
            let mut out = [z; 12];
            for r in 0..3 {
                // SAFETY: the parent's block `pb..pb + w` (`p < j`) is inside every slice
                // and was written earlier in this walk.
                let a = unsafe { load_row(s, row_of(mp, r), pb, w, lanes) };
                [out[r], out[3 + r], out[6 + r], out[9 + r]] = affine_row::<S::V, P>(a, &m);
            }
            out
        } else {
            m
        };
        for (v, q) in model.into_iter().zip(mp) {
            // SAFETY: `base..base + w` is inside the models, written through one slice at a
            // time.
            unsafe { store_at(s, v, q.add(base), w, lanes) };
        }
        prev = model;
    }
}

/// [`crowd_local_to_model`] a joint at a time, its chunks of characters in turn, the parent
/// read back a row at a time.
///
/// # Safety
/// For every joint `j < parents.len()`, elements `j · characters..(j + 1) · characters` are
/// valid for reads through `lp` and for reads and writes through `mp`, which nothing else
/// accesses meanwhile.
#[inline(always)]
unsafe fn joint_by_joint<S: Simd, P: Precision>(
    s: S,
    lp: [*const f32; 10],
    mp: [*mut f32; 12],
    parents: &[u16],
    characters: usize,
) {
    let lanes = S::LANES;
    let z = s.splat(0.0);
    for (j, p) in parents.iter().enumerate() {
        let p = usize::from(*p);
        let parent = if p < j { Some(p * characters) } else { None };
        let base = j * characters;
        let mut i = 0;
        while i < characters {
            let w = lanes.min(characters - i);
            let mut t = [z; 10];
            for (t, l) in t.iter_mut().zip(lp) {
                // SAFETY: `base + i + w ≤ (j + 1) · characters`, inside the locals.
                *t = unsafe { load_at(s, l.add(base + i), w, lanes) };
            }
            let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = t;
            let m = trs_to_affine([tx, ty, tz], [rx, ry, rz, rw], [sx, sy, sz]);
            match parent {
                // `affine_mul(parent, m)` a row at a time: each row's four parent entries are
                // loaded where they are used and its four results stored at once, so the
                // parent's twelve vectors and the product's are never live together (with
                // them, the loop spent more time on spills than on arithmetic).
                Some(pb) => {
                    for r in 0..3 {
                        let q = row_of(mp, r);
                        // SAFETY: the parent's block `pb..pb + characters` lies before this
                        // joint's (`p < j`) and inside every slice; nothing writes it
                        // meanwhile.
                        let a = unsafe { load_row(s, q, pb + i, w, lanes) };
                        let row = affine_row::<S::V, P>(a, &m);
                        for (v, q) in row.into_iter().zip(q) {
                            // SAFETY: as for the locals; this joint's block is written
                            // through one slice at a time, disjoint from the parent's.
                            unsafe { store_at(s, v, q.add(base + i), w, lanes) };
                        }
                    }
                }
                None => {
                    for (v, q) in m.into_iter().zip(mp) {
                        // SAFETY: as for the locals; this joint's block is written through
                        // one slice at a time.
                        unsafe { store_at(s, v, q.add(base + i), w, lanes) };
                    }
                }
            }
            i += w;
        }
    }
}

/// Row `r` of a 3×4 affine's twelve component pointers: its three linear entries, then its
/// translation.
#[inline(always)]
fn row_of(mp: [*mut f32; 12], r: usize) -> [*mut f32; 4] {
    [mp[r], mp[3 + r], mp[6 + r], mp[9 + r]]
}

/// The four entries of a row (`row_of`) at elements `e..e + w`.
///
/// # Safety
/// Each pointer is valid for reads of `e + w` floats.
#[inline(always)]
unsafe fn load_row<S: Simd>(
    s: S,
    [q0, q1, q2, qt]: [*mut f32; 4],
    e: usize,
    w: usize,
    lanes: usize,
) -> [S::V; 4] {
    // SAFETY: the caller's.
    unsafe {
        [
            load_at(s, q0.add(e), w, lanes),
            load_at(s, q1.add(e), w, lanes),
            load_at(s, q2.add(e), w, lanes),
            load_at(s, qt.add(e), w, lanes),
        ]
    }
}

/// One row of `affine_mul(a, m)`: `a`'s row `[a0, a1, a2, at]` (linear part, then
/// translation) times `m`, giving the row's entries in columns 0, 1, 2 and the translation.
#[inline(always)]
fn affine_row<V: Vector, P: Precision>([a0, a1, a2, at]: [V; 4], m: &[V; 12]) -> [V; 4] {
    [
        P::mul_add(a2, m[2], P::mul_add(a1, m[1], a0 * m[0])),
        P::mul_add(a2, m[5], P::mul_add(a1, m[4], a0 * m[3])),
        P::mul_add(a2, m[8], P::mul_add(a1, m[7], a0 * m[6])),
        P::mul_add(a2, m[11], P::mul_add(a1, m[10], a0 * m[9])) + at,
    ]
}

/// `w ≤ LANES` floats at `p`: a whole vector, or a zero-padded partial one.
///
/// # Safety
/// `p` is valid for reads of `w` floats.
#[inline(always)]
unsafe fn load_at<S: Simd>(s: S, p: *const f32, w: usize, lanes: usize) -> S::V {
    // SAFETY: the caller's.
    let x = unsafe { core::slice::from_raw_parts(p, w) };
    if w == lanes { s.load(x) } else { s.load_partial(x) }
}

/// Stores the first `w ≤ LANES` lanes of `v` at `p`.
///
/// # Safety
/// `p` is valid for writes of `w` floats that nothing else accesses meanwhile.
#[inline(always)]
unsafe fn store_at<S: Simd>(s: S, v: S::V, p: *mut f32, w: usize, lanes: usize) {
    // SAFETY: the caller's.
    let x = unsafe { core::slice::from_raw_parts_mut(p, w) };
    if w == lanes { s.store(v, x) } else { s.store_partial(v, x) }
}
