//! The command-source contract: what gives every arm its command tick by tick
//! ([`CommandSource`]: the in-process controllers, or the arm processes of the runtime),
//! which arms the world held ([`ArmHold`]), and why a tick's commands could not be had
//! ([`SourceError`]).

use crate::{Fault, RuntimeStats, TorqueLaw};
use kairos_control::Command;
use kairos_model::JointState;
use std::sync::Arc;

/// How a run's commands are had: from controllers in the world's own process, or from one
/// process per arm, in lock-step or paced by the wall clock. Serialised as summaries and
/// logs name it (`in-process`, `lock-step`, `realtime`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RunMode {
    /// The in-process controllers (no IPC).
    #[serde(rename = "in-process")]
    InProcess,
    /// Arm processes, the world waiting for every arm's answer each tick.
    #[serde(rename = "lock-step")]
    LockStep,
    /// Arm processes, ticks paced by the wall clock.
    #[serde(rename = "realtime")]
    RealTime,
}

impl RunMode {
    /// Its name in summaries and logs.
    pub fn name(self) -> &'static str {
        match self {
            RunMode::InProcess => "in-process",
            RunMode::LockStep => "lock-step",
            RunMode::RealTime => "realtime",
        }
    }
}

/// A transport's own failure (the multi-process runtime's iceoryx2 error), kept as the
/// error value it is: its message and its causes unchanged, without naming its type here.
#[derive(Debug, Clone)]
pub struct Transport(Arc<dyn std::error::Error + Send + Sync>);

impl Transport {
    /// Wraps a transport's error.
    pub fn new(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self(Arc::new(error))
    }

    /// The transport's error, to downcast to its own type.
    pub fn error(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        &*self.0
    }
}

impl std::fmt::Display for Transport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for Transport {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

/// Equal when they say the same (the errors behind need not be comparable).
impl PartialEq for Transport {
    fn eq(&self, other: &Self) -> bool {
        self.to_string() == other.to_string()
    }
}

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
    /// The runtime failed: its transport (iceoryx2) refused to pass a state or a command.
    #[error("{0}")]
    Runtime(Transport),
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
    ///
    /// # Errors
    /// [`SourceError`]: a controller refused the state (`Control`), an arm process faulted
    /// and the run stops (`Fault`), the transport failed (`Runtime`), real time cannot keep
    /// its rate (`Behind`).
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
    ///
    /// # Errors
    /// [`SourceError::Retime`] when an arm's controller refuses its changes (or the source
    /// cannot be re-timed at all: the default); `Runtime` when the message cannot be sent.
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
