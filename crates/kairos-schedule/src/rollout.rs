//! One arm alone on the exact model, driven by its controller tick by tick: the path
//! precomputation (step 1) and the certification of a schedule (step 4) both simulate an
//! arm this way, so they share this kernel and its floating-point operations (the golden
//! files of `tests/golden.rs`, recorded from the two loops it replaced, hold it to the bit).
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
    /// The controller's arm at rest at `q0`, at `t = 0`, stepped by `dt` \[s\].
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
