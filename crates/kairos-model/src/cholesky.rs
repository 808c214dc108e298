//! Cholesky factorisation of a mass matrix of any joint count (off the hot path): the
//! used `n × n` block padded with the identity, factorised by the fixed-size kernel.

use crate::{JMat, JMat2, JVec, MAX_JOINTS, kernel};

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
        for (i, row) in l.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i < n && j < n {
                    m[(i, j)]
                } else if i == j {
                    1.0
                } else {
                    0.0
                };
            }
        }
        kernel::cholesky(&mut l).then_some(Self { n, l })
    }

    /// Solves `M x = b` (entries of `b` beyond `n` are ignored).
    #[inline]
    pub fn solve(&self, b: &JVec) -> JVec {
        let mut x = [0.0; MAX_JOINTS];
        x[..self.n].copy_from_slice(&b.as_slice()[..self.n]);
        kernel::solve(&self.l, &mut x);
        JVec::from_column_slice(&x)
    }

    /// Solves `M X = B` for a two-column right-hand side.
    #[inline]
    pub fn solve2(&self, b: &JMat2) -> JMat2 {
        let mut x = JMat2::zeros();
        x.set_column(0, &self.solve(&b.column(0).into_owned()));
        x.set_column(1, &self.solve(&b.column(1).into_owned()));
        x
    }
}
