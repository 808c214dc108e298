//! The constraint propagation of a re-timing: the new starts and arrivals a disturbance
//! makes through the cell's constraints (an arm's tasks in order with their holds, `after`,
//! sync groups), and the changes they ask of the controllers.

use super::plan::{Plan, PlanTask};
use super::warp::warp_window;
use super::{Cause, Note, NoteKind, Outcome};
use crate::problem::Problem;
use kairos_control::Retime;
use std::collections::BTreeMap;

/// Where a task is at the re-timing's `now`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Status {
    Done,
    Moving,
    Pending,
}

/// The status of task `p` at `now` (`eps`: the round-off forgiven).
fn status(p: &PlanTask, now: f64, eps: f64) -> Status {
    if p.timing.arrival <= now + eps {
        Status::Done
    } else if p.timing.start <= now + eps {
        Status::Moving
    } else {
        Status::Pending
    }
}

/// To the tick (`dt`) at or after `t`, forgiving the round-off of a time that is a tick.
fn snap(t: f64, dt: f64) -> f64 {
    (t / dt - 1e-9).ceil() * dt
}

/// The constraint propagation: the new starts and arrivals, and the changes they make.
pub(super) fn propagate(
    problem: &Problem,
    plan: &Plan,
    now: f64,
    cause: &Cause,
    extra: f64,
) -> Outcome {
    let mut times = Times::new(problem, plan, now);
    times.disturb(cause, extra);
    times.raise_to_earliest();
    times.settle(&sync_groups(problem));
    times.emit(cause);
    times.out
}

/// Per sync group, its members `(arm, task)` in arm then task order.
fn sync_groups(problem: &Problem) -> BTreeMap<&str, Vec<(usize, usize)>> {
    let mut groups: BTreeMap<&str, Vec<(usize, usize)>> = BTreeMap::new();
    for (i, a) in problem.arms.iter().enumerate() {
        for (k, t) in a.tasks.iter().enumerate() {
            if let Some(g) = &t.sync {
                groups.entry(g.as_str()).or_default().push((i, k));
            }
        }
    }
    groups
}

/// One value per task of `plan`, per arm (scenario order), per task.
fn per_task<T>(plan: &Plan, f: impl Fn(&PlanTask) -> T) -> Vec<Vec<T>> {
    plan.arms
        .iter()
        .map(|a| a.iter().map(&f).collect())
        .collect()
}

/// The times of every task as the propagation moves them, per arm, per task.
struct Times<'a> {
    problem: &'a Problem,
    plan: &'a Plan,
    now: f64,
    /// The tick \[s\].
    dt: f64,
    /// The round-off forgiven in comparing times \[s\].
    eps: f64,
    /// Starts \[s\].
    st: Vec<Vec<f64>>,
    /// Durations \[s\].
    tf: Vec<Vec<f64>>,
    /// Arrivals \[s\].
    ar: Vec<Vec<f64>>,
    /// Where each task is at `now`, a task the disturbance restarts or delays pending.
    stat: Vec<Vec<Status>>,
    /// The earliest starts the disturbance sets \[s\].
    earliest: BTreeMap<(usize, usize), f64>,
    /// The task the disturbance restarts, if any.
    restart: Option<(usize, usize)>,
    /// What the propagation gives so far: new paths, notes, changes.
    out: Outcome,
}

impl<'a> Times<'a> {
    /// The plan's times as they stand at `now`.
    fn new(problem: &'a Problem, plan: &'a Plan, now: f64) -> Self {
        let dt = problem.dt;
        let eps = 1e-9 * dt;
        Self {
            problem,
            plan,
            now,
            dt,
            eps,
            st: per_task(plan, |p| p.timing.start),
            tf: per_task(plan, |p| p.timing.t_f),
            ar: per_task(plan, |p| p.timing.arrival),
            stat: per_task(plan, |p| status(p, now, eps)),
            earliest: BTreeMap::new(),
            restart: None,
            out: Outcome::default(),
        }
    }

    /// The disturbance's own effect: the tasks it delays or restarts, their earliest
    /// starts, durations and new paths (`extra`: the delay added by the retries).
    fn disturb(&mut self, cause: &Cause, extra: f64) {
        let (dt, now) = (self.dt, self.now);
        match cause {
            Cause::LateStart {
                arm,
                task,
                earliest: e,
            } => {
                if let Some(s) = self.stat.get_mut(*arm).and_then(|a| a.get_mut(*task))
                    && *s != Status::Done
                {
                    *s = Status::Pending;
                    self.earliest.insert((*arm, *task), snap(e + extra, dt));
                }
            }
            Cause::Pause { arm, resume, .. } => {
                let resume = snap(resume + extra, dt);
                for (k, s) in self.stat[*arm].iter_mut().enumerate() {
                    match *s {
                        Status::Moving => {
                            // the rest of the motion, on the planned remaining duration
                            *s = Status::Pending;
                            self.tf[*arm][k] = snap(self.ar[*arm][k] - now, dt);
                            self.earliest.insert((*arm, k), resume);
                            self.restart = Some((*arm, k));
                        }
                        Status::Pending if self.st[*arm][k] < resume => {
                            self.earliest.insert((*arm, k), resume);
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
                self.stat[*arm][*task] = Status::Pending;
                // no shorter than planned: the partners were re-timed for that arrival
                self.tf[*arm][*task] = snap(min_t_f.max(self.ar[*arm][*task] - now), dt);
                self.earliest.insert((*arm, *task), snap(now + extra, dt));
                self.restart = Some((*arm, *task));
                self.out.paths.push((*arm, *task, path.clone()));
            }
            // the stop is in the plan already (see `retime`)
            Cause::Stop { .. } | Cause::Assume { .. } => {}
        }
    }

    /// Moves every task with an earliest start to it (a restarted task exactly there).
    fn raise_to_earliest(&mut self) {
        for (&(a, k), &e) in &self.earliest {
            self.st[a][k] = self.st[a][k].max(e);
            if Some((a, k)) == self.restart {
                self.st[a][k] = e;
            }
            self.ar[a][k] = self.st[a][k] + self.tf[a][k];
        }
    }

    /// Pushes the starts and aligns the sync groups in turn until nothing moves (or the
    /// passes are spent).
    fn settle(&mut self, groups: &BTreeMap<&str, Vec<(usize, usize)>>) {
        // sync members that can no longer arrive with their group (noted once)
        let mut stuck: Vec<(usize, usize)> = Vec::new();
        let count: usize = self.plan.arms.iter().map(Vec::len).sum();
        for _ in 0..=2 * count + 2 {
            let pushed = self.push_starts();
            let aligned = self.align_groups(groups, &mut stuck);
            if !(pushed || aligned) {
                break;
            }
        }
    }

    /// One pass of the precedence constraints: every pending task starts no earlier than
    /// its predecessor's arrival plus its hold, its `after` tasks' arrivals and its earliest
    /// start, on a tick. Whether a start moved.
    fn push_starts(&mut self) -> bool {
        let (problem, dt, eps) = (self.problem, self.dt, self.eps);
        let mut changed = false;
        for (i, a) in problem.arms.iter().enumerate() {
            for (k, t) in a.tasks.iter().enumerate() {
                if self.stat[i][k] != Status::Pending {
                    continue;
                }
                let mut lb = self.st[i][k];
                if k > 0 {
                    lb = lb.max(self.ar[i][k - 1] + a.tasks[k - 1].hold);
                }
                for r in &t.after {
                    lb = lb.max(self.ar[r.arm][r.task]);
                }
                if let Some(&e) = self.earliest.get(&(i, k)) {
                    lb = lb.max(e);
                }
                let lb = snap(lb - eps, dt);
                if lb > self.st[i][k] + eps {
                    self.st[i][k] = lb;
                    self.ar[i][k] = lb + self.tf[i][k];
                    changed = true;
                }
            }
        }
        changed
    }

    /// One pass of the sync groups: every member arrives with the group's latest, a
    /// pending one by a later start, one under way by a warp; one that cannot (arrived, or
    /// too close to its arrival to be warped) is noted and left `stuck`. Whether an
    /// arrival moved.
    fn align_groups(
        &mut self,
        groups: &BTreeMap<&str, Vec<(usize, usize)>>,
        stuck: &mut Vec<(usize, usize)>,
    ) -> bool {
        let eps = self.eps;
        let mut changed = false;
        for members in groups.values() {
            let target = members
                .iter()
                .map(|&(i, k)| self.ar[i][k])
                .fold(f64::NEG_INFINITY, f64::max);
            for &(i, k) in members {
                if self.ar[i][k] >= target - eps || stuck.contains(&(i, k)) {
                    continue;
                }
                match self.stat[i][k] {
                    Status::Pending => {
                        self.st[i][k] = target - self.tf[i][k];
                        self.ar[i][k] = target;
                        changed = true;
                    }
                    Status::Moving => {
                        match warp_window(self.problem, self.plan, i, k, self.now, target) {
                            Ok(_) => {
                                self.ar[i][k] = target;
                                changed = true;
                            }
                            Err(why) => {
                                stuck.push((i, k));
                                self.out.notes.push(Note {
                                    kind: NoteKind::Sync,
                                    arm: i,
                                    task: k,
                                    reason: why,
                                });
                            }
                        }
                    }
                    Status::Done => {
                        stuck.push((i, k));
                        self.out.notes.push(Note {
                            kind: NoteKind::Sync,
                            arm: i,
                            task: k,
                            reason: format!(
                                "arrived at {:.3} s, before its group's new arrival at {target:.3} s",
                                self.ar[i][k]
                            ),
                        });
                    }
                }
            }
        }
        changed
    }

    /// The changes for every task whose times moved, in arm then task order, each with a
    /// note where it now misses its deadline.
    fn emit(&mut self, cause: &Cause) {
        let (problem, plan, eps) = (self.problem, self.plan, self.eps);
        for (i, a) in problem.arms.iter().enumerate() {
            for (k, t) in a.tasks.iter().enumerate() {
                let p = &plan.arms[i][k];
                let moved = self.st[i][k] != p.timing.start
                    || self.ar[i][k] != p.timing.arrival
                    || self.tf[i][k] != p.timing.t_f;
                if !moved {
                    continue;
                }
                let Some(change) = self.change(i, k, cause) else {
                    continue;
                };
                if let Some(d) = t.deadline
                    && self.ar[i][k] > d + eps
                {
                    self.out.notes.push(Note {
                        kind: NoteKind::Deadline,
                        arm: i,
                        task: k,
                        reason: format!(
                            "deadline {d:.3} s can no longer be met: the task now arrives at {:.3} s",
                            self.ar[i][k]
                        ),
                    });
                }
                self.out.changes.push((i, change));
            }
        }
    }

    /// The change that gives task `k` of arm `i` its new times: a pending task restarts
    /// (resumes, if the disturbance is its resume), one under way is warped; `None` for one
    /// done or one that cannot be warped.
    fn change(&self, i: usize, k: usize, cause: &Cause) -> Option<Retime> {
        match self.stat[i][k] {
            Status::Pending => Some(
                if let (Some((ra, rk)), Cause::Resume { residual, rate, .. }) =
                    (self.restart, cause)
                    && (ra, rk) == (i, k)
                {
                    Retime::Resume {
                        task: k,
                        start: self.st[i][k],
                        t_f: self.tf[i][k],
                        residual: (*residual).into(),
                        rate: *rate,
                    }
                } else {
                    Retime::Restart {
                        task: k,
                        start: self.st[i][k],
                        t_f: self.tf[i][k],
                    }
                },
            ),
            Status::Moving => {
                match warp_window(self.problem, self.plan, i, k, self.now, self.ar[i][k]) {
                    Ok((t0, window)) => Some(Retime::Warp {
                        task: k,
                        t0,
                        window,
                        arrival: self.ar[i][k],
                    }),
                    Err(_) => None,
                }
            }
            Status::Done => None,
        }
    }
}
