//! Null-space subtasks: an objective `Q(q)` that the arm's redundancy optimises without
//! disturbing the end effector (Eq. 32–37, 45).

mod clearance;
mod joint_limits;
mod joint_target;
mod manipulability;

pub use clearance::Clearance;
pub use joint_limits::JointLimits;

use kairos_model::{JVec, Kinematics};

/// Whether a subtask's objective is driven down or up. It sets the sign of
/// `ζ(s) = ±α e^(−c s)`: `+` minimises `Q` (Eq. 37), `−` maximises it (Eq. 45).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Drive `Q` down.
    Minimise,
    /// Drive `Q` up.
    Maximise,
}

impl Direction {
    /// The sign of `ζ`.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Minimise => 1.0,
            Direction::Maximise => -1.0,
        }
    }
}

/// An objective and its gradient at one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubtaskValue {
    /// `Q(q)`.
    pub value: f64,
    /// `∇Q(q)`.
    pub gradient: JVec,
}

/// The null-space subtask of an arm.
#[derive(Debug, Clone, PartialEq)]
pub enum Subtask {
    /// `Q = 0`: the redundancy is unused (paper case 1).
    None,
    /// `Q = ½ Σ_i w_i (q_i* − q_i)²`, minimised (paper case 2 with one joint, `w_1 = 1`).
    JointTarget {
        /// Target angles `q_i*` \[rad\] (entries with zero weight are ignored).
        target: JVec,
        /// Weights `w_i ≥ 0`.
        weight: JVec,
    },
    /// Yoshikawa manipulability `Q = √det(J Jᵀ)`, maximised (paper case 3).
    Manipulability,
    /// Joint-limit avoidance, minimised.
    JointLimits(JointLimits),
    /// Clearance from static obstacles, minimised.
    Clearance(Clearance),
}

impl Subtask {
    /// Whether the objective is minimised or maximised.
    pub fn direction(&self) -> Direction {
        match self {
            Subtask::Manipulability => Direction::Maximise,
            _ => Direction::Minimise,
        }
    }

    /// `Q` and `∇Q` at posture `q` with kinematics `kin`.
    #[inline]
    pub fn eval(&self, q: &JVec, kin: &Kinematics) -> SubtaskValue {
        match self {
            Subtask::None => SubtaskValue {
                value: 0.0,
                gradient: JVec::zeros(),
            },
            Subtask::JointTarget { target, weight } => joint_target::eval(q, target, weight),
            Subtask::Manipulability => manipulability::eval(kin),
            Subtask::JointLimits(limits) => limits.eval(q, kin.dof()),
            Subtask::Clearance(c) => c.eval(kin),
        }
    }
}
