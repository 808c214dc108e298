//! The operational-space controllers: one evaluation for one motion towards one goal.

pub mod apf;
pub mod tbg;

use crate::{ControlError, Subtask};
use kairos_model::{Arm, Dynamics, JVec, JointState, OpSpace, Vec2};

/// Gains shared by both controllers (diagonal matrices as vectors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// `K1` [N/m] per task axis: stiffness of the end-effector potential.
    pub k1: Vec2,
    /// `K2` [N·s/m] per task axis: `K2⁻¹` is the end-effector damping rate.
    pub k2: Vec2,
    /// `K3` [N·m·s/rad] per joint: joint damping.
    pub k3: JVec,
    /// `α`: amplitude of the subtask weight `ζ` (TBG) or `κ` (APF).
    pub alpha: f64,
    /// `c`: decay rate of the subtask weight, `ζ(s) = ±α e^(−c s)` (TBG, in virtual time) or
    /// `κ(t) = α e^(−c t)` (APF, in actual time).
    pub zeta_rate: f64,
}

/// Which law drives an arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Controller {
    /// The paper's TBG-scaled controller: arrives exactly at `t_f`.
    Tbg(tbg::TbgController),
    /// The classic APF controller: asymptotic, the baseline.
    Apf(apf::ApfController),
}

impl Controller {
    /// The gains.
    pub fn gains(&self) -> &Gains {
        match self {
            Controller::Tbg(c) => &c.gains,
            Controller::Apf(c) => &c.gains,
        }
    }
}

/// What an arm's controller is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Before its first task: holding the initial end-effector position.
    Waiting,
    /// Within `[start, start + t_f)` of a task.
    Moving,
    /// After a task's arrival, until the next task starts: holding its goal.
    Holding,
}

/// A torque command with the controller's internals at that instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Joint torques `τ` [N·m].
    pub tau: JVec,
    /// Active task (from 0), `None` while waiting for the first one.
    pub task: Option<usize>,
    /// Phase of the active task.
    pub phase: Phase,
    /// `ξ` of the active motion (1 while waiting, 0 when holding).
    pub xi: f64,
    /// Virtual time `s` of the active motion.
    pub s: f64,
    /// Applied time-scale rate `a` [1/s] (APF: 1).
    pub a: f64,
    /// Subtask weight `ζ` (APF: `κ`), signed.
    pub zeta: f64,
    /// Subtask objective `Q(q)`.
    pub subtask: f64,
}

impl Command {
    /// A zero command (no task, waiting): what an arm is given before its first answer.
    pub fn idle() -> Self {
        Self {
            tau: JVec::zeros(),
            task: None,
            phase: Phase::Waiting,
            xi: 1.0,
            s: 0.0,
            a: 0.0,
            zeta: 0.0,
            subtask: 0.0,
        }
    }
}

/// The model terms both controllers need, evaluated once per call.
pub(crate) struct Terms {
    pub d: Dynamics,
    pub op: OpSpace,
}

impl Terms {
    pub fn new(arm: &Arm, t: f64, state: &JointState) -> Result<Self, ControlError> {
        let finite = state.q.iter().chain(state.qd.iter()).all(|v| v.is_finite());
        if !finite {
            return Err(ControlError::NonFinite { what: "state", t });
        }
        let d = arm.dynamics(&state.q, &state.qd);
        let factor = d.factor().ok_or(ControlError::NonFinite {
            what: "mass matrix",
            t,
        })?;
        let op = OpSpace::new(&d, &factor).ok_or(ControlError::Singular { t })?;
        Ok(Self { d, op })
    }
}

pub(crate) fn finite(tau: JVec, t: f64) -> Result<JVec, ControlError> {
    if tau.iter().all(|v| v.is_finite()) {
        Ok(tau)
    } else {
        Err(ControlError::NonFinite { what: "torque", t })
    }
}

/// Arguments of one controller evaluation for one motion.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Motion<'a> {
    pub subtask: &'a Subtask,
    pub goal: Vec2,
}
