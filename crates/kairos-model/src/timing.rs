//! The timing of one task and a schedule's figures, as every floor speaks of them: the scheduler's answer, the running
//! plan, the run summary, the log's `/schedule` record and the Gantt chart all hold this
//! one type (`docs/ARCHITECTURE.md`, "One type per concept").

/// When a task starts, how long it moves and when it arrives \[s\], absolute.
///
/// `arrival` is kept, not derived: the scheduler's arrival is a tick count times the
/// period (not the float sum `start + t_f`), and a re-timed task arrives where its warp
/// ends. Serialised as the three fields `start`, `t_f`, `arrival` (flattened into the
/// records that hold it).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TaskTiming {
    /// Start \[s\], absolute.
    pub start: f64,
    /// Duration of the motion, the TBG's `t_f` \[s\].
    pub t_f: f64,
    /// Arrival \[s\], absolute.
    pub arrival: f64,
}

impl TaskTiming {
    /// The timing of a motion that arrives when its duration is up: `start + t_f`.
    pub fn planned(start: f64, t_f: f64) -> Self {
        Self {
            start,
            t_f,
            arrival: start + t_f,
        }
    }
}

/// A schedule's four figures, as every floor reports them: the scheduler's answer, the
/// log's `/schedule` record and the run summary hold this one type (serialised as its four
/// fields, flattened into the records that hold it).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScheduleFigures {
    /// The last arrival \[s\].
    pub makespan: f64,
    /// Makespan ignoring collisions (minimal durations, holds, sync, after) \[s\].
    pub lower_bound: f64,
    /// Makespan when one arm moves at a time (every task at its minimal duration, in file
    /// order, with its hold) \[s\].
    pub sequential_makespan: f64,
    /// Smallest predicted clearance between any two bodies over the whole schedule \[m\]
    /// (infinite with nothing to keep apart; a log records `f64::MAX`, JSON having no
    /// infinity).
    pub predicted_min_clearance: f64,
}
