//! The certification of a re-timed plan: new paths against the obstacles, warped motions'
//! torque, and every pair of arms by the timed clearance check from now on.

use super::plan::Plan;
use super::warp::warp_torque;
use super::{Cause, Outcome};
use crate::assign::path_obstacles;
use crate::check;
use crate::problem::Problem;
use crate::timeline::Timeline;
use kairos_control::Retime;

/// Why a trial timing failed its certification, and what may still make it pass.
pub(super) struct Failure {
    pub(super) reason: String,
    pub(super) retry: Retry,
    /// The task that failed, where one did (else the disturbance's own is named).
    pub(super) task: Option<(usize, usize)>,
}

/// What may still make a failed trial timing pass.
pub(super) enum Retry {
    /// A later timing (the disturbance's effect delayed further).
    Later,
    /// Nothing: a new path's, a warp's torque (a later arrival would only ask a stronger
    /// slow-down), an arm that stands there for good.
    Never,
}

/// `None` if the trial plan passes; else why, and what may still help.
pub(super) fn certify(
    problem: &Problem,
    trial: &Plan,
    now: f64,
    out: &Outcome,
    cause: &Cause,
) -> Option<Failure> {
    new_paths(problem, out)
        .or_else(|| warps(problem, trial, now, out))
        .or_else(|| open_stop(problem, trial))
        .or_else(|| clearance(problem, trial, now, cause))
}

/// The new paths of restarted tasks against the obstacles.
fn new_paths(problem: &Problem, out: &Outcome) -> Option<Failure> {
    for (a, k, path) in &out.paths {
        if let Err(hit) = path_obstacles(problem, *a, path) {
            return Some(Failure {
                reason: format!(
                    "task {}'s new path passes {:.4} m from obstacle {} (margin {} m)",
                    k + 1,
                    hit.distance,
                    hit.obstacle,
                    problem.margin
                ),
                retry: Retry::Never,
                task: Some((*a, *k)),
            });
        }
    }
    None
}

/// Every warped motion's torque along its path.
fn warps(problem: &Problem, trial: &Plan, now: f64, out: &Outcome) -> Option<Failure> {
    for (arm, change) in &out.changes {
        if let Retime::Warp { task, .. } = change
            && let Some(why) = warp_torque(problem, trial, *arm, *task, now)
        {
            return Some(Failure {
                reason: why,
                retry: Retry::Never,
                task: Some((*arm, *task)),
            });
        }
    }
    None
}

/// A motion on an open stop has no arrival: only as standing can it be certified.
fn open_stop(problem: &Problem, trial: &Plan) -> Option<Failure> {
    let i = (0..trial.arms.len()).find(|&i| {
        trial.stands(i).is_none() && trial.arms[i].iter().any(|p| !p.timing.arrival.is_finite())
    })?;
    Some(Failure {
        reason: format!(
            "arm {:?} stands on an open stop with no posture to certify it at",
            problem.arms[i].name
        ),
        retry: Retry::Never,
        task: None,
    })
}

/// Every pair of arms by the timed clearance check from `now` on, an arm held for a time
/// not known standing where it stopped.
fn clearance(problem: &Problem, trial: &Plan, now: f64, cause: &Cause) -> Option<Failure> {
    let paused = match cause {
        Cause::Pause { arm, .. } => Some(*arm),
        _ => None,
    };
    let lines: Vec<Timeline> = (0..trial.arms.len())
        .map(|i| {
            trial
                .stands(i)
                .map_or_else(|| trial.timeline(i), Timeline::new)
        })
        .collect();
    for i in 0..lines.len() {
        for j in i + 1..lines.len() {
            // the paused arm's rest is certified at its resume, on its new path
            if paused.is_some_and(|p| (p == i || p == j) && trial.stands(p).is_none()) {
                continue;
            }
            let r = check::pair(
                &problem.arms[i].arm,
                &lines[i],
                &problem.arms[j].arm,
                &lines[j],
                problem.margin,
                now,
                true,
            );
            if let Some(at) = r.conflict {
                let held = trial.stands(i).is_some() || trial.stands(j).is_some();
                return Some(Failure {
                    reason: format!(
                        "arms {:?} and {:?} cannot be certified {} m apart at {at:.3} s{}",
                        problem.arms[i].name,
                        problem.arms[j].name,
                        problem.margin,
                        if held {
                            " (with the held arm standing where it stopped)"
                        } else {
                            ""
                        }
                    ),
                    // later does not help against an arm that stands there for good
                    retry: if held { Retry::Never } else { Retry::Later },
                    task: None,
                });
            }
        }
    }
    None
}
