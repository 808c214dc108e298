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
    /// A network transport's figures (absent over shared memory).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub network: Option<NetworkStats>,
}

/// What a network transport adds to a run's figures: how it was carried and secured, where
/// each arm ran, and the peers it turned away.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NetworkStats {
    /// The transport (`zenoh`).
    pub transport: String,
    /// The endpoint the world listened on (`tcp/10.0.0.1:7447`, `tls/…`).
    pub endpoint: String,
    /// How the link was secured, in words (mutual TLS with its CA, or plain TCP and why).
    pub security: String,
    /// The liveliness lease \[ms\]: a host silent this long is gone.
    pub lease_ms: f64,
    /// Per arm, scenario order.
    pub arms: Vec<RemoteArm>,
    /// Peers refused, in order.
    pub refused: Vec<Refusal>,
}

/// One arm across the link. Its round trip is its `latency` in [`ArmStats`] (state sent to
/// command in, by the world's clock).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RemoteArm {
    /// Arm name.
    pub name: String,
    /// The host it ran on, as it named itself, and the address it came from.
    pub host: String,
    /// Its clock's offset from the world's \[ms\] (its wall clock at its hello against the
    /// world's at receipt less half the round trip), `None` before it said hello.
    pub clock_offset_ms: Option<f64>,
    /// That estimate's uncertainty, half the median round trip \[ms\].
    pub clock_offset_uncertainty_ms: Option<f64>,
}

/// A peer the world turned away.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refusal {
    /// Wall time since the world started listening \[s\].
    pub at_s: f64,
    /// The peer as it presented itself (its arm name, host, address, as far as known).
    pub peer: String,
    /// Why, in words.
    pub reason: String,
}
