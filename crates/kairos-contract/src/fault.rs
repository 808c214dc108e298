//! An arm's fault as the world reports it: which arm, at which tick, dead or hung.

use serde::Serialize;

/// How an arm faulted.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum FaultKind {
    /// Its process exited.
    Died {
        /// The exit status as the OS reported it.
        status: String,
    },
    /// It stopped answering (killed by the world).
    Hung {
        /// How long it had been silent \[ms\].
        silent_ms: f64,
    },
    /// Its link to the world went down (a network transport: its host's liveliness
    /// lapsed — the host is gone or hung, or the link is down).
    Lost {
        /// What the transport saw, in words.
        reason: String,
    },
}

/// An arm that faulted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    /// Arm name.
    pub arm: String,
    /// Arm index.
    pub index: usize,
    /// The tick whose command it did not give.
    pub tick: u64,
    /// Simulated time of that tick \[s\].
    pub t: f64,
    /// How.
    #[serde(flatten)]
    pub kind: FaultKind,
    /// From the request it did not answer to the detection \[ms\].
    pub detected_after_ms: f64,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.kind {
            FaultKind::Died { status } => write!(
                f,
                "arm {} died at tick {} (t = {:.3} s): {status}; detected {:.1} ms after the request",
                self.arm, self.tick, self.t, self.detected_after_ms
            ),
            FaultKind::Hung { silent_ms } => write!(
                f,
                "arm {} hung at tick {} (t = {:.3} s): no answer for {silent_ms:.0} ms; killed",
                self.arm, self.tick, self.t
            ),
            FaultKind::Lost { reason } => write!(
                f,
                "arm {} lost at tick {} (t = {:.3} s): {reason}; detected {:.1} ms after the request",
                self.arm, self.tick, self.t, self.detected_after_ms
            ),
        }
    }
}
