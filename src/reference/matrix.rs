//! Square matrices `N × N` for the reference path, stored row by row (`m[row][col]`) so that
//! the code reads like the formulas; flat arrays exchanged with other code are column-major.

use super::{Float, Vec2, Vec3};
use core::ops::Mul;

/// An `N × N` matrix, `m[row][col]`, acting on column vectors: `p' = M p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matrix<F, const N: usize> {
    /// Rows of the matrix.
    pub m: [[F; N]; N],
}

/// 2 × 2 matrix: linear maps of the plane.
pub type Mat2<F> = Matrix<F, 2>;
/// 3 × 3 matrix: linear maps of space, or homogeneous maps of the plane.
pub type Mat3<F> = Matrix<F, 3>;
/// 4 × 4 matrix: homogeneous maps of space.
pub type Mat4<F> = Matrix<F, 4>;

impl<F: Float, const N: usize> Matrix<F, N> {
    /// The matrix with these rows.
    pub const fn from_rows(m: [[F; N]; N]) -> Self {
        Matrix { m }
    }

    /// The identity.
    pub fn identity() -> Self {
        let mut m = [[F::ZERO; N]; N];
        for (i, row) in m.iter_mut().enumerate() {
            row[i] = F::ONE;
        }
        Matrix { m }
    }

    /// The transpose `Mᵀ`.
    pub fn transpose(&self) -> Self {
        let mut m = [[F::ZERO; N]; N];
        for (r, row) in m.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = self.m[c][r];
            }
        }
        Matrix { m }
    }

    /// Column `c` as an array.
    pub fn col(&self, c: usize) -> [F; N] {
        let mut v = [F::ZERO; N];
        for (r, x) in v.iter_mut().enumerate() {
            *x = self.m[r][c];
        }
        v
    }

    /// The entries column by column (glam's order).
    pub fn to_cols(&self) -> [[F; N]; N] {
        self.transpose().m
    }

    /// The matrix whose columns are these.
    pub fn from_cols(cols: [[F; N]; N]) -> Self {
        Matrix { m: cols }.transpose()
    }

    /// `M v` for a column vector `v`.
    pub fn mul_array(&self, v: [F; N]) -> [F; N] {
        let mut out = [F::ZERO; N];
        for (r, o) in out.iter_mut().enumerate() {
            let mut s = F::ZERO;
            for (c, x) in v.iter().enumerate() {
                s += self.m[r][c] * *x;
            }
            *o = s;
        }
        out
    }

    /// Largest absolute entry-wise difference.
    pub fn max_abs_diff(&self, o: &Self) -> F {
        let mut d = F::ZERO;
        for (a, b) in self.m.iter().zip(&o.m) {
            for (x, y) in a.iter().zip(b) {
                d = d.max((*x - *y).abs());
            }
        }
        d
    }

    /// Every entry times `s`.
    pub fn scale(&self, s: F) -> Self {
        let mut m = self.m;
        for row in m.iter_mut() {
            for v in row.iter_mut() {
                *v *= s;
            }
        }
        Matrix { m }
    }

    /// The entries converted to another float type.
    pub fn cast<G: Float>(&self) -> Matrix<G, N> {
        Matrix { m: self.m.map(|row| row.map(|v| G::from_f64(v.to_f64()))) }
    }
}

/// The matrix product `A B`: the map that applies `B` first, then `A`.
impl<F: Float, const N: usize> Mul for Matrix<F, N> {
    type Output = Self;
    fn mul(self, b: Self) -> Self {
        let mut m = [[F::ZERO; N]; N];
        for (r, row) in m.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                let mut s = F::ZERO;
                for k in 0..N {
                    s += self.m[r][k] * b.m[k][c];
                }
                *v = s;
            }
        }
        Matrix { m }
    }
}

impl<F: Float> Mat2<F> {
    /// Determinant `ad − bc`.
    pub fn determinant(&self) -> F {
        let m = &self.m;
        m[0][0] * m[1][1] - m[0][1] * m[1][0]
    }
    /// `M v`.
    pub fn mul_vec2(&self, v: Vec2<F>) -> Vec2<F> {
        let [x, y] = self.mul_array([v.x, v.y]);
        Vec2::new(x, y)
    }
}

impl<F: Float> Mat3<F> {
    /// Determinant by cofactor expansion along the first row.
    pub fn determinant(&self) -> F {
        let m = &self.m;
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }
    /// `M v`.
    pub fn mul_vec3(&self, v: Vec3<F>) -> Vec3<F> {
        Vec3::from_array(self.mul_array(v.to_array()))
    }
    /// The inverse by the adjugate, `adj(M) / det M`; a singular matrix gives infinities
    /// or NaN.
    pub fn inverse(&self) -> Self {
        let m = &self.m;
        let inv_det = F::ONE / self.determinant();
        let cof = |r0: usize, r1: usize, c0: usize, c1: usize| {
            m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
        };
        // Entry (r, c) of the inverse is the cofactor (c, r) over the determinant.
        Matrix::from_rows([
            [cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)],
            [-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)],
            [cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)],
        ])
        .scale(inv_det)
    }
    /// Columns as vectors.
    pub fn cols_vec3(&self) -> [Vec3<F>; 3] {
        [0, 1, 2].map(|c| Vec3::from_array(self.col(c)))
    }
    /// The matrix with these column vectors.
    pub fn from_cols_vec3(c: [Vec3<F>; 3]) -> Self {
        Self::from_cols(c.map(Vec3::to_array))
    }
}
