//! Operational-space terms (Eq. 2): `M_x = (J M⁻¹ Jᵀ)⁻¹`, `J̄ = M⁻¹ Jᵀ M_x`,
//! `G = I − Jᵀ J̄ᵀ`.

use crate::{Dynamics, JMat, JMat2, JVec, MassFactor};
use nalgebra::Matrix2;

/// The operational-space view of one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpSpace {
    /// End-effector inertia `M_x` \[kg\].
    pub mx: Matrix2<f64>,
    /// Dynamically consistent generalised inverse `J̄ = M⁻¹ Jᵀ M_x` (n × 2).
    pub jbar: JMat2,
    /// `M⁻¹ Jᵀ` (n × 2).
    pub minv_jt: JMat2,
}

impl OpSpace {
    /// Builds `M_x` and `J̄`; `None` at a kinematic singularity (`J M⁻¹ Jᵀ` not invertible)
    /// or for non-finite input.
    #[inline]
    pub fn new(d: &Dynamics, factor: &MassFactor) -> Option<Self> {
        let minv_jt = factor.solve2(&d.jacobian.transpose());
        let lambda_inv = d.jacobian * minv_jt;
        let det = lambda_inv.determinant();
        let scale = lambda_inv.norm_squared();
        if !(det > 1e-14 * scale) || !det.is_finite() {
            return None;
        }
        let mx = Matrix2::new(
            lambda_inv[(1, 1)],
            -lambda_inv[(0, 1)],
            -lambda_inv[(1, 0)],
            lambda_inv[(0, 0)],
        ) / det;
        let jbar = minv_jt * mx;
        Some(Self { mx, jbar, minv_jt })
    }

    /// The null-space map `G = I − Jᵀ J̄ᵀ` (Eq. 5): `J̄ᵀ G τ = 0` for every `τ`.
    pub fn null_space(&self, d: &Dynamics) -> JMat {
        let n = d.kin.n;
        let mut g = -(d.jacobian.transpose() * self.jbar.transpose());
        for i in 0..n {
            g[(i, i)] += 1.0;
        }
        g
    }

    /// Coriolis term in operational space `h_x = J̄ᵀ h − M_x J̇ q̇`.
    pub fn bias(&self, d: &Dynamics) -> nalgebra::Vector2<f64> {
        self.jbar.transpose() * d.bias - self.mx * d.jdot_qdot
    }

    /// Gravity in operational space `g_x = J̄ᵀ g`.
    pub fn gravity(&self, d: &Dynamics) -> nalgebra::Vector2<f64> {
        self.jbar.transpose() * d.gravity
    }

    /// `J̄ᵀ v` for a joint-space vector.
    pub fn project(&self, v: &JVec) -> nalgebra::Vector2<f64> {
        self.jbar.transpose() * v
    }
}
