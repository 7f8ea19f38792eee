//! The one-character local-to-model in two passes, the default of
//! [`Simd::local_to_model`]: every joint's local affine with SIMD across the joints, then the
//! hierarchy in joint order with one scalar 3×4 product per joint.

use super::{Precision, Simd, map};
use crate::kernels::algebra::trs_to_affine;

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
        let model = crate::kernels::algebra::affine_mul::<f32, P>(parent, local);
        for (m, v) in ptr.iter().zip(model) {
            // SAFETY: as above.
            unsafe { *m.add(j) = v };
        }
    }
}
