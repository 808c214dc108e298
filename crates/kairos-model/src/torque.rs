//! The torque that realises a commanded end-effector acceleration and a commanded
//! null-space joint acceleration — the hot path of the TBG controller.

use crate::{Arm, JVec, Kinematics, MAX_JOINTS, Vec2};

/// Why no torque realises the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum TorqueError {
    /// `J M⁻¹ Jᵀ` is not invertible: the arm is at a kinematic singularity.
    #[error("kinematic singularity")]
    Singular,
    /// The mass matrix is not positive definite (only for non-finite input).
    #[error("non-finite state")]
    NonFinite,
}

impl Arm {
    /// `τ = Jᵀ M_x (ẍ_c − J̇ q̇ − J q̈_c) + M q̈_c + h + g`, the torque under which the closed
    /// loop is `q̈ = J̄ (ẍ_c − J̇ q̇) + (I − J̄ J) q̈_c`: the end effector accelerates by exactly
    /// `ẍ_c` and `q̈_c` acts only in the dynamically consistent null space (EQUATIONS.md §4–5,
    /// Eq. 6 with `F* = M_x ẍ_c + h_x + g_x` and `τ* = M q̈_c + h + g`).
    ///
    /// `kin` must be [`Arm::kinematics`] of the same posture.
    ///
    /// # Errors
    /// [`TorqueError::Singular`] when `J M⁻¹ Jᵀ` is (numerically) not invertible, a
    /// kinematic singularity; [`TorqueError::NonFinite`] when the mass matrix does not
    /// factor or the torque is not finite, which only non-finite input causes.
    #[inline]
    pub fn task_space_torque(
        &self,
        kin: &Kinematics,
        qd: &JVec,
        xdd: Vec2,
        qdd: &JVec,
    ) -> Result<JVec, TorqueError> {
        match self.n {
            2 => kernel::<2>(self, kin, qd, xdd, qdd),
            3 => kernel::<3>(self, kin, qd, xdd, qdd),
            4 => kernel::<4>(self, kin, qd, xdd, qdd),
            5 => kernel::<5>(self, kin, qd, xdd, qdd),
            6 => kernel::<6>(self, kin, qd, xdd, qdd),
            7 => kernel::<7>(self, kin, qd, xdd, qdd),
            8 => kernel::<8>(self, kin, qd, xdd, qdd),
            _ => Err(TorqueError::NonFinite),
        }
    }
}

#[inline]
fn kernel<const N: usize>(
    arm: &Arm,
    kin: &Kinematics,
    qd: &JVec,
    xdd: Vec2,
    qdd: &JVec,
) -> Result<JVec, TorqueError> {
    debug_assert!(N <= MAX_JOINTS && kin.n == N);
    let (cos, sin) = (&kin.cos, &kin.sin);
    let x = kin.points[N];
    let thd = crate::kernel::absolute_rates::<N>(qd);
    // J columns e_z × (x − p_j), bias J̇q̇.
    let mut jx = [0.0; N];
    let mut jy = [0.0; N];
    let mut jdq = Vec2::zeros();
    for a in 0..N {
        let r = x - kin.points[a];
        jx[a] = -r.y;
        jy[a] = r.x;
        jdq -= arm.length[a] * thd[a] * thd[a] * Vec2::new(cos[a], sin[a]);
    }
    let (mut m, hg) = crate::kernel::mass_and_bias::<N>(arm, cos, sin, &thd);
    // τ starts as M q̈_c + h + g, while M is still whole.
    let mut tau = JVec::zeros();
    for i in 0..N {
        let mut s = hg[i];
        for j in 0..N {
            s += m[i][j] * qdd[j];
        }
        tau[i] = s;
    }
    if !crate::kernel::cholesky::<N, N>(&mut m) {
        return Err(TorqueError::NonFinite);
    }
    let solve = |b: &mut [f64; N]| crate::kernel::solve::<N, N>(&m, b);
    // Λ⁻¹ = J M⁻¹ Jᵀ (2 × 2).
    let mut yx = jx;
    let mut yy = jy;
    solve(&mut yx);
    solve(&mut yy);
    let (mut l00, mut l01, mut l11) = (0.0, 0.0, 0.0);
    for a in 0..N {
        l00 += jx[a] * yx[a];
        l01 += jx[a] * yy[a];
        l11 += jy[a] * yy[a];
    }
    let det = l00 * l11 - l01 * l01;
    let scale = l00 * l00 + 2.0 * l01 * l01 + l11 * l11;
    if !(det > 1e-14 * scale) || !det.is_finite() {
        return Err(TorqueError::Singular);
    }
    // inner = ẍ_c − J̇q̇ − J q̈_c;  f = M_x inner
    let mut jq = Vec2::zeros();
    for a in 0..N {
        jq += Vec2::new(jx[a], jy[a]) * qdd[a];
    }
    let inner = xdd - jdq - jq;
    let fx = (l11 * inner.x - l01 * inner.y) / det;
    let fy = (l00 * inner.y - l01 * inner.x) / det;
    for a in 0..N {
        tau[a] += jx[a] * fx + jy[a] * fy;
    }
    if tau.iter().all(|v| v.is_finite()) {
        Ok(tau)
    } else {
        Err(TorqueError::NonFinite)
    }
}
