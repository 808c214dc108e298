//! Step 4c — the search: prioritised list scheduling of the units. The ready unit with the
//! earliest bound goes first; its arrival rises from the bound in steps of
//! [`ARRIVAL_STEP`], and at each candidate arrival every member may wait or slow down
//! ([`STRETCHES`]); candidates are checked in parallel batches (rayon) against every other
//! arm's timeline from the member's start to for ever.

use super::units::{Readiness, readiness};
use super::{Choice, Placement, Prepared};
use crate::check;
use crate::problem::{Problem, ScheduleError, TaskRef};
use crate::timeline::{Motion, Timeline};
use rayon::prelude::*;

/// Arrival candidates are spaced by this much \[s\] (rounded to ticks).
const ARRIVAL_STEP: f64 = 0.05;
/// Duration stretches tried at one arrival, as fractions of the slack.
const STRETCHES: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
/// Candidates checked per parallel batch.
const BATCH: usize = 16;
/// How far past the collision-free lower bound a unit's arrival is searched at most \[s\].
const SEARCH_HORIZON: f64 = 120.0;
/// The first search window past a unit's bound \[s\]; widened ×4 while every ready unit fails.
const FIRST_WINDOW: f64 = 2.0;

/// Places every unit, earliest bound first; with `collisions` false every unit takes its
/// bound at minimal durations (the collision-free lower bound).
pub(super) fn greedy(
    p: &Problem,
    units: &[Vec<TaskRef>],
    prep: &[Vec<Prepared>],
    collisions: bool,
) -> Result<Placement, ScheduleError> {
    let dt = p.dt;
    let mut placed = Placement::new();
    let mut lines: Vec<Timeline> = p.arms.iter().map(|a| Timeline::new(a.q0)).collect();
    let mut remaining: Vec<usize> = (0..units.len()).collect();
    let step = ((ARRIVAL_STEP / dt).round() as i64).max(1);
    while !remaining.is_empty() {
        // Ready units, their earliest starts and arrival bounds, earliest bound first.
        let mut ready = Vec::new();
        for (pos, &u) in remaining.iter().enumerate() {
            if let Some(r) = readiness(p, &units[u], prep, &placed) {
                ready.push((pos, r));
            }
        }
        ready.sort_by_key(|(pos, r)| (r.bound, *pos));
        if ready.is_empty() {
            // `units` already refused cycles, so something is always ready.
            return Err(ScheduleError {
                field: "arms".into(),
                reason: "internal: no task is ready to schedule".into(),
            });
        }
        // A unit may be blocked only by an arm that still holds a posture it will leave
        // later: search each ready unit a short way past its bound, the next one if it
        // fails, and widen the window only when all fail.
        let mut window = FIRST_WINDOW;
        let (pos, choice) = 'found: loop {
            let mut first_err = None;
            for (pos, Readiness { bound, earliest }) in &ready {
                let members = &units[remaining[*pos]];
                if *bound > p.max_ticks {
                    return Err(ScheduleError::at(
                        members[0],
                        "",
                        format!(
                            "cannot arrive before {:.3} s (its start, the tasks before it and their holds), after the end of the longest run allowed ({} ticks of dt = {dt} s)",
                            *bound as f64 * dt,
                            p.max_ticks
                        ),
                    ));
                }
                if !collisions {
                    let c = members
                        .iter()
                        .map(|r| Choice {
                            start: bound - prep[r.arm][r.task].min_ticks,
                            arrival: *bound,
                        })
                        .collect();
                    break 'found (*pos, c);
                }
                let horizon = window.min(SEARCH_HORIZON);
                match search(p, members, earliest, *bound, step, prep, &lines, horizon) {
                    Ok(c) => break 'found (*pos, c),
                    Err(e) => {
                        first_err.get_or_insert(e);
                    }
                }
            }
            if window >= SEARCH_HORIZON {
                return Err(first_err.unwrap_or(ScheduleError {
                    field: "arms".into(),
                    reason: "internal: no unit to schedule".into(),
                }));
            }
            window *= 4.0;
        };
        let u = remaining.remove(pos);
        for (r, &c) in units[u].iter().zip(&choice) {
            placed.insert(*r, c);
            lines[r.arm].push(Motion {
                start: c.start as f64 * dt,
                t_f: c.ticks() as f64 * dt,
                path: prep[r.arm][r.task].path.clone(),
                warp: None,
            });
        }
    }
    Ok(placed)
}

/// The first collision-free timing of a unit at arrival ≥ `bound`.
#[allow(clippy::too_many_arguments)]
fn search(
    p: &Problem,
    members: &[TaskRef],
    earliest: &[i64],
    bound: i64,
    step: i64,
    prep: &[Vec<Prepared>],
    lines: &[Timeline],
    window: f64,
) -> Result<Vec<Choice>, ScheduleError> {
    let dt = p.dt;
    let deadline = members
        .iter()
        .filter_map(|r| p.arms[r.arm].tasks[r.task].deadline)
        .map(|d| (d / dt + 1e-9).floor() as i64)
        .min();
    let reach = bound.saturating_add((window / dt) as i64);
    let limit = deadline.map_or(reach, |d| d.min(reach)).min(p.max_ticks);
    let mut a = bound;
    let mut last_conflict = None;
    while a <= limit {
        let batch: Vec<i64> = (0..BATCH as i64)
            .map(|i| a + i * step)
            .filter(|&x| x <= limit)
            .collect();
        let results: Vec<Result<Vec<Choice>, Conflict>> = batch
            .par_iter()
            .map(|&arrival| try_arrival(p, members, earliest, arrival, prep, lines))
            .collect();
        for r in results {
            match r {
                Ok(c) => return Ok(c),
                Err(c) => last_conflict = Some(c),
            }
        }
        a += BATCH as i64 * step;
    }
    let r = members[0];
    let detail = match last_conflict {
        Some(c) => format!(
            "; the last candidate collides: arm {} task {} with arm {} at t = {:.3} s",
            p.arms[c.arm].name,
            c.task + 1,
            p.arms[c.other].name,
            c.at
        ),
        None => String::new(),
    };
    let until = limit as f64 * dt;
    let why = if deadline.is_some_and(|d| d <= reach.min(p.max_ticks)) {
        format!("no collision-free timing arrives by the deadline {until:.3} s{detail}")
    } else if p.max_ticks <= reach {
        format!(
            "no collision-free timing arrives before {until:.3} s, the end of the longest run allowed ({} ticks){detail}",
            p.max_ticks
        )
    } else {
        format!("no collision-free timing arrives before {until:.3} s{detail}")
    };
    Err(ScheduleError::at(r, "", why))
}

/// The last collision of a unit's candidate timing, for the refusal's words.
#[derive(Debug, Clone, Copy)]
struct Conflict {
    arm: usize,
    task: usize,
    other: usize,
    at: f64,
}

/// The first timing of every member arriving at `arrival` that clears every other arm,
/// each member trying its minimal duration first, then stretched into its slack.
fn try_arrival(
    p: &Problem,
    members: &[TaskRef],
    earliest: &[i64],
    arrival: i64,
    prep: &[Vec<Prepared>],
    lines: &[Timeline],
) -> Result<Vec<Choice>, Conflict> {
    let dt = p.dt;
    let mut local: Vec<Timeline> = lines.to_vec();
    let mut choice = Vec::with_capacity(members.len());
    for (r, &s0) in members.iter().zip(earliest) {
        let pr = &prep[r.arm][r.task];
        let slack = arrival - s0 - pr.min_ticks;
        if slack < 0 {
            return Err(Conflict {
                arm: r.arm,
                task: r.task,
                other: r.arm,
                at: arrival as f64 * dt,
            });
        }
        let mut durations: Vec<i64> = if pr.fixed {
            vec![pr.min_ticks]
        } else {
            STRETCHES
                .iter()
                .map(|f| pr.min_ticks + (f * slack as f64).round() as i64)
                .collect()
        };
        durations.dedup();
        let mut found = None;
        let mut conflict = None;
        for d in durations {
            let start = arrival - d;
            let mut tl = local[r.arm].clone();
            tl.push(Motion {
                start: start as f64 * dt,
                t_f: d as f64 * dt,
                path: pr.path.clone(),
                warp: None,
            });
            match clear(p, r.arm, &tl, &local, start as f64 * dt) {
                Ok(()) => {
                    found = Some((start, tl));
                    break;
                }
                Err(Encounter { other, at }) => {
                    conflict = Some(Conflict {
                        arm: r.arm,
                        task: r.task,
                        other,
                        at,
                    })
                }
            }
        }
        match found {
            Some((start, tl)) => {
                local[r.arm] = tl;
                choice.push(Choice { start, arrival });
            }
            None => {
                return Err(conflict.unwrap_or(Conflict {
                    arm: r.arm,
                    task: r.task,
                    other: r.arm,
                    at: arrival as f64 * dt,
                }));
            }
        }
    }
    Ok(choice)
}

/// Where a timeline could not be certified against another arm's.
#[derive(Debug, Clone, Copy)]
pub(super) struct Encounter {
    /// The other arm.
    pub(super) other: usize,
    /// The first uncertified instant \[s\].
    pub(super) at: f64,
}

/// Checks arm `a`'s timeline against every other arm from `from` on.
pub(super) fn clear(
    p: &Problem,
    a: usize,
    tl: &Timeline,
    lines: &[Timeline],
    from: f64,
) -> Result<(), Encounter> {
    let arm_a = &p.arms[a];
    for (b, other) in lines.iter().enumerate() {
        if b == a || !within_reach(p, a, b) {
            continue;
        }
        let arm_b = &p.arms[b];
        let res = check::pair(&arm_a.arm, tl, &arm_b.arm, other, p.margin, from, true);
        if let Some(t) = res.conflict {
            return Err(Encounter { other: b, at: t });
        }
    }
    Ok(())
}

/// Whether arms `a` and `b` can come within the margin of each other at all.
pub(super) fn within_reach(p: &Problem, a: usize, b: usize) -> bool {
    let (arm_a, arm_b) = (&p.arms[a].arm, &p.arms[b].arm);
    let apart = (arm_a.base() - arm_b.base()).norm();
    let reach = arm_a.reach() + arm_b.reach() + max_radius(arm_a) + max_radius(arm_b);
    apart <= reach + OUTER_REACH * p.margin
}

/// [`within_reach`] counts the margin this many times (the optimiser's outer zones reach
/// further than the margin).
const OUTER_REACH: f64 = 2.0;

fn max_radius(arm: &kairos_model::Arm) -> f64 {
    arm.links().iter().fold(0.0, |m, l| m.max(l.radius))
}
