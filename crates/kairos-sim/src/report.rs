//! The schedule as JSON (`kairos schedule --json`).

use kairos_scenario::Scenario;
use serde::Serialize;

/// A schedule with names and goals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScheduleReport {
    /// Scenario name.
    pub scenario: String,
    /// Clearance margin [m].
    pub margin: f64,
    /// Last arrival [s].
    pub makespan: f64,
    /// Makespan ignoring collisions [s].
    pub lower_bound: f64,
    /// Makespan with one arm moving at a time [s].
    pub sequential_makespan: f64,
    /// Smallest predicted clearance [m].
    pub predicted_min_clearance: f64,
    /// Every task.
    pub tasks: Vec<TaskReport>,
}

/// One scheduled task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskReport {
    /// Arm name.
    pub arm: String,
    /// Task number (from 1).
    pub task: usize,
    /// Goal [m].
    pub goal: [f64; 2],
    /// Start [s].
    pub start: f64,
    /// Duration [s].
    pub t_f: f64,
    /// Arrival [s].
    pub arrival: f64,
    /// Torque-limited minimal duration [s].
    pub min_t_f: f64,
    /// Smallest predicted clearance during the task [m].
    pub predicted_clearance: f64,
}

impl ScheduleReport {
    /// The report of a scheduled scenario.
    pub fn new(s: &Scenario, sch: &kairos_schedule::Schedule) -> Self {
        let tasks = s
            .arms
            .iter()
            .zip(&sch.tasks)
            .flat_map(|(arm, times)| {
                times
                    .iter()
                    .zip(&arm.tasks)
                    .enumerate()
                    .map(|(k, (t, spec))| TaskReport {
                        arm: arm.name.clone(),
                        task: k + 1,
                        goal: [spec.goal.x, spec.goal.y],
                        start: t.start,
                        t_f: t.t_f,
                        arrival: t.arrival,
                        min_t_f: t.min_t_f,
                        predicted_clearance: t.predicted_clearance,
                    })
            })
            .collect();
        Self {
            scenario: s.name.clone(),
            margin: s.margin,
            makespan: sch.makespan,
            lower_bound: sch.lower_bound,
            sequential_makespan: sch.sequential_makespan,
            predicted_min_clearance: sch.predicted_min_clearance,
            tasks,
        }
    }
}
