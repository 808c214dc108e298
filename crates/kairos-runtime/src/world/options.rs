//! The world's settings: how it paces the run and what a fault does.

use crate::wait::WaitStrategy;
use kairos_contract::RunMode;
use serde::Serialize;
use std::time::Duration;

/// Pacing of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// As fast as possible, every command awaited.
    LockStep {
        /// An arm silent this long on one request is hung.
        timeout: Duration,
    },
    /// Paced by the wall clock.
    RealTime {
        /// Ticks per second of wall time.
        rate_hz: f64,
        /// Misses in a row during which the last command is still applied.
        hold_last: u32,
        /// An arm silent this long is hung.
        hang_timeout: Duration,
    },
}

impl Mode {
    /// The run's mode, as summaries and logs name it.
    pub fn run_mode(&self) -> RunMode {
        match self {
            Self::LockStep { .. } => RunMode::LockStep,
            Self::RealTime { .. } => RunMode::RealTime,
        }
    }

    /// Its name in summaries.
    pub fn name(&self) -> &'static str {
        self.run_mode().name()
    }
}

/// What a fault does to the run (`--on-fault`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnFault {
    /// End the run.
    Stop,
    /// Hold the faulted arm, go on with the others.
    Hold,
}

/// The `SCHED_FIFO` priority a real-time run's processes ask for when they wait by blocking
/// (low among real-time priorities: above every normal process, below the kernel's own
/// threads and anything an administrator ranked higher).
pub const REALTIME_PRIORITY: i32 = 10;

/// Timer slack a real-time run's processes ask for \[ns\] (the kernel's default is 50 µs, by
/// which every sleep may end late).
pub const REALTIME_TIMER_SLACK_NS: u64 = 1_000;

/// Lock-step: how long an arm may take over one request before it is hung, by default
/// \[ms\] (`kairos run --timeout-ms`, and the Python module's arm-process runs).
pub const LOCK_STEP_TIMEOUT_MS: u64 = 1000;

/// How long the arms get to start and connect, by default.
pub const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);

/// The world's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldOptions {
    /// How the world waits for commands (the arms get the same strategy).
    pub wait: WaitStrategy,
    /// Lock-step or real time.
    pub mode: Mode,
    /// What a fault does.
    pub on_fault: OnFault,
    /// How long the arms get to start and connect.
    pub startup_timeout: Duration,
    /// Control period \[s\] (for the hold law).
    pub dt: f64,
    /// An arm back from the hold law is held one tick more and its first answer dropped
    /// (it was computed on the timing from before the hold): for a run that re-times it
    /// (a cell of TBG arms). Else it takes its first fresh command at once, as before.
    pub readmit: bool,
}

impl WorldOptions {
    /// The real-time priority the run's processes ask for: [`REALTIME_PRIORITY`] in real
    /// time with a strategy that blocks (`block`, `hybrid`), so the kernel wakes them ahead
    /// of every normal process; never for a spinning strategy, which at a real-time
    /// priority would starve the machine's other work.
    pub fn priority(&self) -> Option<i32> {
        match (self.mode, self.wait) {
            (Mode::RealTime { .. }, WaitStrategy::Block | WaitStrategy::Hybrid) => {
                Some(REALTIME_PRIORITY)
            }
            _ => None,
        }
    }
}
