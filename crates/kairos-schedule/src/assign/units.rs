//! Step 4a — units: the tasks that are placed together (a sync group, or a single task),
//! in an order where every unit comes after what it waits for, and when a unit is ready.

use super::{Placement, Prepared, all_tasks, ticks};
use crate::problem::{Problem, ScheduleError, TaskRef};
use std::collections::BTreeMap;

/// A unit that can be placed now.
pub(super) struct Readiness {
    /// The earliest possible arrival of the whole unit \[ticks\].
    pub(super) bound: i64,
    /// Each member's earliest start \[ticks\].
    pub(super) earliest: Vec<i64>,
}

/// Groups tasks into units (sync groups) and orders them so that every unit comes after
/// what it waits for; a cycle is an error.
pub(super) fn units(p: &Problem) -> Result<Vec<Vec<TaskRef>>, ScheduleError> {
    let mut groups: BTreeMap<&str, Vec<TaskRef>> = BTreeMap::new();
    let mut units: Vec<Vec<TaskRef>> = Vec::new();
    let mut unit_of: BTreeMap<TaskRef, usize> = BTreeMap::new();
    for (r, t) in all_tasks(p) {
        match &t.sync {
            Some(label) => {
                let g = groups.entry(label).or_default();
                if let Some(other) = g.iter().find(|o| o.arm == r.arm) {
                    return Err(ScheduleError::at(
                        r,
                        "sync",
                        format!(
                            "sync group {label:?} already holds task {} of arm {}: two tasks of one arm cannot arrive at the same time",
                            other.task + 1,
                            p.arms[r.arm].name
                        ),
                    ));
                }
                g.push(r);
            }
            None => {
                unit_of.insert(r, units.len());
                units.push(vec![r]);
            }
        }
    }
    for g in groups.into_values() {
        for r in &g {
            unit_of.insert(*r, units.len());
        }
        units.push(g);
    }
    // Kahn's algorithm over unit dependencies.
    let deps = |u: &Vec<TaskRef>| -> Vec<usize> {
        let mut d = Vec::new();
        for r in u {
            if r.task > 0 {
                d.push(
                    unit_of[&TaskRef {
                        arm: r.arm,
                        task: r.task - 1,
                    }],
                );
            }
            for a in &p.arms[r.arm].tasks[r.task].after {
                d.push(unit_of[a]);
            }
        }
        d
    };
    let n = units.len();
    let dep_lists: Vec<Vec<usize>> = units.iter().map(deps).collect();
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    loop {
        let before = order.len();
        for u in 0..n {
            if !done[u] && dep_lists[u].iter().all(|&d| done[d] && d != u) {
                done[u] = true;
                order.push(u);
            }
        }
        if order.len() == n {
            break;
        }
        if order.len() == before {
            let stuck = (0..n).find(|&u| !done[u]).unwrap_or(0);
            let r = units[stuck][0];
            let names: Vec<String> = (0..n)
                .filter(|&u| !done[u])
                .flat_map(|u| units[u].iter())
                .map(|r| format!("{}/{}", p.arms[r.arm].name, r.task + 1))
                .collect();
            return Err(ScheduleError::at(
                r,
                "after",
                format!(
                    "the after/sync constraints form a cycle: none of {} can go first",
                    names.join(", ")
                ),
            ));
        }
    }
    Ok(units)
}

/// Whether a unit can be placed now: its earliest start per member and arrival bound.
pub(super) fn readiness(
    p: &Problem,
    unit: &[TaskRef],
    prep: &[Vec<Prepared>],
    placed: &Placement,
) -> Option<Readiness> {
    let dt = p.dt;
    let mut earliest = Vec::with_capacity(unit.len());
    let mut bound = 0;
    for r in unit {
        let task = &p.arms[r.arm].tasks[r.task];
        let mut s0 = task.start.map_or(0, |s| ticks(s, dt));
        if r.task > 0 {
            let prev = TaskRef {
                arm: r.arm,
                task: r.task - 1,
            };
            let prev = placed.get(&prev)?;
            s0 = s0.max(prev.arrival + ticks(p.arms[r.arm].tasks[r.task - 1].hold, dt));
        }
        for a in &task.after {
            s0 = s0.max(placed.get(a)?.arrival);
        }
        bound = bound.max(s0 + prep[r.arm][r.task].min_ticks);
        earliest.push(s0);
    }
    Some(Readiness { bound, earliest })
}
