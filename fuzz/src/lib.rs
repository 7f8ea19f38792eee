//! Shared decoding and checking helpers for the quatlanes fuzz targets.
//!
//! Every target reads its input with [`arbitrary::Unstructured`]. Floats come from
//! [`hostile_f32`], which spends one tag byte to choose between the values kernels find
//! hardest (NaN with any payload, ±∞, ±0, denormals, huge and tiny magnitudes, exact
//! rotation constants) and ordinary ones. Accuracy checks instead derive well-formed inputs
//! (unit quaternions, bounded vectors) in `f64` from the bytes and round them to `f32`, so
//! the `f64` reference runs on exactly the values the kernels see.

use arbitrary::{Result, Unstructured};
use quatlanes::{Backend, Kernels, Mode};

/// The bit pattern written into output buffers before a kernel runs: a signalling NaN that
/// [`hostile_f32`] never produces and IEEE arithmetic never returns, so an element still
/// holding it after a successful call was not written.
pub const SENTINEL_BITS: u32 = 0x7f80_dead;

/// The sentinel as a float.
pub fn sentinel() -> f32 {
    f32::from_bits(SENTINEL_BITS)
}

/// True if `x` is the sentinel (bit for bit).
pub fn is_sentinel(x: f32) -> bool {
    x.to_bits() == SENTINEL_BITS
}

/// Every backend this CPU runs, in the deterministic mode (the scalar one first).
pub fn deterministic_backends() -> Vec<Kernels> {
    Backend::available().filter_map(|b| Kernels::with_backend(b).ok()).collect()
}

/// Every backend this CPU runs, in both modes.
pub fn all_handles() -> Vec<Kernels> {
    deterministic_backends().into_iter().flat_map(|k| [k, k.mode(Mode::Fast)]).collect()
}

/// The scalar backend, deterministic: the model every other deterministic backend matches.
pub fn scalar() -> Kernels {
    Kernels::with_backend(Backend::Scalar).unwrap_or_default()
}

/// The bits of a value with every NaN mapped to one pattern (payloads differ by ISA).
pub fn canonical_bits(x: f32) -> u32 {
    if x.is_nan() { 0x7fc0_0000 } else { x.to_bits() }
}

/// A float chosen to hurt: one tag byte picks the kind, further bytes its value.
pub fn hostile_f32(u: &mut Unstructured<'_>) -> Result<f32> {
    let tag: u8 = u.arbitrary()?;
    let sign = if tag & 0x80 != 0 { -1.0f32 } else { 1.0 };
    let x = match tag & 0x1f {
        0 => f32::NAN,
        1 => f32::INFINITY,
        2 => 0.0,
        // A denormal (any of them).
        3 => f32::from_bits(u.int_in_range(1u32..=0x007f_ffff)?),
        // Huge: 2^100 .. f32::MAX.
        4 => f32::from_bits(u.int_in_range(0x71800000u32..=0x7f7f_ffff)?),
        // Tiny but normal: 2^-126 .. 2^-60.
        5 => f32::from_bits(u.int_in_range(0x0080_0000u32..=0x2180_0000)?),
        6 => 1.0,
        7 => 0.5,
        8 => core::f32::consts::PI,
        9 => core::f32::consts::FRAC_PI_2,
        10 => core::f32::consts::FRAC_1_SQRT_2,
        11 => f32::MAX,
        12 => f32::MIN_POSITIVE,
        13 => f32::EPSILON,
        // Any bit pattern: NaN payloads, both signs, every exponent.
        14 | 15 => {
            let b: u32 = u.arbitrary()?;
            let x = f32::from_bits(b);
            if is_sentinel(x) { f32::NAN } else { x }
        }
        // Just below or above 1 (|q| ≈ 1, cos ≈ 1, asin/acos domain edges).
        16 => 1.0 - f32::EPSILON * f32::from(u.int_in_range(0u8..=8)?),
        17 => 1.0 + f32::EPSILON * f32::from(u.int_in_range(0u8..=8)?),
        // Moderately large (trigonometric range reduction): up to 2^24.
        18 => f32::from(u.arbitrary::<u16>()?) * 256.0 + f32::from(u.arbitrary::<u8>()?),
        // Ordinary values in [-2, 2).
        _ => f32::from(u.arbitrary::<i16>()?) / 16384.0,
    };
    Ok(if x.is_nan() { x } else { x * sign })
}

/// `n` hostile floats.
pub fn hostile_stream(u: &mut Unstructured<'_>, n: usize) -> Result<Vec<f32>> {
    (0..n).map(|_| hostile_f32(u)).collect()
}

/// A uniform-ish value in `[lo, hi]` from two bytes.
pub fn unit_interval(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(f64::from(u.arbitrary::<u16>()?) / f64::from(u16::MAX))
}

/// A value in `[lo, hi]`.
pub fn in_range(u: &mut Unstructured<'_>, lo: f64, hi: f64) -> Result<f64> {
    Ok(lo + (hi - lo) * unit_interval(u)?)
}

/// A log-uniform magnitude in `[10^lo, 10^hi]`.
pub fn log_uniform(u: &mut Unstructured<'_>, lo: f64, hi: f64) -> Result<f64> {
    Ok(10f64.powf(in_range(u, lo, hi)?))
}

/// A unit quaternion `[x, y, z, w]` in `f64`, biased towards the hard cases: the identity,
/// rotations by π (`w = 0`), single-axis rotations, `w` near zero, and general ones.
pub fn unit_quat(u: &mut Unstructured<'_>) -> Result<[f64; 4]> {
    let tag: u8 = u.arbitrary()?;
    let mut q = match tag % 8 {
        0 => [0.0, 0.0, 0.0, 1.0],
        // A rotation by π about a coordinate axis.
        1 => {
            let mut q = [0.0; 4];
            q[usize::from(tag / 8) % 3] = 1.0;
            q
        }
        // A rotation about a coordinate axis.
        2 => {
            let half = in_range(u, -core::f64::consts::PI, core::f64::consts::PI)?;
            let mut q = [0.0, 0.0, 0.0, half.cos()];
            q[usize::from(tag / 8) % 3] = half.sin();
            q
        }
        // `w` within 1e-3 of zero (rotations near π).
        3 => {
            let v = [0; 3].map(|_| f64::from(u.arbitrary::<i16>().unwrap_or(1)));
            [v[0], v[1], v[2], in_range(u, -1e-3, 1e-3)? * (v[0].abs() + v[1].abs() + v[2].abs())]
        }
        _ => [0; 4].map(|_| f64::from(u.arbitrary::<i16>().unwrap_or(0))),
    };
    let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if !(n > 1e-9) || !n.is_finite() {
        return Ok([0.0, 0.0, 0.0, 1.0]);
    }
    for c in &mut q {
        *c /= n;
    }
    Ok(q)
}

/// A unit quaternion near `a` (`normalize(a + ε·r)`, `ε` log-uniform in `[1e-8, 1]`), its
/// antipode, `a` itself, or an unrelated one: the interpolation kernels' hard cases.
pub fn unit_quat_near(u: &mut Unstructured<'_>, a: [f64; 4]) -> Result<[f64; 4]> {
    let tag: u8 = u.arbitrary()?;
    Ok(match tag % 6 {
        0 => a,
        1 => a.map(|c| -c),
        2 | 3 => {
            let r = unit_quat(u)?;
            let e = log_uniform(u, -8.0, 0.0)?;
            let s = if tag % 2 == 0 { 1.0 } else { -1.0 };
            let q = [0, 1, 2, 3].map(|i| s * a[i] + e * r[i]);
            let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            if n > 1e-9 { q.map(|c| c / n) } else { a }
        }
        _ => unit_quat(u)?,
    })
}

/// Rounds to `f32` and back: the value the kernels see, for the `f64` reference.
pub fn f32_round(x: f64) -> f64 {
    f64::from(x as f32)
}

/// Asserts that two sets of output streams hold the same bits (every NaN alike): stream `c`,
/// element `e` of each.
pub fn same_bits(a: &[Vec<f32>], b: &[Vec<f32>], what: &str) {
    for (c, (x, y)) in a.iter().zip(b).enumerate() {
        for (e, (x, y)) in x.iter().zip(y).enumerate() {
            assert_eq!(
                canonical_bits(*x),
                canonical_bits(*y),
                "{what}: output {c} of element {e}: {x:e} vs {y:e}"
            );
        }
    }
}

/// The largest absolute difference between two component lists (∞ if one is NaN and the
/// other not).
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| if x.is_nan() || y.is_nan() { f64::INFINITY } else { (x - y).abs() })
        .fold(0.0, f64::max)
}
