//! Cholesky factorisation of the mass matrix, on the used `n × n` block only.

use crate::{JMat, JMat2, JVec, MAX_JOINTS};

/// `M = L Lᵀ` for a symmetric positive definite joint-space matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassFactor {
    n: usize,
    l: [[f64; MAX_JOINTS]; MAX_JOINTS],
}

impl MassFactor {
    /// Factorises the top-left `n × n` block of `m`; `None` if it is not positive definite
    /// (a mass matrix always is, so `None` means a broken model or non-finite input).
    #[inline]
    pub fn new(m: &JMat, n: usize) -> Option<Self> {
        let mut l = [[0.0; MAX_JOINTS]; MAX_JOINTS];
        for (i, row) in l.iter_mut().enumerate().take(n) {
            for (j, v) in row.iter_mut().enumerate().take(i + 1) {
                *v = m[(i, j)];
            }
        }
        factor_in_place(&mut l, n).then_some(Self { n, l })
    }

    /// Solves `M x = b`.
    #[inline]
    pub fn solve(&self, b: &JVec) -> JVec {
        let mut x = [0.0; MAX_JOINTS];
        x[..self.n].copy_from_slice(&b.as_slice()[..self.n]);
        solve_in_place(&self.l, self.n, &mut x);
        JVec::from_column_slice(&x)
    }

    /// Solves `M X = B` for a two-column right-hand side.
    #[inline]
    pub fn solve2(&self, b: &JMat2) -> JMat2 {
        let mut x = JMat2::zeros();
        for c in 0..2 {
            let mut col = [0.0; MAX_JOINTS];
            for (i, v) in col.iter_mut().enumerate().take(self.n) {
                *v = b[(i, c)];
            }
            solve_in_place(&self.l, self.n, &mut col);
            for (i, v) in col.iter().enumerate().take(self.n) {
                x[(i, c)] = *v;
            }
        }
        x
    }
}

/// Overwrites the lower triangle of `m` (n × n) with its Cholesky factor `L`; `false` if
/// `m` is not positive definite.
pub(crate) fn factor_in_place(m: &mut [[f64; MAX_JOINTS]; MAX_JOINTS], n: usize) -> bool {
    for j in 0..n {
        let mut d = m[j][j];
        for k in 0..j {
            d -= m[j][k] * m[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        m[j][j] = d;
        for i in j + 1..n {
            let mut s = m[i][j];
            for k in 0..j {
                s -= m[i][k] * m[j][k];
            }
            m[i][j] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place, `L` the lower triangle of `l`.
pub(crate) fn solve_in_place(
    l: &[[f64; MAX_JOINTS]; MAX_JOINTS],
    n: usize,
    b: &mut [f64; MAX_JOINTS],
) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s / l[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k][i] * b[k];
        }
        b[i] = s / l[i][i];
    }
}
