//! One arm alone on the exact model, driven by its controller tick by tick: the path
//! precomputation (step 1) and the certification of a schedule (step 4) both simulate an
//! arm this way, so they share this kernel and its floating-point operations.
//!
//! It lives in the scheduler rather than beside [`ExactPlant`] because it couples an
//! [`ArmController`] to a plant: `kairos-plant` sits below the controllers and knows only
//! torque laws.

use crate::Continuous;
use kairos_control::{ArmController, ControlError};
use kairos_model::{JVec, JointState};
use kairos_plant::{ExactPlant, Held, Plant, PlantError};

/// An arm starting at rest, stepped under its controller in continuous coupling (the
/// controller re-evaluated at every integrator stage) or sampled coupling (its command at
/// the tick held over the tick).
pub(crate) struct Rollout<'a> {
    plant: ExactPlant,
    ctrl: &'a ArmController,
    continuous: bool,
}

impl<'a> Rollout<'a> {
    /// The controller's arm at rest at `q0`, at `t = 0`, stepped by `dt` [s].
    pub(crate) fn new(ctrl: &'a ArmController, q0: JVec, dt: f64, continuous: bool) -> Self {
        Self {
            plant: ExactPlant::new(vec![ctrl.arm().clone()], vec![JointState::at_rest(q0)], dt),
            ctrl,
            continuous,
        }
    }

    /// The state at the current tick and the controller's torque command for it.
    pub(crate) fn sample(&self) -> Result<(JointState, JVec), ControlError> {
        let s = *self.plant.state(0);
        let tau = self.ctrl.command(self.plant.time(), &s)?.tau;
        Ok((s, tau))
    }

    /// Advances one tick; `tau` is the command [`sample`](Self::sample) gave, held over
    /// the tick in sampled coupling. A failed step leaves the state where it was.
    pub(crate) fn step(&mut self, tau: JVec) -> Result<(), PlantError> {
        if self.continuous {
            self.plant
                .step(&mut Continuous(std::slice::from_ref(self.ctrl)))
        } else {
            self.plant.step(&mut Held(&[tau]))
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::expect_used, clippy::unwrap_used)]

    use super::*;
    use kairos_control::{Controller, Gains, Subtask, TbgController, TimedTask};
    use kairos_model::{Arm, Link, Vec2, jvec};

    fn controller() -> ArmController {
        let link = |length: f64| Link {
            length,
            mass: 1.0,
            com: 0.5 * length,
            inertia: 0.05,
            radius: 0.04,
        };
        let arm = Arm::new(
            Vec2::zeros(),
            &[link(0.8), link(0.6), link(0.4)],
            Vec2::new(0.0, -9.81),
        )
        .unwrap();
        let tbg = TbgController {
            gains: Gains {
                k1: Vec2::new(0.25, 0.25),
                k2: Vec2::new(1.0, 1.0),
                k3: jvec(&[1.0, 1.0, 1.0]),
                alpha: 1.0,
                zeta_rate: 1.0,
            },
            p: 8.0,
            beta: 0.5,
            a_max: kairos_control::DEFAULT_A_MAX,
        };
        let task = TimedTask {
            goal: Vec2::new(0.6, 1.0),
            start: 0.1,
            t_f: 0.5,
        };
        ArmController::new(
            arm,
            Controller::Tbg(tbg),
            Subtask::None,
            &jvec(&[1.2, 0.6, 0.3]),
            &[task],
        )
        .unwrap()
    }

    /// The rollout is the loop it replaced, to the last bit, in both couplings.
    #[test]
    fn a_rollout_steps_exactly_like_a_hand_built_plant() {
        let ctrl = controller();
        let q0 = jvec(&[1.2, 0.6, 0.3]);
        let dt = 1e-3;
        for continuous in [false, true] {
            let mut rollout = Rollout::new(&ctrl, q0, dt, continuous);
            let mut plant =
                ExactPlant::new(vec![ctrl.arm().clone()], vec![JointState::at_rest(q0)], dt);
            for tick in 0..700_u64 {
                let (s, tau) = rollout.sample().unwrap();
                let want = *plant.state(0);
                let want_tau = ctrl.command(tick as f64 * dt, &want).unwrap().tau;
                assert_eq!(s, want, "tick {tick}");
                assert_eq!(tau, want_tau, "tick {tick}");
                rollout.step(tau).unwrap();
                if continuous {
                    plant
                        .step(&mut Continuous(std::slice::from_ref(&ctrl)))
                        .unwrap();
                } else {
                    plant.step(&mut Held(&[want_tau])).unwrap();
                }
            }
        }
    }

    #[test]
    fn a_failed_step_leaves_the_state_unchanged() {
        let ctrl = controller();
        let mut rollout = Rollout::new(&ctrl, jvec(&[1.2, 0.6, 0.3]), 1e-3, false);
        let (before, _) = rollout.sample().unwrap();
        assert!(rollout.step(JVec::repeat(f64::NAN)).is_err());
        assert_eq!(rollout.sample().unwrap().0, before);
    }
}
