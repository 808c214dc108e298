//! The schedule as a record (`kairos schedule --json` and the log's `/schedule`): one type,
//! `kairos_log::ScheduleRecord`, with every task's names and goal beside its timing.

use kairos_log::{ScheduleEntry, ScheduleRecord};
use kairos_scenario::Scenario;
use kairos_schedule::Schedule;
use kairos_schedule::TaskRef;
use kairos_schedule::explain::{Delay, Ready, Shortest, Why};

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
                    timing: t.timing,
                    min_t_f: t.min_t_f,
                    predicted_clearance: t.predicted_clearance,
                })
        })
        .collect();
    ScheduleRecord {
        scenario: s.name.clone(),
        margin: s.margin,
        figures: sch.figures,
        tasks,
        optimize: sch.optimize.as_ref().map(optimize_record),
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
    r.figures.predicted_min_clearance = finite(r.figures.predicted_min_clearance);
    for t in &mut r.tasks {
        t.predicted_clearance = finite(t.predicted_clearance);
    }
    r
}

/// The optimiser's report as the log and the summaries record it.
pub fn optimize_record(o: &kairos_schedule::OptimizeReport) -> kairos_log::OptimizeRecord {
    kairos_log::OptimizeRecord {
        makespan: o.makespan,
        lower_bound: o.lower_bound,
        gap: o.gap,
        proven: o.proven,
        greedy_makespan: o.greedy_makespan,
        nodes: o.nodes,
        seconds: o.seconds,
        stopped: o.stopped,
        zones: o.zones,
    }
}

/// `explain` in `kairos schedule --json`: per task what binds its start and duration and
/// what delays it, as names and numbers, with the printed line.
pub fn explain_json(p: &kairos_schedule::Problem, whys: &[Vec<Why>]) -> serde_json::Value {
    let name = |r: TaskRef| serde_json::json!({ "arm": p.arms[r.arm].name, "task": r.task + 1 });
    let entries: Vec<serde_json::Value> = whys
        .iter()
        .flatten()
        .map(|w| {
            let ready = match &w.ready {
                Ready::Zero => serde_json::json!({ "kind": "time0" }),
                Ready::Start(t) => serde_json::json!({ "kind": "start", "at": t }),
                Ready::Previous { arrival, hold } => {
                    serde_json::json!({ "kind": "previous", "arrival": arrival, "hold": hold })
                }
                Ready::After { task, arrival } => {
                    serde_json::json!({ "kind": "after", "task": name(*task), "arrival": arrival })
                }
            };
            let shortest = match &w.limited_by {
                Shortest::Fixed => serde_json::json!({ "kind": "fixed" }),
                Shortest::Torque { joint, u } => {
                    serde_json::json!({ "kind": "torque", "joint": joint, "u": u })
                }
                Shortest::RateCap => serde_json::json!({ "kind": "rate_cap" }),
                Shortest::Tick => serde_json::json!({ "kind": "tick" }),
            };
            let delay = w.delayed_by.as_ref().map(|d| match d {
                Delay::Sync { group, pace } => {
                    serde_json::json!({ "kind": "sync", "group": group, "pace": name(*pace) })
                }
                Delay::Collision {
                    other,
                    other_task,
                    at,
                    clearance,
                } => serde_json::json!({
                    "kind": "collision",
                    "arm": p.arms[*other].name,
                    "task": other_task.map(|k| k + 1),
                    "at": at,
                    "clearance": clearance,
                }),
                Delay::SyncCollision {
                    group,
                    member,
                    other,
                    at,
                } => serde_json::json!({
                    "kind": "sync_collision",
                    "group": group,
                    "member": name(*member),
                    "arm": p.arms[*other].name,
                    "at": at,
                }),
                Delay::Order => serde_json::json!({ "kind": "order" }),
            });
            serde_json::json!({
                "arm": p.arms[w.task.arm].name,
                "task": w.task.task + 1,
                "start": w.start,
                "t_f": w.t_f,
                "earliest": w.earliest,
                "ready": ready,
                "shortest": w.shortest,
                "limited_by": shortest,
                "delay": w.delay,
                "delayed_by": delay,
                "stretch": w.stretch,
                "line": w.line(p),
            })
        })
        .collect();
    serde_json::Value::Array(entries)
}
