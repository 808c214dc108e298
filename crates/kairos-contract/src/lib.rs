//! The contracts between the parts of a run, below the plants and the runtime, so that
//! neither the scenario parser, the scheduler nor the run pipeline compiles a transport or
//! a physics engine to speak of them:
//!
//! - [`plant`]: what the world steps — the [`Plant`] trait, the [`TorqueLaw`] it steps
//!   under ([`Held`]: sampled coupling), [`PlantError`]; [`Coupling`], [`PlantKind`] and
//!   [`PlantSpec`] as a scenario gives them; [`Contact`]s as data. The plants themselves
//!   are `kairos-plant`'s (`ExactPlant`; `RapierPlant` behind its `rapier` feature).
//! - [`source`]: what gives every arm its command — the [`CommandSource`] trait (the
//!   in-process controllers in `kairos-sim`, the arm processes of `kairos-runtime`),
//!   [`ArmHold`], [`SourceError`]; the [`Fault`]s and [`RuntimeStats`] a source reports;
//!   [`hold`], the law that holds an arm without a live controller.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod contact;
mod coupling;
mod fault;
pub mod hold;
pub mod plant;
pub mod source;
mod stats;

pub use contact::{Contact, ContactBody};
pub use coupling::{Coupling, CouplingError, PlantKind, PlantSpec};
pub use fault::{Fault, FaultKind};
pub use plant::{Held, Plant, PlantError, TorqueLaw};
pub use source::{ArmHold, CommandSource, RunMode, SourceError, Transport};
pub use stats::{ArmStats, Latency, NetworkStats, Refusal, RemoteArm, RuntimeStats};
