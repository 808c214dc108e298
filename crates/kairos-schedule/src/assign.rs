//! Step 4 — assigning `(start, t_f)` to every task: prioritised list scheduling.
//!
//! Tasks are grouped into units (a sync group, or a single task) and scheduled one unit at
//! a time, always the ready unit with the earliest possible arrival (its arm's previous
//! task and its `after` tasks placed). For a unit the arrival `a` rises from that lower
//! bound in steps of ~50 ms; at each `a` every member may wait (start late at its minimal
//! duration) or slow down (start earlier, longer `t_f`), and the first combination whose
//! timed paths keep the margin against every other arm's timeline — including the
//! indefinite hold after an arm's last placed motion — is taken. Candidates are checked in
//! parallel (rayon).
//!
//! Why it is safe: when a motion is placed it is checked against every other arm from its
//! start to for ever, the others holding their last placed posture. Of two arms at any
//! instant, the one whose motion (or hold) covering that instant was placed later checked
//! it against the other's motion (or hold) covering it, which later placements cannot
//! change.

use crate::Path;
use crate::check;
use crate::problem::{Problem, Schedule, ScheduleError, ScheduledTask, TaskRef};
use crate::retime::min_duration;
use crate::timeline::{Motion, Timeline};
use kairos_control::{ArmController, Controller, TimedTask};
use kairos_geometry::{ArmShape, arm_arm, arm_obstacle};
use kairos_model::JointState;
use kairos_plant::{ExactPlant, Held, Plant};
use rayon::prelude::*;
use std::collections::BTreeMap;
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
/// Arrival candidates are spaced by this much [s] (rounded to ticks).
const ARRIVAL_STEP: f64 = 0.05;
/// Duration stretches tried at one arrival, as fractions of the slack.
const STRETCHES: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
/// Candidates checked per parallel batch.
const BATCH: usize = 16;
/// How far past the collision-free lower bound a unit's arrival is searched at most [s].
const SEARCH_HORIZON: f64 = 120.0;
/// The first search window past a unit's bound [s]; widened ×4 while every ready unit fails.
const FIRST_WINDOW: f64 = 2.0;

struct Prepared {
    path: Arc<Path>,
    /// Minimal duration in ticks (the fixed one if given).
    min_ticks: i64,
    /// Whether the duration is fixed.
    fixed: bool,
    torque_min: f64,
    obstacle_clearance: f64,
}

fn ticks(x: f64, dt: f64) -> i64 {
    (x / dt - 1e-9).ceil() as i64
}

/// Schedules every task of the problem.
pub fn schedule(problem: &Problem) -> Result<Schedule, ScheduleError> {
    let dt = problem.dt;
    check_start(problem)?;
    let units = units(problem)?;
    let prepared = prepare(problem)?;
    check_final_poses(problem, &prepared)?;
    let lower = greedy(problem, &units, &prepared, false)?;
    let lower_bound = makespan(&lower, dt);
    for (r, t) in all_tasks(problem) {
        if let Some(d) = t.deadline {
            let a = lower[&r].1 as f64 * dt;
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
    // Plan on the continuous-coupling paths, then simulate the sampled execution of every
    // arm exactly as `kairos run` will, and re-plan on the executed paths until the
    // execution itself keeps the margin and the torque limits.
    let mut prepared = prepared;
    let mut placed = greedy(problem, &units, &prepared, true)?;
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
            break;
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
        placed = greedy(problem, &units, &prepared, true)?;
        attempt += 1;
    }
    let mut sequential = 0.0;
    for (a, arm) in problem.arms.iter().enumerate() {
        for (k, t) in arm.tasks.iter().enumerate() {
            sequential += prepared[a][k].min_ticks as f64 * dt;
            if k + 1 < arm.tasks.len() {
                sequential += t.hold;
            }
        }
    }
    let timelines = timelines(problem, &placed, |a, k| prepared[a][k].path.clone());
    let mut tasks: Vec<Vec<ScheduledTask>> = problem
        .arms
        .iter()
        .enumerate()
        .map(|(a, arm)| {
            (0..arm.tasks.len())
                .map(|k| {
                    let (s, e) = placed[&TaskRef { arm: a, task: k }];
                    let p = &prepared[a][k];
                    ScheduledTask {
                        start: s as f64 * dt,
                        t_f: (e - s) as f64 * dt,
                        arrival: e as f64 * dt,
                        min_t_f: p.torque_min,
                        predicted_clearance: p.obstacle_clearance,
                    }
                })
                .collect()
        })
        .collect();
    let mut overall = f64::INFINITY;
    for t in tasks.iter().flatten() {
        overall = overall.min(t.predicted_clearance);
    }
    for a in 0..problem.arms.len() {
        for b in a + 1..problem.arms.len() {
            let (arm_a, arm_b) = (&problem.arms[a].arm, &problem.arms[b].arm);
            let mut samples = Vec::new();
            let res = check::pair_with(
                arm_a,
                &timelines[a],
                arm_b,
                &timelines[b],
                problem.margin,
                0.0,
                false,
                &mut |t, d| samples.push((t, d)),
            );
            overall = overall.min(res.min_clearance);
            for (t, d) in samples {
                for arm in [a, b] {
                    if let Some(k) = tasks[arm].iter().rposition(|x| x.start <= t) {
                        let c = &mut tasks[arm][k].predicted_clearance;
                        *c = c.min(d);
                    }
                }
            }
        }
    }
    Ok(Schedule {
        timelines,
        tasks,
        makespan: makespan(&placed, dt),
        lower_bound,
        sequential_makespan: sequential,
        predicted_min_clearance: overall,
    })
}

/// Re-planning rounds on executed paths before giving up.
const MAX_ATTEMPTS: usize = 4;

/// Simulates every arm's whole timed task list on the exact model in the run's coupling,
/// as `kairos run` executes it, and cuts the result into one executed path per task.
fn execute(p: &Problem, placed: &BTreeMap<TaskRef, Choice>) -> Vec<Result<Vec<Path>, String>> {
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
                    let (s, e) = placed[&TaskRef { arm: a, task: k }];
                    let t = TimedTask {
                        goal: arm.tasks[k].goal,
                        start: (s as f64 * p.dt).max(free_at),
                        t_f: (e - s) as f64 * p.dt,
                    };
                    free_at = t.arrival();
                    t
                })
                .collect();
            let Ok(ctrl) = ArmController::new(
                arm.arm.clone(),
                Controller::Tbg(arm.controller),
                arm.subtask.clone(),
                &arm.q0,
                &timed,
            ) else {
                return Err(format!("arm {}: the timed tasks were refused", arm.name));
            };
            let end = timed
                .last()
                .map_or(0, |t| ((t.start + t.t_f) / p.dt).round() as i64);
            let mut plant = ExactPlant::new(
                vec![arm.arm.clone()],
                vec![JointState::at_rest(arm.q0)],
                p.dt,
            );
            let mut states = Vec::with_capacity(end as usize + 1);
            let mut torques = Vec::with_capacity(end as usize + 1);
            for tick in 0..=end {
                let s = *plant.state(0);
                let tau = ctrl
                    .command(tick as f64 * p.dt, &s)
                    .map_err(|e| format!("arm {}: the execution fails: {e}", arm.name))?
                    .tau;
                states.push(s);
                torques.push(tau);
                let stepped = if p.continuous {
                    plant.step(&mut crate::Continuous(std::slice::from_ref(&ctrl)))
                } else {
                    plant.step(&mut Held(&[tau]))
                };
                stepped.map_err(|e| format!("arm {}: the execution fails: {e}", arm.name))?;
            }
            Ok((0..arm.tasks.len())
                .map(|k| {
                    let (s, e) = placed[&TaskRef { arm: a, task: k }];
                    let (s, e) = (s as usize, (e as usize).min(states.len().saturating_sub(1)));
                    let t_f = (e.saturating_sub(s)) as f64 * p.dt;
                    Path::from_execution(
                        &arm.arm,
                        &states[s.min(e)..=e],
                        &torques[s.min(e)..=e],
                        t_f.max(p.dt),
                    )
                })
                .collect())
        })
        .collect()
}

/// Whether the executed paths keep every torque limit and, certified between samples,
/// the margin to every other body.
fn verify(
    p: &Problem,
    executed: &[Vec<Path>],
    placed: &BTreeMap<TaskRef, Choice>,
) -> Result<(), String> {
    let dt = p.dt;
    for (a, arm) in p.arms.iter().enumerate() {
        for (k, path) in executed[a].iter().enumerate() {
            let (s, e) = placed[&TaskRef { arm: a, task: k }];
            let t_f = (e - s) as f64 * dt;
            if let Some(lim) = &arm.tau_max {
                let ratio = crate::torque_ratio(path, lim, t_f);
                if ratio > 1.0 {
                    return Err(format!(
                        "arm {} task {}: the executed torque reaches {:.1} % of its limit",
                        arm.name,
                        k + 1,
                        100.0 * ratio
                    ));
                }
            }
            if let Err((o, u, d)) = path_obstacles(p, a, path) {
                return Err(format!(
                    "arm {} task {}: the executed path comes {d:.4} m from obstacle {o} at u = {u:.3}",
                    arm.name,
                    k + 1
                ));
            }
        }
    }
    let lines = timelines(p, placed, |a, k| Arc::new(executed[a][k].clone()));
    for a in 0..lines.len() {
        if let Err((b, t)) = clear(p, a, &lines[a], &lines, 0.0) {
            return Err(format!(
                "arms {} and {} come closer than the margin at t = {t:.3} s",
                p.arms[a].name, p.arms[b].name
            ));
        }
    }
    Ok(())
}

/// Every arm holds its last posture for ever: two final postures closer than the margin
/// make the cell infeasible whatever the timing.
fn check_final_poses(p: &Problem, prep: &[Vec<Prepared>]) -> Result<(), ScheduleError> {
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

fn all_tasks(p: &Problem) -> impl Iterator<Item = (TaskRef, &crate::TaskProblem)> {
    p.arms.iter().enumerate().flat_map(|(a, arm)| {
        arm.tasks
            .iter()
            .enumerate()
            .map(move |(k, t)| (TaskRef { arm: a, task: k }, t))
    })
}

fn makespan(placed: &BTreeMap<TaskRef, (i64, i64)>, dt: f64) -> f64 {
    placed.values().map(|&(_, e)| e).max().unwrap_or(0) as f64 * dt
}

fn check_start(p: &Problem) -> Result<(), ScheduleError> {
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

/// Groups tasks into units (sync groups) and orders them so that every unit comes after
/// what it waits for; a cycle is an error.
fn units(p: &Problem) -> Result<Vec<Vec<TaskRef>>, ScheduleError> {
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

fn prepare(p: &Problem) -> Result<Vec<Vec<Prepared>>, ScheduleError> {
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
                let obstacle_clearance = path_obstacles(p, a, &path).map_err(|(o, u, d)| {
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
fn path_obstacles(p: &Problem, a: usize, path: &Path) -> Result<f64, (usize, f64, f64)> {
    let arm = &p.arms[a].arm;
    let travel = 0.5 * path.point_speed() / path.intervals() as f64;
    let mut best = f64::INFINITY;
    for (o, obs) in p.obstacles.iter().enumerate() {
        for (u, q, ..) in path.samples() {
            let d = arm_obstacle(&ArmShape::new(arm, q), obs).distance;
            best = best.min(d);
            if d - travel < p.margin {
                return Err((o, u, d));
            }
        }
    }
    Ok(best)
}

/// Every arm's timeline for the placed tasks, with `path(arm, task)` as their paths.
fn timelines(
    p: &Problem,
    placed: &BTreeMap<TaskRef, Choice>,
    path: impl Fn(usize, usize) -> Arc<Path>,
) -> Vec<Timeline> {
    p.arms
        .iter()
        .enumerate()
        .map(|(a, arm)| {
            let mut tl = Timeline::new(arm.q0);
            for k in 0..arm.tasks.len() {
                if let Some(&(s, e)) = placed.get(&TaskRef { arm: a, task: k }) {
                    tl.push(Motion {
                        start: s as f64 * p.dt,
                        t_f: (e - s) as f64 * p.dt,
                        path: path(a, k),
                    });
                }
            }
            tl
        })
        .collect()
}

/// One unit member's choice: start and arrival ticks.
type Choice = (i64, i64);

fn greedy(
    p: &Problem,
    units: &[Vec<TaskRef>],
    prep: &[Vec<Prepared>],
    collisions: bool,
) -> Result<BTreeMap<TaskRef, Choice>, ScheduleError> {
    let dt = p.dt;
    let mut placed: BTreeMap<TaskRef, Choice> = BTreeMap::new();
    let mut lines: Vec<Timeline> = p.arms.iter().map(|a| Timeline::new(a.q0)).collect();
    let mut remaining: Vec<usize> = (0..units.len()).collect();
    let step = ((ARRIVAL_STEP / dt).round() as i64).max(1);
    while !remaining.is_empty() {
        // Ready units, their earliest starts and arrival bounds, earliest bound first.
        let mut ready = Vec::new();
        for (pos, &u) in remaining.iter().enumerate() {
            if let Some((bound, earliest)) = readiness(p, &units[u], prep, &placed) {
                ready.push((bound, pos, earliest));
            }
        }
        ready.sort_by_key(|(bound, pos, _)| (*bound, *pos));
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
            for (bound, pos, earliest) in &ready {
                let members = &units[remaining[*pos]];
                if !collisions {
                    let c = members
                        .iter()
                        .map(|r| (bound - prep[r.arm][r.task].min_ticks, *bound))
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
        for (r, &(s, e)) in units[u].iter().zip(&choice) {
            placed.insert(*r, (s, e));
            lines[r.arm].push(Motion {
                start: s as f64 * dt,
                t_f: (e - s) as f64 * dt,
                path: prep[r.arm][r.task].path.clone(),
            });
        }
    }
    Ok(placed)
}

/// Whether a unit can be placed now: its earliest start per member and arrival bound.
fn readiness(
    p: &Problem,
    unit: &[TaskRef],
    prep: &[Vec<Prepared>],
    placed: &BTreeMap<TaskRef, Choice>,
) -> Option<(i64, Vec<i64>)> {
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
            let &(_, e) = placed.get(&prev)?;
            s0 = s0.max(e + ticks(p.arms[r.arm].tasks[r.task - 1].hold, dt));
        }
        for a in &task.after {
            let &(_, e) = placed.get(a)?;
            s0 = s0.max(e);
        }
        bound = bound.max(s0 + prep[r.arm][r.task].min_ticks);
        earliest.push(s0);
    }
    Some((bound, earliest))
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
    let reach = bound + (window / dt) as i64;
    let limit = deadline.map_or(reach, |d| d.min(reach));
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
    let why = if deadline.is_some_and(|d| d <= reach) {
        format!("no collision-free timing arrives by the deadline {until:.3} s{detail}")
    } else {
        format!("no collision-free timing arrives before {until:.3} s{detail}")
    };
    Err(ScheduleError::at(r, "", why))
}

#[derive(Debug, Clone, Copy)]
struct Conflict {
    arm: usize,
    task: usize,
    other: usize,
    at: f64,
}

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
            });
            match clear(p, r.arm, &tl, &local, start as f64 * dt) {
                Ok(()) => {
                    found = Some((start, tl));
                    break;
                }
                Err((other, at)) => {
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
                choice.push((start, arrival));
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

/// Checks arm `a`'s timeline against every other arm from `from` on.
fn clear(
    p: &Problem,
    a: usize,
    tl: &Timeline,
    lines: &[Timeline],
    from: f64,
) -> Result<(), (usize, f64)> {
    let arm_a = &p.arms[a];
    for (b, other) in lines.iter().enumerate() {
        if b == a {
            continue;
        }
        let arm_b = &p.arms[b];
        let apart = (arm_a.arm.base() - arm_b.arm.base()).norm();
        let reach =
            arm_a.arm.reach() + arm_b.arm.reach() + max_radius(&arm_a.arm) + max_radius(&arm_b.arm);
        if apart > reach + p.margin {
            continue;
        }
        let res = check::pair(&arm_a.arm, tl, &arm_b.arm, other, p.margin, from, true);
        if let Some(t) = res.conflict {
            return Err((b, t));
        }
    }
    Ok(())
}

fn max_radius(arm: &kairos_model::Arm) -> f64 {
    arm.links().iter().fold(0.0, |m, l| m.max(l.radius))
}
