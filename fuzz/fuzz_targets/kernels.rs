//! Every batched kernel on every backend this CPU runs, both modes.
//!
//! The first byte picks one of three checks:
//! - hostile streams (NaN with any payload, ±∞, ±0, denormals, huge, tiny, any bits; every
//!   length from 0 to past four AVX-512 vectors): no panic, `Ok`, every output element written,
//!   the deterministic mode bit-identical to the scalar backend (NaNs as one value), NaN (or
//!   ∞) in gives NaN out where the kernel documents it, the documented exact results hold
//!   (the constant entries of `Rx`/`Ry`/`Rz`, `sin_cos` bounded and on the unit circle for every
//!   finite input, C99's `atan2` special cases, `lerp` and `orthonormalize` the bits of the f32
//!   reference in the deterministic mode), and the `_uniform` and `_broadcast` variants give
//!   the bits of the per-element kernels;
//! - mismatched lengths: one stream one element longer or shorter gives `Err` and writes
//!   nothing;
//! - finite, well-formed inputs derived in `f64` and rounded to `f32` (unit quaternions biased to
//!   the hard cases, scaled ones from 1e-30 to 1e30 where the kernel is scale-invariant, bounded
//!   vectors and matrices, angles up to each bound's range, `t ∈ [0, 1]`): every kernel within
//!   the bound its documentation states, against the `f64` reference on exactly those inputs,
//!   on every backend and mode. One kernel (family) per input, chosen by a byte, so coverage
//!   guides the choice.
#![no_main]

use arbitrary::{Result, Unstructured};
use core::f64::consts::PI;
use libfuzzer_sys::fuzz_target;
use quatlanes::reference::{self, Mat3, Mat4, Quat, Vec2, Vec3};
use quatlanes::{EulerOrder, Kernels, Mode, Quats, QuatsMut, Vec3s, Vec3sMut};
use quatlanes_fuzz::*;

#[path = "../../tests/common/catalogue.rs"]
#[allow(dead_code)]
mod catalogue;

use catalogue::{EULER_KERNELS, Entry, entries, euler_run};

/// The most streams any kernel takes (transform_points_mat4: 16 + 3).
const MAX_STREAMS: usize = 19;
/// Lengths up to four AVX-512 vectors and a tail.
const MAX_LEN: usize = 67;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let _ = match u.arbitrary::<u8>().unwrap_or(0) % 4 {
        0 | 1 => hostile(&mut u),
        2 => mismatched(&mut u),
        _ => accuracy(&mut u),
    };
});

/// One catalogue kernel (or Euler kernel in one convention), callable uniformly.
enum Kernel<'a> {
    Plain(&'a Entry),
    Euler(usize, EulerOrder),
}

impl Kernel<'_> {
    fn name(&self) -> String {
        match self {
            Kernel::Plain(e) => e.name.to_string(),
            Kernel::Euler(w, o) => format!("{} {}", EULER_KERNELS[*w].0, o.scipy_name()),
        }
    }
    fn arity(&self) -> (usize, usize) {
        match self {
            Kernel::Plain(e) => (e.inputs, e.outputs),
            Kernel::Euler(w, _) => (EULER_KERNELS[*w].1, EULER_KERNELS[*w].2),
        }
    }
    fn call(
        &self,
        k: Kernels,
        s: &[&[f32]],
        o: &mut [Vec<f32>],
    ) -> core::result::Result<(), quatlanes::Error> {
        match self {
            Kernel::Plain(e) => (e.run)(k, s, o),
            Kernel::Euler(w, order) => euler_run(*w, *order, k, s, o),
        }
    }
}

fn outputs(n: usize, count: usize) -> Vec<Vec<f32>> {
    vec![vec![sentinel(); n]; count]
}

fn hostile(u: &mut Unstructured<'_>) -> Result<()> {
    let n = u.int_in_range(0..=MAX_LEN)?;
    let order = EulerOrder::ALL[u.int_in_range(0..=23usize)?];
    let streams: Vec<Vec<f32>> =
        (0..MAX_STREAMS).map(|_| hostile_stream(u, n)).collect::<Result<_>>()?;
    let refs: Vec<&[f32]> = streams.iter().map(|v| v.as_slice()).collect();
    let all = entries();
    let mut kernels: Vec<Kernel<'_>> = all.iter().map(Kernel::Plain).collect();
    kernels.extend((0..EULER_KERNELS.len()).map(|w| Kernel::Euler(w, order)));
    // One kernel per input (coverage guides the choice), the variants, or every kernel on
    // the same streams.
    let pick = u.int_in_range(0..=kernels.len() + 1)?;
    if pick == kernels.len() + 1 {
        let t = hostile_f32(u)?;
        variants(&all, &refs, t);
        return Ok(());
    }
    for (_, kernel) in
        kernels.iter().enumerate().filter(|(i, _)| pick == kernels.len() || *i == pick)
    {
        let (i, o) = kernel.arity();
        let s = &refs[..i];
        let mut want = outputs(n, o);
        kernel.call(scalar(), s, &mut want).expect("equal lengths are accepted");
        check_written(&kernel.name(), &want);
        check_nan_rule(kernel, s, &want, scalar());
        for k in all_handles() {
            let mut got = outputs(n, o);
            kernel.call(k, s, &mut got).expect("equal lengths are accepted");
            check_written(&kernel.name(), &got);
            if k.precision() == Mode::Deterministic {
                for (c, (g, w)) in got.iter().zip(&want).enumerate() {
                    for (e, (g, w)) in g.iter().zip(w).enumerate() {
                        assert_eq!(
                            canonical_bits(*g),
                            canonical_bits(*w),
                            "{} on {:?}: output {c} of element {e} differs from scalar: {g:e} vs {w:e} (inputs {:?})",
                            kernel.name(),
                            k.backend(),
                            s.iter().map(|x| x[e]).collect::<Vec<_>>()
                        );
                    }
                }
            }
            check_nan_rule(kernel, s, &got, k);
        }
    }
    Ok(())
}

fn check_written(name: &str, out: &[Vec<f32>]) {
    for (c, o) in out.iter().enumerate() {
        if let Some(e) = o.iter().position(|x| is_sentinel(*x)) {
            panic!("{name}: output {c} of element {e} was not written");
        }
    }
}

/// The documented NaN propagation: for element `e` with inputs `x`, which outputs must be
/// NaN (and, for the Euler extractions, that the gimbal flag is clear).
fn nan_outputs(kernel: &Kernel<'_>, x: &[f32]) -> Vec<usize> {
    let nan = |r: core::ops::Range<usize>| x[r].iter().any(|v| v.is_nan());
    let bad = |r: core::ops::Range<usize>| x[r].iter().any(|v| !v.is_finite());
    let all = |o: usize| (0..o).collect::<Vec<_>>();
    match kernel {
        Kernel::Euler(w, _) => match w {
            // "A NaN or infinite angle gives NaN in every component."
            0 if bad(0..3) => all(4),
            // "Any NaN or infinite component gives NaN angles and no flag."
            2 if bad(0..4) => all(3),
            3 if bad(0..9) => all(3),
            _ => vec![],
        },
        Kernel::Plain(e) => match e.name {
            // IEEE: every output component takes every input component.
            "quat_mul" | "quat_dot" if nan(0..8) => all(e.outputs),
            "quat_length" if nan(0..4) => all(1),
            // The conjugate negates: NaN stays in its component.
            "quat_conjugate" => (0..4).filter(|c| x[*c].is_nan()).collect(),
            // "NaN in gives NaN out."
            "quat_normalize" if nan(0..4) => all(4),
            // "NaN in any input (t included) gives NaN in every component."
            "quat_nlerp" | "quat_slerp" | "quat_slerp_fast" if nan(0..9) => all(4),
            // "NaN in a component of a, b or in t gives NaN in that output component (all four
            // for t)."
            "quat_lerp" if nan(8..9) => all(4),
            "quat_lerp" => (0..4).filter(|c| x[*c].is_nan() || x[c + 4].is_nan()).collect(),
            // "NaN and ±∞ give NaN for both."
            "sin_cos" if bad(0..1) => all(2),
            "atan2" if nan(0..2) => all(1),
            // "NaN for |x| > 1, ±∞ and NaN."
            "asin" | "acos" if !(x[0].abs() <= 1.0) => all(1),
            // "A NaN or infinite axis component gives NaN x, y, z; a NaN or infinite angle
            // gives NaN components (unless the axis is zero)."
            "axis_angle_to_quat" if bad(3..4) && !x[..3].iter().all(|v| *v == 0.0) => all(4),
            "axis_angle_to_quat" if bad(0..3) => all(3),
            // "A NaN x, y or z gives a NaN axis and angle; a NaN w a NaN angle; an infinite
            // x, y or z a NaN axis and angle."
            "quat_to_axis_angle" if bad(0..3) => all(4),
            "quat_to_axis_angle" if nan(3..4) => vec![3],
            // "NaN gives NaN; infinite components give NaN."
            "rotvec_to_quat" if bad(0..3) => all(4),
            // "NaN gives NaN; an infinite x, y or z gives NaN."
            "quat_to_rotvec" if nan(0..4) || bad(0..3) => all(3),
            // "NaN entries give NaN."
            "mat3_to_quat" if nan(0..9) => all(4),
            // "A NaN or ±∞ angle gives NaN in the four trigonometric entries."
            "rotation_x" if bad(0..1) => vec![4, 5, 7, 8],
            "rotation_y" if bad(0..1) => vec![0, 2, 6, 8],
            "rotation_z" if bad(0..1) => vec![0, 1, 3, 4],
            // "NaN in the first column gives NaN in all nine entries, in the second column
            // NaN in the last six; an infinite component of the first column gives NaN in
            // that entry of e0 (a finite one over the infinite length is ±0) and in e1, e2."
            // (The third column is not read; an infinite second column has no rule.)
            "orthonormalize" if nan(0..3) => all(9),
            "orthonormalize" if bad(0..3) => {
                (0..3).filter(|&j| x[j].is_infinite()).chain(3..9).collect()
            }
            "orthonormalize" if nan(3..6) => (3..9).collect(),
            _ => vec![],
        },
    }
}

fn check_nan_rule(kernel: &Kernel<'_>, s: &[&[f32]], out: &[Vec<f32>], k: Kernels) {
    let n = out.first().map_or(0, |o| o.len());
    let name = kernel.name();
    for e in 0..n {
        let x: Vec<f32> = s.iter().map(|c| c[e]).collect();
        let must = nan_outputs(kernel, &x);
        for c in &must {
            assert!(
                out[*c][e].is_nan(),
                "{name} on {k:?}: output {c} of element {e} is {} for inputs {x:?}",
                out[*c][e]
            );
        }
        if let Kernel::Euler(2 | 3, _) = kernel {
            if !must.is_empty() {
                assert!(
                    out[3][e] == 0.0,
                    "{name} on {k:?}: gimbal flag set for non-finite inputs {x:?}"
                );
            }
        }
        let Kernel::Plain(en) = kernel else { continue };
        let got: Vec<f32> = out.iter().map(|o| o[e]).collect();
        match en.name {
            // The constant entries of the axis rotations stay exact for every angle.
            "rotation_x" | "rotation_y" | "rotation_z" => {
                let constant: &[(usize, f32)] = match en.name {
                    "rotation_x" => &[(0, 1.0), (1, 0.0), (2, 0.0), (3, 0.0), (6, 0.0)],
                    "rotation_y" => &[(1, 0.0), (3, 0.0), (4, 1.0), (5, 0.0), (7, 0.0)],
                    _ => &[(2, 0.0), (5, 0.0), (6, 0.0), (7, 0.0), (8, 1.0)],
                };
                for (c, v) in constant {
                    assert!(
                        got[*c] == *v,
                        "{name} on {k:?}: constant entry {c} is {} for angle {}",
                        got[*c],
                        x[0]
                    );
                }
            }
            // "every finite input still gives a bounded, consistent pair: (sin θ, cos θ) of
            // some θ, both in [−1, 1], sin² + cos² = 1 within 3e-7"; sin(±0) = ±0, cos(±0) = 1.
            "sin_cos" if x[0].is_finite() => {
                let (sn, cs) = (f64::from(got[0]), f64::from(got[1]));
                assert!(
                    sn.abs() <= 1.0 && cs.abs() <= 1.0,
                    "sin_cos on {k:?}: ({sn}, {cs}) for {:e}",
                    x[0]
                );
                let r = (sn * sn + cs * cs - 1.0).abs();
                assert!(r <= 3e-7, "sin_cos on {k:?}: sin² + cos² − 1 = {r:e} for {:e}", x[0]);
                if x[0] == 0.0 {
                    assert!(
                        got[0].to_bits() == x[0].to_bits() && got[1] == 1.0,
                        "sin_cos on {k:?}: {got:?} for {:e}",
                        x[0]
                    );
                }
            }
            // C99's special cases, and the range [−π, π].
            "atan2" if !nan(&x) => {
                let (y, xx, a) = (x[0], x[1], got[0]);
                let pi = core::f32::consts::PI;
                assert!(a.abs() <= pi, "atan2 on {k:?}: {a} for ({y:e}, {xx:e})");
                if y == 0.0 && (xx > 0.0 || (xx == 0.0 && xx.is_sign_positive())) {
                    assert!(
                        a.to_bits() == y.to_bits(),
                        "atan2({y:e}, {xx:e}) on {k:?} = {a:e}, want {y:e}"
                    );
                }
                if y == 0.0 && (xx < 0.0 || (xx == 0.0 && xx.is_sign_negative())) {
                    assert!(a == pi.copysign(y), "atan2({y:e}, {xx:e}) on {k:?} = {a:e}, want ±π");
                }
                if xx == f32::INFINITY && y.is_finite() {
                    assert!(
                        a == 0.0 && a.is_sign_negative() == y.is_sign_negative(),
                        "atan2({y:e}, +∞) on {k:?} = {a:e}"
                    );
                }
                let want = f64::from(y).atan2(f64::from(xx));
                let d = (f64::from(a) - want).abs();
                assert!(
                    d <= 2e-7,
                    "atan2({y:e}, {xx:e}) on {k:?} = {a:e}, want {want:e} (off by {d:e})"
                );
            }
            // Exact endpoints.
            "asin" if x[0] == 0.0 || x[0].abs() == 1.0 => {
                let want =
                    if x[0] == 0.0 { x[0] } else { core::f32::consts::FRAC_PI_2.copysign(x[0]) };
                assert!(
                    got[0].to_bits() == want.to_bits(),
                    "asin({:e}) on {k:?} = {:e}",
                    x[0],
                    got[0]
                );
            }
            "acos" if x[0].abs() == 1.0 => {
                let want = if x[0] > 0.0 { 0.0 } else { core::f32::consts::PI };
                assert!(got[0] == want, "acos({:e}) on {k:?} = {:e}", x[0], got[0]);
            }
            _ => {}
        }
        // The deterministic mode is the f32 reference's bits (lerp, orthonormalize).
        if k.precision() == Mode::Deterministic {
            let want: Option<Vec<f32>> = match en.name {
                "quat_lerp" => {
                    let q = |o: usize| Quat::from_xyzw([x[o], x[o + 1], x[o + 2], x[o + 3]]);
                    Some(reference::quat_lerp(q(0), q(4), x[8]).to_xyzw().to_vec())
                }
                "orthonormalize" => {
                    let m = Mat3::from_cols([
                        [x[0], x[1], x[2]],
                        [x[3], x[4], x[5]],
                        [x[6], x[7], x[8]],
                    ]);
                    Some(reference::orthonormalize(&m).to_cols().concat())
                }
                _ => None,
            };
            if let Some(w) = want {
                for (c, (g, w)) in got.iter().zip(&w).enumerate() {
                    assert_eq!(
                        canonical_bits(*g),
                        canonical_bits(*w),
                        "{name} on {k:?}: output {c} is {g:e}, the f32 reference's {w:e}, for inputs {x:?}"
                    );
                }
            }
        }
    }
}

fn nan(x: &[f32]) -> bool {
    x.iter().any(|v| v.is_nan())
}

/// The `_uniform` and `_broadcast` variants against the per-element kernels with the shared
/// argument repeated: the same bits on every handle.
fn variants(all: &[Entry], s: &[&[f32]], t: f32) {
    let n = s.first().map_or(0, |c| c.len());
    let find = |name: &str| all.iter().find(|e| e.name == name).expect("a catalogue kernel");
    let ts = vec![t; n];
    let m: [f32; 12] = core::array::from_fn(|c| s[c].first().copied().unwrap_or(1.0));
    let ms: Vec<Vec<f32>> = m.iter().map(|x| vec![*x; n]).collect();
    type Uniform = fn(
        &Kernels,
        Quats<'_>,
        Quats<'_>,
        f32,
        QuatsMut<'_>,
    ) -> core::result::Result<(), quatlanes::Error>;
    let uniform: [(&str, Uniform); 4] = [
        ("quat_lerp", Kernels::quat_lerp_uniform),
        ("quat_nlerp", Kernels::quat_nlerp_uniform),
        ("quat_slerp", Kernels::quat_slerp_uniform),
        ("quat_slerp_fast", Kernels::quat_slerp_fast_uniform),
    ];
    type Broadcast = fn(
        &Kernels,
        &[f32; 12],
        Vec3s<'_>,
        Vec3sMut<'_>,
    ) -> core::result::Result<(), quatlanes::Error>;
    let broadcast: [(&str, Broadcast); 2] = [
        ("transform_points", Kernels::transform_points_broadcast),
        ("transform_directions", Kernels::transform_directions_broadcast),
    ];
    for k in all_handles() {
        for (name, f) in uniform {
            let mut inputs: Vec<&[f32]> = s[..8].to_vec();
            inputs.push(&ts);
            let mut want = outputs(n, 4);
            (find(name).run)(k, &inputs, &mut want).expect("equal lengths");
            let mut got = outputs(n, 4);
            let [x, y, z, w] = &mut got[..] else { unreachable!() };
            let a = Quats::new(s[0], s[1], s[2], s[3]).expect("equal lengths");
            let b = Quats::new(s[4], s[5], s[6], s[7]).expect("equal lengths");
            f(&k, a, b, t, QuatsMut::new(x, y, z, w).expect("equal lengths"))
                .expect("equal lengths");
            same_bits(&got, &want, &format!("{name}_uniform (t = {t:e}) on {k:?}"));
        }
        for (name, f) in broadcast {
            let mut inputs: Vec<&[f32]> = ms.iter().map(|v| v.as_slice()).collect();
            inputs.extend_from_slice(&s[12..15]);
            let mut want = outputs(n, 3);
            (find(name).run)(k, &inputs, &mut want).expect("equal lengths");
            let mut got = outputs(n, 3);
            let [x, y, z] = &mut got[..] else { unreachable!() };
            let p = Vec3s::new(s[12], s[13], s[14]).expect("equal lengths");
            f(&k, &m, p, Vec3sMut::new(x, y, z).expect("equal lengths")).expect("equal lengths");
            same_bits(&got, &want, &format!("{name}_broadcast ({m:?}) on {k:?}"));
        }
    }
}

fn mismatched(u: &mut Unstructured<'_>) -> Result<()> {
    let n = u.int_in_range(0..=MAX_LEN)?;
    let all = entries();
    let order = EulerOrder::ALL[u.int_in_range(0..=23usize)?];
    let pick = u.int_in_range(0..=all.len() + EULER_KERNELS.len() - 1)?;
    let kernel = match all.get(pick) {
        Some(e) => Kernel::Plain(e),
        None => Kernel::Euler(pick - all.len(), order),
    };
    let (i, o) = kernel.arity();
    let which = u.int_in_range(0..=i + o - 1)?;
    let longer = u.arbitrary::<bool>()? || n == 0;
    let odd = if longer { n + 1 } else { n - 1 };
    let streams: Vec<Vec<f32>> = (0..i)
        .map(|s| hostile_stream(u, if s == which { odd } else { n }))
        .collect::<Result<_>>()?;
    let refs: Vec<&[f32]> = streams.iter().map(|v| v.as_slice()).collect();
    // The extractions' last output is the gimbal flags, which the catalogue's adapter makes
    // itself: a wrong flag length goes to the kernel directly.
    if let Kernel::Euler(w @ (2 | 3), order) = kernel {
        if which == i + 3 {
            for k in all_handles() {
                let mut angles = outputs(n, 3);
                let mut flags = vec![true; odd];
                let [x, y, z] = &mut angles[..] else { unreachable!() };
                let out = Vec3sMut::new(x, y, z).expect("equal lengths");
                let r = if w == 2 {
                    k.quat_to_euler(
                        order,
                        Quats::new(refs[0], refs[1], refs[2], refs[3]).expect("equal lengths"),
                        out,
                        &mut flags,
                    )
                } else {
                    let m = quatlanes::Mat3s::new(
                        refs[0], refs[1], refs[2], refs[3], refs[4], refs[5], refs[6], refs[7],
                        refs[8],
                    );
                    k.mat3_to_euler(order, m.expect("equal lengths"), out, &mut flags)
                };
                assert!(
                    matches!(r, Err(quatlanes::Error::LengthMismatch { .. })),
                    "{} on {k:?}: {odd} flags for {n} elements gave {r:?}",
                    kernel.name()
                );
                assert!(
                    angles.iter().flatten().all(|x| is_sentinel(*x)) && flags.iter().all(|f| *f),
                    "{}: written before the error",
                    kernel.name()
                );
            }
            return Ok(());
        }
    }
    for k in all_handles() {
        let mut out: Vec<Vec<f32>> =
            (0..o).map(|c| vec![sentinel(); if i + c == which { odd } else { n }]).collect();
        let r = kernel.call(k, &refs, &mut out);
        assert!(
            matches!(r, Err(quatlanes::Error::LengthMismatch { .. })),
            "{} on {k:?}: stream {which} of length {odd} (others {n}) gave {r:?}",
            kernel.name()
        );
        assert!(
            out.iter().flatten().all(|x| is_sentinel(*x)),
            "{}: an output was written before the error",
            kernel.name()
        );
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Accuracy against the f64 reference.

/// `f32`-rounded values in `[lo, hi]`, sometimes exactly zero.
fn value(u: &mut Unstructured<'_>, lo: f64, hi: f64) -> Result<f64> {
    Ok(if u.arbitrary::<u8>()? % 8 == 0 { 0.0 } else { f32_round(in_range(u, lo, hi)?) })
}

/// A magnitude spanning `f32`: log-uniform in `[1e-30, 1e30]`, or 1, rounded.
fn any_scale(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(match u.arbitrary::<u8>()? % 4 {
        0 => 1.0,
        1 => f32_round(log_uniform(u, -3.0, 3.0)?),
        _ => f32_round(log_uniform(u, -30.0, 30.0)?),
    })
}

/// An angle: up to 8π (the tight bounds), sometimes up to `wide`.
fn angle(u: &mut Unstructured<'_>, wide: f64) -> Result<f64> {
    let r = if u.arbitrary::<u8>()? % 4 == 0 { wide } else { 8.0 * PI };
    Ok(match u.arbitrary::<u8>()? % 8 {
        0 => 0.0,
        1 => f32_round(PI * f64::from(u.int_in_range(-16i8..=16)?) / 4.0),
        _ => f32_round(in_range(u, -r, r)?),
    })
}

fn q64(c: [f64; 4]) -> Quat<f64> {
    Quat::from_xyzw(c)
}

fn col(m: &Mat3<f64>) -> [f64; 9] {
    m.to_cols().concat().try_into().unwrap_or([f64::NAN; 9])
}

fn mat_of(m: &[f64]) -> Mat3<f64> {
    Mat3::from_cols([[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]])
}

/// The 4×4 of a column-major 3×4 affine.
fn affine4(m: &[f64]) -> Mat4<f64> {
    Mat4::from_cols([
        [m[0], m[1], m[2], 0.0],
        [m[3], m[4], m[5], 0.0],
        [m[6], m[7], m[8], 0.0],
        [m[9], m[10], m[11], 1.0],
    ])
}

/// Runs the named catalogue kernel on `k` over per-element input rows (already `f32` values).
fn run_rows<const I: usize>(
    k: Kernels,
    name: &str,
    rows: &[[f64; I]],
    outputs: usize,
) -> Vec<Vec<f64>> {
    let all = entries();
    let e = all.iter().find(|e| e.name == name).expect("a catalogue kernel");
    assert_eq!(e.inputs, I, "{name}: input count");
    let streams: Vec<Vec<f32>> =
        (0..I).map(|c| rows.iter().map(|r| r[c] as f32).collect()).collect();
    let refs: Vec<&[f32]> = streams.iter().map(|v| v.as_slice()).collect();
    let mut out = vec![vec![sentinel(); rows.len()]; outputs];
    (e.run)(k, &refs, &mut out).expect("equal lengths are accepted");
    check_written(name, &out);
    out.iter().map(|o| o.iter().map(|x| f64::from(*x)).collect()).collect()
}

/// Every handle's result for every element within `bound(k, row, output, wanted)` of
/// `want(row)`; returns each handle's outputs.
fn verify<const I: usize>(
    name: &str,
    rows: &[[f64; I]],
    outputs: usize,
    want: impl Fn(&[f64; I]) -> Vec<f64>,
    bound: impl Fn(Kernels, &[f64; I], usize, f64) -> f64,
) -> Vec<(Kernels, Vec<Vec<f64>>)> {
    let wants: Vec<Vec<f64>> = rows.iter().map(&want).collect();
    all_handles()
        .into_iter()
        .map(|k| {
            let got = run_rows(k, name, rows, outputs);
            for (e, (row, w)) in rows.iter().zip(&wants).enumerate() {
                for (c, w) in w.iter().enumerate() {
                    let g = got[c][e];
                    let b = bound(k, row, c, *w);
                    let d = if g == *w { 0.0 } else { (g - w).abs() };
                    assert!(d <= b, "{name} on {k:?}: output {c} of element {e} is {g:e}, want {w:e}: off by {d:e} > {b:e}; inputs {row:?}");
                }
            }
            (k, got)
        })
        .collect()
}

fn det(k: Kernels) -> bool {
    k.precision() == Mode::Deterministic
}

/// `n` rows of `K` values from `f`.
fn rows_of<const K: usize>(
    u: &mut Unstructured<'_>,
    n: usize,
    mut f: impl FnMut(&mut Unstructured<'_>) -> Result<Vec<f64>>,
) -> Result<Vec<[f64; K]>> {
    (0..n)
        .map(|_| f(u).map(|r| core::array::from_fn(|c| r.get(c).copied().unwrap_or(0.0))))
        .collect()
}

/// A unit quaternion rounded to `f32`.
fn unit(u: &mut Unstructured<'_>) -> Result<[f64; 4]> {
    Ok(unit_quat(u)?.map(f32_round))
}

fn accuracy(u: &mut Unstructured<'_>) -> Result<()> {
    let n = u.int_in_range(0..=40usize)?;
    let which = u.int_in_range(0..=24u8)?;
    match which {
        // Product of unit quaternions: 1e-6.
        0 => {
            let r = rows_of::<8>(u, n, |u| {
                let a = unit(u)?;
                let b = unit_quat_near(u, a)?.map(f32_round);
                Ok([a, b].concat())
            })?;
            verify(
                "quat_mul",
                &r,
                4,
                |r| {
                    (q64([r[0], r[1], r[2], r[3]]) * q64([r[4], r[5], r[6], r[7]]))
                        .to_xyzw()
                        .to_vec()
                },
                |_, _, _, _| 1e-6,
            );
        }
        // Rotation of a vector: ≤ 1e-6 · max(1, |q|²) · max(1, |v|) against quat_to_mat3(q) · v
        // for any q (non-unit ones of norm 0.5..2 included); the inverse rotation by the
        // transpose.
        1 | 2 => {
            let r = rows_of::<7>(u, n, |u| {
                let s = if u.arbitrary::<bool>()? { 1.0 } else { in_range(u, 0.5, 2.0)? };
                let q = unit_quat(u)?.map(|c| f32_round(c * s));
                let v = [0; 3].map(|_| value(u, -100.0, 100.0).unwrap_or(0.0));
                Ok([&q[..], &v[..]].concat())
            })?;
            let inverse = which == 2;
            let name = if inverse { "inverse_rotate_vec3" } else { "rotate_vec3" };
            verify(
                name,
                &r,
                3,
                |r| {
                    let m = q64([r[0], r[1], r[2], r[3]]).to_mat3();
                    let m = if inverse { m.transpose() } else { m };
                    m.mul_vec3(Vec3::new(r[4], r[5], r[6])).to_array().to_vec()
                },
                |_, r, _, _| {
                    let q2: f64 = r[..4].iter().map(|c| c * c).sum();
                    let v = r[4..].iter().map(|c| c * c).sum::<f64>().sqrt();
                    1e-6 * q2.max(1.0) * v.max(1.0)
                },
            );
        }
        // Normalize any non-zero quaternion (norm 1e-6..1e6): 1e-6.
        3 => {
            let r = rows_of::<4>(u, n, |u| {
                let s = log_uniform(u, -6.0, 6.0)?;
                Ok(unit_quat(u)?.map(|c| f32_round(c * s)).to_vec())
            })?;
            verify(
                "quat_normalize",
                &r,
                4,
                |r| q64(*r).normalize().to_xyzw().to_vec(),
                |_, _, _, _| 1e-6,
            );
        }
        // Quaternion → 3×3 and 3×4 (zero translation): 1e-6 per entry on unit quaternions.
        4 => {
            let r = rows_of::<4>(u, n, |u| Ok(unit(u)?.to_vec()))?;
            verify("quat_to_mat3", &r, 9, |r| col(&q64(*r).to_mat3()).to_vec(), |_, _, _, _| 1e-6);
            verify(
                "quat_to_affine",
                &r,
                12,
                |r| [&col(&q64(*r).to_mat3())[..], &[0.0; 3]].concat(),
                |_, _, c, _| if c >= 9 { 0.0 } else { 1e-6 },
            );
        }
        // 3×3 → quaternion on rotation matrices rounded to f32 (w ≥ 0; up to sign where the
        // reference's w is within 1e-6 of zero, both signs being within the bound of a
        // rotation by π): 1e-6.
        5 => {
            let r = rows_of::<9>(u, n, |u| {
                Ok(col(&q64(unit_quat(u)?).to_mat3()).map(f32_round).to_vec())
            })?;
            for k in all_handles() {
                let got = run_rows(k, "mat3_to_quat", &r, 4);
                for (e, m) in r.iter().enumerate() {
                    let want = Quat::from_mat3(&mat_of(m)).to_xyzw();
                    let g = [0, 1, 2, 3].map(|c| got[c][e]);
                    let d = max_abs_diff(&g, &want);
                    let d = if want[3].abs() < 1e-6 {
                        d.min(max_abs_diff(&g.map(|c| -c), &want))
                    } else {
                        d
                    };
                    assert!(
                        d <= 1e-6,
                        "mat3_to_quat on {k:?}: element {e} off by {d:e}: {g:?} vs {want:?} from {m:?}"
                    );
                    assert!(g[3] >= 0.0, "mat3_to_quat on {k:?}: w < 0: {g:?}");
                }
            }
        }
        // Slerp (2e-6), fast slerp (5e-6 against the exact slerp), nlerp (1e-6), lerp (1.5
        // ulp of the largest term; the f32 reference's bits in the deterministic mode): unit
        // inputs, t ∈ [0, 1]; the endpoints exact.
        6..=9 => {
            let r = rows_of::<9>(u, n, |u| {
                let a = unit(u)?;
                let b = unit_quat_near(u, a)?.map(f32_round);
                let t = match u.arbitrary::<u8>()? % 4 {
                    0 => 0.0,
                    1 => 1.0,
                    _ => f32_round(unit_interval(u)?),
                };
                Ok([&a[..], &b[..], &[t]].concat())
            })?;
            let ab =
                |r: &[f64; 9]| (q64([r[0], r[1], r[2], r[3]]), q64([r[4], r[5], r[6], r[7]]), r[8]);
            let shortest = |r: &[f64; 9]| {
                let (a, b, _) = ab(r);
                if a.dot(b) < 0.0 { -b } else { b }
            };
            // Where a·b is within rounding of 0 the shortest path is a coin toss between two
            // far-apart answers (the f32 and f64 dot products may disagree on the sign).
            let tie = |r: &[f64; 9]| {
                let (a, b, _) = ab(r);
                a.dot(b).abs() < 1e-6
            };
            let slack = |r: &[f64; 9], bound: f64| if tie(r) { f64::INFINITY } else { bound };
            // "Exactly a at t = 0 and exactly b' at t = 1" (up to the sign of zeros).
            let endpoints = |name: &str, got: &[(Kernels, Vec<Vec<f64>>)]| {
                for (k, out) in got {
                    for (e, row) in r.iter().enumerate().filter(|(_, row)| !tie(row)) {
                        let want = if row[8] == 0.0 {
                            [row[0], row[1], row[2], row[3]]
                        } else if row[8] == 1.0 {
                            shortest(row).to_xyzw()
                        } else {
                            continue;
                        };
                        let g = [0, 1, 2, 3].map(|c| out[c][e]);
                        assert!(
                            g == want,
                            "{name} on {k:?}: t = {} gives {g:?}, not {want:?}",
                            row[8]
                        );
                    }
                }
            };
            let slerp = |r: &[f64; 9]| {
                let (a, b, t) = ab(r);
                reference::quat_slerp(a, b, t).to_xyzw().to_vec()
            };
            match which {
                6 => endpoints(
                    "quat_slerp",
                    &verify("quat_slerp", &r, 4, slerp, |_, r, _, _| slack(r, 2e-6)),
                ),
                7 => endpoints(
                    "quat_slerp_fast",
                    &verify("quat_slerp_fast", &r, 4, slerp, |_, r, _, _| slack(r, 5e-6)),
                ),
                8 => {
                    verify(
                        "quat_nlerp",
                        &r,
                        4,
                        |r| {
                            let (a, b, t) = ab(r);
                            reference::quat_nlerp(a, b, t).to_xyzw().to_vec()
                        },
                        |_, r, _, _| slack(r, 1e-6),
                    );
                }
                _ => {
                    let got = verify(
                        "quat_lerp",
                        &r,
                        4,
                        |r| {
                            let (a, b, t) = ab(r);
                            reference::quat_lerp(a, b, t).to_xyzw().to_vec()
                        },
                        // 1.5·2⁻²³·(|(1 − t)·a| + |t·b|): the rounding of 1 − t, of both
                        // products and of the sum (not "1.5 ulp of the largest term", which
                        // the sum's own rounding exceeds when both terms have one sign; see
                        // tests/fuzz_regressions.rs).
                        |_, r, c, _| {
                            let terms = ((1.0 - r[8]) * r[c]).abs() + (r[8] * r[c + 4]).abs();
                            1.5 * f64::from(f32::EPSILON) * terms
                        },
                    );
                    for (k, out) in got.iter().filter(|(k, _)| det(*k)) {
                        for (e, row) in r.iter().enumerate() {
                            let x = row.map(|v| v as f32);
                            let w = reference::quat_lerp(
                                Quat::from_xyzw([x[0], x[1], x[2], x[3]]),
                                Quat::from_xyzw([x[4], x[5], x[6], x[7]]),
                                x[8],
                            )
                            .to_xyzw();
                            for c in 0..4 {
                                assert!(
                                    out[c][e] == f64::from(w[c]),
                                    "quat_lerp on {k:?}: not the f32 reference's bits at {e}"
                                );
                            }
                        }
                    }
                }
            }
        }
        // Euler → quaternion and → 3×3: 1e-6 for |angle| ≤ 8π, 4e-6 up to 1e4.
        10 => {
            let order = EulerOrder::ALL[u.int_in_range(0..=23usize)?];
            let r =
                rows_of::<3>(u, n, |u| Ok([0; 3].map(|_| angle(u, 1e4).unwrap_or(0.0)).to_vec()))?;
            let bound =
                |r: &[f64; 3]| if r.iter().all(|a| a.abs() <= 8.0 * PI) { 1e-6 } else { 4e-6 };
            for (which, outs) in [(0usize, 4usize), (1, 9)] {
                let s: Vec<Vec<f32>> =
                    (0..3).map(|c| r.iter().map(|x| x[c] as f32).collect()).collect();
                let refs: Vec<&[f32]> = s.iter().map(|v| v.as_slice()).collect();
                for k in all_handles() {
                    let mut out = vec![vec![sentinel(); n]; outs];
                    euler_run(which, order, k, &refs, &mut out)
                        .expect("equal lengths are accepted");
                    for (e, a) in r.iter().enumerate() {
                        let want: Vec<f64> = if which == 0 {
                            reference::euler_to_quat(order, *a).to_xyzw().to_vec()
                        } else {
                            col(&reference::euler_to_mat3(order, *a)).to_vec()
                        };
                        let g: Vec<f64> = out.iter().map(|o| f64::from(o[e])).collect();
                        let d = max_abs_diff(&g, &want);
                        let name = EULER_KERNELS[which].0;
                        assert!(
                            d <= bound(a),
                            "{name} {} on {k:?}: {a:?} off by {d:e}: {g:?} vs {want:?}",
                            order.scipy_name()
                        );
                    }
                }
            }
        }
        // Conjugate (exact), inverse (1e-6 relative to the result), dot (1e-6 on unit inputs),
        // length (1e-6 relative), on quaternions of norm 1e-6..1e6 (unit ones for the dot).
        11 => {
            let r = rows_of::<8>(u, n, |u| {
                let s = if u.arbitrary::<bool>()? { 1.0 } else { log_uniform(u, -6.0, 6.0)? };
                let a = unit_quat(u)?;
                let b = unit_quat_near(u, a)?.map(f32_round);
                Ok([a.map(|c| f32_round(c * s)), b].concat())
            })?;
            let a = |r: &[f64; 8]| q64([r[0], r[1], r[2], r[3]]);
            let b = |r: &[f64; 8]| q64([r[4], r[5], r[6], r[7]]);
            let q: Vec<[f64; 4]> = r.iter().map(|r| [r[0], r[1], r[2], r[3]]).collect();
            verify(
                "quat_conjugate",
                &q,
                4,
                |r| q64(*r).conjugate().to_xyzw().to_vec(),
                |_, _, _, _| 0.0,
            );
            verify(
                "quat_inverse",
                &q,
                4,
                |r| q64(*r).inverse().to_xyzw().to_vec(),
                |_, r, _, _| 1e-6 * q64(*r).inverse().norm(),
            );
            verify("quat_length", &q, 1, |r| vec![q64(*r).norm()], |_, _, _, w| 1e-6 * w);
            let unit_rows: Vec<[f64; 8]> =
                r.iter().filter(|r| (a(r).norm() - 1.0).abs() < 1e-6).copied().collect();
            verify("quat_dot", &unit_rows, 1, |r| vec![a(r).dot(b(r))], |_, _, _, _| 1e-6);
        }
        // Axis-angle → quaternion: axes of any length (zero components included, the zero
        // axis the identity), |θ| ≤ 2·10⁵: 3e-7 deterministic, 4e-7 fast.
        12 => {
            let r = rows_of::<4>(u, n, |u| {
                let s = any_scale(u)?;
                let zero = u.arbitrary::<u8>()? % 16 == 0;
                let axis = [0; 3].map(|_| {
                    if zero {
                        0.0
                    } else {
                        value(u, -1.0, 1.0).map(|c| f32_round(c * s)).unwrap_or(0.0)
                    }
                });
                Ok([&axis[..], &[angle(u, 2e5)?]].concat())
            })?;
            verify(
                "axis_angle_to_quat",
                &r,
                4,
                |r| {
                    let axis = Vec3::new(r[0], r[1], r[2]);
                    if r[..3].iter().all(|c| *c == 0.0) {
                        vec![0.0, 0.0, 0.0, 1.0]
                    } else {
                        // The f64 reference on the f64 normalised axis (it rescales too).
                        Quat::from_axis_angle(axis, r[3]).to_xyzw().to_vec()
                    }
                },
                |k, _, _, _| if det(k) { 3e-7 } else { 4e-7 },
            );
        }
        // Quaternion → axis-angle, any non-zero length (1e-30..1e30): axis 3e-7 / 4e-7, angle
        // 5e-7 (both modes).
        13 => {
            let r = rows_of::<4>(u, n, |u| {
                let s = any_scale(u)?;
                Ok(unit_quat(u)?.map(|c| f32_round(c * s)).to_vec())
            })?;
            let r: Vec<[f64; 4]> = r.into_iter().filter(|q| q.iter().any(|c| *c != 0.0)).collect();
            verify(
                "quat_to_axis_angle",
                &r,
                4,
                |r| {
                    let (axis, a) = q64(*r).to_axis_angle();
                    [&axis.to_array()[..], &[a]].concat()
                },
                |k, _, c, _| {
                    if c == 3 {
                        5e-7
                    } else if det(k) {
                        3e-7
                    } else {
                        4e-7
                    }
                },
            );
        }
        // Rotation vector → quaternion: 3e-7 for |v| ≤ π, 1e-6 for |v| ≤ 4π, 3e-7 + 8e-8·|v|
        // beyond (here up to 2·10⁵), both modes.
        14 => {
            let r = rows_of::<3>(u, n, |u| {
                let dir = unit_quat(u)?;
                let len = match u.arbitrary::<u8>()? % 4 {
                    0 => log_uniform(u, -38.0, 0.0)?,
                    1 => in_range(u, 0.0, PI)?,
                    2 => in_range(u, 0.0, 4.0 * PI)?,
                    _ => log_uniform(u, 0.0, 5.3)?,
                };
                Ok([0, 1, 2].map(|c| f32_round(dir[c] * len)).to_vec())
            })?;
            verify(
                "rotvec_to_quat",
                &r,
                4,
                |r| reference::rotvec_to_quat(Vec3::new(r[0], r[1], r[2])).to_xyzw().to_vec(),
                |_, r, _, _| {
                    let l = Vec3::new(r[0], r[1], r[2]).length();
                    if l <= PI {
                        3e-7
                    } else if l <= 4.0 * PI {
                        1e-6
                    } else {
                        3e-7 + 8e-8 * l
                    }
                },
            );
        }
        // Quaternion → shortest rotation vector, any non-zero length: 8e-7 / 1.2e-6.
        15 => {
            let r = rows_of::<4>(u, n, |u| {
                let s = any_scale(u)?;
                Ok(unit_quat(u)?.map(|c| f32_round(c * s)).to_vec())
            })?;
            let r: Vec<[f64; 4]> = r.into_iter().filter(|q| q.iter().any(|c| *c != 0.0)).collect();
            verify(
                "quat_to_rotvec",
                &r,
                3,
                |r| reference::quat_to_rotvec(q64(*r).normalize()).to_array().to_vec(),
                |k, _, _, _| if det(k) { 8e-7 } else { 1.2e-6 },
            );
        }
        // Rx, Ry, Rz: 2e-7 per entry for |θ| ≤ 8π, 1e-6 up to 1e4.
        16 => {
            let r = rows_of::<1>(u, n, |u| Ok(vec![angle(u, 1e4)?]))?;
            let bound = |r: &[f64; 1]| if r[0].abs() <= 8.0 * PI { 2e-7 } else { 1e-6 };
            verify(
                "rotation_x",
                &r,
                9,
                |r| col(&reference::rotation_x(r[0])).to_vec(),
                |_, r, _, _| bound(r),
            );
            verify(
                "rotation_y",
                &r,
                9,
                |r| col(&reference::rotation_y(r[0])).to_vec(),
                |_, r, _, _| bound(r),
            );
            verify(
                "rotation_z",
                &r,
                9,
                |r| col(&reference::rotation_z(r[0])).to_vec(),
                |_, r, _, _| bound(r),
            );
        }
        // Gram–Schmidt on rotations perturbed by ≤ 0.1 per entry: 1e-6 per entry.
        17 => {
            let r = rows_of::<9>(u, n, |u| {
                let m = col(&q64(unit_quat(u)?).to_mat3());
                let e = if u.arbitrary::<bool>()? { 0.1 } else { log_uniform(u, -7.0, -1.0)? };
                Ok(m.iter().map(|x| f32_round(x + in_range(u, -e, e).unwrap_or(0.0))).collect())
            })?;
            verify(
                "orthonormalize",
                &r,
                9,
                |r| col(&reference::orthonormalize(&mat_of(r))).to_vec(),
                |_, _, _, _| 1e-6,
            );
        }
        // TRS → affine: 1e-6·|s_j| on column j for unit r; the translation exact.
        18 => {
            let r = rows_of::<10>(u, n, |u| {
                let t = [0; 3].map(|_| value(u, -100.0, 100.0).unwrap_or(0.0));
                let q = unit(u)?;
                let s = [0; 3].map(|_| value(u, -4.0, 4.0).unwrap_or(1.0));
                Ok([&t[..], &q[..], &s[..]].concat())
            })?;
            verify(
                "trs_to_affine",
                &r,
                12,
                |r| {
                    let m = reference::trs_to_affine(
                        Vec3::new(r[0], r[1], r[2]),
                        q64([r[3], r[4], r[5], r[6]]),
                        Vec3::new(r[7], r[8], r[9]),
                    );
                    m.to_cols()[..4].iter().flat_map(|c| c[..3].to_vec()).collect()
                },
                |_, r, c, _| if c >= 9 { 0.0 } else { 1e-6 * r[7 + c / 3].abs() },
            );
        }
        // Points and directions by 3×4 affines: 1e-6·(Σ_j |m_ij p_j| + |t_i|).
        19 => {
            let r = rows_of::<15>(u, n, |u| {
                Ok((0..15)
                    .map(|c| {
                        value(
                            u,
                            if c < 12 { -4.0 } else { -100.0 },
                            if c < 12 { 4.0 } else { 100.0 },
                        )
                        .unwrap_or(0.0)
                    })
                    .collect())
            })?;
            let sum = |r: &[f64; 15], i: usize, points: bool| -> f64 {
                (0..3).map(|j| (r[3 * j + i] * r[12 + j]).abs()).sum::<f64>()
                    + if points { r[9 + i].abs() } else { 0.0 }
            };
            let p = |r: &[f64; 15]| Vec3::new(r[12], r[13], r[14]);
            verify(
                "transform_points",
                &r,
                3,
                |r| reference::transform_point3(&affine4(r), p(r)).to_array().to_vec(),
                |_, r, i, _| 1e-6 * sum(r, i, true),
            );
            verify(
                "transform_directions",
                &r,
                3,
                |r| reference::transform_direction3(&affine4(r), p(r)).to_array().to_vec(),
                |_, r, i, _| 1e-6 * sum(r, i, false),
            );
        }
        // Points by 4×4 with the perspective divide: 1e-6·(S_i + |out_i|·S_w)/|w'|, with
        // `|w'| ≥ 0.4` here; directions by the upper-left 3×3: 1e-6·Σ_j |m_ij d_j|; affine
        // 4×4s give transform_points' bits in the deterministic mode.
        20 => {
            let affine = u.arbitrary::<bool>()?;
            let r = rows_of::<19>(u, n, |u| {
                let mut m: Vec<f64> = (0..16).map(|_| value(u, -4.0, 4.0).unwrap_or(0.0)).collect();
                for c in [3, 7, 11] {
                    m[c] = if affine { 0.0 } else { value(u, -0.05, 0.05)? };
                }
                m[15] = if affine { 1.0 } else { value(u, 1.0, 2.0)?.max(1.0) };
                let p = [0; 3].map(|_| value(u, -4.0, 4.0).unwrap_or(0.0));
                Ok([&m[..], &p[..]].concat())
            })?;
            let m4 = |r: &[f64; 19]| {
                Mat4::from_cols([
                    [r[0], r[1], r[2], r[3]],
                    [r[4], r[5], r[6], r[7]],
                    [r[8], r[9], r[10], r[11]],
                    [r[12], r[13], r[14], r[15]],
                ])
            };
            let hom = |r: &[f64; 19]| m4(r).mul_array([r[16], r[17], r[18], 1.0]);
            let s = |r: &[f64; 19], i: usize| {
                (0..3).map(|j| (r[4 * j + i] * r[16 + j]).abs()).sum::<f64>() + r[12 + i].abs()
            };
            let got = verify(
                "transform_points_mat4",
                &r,
                3,
                |r| {
                    let h = hom(r);
                    vec![h[0] / h[3], h[1] / h[3], h[2] / h[3]]
                },
                |_, r, i, w| 1e-6 * (s(r, i) + w.abs() * s(r, 3)) / hom(r)[3].abs(),
            );
            verify(
                "transform_directions_mat4",
                &r,
                3,
                |r| {
                    reference::transform_direction3(&m4(r), Vec3::new(r[16], r[17], r[18]))
                        .to_array()
                        .to_vec()
                },
                |_, r, i, _| 1e-6 * (0..3).map(|j| (r[4 * j + i] * r[16 + j]).abs()).sum::<f64>(),
            );
            if affine {
                let a: Vec<[f64; 15]> = r
                    .iter()
                    .map(|r| core::array::from_fn(|c| if c < 12 { r[c + c / 3] } else { r[c + 4] }))
                    .collect();
                for (k, g) in got.iter().filter(|(k, _)| det(*k)) {
                    let w = run_rows(*k, "transform_points", &a, 3);
                    assert!(
                        g == &w,
                        "transform_points_mat4 on {k:?}: an affine matrix does not give transform_points' bits"
                    );
                }
            }
        }
        // 2D points and directions by homogeneous 3×3s: 1e-6·(Σ_j |m_ij p_j| + |m_i2|).
        21 => {
            let r = rows_of::<11>(u, n, |u| {
                Ok((0..11).map(|_| value(u, -4.0, 4.0).unwrap_or(0.0)).collect())
            })?;
            let sum = |r: &[f64; 11], i: usize, points: bool| -> f64 {
                (0..2).map(|j| (r[3 * j + i] * r[9 + j]).abs()).sum::<f64>()
                    + if points { r[6 + i].abs() } else { 0.0 }
            };
            let p = |r: &[f64; 11]| Vec2::new(r[9], r[10]);
            let v2 = |v: Vec2<f64>| vec![v.x, v.y];
            verify(
                "transform_points_2d",
                &r,
                2,
                |r| v2(reference::transform_point2(&mat_of(r), p(r))),
                |_, r, i, _| 1e-6 * sum(r, i, true),
            );
            verify(
                "transform_directions_2d",
                &r,
                2,
                |r| v2(reference::transform_direction2(&mat_of(r), p(r))),
                |_, r, i, _| 1e-6 * sum(r, i, false),
            );
        }
        // sin_cos: 1e-7 on [−8π, 8π], 1.5e-7 on [−1e5, 1e5].
        22 => {
            let r = rows_of::<1>(u, n, |u| Ok(vec![angle(u, 1e5)?]))?;
            verify(
                "sin_cos",
                &r,
                2,
                |r| vec![r[0].sin(), r[0].cos()],
                |_, r, _, _| if r[0].abs() <= 8.0 * PI { 1e-7 } else { 1.5e-7 },
            );
        }
        // atan2: 2e-7 for every pair of finite inputs (tiny and huge included).
        23 => {
            let r = rows_of::<2>(u, n, |u| {
                Ok([0; 2]
                    .map(|_| {
                        let s = any_scale(u).unwrap_or(1.0);
                        value(u, -1.0, 1.0).map(|v| f32_round(v * s)).unwrap_or(0.0)
                    })
                    .to_vec())
            })?;
            verify("atan2", &r, 1, |r| vec![r[0].atan2(r[1])], |_, _, _, _| 2e-7);
        }
        // asin 1.4e-7, acos 2e-7 on [−1, 1] (endpoints and near them included).
        _ => {
            let r =
                rows_of::<1>(u, n, |u| {
                    Ok(vec![match u.arbitrary::<u8>()? % 4 {
                        0 => f64::from(hostile_f32(u)?.clamp(-1.0, 1.0)).max(-1.0),
                        1 => (1.0 - log_uniform(u, -8.0, 0.0)?).copysign(in_range(u, -1.0, 1.0)?)
                            as f32 as f64,
                        _ => value(u, -1.0, 1.0)?,
                    }])
                })?;
            let r: Vec<[f64; 1]> = r.into_iter().filter(|x| x[0].is_finite()).collect();
            verify("asin", &r, 1, |r| vec![r[0].asin()], |_, _, _, _| 1.4e-7);
            verify("acos", &r, 1, |r| vec![r[0].acos()], |_, _, _, _| 2e-7);
        }
    }
    Ok(())
}
