//! The multi-process runtime: a **world** process owns the plant and asks one **arm**
//! process per arm for its torque command every tick, over iceoryx2 shared memory.
//!
//! - [`msg`]: the payloads and their header (run token, tick, time, schema version).
//! - [`ipc`]: the run's private iceoryx2 domain (prefix) and service names.
//! - [`world`]: the world side, [`Remote`], a [`CommandSource`] that spawns, drives and
//!   watches the arm processes (lock-step or real time, deadlines, faults, hold).
//! - [`clock`]: the world's clock, injected, so its real-time policy is tested without time
//!   passing.
//! - [`error`]: iceoryx2's errors, kept as values.
//! - [`arm`]: the arm side, [`arm::serve`]: answer states with commands until told to stop.
//! - [`clean`]: leftovers of killed runs.
//! - [`hold`]: the hold behaviour of an arm without a live controller.
//!
//! The world and the in-process loop drive a [`CommandSource`]; the in-process source calls
//! the controllers directly, so both runs execute the same arithmetic on the same inputs and
//! lock-step results are bit-identical.
#![warn(missing_docs)]

pub mod arm;
pub mod clean;
pub mod clock;
pub mod error;
pub mod hold;
pub mod ipc;
pub mod msg;
mod os;
mod wait;
pub mod world;

pub use arm::ServeError;
pub use clock::{Clock, SystemClock};
pub use error::{Iceoryx2Error, IpcError};
pub use wait::{SPIN_BUDGET, WaitChoice, WaitStrategy, cores, default_wait};
pub use world::{
    ArmStats, Fault, FaultKind, Latency, Mode, OnFault, Remote, RuntimeStats, SpawnError,
    WorldOptions,
};

use kairos_control::Command;
use kairos_model::JointState;
use kairos_plant::TorqueLaw;

/// Why a source could not give the commands of a tick.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SourceError {
    /// An arm's controller refused the state (its own error text).
    #[error("arm {arm}, tick {tick}: {message}")]
    Control {
        /// Arm index (scenario order).
        arm: usize,
        /// Tick.
        tick: u64,
        /// The controller's reason.
        message: String,
    },
    /// An arm process faulted and the run stops (`--on-fault stop`).
    #[error("{0}")]
    Fault(Fault),
    /// The runtime failed: iceoryx2 refused to pass a state or a command.
    #[error("{0}")]
    Runtime(#[from] IpcError),
    /// Real time cannot hold its rate (the world's rule, `world::deadline`): the run ends,
    /// its summary and log finished.
    #[error("real time cannot keep up: {0}")]
    Behind(String),
    /// A re-timing could not be applied to an arm's controller.
    #[error("arm {arm}: re-timing refused: {message}")]
    Retime {
        /// Arm index (scenario order).
        arm: usize,
        /// Why.
        message: String,
    },
}

/// Whether the world applied an arm's own command at a tick or held it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ArmHold {
    /// Its own command (or, for a few missed ticks, its last one) was applied.
    #[default]
    Commanded,
    /// The hold law was applied: the arm missed more deadlines in a row than the world
    /// bridges with its last command, or it faulted and is held to the end of the run.
    Held,
    /// Held at the tick before, it answered in time again; the world still held it at this
    /// tick (its answer was computed on the timing it had before the hold) and applies its
    /// commands from the next tick on, once the re-timer has restarted its motion.
    Back,
}

/// Gives every arm's command, tick by tick: the in-process controllers or the arm processes.
pub trait CommandSource: TorqueLaw {
    /// The commands for `tick` at time `t` (sampled coupling: one request per tick).
    fn commands(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
    ) -> Result<(), SourceError>;

    /// Applies new timing (`version`, counted from 1) before `tick`'s commands: per arm its
    /// changes, in order. The in-process controllers apply them directly; the arm processes
    /// get them as a versioned message that takes effect at that tick.
    fn retime(
        &mut self,
        tick: u64,
        version: u32,
        changes: &[(usize, kairos_control::Retime)],
    ) -> Result<(), SourceError> {
        let _ = (tick, version);
        Err(SourceError::Retime {
            arm: changes.first().map_or(0, |c| c.0),
            message: "this command source cannot be re-timed".into(),
        })
    }

    /// Per arm: whether its command of the last tick missed the deadline (real time; the
    /// world applied a substitute). Empty when nothing can miss.
    fn missed(&self) -> &[bool] {
        &[]
    }

    /// Per arm: whether the world held it on the hold law at the last tick, and whether it
    /// has just come back (real time: sustained deadline misses; either mode: a fault with
    /// `--on-fault hold`, to the end). Empty when no arm can be held.
    fn holds(&self) -> &[ArmHold] {
        &[]
    }

    /// Arms that faulted and are held (`--on-fault hold`), in the order they faulted.
    fn faults(&self) -> &[Fault] {
        &[]
    }

    /// The error of a continuous-coupling request that failed inside the plant's step
    /// (the plant only sees a message); `None` when the failure was the controller's.
    fn take_error(&mut self) -> Option<SourceError> {
        None
    }

    /// Ends the run: stop and reap every process. Idempotent.
    fn finish(&mut self) -> Option<RuntimeStats> {
        None
    }
}
