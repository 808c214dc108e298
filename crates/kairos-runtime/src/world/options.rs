//! The world's settings: how it paces the run and what a fault does.

use crate::wait::WaitStrategy;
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
    /// Its name in summaries.
    pub fn name(&self) -> &'static str {
        match self {
            Self::LockStep { .. } => "lock-step",
            Self::RealTime { .. } => "realtime",
        }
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
    /// Control period [s] (for the hold law).
    pub dt: f64,
}
