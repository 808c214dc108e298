//! Step 5 — online re-timing of a running schedule.
//!
//! A disturbance (a task that may start only later, an arm stopped for a while) makes some
//! tasks later. [`retime`] propagates that through the cell's constraints — an arm's tasks
//! in order with their holds, `after`, sync groups — and changes only what must change:
//!
//! - a task not yet started moves its start (its `t_f` and path unchanged);
//! - a task under way whose sync group now arrives later is **warped**
//!   (`kairos_control::warp`): the same path, walked at a new rate so it arrives with its
//!   group — so its clearance check needs no new path, only the new time map;
//! - the rest of an interrupted motion is a new motion on a new path from where the arm
//!   stopped (computed by the caller, which knows the posture).
//!
//! The result is certified like a schedule: every pair of arms by the timed clearance
//! check of step 3 from now on, every warped motion's torque along its path (the warp adds
//! `φ'²` to the inertial part and `(φ''/φ') M q̇` to the torque), every new path against the
//! obstacles. Where the check fails, the disturbance's own delay grows in
//! [`RETRY_STEP`] steps (everything it affects moves with it) until it passes or
//! [`RETRY_LIMIT`] is spent. A deadline that can no longer be met, a sync member that can
//! no longer be slowed (arrived, or too close to its arrival) and a timing that could not
//! be certified are [`Note`]s: reported, never silent.

use crate::Path;
use crate::assign::{TORQUE_RESERVE, path_obstacles};
use crate::check;
use crate::problem::{Problem, Schedule};
use crate::timeline::{Motion, Timeline};
use kairos_control::warp::{CAP_GUARD, TimeMap, cap_distance, window_for};
use kairos_control::{Retime, TimedTask};
use kairos_model::JVec;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Extra delay per retry when a re-timing fails its clearance check [s].
pub const RETRY_STEP: f64 = 0.05;
/// Most extra delay tried [s].
pub const RETRY_LIMIT: f64 = 3.0;

/// One task of the running plan: what the controllers execute.
#[derive(Debug, Clone)]
pub struct PlanTask {
    /// Planned start [s] (of its current motion).
    pub start: f64,
    /// Planned duration [s].
    pub t_f: f64,
    /// Actual time → planned time.
    pub map: TimeMap,
    /// Actual arrival [s].
    pub arrival: f64,
    /// Its path in normalised time.
    pub path: Arc<Path>,
}

/// The running plan of a cell: per arm its tasks.
#[derive(Debug, Clone)]
pub struct Plan {
    q0: Vec<JVec>,
    /// Per arm (scenario order), per task.
    pub arms: Vec<Vec<PlanTask>>,
    /// Per arm: held for a time not known, standing at this posture (see [`Plan::stand`]).
    standing: Vec<Option<JVec>>,
}

impl Plan {
    /// The plan a schedule starts with (`timing`: per arm its timed tasks).
    pub fn new(problem: &Problem, timing: &[Vec<TimedTask>], schedule: &Schedule) -> Self {
        let arms: Vec<Vec<PlanTask>> = timing
            .iter()
            .zip(&schedule.timelines)
            .map(|(tasks, line)| {
                tasks
                    .iter()
                    .zip(line.motions())
                    .map(|(t, m)| PlanTask {
                        start: t.start,
                        t_f: t.t_f,
                        map: TimeMap::identity(),
                        arrival: t.arrival(),
                        path: m.path.clone(),
                    })
                    .collect()
            })
            .collect();
        Self {
            q0: problem.arms.iter().map(|a| a.q0).collect(),
            standing: vec![None; arms.len()],
            arms,
        }
    }

    /// Arm `arm` is held for a time not known, standing at `q` (`None`: it moves again).
    /// Every re-timing while it stands certifies the other arms against it standing there
    /// for good, whatever its cause.
    pub fn stand(&mut self, arm: usize, q: Option<JVec>) {
        if let Some(s) = self.standing.get_mut(arm) {
            *s = q;
        }
    }

    /// Applies one arm's re-timing as its controller does (`ArmController::retime`), with
    /// the new paths of restarted tasks.
    pub fn apply(&mut self, arm: usize, change: &Retime, path: Option<&Arc<Path>>) {
        let Some(p) = self
            .arms
            .get_mut(arm)
            .and_then(|a| a.get_mut(change.task()))
        else {
            return;
        };
        match *change {
            Retime::Warp { .. } | Retime::Stop { .. } | Retime::Go { .. } => {
                if let Ok(Some(arrival)) = change.apply_to(&mut p.map, p.start + p.t_f) {
                    p.arrival = arrival;
                }
            }
            Retime::Restart { start, t_f, .. } | Retime::Resume { start, t_f, .. } => {
                p.start = start;
                p.t_f = t_f;
                p.map = TimeMap::identity();
                p.arrival = start + t_f;
                if let Some(path) = path {
                    p.path = path.clone();
                }
            }
        }
    }

    /// Arm `arm`'s timeline: its timed, possibly warped, motions.
    pub fn timeline(&self, arm: usize) -> Timeline {
        let mut line = Timeline::new(self.q0[arm]);
        for p in &self.arms[arm] {
            let mut m = Motion::new(p.start, p.t_f, p.path.clone());
            if !p.map.is_identity() {
                m.warp = Some(Arc::new((p.map.clone(), p.arrival)));
            }
            line.push(m);
        }
        line
    }
}

/// What happened, for the re-timer to act on.
#[derive(Debug, Clone)]
pub enum Cause {
    /// Task `task` of `arm` may start only at `earliest` (a late precondition).
    LateStart {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// Earliest start now [s].
        earliest: f64,
    },
    /// `arm` is stopped until `resume`; its motion under way (if any) restarts then. Its
    /// new path is not known yet (it depends on where the arm stops), so its partners are
    /// re-timed on the planned remaining duration and the resume re-times again.
    Pause {
        /// Arm.
        arm: usize,
        /// End of the stop [s] (for a stop of unknown length, the end assumed now). A stop
        /// of unknown length is one whose arm the plan has standing ([`Plan::stand`]): the
        /// other arms are certified against it standing there for good. A stop of known
        /// length leaves its arm out until its resume, certified then on its new path.
        resume: f64,
    },
    /// `arm`'s task `task` restarts now on `path` (from where the arm stopped), no shorter
    /// than `min_t_f`.
    Resume {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// The new path.
        path: Arc<Path>,
        /// Its torque- and cap-limited minimal duration [s].
        min_t_f: f64,
        /// Joint rates left at the restart (the controller cancels them as they decay).
        residual: JVec,
        /// Their decay rate [1/s].
        rate: f64,
    },
    /// `arm`'s task `task` stands on an open stop, assumed to rise by `change` (a
    /// [`Retime::Go`]): the others are re-timed around the arrival that gives, the change
    /// itself is not made (the arm is held for a time not known).
    Assume {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// The assumed change.
        change: Retime,
    },
    /// `arm`'s task `task`, under way, stops on its path: `change` is its
    /// [`Retime::Stop`] ([`crate::stop::plan_stop`]) or the [`Retime::Go`] that ends an open
    /// one; the others are re-timed around the motion's new arrival. A retry stands it longer.
    Stop {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// The stop.
        change: Retime,
    },
}

/// What a re-timing could not keep.
#[derive(Debug, Clone, PartialEq)]
pub enum NoteKind {
    /// A deadline is missed.
    Deadline,
    /// A sync group cannot arrive together.
    Sync,
    /// The new timing could not be certified (clearance or torque).
    Uncertified,
}

/// A reported shortfall of a re-timing.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// What kind.
    pub kind: NoteKind,
    /// Arm.
    pub arm: usize,
    /// Task.
    pub task: usize,
    /// Why, in words.
    pub reason: String,
}

/// A re-timing: the changes per arm (apply in order), the paths of restarted tasks, notes.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// `(arm, change)`, in arm then task order.
    pub changes: Vec<(usize, Retime)>,
    /// `(arm, task, path)` of restarted tasks on a new path.
    pub paths: Vec<(usize, usize, Arc<Path>)>,
    /// Shortfalls.
    pub notes: Vec<Note>,
    /// Delay added beyond the disturbance's own to pass the checks [s].
    pub extra: f64,
}

impl Outcome {
    /// Applies every change to `plan`, in order, a restarted task on its new path: the plan
    /// as it runs after this re-timing (what the certification checks, and what the
    /// re-timer keeps for the next disturbance).
    pub fn apply_to(&self, plan: &mut Plan) {
        for (arm, change) in &self.changes {
            let path = self
                .paths
                .iter()
                .find(|(a, k, _)| a == arm && *k == change.task())
                .map(|(_, _, p)| p);
            plan.apply(*arm, change, path);
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Status {
    Done,
    Moving,
    Pending,
}

/// Why a trial timing failed its certification, and what may still make it pass.
struct Failure {
    reason: String,
    retry: Retry,
    /// The task that failed, where one did (else the disturbance's own is named).
    task: Option<(usize, usize)>,
}

enum Retry {
    /// A later timing (the disturbance's effect delayed further).
    Later,
    /// Nothing: a new path's, a warp's torque (a later arrival would only ask a stronger
    /// slow-down), an arm that stands there for good.
    Never,
}

/// Re-times `plan` at `now` (a tick time) for `cause`.
pub fn retime(problem: &Problem, plan: &Plan, now: f64, cause: &Cause) -> Outcome {
    let mut extra = 0.0;
    loop {
        // a stop is the stopped arm's own timing: the others are propagated around it
        let stop = match cause {
            Cause::Stop { arm, change, .. } | Cause::Assume { arm, change, .. } => {
                let change = match *change {
                    Retime::Go { task, at } => Retime::Go {
                        task,
                        at: at + extra,
                    },
                    other => other.resuming_later(extra),
                };
                let mut base = plan.clone();
                base.apply(*arm, &change, None);
                Some((*arm, change, base, matches!(cause, Cause::Stop { .. })))
            }
            _ => None,
        };
        let basis = stop.as_ref().map_or(plan, |s| &s.2);
        let mut out = propagate(problem, basis, now, cause, extra);
        if let Some((arm, change, _, true)) = stop {
            let at = out
                .changes
                .iter()
                .position(|c| c.0 >= arm)
                .unwrap_or(out.changes.len());
            out.changes.insert(at, (arm, change));
        }
        out.extra = extra;
        let mut trial = plan.clone();
        out.apply_to(&mut trial);
        let Some(failure) = certify(problem, &trial, now, &out, cause) else {
            return out;
        };
        match failure.retry {
            Retry::Later if extra + RETRY_STEP <= RETRY_LIMIT + 1e-9 => extra += RETRY_STEP,
            _ => {
                let (arm, task) = failure.task.unwrap_or_else(|| origin(cause));
                out.notes.push(Note {
                    kind: NoteKind::Uncertified,
                    arm,
                    task,
                    reason: failure.reason,
                });
                return out;
            }
        }
    }
}

fn origin(cause: &Cause) -> (usize, usize) {
    match *cause {
        Cause::LateStart { arm, task, .. }
        | Cause::Resume { arm, task, .. }
        | Cause::Stop { arm, task, .. }
        | Cause::Assume { arm, task, .. } => (arm, task),
        Cause::Pause { arm, .. } => (arm, 0),
    }
}

fn status(p: &PlanTask, now: f64, eps: f64) -> Status {
    if p.arrival <= now + eps {
        Status::Done
    } else if p.start <= now + eps {
        Status::Moving
    } else {
        Status::Pending
    }
}

/// The constraint propagation: the new starts and arrivals, and the changes they make.
fn propagate(problem: &Problem, plan: &Plan, now: f64, cause: &Cause, extra: f64) -> Outcome {
    let dt = problem.dt;
    let eps = 1e-9 * dt;
    let mut st: Vec<Vec<f64>> = plan
        .arms
        .iter()
        .map(|a| a.iter().map(|p| p.start).collect())
        .collect();
    let mut tf: Vec<Vec<f64>> = plan
        .arms
        .iter()
        .map(|a| a.iter().map(|p| p.t_f).collect())
        .collect();
    let mut ar: Vec<Vec<f64>> = plan
        .arms
        .iter()
        .map(|a| a.iter().map(|p| p.arrival).collect())
        .collect();
    let mut stat: Vec<Vec<Status>> = plan
        .arms
        .iter()
        .map(|a| a.iter().map(|p| status(p, now, eps)).collect())
        .collect();
    let mut earliest: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    let mut restart: Option<(usize, usize)> = None;
    let mut out = Outcome::default();
    // to the tick at or after `t`, forgiving the round-off of a time that is a tick
    let snap = |t: f64| (t / dt - 1e-9).ceil() * dt;
    match cause {
        Cause::LateStart {
            arm,
            task,
            earliest: e,
        } => {
            if let Some(s) = stat.get_mut(*arm).and_then(|a| a.get_mut(*task))
                && *s != Status::Done
            {
                *s = Status::Pending;
                earliest.insert((*arm, *task), snap(e + extra));
            }
        }
        Cause::Pause { arm, resume, .. } => {
            let resume = snap(resume + extra);
            for (k, s) in stat[*arm].iter_mut().enumerate() {
                match *s {
                    Status::Moving => {
                        // the rest of the motion, on the planned remaining duration
                        *s = Status::Pending;
                        tf[*arm][k] = snap(ar[*arm][k] - now);
                        earliest.insert((*arm, k), resume);
                        restart = Some((*arm, k));
                    }
                    Status::Pending if st[*arm][k] < resume => {
                        earliest.insert((*arm, k), resume);
                    }
                    _ => {}
                }
            }
        }
        Cause::Resume {
            arm,
            task,
            min_t_f,
            path,
            ..
        } => {
            stat[*arm][*task] = Status::Pending;
            // no shorter than planned: the partners were re-timed for that arrival
            tf[*arm][*task] = snap(min_t_f.max(ar[*arm][*task] - now));
            earliest.insert((*arm, *task), snap(now + extra));
            restart = Some((*arm, *task));
            out.paths.push((*arm, *task, path.clone()));
        }
        // the stop is in the plan already (see `retime`)
        Cause::Stop { .. } | Cause::Assume { .. } => {}
    }
    for (&(a, k), &e) in &earliest {
        st[a][k] = st[a][k].max(e);
        if Some((a, k)) == restart {
            st[a][k] = e;
        }
        ar[a][k] = st[a][k] + tf[a][k];
    }
    let mut groups: BTreeMap<&str, Vec<(usize, usize)>> = BTreeMap::new();
    for (i, a) in problem.arms.iter().enumerate() {
        for (k, t) in a.tasks.iter().enumerate() {
            if let Some(g) = &t.sync {
                groups.entry(g.as_str()).or_default().push((i, k));
            }
        }
    }
    let mut stuck: Vec<(usize, usize)> = Vec::new();
    let count: usize = plan.arms.iter().map(Vec::len).sum();
    for _ in 0..=2 * count + 2 {
        let mut changed = false;
        for (i, a) in problem.arms.iter().enumerate() {
            for (k, t) in a.tasks.iter().enumerate() {
                if stat[i][k] != Status::Pending {
                    continue;
                }
                let mut lb = st[i][k];
                if k > 0 {
                    lb = lb.max(ar[i][k - 1] + a.tasks[k - 1].hold);
                }
                for r in &t.after {
                    lb = lb.max(ar[r.arm][r.task]);
                }
                if let Some(&e) = earliest.get(&(i, k)) {
                    lb = lb.max(e);
                }
                let lb = snap(lb - eps);
                if lb > st[i][k] + eps {
                    st[i][k] = lb;
                    ar[i][k] = lb + tf[i][k];
                    changed = true;
                }
            }
        }
        for members in groups.values() {
            let target = members
                .iter()
                .map(|&(i, k)| ar[i][k])
                .fold(f64::NEG_INFINITY, f64::max);
            for &(i, k) in members {
                if ar[i][k] >= target - eps || stuck.contains(&(i, k)) {
                    continue;
                }
                match stat[i][k] {
                    Status::Pending => {
                        st[i][k] = target - tf[i][k];
                        ar[i][k] = target;
                        changed = true;
                    }
                    Status::Moving => match warp_window(problem, plan, i, k, now, target) {
                        Ok(_) => {
                            ar[i][k] = target;
                            changed = true;
                        }
                        Err(why) => {
                            stuck.push((i, k));
                            out.notes.push(Note {
                                kind: NoteKind::Sync,
                                arm: i,
                                task: k,
                                reason: why,
                            });
                        }
                    },
                    Status::Done => {
                        stuck.push((i, k));
                        out.notes.push(Note {
                            kind: NoteKind::Sync,
                            arm: i,
                            task: k,
                            reason: format!(
                                "arrived at {:.3} s, before its group's new arrival at {target:.3} s",
                                ar[i][k]
                            ),
                        });
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
    for (i, a) in problem.arms.iter().enumerate() {
        for (k, t) in a.tasks.iter().enumerate() {
            let p = &plan.arms[i][k];
            let moved = st[i][k] != p.start || ar[i][k] != p.arrival || tf[i][k] != p.t_f;
            if !moved {
                continue;
            }
            let change = match stat[i][k] {
                Status::Pending => {
                    if let (Some((ra, rk)), Cause::Resume { residual, rate, .. }) = (restart, cause)
                        && (ra, rk) == (i, k)
                    {
                        Retime::Resume {
                            task: k,
                            start: st[i][k],
                            t_f: tf[i][k],
                            residual: (*residual).into(),
                            rate: *rate,
                        }
                    } else {
                        Retime::Restart {
                            task: k,
                            start: st[i][k],
                            t_f: tf[i][k],
                        }
                    }
                }
                Status::Moving => match warp_window(problem, plan, i, k, now, ar[i][k]) {
                    Ok((t0, window)) => Retime::Warp {
                        task: k,
                        t0,
                        window,
                        arrival: ar[i][k],
                    },
                    Err(_) => continue,
                },
                Status::Done => continue,
            };
            if let Some(d) = t.deadline
                && ar[i][k] > d + eps
            {
                out.notes.push(Note {
                    kind: NoteKind::Deadline,
                    arm: i,
                    task: k,
                    reason: format!(
                        "deadline {d:.3} s can no longer be met: the task now arrives at {:.3} s",
                        ar[i][k]
                    ),
                });
            }
            out.changes.push((i, change));
        }
    }
    out
}

/// Where and how long a warp of a motion under way to `arrival` blends: from the first
/// tick at or after both `now` and the end of its previous blend, over the shortest of
/// `WINDOW` × 1, 2, 4, 8 (`kairos_control::warp`) whose torque stays within the limits — the
/// extra torque falls as `1/w` — ending before the rate cap's guard; refused when the
/// motion (as planned or as new) is too close to its arrival. Where no window keeps the
/// torque, the longest is returned (and the certification names the torque).
fn warp_window(
    problem: &Problem,
    plan: &Plan,
    arm: usize,
    task: usize,
    now: f64,
    arrival: f64,
) -> Result<(f64, f64), String> {
    let c = &problem.arms[arm].controller;
    let p = &plan.arms[arm][task];
    let dt = problem.dt;
    let t0 = (now.max(p.map.busy_until()) / dt - 1e-9).ceil() * dt;
    let close = CAP_GUARD * cap_distance(c);
    let too_close = || {
        format!(
            "under way and due at {:.3} s: too close to its arrival to be slowed to {arrival:.3} s",
            p.arrival
        )
    };
    let Some(first) = window_for(c, t0, arrival) else {
        return Err(too_close());
    };
    let room = (arrival - t0 - close).min(p.arrival - t0 - close);
    if room < first {
        return Err(too_close());
    }
    let planned = p.start + p.t_f;
    let mut chosen = None;
    let mut mdq = Vec::new();
    for w in [1.0, 2.0, 4.0, 8.0].map(|m| m * first) {
        if w > room {
            break;
        }
        let mut trial = p.clone();
        if trial.map.warp(t0, w, planned, arrival).is_err() {
            break;
        }
        trial.arrival = arrival;
        chosen = Some(w);
        if blend_torque(problem, arm, task, &trial, now, &mut mdq).is_none() {
            break;
        }
    }
    match chosen {
        Some(w) => Ok((t0, w)),
        None => p
            .map
            .rate_for(t0, first, planned, arrival)
            .map(|_| (t0, first))
            .map_err(|e| e.to_string()),
    }
}

/// `None` if the trial plan passes; else why, and what may still help.
fn certify(
    problem: &Problem,
    trial: &Plan,
    now: f64,
    out: &Outcome,
    cause: &Cause,
) -> Option<Failure> {
    let paused = match cause {
        Cause::Pause { arm, .. } => Some(*arm),
        _ => None,
    };
    // arms held for a time not known stand where they stopped
    let stands = |i: usize| trial.standing.get(i).copied().flatten();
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
    // a motion on an open stop has no arrival: only as standing can it be certified
    if let Some(i) = (0..trial.arms.len())
        .find(|&i| stands(i).is_none() && trial.arms[i].iter().any(|p| !p.arrival.is_finite()))
    {
        return Some(Failure {
            reason: format!(
                "arm {:?} stands on an open stop with no posture to certify it at",
                problem.arms[i].name
            ),
            retry: Retry::Never,
            task: None,
        });
    }
    let lines: Vec<Timeline> = (0..trial.arms.len())
        .map(|i| stands(i).map_or_else(|| trial.timeline(i), Timeline::new))
        .collect();
    for i in 0..lines.len() {
        for j in i + 1..lines.len() {
            // the paused arm's rest is certified at its resume, on its new path
            if paused.is_some_and(|p| (p == i || p == j) && stands(p).is_none()) {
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
                let held = stands(i).is_some() || stands(j).is_some();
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

/// The torque of a warped motion along its path, against the scheduler's limits (with
/// its reserve): `τ = A φ'²/t_f² + g + M Q' φ''/t_f`, every tick of the blend, then every
/// path sample at the final rate.
fn warp_torque(
    problem: &Problem,
    plan: &Plan,
    arm: usize,
    task: usize,
    now: f64,
) -> Option<String> {
    blend_torque(
        problem,
        arm,
        task,
        &plan.arms[arm][task],
        now,
        &mut Vec::new(),
    )
}

/// [`warp_torque`] of one planned task (its last piece a blend).
/// `mdq`: `M(Q) Q'` per path sample where computed already (shared by the windows tried).
fn blend_torque(
    problem: &Problem,
    arm: usize,
    task: usize,
    p: &PlanTask,
    now: f64,
    mdq: &mut Vec<Option<JVec>>,
) -> Option<String> {
    let a = &problem.arms[arm];
    let lim = a.tau_max? * (1.0 - TORQUE_RESERVE);
    let kairos_control::warp::Piece::Blend(seg) = *p.map.pieces().last()? else {
        return None;
    };
    let n = a.arm.dof();
    let path = &p.path;
    let k_of = |phi: f64| {
        let u = ((phi - p.start) / p.t_f).clamp(0.0, 1.0);
        (u * path.intervals() as f64).round() as usize
    };
    let samples: Vec<_> = path.samples().collect();
    if mdq.len() != samples.len() {
        *mdq = vec![None; samples.len()];
    }
    let check = |tau: &JVec, t: f64| -> Option<String> {
        (0..n).find(|&j| tau[j].abs() > lim[j]).map(|j| {
            format!(
                "the re-timed task {} needs {:.3} N m at joint {} at {t:.3} s (limit {:.3} with the reserve)",
                task + 1,
                tau[j],
                j + 1,
                lim[j]
            )
        })
    };
    let mut t = seg.t0.max(now);
    while t < seg.window_end() && t < p.arrival {
        let (phi, d1, d2) = p.map.eval(t);
        let k = k_of(phi);
        let (_, q, dq, inertial, gravity) = samples[k];
        let m = *mdq[k].get_or_insert_with(|| a.arm.dynamics(q, &JVec::zeros()).mass * dq);
        let tau = inertial * (d1 * d1 / (p.t_f * p.t_f)) + gravity + m * (d2 / p.t_f);
        if let Some(why) = check(&tau, t) {
            return Some(why);
        }
        t += problem.dt;
    }
    let (phi, ..) = p.map.eval(seg.window_end());
    let r2 = seg.r1 * seg.r1 / (p.t_f * p.t_f);
    for &(_, _, _, inertial, gravity) in &samples[k_of(phi)..] {
        let tau = inertial * r2 + gravity;
        if let Some(why) = check(&tau, seg.window_end()) {
            return Some(why);
        }
    }
    None
}
