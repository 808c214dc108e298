//! The exact-model plant: the arm's own equations of motion `q̈ = M⁻¹ (τ − h − g)`,
//! integrated by classic fixed-step RK4 (fourth order, global error `O(dt⁴)` for smooth
//! torques).

use crate::{Plant, PlantError, TorqueLaw};
use kairos_model::{Arm, JVec, JointState};

/// Arms that do not touch each other, each integrated on its own model.
#[derive(Debug, Clone)]
pub struct ExactPlant {
    arms: Vec<Arm>,
    states: Vec<JointState>,
    /// Scratch for the next states, so that a failed step leaves the plant unchanged
    /// without allocating per step.
    next: Vec<JointState>,
    dt: f64,
    tick: u64,
}

impl ExactPlant {
    /// A plant at `t = 0` with the given initial states; `dt > 0` [s].
    pub fn new(arms: Vec<Arm>, states: Vec<JointState>, dt: f64) -> Self {
        debug_assert_eq!(arms.len(), states.len());
        debug_assert!(dt > 0.0);
        Self {
            arms,
            next: states.clone(),
            states,
            dt,
            tick: 0,
        }
    }

    /// The arm models.
    pub fn models(&self) -> &[Arm] {
        &self.arms
    }
}

fn derivative(
    arm: &Arm,
    index: usize,
    t: f64,
    s: &JointState,
    law: &mut dyn TorqueLaw,
) -> Result<JointState, PlantError> {
    let tau = law.torque(index, t, s)?;
    let qdd = arm
        .forward_dynamics(&s.q, &s.qd, &tau)
        .ok_or(PlantError::NonFinite {
            arm: index,
            what: "state",
            t,
        })?;
    Ok(JointState { q: s.qd, qd: qdd })
}

fn axpy(s: &JointState, h: f64, k: &JointState) -> JointState {
    JointState {
        q: s.q + h * k.q,
        qd: s.qd + h * k.qd,
    }
}

impl Plant for ExactPlant {
    fn name(&self) -> &'static str {
        "exact"
    }

    fn reevaluates_within_step(&self) -> bool {
        true
    }

    fn arms(&self) -> usize {
        self.arms.len()
    }

    fn state(&self, arm: usize) -> &JointState {
        &self.states[arm]
    }

    fn tick(&self) -> u64 {
        self.tick
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn step(&mut self, law: &mut dyn TorqueLaw) -> Result<(), PlantError> {
        let t = self.time();
        let h = self.dt;
        self.next.clear();
        for (i, (arm, s)) in self.arms.iter().zip(&self.states).enumerate() {
            let k1 = derivative(arm, i, t, s, law)?;
            let k2 = derivative(arm, i, t + 0.5 * h, &axpy(s, 0.5 * h, &k1), law)?;
            let k3 = derivative(arm, i, t + 0.5 * h, &axpy(s, 0.5 * h, &k2), law)?;
            let k4 = derivative(arm, i, t + h, &axpy(s, h, &k3), law)?;
            let q: JVec = s.q + (h / 6.0) * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q);
            let qd: JVec = s.qd + (h / 6.0) * (k1.qd + 2.0 * k2.qd + 2.0 * k3.qd + k4.qd);
            if !(q.iter().chain(qd.iter()).all(|v| v.is_finite())) {
                return Err(PlantError::NonFinite {
                    arm: i,
                    what: "state",
                    t: t + h,
                });
            }
            self.next.push(JointState { q, qd });
        }
        std::mem::swap(&mut self.states, &mut self.next);
        self.tick += 1;
        Ok(())
    }
}
