//! A run judged: whether it did what its cell asks, and the exit code `kairos run` gives
//! it (0 done, 5 a limit broken, 4 an arrival missed, 3 a fault, 1 real time behind,
//! 128 + a signal).

use crate::metrics::Summary;
use crate::run::Stop;

/// How a run ended, judged from its summary and its stop.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every task arrived within its tolerance, no limit broken, no fault.
    Done,
    /// Limits broken during the run (exit 5): the physics broken outranks an arrival
    /// missed, since a run over its limits also misses.
    Violations(Vec<String>),
    /// Tasks that missed their arrival tolerance (exit 4).
    Misses(Vec<String>),
    /// Arms that faulted and were held to the end (exit 3).
    Faults(Vec<String>),
    /// The run stopped before its end (exit 3 a fault, 1 real time behind, 128 + a
    /// signal), at this tick.
    Stopped {
        /// Why.
        stop: Stop,
        /// The ticks it ran.
        ticks: u64,
    },
}

impl Verdict {
    /// The verdict on a run that ended with `summary`, stopped early by `stopped`.
    pub fn of(summary: &Summary, stopped: Option<&Stop>) -> Self {
        fn listed<T: ToString>(items: &[T]) -> Vec<String> {
            items.iter().map(ToString::to_string).collect()
        }
        if let Some(stop) = stopped {
            return Self::Stopped {
                stop: stop.clone(),
                ticks: summary.ticks,
            };
        }
        let misses = summary.misses();
        if !summary.faults.is_empty() {
            Self::Faults(listed(&summary.faults))
        } else if !summary.violations.is_empty() {
            Self::Violations(listed(&summary.violations))
        } else if !misses.is_empty() {
            Self::Misses(listed(&misses))
        } else {
            Self::Done
        }
    }

    /// The exit code `kairos run` gives it.
    pub fn code(&self) -> u8 {
        match self {
            Self::Done => 0,
            Self::Violations(_) => 5,
            Self::Misses(_) => 4,
            Self::Faults(_)
            | Self::Stopped {
                stop: Stop::Fault(_),
                ..
            } => 3,
            Self::Stopped {
                stop: Stop::Behind(_),
                ..
            } => 1,
            Self::Stopped {
                stop: Stop::Signal(sig),
                ..
            } => (128 + sig).clamp(1, 255) as u8,
        }
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = |f: &mut std::fmt::Formatter<'_>, what: &str, items: &[String]| {
            write!(f, "{} {what}: {}", items.len(), items.join("; "))
        };
        match self {
            Self::Done => write!(f, "done"),
            Self::Violations(v) => list(f, "limit violation(s) during the run", v),
            Self::Misses(m) => list(f, "task(s) missed the arrival tolerance", m),
            Self::Faults(a) => list(f, "arm fault(s), held to the end", a),
            Self::Stopped {
                stop: Stop::Fault(fault),
                ..
            } => write!(f, "run stopped: {fault}"),
            Self::Stopped {
                stop: Stop::Behind(m),
                ticks,
            } => write!(
                f,
                "real time cannot keep up: {m}; stopped at tick {ticks}, summary and outputs written"
            ),
            Self::Stopped {
                stop: Stop::Signal(sig),
                ticks,
            } => write!(
                f,
                "interrupted by signal {sig} at tick {ticks}; summary and outputs written"
            ),
        }
    }
}
