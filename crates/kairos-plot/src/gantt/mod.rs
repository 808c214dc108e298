//! The schedule's Gantt chart, `gantt.png` (or `.svg`): one row per arm, each task a bar
//! from its start to its arrival with the torque-limited minimal `t_f` marked, the holds,
//! every sync group joined by a line at its common arrival, the `after` dependencies as
//! arrows, the lower bound and the makespan; under it, on the same time axis, the smallest
//! clearance over every pair of bodies against the margin and, for arms whose links
//! collide, the smallest clearance within an arm (kept ≥ 0).
//!
//! The chart is drawn from plain data ([`Gantt`]), which [`gantt_of_run`] builds from a
//! scenario, the timing it ran with and its schedule record — the same record a run log
//! carries on `/schedule`, so a chart made from a log equals the run's own.
//!
//! Map: this file holds the chart's data types; [`data`] builds them from a run (pure, no
//! plotters); [`draw`] draws them (plotters) and writes the file.

mod data;
mod draw;

pub use data::{gantt_of_run, gantt_of_schedule, smallest_clearance, smallest_self_clearance};
pub use draw::{gantt, gantt_size};

use kairos_model::TaskTiming;

/// One task's bar.
#[derive(Debug, Clone, PartialEq)]
pub struct GanttTask {
    /// Start, duration and arrival \[s\].
    pub timing: TaskTiming,
    /// The torque-limited minimal `t_f` \[s\], when the schedule knows one.
    pub min_t_f: Option<f64>,
    /// Time held at the goal after arrival \[s\].
    pub hold: f64,
    /// What makes the task wait or stretch (`kairos schedule --explain`), written above
    /// its bar.
    pub note: Option<String>,
}

/// One arm's row.
#[derive(Debug, Clone, PartialEq)]
pub struct GanttRow {
    /// The arm's name.
    pub arm: String,
    /// Its tasks in order.
    pub tasks: Vec<GanttTask>,
}

/// A sync group: tasks that arrive together.
#[derive(Debug, Clone, PartialEq)]
pub struct GanttSync {
    /// The group's label.
    pub label: String,
    /// The common arrival \[s\] (the latest member's, should they differ).
    pub arrival: f64,
    /// Its members as (row, task), from 0.
    pub members: Vec<(usize, usize)>,
}

/// An `after` dependency: task `to` starts after task `from` has arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GanttAfter {
    /// (row, task) of the task waited for.
    pub from: (usize, usize),
    /// (row, task) of the waiting task.
    pub to: (usize, usize),
}

/// The smallest clearance over every pair of bodies over time.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceCurve {
    /// What the curve is (legend text), e.g. "measured every tick".
    pub label: String,
    /// `(t, d)` [s, m].
    pub points: Vec<(f64, f64)>,
}

/// Everything the Gantt chart draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Gantt {
    /// The scenario's name.
    pub scenario: String,
    /// One row per arm, scenario order.
    pub rows: Vec<GanttRow>,
    /// The sync groups.
    pub syncs: Vec<GanttSync>,
    /// The `after` dependencies.
    pub afters: Vec<GanttAfter>,
    /// The last arrival \[s\].
    pub makespan: f64,
    /// The schedule's lower bound \[s\], when scheduled.
    pub lower_bound: Option<f64>,
    /// The optimiser's proven lower bound with collisions \[s\] and whether the makespan is
    /// proven optimal, when optimised.
    pub proven_bound: Option<(f64, bool)>,
    /// The one-arm-at-a-time makespan \[s\], when scheduled.
    pub sequential: Option<f64>,
    /// The clearance margin \[m\].
    pub margin: f64,
    /// End of the time axis \[s\] (the run's duration).
    pub end: f64,
    /// The smallest clearance over time; `None` when there is no pair of bodies.
    pub clearance: Option<ClearanceCurve>,
    /// The smallest clearance between the links of one arm over time (kept ≥ 0, not the
    /// margin); `None` without an arm whose links collide.
    pub self_clearance: Option<ClearanceCurve>,
}
