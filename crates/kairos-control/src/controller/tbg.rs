//! The TBG controller (EQUATIONS.md §4, Eq. 24–39).
//!
//! In virtual time the end effector is a critically damped (for the paper's gains)
//! double integrator `x'' = −K2⁻¹ (K1 (x − x*) + x')` and the joints follow
//! `q'' = −K3 q' − ζ(s) ∇Q` in the null space. Mapped back to actual time:
//!
//! - Eq. 30: `F_t = −a² K2⁻¹ K1 (x − x*) − (a K2⁻¹ − (ȧ/a) I) ẋ`
//! - Eq. 38: `τ_t = −a K3 q̇ − a² ζ ∇Q + (ȧ/a) q̇`
//! - Eq. 6 with `F* = M_x F_t + h_x + g_x`, `τ* = M τ_t + h + g`, `τ = Jᵀ F* + G τ*`, which
//!   simplifies to `τ = Jᵀ M_x (F_t − J̇ q̇ − J τ_t) + M τ_t + h + g` and gives the closed
//!   loop `q̈ = J̄ (F_t − J̇ q̇) + (I − J̄ J) τ_t` ([`Arm::task_space_torque`]).
//!
//! **After `t_f`** (and while waiting for a first task) the same law runs with `a = a_max`,
//! `ȧ/a = 0` and `ζ = 0`: an operational-space PD at the goal with natural rate
//! `a_max √(k1/k2)` and damping `a_max/k2`, joint damping `a_max K3` in the null space,
//! and exact compensation of gravity and Coriolis terms. It is the capped law the motion
//! already ran in its last instants (`a` reaches the cap at `t_f − ≈ 2p/a_max` for
//! `β = ½`), so the switch is continuous.

use super::{Command, Gains, Motion, Phase};
use crate::{ControlError, Warp};
use kairos_model::{Arm, JVec, JointState, TorqueError, Vec2};

/// Parameters of the TBG controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TbgController {
    /// Gains.
    pub gains: Gains,
    /// Virtual-time gain `p`.
    pub p: f64,
    /// TBG exponent `β ∈ (0, 1)`.
    pub beta: f64,
    /// Cap on the time-scale rate `a` [1/s].
    pub a_max: f64,
}

impl TbgController {
    /// The hold law's scaling: `a = a_max`, `ȧ/a = 0`, `s = ∞` (so `ζ = 0`).
    pub fn hold_warp(&self) -> Warp {
        Warp {
            tbg: crate::TbgPoint {
                xi: 0.0,
                one_minus_xi: 1.0,
                xi_dot: 0.0,
            },
            s: f64::INFINITY,
            a: self.a_max,
            adot_over_a: 0.0,
            capped: true,
        }
    }

    pub(crate) fn command(
        &self,
        arm: &Arm,
        motion: Motion<'_>,
        warp: &Warp,
        t: f64,
        state: &JointState,
    ) -> Result<Command, ControlError> {
        if !state.q.iter().chain(state.qd.iter()).all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite { what: "state", t });
        }
        let kin = arm.kinematics(&state.q);
        let g = &self.gains;
        let sv = motion.subtask.eval(&state.q, &kin);
        let zeta = if warp.s.is_finite() {
            motion.subtask.direction().sign() * g.alpha * (-g.zeta_rate * warp.s).exp()
        } else {
            0.0
        };
        let (a, r) = (warp.a, warp.adot_over_a);
        let e = kin.end_effector() - motion.goal;
        let v = kin.jacobian() * state.qd;
        let f_t = Vec2::new(
            -a * a * g.k1.x / g.k2.x * e.x - (a / g.k2.x - r) * v.x,
            -a * a * g.k1.y / g.k2.y * e.y - (a / g.k2.y - r) * v.y,
        );
        let mut tau_t: JVec = r * state.qd - a * g.k3.component_mul(&state.qd);
        if zeta != 0.0 {
            tau_t -= (a * a * zeta) * sv.gradient;
        }
        let tau = arm
            .task_space_torque(&kin, &state.qd, f_t, &tau_t)
            .map_err(|err| match err {
                TorqueError::Singular => ControlError::Singular { t },
                TorqueError::NonFinite => ControlError::NonFinite { what: "torque", t },
            })?;
        Ok(Command {
            tau,
            task: None,
            phase: Phase::Moving,
            xi: warp.tbg.xi,
            s: warp.s,
            a,
            zeta,
            subtask: sv.value,
        })
    }
}
