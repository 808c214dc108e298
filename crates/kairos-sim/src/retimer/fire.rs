//! A trigger fired: a late start, a hold by the runtime, a scenario pause, an arm back or
//! resumed — each its own step giving the re-timing's cause and the line that names it —
//! then the re-timing for that cause, validated on the mirrored controllers, applied and
//! recorded ([`Retimer::finish_fire`]).

use super::record::{Moved, RetimeNote, RetimeRecord, StopRecord};
use super::{REST_RATE, Retimer, Trigger, resume_path};
use kairos_contract::hold::hold_rate;
use kairos_control::{Controller, Retime};
use kairos_model::JointState;
use kairos_scenario::{PauseMode, Scenario};
use kairos_schedule::online::{self, Cause, Note, NoteKind};

/// What a fired trigger hands on: the re-timing and the arms' changes.
pub(super) type Fired = Option<(RetimeRecord, Vec<(usize, Retime)>)>;

impl Retimer {
    /// Fires `trigger` at `tick` (time `t`): its step, then [`Self::finish_fire`].
    pub(super) fn fire(
        &mut self,
        scenario: &Scenario,
        tick: u64,
        t: f64,
        trigger: Trigger,
        states: &[JointState],
    ) -> Fired {
        match trigger {
            Trigger::LateStart { arm, task, delay } => self.late_start(tick, t, arm, task, delay),
            Trigger::Held {
                arm,
                until,
                first,
                why,
            } => self.held(tick, t, states, arm, until, first, &why),
            Trigger::PauseAt {
                arm,
                at,
                duration,
                mode,
            } => self.pause_at(tick, t, states, arm, at, duration, mode),
            Trigger::Resume { arm, .. } | Trigger::Back { arm } => {
                let from_hold = matches!(trigger, Trigger::Back { .. });
                self.resume(scenario, tick, t, states, arm, from_hold)
            }
        }
    }

    /// A late start: the task may start only `delay` after its planned start (nothing if
    /// it has started already).
    fn late_start(&mut self, tick: u64, t: f64, arm: usize, task: usize, delay: f64) -> Fired {
        let (cause, text) = {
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
        };
        self.finish_fire(tick, t, cause, text, None)
    }

    /// A hold by the runtime: braking on its path if it can (certified where the braking
    /// ends), else standing where it is on the hold law; assumed until `until`.
    #[allow(clippy::too_many_arguments)]
    fn held(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        arm: usize,
        until: f64,
        first: bool,
        why: &str,
    ) -> Fired {
        let (cause, text) = {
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
        };
        self.finish_fire(tick, t, cause, text, None)
    }

    /// A scenario pause from `at` for `duration`: a stop on the path, or the hold law
    /// until the arm is at rest and the pause is over.
    #[allow(clippy::too_many_arguments)]
    fn pause_at(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        arm: usize,
        at: f64,
        duration: f64,
        mode: PauseMode,
    ) -> Fired {
        let mut stop: Option<StopRecord> = None;
        let (cause, text) = match (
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
        };
        self.finish_fire(tick, t, cause, text, stop)
    }

    /// An arm back from a hold (`from_hold`) or at the end of its pause: it rises on its path
    /// if it braked on it; else its interrupted motion restarts from where it stands, once
    /// it is at rest.
    fn resume(
        &mut self,
        scenario: &Scenario,
        tick: u64,
        t: f64,
        states: &[JointState],
        arm: usize,
        from_hold: bool,
    ) -> Fired {
        let (cause, text) = {
            let back = from_hold || self.settling[arm] == Some(true);
            if from_hold {
                if let Some(plan) = self.plan.as_mut() {
                    plan.stand(arm, None);
                }
                self.no_brake[arm] = None;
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
        };
        self.finish_fire(tick, t, cause, text, None)
    }

    /// The rest of [`Self::fire`]: the re-timing for `cause`, validated, applied, recorded.
    pub(super) fn finish_fire(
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
}
