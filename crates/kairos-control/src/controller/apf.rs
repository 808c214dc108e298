//! The classic APF controller (EQUATIONS.md §2), the baseline the TBG controller beats.
//!
//! - Eq. 8: `F = −M_x K2⁻¹ (K1 (x − x*) + ẋ) + h_x + g_x`, so that
//!   `ẍ + K2⁻¹ ẋ + K2⁻¹ K1 (x − x*) = 0` (Eq. 13): asymptotic, no arrival time.
//! - Eq. 11: `τ* = −K3 q̇ + g − κ(t) ∇Q`, `κ(t) = ±α e^(−c t)` (nonincreasing in magnitude).
//! - Eq. 6: `τ = Jᵀ F + G τ*`.

use super::{Command, Gains, Motion, Phase, Terms, finite};
use crate::ControlError;
use kairos_model::{Arm, JointState, Vec2};

/// Parameters of the classic APF controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApfController {
    /// Gains.
    pub gains: Gains,
}

impl ApfController {
    /// `t` is the time since the motion's start (it sets `κ`); `absolute` is only for errors.
    pub(crate) fn command(
        &self,
        arm: &Arm,
        motion: Motion<'_>,
        t: f64,
        absolute: f64,
        state: &JointState,
    ) -> Result<Command, ControlError> {
        let Terms { d, op } = Terms::new(arm, absolute, state)?;
        let g = &self.gains;
        let sv = motion.subtask.eval(&state.q, &d.kin);
        let kappa = motion.subtask.direction().sign() * g.alpha * (-g.zeta_rate * t.max(0.0)).exp();
        let e = d.kin.end_effector() - motion.goal;
        let v = d.velocity;
        let pd = Vec2::new((g.k1.x * e.x + v.x) / g.k2.x, (g.k1.y * e.y + v.y) / g.k2.y);
        let f = -(op.mx * pd) + op.bias(&d) + op.gravity(&d);
        let tau_star = -g.k3.component_mul(&state.qd) + d.gravity - kappa * sv.gradient;
        let jt = d.jacobian.transpose();
        let tau = jt * f + tau_star - jt * op.project(&tau_star);
        Ok(Command {
            tau: finite(tau, absolute)?,
            task: None,
            phase: Phase::Moving,
            xi: 1.0,
            s: t,
            a: 1.0,
            zeta: kappa,
            subtask: sv.value,
        })
    }
}
