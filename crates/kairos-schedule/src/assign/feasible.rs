//! Step 4b — feasibility: what no timing can repair. Start postures against obstacles and
//! each other; each task alone (its path, singularities, torque-limited and rate-capped
//! minimal duration, obstacles along the path); the final postures every arm holds for
//! ever; deadlines before the earliest possible arrival.

use super::{Placement, Prepared, all_tasks, physical, ticks};
use crate::Path;
use crate::problem::{Problem, ScheduleError, TaskRef};
use crate::retime::min_duration;
use kairos_geometry::{ArmShape, arm_arm, arm_obstacle};
use rayon::prelude::*;
use std::sync::Arc;

/// Motions whose manipulability falls below this fraction of reach² are refused: close to
/// a singularity the sampled execution leaves the planned path (measured on the random
/// suite: at 0.013 reach² the joint torque overshot its limit 2.3×, at 0.018 1.4×, at
/// 0.024 1.05×; above 0.03 reach² within 1.5 %).
pub const SINGULARITY_FRACTION: f64 = 0.01;
/// Share of each torque limit kept in reserve when planning: the plan's torques are exact
/// on the continuous-coupling path, but the sampled execution drifts from it by O(dt/t_f)
/// in the null space, which shifts `M`, `g` and `J̄` (measured on the random suite: up to
/// 9 % above the planned torque).
pub const TORQUE_RESERVE: f64 = 0.1;

/// Where a path comes closer to an obstacle than the margin allows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ObstacleHit {
    /// Obstacle index.
    pub(crate) obstacle: usize,
    /// Where along the path, `u ∈ [0, 1]`.
    pub(crate) u: f64,
    /// Sampled clearance there \[m\].
    pub(crate) distance: f64,
}

/// The start postures keep the margin to the obstacles and to each other, and no goal lies
/// inside an obstacle.
pub(super) fn check_start(p: &Problem) -> Result<(), ScheduleError> {
    let shapes: Vec<ArmShape> = p
        .arms
        .iter()
        .map(|a| ArmShape::new(&a.arm, &a.q0))
        .collect();
    for (i, s) in shapes.iter().enumerate() {
        for (o, obs) in p.obstacles.iter().enumerate() {
            let c = arm_obstacle(s, obs);
            if c.distance < p.margin {
                return Err(ScheduleError {
                    field: format!("arms[{i}].q0"),
                    reason: format!(
                        "the start posture of arm {} is {:.4} m from obstacle {o} (link {}), closer than the margin {} m",
                        p.arms[i].name,
                        c.distance,
                        c.link + 1,
                        p.margin
                    ),
                });
            }
        }
        for (j, t) in shapes.iter().enumerate().skip(i + 1) {
            let c = arm_arm(s, t);
            if c.distance < p.margin {
                let what = if c.distance < 0.0 {
                    "overlap"
                } else {
                    "are closer than the margin"
                };
                return Err(ScheduleError {
                    field: format!("arms[{j}].q0"),
                    reason: format!(
                        "the start postures of arms {} and {} {what}: clearance {:.4} m between link {} and link {} (margin {} m)",
                        p.arms[i].name,
                        p.arms[j].name,
                        c.distance,
                        c.link + 1,
                        c.other + 1,
                        p.margin
                    ),
                });
            }
        }
        for (k, task) in p.arms[i].tasks.iter().enumerate() {
            for (o, obs) in p.obstacles.iter().enumerate() {
                if obs.point_distance(task.goal) < 0.0 {
                    return Err(ScheduleError::at(
                        TaskRef { arm: i, task: k },
                        "goal",
                        format!("the goal lies inside obstacle {o}"),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Every task alone: its path from the previous goal, checked for singularities, torque and
/// obstacles, with its minimal duration.
pub(super) fn prepare(p: &Problem) -> Result<Vec<Vec<Prepared>>, ScheduleError> {
    p.arms
        .par_iter()
        .enumerate()
        .map(|(a, arm)| {
            let mut q = arm.q0;
            let mut out = Vec::with_capacity(arm.tasks.len());
            for (k, task) in arm.tasks.iter().enumerate() {
                let r = TaskRef { arm: a, task: k };
                let path = Path::compute(&arm.arm, &arm.controller, &arm.subtask, &q, task.goal)
                    .map_err(|e| ScheduleError::at(r, "goal", format!("the motion cannot be computed: {e}")))?;
                let w_min = SINGULARITY_FRACTION * arm.arm.reach() * arm.arm.reach();
                if path.min_manipulability() < w_min {
                    return Err(ScheduleError::at(
                        r,
                        "goal",
                        format!(
                            "the motion to this goal passes close to a kinematic singularity (manipulability {:.4} m^2 < {:.4} m^2 = {SINGULARITY_FRACTION} reach^2): near it the torques blow up and a sampled controller leaves the planned path; choose another goal or start posture, or the manipulability subtask",
                            path.min_manipulability(),
                            w_min
                        ),
                    ));
                }
                physical::check(p, a, &path).map_err(|f| f.error(p, r, false))?;
                physical::check_shape(p, r, &q, &path)?;
                let torque_min = match &arm.tau_max {
                    Some(lim) => min_duration(&path, &(lim * (1.0 - TORQUE_RESERVE))).map_err(|e| {
                        ScheduleError::at(
                            r,
                            "goal",
                            format!(
                                "infeasible: gravity alone needs {:.3} N m at joint {} (u = {:.3} along the path), above {:.0} % of its limit tau_max = {} N m",
                                e.gravity.abs(),
                                e.joint,
                                e.u,
                                100.0 * (1.0 - TORQUE_RESERVE),
                                e.limit / (1.0 - TORQUE_RESERVE)
                            ),
                        )
                    })?,
                    None => 0.0,
                };
                let mut min_ticks = ticks(torque_min.max(cap_limited(&arm.controller)), p.dt).max(1);
                if min_ticks > p.max_ticks {
                    return Err(ScheduleError::at(
                        r,
                        "goal",
                        format!(
                            "this motion needs t_f >= {:.6e} s (its torque limits and the rate cap), {} ticks of dt = {} s, longer than the longest run allowed ({} ticks)",
                            min_ticks as f64 * p.dt,
                            min_ticks,
                            p.dt,
                            p.max_ticks
                        ),
                    ));
                }
                let fixed = task.t_f.is_some();
                if let Some(t_f) = task.t_f {
                    let fixed_ticks = (t_f / p.dt).round() as i64;
                    if fixed_ticks < min_ticks {
                        let why = if torque_min >= cap_limited(&arm.controller) {
                            "the torque-limited minimum"
                        } else {
                            "the shortest motion the rate cap a_max allows (it must not engage before 90 % of the motion)"
                        };
                        return Err(ScheduleError::at(
                            r,
                            "t_f",
                            format!(
                                "t_f = {t_f} s is below {why}, {:.4} s",
                                min_ticks as f64 * p.dt
                            ),
                        ));
                    }
                    min_ticks = fixed_ticks;
                }
                if !p.continuous {
                    physical::check_sampled(p, r, &q, &path, min_ticks, fixed)?;
                }
                let obstacle_clearance = path_obstacles(p, a, &path).map_err(|ObstacleHit { obstacle: o, u, distance: d }| {
                    ScheduleError::at(
                        r,
                        "goal",
                        format!(
                            "the path to this goal passes obstacle {o} at u = {u:.3} (clearance {d:.4} m, margin {} m); its geometry does not depend on timing, so no schedule avoids it",
                            p.margin
                        ),
                    )
                })?;
                q = path.end();
                out.push(Prepared {
                    path: Arc::new(path),
                    min_ticks,
                    fixed,
                    torque_min,
                    obstacle_clearance,
                });
            }
            Ok(out)
        })
        .collect()
}

/// The shortest duration for which the rate cap `a_max` engages only after
/// [`CAP_FROM`] of the motion: `a(u) t_f` depends on `u` only, so `t_f ≥ a₁(CAP_FROM) / a_max`
/// with `a₁` the rate at unit duration. Shorter motions would reach the cap early, arrive
/// less precisely and leave the planned path (their capped end is not a retiming).
pub fn cap_limited(c: &kairos_control::TbgController) -> f64 {
    match kairos_control::Tbg::new(c.beta, 1.0)
        .and_then(|g| kairos_control::TimeScale::new(g, c.p, f64::MAX))
    {
        Ok(scale) => scale.eval(CAP_FROM).a / c.a_max,
        Err(_) => 0.0,
    }
}

/// Fraction of a motion before which the rate cap must not engage (see [`cap_limited`]).
pub const CAP_FROM: f64 = 0.9;

/// Certified clearance of a path to every obstacle: sampled clearance minus the largest
/// link-point travel between samples (half a sample either side).
pub(crate) fn path_obstacles(p: &Problem, a: usize, path: &Path) -> Result<f64, ObstacleHit> {
    let arm = &p.arms[a].arm;
    let travel = 0.5 * path.point_speed() / path.intervals() as f64;
    let mut best = f64::INFINITY;
    if p.obstacles.is_empty() {
        return Ok(best);
    }
    // every sample's capsules once, not once per obstacle
    let shapes: Vec<(f64, ArmShape)> = path
        .samples()
        .map(|(u, q, ..)| (u, ArmShape::new(arm, q)))
        .collect();
    for (o, obs) in p.obstacles.iter().enumerate() {
        let (centre, radius) = obs.bounding_circle();
        for &(u, ref shape) in &shapes {
            // A lower bound of the clearance from the obstacle's bounding disc: a sample that
            // can be neither the closest so far (with a 1e-9 m allowance for the exact
            // query's rounding) nor a hit needs no exact query, and the result is the same.
            let bound = shape.point_clearance(centre) - radius;
            if bound > best + 1e-9 && bound - travel >= p.margin {
                continue;
            }
            let d = arm_obstacle(shape, obs).distance;
            best = best.min(d);
            if d - travel < p.margin {
                return Err(ObstacleHit {
                    obstacle: o,
                    u,
                    distance: d,
                });
            }
        }
    }
    Ok(best)
}

/// Every arm holds its last posture for ever: two final postures closer than the margin
/// make the cell infeasible whatever the timing.
pub(super) fn check_final_poses(p: &Problem, prep: &[Vec<Prepared>]) -> Result<(), ScheduleError> {
    let finals: Vec<ArmShape> = p
        .arms
        .iter()
        .zip(prep)
        .map(|(a, pr)| ArmShape::new(&a.arm, &pr.last().map_or(a.q0, |x| x.path.end())))
        .collect();
    for i in 0..finals.len() {
        for j in i + 1..finals.len() {
            let c = arm_arm(&finals[i], &finals[j]);
            if c.distance < p.margin {
                let (ti, tj) = (p.arms[i].tasks.len(), p.arms[j].tasks.len());
                let r = if tj > 0 {
                    TaskRef {
                        arm: j,
                        task: tj - 1,
                    }
                } else {
                    TaskRef {
                        arm: i,
                        task: ti.saturating_sub(1),
                    }
                };
                return Err(ScheduleError::at(
                    r,
                    "goal",
                    format!(
                        "infeasible: the final postures of arms {} and {} are {:.4} m apart (link {} and link {}), closer than the margin {} m; both hold them for ever, so no timing separates them",
                        p.arms[i].name,
                        p.arms[j].name,
                        c.distance,
                        c.link + 1,
                        c.other + 1,
                        p.margin
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Every deadline lies at or after the task's earliest possible arrival `lower`
/// (collisions ignored).
pub(super) fn check_deadlines(problem: &Problem, lower: &Placement) -> Result<(), ScheduleError> {
    let dt = problem.dt;
    for (r, t) in all_tasks(problem) {
        if let Some(d) = t.deadline {
            let a = lower[&r].arrival as f64 * dt;
            if a > d + 1e-9 {
                return Err(ScheduleError::at(
                    r,
                    "deadline",
                    format!(
                        "deadline {d} s is before the earliest possible arrival {a:.3} s (torque-limited minimal durations, holds, sync and after, ignoring collisions)"
                    ),
                ));
            }
        }
    }
    Ok(())
}
