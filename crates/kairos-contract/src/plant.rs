//! The plant contract: what the world steps ([`Plant`]), under which torques
//! ([`TorqueLaw`]), and why a step can fail ([`PlantError`]). The plants themselves
//! (`ExactPlant`, `RapierPlant`) live in `kairos-plant`.

use crate::Contact;
use kairos_model::{JVec, JointState};

/// Why a plant could not step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The state of an arm became non-finite (a diverging controller, a bad torque).
    #[error("arm {arm}: non-finite {what} at t = {t} s")]
    NonFinite {
        /// Arm index.
        arm: usize,
        /// What was not finite.
        what: &'static str,
        /// Time \[s\].
        t: f64,
    },
    /// The torque law failed.
    #[error("arm {arm}: {message}")]
    Law {
        /// Arm index.
        arm: usize,
        /// The law's error.
        message: String,
    },
}

/// Joint torques for an arm at an instant of a step.
pub trait TorqueLaw {
    /// The torque on arm `arm` at absolute time `t` \[s\] in state `state`.
    ///
    /// # Errors
    /// [`PlantError::Law`] when no torque can be given for the arm (its controller refused
    /// the state, or the law holds none for it).
    fn torque(&mut self, arm: usize, t: f64, state: &JointState) -> Result<JVec, PlantError>;
}

/// Zero-order hold: one torque per arm for the whole tick (sampled coupling).
#[derive(Debug, Clone, Copy)]
pub struct Held<'a>(pub &'a [JVec]);

impl TorqueLaw for Held<'_> {
    fn torque(&mut self, arm: usize, _t: f64, _state: &JointState) -> Result<JVec, PlantError> {
        self.0.get(arm).copied().ok_or(PlantError::Law {
            arm,
            message: "no torque given for this arm".into(),
        })
    }
}

/// A physics plant for a cell of arms, stepped at a fixed `dt`.
pub trait Plant {
    /// The plant's name in summaries and logs (`exact`, `rapier`).
    fn name(&self) -> &'static str;
    /// Whether [`step`](Plant::step) evaluates the law wherever its integrator needs a
    /// torque (so continuous coupling is possible), rather than once per step.
    fn reevaluates_within_step(&self) -> bool;
    /// Number of arms.
    fn arms(&self) -> usize;
    /// The state of arm `arm`.
    fn state(&self, arm: usize) -> &JointState;
    /// Ticks taken so far.
    fn tick(&self) -> u64;
    /// Step length \[s\].
    fn dt(&self) -> f64;
    /// Simulated time `tick · dt` \[s\].
    fn time(&self) -> f64 {
        self.tick() as f64 * self.dt()
    }
    /// Advances every arm by one tick. A plant evaluates `law` wherever its integrator
    /// needs a torque; one that cannot re-evaluate within a step calls it once at the
    /// start of the step (sampled coupling only).
    ///
    /// # Errors
    /// [`PlantError::Law`] when the law fails for an arm; [`PlantError::NonFinite`] when
    /// an arm's state becomes non-finite (the plant stops there: no NaN runs on).
    fn step(&mut self, law: &mut dyn TorqueLaw) -> Result<(), PlantError>;
    /// The contacts of the last step (none on a plant without contacts).
    fn contacts(&self) -> &[Contact] {
        &[]
    }
}
