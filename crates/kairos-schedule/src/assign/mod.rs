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
//!
//! The step's own steps, one file each: [`units`] (sync groups and their order),
//! [`feasible`] (what no timing can repair: start and final postures, each task's path,
//! torque and obstacles), [`physical`] (self-collision, joint limits, paths whose shape
//! changes with the duration), [`search`] (the list scheduling above) and [`certify`] (the
//! sampled execution simulated, re-planned on until it keeps the margin and the limits).

mod certify;
mod feasible;
mod optimize;
mod physical;
mod search;
mod units;
mod zones;

pub(crate) use feasible::path_obstacles;
pub use feasible::{CAP_FROM, SINGULARITY_FRACTION, TORQUE_RESERVE, cap_limited};
pub use optimize::{DEFAULT_TIME_LIMIT, MAX_OPEN_NODES, OptimizeOptions, OptimizeReport};
pub use physical::{
    PROBE_DURATION, PROBE_SAMPLES, SAMPLED_PROBE_TICKS, SAMPLED_TOLERANCE, SHAPE_TOLERANCE,
};

use crate::Path;
use crate::check;
use crate::problem::{Problem, Schedule, ScheduleError, ScheduledTask, TaskRef};
use crate::timeline::{Motion, Timeline};
use kairos_model::{ScheduleFigures, TaskTiming};
use std::collections::BTreeMap;
use std::sync::Arc;

/// One placed task's timing in ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Choice {
    /// Start tick.
    start: i64,
    /// Arrival tick.
    arrival: i64,
}

impl Choice {
    /// Duration in ticks.
    fn ticks(self) -> i64 {
        self.arrival - self.start
    }
}

/// The tasks placed so far and their timing.
type Placement = BTreeMap<TaskRef, Choice>;

/// A task ready to be placed: its path and its duration bounds.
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

/// How the starts and durations are chosen.
#[derive(Debug, Clone, Default)]
pub enum Method {
    /// Prioritised list scheduling (fast, no bound on how good).
    #[default]
    Greedy,
    /// The greedy's schedule improved by branch and bound over the zones' orders, with a
    /// proven lower bound ([`OptimizeReport`]).
    Optimal(OptimizeOptions),
}

/// Schedules every task of the problem with the greedy.
///
/// # Errors
///
/// As [`schedule_with`]: a [`ScheduleError`] naming the field of the cause.
pub fn schedule(problem: &Problem) -> Result<Schedule, ScheduleError> {
    schedule_with(problem, &Method::Greedy)
}

/// Schedules every task of the problem with `method`.
///
/// # Errors
///
/// A [`ScheduleError`] (the field of the cause and the reason) when no schedule exists:
/// start or final postures too close, a goal's motion that cannot be computed or breaks a
/// limit, conflicting `after`/`sync` constraints, a missed deadline or the longest run
/// allowed exceeded, or no timing certified against the sampled execution.
pub fn schedule_with(problem: &Problem, method: &Method) -> Result<Schedule, ScheduleError> {
    let dt = problem.dt;
    feasible::check_start(problem)?;
    let units = units::units(problem)?;
    let prepared = feasible::prepare(problem)?;
    feasible::check_final_poses(problem, &prepared)?;
    let lower = search::greedy(problem, &units, &prepared, false)?;
    let lower_bound = makespan(&lower, dt);
    feasible::check_deadlines(problem, &lower)?;
    let mut prepared = prepared;
    let placed = certify::certify(problem, &units, &mut prepared)?;
    match method {
        Method::Greedy => Ok(assemble(problem, &prepared, &placed, lower_bound, None)),
        Method::Optimal(options) => {
            let (best, report) =
                optimize::optimize(problem, &prepared, placed, lower_bound, options);
            if let Some(paths) = best.paths {
                for (a, paths) in paths.into_iter().enumerate() {
                    for (k, path) in paths.into_iter().enumerate() {
                        prepared[a][k].path = Arc::new(path);
                    }
                }
            }
            Ok(assemble(
                problem,
                &prepared,
                &best.placed,
                lower_bound,
                Some(report),
            ))
        }
    }
}

/// The schedule of the certified placement, with its references and its predicted
/// clearances.
fn assemble(
    problem: &Problem,
    prepared: &[Vec<Prepared>],
    placed: &Placement,
    lower_bound: f64,
    optimize: Option<OptimizeReport>,
) -> Schedule {
    let dt = problem.dt;
    let mut sequential = 0.0;
    for (a, arm) in problem.arms.iter().enumerate() {
        for (k, t) in arm.tasks.iter().enumerate() {
            sequential += prepared[a][k].min_ticks as f64 * dt;
            if k + 1 < arm.tasks.len() {
                sequential += t.hold;
            }
        }
    }
    let timelines = timelines(problem, placed, |a, k| prepared[a][k].path.clone());
    let mut tasks: Vec<Vec<ScheduledTask>> = problem
        .arms
        .iter()
        .enumerate()
        .map(|(a, arm)| {
            (0..arm.tasks.len())
                .map(|k| {
                    let c = placed[&TaskRef { arm: a, task: k }];
                    let p = &prepared[a][k];
                    ScheduledTask {
                        timing: TaskTiming {
                            start: c.start as f64 * dt,
                            t_f: c.ticks() as f64 * dt,
                            arrival: c.arrival as f64 * dt,
                        },
                        min_t_f: p.torque_min,
                        shortest: p.min_ticks as f64 * dt,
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
                    if let Some(k) = tasks[arm].iter().rposition(|x| x.timing.start <= t) {
                        let c = &mut tasks[arm][k].predicted_clearance;
                        *c = c.min(d);
                    }
                }
            }
        }
    }
    Schedule {
        timelines,
        tasks,
        figures: ScheduleFigures {
            makespan: makespan(placed, dt),
            lower_bound,
            sequential_makespan: sequential,
            predicted_min_clearance: overall,
        },
        optimize,
    }
}

fn all_tasks(p: &Problem) -> impl Iterator<Item = (TaskRef, &crate::TaskProblem)> {
    p.arms.iter().enumerate().flat_map(|(a, arm)| {
        arm.tasks
            .iter()
            .enumerate()
            .map(move |(k, t)| (TaskRef { arm: a, task: k }, t))
    })
}

fn makespan(placed: &Placement, dt: f64) -> f64 {
    placed.values().map(|c| c.arrival).max().unwrap_or(0) as f64 * dt
}

/// Every arm's timeline for the placed tasks, with `path(arm, task)` as their paths.
fn timelines(
    p: &Problem,
    placed: &Placement,
    path: impl Fn(usize, usize) -> Arc<Path>,
) -> Vec<Timeline> {
    p.arms
        .iter()
        .enumerate()
        .map(|(a, arm)| {
            let mut tl = Timeline::new(arm.q0);
            for k in 0..arm.tasks.len() {
                if let Some(c) = placed.get(&TaskRef { arm: a, task: k }) {
                    tl.push(Motion {
                        start: c.start as f64 * p.dt,
                        t_f: c.ticks() as f64 * p.dt,
                        path: path(a, k),
                        warp: None,
                    });
                }
            }
            tl
        })
        .collect()
}
