//! Yoshikawa's manipulability `w = √det(J Jᵀ)` and its exact gradient.

use crate::{JVec, Kinematics, MAX_JOINTS, Vec2};
use nalgebra::Matrix2;

/// Manipulability and its gradient at one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manipulability {
    /// `w = √det(J Jᵀ)` \[m²\].
    pub value: f64,
    /// `∂w/∂q` [m²/rad]; zero at an exact singularity, where `w` is not differentiable.
    pub gradient: JVec,
}

impl Kinematics {
    /// Manipulability and its gradient, `O(n)`.
    ///
    /// With `A = J Jᵀ`, `∂w/∂q_k = w Σ_j (A⁻¹ J)_j · ∂J_j/∂q_k` and
    /// `∂J_j/∂q_k = −P_max(j,k)`, where `P_m = x − p_{m−1}` is the vector from joint `m`
    /// to the end effector; prefix and suffix sums make it linear in `n`.
    #[inline]
    pub fn manipulability(&self) -> Manipulability {
        let n = self.n;
        let j = self.jacobian();
        let a: Matrix2<f64> = j * j.transpose();
        let det = a.determinant();
        let mut gradient = JVec::zeros();
        if !(det > 0.0) {
            return Manipulability {
                value: 0.0,
                gradient,
            };
        }
        let w = det.sqrt();
        let a_inv = Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]) / det;
        let b = a_inv * j;
        let x = self.end_effector();
        let mut p = [Vec2::zeros(); MAX_JOINTS];
        for (m, pm) in p.iter_mut().enumerate().take(n) {
            *pm = x - self.points[m];
        }
        // suffix[k] = Σ_{j>k} B_j · P_j
        let mut suffix = [0.0; MAX_JOINTS + 1];
        for k in (0..n).rev() {
            let bj = Vec2::new(b[(0, k)], b[(1, k)]);
            suffix[k] = suffix[k + 1] + bj.dot(&p[k]);
        }
        let mut prefix = Vec2::zeros();
        for k in 0..n {
            prefix += Vec2::new(b[(0, k)], b[(1, k)]);
            gradient[k] = -w * (p[k].dot(&prefix) + suffix[k + 1]);
        }
        Manipulability { value: w, gradient }
    }
}
