//! The runtime's figures of a run, as a command source reports them at its end
//! ([`CommandSource::finish`](crate::CommandSource::finish)): not part of the deterministic
//! results.

use crate::{Fault, RunMode};
use serde::Serialize;

/// Latency percentiles (1 µs resolution).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Latency {
    /// Samples.
    pub samples: u64,
    /// Median \[µs\].
    pub p50_us: f64,
    /// 99th percentile \[µs\].
    pub p99_us: f64,
    /// Maximum \[µs\].
    pub max_us: f64,
}

/// One arm's runtime figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmStats {
    /// Arm name.
    pub name: String,
    /// Its process id.
    pub pid: u32,
    /// Requests answered in time.
    pub answered: u64,
    /// Ticks whose command was not in by the deadline (real time).
    pub misses: u64,
    /// Of those, in ticks where the machine stalled the world too (see `world_stalls`).
    pub misses_in_world_stalls: u64,
    /// Samples discarded as stale (a past request) or foreign.
    pub stale: u64,
    /// Ticks the hold law was applied.
    pub held_ticks: u64,
    /// From sending the state to having the command.
    pub latency: Latency,
}

/// The runtime's figures of a run (not part of the deterministic results).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuntimeStats {
    /// `lock-step` or `realtime`.
    pub mode: RunMode,
    /// Wait strategy.
    pub wait: String,
    /// The world's scheduling class: `normal`, `SCHED_FIFO 10`, or `normal (SCHED_FIFO 10
    /// refused: …)` where the kernel did not permit it (the arms ask for the same).
    pub scheduling: String,
    /// Real-time rate \[Hz\] (`null` in lock-step).
    pub rate_hz: Option<f64>,
    /// Ticks run.
    pub ticks: u64,
    /// Wall time from tick 0 to the end \[s\].
    pub wall_s: f64,
    /// Ticks per second of wall time.
    pub ticks_per_s: f64,
    /// How late the world woke for its ticks (real time).
    pub world_lateness: Latency,
    /// Ticks where the machine stalled the world: it woke more than a period late, or its
    /// own wait loop stood still for more than half a period.
    pub world_stalls: u64,
    /// The longest standstill of the world's wait loop \[µs\].
    pub world_max_gap_us: f64,
    /// Per arm.
    pub arms: Vec<ArmStats>,
    /// Faults, in order.
    pub faults: Vec<Fault>,
}
