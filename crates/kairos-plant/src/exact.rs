//! The exact-model plant: the arm's own equations of motion `q̈ = M⁻¹ (τ − h − g)`,
//! integrated by classic fixed-step RK4 (fourth order, global error `O(h⁴)` for smooth
//! torques), `substeps` RK4 steps of `h = dt / substeps` per tick.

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
    substeps: usize,
    tick: u64,
}

impl ExactPlant {
    /// A plant at `t = 0` with the given initial states; `dt > 0` \[s\]; one RK4 step per tick.
    pub fn new(arms: Vec<Arm>, states: Vec<JointState>, dt: f64) -> Self {
        debug_assert_eq!(arms.len(), states.len());
        debug_assert!(dt > 0.0);
        Self {
            arms,
            next: states.clone(),
            states,
            dt,
            substeps: 1,
            tick: 0,
        }
    }

    /// The same plant taking `substeps ≥ 1` RK4 steps of `dt / substeps` per tick (0 is
    /// taken as 1). The law is asked at every stage of every substep: a held command
    /// ([`Held`](crate::Held), sampled coupling) stays the same over the tick, a
    /// controller (continuous coupling) is re-evaluated. With 1 it is [`new`](Self::new)'s
    /// plant, bit for bit.
    pub fn with_substeps(mut self, substeps: usize) -> Self {
        debug_assert!(substeps >= 1);
        self.substeps = substeps.max(1);
        self
    }

    /// RK4 steps per tick.
    pub fn substeps(&self) -> usize {
        self.substeps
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

/// One classic RK4 step of length `h` from `(t, s)`.
fn rk4(
    arm: &Arm,
    index: usize,
    t: f64,
    h: f64,
    s: &JointState,
    law: &mut dyn TorqueLaw,
) -> Result<JointState, PlantError> {
    let k1 = derivative(arm, index, t, s, law)?;
    let k2 = derivative(arm, index, t + 0.5 * h, &axpy(s, 0.5 * h, &k1), law)?;
    let k3 = derivative(arm, index, t + 0.5 * h, &axpy(s, 0.5 * h, &k2), law)?;
    let k4 = derivative(arm, index, t + h, &axpy(s, h, &k3), law)?;
    let q: JVec = s.q + (h / 6.0) * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q);
    let qd: JVec = s.qd + (h / 6.0) * (k1.qd + 2.0 * k2.qd + 2.0 * k3.qd + k4.qd);
    if !(q.iter().chain(qd.iter()).all(|v| v.is_finite())) {
        return Err(PlantError::NonFinite {
            arm: index,
            what: "state",
            t: t + h,
        });
    }
    Ok(JointState { q, qd })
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
        // With one substep, h = dt and the substep starts at t exactly (t + 0·h): the
        // arithmetic of a single RK4 step per tick, unchanged.
        let h = self.dt / self.substeps as f64;
        self.next.clear();
        for (i, (arm, s)) in self.arms.iter().zip(&self.states).enumerate() {
            let mut s = *s;
            for j in 0..self.substeps {
                s = rk4(arm, i, t + j as f64 * h, h, &s, law)?;
            }
            self.next.push(s);
        }
        std::mem::swap(&mut self.states, &mut self.next);
        self.tick += 1;
        Ok(())
    }
}
