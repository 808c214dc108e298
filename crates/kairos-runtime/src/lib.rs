//! The multi-process runtime: a **world** process owns the plant and asks one **arm**
//! process per arm for its torque command every tick, over iceoryx2 shared memory.
//!
//! - [`msg`]: the payloads and their header (run token, tick, time, schema version).
//! - [`transport`]: what the world and an arm need of the link between them, whatever
//!   carries it; [`shm`]: that link over the run's iceoryx2 ports (a network transport
//!   lives in a crate of its own, `kairos-net`).
//! - [`ipc`]: the run's private iceoryx2 domain (prefix) and service names.
//! - [`world`]: the world side, [`Remote`], a [`CommandSource`] that spawns, drives and
//!   watches the arm processes (lock-step or real time, deadlines, faults, hold).
//! - [`clock`]: the world's clock, injected, so its real-time policy is tested without time
//!   passing.
//! - [`error`]: iceoryx2's errors, kept as values.
//! - [`arm`]: the arm side, [`arm::serve`]: answer states with commands until told to stop.
//! - [`clean`]: leftovers of killed runs.
//! - [`hold`]: the hold behaviour of an arm without a live controller (the contract's).
//!
//! The world and the in-process loop drive a [`CommandSource`]; the in-process source calls
//! the controllers directly, so both runs execute the same arithmetic on the same inputs and
//! lock-step results are bit-identical.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

pub mod arm;
pub mod clean;
pub mod clock;
pub mod error;
pub mod ipc;
pub mod msg;
mod os;
pub mod shm;
pub mod transport;
mod wait;
pub mod world;

pub use arm::ServeError;
pub use clock::{Clock, SystemClock};
pub use error::{Iceoryx2Error, IpcError};
pub use transport::{ArmTransport, LinkError, WorldTransport};
pub use wait::{SPIN_BUDGET, WaitChoice, WaitStrategy, cores, default_wait};
pub use world::{
    LOCK_STEP_TIMEOUT_MS, Mode, OnFault, Remote, STARTUP_TIMEOUT, SpawnError, WorldOptions,
};
// The command-source contract the world keeps, defined below the runtime and the plants.
pub use kairos_contract::{
    ArmHold, ArmStats, CommandSource, Fault, FaultKind, Latency, RuntimeStats, SourceError,
    Transport, hold,
};

impl From<IpcError> for SourceError {
    fn from(e: IpcError) -> Self {
        SourceError::Runtime(Transport::new(e))
    }
}

impl From<LinkError> for SourceError {
    fn from(e: LinkError) -> Self {
        match e {
            // as before: the iceoryx2 error itself, for a caller that downcasts
            LinkError::Ipc(e) => e.into(),
            e => SourceError::Runtime(Transport::new(e)),
        }
    }
}
