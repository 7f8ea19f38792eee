//! Batched construction of the elementary rotations Rx, Ry, Rz.
//!
//! Error bound against the f64 reference (see the README's table), deterministic and fast
//! mode alike (the sine and cosine are the crate's own polynomials, without FMA): that of
//! the crate's `sin_cos`, ≤ 2e-7 absolute per entry for angles in
//! `[−8π, 8π]` and ≤ 1e-6 up to `|θ| = 1e4`; the constant entries are exact.

use crate::dispatch::Kernel;
use crate::lanes::math::sin_cos;
use crate::lanes::{self, Precision, Simd, Vector};
use crate::soa::{Mat3sMut, expect_len};
use crate::{Error, Kernels};

// Which coordinate axis a rotation turns about (the const parameter of `AxisRotation`).
const X: u8 = 0;
const Y: u8 = 1;
const Z: u8 = 2;

/// The column-major entries of the elementary rotation about `AXIS` by the angle whose sine
/// and cosine are `s` and `c`.
#[inline(always)]
fn elementary<V: Vector, const AXIS: u8>(s: V, c: V) -> [V; 9] {
    let (o, l) = (s.splat_like(0.0), s.splat_like(1.0));
    match AXIS {
        // | 1 0 0 ; 0 c −s ; 0 s c |
        X => [l, o, o, o, c, s, o, -s, c],
        // | c 0 s ; 0 1 0 ; −s 0 c |
        Y => [c, o, -s, o, l, o, s, o, c],
        // | c −s 0 ; s c 0 ; 0 0 1 |
        _ => [c, s, o, -s, c, o, o, o, l],
    }
}

struct AxisRotation<'a, const AXIS: u8> {
    angles: &'a [f32],
    out: Mat3sMut<'a>,
}

impl<const AXIS: u8> Kernel for AxisRotation<'_, AXIS> {
    type Output = ();
    #[inline(always)]
    fn run<S: Simd, P: Precision>(self, s: S) {
        lanes::map(
            s,
            [self.angles],
            self.out.c,
            #[inline(always)]
            |[theta]| {
                let (sin, cos) = sin_cos(theta);
                elementary::<S::V, AXIS>(sin, cos)
            },
        );
    }
}

impl Kernels {
    /// `out[i] = Rx(angles[i])`: the rotation by `angles[i]` radians about `+x` (right-hand
    /// rule, turns `+y` towards `+z`), column-major:
    ///
    /// ```text
    /// | 1   0    0  |
    /// | 0   c   −s  |     c = cos θ, s = sin θ
    /// | 0   s    c  |
    /// ```
    ///
    /// A NaN or ±∞ angle gives NaN in the four trigonometric entries (the constant entries
    /// stay exact), never a panic.
    ///
    /// Error bound: ≤ 2e-7 absolute per entry for `|θ| ≤ 8π`, ≤ 1e-6 up to `|θ| = 1e4`.
    /// `out` must have the same length as `angles` ([`Error::LengthMismatch`] otherwise,
    /// before anything is written).
    pub fn rotation_x(&self, angles: &[f32], out: Mat3sMut<'_>) -> Result<(), Error> {
        expect_len("out", angles.len(), out.len())?;
        self.run(AxisRotation::<X> { angles, out });
        Ok(())
    }

    /// `out[i] = Ry(angles[i])`: the rotation about `+y` (turns `+z` towards `+x`; note the
    /// sign pattern, the `−s` sits in the bottom row):
    ///
    /// ```text
    /// |  c   0   s |
    /// |  0   1   0 |
    /// | −s   0   c |
    /// ```
    ///
    /// Same non-finite behaviour and error bound as [`rotation_x`](Kernels::rotation_x).
    pub fn rotation_y(&self, angles: &[f32], out: Mat3sMut<'_>) -> Result<(), Error> {
        expect_len("out", angles.len(), out.len())?;
        self.run(AxisRotation::<Y> { angles, out });
        Ok(())
    }

    /// `out[i] = Rz(angles[i])`: the rotation about `+z` (turns `+x` towards `+y`):
    ///
    /// ```text
    /// | c  −s   0 |
    /// | s   c   0 |
    /// | 0   0   1 |
    /// ```
    ///
    /// Same non-finite behaviour and error bound as [`rotation_x`](Kernels::rotation_x).
    pub fn rotation_z(&self, angles: &[f32], out: Mat3sMut<'_>) -> Result<(), Error> {
        expect_len("out", angles.len(), out.len())?;
        self.run(AxisRotation::<Z> { angles, out });
        Ok(())
    }
}
