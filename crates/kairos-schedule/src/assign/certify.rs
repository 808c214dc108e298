//! Step 4d — certification: the search plans on the continuous-coupling paths; here the
//! execution of every arm is simulated exactly as `kairos run` will do it, and the units
//! are re-planned on the executed paths until the execution itself keeps the margin and
//! the torque limits.

use super::feasible::{ObstacleHit, TORQUE_RESERVE, path_obstacles};
use super::search::{Encounter, clear, greedy};
use super::{Placement, Prepared, physical, ticks, timelines};
use crate::Path;
use crate::problem::{Problem, ScheduleError, TaskRef};
use crate::retime::min_duration;
use crate::rollout::Rollout;
use kairos_control::{ArmController, ControlError, Controller, TimedTask};
use kairos_plant::PlantError;
use rayon::prelude::*;
use std::sync::Arc;

/// Re-planning rounds on executed paths before giving up.
const MAX_ATTEMPTS: usize = 4;

/// Why the simulated execution of an arm stopped.
#[derive(Debug, thiserror::Error)]
pub(super) enum ExecutionError {
    /// The controller refused the placed timing.
    #[error("arm {arm}: the timed tasks were refused")]
    Refused {
        arm: String,
        #[source]
        source: ControlError,
    },
    /// The controller could not produce a torque.
    #[error("arm {arm}: the execution fails: {source}")]
    Control {
        arm: String,
        #[source]
        source: ControlError,
    },
    /// The simulation diverged.
    #[error("arm {arm}: the execution fails: {source}")]
    Plant {
        arm: String,
        #[source]
        source: PlantError,
    },
}

/// What the executed paths break.
#[derive(Debug, thiserror::Error)]
pub(super) enum Uncertified {
    /// A joint torque above its limit.
    #[error("arm {arm} task {task}: the executed torque reaches {percent:.1} % of its limit")]
    Torque {
        arm: String,
        /// From 1.
        task: usize,
        percent: f64,
    },
    /// Within the margin of an obstacle.
    #[error(
        "arm {arm} task {task}: the executed path comes {distance:.4} m from obstacle {obstacle} at u = {u:.3}"
    )]
    Obstacle {
        arm: String,
        /// From 1.
        task: usize,
        obstacle: usize,
        u: f64,
        distance: f64,
    },
    /// Two arms within the margin.
    #[error("arms {arm} and {other} come closer than the margin at t = {at:.3} s")]
    Arms { arm: String, other: String, at: f64 },
    /// An arm folds through itself or leaves its joint limits.
    #[error("{}: {}", .error.field, .error.reason)]
    Path { error: ScheduleError },
}

/// Places the units and re-plans them on their executed paths until the execution is
/// certified; `prepared` ends with the executed paths of the certified placement.
pub(super) fn certify(
    problem: &Problem,
    units: &[Vec<TaskRef>],
    prepared: &mut [Vec<Prepared>],
) -> Result<Placement, ScheduleError> {
    let dt = problem.dt;
    let mut placed = greedy(problem, units, prepared, true)?;
    let mut attempt = 1;
    loop {
        let executed = execute(problem, &placed)
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|why| ScheduleError {
                field: "arms".into(),
                reason: format!("the schedule cannot be executed: {why}"),
            })?;
        let verdict = verify(problem, &executed, &placed);
        let Err(why) = verdict else {
            for (a, paths) in executed.into_iter().enumerate() {
                for (k, path) in paths.into_iter().enumerate() {
                    prepared[a][k].path = Arc::new(path);
                }
            }
            return Ok(placed);
        };
        if attempt >= MAX_ATTEMPTS {
            return Err(ScheduleError {
                field: "arms".into(),
                reason: format!(
                    "no schedule could be certified against the sampled execution after {MAX_ATTEMPTS} attempts: {why}"
                ),
            });
        }
        for (a, paths) in executed.into_iter().enumerate() {
            for (k, path) in paths.into_iter().enumerate() {
                let pr = &mut prepared[a][k];
                if let Some(lim) = &problem.arms[a].tau_max
                    && let Ok(t) = min_duration(&path, &(lim * (1.0 - TORQUE_RESERVE)))
                {
                    let need = ticks(t, dt);
                    if pr.fixed && need > pr.min_ticks {
                        return Err(ScheduleError::at(
                            TaskRef { arm: a, task: k },
                            "t_f",
                            format!(
                                "t_f = {:.4} s is below the torque-limited minimum {:.4} s of the executed motion",
                                pr.min_ticks as f64 * dt,
                                need as f64 * dt
                            ),
                        ));
                    }
                    pr.min_ticks = pr.min_ticks.max(need);
                }
                pr.path = Arc::new(path);
            }
        }
        placed = greedy(problem, units, prepared, true)?;
        attempt += 1;
    }
}

/// Simulates every arm's whole timed task list on the exact model in the run's coupling,
/// as `kairos run` executes it, and cuts the result into one executed path per task.
pub(super) fn execute(p: &Problem, placed: &Placement) -> Vec<Result<Vec<Path>, ExecutionError>> {
    p.arms
        .par_iter()
        .enumerate()
        .map(|(a, arm)| {
            // The same timing `kairos run` derives from the schedule: each start no earlier
            // than the previous arrival (one rounding step can separate `s·dt + (e−s)·dt`
            // from `e·dt`).
            let mut free_at = 0.0_f64;
            let timed: Vec<TimedTask> = (0..arm.tasks.len())
                .map(|k| {
                    let c = placed[&TaskRef { arm: a, task: k }];
                    let t = TimedTask {
                        goal: arm.tasks[k].goal,
                        start: (c.start as f64 * p.dt).max(free_at),
                        t_f: c.ticks() as f64 * p.dt,
                    };
                    free_at = t.arrival();
                    t
                })
                .collect();
            let ticks: Vec<(i64, i64)> = (0..arm.tasks.len())
                .map(|k| {
                    let c = placed[&TaskRef { arm: a, task: k }];
                    (c.start, c.arrival)
                })
                .collect();
            // Everything the execution reads, every number exactly (`Debug`): in a sweep,
            // variants that share the arm's problem and timing share its execution.
            let key = crate::path::cache::on().then(|| {
                format!(
                    "{:?}|{:?}|{:?}|{:?}|{timed:?}|{ticks:?}|{:?}|{}",
                    arm.arm, arm.controller, arm.subtask, arm.q0, p.dt, p.continuous
                )
            });
            if let Some(kept) = key.as_deref().and_then(crate::path::cache::execution) {
                return Ok(kept);
            }
            let ctrl = ArmController::new(
                arm.arm.clone(),
                Controller::Tbg(arm.controller),
                arm.subtask.clone(),
                &arm.q0,
                &timed,
            )
            .map_err(|source| ExecutionError::Refused {
                arm: arm.name.clone(),
                source,
            })?;
            let end = timed
                .last()
                .map_or(0, |t| ((t.start + t.t_f) / p.dt).round() as i64);
            let mut rollout = Rollout::new(&ctrl, arm.q0, p.dt, p.continuous);
            let mut states = Vec::with_capacity(end as usize + 1);
            let mut torques = Vec::with_capacity(end as usize + 1);
            // One step past the end, as the run takes it: its failure fails the execution.
            for _ in 0..=end {
                let (s, tau) = rollout.sample().map_err(|source| ExecutionError::Control {
                    arm: arm.name.clone(),
                    source,
                })?;
                states.push(s);
                torques.push(tau);
                rollout.step(tau).map_err(|source| ExecutionError::Plant {
                    arm: arm.name.clone(),
                    source,
                })?;
            }
            let paths: Vec<Path> = (0..arm.tasks.len())
                .map(|k| {
                    let c = placed[&TaskRef { arm: a, task: k }];
                    let (s, e) = (
                        c.start as usize,
                        (c.arrival as usize).min(states.len().saturating_sub(1)),
                    );
                    let t_f = (e.saturating_sub(s)) as f64 * p.dt;
                    Path::from_execution(
                        &arm.arm,
                        &states[s.min(e)..=e],
                        &torques[s.min(e)..=e],
                        t_f.max(p.dt),
                    )
                })
                .collect();
            if let Some(key) = key {
                crate::path::cache::keep_execution(key, &paths);
            }
            Ok(paths)
        })
        .collect()
}

/// Whether the executed paths keep every torque limit and, certified between samples,
/// the margin to every other body.
pub(super) fn verify(
    p: &Problem,
    executed: &[Vec<Path>],
    placed: &Placement,
) -> Result<(), Uncertified> {
    let dt = p.dt;
    for (a, arm) in p.arms.iter().enumerate() {
        for (k, path) in executed[a].iter().enumerate() {
            let t_f = placed[&TaskRef { arm: a, task: k }].ticks() as f64 * dt;
            if let Some(lim) = &arm.tau_max {
                let ratio = crate::torque_ratio(path, lim, t_f);
                if ratio > 1.0 {
                    return Err(Uncertified::Torque {
                        arm: arm.name.clone(),
                        task: k + 1,
                        percent: 100.0 * ratio,
                    });
                }
            }
            if let Err(fault) = physical::check(p, a, path) {
                return Err(Uncertified::Path {
                    error: fault.error(p, TaskRef { arm: a, task: k }, true),
                });
            }
            if let Err(ObstacleHit {
                obstacle,
                u,
                distance,
            }) = path_obstacles(p, a, path)
            {
                return Err(Uncertified::Obstacle {
                    arm: arm.name.clone(),
                    task: k + 1,
                    obstacle,
                    u,
                    distance,
                });
            }
        }
    }
    let lines = timelines(p, placed, |a, k| Arc::new(executed[a][k].clone()));
    for a in 0..lines.len() {
        if let Err(Encounter { other, at }) = clear(p, a, &lines[a], &lines, 0.0) {
            return Err(Uncertified::Arms {
                arm: p.arms[a].name.clone(),
                other: p.arms[other].name.clone(),
                at,
            });
        }
    }
    Ok(())
}
