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
#![warn(clippy::missing_errors_doc)]

#[cfg(feature = "rapier")]
mod border;
mod exact;
#[cfg(feature = "rapier")]
mod rapier;

pub use exact::ExactPlant;
#[cfg(feature = "rapier")]
pub use rapier::{RapierError, RapierOptions, RapierPlant};
// The contract every plant keeps, defined below the plants and the runtime.
pub use kairos_contract::{
    Contact, ContactBody, Coupling, CouplingError, Held, Plant, PlantError, PlantKind, PlantSpec,
    TorqueLaw,
};
