//! Scenario files: a cell of arms, their controllers, subtasks and tasks, in TOML.
//!
//! [`Scenario::load`] reads a file, checks every key and value, and returns the resolved
//! scenario or one [`ScenarioError`] that names the file, line, column and field:
//! `scenarios/cell.toml:14:9: arms[1].controller.beta: must lie in (0, 1), got 1.2`.
//! Array indices in field paths count from 0; joints in `joint_target` count from 1.
#![warn(missing_docs)]

mod error;
mod raw;
mod source;
mod validate;

pub use error::ScenarioError;
pub use source::Source;

use kairos_control::{ArmController, ControlError, Controller, Subtask, TimedTask};
use kairos_model::{Arm, JVec, Vec2};
use std::path::Path;

/// How the controller is coupled to the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// Command computed once per tick from the sampled state, held over the tick.
    #[default]
    Sampled,
    /// Controller re-evaluated at every integrator stage (the paper's idealisation).
    Continuous,
}

impl Coupling {
    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Coupling::Sampled => "sampled",
            Coupling::Continuous => "continuous",
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// Control period and plant step [s].
    pub dt: f64,
    /// Simulated time [s].
    pub duration: f64,
    /// Gravity acceleration [m/s²].
    pub gravity: Vec2,
    /// Controller–plant coupling.
    pub coupling: Coupling,
    /// The arms.
    pub arms: Vec<ArmSpec>,
}

/// One arm of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// Arm name (unique in the scenario).
    pub name: String,
    /// The model.
    pub arm: Arm,
    /// Initial posture [rad] (the arm starts at rest).
    pub q0: JVec,
    /// The control law.
    pub controller: Controller,
    /// The null-space subtask.
    pub subtask: Subtask,
    /// The tasks, in order.
    pub tasks: Vec<TaskSpec>,
}

/// One task of an arm as written in the file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpec {
    /// End-effector goal, world frame [m].
    pub goal: Vec2,
    /// Motion duration from the task's start [s].
    pub t_f: f64,
    /// Earliest absolute start [s] (default: as soon as the previous task's hold ends, or 0).
    pub start: Option<f64>,
    /// Time the arm holds the goal after arrival before its next task may start [s].
    pub hold: f64,
}

impl ArmSpec {
    /// The tasks with their absolute timing: each starts at the later of its `start` and
    /// the previous arrival plus that task's `hold`.
    pub fn timed_tasks(&self) -> Vec<TimedTask> {
        let mut free_at = 0.0_f64;
        self.tasks
            .iter()
            .map(|t| {
                let start = t.start.map_or(free_at, |s| s.max(free_at));
                free_at = start + t.t_f + t.hold;
                TimedTask {
                    goal: t.goal,
                    start,
                    t_f: t.t_f,
                }
            })
            .collect()
    }

    /// The arm's controller over the whole run.
    pub fn arm_controller(&self) -> Result<ArmController, ControlError> {
        ArmController::new(
            self.arm.clone(),
            self.controller,
            self.subtask.clone(),
            &self.q0,
            &self.timed_tasks(),
        )
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let source = Source::read(path)?;
        let raw: raw::Scenario = source.deserialize()?;
        validate::scenario(&source, raw)
    }

    /// Validates scenario text; `path` only labels errors.
    pub fn parse(path: &Path, text: String) -> Result<Self, ScenarioError> {
        let source = Source::new(path, text)?;
        let raw: raw::Scenario = source.deserialize()?;
        validate::scenario(&source, raw)
    }

    /// Number of ticks the run takes: `round(duration / dt)`.
    pub fn ticks(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }
}
