//! Control laws of kairos: the time-base generator (TBG) and virtual time, the
//! TBG-scaled potential-field controller of the paper (EQUATIONS.md §4), the classic APF
//! controller it improves on (§2), null-space subtasks, and the convergence condition.
//!
//! Pure code: no clock, no I/O, no globals. Time comes in as an argument, so the same
//! controller gives the same numbers in-process, in an arm process, in a sweep and in a test.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

pub mod betainc;
mod controller;
mod convergence;
mod error;
mod sequencer;
mod subtask;
mod tbg;
pub mod warp;

pub use controller::{Command, Controller, Gains, Phase, apf::ApfController, tbg::TbgController};
pub use convergence::{ConvergenceError, check_convergence};
pub use error::ControlError;
pub use sequencer::{ArmController, Retime, RetimeError, TimedTask};
pub use subtask::{Clearance, Direction, JointLimits, Subtask, SubtaskValue};
pub use tbg::{DEFAULT_A_MAX, Tbg, TbgPoint, TimeScale, Warp};
