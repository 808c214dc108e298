//! Building the Gantt chart's data ([`Gantt`]) from a scenario, its timing and schedule
//! record, and the clearance curves from a recorded run: plain values, no drawing.

use super::{ClearanceCurve, Gantt, GanttAfter, GanttRow, GanttSync, GanttTask};
use crate::Trace;
use kairos_log::ScheduleRecord;
use kairos_scenario::{Scenario, ScenarioError};
use kairos_schedule::Schedule;
use kairos_sim::Timing;
use kairos_sim::monitor::Between;

/// The chart of a scenario run with `timing`: bars from the timing, holds, sync groups and
/// dependencies from the scenario, minimal `t_f`, lower bound and sequential makespan from
/// the schedule record (when the cell was scheduled), and `clearance` under it (`None` or an
/// empty curve: nothing to clear).
pub fn gantt_of_run(
    scenario: &Scenario,
    timing: &Timing,
    schedule: Option<&ScheduleRecord>,
    clearance: Option<ClearanceCurve>,
) -> Gantt {
    let rows: Vec<GanttRow> = scenario
        .arms
        .iter()
        .zip(&timing.arms)
        .map(|(arm, tasks)| GanttRow {
            arm: arm.name.clone(),
            tasks: tasks
                .iter()
                .zip(&arm.tasks)
                .enumerate()
                .map(|(k, (t, spec))| GanttTask {
                    timing: t.timing(),
                    min_t_f: schedule
                        .and_then(|s| {
                            s.tasks
                                .iter()
                                .find(|e| e.arm == arm.name && e.task == k + 1)
                        })
                        .map(|e| e.min_t_f)
                        .filter(|m| *m > 0.0 && m.is_finite()),
                    hold: spec.hold,
                    note: None,
                })
                .collect(),
        })
        .collect();
    let mut syncs: Vec<GanttSync> = Vec::new();
    let mut afters = Vec::new();
    for (i, arm) in scenario.arms.iter().enumerate() {
        for (k, task) in arm.tasks.iter().enumerate() {
            let arrival = rows
                .get(i)
                .and_then(|r| r.tasks.get(k))
                .map_or(f64::NAN, |t| t.timing.arrival);
            if let Some(label) = &task.sync {
                match syncs.iter_mut().find(|g| &g.label == label) {
                    Some(g) => {
                        g.members.push((i, k));
                        g.arrival = g.arrival.max(arrival);
                    }
                    None => syncs.push(GanttSync {
                        label: label.clone(),
                        arrival,
                        members: vec![(i, k)],
                    }),
                }
            }
            if let Some(from) = task.after {
                afters.push(GanttAfter { from, to: (i, k) });
            }
        }
    }
    let last_arrival = rows
        .iter()
        .flat_map(|r| r.tasks.iter().map(|t| t.timing.arrival))
        .fold(0.0, f64::max);
    Gantt {
        scenario: scenario.name.clone(),
        rows,
        syncs,
        afters,
        makespan: schedule.map_or(last_arrival, |s| s.figures.makespan),
        lower_bound: schedule.map(|s| s.figures.lower_bound),
        proven_bound: schedule
            .and_then(|s| s.optimize)
            .map(|o| (o.lower_bound, o.proven)),
        sequential: schedule.map(|s| s.figures.sequential_makespan),
        margin: scenario.margin,
        end: timing.duration,
        clearance: clearance.filter(|c| !c.points.is_empty()),
        self_clearance: None,
    }
}

/// The smallest clearance of a recorded run at every tick, as the chart's curve (`None`
/// without a pair of bodies).
pub fn smallest_clearance(scenario: &Scenario, trace: &Trace) -> Option<ClearanceCurve> {
    let points = kairos_sim::monitor::smallest_clearance(scenario, trace, Between::Bodies);
    (!points.is_empty()).then(|| ClearanceCurve {
        label: "smallest clearance, measured every tick".into(),
        points,
    })
}

/// The smallest clearance between the links of one arm at every tick of a recorded run, as
/// the chart's second curve (`None` without an arm whose links collide).
pub fn smallest_self_clearance(scenario: &Scenario, trace: &Trace) -> Option<ClearanceCurve> {
    let points = kairos_sim::monitor::smallest_clearance(scenario, trace, Between::OwnLinks);
    (!points.is_empty()).then(|| ClearanceCurve {
        label: "within an arm (its links, kept ≥ 0), measured every tick".into(),
        points,
    })
}

/// The chart of a schedule before any run (`kairos schedule --plot`): [`gantt_of_run`] of
/// its timing and record, each waiting or stretched bar noted with what binds it (`kairos
/// schedule --explain`), over the smallest clearance its planned postures keep (every
/// control period up to the run's end), between bodies and within an arm.
///
/// # Errors
/// The [`ScenarioError`] of [`Timing::scheduled`] when the schedule does not fit the
/// scenario (another cell's schedule).
pub fn gantt_of_schedule(scenario: &Scenario, schedule: &Schedule) -> Result<Gantt, ScenarioError> {
    let timing = Timing::scheduled(scenario, schedule)?;
    let predicted = |which| {
        kairos_sim::monitor::predicted_clearance(
            scenario,
            schedule,
            timing.duration,
            scenario.dt,
            which,
        )
    };
    let clearance = ClearanceCurve {
        label: "smallest clearance the schedule predicts".into(),
        points: predicted(Between::Bodies),
    };
    let own = predicted(Between::OwnLinks);
    let record =
        kairos_sim::report::finite(kairos_sim::report::schedule_record(scenario, schedule));
    let mut chart = gantt_of_run(scenario, &timing, Some(&record), Some(clearance));
    if let Some(p) = kairos_sim::timing::problem(scenario) {
        let whys = kairos_schedule::explain::explain(&p, schedule);
        for (row, whys) in chart.rows.iter_mut().zip(&whys) {
            for (task, why) in row.tasks.iter_mut().zip(whys) {
                task.note = why.short(&p);
            }
        }
    }
    chart.self_clearance = (!own.is_empty()).then(|| ClearanceCurve {
        label: "within an arm (its links, kept ≥ 0), predicted".into(),
        points: own,
    });
    Ok(chart)
}
