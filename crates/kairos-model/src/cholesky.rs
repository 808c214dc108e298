//! Cholesky factorisation of a mass matrix of any joint count (off the hot path), by the
//! fixed-size kernel on the used `n × n` block.

use crate::{JMat, JMat2, JVec, MAX_JOINTS, kernel};

type Block = [[f64; MAX_JOINTS]; MAX_JOINTS];

/// `M = L Lᵀ` for a symmetric positive definite joint-space matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassFactor {
    n: usize,
    l: Block,
}

/// `f::<n>` for the joint counts kairos supports.
macro_rules! by_joints {
    ($n:expr, $f:ident ( $($arg:expr),* )) => {
        match $n {
            2 => kernel::$f::<2, MAX_JOINTS>($($arg),*),
            3 => kernel::$f::<3, MAX_JOINTS>($($arg),*),
            4 => kernel::$f::<4, MAX_JOINTS>($($arg),*),
            5 => kernel::$f::<5, MAX_JOINTS>($($arg),*),
            6 => kernel::$f::<6, MAX_JOINTS>($($arg),*),
            7 => kernel::$f::<7, MAX_JOINTS>($($arg),*),
            _ => kernel::$f::<8, MAX_JOINTS>($($arg),*),
        }
    };
}

impl MassFactor {
    /// Factorises the top-left `n × n` block of `m` (`2 ≤ n ≤ 8`); `None` if it is not positive definite
    /// (a mass matrix always is, so `None` means a broken model or non-finite input).
    #[inline]
    pub fn new(m: &JMat, n: usize) -> Option<Self> {
        let n = n.clamp(crate::MIN_JOINTS, MAX_JOINTS);
        let mut l: Block = [[0.0; MAX_JOINTS]; MAX_JOINTS];
        for (i, row) in l.iter_mut().enumerate().take(n) {
            for (j, v) in row.iter_mut().enumerate().take(n) {
                *v = m[(i, j)];
            }
        }
        by_joints!(n, cholesky(&mut l)).then_some(Self { n, l })
    }

    /// Solves `M x = b` (entries of `b` beyond `n` are ignored).
    #[inline]
    pub fn solve(&self, b: &JVec) -> JVec {
        let mut x = [0.0; MAX_JOINTS];
        x[..self.n].copy_from_slice(&b.as_slice()[..self.n]);
        by_joints!(self.n, solve(&self.l, &mut x));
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
