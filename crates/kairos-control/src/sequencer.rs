//! An arm's controller over its whole run: which task is active at time `t`, and the law
//! that drives it. Stateless in time (a pure function of `t` and the state), so an RK4
//! stage may evaluate it at any instant.

use crate::controller::{Motion, apf::ApfController, tbg::TbgController};
use crate::{Command, ControlError, Controller, Phase, Subtask, Tbg, TimeScale};
use kairos_model::{Arm, JVec, JointState, Vec2};

/// One motion with its timing: the resolved timing of a task, as the scheduler returns it,
/// the controllers run it and a run log's `config.json` records it (`goal` as `[x, y]`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimedTask {
    /// End-effector goal in the world frame [m].
    #[serde(with = "xy")]
    pub goal: Vec2,
    /// Start time [s], absolute.
    pub start: f64,
    /// Duration [s]: the end effector arrives at `start + t_f`.
    pub t_f: f64,
}

impl TimedTask {
    /// Absolute arrival time [s].
    pub fn arrival(&self) -> f64 {
        self.start + self.t_f
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Prepared {
    task: TimedTask,
    scale: Option<TimeScale>,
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
            if !(task.start.is_finite() && task.start >= free_at) {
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
            prepared.push(Prepared { task: *task, scale });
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

    /// The active task at `t`: the last one that has started.
    pub fn active(&self, t: f64) -> Option<usize> {
        self.tasks.iter().rposition(|p| p.task.start <= t)
    }

    /// The torque command at absolute time `t` [s] for the arm's state.
    pub fn command(&self, t: f64, state: &JointState) -> Result<Command, ControlError> {
        let active = self.active(t);
        let (goal, local, phase) = match active {
            None => (self.rest_goal, 0.0, Phase::Waiting),
            Some(k) => {
                let task = &self.tasks[k].task;
                let local = t - task.start;
                let phase = if local < task.t_f {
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
                        Some(scale) => scale.eval(local),
                        None => c.hold_warp(),
                    },
                    _ => c.hold_warp(),
                };
                TbgController::command(c, &self.arm, motion, &warp, t, state)?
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
