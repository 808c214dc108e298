//! The hold behaviour the world applies to an arm without a live controller: exact gravity
//! and Coriolis compensation plus joint damping, `τ = g(q) + h(q, q̇) − c·M(q)·q̇`, so the arm
//! obeys `q̈ = −c q̇`: every joint rate decays as `e^(−c t)` and the arm comes to rest where it
//! is (within `|q̇(0)|/c` of it), whatever its load.

use kairos_model::{Arm, JVec, JointState};

/// Damping rate of the hold law [1/s]: stops an arm within ~0.5 s (5/c).
pub const HOLD_RATE: f64 = 10.0;

/// The damping rate for control period `dt`: [`HOLD_RATE`], lowered so that `c·dt ≤ 0.25`
/// keeps the sampled (zero-order-hold) damping loop well inside its stability bound `c·dt < 2`.
pub fn hold_rate(dt: f64) -> f64 {
    HOLD_RATE.min(0.25 / dt)
}

/// Hold torque of `arm` in `state`.
pub fn hold_torque(arm: &Arm, state: &JointState, dt: f64) -> JVec {
    let d = arm.dynamics(&state.q, &state.qd);
    d.gravity + d.bias - hold_rate(dt) * (d.mass * state.qd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kairos_model::{Link, Vec2};

    #[test]
    fn a_held_arm_under_gravity_comes_to_rest_where_it_is() {
        let link = |length: f64, mass: f64| Link {
            length,
            mass,
            com: length / 2.0,
            inertia: mass * length * length / 12.0,
            radius: 0.05,
        };
        let links = [link(1.0, 1.0), link(0.8, 0.7), link(0.6, 0.5)];
        let arm = Arm::new(Vec2::zeros(), &links, Vec2::new(0.0, -9.81)).unwrap();
        let dt = 1e-3;
        let mut q = JVec::zeros();
        q[0] = 0.3;
        q[1] = -0.4;
        q[2] = 0.9;
        let mut s = JointState {
            q,
            qd: JVec::zeros(),
        };
        s.qd[0] = 0.5;
        s.qd[2] = -1.0;
        // Sampled: torque held over each step, forward Euler on the exact dynamics.
        for _ in 0..3000 {
            let tau = hold_torque(&arm, &s, dt);
            let qdd = arm.forward_dynamics(&s.q, &s.qd, &tau).unwrap();
            s.q += dt * s.qd;
            s.qd += dt * qdd;
        }
        // After 3 s = 30 time constants the rates are e^-30 of the start.
        assert!(s.qd.norm() < 1e-9, "|q̇| = {}", s.qd.norm());
        // It travelled about |q̇0|/c = 0.11 rad, not fallen.
        assert!((s.q - q).norm() < 0.12, "drift {}", (s.q - q).norm());
    }
}
