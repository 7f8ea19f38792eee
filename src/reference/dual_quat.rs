//! Dual quaternions: rigid transforms for dual-quaternion skinning.
//!
//! A dual quaternion is `σ = r + ε d` with `ε² = 0`, `r` (the real part) and `d` (the dual
//! part) ordinary quaternions. The rigid transform "rotate by the unit quaternion `r`, then
//! translate by `t`" is `r + ε·½(0, t)·r`. A unit dual quaternion has `|r| = 1` and
//! `r·d = 0` (4D dot product). The product `a * b` applies `b` first, then `a`, like the
//! quaternion and matrix products.

use super::{Float, Quat, Vec3};
use core::ops::{Add, Mul, Neg, Sub};

/// A dual quaternion `real + ε·dual` (`ε² = 0`); as a rigid transform, `real` is the rotation
/// and `dual = ½·(0, t)·real` encodes the translation `t`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DualQuat<F> {
    /// Real part: the rotation quaternion.
    pub real: Quat<F>,
    /// Dual part: `½·(0, t)·real` for a rigid transform with translation `t`.
    pub dual: Quat<F>,
}

impl<F: Float> DualQuat<F> {
    /// `real + ε·dual`, as given.
    pub const fn new(real: Quat<F>, dual: Quat<F>) -> Self {
        DualQuat { real, dual }
    }

    /// The identity transform `1 + ε·0`.
    pub const fn identity() -> Self {
        DualQuat { real: Quat::identity(), dual: Quat::new(F::ZERO, F::ZERO, F::ZERO, F::ZERO) }
    }

    /// The rigid transform `p ↦ R(q)·p + t`: rotation by the unit quaternion `q` first, then
    /// translation by `t`; `real = q`, `dual = ½·(0, t)·q`. `q` is not normalised here.
    pub fn from_rotation_translation(q: Quat<F>, t: Vec3<F>) -> Self {
        DualQuat { real: q, dual: (Quat::pure(t) * q).scale(F::HALF) }
    }

    /// The pure rotation by the unit quaternion `q` (`dual = 0`).
    pub fn from_rotation(q: Quat<F>) -> Self {
        Self::from_rotation_translation(q, Vec3::zero())
    }

    /// The pure translation by `t`: `1 + ε·½(0, t)`.
    pub fn from_translation(t: Vec3<F>) -> Self {
        Self::from_rotation_translation(Quat::identity(), t)
    }

    /// The rotation part: the real quaternion (unit for a unit dual quaternion).
    pub fn rotation(self) -> Quat<F> {
        self.real
    }

    /// The translation `t` of a unit dual quaternion: the vector part of `2·dual·real*`.
    /// For a non-unit one, [`normalize`](Self::normalize) first (otherwise the result is
    /// `|real|²·t` plus the effect of any dual component along `real`).
    pub fn translation(self) -> Vec3<F> {
        (self.dual * self.real.conjugate()).vector() * F::TWO
    }

    /// Quaternion conjugate of both parts: `r* + ε d*`. For a unit dual quaternion this is its
    /// inverse.
    pub fn conjugate(self) -> Self {
        DualQuat { real: self.real.conjugate(), dual: self.dual.conjugate() }
    }

    /// Dual-number conjugate: `r − ε d`.
    pub fn dual_conjugate(self) -> Self {
        DualQuat { real: self.real, dual: -self.dual }
    }

    /// Both conjugations at once: `r* − ε d*`, the conjugate used in the point sandwich
    /// `σ·(1 + ε p)·σ̄`.
    pub fn combined_conjugate(self) -> Self {
        DualQuat { real: self.real.conjugate(), dual: -self.dual.conjugate() }
    }

    /// The inverse of a unit dual quaternion (the rigid transform undoing `self`): its
    /// [`conjugate`](Self::conjugate). Not valid for non-unit input; normalise first.
    pub fn inverse(self) -> Self {
        self.conjugate()
    }

    /// The unit dual quaternion of `self`: both parts divided by
    /// `|real|`, then the component of `dual` along `real` removed
    /// (`dual ← dual − real·(real·dual)`), so that `|real| = 1` and `real·dual = 0`. The
    /// rotation is `real/|real|` and the translation is what [`translation`](Self::translation)
    /// then reports. A zero real part gives NaN. This is the normalisation step of
    /// dual-quaternion skinning after blending.
    pub fn normalize(self) -> Self {
        let inv = F::ONE / self.real.norm();
        let real = self.real.scale(inv);
        let dual = self.dual.scale(inv);
        let dual = dual - real.scale(real.dot(dual));
        DualQuat { real, dual }
    }

    /// Every component times `s` (a weight in dual-quaternion blending).
    pub fn scale(self, s: F) -> Self {
        DualQuat { real: self.real.scale(s), dual: self.dual.scale(s) }
    }

    /// 4D dot product of the real parts: its sign tells whether two transforms' rotations are
    /// in the same hemisphere (DQS blending flips a weight when it is negative).
    pub fn dot_real(self, o: Self) -> F {
        self.real.dot(o.real)
    }

    /// Transforms the point `p` by a unit dual quaternion, `R·p + t`, written as the sandwich
    /// `σ·(1 + ε p)·σ̄` with `σ̄ = r* − ε d*` ([`combined_conjugate`](Self::combined_conjugate)):
    /// its dual part's vector is the transformed point.
    pub fn transform_point(self, p: Vec3<F>) -> Vec3<F> {
        let point = DualQuat { real: Quat::identity(), dual: Quat::pure(p) };
        (self * point * self.combined_conjugate()).dual.vector()
    }

    /// Transforms the direction `v` (rotation only, no translation): `r·(0, v)·r*`.
    pub fn transform_vector(self, v: Vec3<F>) -> Vec3<F> {
        self.real.rotate_vec3(v)
    }

    /// Largest absolute component-wise difference over both parts.
    pub fn max_abs_diff(self, o: Self) -> F {
        self.real.max_abs_diff(o.real).max(self.dual.max_abs_diff(o.dual))
    }

    /// The components converted to another float type.
    pub fn cast<G: Float>(self) -> DualQuat<G> {
        DualQuat { real: self.real.cast(), dual: self.dual.cast() }
    }
}

/// The dual-quaternion product `(a_r + ε a_d)(b_r + ε b_d) = a_r b_r + ε(a_r b_d + a_d b_r)`
/// (Hamilton products, `ε² = 0`): as transforms, `a * b` applies `b` first, then `a`.
impl<F: Float> Mul for DualQuat<F> {
    type Output = Self;
    fn mul(self, b: Self) -> Self {
        DualQuat { real: self.real * b.real, dual: self.real * b.dual + self.dual * b.real }
    }
}

/// Component-wise sum (dual-quaternion blending; normalise afterwards).
impl<F: Float> Add for DualQuat<F> {
    type Output = Self;
    fn add(self, b: Self) -> Self {
        DualQuat { real: self.real + b.real, dual: self.dual + b.dual }
    }
}

/// Component-wise difference.
impl<F: Float> Sub for DualQuat<F> {
    type Output = Self;
    fn sub(self, b: Self) -> Self {
        DualQuat { real: self.real - b.real, dual: self.dual - b.dual }
    }
}

/// Negation of both parts: the same rigid transform (as `q` and `−q` are the same rotation).
impl<F: Float> Neg for DualQuat<F> {
    type Output = Self;
    fn neg(self) -> Self {
        DualQuat { real: -self.real, dual: -self.dual }
    }
}
