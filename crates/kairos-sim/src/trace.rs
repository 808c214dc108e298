//! A run recorded tick by tick, for CSV files and figures.

use kairos_control::{Command, Phase};
use kairos_model::{JointState, Vec2};

/// One arm's state and command at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Simulated time \[s\].
    pub t: f64,
    /// Joint state.
    pub state: JointState,
    /// End-effector position \[m\].
    pub x: Vec2,
    /// End-effector velocity [m/s].
    pub v: Vec2,
    /// The controller's command for this tick and its internals.
    pub command: Command,
}

impl Sample {
    /// Phase of the arm's controller.
    pub fn phase(&self) -> Phase {
        self.command.phase
    }
}

/// Everything recorded for one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmTrace {
    /// Arm name.
    pub name: String,
    /// Number of joints.
    pub dof: usize,
    /// Base position \[m\].
    pub base: Vec2,
    /// Task goals, in order \[m\].
    pub goals: Vec<Vec2>,
    /// One sample per tick, from `t = 0` to the end of the run inclusive.
    pub samples: Vec<Sample>,
}

/// A whole recorded run.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Scenario name.
    pub scenario: String,
    /// Control period \[s\].
    pub dt: f64,
    /// One trace per arm, in scenario order.
    pub arms: Vec<ArmTrace>,
}
