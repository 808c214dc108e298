//! Physics plants: what the world process steps. A plant owns the state of every arm of a
//! cell and advances it by one tick under the torques of a [`TorqueLaw`].
//!
//! Coupling between controller and plant is the law's business:
//! - **sampled** ([`Held`]): the command is computed once per tick from the sampled state and
//!   held over the tick (a digital controller at rate `1/dt`; what the multi-process runtime
//!   does);
//! - **continuous** (a law that evaluates the controller): re-evaluated at every integrator
//!   stage, the paper's idealisation, for validation.
//!
//! Two plants: [`ExactPlant`] integrates the arms' own model (no contacts: bodies pass
//! through each other) and [`RapierPlant`] steps them as rapier2d multibodies whose links
//! and the cell's obstacles collide ([`Plant::contacts`]).
#![warn(missing_docs)]

mod border;
mod contact;
mod coupling;
mod exact;
mod rapier;

pub use contact::{Contact, ContactBody};
pub use coupling::{Coupling, CouplingError, PlantKind, PlantSpec};
pub use exact::ExactPlant;
pub use rapier::{RapierError, RapierOptions, RapierPlant};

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
        /// Time [s].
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
    /// The torque on arm `arm` at absolute time `t` [s] in state `state`.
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
    /// Step length [s].
    fn dt(&self) -> f64;
    /// Simulated time `tick · dt` [s].
    fn time(&self) -> f64 {
        self.tick() as f64 * self.dt()
    }
    /// Advances every arm by one tick. A plant evaluates `law` wherever its integrator
    /// needs a torque; one that cannot re-evaluate within a step calls it once at the
    /// start of the step (sampled coupling only).
    fn step(&mut self, law: &mut dyn TorqueLaw) -> Result<(), PlantError>;
    /// The contacts of the last step (none on a plant without contacts).
    fn contacts(&self) -> &[Contact] {
        &[]
    }
}
