//! What the scheduler is given and what it returns.

use kairos_control::{Subtask, TbgController};
use kairos_geometry::Obstacle;
use kairos_model::{Arm, JVec, ScheduleFigures, TaskTiming, Vec2};

/// Task `task` (from 0) of arm `arm` (from 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TaskRef {
    /// Arm index.
    pub arm: usize,
    /// Task index within the arm.
    pub task: usize,
}

/// A cell to schedule.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Control period \[s\]: every start and duration is a whole number of ticks.
    pub dt: f64,
    /// Whether the run re-evaluates the controller at every integrator stage (continuous
    /// coupling) instead of holding it over the tick (sampled): the execution the
    /// scheduler simulates and certifies.
    pub continuous: bool,
    /// Minimum clearance between any two bodies \[m\] (> 0).
    pub margin: f64,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// The arms.
    pub arms: Vec<ArmProblem>,
    /// The latest tick any task may arrive at: the longest run the caller can execute
    /// (its tick and memory bounds). Every task's duration and the search for a timing
    /// stop there, so the certification's simulation never runs longer.
    pub max_ticks: i64,
}

/// One arm.
#[derive(Debug, Clone)]
pub struct ArmProblem {
    /// Name (for messages).
    pub name: String,
    /// Model.
    pub arm: Arm,
    /// Its TBG controller (the retiming property needs it).
    pub controller: TbgController,
    /// Its null-space subtask.
    pub subtask: Subtask,
    /// Initial posture (at rest).
    pub q0: JVec,
    /// Per-joint torque limits [N·m]; `None`: unlimited.
    pub tau_max: Option<JVec>,
    /// Tasks in order.
    pub tasks: Vec<TaskProblem>,
}

/// One task.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskProblem {
    /// End-effector goal \[m\].
    pub goal: Vec2,
    /// Fixed duration \[s\], or `None` for the scheduler to choose.
    pub t_f: Option<f64>,
    /// Earliest absolute start \[s\].
    pub start: Option<f64>,
    /// Dwell at the goal before the arm's next task \[s\].
    pub hold: f64,
    /// Tasks with one label arrive at the same time.
    pub sync: Option<String>,
    /// Tasks that must have arrived before this one starts.
    pub after: Vec<TaskRef>,
    /// Latest absolute arrival \[s\].
    pub deadline: Option<f64>,
}

/// The timing of one task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduledTask {
    /// Start, duration and arrival \[s\] (the arrival a whole number of ticks).
    pub timing: TaskTiming,
    /// Torque-limited minimal duration \[s\] (0 without limits).
    pub min_t_f: f64,
    /// The shortest duration the scheduler gives the task \[s\]: the torque limit with its
    /// reserve, the rate cap, or the fixed `t_f`.
    pub shortest: f64,
    /// Smallest predicted clearance to any other body from the task's start to the next
    /// task's start \[m\].
    pub predicted_clearance: f64,
}

/// A schedule and its references.
#[derive(Debug, Clone)]
pub struct Schedule {
    /// Every arm's planned posture over time (the timed normalised paths).
    pub timelines: Vec<crate::Timeline>,
    /// Per arm, per task.
    pub tasks: Vec<Vec<ScheduledTask>>,
    /// Makespan, its lower bound ignoring collisions, the sequential makespan and the
    /// smallest predicted clearance.
    pub figures: ScheduleFigures,
    /// What the optimiser found and proved (`None`: the greedy's schedule).
    pub optimize: Option<crate::OptimizeReport>,
}

/// Why no schedule exists, located at a scenario field (`arms[0].tasks[1].goal`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct ScheduleError {
    /// Field path of the cause.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl ScheduleError {
    pub(crate) fn at(r: TaskRef, key: &str, reason: impl Into<String>) -> Self {
        Self {
            field: format!(
                "arms[{}].tasks[{}]{}{key}",
                r.arm,
                r.task,
                if key.is_empty() { "" } else { "." }
            ),
            reason: reason.into(),
        }
    }
}
