//! The re-timer of a run: it fires the scenario's disturbances at their ticks, holds a
//! paused arm with the hold law, and — with re-timing on — computes the new timing of the
//! affected tasks (`kairos_schedule::online`), which the run loop hands to the command
//! source (the in-process controllers, or the arm processes as a versioned message) before
//! that tick's commands. With re-timing off only the disturbed arm's own tasks move (a late
//! task starts late, a paused arm's motion restarts after the pause): what happens without
//! re-timing.
//!
//! An arm the runtime holds (sustained deadline misses in real time, or a fault with
//! `--on-fault hold`) is a pause of unknown length: from the first held tick it is assumed
//! to stand where it is for [`HOLD_HORIZON`] more, its partners are re-timed for that, and
//! while the hold lasts the cell is re-timed again each time half the assumed rest has
//! passed, assuming then that the hold lasts as long again as it already has (at least the
//! horizon) — so a partner keeps slowing down to wait, ever more, with few re-timings. Every other arm is certified against the held
//! arm standing where it stopped. When the arm answers again, its interrupted motion
//! restarts from where it stands (as after a pause) and the cell is re-timed once more (an
//! arm held between motions has none to restart: its tasks moved to the assumed end of the
//! hold start then).

use crate::timing::Timing;
use kairos_contract::hold::hold_rate;
use kairos_contract::{ArmHold, Fault, FaultKind};
use kairos_control::{Controller, Retime, TbgController};
use kairos_model::{JVec, JointState};
use kairos_scenario::{Disturbance, PauseMode, Scenario};
use kairos_schedule::online::{self, Cause, Note, NoteKind, Plan};
use kairos_schedule::{Path, Problem, Schedule, TORQUE_RESERVE, cap_limited, min_duration};
use std::sync::Arc;

mod brake;
mod own;
mod record;

pub use brake::OFF_PATH;
use own::resume_path;
pub use record::{Moved, RetimeNote, RetimeRecord, StopRecord};

/// The shortest rest a hold of unknown length is assumed to have [s]. At each re-timing the
/// hold is assumed to last `A = max(H, elapsed)` more, and the next re-timing comes when
/// `A/2` has passed. A waiting partner's remaining planned time shrinks by `(A/2)/(A + R)`
/// each time (`R` the held motion's remaining duration): in the handover cell it keeps 40 %
/// of it after a 1 s hold, 13 % after 3 s, 2.5 % after 10 s, with 3, 6 and 9 re-timings
/// after the first.
/// The price: once back, the cell is late by up to `A` beyond the hold (the re-timer slows
/// motions down, it never speeds them up), so `H` bounds that price for short holds.
pub const HOLD_HORIZON: f64 = 0.5;

/// A paused arm on the hold law restarts its motion once no joint moves faster than this
/// [rad/s] (`mode = "hold"`, and the runtime's holds): a TBG motion starts from rest, and the
/// residual the restart cancels costs arrival accuracy in proportion (measured on the
/// handover cell, a pause of 0.05 s at peak speed: 9e-6 m when restarted at once, at
/// 1.5 rad/s; at this threshold ≤ 1e-8 m). The wait is re-timed like the pause.
pub const REST_RATE: f64 = 1e-3;

#[derive(Debug, Clone, PartialEq)]
enum Trigger {
    LateStart {
        arm: usize,
        task: usize,
        delay: f64,
    },
    PauseAt {
        arm: usize,
        at: f64,
        duration: f64,
        mode: PauseMode,
    },
    Resume {
        arm: usize,
        at: f64,
    },
    /// The runtime holds `arm` (`why`), assumed until `until`; `first`: the hold begins.
    Held {
        arm: usize,
        until: f64,
        first: bool,
        why: String,
    },
    /// The runtime takes `arm` back from the hold law.
    Back {
        arm: usize,
    },
}

/// A hold by the runtime, as the re-timer follows it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Holding {
    /// First held tick [s].
    since: f64,
    /// When the hold is re-timed next (half the assumed rest after the last one) [s].
    next: f64,
}

/// A run's re-timer.
#[derive(Debug, Clone)]
pub struct Retimer {
    names: Vec<String>,
    problem: Option<Problem>,
    plan: Option<Plan>,
    /// Per arm, per task: `(start, t_f, arrival)` as the controllers run them now.
    timing: Vec<Vec<(f64, f64, f64)>>,
    holds: Vec<Vec<f64>>,
    triggers: Vec<Trigger>,
    paused: Vec<bool>,
    /// Per arm: on the hold law after its pause (`Some(false)`) or the runtime's hold
    /// (`Some(true)`) ended, until it is at rest.
    settling: Vec<Option<bool>>,
    /// Per arm: held by the runtime, since when and until when it is assumed.
    holding: Vec<Option<Holding>>,
    interrupted: Vec<Option<usize>>,
    on: bool,
    dt: f64,
    version: u32,
    records: Vec<RetimeRecord>,
    /// The controllers as the command source runs them (`None`: cannot be built): every
    /// re-timing is applied here first, and one a controller would refuse is not handed on.
    mirror: Option<Vec<kairos_control::ArmController>>,
    /// Per arm: held by the runtime and braking on its path, the task that stands on an
    /// open stop (the world-side stop law: the mirrored controller, see [`Retimer::hold_law`]).
    braking: Vec<Option<usize>>,
    /// Per arm: held, and why it could not brake on its path (then the hold law).
    no_brake: Vec<Option<String>>,
    /// Per arm braking on its path: the rise its partners were last re-timed for [s].
    assumed: Vec<f64>,
    /// Stops begun by [`Retimer::hold_law`], handed to the command source at the next tick.
    begun: Vec<(usize, Retime, f64, String, StopRecord)>,
}

/// What a tick of the re-timer asks of the run loop.
#[derive(Debug, Clone, Default)]
pub struct Step {
    /// Changes to hand to the command source before this tick's commands.
    pub changes: Vec<(usize, Retime)>,
    /// The re-timings fired at this tick.
    pub records: Vec<RetimeRecord>,
}

impl Retimer {
    /// The re-timer of `scenario` run with `timing` (from `schedule`, if it is one);
    /// `on`: re-time the other arms (else only the disturbed arm's own tasks move).
    pub fn new(
        scenario: &Scenario,
        timing: &Timing,
        schedule: Option<&Schedule>,
        on: bool,
    ) -> Self {
        // Also without disturbances: the runtime may hold an arm (cheap: no paths).
        let problem = crate::timing::problem(scenario);
        let plan = match (&problem, schedule) {
            (Some(p), Some(s)) => Some(Plan::new(p, &timing.arms, s)),
            _ => None,
        };
        let mut triggers = Vec::new();
        for d in &scenario.disturbances {
            match *d {
                Disturbance::LateStart { arm, task, delay } => {
                    triggers.push(Trigger::LateStart { arm, task, delay })
                }
                Disturbance::Pause {
                    arm,
                    at,
                    duration,
                    mode,
                } => triggers.push(Trigger::PauseAt {
                    arm,
                    at,
                    duration,
                    mode,
                }),
            }
        }
        Self {
            names: scenario.arms.iter().map(|a| a.name.clone()).collect(),
            problem,
            plan,
            timing: timing
                .arms
                .iter()
                .map(|a| a.iter().map(|t| (t.start, t.t_f, t.arrival())).collect())
                .collect(),
            holds: scenario
                .arms
                .iter()
                .map(|a| a.tasks.iter().map(|t| t.hold).collect())
                .collect(),
            triggers,
            paused: vec![false; scenario.arms.len()],
            settling: vec![None; scenario.arms.len()],
            holding: vec![None; scenario.arms.len()],
            interrupted: vec![None; scenario.arms.len()],
            on,
            dt: scenario.dt,
            version: 0,
            records: Vec::new(),
            mirror: crate::local::controllers(scenario, timing).ok(),
            braking: vec![None; scenario.arms.len()],
            no_brake: vec![None; scenario.arms.len()],
            assumed: vec![f64::NEG_INFINITY; scenario.arms.len()],
            begun: Vec::new(),
        }
    }

    /// Whether there is nothing to do: no disturbance, no hold by the runtime to follow
    /// (`holds`: the command source's [`holds`](kairos_contract::CommandSource::holds) at the
    /// last tick; a cell with an apf arm does not follow them).
    pub fn is_idle(&self, holds: &[ArmHold]) -> bool {
        self.triggers.is_empty()
            && self.begun.is_empty()
            && self.records.is_empty()
            && self.holding.iter().all(Option::is_none)
            && (self.problem.is_none() || holds.iter().all(|h| *h == ArmHold::Commanded))
    }

    /// Per arm: held by the hold law at this tick (paused).
    pub fn paused(&self) -> &[bool] {
        &self.paused
    }

    /// Every re-timing so far.
    pub fn records(&self) -> &[RetimeRecord] {
        &self.records
    }

    /// Per arm, per task, the arrival the controllers now run to [s].
    pub fn arrival(&self, arm: usize, task: usize) -> Option<f64> {
        self.timing.get(arm)?.get(task).map(|t| t.2)
    }

    /// Per arm, per task, `(start, t_f)` of the motion as it now runs.
    pub fn motion(&self, arm: usize, task: usize) -> Option<(f64, f64)> {
        self.timing.get(arm)?.get(task).map(|t| (t.0, t.1))
    }

    /// The latest arrival any task now runs to — `None` while the runtime holds an arm for
    /// a time not known (its partners' arrivals are assumptions that grow while it lasts;
    /// one held to the end would stretch the run for ever) [s].
    pub fn latest_arrival(&self) -> Option<f64> {
        if self.holding.iter().any(Option::is_some) {
            return None;
        }
        self.timing
            .iter()
            .flatten()
            .map(|m| m.2)
            .filter(|a| a.is_finite())
            .fold(None, |m: Option<f64>, a| Some(m.map_or(a, |m| m.max(a))))
    }

    /// The timing version (0 until the first re-timing).
    pub fn version(&self) -> u32 {
        self.version
    }

    /// Fires what is due at `tick` (time `t`), given every arm's sampled state and what the
    /// command source did at the last tick (`holds`, and its `faults`).
    pub fn tick(
        &mut self,
        scenario: &Scenario,
        tick: u64,
        t: f64,
        states: &[JointState],
        holds: &[ArmHold],
        faults: &[Fault],
    ) -> Step {
        let eps = 1e-9 * self.dt;
        let mut step = Step::default();
        // the stops the world-side law began at the last tick: the arm's own controller
        // gets them too (the world keeps them until it answers again)
        for (arm, change, at, text, stop) in std::mem::take(&mut self.begun) {
            self.version += 1;
            step.changes.push((arm, change));
            step.records.push(RetimeRecord {
                tick: tick.saturating_sub(1),
                time: at,
                cause: text,
                version: self.version,
                extra: 0.0,
                moved: Vec::new(),
                notes: Vec::new(),
                stop: Some(stop),
            });
        }
        self.follow_holds(t, holds, faults);
        let mut k = 0;
        while k < self.triggers.len() {
            let due = match self.triggers[k] {
                Trigger::LateStart { arm, task, .. } => self
                    .timing
                    .get(arm)
                    .and_then(|a| a.get(task))
                    .is_none_or(|m| m.0 <= t + eps),
                Trigger::PauseAt { at, .. } | Trigger::Resume { at, .. } => at <= t + eps,
                Trigger::Held { .. } | Trigger::Back { .. } => true,
            };
            if !due {
                k += 1;
                continue;
            }
            let trigger = self.triggers.remove(k);
            let extension = matches!(trigger, Trigger::Held { first: false, .. });
            if let Some(record) = self.fire(scenario, tick, t, trigger, states) {
                // a hold's re-timing that changed nothing (and noted nothing) is not news
                if extension && record.1.is_empty() && record.0.notes.is_empty() {
                    continue;
                }
                step.changes.extend(record.1);
                step.records.push(record.0);
            }
        }
        self.records.extend(step.records.iter().cloned());
        step
    }

    /// Turns the runtime's holds into triggers: a hold begins, is assumed longer (each time
    /// half of the rest assumed at the last re-timing has passed), or ends. An arm paused by the scenario is the
    /// scenario's business while its pause lasts.
    fn follow_holds(&mut self, t: f64, holds: &[ArmHold], faults: &[Fault]) {
        // a cell with an apf arm cannot be re-timed: its holds stay the world's alone
        if self.problem.is_none() {
            return;
        }
        let eps = 1e-9 * self.dt;
        for (arm, &h) in holds.iter().enumerate().take(self.holding.len()) {
            if self.paused[arm] {
                continue;
            }
            match (h, self.holding[arm]) {
                (ArmHold::Held, None) => {
                    let until = t + HOLD_HORIZON;
                    self.holding[arm] = Some(Holding {
                        since: t,
                        next: t + 0.5 * HOLD_HORIZON,
                    });
                    let why = match faults.iter().find(|f| f.index == arm).map(|f| &f.kind) {
                        Some(FaultKind::Hung { .. }) => "hung, held to the end",
                        Some(FaultKind::Died { .. }) => "died, held to the end",
                        None => "deadline misses",
                    };
                    self.triggers.push(Trigger::Held {
                        arm,
                        until,
                        first: true,
                        why: why.to_owned(),
                    });
                }
                (ArmHold::Held, Some(hold)) if t + eps >= hold.next => {
                    let rest = HOLD_HORIZON.max(t - hold.since);
                    let until = t + rest;
                    self.holding[arm] = Some(Holding {
                        next: t + 0.5 * rest,
                        ..hold
                    });
                    self.triggers.push(Trigger::Held {
                        arm,
                        until,
                        first: false,
                        why: format!("held since {:.3} s", hold.since),
                    });
                }
                (ArmHold::Back | ArmHold::Commanded, Some(_)) => {
                    self.holding[arm] = None;
                    self.triggers.push(Trigger::Back { arm });
                }
                _ => {}
            }
        }
    }

    fn fire(
        &mut self,
        scenario: &Scenario,
        tick: u64,
        t: f64,
        trigger: Trigger,
        states: &[JointState],
    ) -> Option<(RetimeRecord, Vec<(usize, Retime)>)> {
        let mut stop = None;
        let (cause, text) = match trigger {
            Trigger::LateStart { arm, task, delay } => {
                let (start, ..) = *self.timing.get(arm)?.get(task)?;
                if start < t - 0.5 * self.dt {
                    return None;
                }
                (
                    Cause::LateStart {
                        arm,
                        task,
                        earliest: start + delay,
                    },
                    format!(
                        "late start: {}/{} may start only {delay} s after {start:.3} s",
                        self.names[arm],
                        task + 1
                    ),
                )
            }
            Trigger::Held {
                arm,
                until,
                first,
                why,
            } => {
                // a scenario pause under way is the scenario's business
                if self.paused[arm] {
                    return None;
                }
                if let (Some(task), Some(plan)) = (self.braking[arm], self.plan.as_mut()) {
                    // braking on its path: it stands where the braking ends, certified there
                    let p = &plan.arms[arm][task];
                    let stands_at = match p.map.pieces().last() {
                        Some(kairos_control::warp::Piece::Stop(s)) => s.eval(s.braked()).0,
                        _ => p.map.eval(t).0,
                    };
                    let q = p
                        .path
                        .posture(((stands_at - p.timing.start) / p.timing.t_f).clamp(0.0, 1.0));
                    plan.stand(arm, Some(q));
                    self.assumed[arm] = until;
                    (
                        Cause::Assume {
                            arm,
                            task,
                            change: Retime::Go { task, at: until },
                        },
                        format!(
                            "held: {} brakes on its path ({why}), assumed until {until:.3} s",
                            self.names[arm]
                        ),
                    )
                } else {
                    if first {
                        self.interrupted[arm] = self.interrupted[arm].or(self.under_way(arm, t));
                    }
                    // where it stands now: the other arms are certified against it there
                    let q = states.get(arm)?.q;
                    if let Some(plan) = self.plan.as_mut() {
                        plan.stand(arm, Some(q));
                    }
                    let cannot = self.no_brake[arm]
                        .as_ref()
                        .map(|r| format!("; it cannot brake on its path: {r}"))
                        .unwrap_or_default();
                    (
                        Cause::Pause { arm, resume: until },
                        format!(
                            "held: {} on the hold law ({why}{cannot}), assumed until {until:.3} s",
                            self.names[arm]
                        ),
                    )
                }
            }
            Trigger::PauseAt {
                arm,
                at,
                duration,
                mode,
            } => match (
                mode,
                (mode == PauseMode::OnPath)
                    .then(|| self.on_path(t, arm, duration))
                    .flatten(),
            ) {
                (PauseMode::OnPath, Some((cause, text, record))) => {
                    stop = record;
                    (cause, text)
                }
                _ => {
                    let why = if mode == PauseMode::OnPath {
                        " (no schedule to stop on: the hold law)"
                    } else {
                        ""
                    };
                    self.paused[arm] = true;
                    // the hold law's rates decay as e^(−c t): the motion restarts once the
                    // arm is at rest (`REST_RATE`), the partners re-timed for that
                    let rate = states.get(arm).map_or(0.0, |s| s.qd.amax());
                    let settle = (rate / REST_RATE).ln().max(0.0) / hold_rate(self.dt);
                    let settled = ((t + settle) / self.dt).ceil() * self.dt;
                    let resume = if settled > at + duration {
                        settled
                    } else {
                        at + duration
                    };
                    // kept if a hold by the runtime had already interrupted it
                    self.interrupted[arm] = self.interrupted[arm].or(self.under_way(arm, t));
                    self.triggers.push(Trigger::Resume { arm, at: resume });
                    let wait = if resume > at + duration {
                        format!(", at rest by {resume:.3} s")
                    } else {
                        String::new()
                    };
                    (
                        Cause::Pause { arm, resume },
                        format!(
                            "pause: {} held from {at} s for {duration} s{why}{wait}",
                            self.names[arm]
                        ),
                    )
                }
            },
            Trigger::Resume { arm, .. } | Trigger::Back { arm } => {
                let back =
                    matches!(trigger, Trigger::Back { .. }) || self.settling[arm] == Some(true);
                if matches!(trigger, Trigger::Back { .. }) {
                    if let Some(plan) = self.plan.as_mut() {
                        plan.stand(arm, None);
                    }
                    self.no_brake[arm] = None;
                    // it braked on its path: it rises on it again
                    // it braked on its path: it rises on it again — no earlier than its
                    // partners were last re-timed for (a motion is slowed, never sped up)
                    if let Some(task) = self.braking[arm] {
                        let at = t.max(self.assumed[arm]);
                        let change = Retime::Go { task, at };
                        self.interrupted[arm] = None;
                        return self.finish_fire(
                            tick,
                            t,
                            Cause::Stop { arm, task, change },
                            format!(
                                "back: {} rises on its path from {at:.3} s (task {})",
                                self.names[arm],
                                task + 1
                            ),
                            None,
                        );
                    }
                    // back from the runtime's hold inside a scenario pause: the pause's own
                    // resume restarts the motion
                    if self.paused[arm] && self.settling[arm].is_none() {
                        return None;
                    }
                }
                // a new motion starts from rest (a TBG motion's start assumes it): the hold
                // law goes on until the arm is at rest, the partners re-timed then
                let moving = states.get(arm).is_some_and(|s| s.qd.amax() > REST_RATE);
                if moving && self.interrupted[arm].is_some() {
                    self.paused[arm] = true;
                    self.settling[arm] = Some(back);
                    self.triggers.push(Trigger::Resume {
                        arm,
                        at: t + self.dt,
                    });
                    return None;
                }
                self.paused[arm] = false;
                self.settling[arm] = None;
                let task = self.interrupted[arm].take()?;
                let a = &scenario.arms[arm];
                let Controller::Tbg(c) = a.controller else {
                    return None;
                };
                let state = states.get(arm)?;
                let (path, min_t_f) = resume_path(scenario, arm, task, &c, state);
                (
                    Cause::Resume {
                        arm,
                        task,
                        path,
                        min_t_f,
                        residual: state.qd,
                        rate: hold_rate(self.dt),
                    },
                    format!(
                        "{}: {} restarts task {} from where it stopped",
                        if back { "back" } else { "resume" },
                        self.names[arm],
                        task + 1
                    ),
                )
            }
        };
        self.finish_fire(tick, t, cause, text, stop)
    }

    /// The rest of [`Self::fire`]: the re-timing for `cause`, validated, applied, recorded.
    fn finish_fire(
        &mut self,
        tick: u64,
        t: f64,
        cause: Cause,
        text: String,
        stop: Option<StopRecord>,
    ) -> Option<(RetimeRecord, Vec<(usize, Retime)>)> {
        let mut outcome = match (&self.problem, &self.plan, self.on) {
            (Some(problem), Some(plan), true) => {
                online::retime(problem, &self.assuming(plan, t, &cause), t, &cause)
            }
            _ => self.own_arm(t, &cause),
        };
        // a motion standing on an open stop is re-timed when it is back (its rise), not
        // warped while it stands
        let mut held = Vec::new();
        let own = match &cause {
            Cause::Stop { arm, .. } => Some(*arm),
            _ => None,
        };
        outcome.changes.retain(|(arm, c)| {
            let keep = !(self.braking[*arm] == Some(c.task()) && Some(*arm) != own);
            if !keep {
                held.push((*arm, c.task()));
            }
            keep
        });
        for (arm, task) in held {
            outcome.notes.push(Note {
                kind: NoteKind::Sync,
                arm,
                task,
                reason: "held on its path: its rise is re-timed when it is back".into(),
            });
        }
        let refused = self.validate(&mut outcome);
        // the partners were re-timed for the rise assumed, delayed by what certifying took
        if let Cause::Assume {
            arm,
            change: Retime::Go { at, .. },
            ..
        } = &cause
        {
            self.assumed[*arm] = at + outcome.extra;
        }
        // the stop as made (certifying may have stood it longer), or none if not made
        let stop = stop
            .filter(|_| {
                outcome
                    .changes
                    .iter()
                    .any(|(_, c)| matches!(c, Retime::Stop { .. }))
            })
            .map(|mut r| {
                if let Some(w) = r.rising.as_mut() {
                    w[0] += outcome.extra;
                    w[1] += outcome.extra;
                }
                r
            });
        // back and risen: it braked on its path no longer
        if let Cause::Stop {
            arm,
            change: Retime::Go { .. },
            ..
        } = &cause
            && outcome
                .changes
                .iter()
                .any(|(a, c)| a == arm && matches!(c, Retime::Go { .. }))
        {
            self.braking[*arm] = None;
        }
        if let Some(plan) = self.plan.as_mut() {
            outcome.apply_to(plan);
        }
        let mut moved = Vec::new();
        for (arm, change) in &outcome.changes {
            let k = change.task();
            let Some(slot) = self.timing.get_mut(*arm).and_then(|a| a.get_mut(k)) else {
                continue;
            };
            let old = slot.2;
            let how = match *change {
                Retime::Warp { arrival, .. } => {
                    slot.2 = arrival;
                    "warp"
                }
                Retime::Restart { start, t_f, .. } => {
                    let how = if t_f == slot.1 { "shift" } else { "restart" };
                    *slot = (start, t_f, start + t_f);
                    how
                }
                Retime::Resume { start, t_f, .. } => {
                    *slot = (start, t_f, start + t_f);
                    "restart"
                }
                Retime::Stop { .. } | Retime::Go { .. } => {
                    if let Some(p) = self.plan.as_ref().and_then(|p| p.arms[*arm].get(k)) {
                        slot.2 = p.timing.arrival;
                    }
                    "stop"
                }
            };
            moved.push(Moved {
                arm: self.names[*arm].clone(),
                task: k + 1,
                how,
                start: slot.0,
                t_f: slot.1,
                old_arrival: old,
                new_arrival: slot.2,
            });
        }
        if !outcome.changes.is_empty() {
            self.version += 1;
        }
        let notes = outcome
            .notes
            .iter()
            .map(|n: &Note| RetimeNote {
                time: t,
                kind: match n.kind {
                    NoteKind::Deadline => "deadline",
                    NoteKind::Sync => "sync",
                    NoteKind::Uncertified => "uncertified",
                },
                task: format!("{}/{}", self.names[n.arm], n.task + 1),
                reason: n.reason.clone(),
            })
            .chain(refused.into_iter().map(|(arm, task, reason)| RetimeNote {
                time: t,
                kind: "refused",
                task: format!("{}/{}", self.names[arm], task + 1),
                reason,
            }))
            .collect();
        Some((
            RetimeRecord {
                tick,
                time: t,
                cause: text,
                version: self.version,
                extra: outcome.extra,
                moved,
                notes,
                stop,
            },
            outcome.changes,
        ))
    }

    /// Applies each arm's changes to its mirrored controller; if a controller would refuse
    /// its arm's changes, no arm's are applied (they were propagated and certified together)
    /// and the cell keeps its timing, the refusal named as `(arm, task, why)`. So no
    /// re-timing handed to the command source can end the run.
    fn validate(&mut self, outcome: &mut online::Outcome) -> Vec<(usize, usize, String)> {
        let Some(mirror) = self.mirror.as_mut() else {
            return Vec::new();
        };
        let mut refused = Vec::new();
        let mut trials = Vec::new();
        for (arm, ctrl) in mirror.iter().enumerate() {
            let mine: Vec<Retime> = outcome
                .changes
                .iter()
                .filter(|c| c.0 == arm)
                .map(|c| c.1)
                .collect();
            if mine.is_empty() {
                continue;
            }
            let mut trial = ctrl.clone();
            match trial.retime(&mine) {
                Ok(()) => trials.push((arm, trial)),
                Err(e) => refused.push((
                    arm,
                    mine[0].task(),
                    format!("not applied, the cell keeps its timing: {e}"),
                )),
            }
        }
        // the others' changes were propagated and certified with the refused ones: all or none
        if refused.is_empty() {
            for (arm, trial) in trials {
                mirror[arm] = trial;
            }
        } else {
            outcome.changes.clear();
            outcome.paths.clear();
        }
        refused
    }

    /// The task of `arm` under way at `t`, if any.
    fn under_way(&self, arm: usize, t: f64) -> Option<usize> {
        self.timing[arm]
            .iter()
            .position(|m| m.0 <= t + 1e-9 * self.dt && t < m.2)
    }
}
