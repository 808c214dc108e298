//! An arm's controller over its whole run: which task is active at time `t`, and the law
//! that drives it. Stateless in time (a pure function of `t` and the state), so an RK4
//! stage may evaluate it at any instant.

use crate::controller::{Motion, apf::ApfController, tbg::TbgController};
use crate::warp::{TimeMap, WarpError};
use crate::{Command, ControlError, Controller, Phase, Subtask, Tbg, TimeScale};
use kairos_model::{Arm, JVec, JointState, MAX_JOINTS, Vec2};

/// How far a task may start before the previous one's arrival \[s\]: the round-off of a
/// start computed as a sum of tick times (`1.269 + 0.793 = 2.0620000000000003`, the next
/// start snapped to the tick 2.062), a nanosecond, far below any tick.
pub const START_SLACK: f64 = 1e-9;

/// One motion as its controller runs it: the goal and the window it moves in, as a run
/// log's `config.json` records it (`goal` as `[x, y]`). A different concept from
/// [`kairos_model::TaskTiming`] (the timing reported everywhere else): the command, whose
/// arrival is by definition `start + t_f` ([`TimedTask::timing`] gives that timing).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimedTask {
    /// End-effector goal in the world frame \[m\].
    #[serde(with = "xy")]
    pub goal: Vec2,
    /// Start time \[s\], absolute.
    pub start: f64,
    /// Duration \[s\]: the end effector arrives at `start + t_f`.
    pub t_f: f64,
}

impl TimedTask {
    /// Absolute arrival time \[s\].
    pub fn arrival(&self) -> f64 {
        self.start + self.t_f
    }

    /// Its timing: `start`, `t_f` and the arrival `start + t_f`.
    pub fn timing(&self) -> kairos_model::TaskTiming {
        kairos_model::TaskTiming::planned(self.start, self.t_f)
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Prepared {
    task: TimedTask,
    scale: Option<TimeScale>,
    /// Actual time → the task's planned time (the identity unless re-timed).
    map: TimeMap,
    /// The actual arrival: `task.arrival()` unless warped.
    arrival: f64,
    /// A resumed motion's joint rates at its start and their decay rate (see
    /// [`Retime::Resume`]).
    residual: Option<(JVec, f64)>,
}

/// A change to the timing of one task, applied at a tick boundary (`crate::warp`). The same
/// change gives bit-identical controllers wherever it is applied (in-process, in an arm
/// process), since each applies it with the same arithmetic to the same state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Retime {
    /// Task `task`, under way at `t0`, keeps its path and arrives at `arrival` instead: its
    /// time map blends to a new rate from `t0` over `window` seconds.
    Warp {
        /// Task index (from 0).
        task: usize,
        /// Start of the blend, a tick time \[s\].
        t0: f64,
        /// Blend window \[s\].
        window: f64,
        /// New arrival \[s\].
        arrival: f64,
    },
    /// Task `task` runs as a new motion from `start` for `t_f` (a task not yet started, or
    /// the rest of an interrupted one, from wherever the arm then is).
    Restart {
        /// Task index (from 0).
        task: usize,
        /// New start \[s\].
        start: f64,
        /// New duration \[s\].
        t_f: f64,
    },
    /// Like `Restart`, for an arm that is not quite at rest: a TBG motion starts from rest
    /// (its `ȧ/a ≈ 1/t` would amplify any initial rate), so the law runs on the rates
    /// relative to `r(t) = residual · e^(−rate (t − start))` and adds the torque that makes
    /// `r` decay: `τ = τ_TBG(q, q̇ − r) + h(q, q̇) − h(q, q̇ − r) − rate · M r`. The relative
    /// rates then start at zero and follow the TBG motion; `r` is the decay the hold law
    /// had begun.
    Resume {
        /// Task index (from 0).
        task: usize,
        /// New start \[s\].
        start: f64,
        /// New duration \[s\].
        t_f: f64,
        /// Joint rates at `start` [rad/s] (unused joints 0).
        residual: [f64; MAX_JOINTS],
        /// Their decay rate [1/s].
        rate: f64,
    },
    /// Task `task`, under way at `t0`, stops on its path (`crate::warp::Stop`): its time
    /// map brakes at `rate` [1/s] to a stand and, from `resume`, rises back to speed; the
    /// same path, later. `resume: None` stands until a [`Retime::Go`].
    Stop {
        /// Task index (from 0).
        task: usize,
        /// Start of the braking, a tick time \[s\].
        t0: f64,
        /// Braking rate [1/s].
        rate: f64,
        /// The braking tail's rate [1/s] (`crate::warp::Profile`).
        tail: f64,
        /// Start of the rise \[s\], if known.
        resume: Option<f64>,
    },
    /// Task `task`, standing on an open stop, rises back to speed from `at` (braking or
    /// not: the rise's term begins there, deep, and adds to what is left of the braking).
    Go {
        /// Task index (from 0).
        task: usize,
        /// Start of the rise \[s\].
        at: f64,
    },
}

impl Retime {
    /// The task it changes.
    pub fn task(&self) -> usize {
        match *self {
            Retime::Warp { task, .. }
            | Retime::Restart { task, .. }
            | Retime::Resume { task, .. }
            | Retime::Stop { task, .. }
            | Retime::Go { task, .. } => task,
        }
    }

    /// A stop that rises `by` seconds later (any other change unchanged).
    pub fn resuming_later(self, by: f64) -> Self {
        match self {
            Retime::Stop {
                resume: Some(r),
                task,
                t0,
                rate,
                tail,
            } => Retime::Stop {
                task,
                t0,
                rate,
                tail,
                resume: Some(r + by),
            },
            other => other,
        }
    }

    /// Whether it changes the time map of a motion under way (a warp, a stop, a go), which
    /// composes with the changes before it, rather than setting the task's whole timing.
    pub fn composes(&self) -> bool {
        matches!(
            self,
            Retime::Warp { .. } | Retime::Stop { .. } | Retime::Go { .. }
        )
    }

    /// Applies a composing change ([`Retime::composes`]) to the time map of a motion whose
    /// planned arrival is `planned`; returns its actual arrival now (∞ while it stands on an
    /// open stop). The map is unchanged on error; `Ok(None)` for a change that does not compose.
    ///
    /// # Errors
    /// The [`WarpError`] of [`TimeMap::warp`], [`TimeMap::stop`] or [`TimeMap::go`]:
    /// `Overlap` or `Unreachable` for a warp, `Overlap` or `BadStop` for a stop,
    /// `NotStopped` for a go.
    pub fn apply_to(&self, map: &mut TimeMap, planned: f64) -> Result<Option<f64>, WarpError> {
        match *self {
            Retime::Warp {
                t0,
                window,
                arrival,
                ..
            } => {
                map.warp(t0, window, planned, arrival)?;
                Ok(Some(arrival))
            }
            Retime::Stop {
                t0,
                rate,
                tail,
                resume,
                ..
            } => {
                map.stop(t0, rate, tail, resume)?;
                Ok(Some(map.arrival_for(planned)))
            }
            Retime::Go { at, .. } => {
                map.go(at)?;
                Ok(Some(map.arrival_for(planned)))
            }
            Retime::Restart { .. } | Retime::Resume { .. } => Ok(None),
        }
    }
}

/// Why a re-timing cannot be applied (the controller is left as it was).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RetimeError {
    /// No such task.
    #[error("task {task} does not exist (the arm has {count})")]
    NoTask {
        /// Index.
        task: usize,
        /// Tasks of the arm.
        count: usize,
    },
    /// The classic APF controller has no time map to warp.
    #[error("the apf controller cannot be re-timed")]
    Apf,
    /// The warp is impossible.
    #[error(transparent)]
    Warp(#[from] WarpError),
    /// The new timing is invalid.
    #[error(transparent)]
    Control(#[from] ControlError),
}

/// The controller of one arm for a sequence of timed tasks.
///
/// Before the first task's start the arm holds the end-effector position of its initial
/// posture; from a task's start to its arrival it moves; from the arrival to the next
/// task's start (or for ever) it holds that task's goal with the controller's hold law.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmController {
    arm: Arm,
    controller: Controller,
    subtask: Subtask,
    rest_goal: Vec2,
    tasks: Vec<Prepared>,
}

impl ArmController {
    /// Tasks must be in order, each starting no earlier than the previous one's arrival.
    ///
    /// # Errors
    /// [`ControlError::Parameter`] when a task's start is not finite or lies before the
    /// previous task's arrival (by more than `START_SLACK`, 1 ns), or a timing or parameter is
    /// invalid: `t_f` not positive and finite, and for the TBG law `beta`, `p` or `a_max` as
    /// in [`Tbg::new`] and [`TimeScale::new`].
    pub fn new(
        arm: Arm,
        controller: Controller,
        subtask: Subtask,
        q0: &JVec,
        tasks: &[TimedTask],
    ) -> Result<Self, ControlError> {
        let mut prepared = Vec::with_capacity(tasks.len());
        let mut free_at = f64::NEG_INFINITY;
        for task in tasks {
            if !(task.start.is_finite() && task.start >= free_at - START_SLACK) {
                return Err(ControlError::Parameter {
                    field: "start",
                    value: task.start,
                    reason: "a task must start at or after the previous task's arrival",
                });
            }
            let scale = match &controller {
                Controller::Tbg(c) => {
                    Some(TimeScale::new(Tbg::new(c.beta, task.t_f)?, c.p, c.a_max)?)
                }
                Controller::Apf(_) => {
                    if !(task.t_f > 0.0 && task.t_f.is_finite()) {
                        return Err(ControlError::Parameter {
                            field: "t_f",
                            value: task.t_f,
                            reason: "must be positive and finite",
                        });
                    }
                    None
                }
            };
            free_at = task.arrival();
            prepared.push(Prepared {
                task: *task,
                scale,
                map: TimeMap::identity(),
                arrival: task.arrival(),
                residual: None,
            });
        }
        let rest_goal = arm.end_effector(q0);
        Ok(Self {
            arm,
            controller,
            subtask,
            rest_goal,
            tasks: prepared,
        })
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The control law.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The subtask.
    pub fn subtask(&self) -> &Subtask {
        &self.subtask
    }

    /// The tasks with their timing.
    pub fn tasks(&self) -> impl ExactSizeIterator<Item = &TimedTask> {
        self.tasks.iter().map(|p| &p.task)
    }

    /// Task `k`'s actual arrival \[s\] (its planned `start + t_f` unless re-timed).
    pub fn arrival(&self, k: usize) -> Option<f64> {
        self.tasks.get(k).map(|p| p.arrival)
    }

    /// Task `k`'s time map (actual → planned time).
    pub fn time_map(&self, k: usize) -> Option<&TimeMap> {
        self.tasks.get(k).map(|p| &p.map)
    }

    /// Applies re-timings in order, all or none: on error the controller is unchanged.
    /// Tasks must stay in order (each starting at or after the previous actual arrival).
    ///
    /// # Errors
    /// [`RetimeError::NoTask`] for a task index out of range, [`RetimeError::Apf`] for the APF
    /// law, [`RetimeError::Warp`] when the task's time map refuses a warp, stop or go
    /// ([`Retime::apply_to`]), and [`RetimeError::Control`] when a restart's or resume's
    /// timing is invalid ([`Tbg::new`], [`TimeScale::new`]) or the tasks end out of order (a
    /// start not finite or before the previous actual arrival).
    pub fn retime(&mut self, changes: &[Retime]) -> Result<(), RetimeError> {
        let mut tasks = self.tasks.clone();
        let count = tasks.len();
        for change in changes {
            let p = tasks.get_mut(change.task()).ok_or(RetimeError::NoTask {
                task: change.task(),
                count,
            })?;
            match (*change, &self.controller) {
                (_, Controller::Apf(_)) => return Err(RetimeError::Apf),
                (
                    Retime::Warp { .. } | Retime::Stop { .. } | Retime::Go { .. },
                    Controller::Tbg(_),
                ) => {
                    if let Some(arrival) = change.apply_to(&mut p.map, p.task.arrival())? {
                        p.arrival = arrival;
                    }
                }
                (Retime::Restart { start, t_f, .. }, Controller::Tbg(c)) => {
                    p.scale = Some(TimeScale::new(Tbg::new(c.beta, t_f)?, c.p, c.a_max)?);
                    p.task.start = start;
                    p.task.t_f = t_f;
                    p.map = TimeMap::identity();
                    p.arrival = p.task.arrival();
                    p.residual = None;
                }
                (
                    Retime::Resume {
                        start,
                        t_f,
                        residual,
                        rate,
                        ..
                    },
                    Controller::Tbg(c),
                ) => {
                    p.scale = Some(TimeScale::new(Tbg::new(c.beta, t_f)?, c.p, c.a_max)?);
                    p.task.start = start;
                    p.task.t_f = t_f;
                    p.map = TimeMap::identity();
                    p.arrival = p.task.arrival();
                    p.residual = Some((JVec::from(residual), rate));
                }
            }
        }
        let mut free_at = f64::NEG_INFINITY;
        for p in &tasks {
            // after a motion standing on an open stop the next tasks wait for its `Go`
            // (`active` does not pass a motion that has not arrived)
            if free_at == f64::INFINITY {
                if !p.task.start.is_finite() {
                    return Err(ControlError::Parameter {
                        field: "start",
                        value: p.task.start,
                        reason: "a re-timed task must start at a finite time",
                    }
                    .into());
                }
                continue;
            }
            if !(p.task.start.is_finite() && p.task.start >= free_at - START_SLACK) {
                return Err(ControlError::Parameter {
                    field: "start",
                    value: p.task.start,
                    reason: "a re-timed task must start at or after the previous task's arrival",
                }
                .into());
            }
            free_at = p.arrival;
        }
        self.tasks = tasks;
        Ok(())
    }

    /// The active task at `t`: the last one that has started — or, while a motion stands on
    /// an open stop (arrival ∞), that motion.
    pub fn active(&self, t: f64) -> Option<usize> {
        let k = self.tasks.iter().rposition(|p| p.task.start <= t)?;
        Some(
            self.tasks[..k]
                .iter()
                .position(|p| p.arrival == f64::INFINITY)
                .unwrap_or(k),
        )
    }

    /// The torque command at absolute time `t` \[s\] for the arm's state.
    ///
    /// # Errors
    /// [`ControlError::NonFinite`] when the state, the mass matrix (APF) or the torque is not
    /// finite; [`ControlError::Singular`] at a kinematic singularity (`J M⁻¹ Jᵀ` not
    /// invertible).
    pub fn command(&self, t: f64, state: &JointState) -> Result<Command, ControlError> {
        let active = self.active(t);
        let (goal, local, phase) = match active {
            None => (self.rest_goal, 0.0, Phase::Waiting),
            Some(k) => {
                let task = &self.tasks[k].task;
                let local = t - task.start;
                let moving = if self.tasks[k].map.is_identity() {
                    local < task.t_f
                } else {
                    t < self.tasks[k].arrival
                };
                let phase = if moving {
                    Phase::Moving
                } else {
                    Phase::Holding
                };
                (task.goal, local, phase)
            }
        };
        let motion = Motion {
            subtask: &self.subtask,
            goal,
        };
        let mut cmd = match &self.controller {
            Controller::Tbg(c) => {
                let warp = match (active, phase) {
                    (Some(k), Phase::Moving) => match &self.tasks[k].scale {
                        Some(scale) if self.tasks[k].map.is_identity() => scale.eval(local),
                        Some(scale) => {
                            let (phi, rate, accel) = self.tasks[k].map.eval(t);
                            scale.eval_warped(phi - self.tasks[k].task.start, rate, accel)
                        }
                        None => c.hold_warp(),
                    },
                    _ => c.hold_warp(),
                };
                match active.and_then(|k| self.tasks[k].residual) {
                    Some((r0, rate)) if phase == Phase::Moving => {
                        let local = t - self.tasks[active.unwrap_or(0)].task.start;
                        let r = r0 * (-rate * local).exp();
                        let rel = JointState {
                            q: state.q,
                            qd: state.qd - r,
                        };
                        let mut cmd = TbgController::command(c, &self.arm, motion, &warp, t, &rel)?;
                        let actual = self.arm.dynamics(&state.q, &state.qd);
                        let relative = self.arm.dynamics(&state.q, &rel.qd);
                        cmd.tau += actual.bias - relative.bias - rate * (actual.mass * r);
                        cmd
                    }
                    _ => TbgController::command(c, &self.arm, motion, &warp, t, state)?,
                }
            }
            Controller::Apf(c) => {
                let since = if active.is_some() { local } else { 0.0 };
                ApfController::command(c, &self.arm, motion, since, t, state)?
            }
        };
        cmd.task = active;
        cmd.phase = phase;
        if phase == Phase::Waiting {
            cmd.xi = 1.0;
        }
        Ok(cmd)
    }
}

/// A [`Vec2`] as the JSON array `[x, y]`.
mod xy {
    use kairos_model::Vec2;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &Vec2, s: S) -> Result<S::Ok, S::Error> {
        [v.x, v.y].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec2, D::Error> {
        let [x, y] = <[f64; 2]>::deserialize(d)?;
        Ok(Vec2::new(x, y))
    }
}
