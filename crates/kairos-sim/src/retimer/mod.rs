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
use kairos_contract::{ArmHold, Fault, FaultKind};
use kairos_control::{Retime, TbgController};
use kairos_model::{JVec, JointState};
use kairos_scenario::{Disturbance, PauseMode, Scenario};
use kairos_schedule::online::{self, Cause, Plan};
use kairos_schedule::{Path, Problem, Schedule, TORQUE_RESERVE, cap_limited, min_duration};
use std::sync::Arc;

mod brake;
mod fire;
mod own;
mod record;

pub use brake::OFF_PATH;
use own::resume_path;
pub use record::{Moved, RetimeNote, RetimeRecord, StopRecord};

/// The shortest rest a hold of unknown length is assumed to have \[s\]. At each re-timing the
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
    /// First held tick \[s\].
    since: f64,
    /// When the hold is re-timed next (half the assumed rest after the last one) \[s\].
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
    /// Per arm braking on its path: the rise its partners were last re-timed for \[s\].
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

    /// Per arm, per task, the arrival the controllers now run to \[s\].
    pub fn arrival(&self, arm: usize, task: usize) -> Option<f64> {
        self.timing.get(arm)?.get(task).map(|t| t.2)
    }

    /// Per arm, per task, `(start, t_f)` of the motion as it now runs.
    pub fn motion(&self, arm: usize, task: usize) -> Option<(f64, f64)> {
        self.timing.get(arm)?.get(task).map(|t| (t.0, t.1))
    }

    /// The latest arrival any task now runs to — `None` while the runtime holds an arm for
    /// a time not known (its partners' arrivals are assumptions that grow while it lasts;
    /// one held to the end would stretch the run for ever) \[s\].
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
                        Some(FaultKind::Lost { .. }) => "lost, held to the end",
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

    /// The task of `arm` under way at `t`, if any.
    fn under_way(&self, arm: usize, t: f64) -> Option<usize> {
        self.timing[arm]
            .iter()
            .position(|m| m.0 <= t + 1e-9 * self.dt && t < m.2)
    }
}
