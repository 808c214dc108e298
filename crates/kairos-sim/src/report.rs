//! The schedule as a record (`kairos schedule --json` and the log's `/schedule`): one type,
//! `kairos_log::ScheduleRecord`, with every task's names and goal beside its timing.

use kairos_log::{ScheduleEntry, ScheduleRecord};
use kairos_scenario::Scenario;
use kairos_schedule::Schedule;

/// The record of a scheduled scenario, as computed (a cell with nothing to clear has an
/// infinite predicted clearance: JSON writes it as `null`).
pub fn schedule_record(s: &Scenario, sch: &Schedule) -> ScheduleRecord {
    let tasks = s
        .arms
        .iter()
        .zip(&sch.tasks)
        .flat_map(|(arm, times)| {
            times
                .iter()
                .zip(&arm.tasks)
                .enumerate()
                .map(|(k, (t, spec))| ScheduleEntry {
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
    ScheduleRecord {
        scenario: s.name.clone(),
        margin: s.margin,
        makespan: sch.makespan,
        lower_bound: sch.lower_bound,
        sequential_makespan: sch.sequential_makespan,
        predicted_min_clearance: sch.predicted_min_clearance,
        tasks,
    }
}

/// The record with every infinite clearance replaced by `±f64::MAX` (the log's JSON
/// schema wants numbers).
pub fn finite(mut r: ScheduleRecord) -> ScheduleRecord {
    let finite = |v: f64| {
        if v.is_finite() {
            v
        } else {
            f64::MAX.copysign(v)
        }
    };
    r.predicted_min_clearance = finite(r.predicted_min_clearance);
    for t in &mut r.tasks {
        t.predicted_clearance = finite(t.predicted_clearance);
    }
    r
}
